//! Section VII-A: a sequence of hand-wide attractors x⁽ᵐ⁾ → x⁽ᵐ⁺¹⁾, advanced when converged.

use crate::coordination::attractor_pair::AttractorPair;
use crate::error::{ControllerError, ensure_finite};
use crate::types::TaskVector;

/// When a segment counts as reached (checked for every non-inactive finger).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceTolerance {
    /// |αᵢ − z^d| below this.
    pub alpha: f64,
    /// ‖xᵢ − xᵢ^d‖ below this, metres.
    pub position: f64,
}

impl Default for ConvergenceTolerance {
    fn default() -> Self {
        Self {
            alpha: 0.02,
            position: 0.002,
        }
    }
}

/// Waypoints {xᵢ⁽ᵐ⁾}, m = 0..M, for N fingers; segment m is the pair (x⁽ᵐ⁾, x⁽ᵐ⁺¹⁾) with
/// desired relative distance z^d (0 = reach x⁽ᵐ⁺¹⁾). Built once per plan; stepping through it
/// does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct AttractorSequence<const N: usize> {
    segments: Vec<[AttractorPair; N]>,
    z_desired: f64,
    current: usize,
}

/// A plan has at least two hand-wide attractors and z^d ∈ [0, 1] (Eq. 3).
fn check_plan(waypoints: usize, z_desired: f64) -> Result<(), ControllerError> {
    if waypoints < 2 {
        return Err(ControllerError::InvalidParameter {
            name: "waypoints",
            reason: "need at least two hand-wide attractors",
        });
    }
    check_z_desired(z_desired)
}

/// z^d of Eq. 3 is finite and lies in [0, 1].
pub(crate) fn check_z_desired(z_desired: f64) -> Result<(), ControllerError> {
    ensure_finite(&[z_desired], "z^d")?;
    if !(0.0..=1.0).contains(&z_desired) {
        return Err(ControllerError::InvalidParameter {
            name: "z^d",
            reason: "must lie in [0, 1]",
        });
    }
    Ok(())
}

impl<const N: usize> AttractorSequence<N> {
    /// A sequence through `waypoints` (at least two) with z^d for every segment.
    pub fn new(waypoints: &[[TaskVector; N]], z_desired: f64) -> Result<Self, ControllerError> {
        check_plan(waypoints.len(), z_desired)?;
        let mut segments = Vec::with_capacity(waypoints.len() - 1);
        for w in waypoints.windows(2) {
            let mut seg = [AttractorPair::new(TaskVector::zeros(), TaskVector::zeros())?; N];
            for i in 0..N {
                seg[i] = AttractorPair::new(w[0][i], w[1][i])?;
            }
            segments.push(seg);
        }
        Ok(Self {
            segments,
            z_desired,
            current: 0,
        })
    }

    /// Replaces the waypoints and z^d in place and rewinds to the first segment. Validates
    /// everything before touching `self` (on error the old plan stays). Reuses the segment
    /// buffer: no allocation when `waypoints.len() - 1` fits the capacity the sequence was
    /// built with (a real-time loop builds its sequence once with its largest plan).
    pub fn assign(
        &mut self,
        waypoints: &[[TaskVector; N]],
        z_desired: f64,
    ) -> Result<(), ControllerError> {
        check_plan(waypoints.len(), z_desired)?;
        for w in waypoints {
            for x in w {
                ensure_finite(x.as_slice(), "attractor")?;
            }
        }
        self.segments.clear();
        for w in waypoints.windows(2) {
            let mut seg = [AttractorPair::new(TaskVector::zeros(), TaskVector::zeros())?; N];
            for i in 0..N {
                seg[i] = AttractorPair::new(w[0][i], w[1][i])?;
            }
            self.segments.push(seg);
        }
        self.z_desired = z_desired;
        self.current = 0;
        Ok(())
    }

    /// Segments the buffer holds without reallocating.
    pub fn capacity(&self) -> usize {
        self.segments.capacity()
    }

    /// One segment (x⁽¹⁾ → x⁽²⁾) with a given z^d.
    pub fn single(pairs: [AttractorPair; N], z_desired: f64) -> Result<Self, ControllerError> {
        let mut s = Self::new(&[[TaskVector::zeros(); N], [TaskVector::x(); N]], z_desired)?;
        s.segments[0] = pairs;
        Ok(s)
    }

    /// The active segment's pairs.
    pub fn pairs(&self) -> &[AttractorPair; N] {
        &self.segments[self.current]
    }

    /// z^d.
    pub fn z_desired(&self) -> f64 {
        self.z_desired
    }

    /// Index m of the active segment.
    pub fn segment_index(&self) -> usize {
        self.current
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.segments.len()
    }

    /// Always false (a sequence has at least one segment).
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Whether the last segment is active.
    pub fn is_last(&self) -> bool {
        self.current + 1 == self.segments.len()
    }

    /// Moves to the next segment if `converged` and there is one; returns whether it moved.
    pub fn advance_if(&mut self, converged: bool) -> bool {
        if converged && !self.is_last() {
            self.current += 1;
            true
        } else {
            false
        }
    }

    /// Back to the first segment.
    pub fn rewind(&mut self) {
        self.current = 0;
    }
}
