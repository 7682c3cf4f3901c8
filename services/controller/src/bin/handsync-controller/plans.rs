//! The bus side of the loop's plan slot: grasp plans and task goals converted, fitted to the
//! workspace and completed by the library's `PlanFeed` (which also hands the loop the built-in
//! approach until a plan arrives). Runs on zenoh's callback threads; the lock here is never
//! taken by the loop. The joint state reaches the feed through a wait-free slot of its own:
//! the state's path (which may run the cycle) only ever *tries* the feed's lock, and a state
//! it could not hand over directly is still the one the next plan is completed from. A task
//! goal with a start stamp waits in [`ScheduledGoal`] until the first state at or after it.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use handsync_bus::{SlotReader, SlotWriter, latest_slot};
use handsync_controller::{ControllerError, HandFinger, PlanFeed, PlanInput, StateSample};
use handsync_proto::v1 as pb;

use crate::convert;
use crate::plan_fit::PlanFit;
use crate::repeat_log::RepeatLog;
use crate::scheduled_goal::ScheduledGoal;

/// Everything that writes the loop's plan slot.
pub struct Plans {
    feed: Mutex<Feed>,
    /// The latest joint state, for the feed (only the joint-state callback locks it).
    state_in: Mutex<SlotWriter<StateSample>>,
    /// A plan is in the slot: from then on the feed has nothing to hand over on a joint
    /// state, and the state's path no longer tries its lock.
    planned: AtomicBool,
    generation: AtomicU64,
    /// A task goal waiting for its start stamp.
    scheduled: ScheduledGoal,
    /// The stamp of the latest joint state (the hand's clock), ns.
    last_stamp_ns: AtomicU64,
    fit: PlanFit,
    grasp_log: RepeatLog,
    goal_log: RepeatLog,
    approach_log: RepeatLog,
}

/// The feed, the plan slot it writes and the latest joint state it reads.
struct Feed {
    feed: PlanFeed<HandFinger>,
    slot: SlotWriter<PlanInput>,
    state: SlotReader<StateSample>,
}

impl Feed {
    /// The feed brought up to the latest joint state.
    fn current(&mut self) -> &mut PlanFeed<HandFinger> {
        let (state, _) = self.state.read();
        self.feed.set_state(&state);
        &mut self.feed
    }
}

impl Plans {
    pub fn new(feed: PlanFeed<HandFinger>, slot: SlotWriter<PlanInput>, fit: PlanFit) -> Plans {
        let (state_w, state) = latest_slot(StateSample::NONE);
        Plans {
            feed: Mutex::new(Feed { feed, slot, state }),
            state_in: Mutex::new(state_w),
            planned: AtomicBool::new(false),
            generation: AtomicU64::new(0),
            scheduled: ScheduledGoal::new(),
            last_stamp_ns: AtomicU64::new(0),
            fit,
            grasp_log: RepeatLog::new("grasp plan"),
            goal_log: RepeatLog::new("task goal"),
            approach_log: RepeatLog::new("built-in approach"),
        }
    }

    /// A joint state (before the loop sees it, so that the built-in approach starts from it).
    /// On the state's own path, which may run the cycle: the feed is skipped, never waited
    /// for, while a plan is being written.
    pub fn on_state(&self, state: &StateSample) {
        if let Ok(mut w) = self.state_in.lock() {
            w.write(*state);
        }
        self.last_stamp_ns.store(state.stamp_ns, Ordering::Release);
        if let Some(goal) = self.scheduled.take_due(state.stamp_ns) {
            // The feed is busy on a bus thread: the goal starts at the next state instead.
            if !self.try_write(&goal) {
                self.scheduled.put_back(state.stamp_ns, goal);
            }
            return;
        }
        if self.planned.load(Ordering::Acquire) {
            return;
        }
        if let Ok(mut g) = self.feed.try_lock() {
            let approach = g.feed.on_state(state);
            self.hand_over(&mut g, approach);
        }
    }

    /// An object state.
    pub fn on_object(&self, m: &pb::ObjectState) {
        let Some(object) = convert::object_sample(m) else {
            return;
        };
        if let Ok(mut g) = self.feed.lock() {
            let approach = g.current().on_object(&object);
            self.hand_over(&mut g, approach);
        }
    }

    /// A grasp plan from the grasp service.
    pub fn on_grasp_plan(&self, m: &pb::GraspPlan) {
        let g = self.next_generation();
        match convert::grasp_plan(m, g).and_then(|p| self.fit.apply(p)) {
            Ok(p) => {
                self.write(&p);
                tracing::debug!(generation = g, "grasp plan applied");
            }
            Err(why) => {
                self.grasp_log.record(&why);
            }
        }
    }

    /// A task goal: applied now, or held until its start stamp.
    pub fn on_task_goal(&self, m: &pb::TaskGoal) {
        let g = self.next_generation();
        match convert::task_goal(m, g).and_then(|p| self.fit.apply(p)) {
            Ok(p) if m.start_stamp_ns > 0 => {
                let now = self.last_stamp_ns.load(Ordering::Acquire);
                if m.start_stamp_ns <= now {
                    let late_ms = (now - m.start_stamp_ns) as f64 * 1e-6;
                    tracing::warn!(generation = g, name = %m.name, late_ms, "task goal arrived after its start stamp: it starts at the next state");
                }
                let replaced = self.scheduled.hold(m.start_stamp_ns, p);
                tracing::info!(generation = g, name = %m.name, start_stamp_ns = m.start_stamp_ns, replaced, "task goal held until its start stamp");
            }
            Ok(p) => {
                self.write(&p);
                tracing::info!(generation = g, name = %m.name, "task goal applied");
            }
            Err(why) => {
                self.goal_log.record(&why);
            }
        }
    }

    /// Attractors projected onto the workspace so far.
    pub fn projected(&self) -> u64 {
        self.fit.projected()
    }

    fn next_generation(&self) -> u64 {
        self.generation.fetch_add(1, Ordering::Relaxed) + 1
    }

    fn write(&self, plan: &PlanInput) {
        if let Ok(mut g) = self.feed.lock() {
            let plan = g.current().on_plan(plan);
            self.hand_over(&mut g, Ok(Some(plan)));
        }
    }

    /// [`Plans::write`] on the state's path: never waits for the feed; false when it is busy.
    fn try_write(&self, plan: &PlanInput) -> bool {
        let Ok(mut g) = self.feed.try_lock() else {
            return false;
        };
        let plan = g.current().on_plan(plan);
        self.hand_over(&mut g, Ok(Some(plan)));
        true
    }

    /// Writes the feed's plan, if it has one, into the loop's slot; logs why it has none.
    fn hand_over(&self, f: &mut Feed, plan: Result<Option<PlanInput>, ControllerError>) {
        match plan {
            Ok(Some(plan)) => {
                f.slot.write(plan);
                self.planned.store(true, Ordering::Release);
            }
            Ok(None) => {}
            Err(why) => {
                self.approach_log.record(&why.to_string());
            }
        }
    }
}
