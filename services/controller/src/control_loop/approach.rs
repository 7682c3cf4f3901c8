//! The built-in grasp approach, the plan [`crate::PlanFeed`] hands the loop when no grasp plan
//! or task goal has arrived, so that the demo works from the simulated plant alone.
//!
//! At start, for each finger i:
//! * x⁽¹⁾ᵢ = the fingertip position measured at start (so αᵢ = 1 at t = 0, Eq. 7), for the
//!   index, middle and ring;
//! * x⁽²⁾ᵢ = a point *inside* the object, on the finger's own side of it: the object's centre
//!   c (palm frame) shifted along the hand's spread axis ŷ (the palm's y, across the fingers)
//!   by [`SPREAD_KEPT`]ᵢ of the finger's own offset, cᵢ = c + sᵢ ((x⁽¹⁾ᵢ − c)·ŷ) ŷ, then moved
//!   `depth` metres towards the finger's start: x⁽²⁾ᵢ = cᵢ + depth · (x⁽¹⁾ᵢ − cᵢ)/‖x⁽¹⁾ᵢ − cᵢ‖.
//!   It lies inside any object whose extent around cᵢ exceeds `depth`, so the fingertip meets
//!   the surface before reaching x⁽²⁾ and keeps pressing on it. Keeping the spread matters:
//!   with every x⁽²⁾ᵢ at the centre (s = 0) the index, middle and ring tips closed onto each
//!   other — in handsync-sim's cuboid grasp the index pressed ≈ 10.5 N on the middle tip and
//!   0.25 N on the object, and no force closure could be planned from those contacts;
//! * the thumb's x⁽¹⁾ is not where it starts but a point [`THUMB_STANDOFF`] back from its
//!   x⁽²⁾ along the line that opposes the fingers (from the centroid of their x⁽²⁾ through
//!   the thumb's): x⁽¹⁾_th = x⁽²⁾_th − d â, â = (x̄⁽²⁾_fingers − x⁽²⁾_th)/‖·‖. Eq. 6 first
//!   brings the thumb onto that line (its z is clamped at 1 while α_th > 1, and through
//!   Eq. 10 it holds the others back), then along it, so it meets the object face-on,
//!   opposite the fingers: the paper's use of the x⁽¹⁾ → x⁽²⁾ line "to ensure that the
//!   fingertips approach the object in the correct direction" (Section IV-B3). Aimed straight from its start at
//!   the object, the thumb of the simulated hand met the cuboid on an edge (its contact
//!   normal turning 45° before it slid off) and the grasp was lost in some runs;
//! * z^d = 0, i.e. x^d = x⁽²⁾ (Eq. 3: x^d = x⁽²⁾ − z^d (x⁽²⁾ − x⁽¹⁾)): every finger travels
//!   the whole way to contact; with all fingers coupled (Eq. 9–10) they arrive together, each
//!   αᵢ decreasing from 1 in step with z^c.

use crate::coordination::coupled_ds::FingerRole;
use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::types::{FINGERS, TaskVector};

use super::samples::{PlanInput, PlanSource};

/// Default depth of x⁽²⁾ inside the object, m (the cuboid scene's half-extents exceed it).
pub const DEFAULT_APPROACH_DEPTH: f64 = 0.01;

/// The share sᵢ of each fingertip's offset along the spread axis that its x⁽²⁾ keeps, in the
/// controller's finger order (index, middle, ring, thumb). The Allegro's fingers are 45 mm
/// apart and its tips 24 mm wide: 0.7 leaves the index, middle and ring targets 31 mm apart,
/// and the outer ones within the cuboid (±45 mm), the baseball (r 36.6 mm) and the cylinders
/// (±50 mm) of the simulated scenes. The thumb opposes the three and aims at the centre.
pub const SPREAD_KEPT: [f64; FINGERS] = [0.7, 0.7, 0.7, 0.0];

/// How far back from its x⁽²⁾ the thumb's approach line starts, m (see the module docs): x⁽²⁾
/// lies the approach depth inside the surface, so the line starts ≈ 55 mm outside it. In the
/// cuboid demo the thumb then touches at α ≈ 0.5, with the others (α 0.46–0.50 measured);
/// with 40 mm it touched at α 0.73 and the coupled fingers stalled short of the cuboid.
pub const THUMB_STANDOFF: f64 = 0.065;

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
    let spread_axis = TaskVector::y();
    let mut start = [[0.0; 3]; FINGERS];
    let mut end = [[0.0; 3]; FINGERS];
    for i in 0..FINGERS {
        let x1 = fingertips[i];
        ensure_finite(x1.as_slice(), "fingertip position")?;
        let ci = c + spread_axis * (SPREAD_KEPT[i] * (x1 - c).dot(&spread_axis));
        let away = x1 - ci;
        let n = away.norm();
        let x2 = if n > depth {
            ci + away * (depth / n)
        } else {
            x1
        };
        start[i] = [x1[0], x1[1], x1[2]];
        end[i] = [x2[0], x2[1], x2[2]];
    }
    let thumb = FINGERS - 1;
    let point = |p: &[f64; 3]| TaskVector::new(p[0], p[1], p[2]);
    let x2 = point(&end[thumb]);
    let centroid = (0..thumb).map(|i| point(&end[i])).sum::<TaskVector>() / thumb as f64;
    let toward = centroid - x2;
    if toward.norm() > 1e-9 && (point(&start[thumb]) - x2).norm() > THUMB_STANDOFF {
        let x1 = x2 - toward * (THUMB_STANDOFF / toward.norm());
        start[thumb] = [x1[0], x1[1], x1[2]];
    }
    let mut plan = PlanInput::new(
        generation,
        &[start, end],
        [FingerRole::Coupled; FINGERS],
        0.0,
    )?;
    plan.source = PlanSource::BuiltInApproach;
    Ok(plan)
}
