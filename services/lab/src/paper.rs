//! The paper's numbers (Khadivar & Billard, Table I and Table II), to set ours beside.

use crate::protocol::{InHandTask, LabObject};

/// Table I: trials performed for 10 successful wrist rotations (none for the glass).
pub fn table1_attempts(object: LabObject) -> Option<u32> {
    match object {
        LabObject::Cuboid => Some(10),
        LabObject::Tumbler => Some(14),
        LabObject::Baseball => Some(12),
        LabObject::Ring => Some(12),
        LabObject::Glass => None,
    }
}

/// One cell of Table II: steady-state tracking error (%) mean and sd, attempts for 10
/// successes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table2Cell {
    /// Mean steady-state tracking error (%).
    pub error_mean: f64,
    /// Its standard deviation (%).
    pub error_sd: f64,
    /// Trials performed for 10 successes.
    pub attempts: u32,
}

/// Table II (None for the glass, which it does not have).
pub fn table2(task: InHandTask, object: LabObject) -> Option<Table2Cell> {
    use InHandTask::*;
    use LabObject::*;
    let (error_mean, error_sd, attempts) = match (task, object) {
        (Translate20mm, Cuboid) => (-1.0, 10.0, 10),
        (Translate20mm, Tumbler) => (0.2, 10.0, 11),
        (Translate20mm, Baseball) => (0.4, 13.0, 11),
        (Translate20mm, Ring) => (0.1, 11.0, 10),
        (Rotate30, Cuboid) => (8.7, 3.8, 11),
        (Rotate30, Tumbler) => (-0.5, 5.5, 12),
        (Rotate30, Baseball) => (-0.3, 11.0, 11),
        (Rotate30, Ring) => (-1.3, 4.7, 10),
        (Rotate45, Cuboid) => (5.6, 4.0, 12),
        (Rotate45, Tumbler) => (-0.5, 5.4, 13),
        (Rotate45, Baseball) => (-1.0, 5.0, 14),
        (Rotate45, Ring) => (0.7, 4.9, 11),
        (_, Glass) => return None,
    };
    Some(Table2Cell {
        error_mean,
        error_sd,
        attempts,
    })
}

/// The paper's replicates: successes per cell.
pub const PAPER_REPLICATES: u32 = 10;
