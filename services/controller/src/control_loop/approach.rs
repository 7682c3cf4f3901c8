//! The built-in grasp approach, used when no grasp plan or task goal has arrived, so that the
//! demo works from the simulated plant alone.
//!
//! At start, for each finger i:
//! * x⁽¹⁾ᵢ = the fingertip position measured at start (so αᵢ = 1 at t = 0, Eq. 7);
//! * x⁽²⁾ᵢ = a point *inside* the object: the object's centre c (palm frame) moved `depth`
//!   metres towards the finger's start, c + depth · (x⁽¹⁾ᵢ − c)/‖x⁽¹⁾ᵢ − c‖.
//!   It lies inside any object whose half-extent along that line exceeds `depth`, so the
//!   fingertip meets the surface before reaching x⁽²⁾ and keeps pressing on it;
//! * z^d = 0, i.e. x^d = x⁽²⁾ (Eq. 3: x^d = x⁽²⁾ − z^d (x⁽²⁾ − x⁽¹⁾)): every finger travels
//!   the whole way to contact; with all fingers coupled (Eq. 9–10) they arrive together, each
//!   αᵢ decreasing from 1 in step with z^c.

use crate::coordination::coupled_ds::FingerRole;
use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::types::{FINGERS, TaskVector};

use super::samples::PlanInput;

/// Default depth of x⁽²⁾ inside the object, m (the cuboid scene's half-extents exceed it).
pub const DEFAULT_APPROACH_DEPTH: f64 = 0.01;

/// The approach plan from the fingertips at start to points inside the object at `center`.
pub fn approach_plan(
    generation: u64,
    fingertips: &[TaskVector; FINGERS],
    center: &[f64; 3],
    depth: f64,
) -> Result<PlanInput, ControllerError> {
    ensure_finite(center, "object position")?;
    ensure_positive(depth, "approach depth")?;
    let c = TaskVector::new(center[0], center[1], center[2]);
    let mut start = [[0.0; 3]; FINGERS];
    let mut end = [[0.0; 3]; FINGERS];
    for i in 0..FINGERS {
        let x1 = fingertips[i];
        ensure_finite(x1.as_slice(), "fingertip position")?;
        let away = x1 - c;
        let n = away.norm();
        let x2 = if n > depth {
            c + away * (depth / n)
        } else {
            x1
        };
        start[i] = [x1[0], x1[1], x1[2]];
        end[i] = [x2[0], x2[1], x2[2]];
    }
    PlanInput::new(
        generation,
        &[start, end],
        [FingerRole::Coupled; FINGERS],
        0.0,
    )
}
