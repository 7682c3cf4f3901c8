//! Section IV-C and Algorithm 1 steps 2–6: coupled DSs (Eq. 9) of n_f fingertips.

use crate::coordination::attractor_pair::AttractorPair;
use crate::coordination::intermediate_ds::IntermediateDs;
use crate::coordination::task_space_ds::TaskSpaceDs;
use crate::types::TaskVector;

/// What a finger does in the coordination (set by the grasp/manipulation plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum FingerRole {
    /// Coupled through z^c (Eq. 9–10): it waits for, and is waited for by, the others.
    #[default]
    Coupled,
    /// Exempt from coupling: follows its own DS (Eq. 8) towards z^d and is left out of Eq. 10.
    Independent,
    /// Not controlled by the DS: ẋ^d = 0, left out of Eq. 10.
    Inactive,
}

/// The per-finger result of one coordination step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerCoordination {
    /// Eq. 7: measured relative distance αᵢ.
    pub alpha: f64,
    /// Eq. 5 evaluated at αᵢ: żᵢ = g(αᵢ, z^c) (z^d for an independent finger).
    pub z_dot: f64,
    /// Algorithm 1 step 5: zᵢ = max(0, min(1, żᵢ δ + αᵢ)).
    pub z: f64,
    /// Eq. 4: intermediate target xᵢ* at zᵢ.
    pub x_star: TaskVector,
    /// Eq. 3: desired position xᵢ^d at z^d.
    pub x_desired: TaskVector,
    /// Eq. 6: desired fingertip velocity ẋᵢ^d.
    pub x_dot_desired: TaskVector,
}

impl Default for FingerCoordination {
    fn default() -> Self {
        Self {
            alpha: 0.0,
            z_dot: 0.0,
            z: 0.0,
            x_star: TaskVector::zeros(),
            x_desired: TaskVector::zeros(),
            x_dot_desired: TaskVector::zeros(),
        }
    }
}

/// The result of one coordination step for all fingers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coordination<const N: usize> {
    /// Eq. 10: the coupling variable z^c (z^d when no finger is coupled).
    pub z_coupling: f64,
    /// Per finger.
    pub fingers: [FingerCoordination; N],
}

impl<const N: usize> Default for Coordination<N> {
    fn default() -> Self {
        Self {
            z_coupling: 0.0,
            fingers: [FingerCoordination::default(); N],
        }
    }
}

/// Eq. 9–10 with Algorithm 1's clamping, for N fingertips.
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias("Eq. 8", "Eq. 9"))]
pub struct CoupledDs<const N: usize> {
    intermediate: IntermediateDs,
    task_space: TaskSpaceDs,
    roles: [FingerRole; N],
}

impl<const N: usize> Default for CoupledDs<N> {
    fn default() -> Self {
        Self::new(IntermediateDs::default(), TaskSpaceDs::default())
    }
}

impl<const N: usize> CoupledDs<N> {
    /// All fingers coupled.
    pub fn new(intermediate: IntermediateDs, task_space: TaskSpaceDs) -> Self {
        Self {
            intermediate,
            task_space,
            roles: [FingerRole::Coupled; N],
        }
    }

    /// Sets the fingers' roles.
    pub fn set_roles(&mut self, roles: [FingerRole; N]) {
        self.roles = roles;
    }

    /// The fingers' roles.
    pub fn roles(&self) -> &[FingerRole; N] {
        &self.roles
    }

    /// Eq. 5's parameters.
    pub fn intermediate_ds(&self) -> &IntermediateDs {
        &self.intermediate
    }

    /// Eq. 6's parameters.
    pub fn task_space_ds(&self) -> &TaskSpaceDs {
        &self.task_space
    }

    /// Algorithm 1 steps 2–6 for all fingers at once: positions `x`, attractor `pairs`, desired
    /// relative distance `z_desired`, time step `delta` (δ of Remark 1).
    pub fn step(
        &self,
        pairs: &[AttractorPair; N],
        z_desired: f64,
        x: &[TaskVector; N],
        delta: f64,
        out: &mut Coordination<N>,
    ) {
        // Step 2: αᵢ ← Eq. 7.
        for i in 0..N {
            out.fingers[i].alpha = pairs[i].relative_distance(&x[i]);
        }
        // Step 3: z^c ← Eq. 10 over the coupled fingers.
        let mut sum = 0.0;
        let mut n_coupled = 0usize;
        for i in 0..N {
            if self.roles[i] == FingerRole::Coupled {
                sum += out.fingers[i].alpha;
                n_coupled += 1;
            }
        }
        let z_c = (z_desired + sum) / (n_coupled as f64 + 1.0);
        out.z_coupling = z_c;
        for i in 0..N {
            let fc = &mut out.fingers[i];
            fc.x_desired = pairs[i].target_point(z_desired);
            let attract = match self.roles[i] {
                FingerRole::Coupled => z_c,
                FingerRole::Independent => z_desired,
                FingerRole::Inactive => {
                    fc.z_dot = 0.0;
                    fc.z = fc.alpha.clamp(0.0, 1.0);
                    fc.x_star = pairs[i].target_point(fc.z);
                    fc.x_dot_desired = TaskVector::zeros();
                    continue;
                }
            };
            // Step 4: żᵢ ← Eq. 5 at (αᵢ, z^c).
            fc.z_dot = self.intermediate.velocity(fc.alpha, attract);
            // Step 5: zᵢ ← max(0, min(1, żᵢ δ + αᵢ)).
            fc.z = (fc.z_dot * delta + fc.alpha).clamp(0.0, 1.0);
            fc.x_star = pairs[i].target_point(fc.z);
            // Step 6: ẋᵢ^d ← Eq. 6.
            fc.x_dot_desired = self.task_space.velocity(&pairs[i], &x[i], fc.z, fc.z_dot);
        }
    }
}
