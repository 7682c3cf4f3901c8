//! PyTorch interop: the committed TorchScript fixture (exported by
//! scripts/export_torchscript_fixture.py with PyTorch 2.13.0) reproduces its recorded outputs
//! under tch::CModule, and its weights copied into the tch nn network give the same outputs.

use std::path::PathBuf;

use handsync_tactile::{
    Architecture, ContactNormalNet, InputNormalization, NormalModel, TorchScriptModel,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn known() -> (Vec<[f32; 19]>, Vec<[f32; 3]>) {
    let text = std::fs::read_to_string(fixture("contact_normal_2x200.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = |key: &str| -> Vec<Vec<f32>> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap() as f32)
                    .collect()
            })
            .collect()
    };
    let inputs = rows("inputs")
        .into_iter()
        .map(|r| <[f32; 19]>::try_from(r).unwrap())
        .collect();
    let outputs = rows("outputs")
        .into_iter()
        .map(|r| <[f32; 3]>::try_from(r).unwrap())
        .collect();
    (inputs, outputs)
}

fn assert_close(got: &[[f32; 3]], want: &[[f32; 3]]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        for k in 0..3 {
            assert!((g[k] - w[k]).abs() < 1e-5, "{g:?} vs {w:?}");
        }
    }
}

#[test]
fn cmodule_reproduces_pytorch_outputs() {
    let model = TorchScriptModel::load(&fixture("contact_normal_2x200.pt")).unwrap();
    let (inputs, outputs) = known();
    let mut got = vec![[0f32; 3]; inputs.len()];
    model.predict_into(&inputs, &mut got).unwrap();
    assert_close(&got, &outputs);
    // one at a time too
    assert_close(&[model.predict(&inputs[3]).unwrap()], &outputs[3..4]);
}

#[test]
fn weights_copied_into_the_tch_network_give_the_same_outputs() {
    let model = TorchScriptModel::load(&fixture("contact_normal_2x200.pt")).unwrap();
    let mut net =
        ContactNormalNet::new(Architecture::PAPER, &InputNormalization::identity()).unwrap();
    net.copy_from_named(&model.named_parameters().unwrap())
        .unwrap();
    let (inputs, outputs) = known();
    let mut got = vec![[0f32; 3]; inputs.len()];
    net.predict_into(&inputs, &mut got).unwrap();
    assert_close(&got, &outputs);
    // the fixture's normalisation is not the identity, and it came across
    let norm = net.normalization().unwrap();
    assert!(norm.std.iter().any(|s| (s - 1.0).abs() > 0.1));

    // a network of another shape refuses the weights
    let mut small =
        ContactNormalNet::new(Architecture::single(2, 50), &InputNormalization::identity())
            .unwrap();
    assert!(
        small
            .copy_from_named(&model.named_parameters().unwrap())
            .is_err()
    );
}

#[test]
fn missing_or_bad_module_is_an_error() {
    assert!(TorchScriptModel::load(&fixture("nope.pt")).is_err());
    assert!(TorchScriptModel::load(&fixture("contact_normal_2x200.json")).is_err());
    let model = TorchScriptModel::load(&fixture("contact_normal_2x200.pt")).unwrap();
    let mut out = vec![[0f32; 3]; 2];
    assert!(model.predict_into(&[[0f32; 19]; 3], &mut out).is_err());
}
