//! A contact-normal model exported from PyTorch as TorchScript (`torch.jit.script`/`trace` then
//! `.save`), run with `tch::CModule`. Contract: input an (n × 19) float tensor of electrode
//! values (centred as at training), output (n × 3); rows are normalised to unit length here
//! whatever the module does.

use std::path::Path;

use tch::{CModule, Device, Tensor};

use crate::network::{NormalModel, check_batch, input_tensor, output_into, unit_rows};
use crate::{ELECTRODE_COUNT, TactileError};

/// A loaded TorchScript module.
#[derive(Debug)]
pub struct TorchScriptModel {
    module: CModule,
}

impl TorchScriptModel {
    /// Loads `path` on the CPU, in evaluation mode.
    pub fn load(path: &Path) -> Result<TorchScriptModel, TactileError> {
        if !path.is_file() {
            return Err(TactileError::Io {
                path: path.display().to_string(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
            });
        }
        let mut module = CModule::load_on_device(path, Device::Cpu)?;
        module.set_eval();
        Ok(TorchScriptModel { module })
    }

    /// The module's parameters by name (e.g. to copy them into a [`crate::ContactNormalNet`]).
    pub fn named_parameters(&self) -> Result<Vec<(String, Tensor)>, TactileError> {
        Ok(self.module.named_parameters()?)
    }

    /// The module's forward on an (n × 19) tensor.
    pub fn forward(&self, xs: &Tensor) -> Result<Tensor, TactileError> {
        Ok(self.module.forward_ts(&[xs])?)
    }
}

impl NormalModel for TorchScriptModel {
    fn predict_into(
        &self,
        electrodes: &[[f32; ELECTRODE_COUNT]],
        out: &mut [[f32; 3]],
    ) -> Result<(), TactileError> {
        check_batch(electrodes, out)?;
        let y = tch::no_grad(|| self.forward(&input_tensor(electrodes)))?;
        output_into(&unit_rows(&y), out)
    }
}
