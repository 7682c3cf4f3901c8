//! The bus-thread check of every grasp plan and task goal before it reaches the loop: its
//! attractors fitted into the fingers' workspace boxes (`HandWorkspace::fit`), counting the
//! ones projected onto a box.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use handsync_controller::{HandWorkspace, PlanInput};

/// Shared by the plan and goal subscriptions; clones count into the same total.
#[derive(Debug, Clone)]
pub struct PlanFit {
    workspace: HandWorkspace,
    clamp: f64,
    projected: Arc<AtomicU64>,
}

impl PlanFit {
    /// Attractors up to `clamp` (m) outside a box are projected, farther ones refuse the plan.
    pub fn new(workspace: HandWorkspace, clamp: f64) -> PlanFit {
        PlanFit {
            workspace,
            clamp,
            projected: Arc::new(AtomicU64::new(0)),
        }
    }

    /// The plan, fitted; or why it is refused.
    pub fn apply(&self, mut plan: PlanInput) -> Result<PlanInput, String> {
        let n = self.workspace.fit(&mut plan, self.clamp)?;
        self.projected.fetch_add(n as u64, Ordering::Relaxed);
        Ok(plan)
    }

    /// Attractors projected onto a box so far.
    pub fn projected(&self) -> u64 {
        self.projected.load(Ordering::Relaxed)
    }
}
