//! A task goal that starts at a stamp of the hand's clock (`TaskGoal.start_stamp_ns`): held
//! here until the first joint state stamped at or after it, so that the moment a goal takes
//! effect is the hand's, not the bus's (in lockstep the simulated time between two goals is
//! then exactly what the sender asked for, whatever the load). One goal deep: a later goal
//! replaces one that has not started.
//!
//! The joint state's path (which may run the cycle) only loads an atomic and, once the goal
//! is due, *tries* the lock: it never waits for the bus thread that holds a new goal.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use handsync_controller::PlanInput;

/// `due_ns` when no goal waits.
const NONE: u64 = u64::MAX;

/// The one goal waiting for its start stamp.
pub struct ScheduledGoal {
    /// The start stamp of the goal waiting; [`NONE`] when none.
    due_ns: AtomicU64,
    goal: Mutex<Option<PlanInput>>,
}

impl ScheduledGoal {
    pub fn new() -> ScheduledGoal {
        ScheduledGoal {
            due_ns: AtomicU64::new(NONE),
            goal: Mutex::new(None),
        }
    }

    /// Holds `plan` until the first state stamped at or after `start_ns` (replacing a goal
    /// not yet started); returns whether one was replaced.
    pub fn hold(&self, start_ns: u64, plan: PlanInput) -> bool {
        let Ok(mut g) = self.goal.lock() else {
            return false;
        };
        let replaced = g.replace(plan).is_some();
        self.due_ns.store(start_ns.min(NONE - 1), Ordering::Release);
        replaced
    }

    /// Gives back a goal taken by [`ScheduledGoal::take_due`] that could not start, due at
    /// `start_ns`, unless a newer goal arrived meanwhile (that one wins).
    pub fn put_back(&self, start_ns: u64, plan: PlanInput) {
        let Ok(mut g) = self.goal.try_lock() else {
            return;
        };
        if g.is_none() {
            *g = Some(plan);
            self.due_ns.store(start_ns.min(NONE - 1), Ordering::Release);
        }
    }

    /// On a joint state stamped `stamp_ns`: the goal now due, if any. Never waits: when the
    /// bus thread is holding a new goal at this moment, the next state takes it.
    pub fn take_due(&self, stamp_ns: u64) -> Option<PlanInput> {
        if stamp_ns < self.due_ns.load(Ordering::Acquire) {
            return None;
        }
        let mut g = self.goal.try_lock().ok()?;
        let plan = g.take();
        self.due_ns.store(NONE, Ordering::Release);
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_controller::FingerRole;

    fn plan(generation: u64) -> PlanInput {
        let w = [[[0.01, 0.0, 0.1]; 4], [[0.02, 0.0, 0.1]; 4]];
        PlanInput::new(generation, &w, [FingerRole::Coupled; 4], 0.0).expect("plan")
    }

    #[test]
    fn a_goal_starts_at_the_first_state_at_or_after_its_stamp() {
        let s = ScheduledGoal::new();
        assert!(s.take_due(5).is_none(), "nothing held");
        assert!(!s.hold(1_000, plan(1)));
        assert!(s.take_due(999).is_none());
        assert_eq!(s.take_due(1_000).map(|p| p.generation), Some(1));
        assert!(s.take_due(2_000).is_none(), "taken once");
    }

    #[test]
    fn a_later_goal_replaces_one_not_started() {
        let s = ScheduledGoal::new();
        s.hold(1_000, plan(1));
        assert!(s.hold(3_000, plan(2)));
        assert!(
            s.take_due(1_500).is_none(),
            "the first goal's start no longer counts"
        );
        assert_eq!(s.take_due(3_000).map(|p| p.generation), Some(2));
    }

    #[test]
    fn a_goal_put_back_waits_unless_a_newer_one_came() {
        let s = ScheduledGoal::new();
        s.hold(10, plan(1));
        let taken = s.take_due(10).expect("due");
        s.put_back(11, taken);
        assert_eq!(s.take_due(11).map(|p| p.generation), Some(1));
        s.hold(20, plan(2));
        let taken = s.take_due(20).expect("due");
        s.hold(30, plan(3));
        s.put_back(21, taken);
        assert!(s.take_due(25).is_none(), "the newer goal's start stands");
        assert_eq!(s.take_due(30).map(|p| p.generation), Some(3));
    }

    #[test]
    fn a_goal_already_due_starts_at_the_next_state() {
        let s = ScheduledGoal::new();
        s.hold(0, plan(7));
        assert_eq!(s.take_due(0).map(|p| p.generation), Some(7));
    }
}
