//! The service's cycle with no bus: modes (IDLE → ACTIVE → SAFE_STOP → ACTIVE), the answered
//! sequence, plans applied in place, the plan feed (the built-in approach, fingers absent from
//! a grasp plan) and the approach's geometry, deadline accounting.

mod common;

use common::chain::SpatialChain;
use handsync_controller::{
    AdaptiveFinger, CommandOut, ControlLoop, CoupledDs, CycleTiming, FingerKinematics, FingerRole,
    HandConfig, HandController, IkPath, JointVector, LoopConfig, LoopIo, LoopMode, LoopTelemetry,
    NoGravity, ObjectSample, PlanFeed, PlanInput, PlanSource, SPREAD_KEPT, StateSample,
    THUMB_STANDOFF, TaskVector, Trigger, Watchdog, approach_plan,
};

/// The loop's slots, with the plan slot written through a [`PlanFeed`] as the service does.
struct FakeIo {
    feed: PlanFeed<SpatialChain>,
    state: Option<StateSample>,
    fresh: bool,
    plan: Option<PlanInput>,
    commands: Vec<CommandOut>,
    telemetry: Option<LoopTelemetry>,
}

impl Default for FakeIo {
    fn default() -> Self {
        FakeIo {
            feed: PlanFeed::new(SpatialChain::hand(), 0.01).unwrap(),
            state: None,
            fresh: false,
            plan: None,
            commands: Vec::new(),
            telemetry: None,
        }
    }
}

impl FakeIo {
    /// A joint state arrives: the feed sees it first (the service's state callback).
    fn deliver(&mut self, s: StateSample) {
        if let Some(p) = self.feed.on_state(&s).unwrap() {
            self.plan = Some(p);
        }
        self.state = Some(s);
        self.fresh = true;
    }
    /// An object position arrives.
    fn object(&mut self, o: ObjectSample) {
        if let Some(p) = self.feed.on_object(&o).unwrap() {
            self.plan = Some(p);
        }
    }
    /// A plan arrives from the bus.
    fn send(&mut self, p: PlanInput) {
        self.plan = Some(self.feed.on_plan(&p));
    }
}

impl LoopIo for FakeIo {
    fn read_state(&mut self) -> (StateSample, bool) {
        let f = std::mem::take(&mut self.fresh);
        (self.state.unwrap_or(StateSample::NONE), f)
    }
    fn read_plan(&mut self) -> PlanInput {
        self.plan.unwrap_or(PlanInput::NONE)
    }
    fn write_command(&mut self, c: &CommandOut) {
        self.commands.push(*c);
    }
    fn write_telemetry(&mut self, t: &LoopTelemetry) {
        self.telemetry = Some(*t);
    }
}

const PERIOD: u64 = 1_000_000;

fn make_loop(trigger: Trigger) -> ControlLoop<SpatialChain, AdaptiveFinger, NoGravity> {
    let fingers = std::array::from_fn(|_| {
        AdaptiveFinger::with_defaults(IkPath::PseudoInverse(Default::default())).unwrap()
    });
    let hand = HandController::new(
        SpatialChain::hand(),
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .unwrap();
    ControlLoop::new(
        hand,
        LoopConfig {
            period_ns: PERIOD,
            stale_periods: 5,
            trigger,
        },
    )
    .unwrap()
}

fn q0() -> [f64; 16] {
    let mut q = [0.0; 16];
    for i in 0..4 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.3, 0.3, 0.3]);
    }
    q
}

fn sample(seq: u64, arrival: u64, qd: f64) -> StateSample {
    StateSample::new(&q0(), &[qd; 16], seq, seq * PERIOD, arrival).unwrap()
}

#[test]
fn modes_follow_state_freshness() {
    let mut l = make_loop(Trigger::State);
    let mut io = FakeIo::default();
    let clock_at = |t: u64| move || t;
    // No state ever: IDLE, zero torque, nothing answered.
    l.cycle(0, &clock_at(0), &mut io);
    let c = io.commands.last().unwrap();
    assert_eq!((c.mode, c.state_sequence), (LoopMode::Idle, 0));
    assert!(c.torque.iter().all(|t| *t == 0.0));
    // State but no plan and no object: still IDLE, answering the state.
    io.deliver(sample(1, PERIOD, 0.0));
    l.cycle(PERIOD, &clock_at(PERIOD), &mut io);
    assert_eq!(io.commands.last().unwrap().mode, LoopMode::Idle);
    assert_eq!(io.commands.last().unwrap().state_sequence, 1);
    // Object known: the built-in approach starts, ACTIVE.
    let chains = SpatialChain::hand();
    let mut centre = TaskVector::zeros();
    for (i, ch) in chains.iter().enumerate() {
        centre += ch.position(&JointVector::from_column_slice(&q0()[i * 4..i * 4 + 4])) / 4.0;
    }
    io.object(ObjectSample {
        position: [centre[0], centre[1], centre[2]],
        valid: true,
    });
    for k in 2..50u64 {
        io.deliver(sample(k, k * PERIOD, 0.0));
        l.cycle(k * PERIOD, &clock_at(k * PERIOD), &mut io);
        let c = io.commands.last().unwrap();
        assert_eq!((c.mode, c.state_sequence), (LoopMode::Active, k));
    }
    let t = io.telemetry.unwrap();
    assert_eq!(t.plan_source, PlanSource::BuiltInApproach);
    // A timeout without a new state, not yet stale: no command, still ACTIVE.
    let n = io.commands.len();
    l.cycle(50 * PERIOD, &clock_at(50 * PERIOD), &mut io);
    assert_eq!(io.commands.len(), n);
    // Last state at 49 ms with q̇ = 0.2; at 49 + 6 ms it is older than 5 periods: SAFE_STOP,
    // zero torque (damping that stale q̇ would be a constant torque nothing justifies).
    io.state = Some(sample(49, 49 * PERIOD, 0.2));
    let now = 55 * PERIOD + 1;
    l.cycle(now, &clock_at(now), &mut io);
    let c = io.commands.last().unwrap();
    assert_eq!(c.mode, LoopMode::SafeStop);
    assert_eq!(c.torque, [0.0; 16]);
    assert!(io.telemetry.unwrap().hand.safe_stop);
    assert_eq!(io.telemetry.unwrap().stale_events, 1);
    // Fresh again: ACTIVE.
    io.deliver(sample(60, 60 * PERIOD, 0.0));
    l.cycle(60 * PERIOD, &clock_at(60 * PERIOD), &mut io);
    assert_eq!(io.commands.last().unwrap().mode, LoopMode::Active);
    assert_eq!(io.telemetry.unwrap().stale_events, 1);
}

#[test]
fn bus_plan_is_applied_once_in_place() {
    let mut l = make_loop(Trigger::Timer);
    let mut io = FakeIo::default();
    let a = [[0.1, 0.0, 0.0]; 4];
    let b = [[0.1, 0.0, 0.05]; 4];
    let roles = [
        FingerRole::Coupled,
        FingerRole::Coupled,
        FingerRole::Independent,
        FingerRole::Inactive,
    ];
    io.plan = Some(PlanInput::new(7, &[a, b, a], roles, 0.25).unwrap());
    io.state = Some(sample(1, 0, 0.0));
    io.fresh = true;
    let capacity = l.hand().plan().unwrap().capacity();
    l.cycle(0, &|| 0, &mut io);
    let plan = l.hand().plan().unwrap();
    assert_eq!(plan.len(), 2);
    assert_eq!(plan.z_desired(), 0.25);
    assert_eq!(plan.capacity(), capacity, "assigned in place");
    let t = io.telemetry.unwrap();
    assert_eq!(t.plan_source, PlanSource::Bus);
    assert_eq!(t.roles, roles);
    assert_eq!(t.mode, LoopMode::Active);
    // Timer trigger steps every cycle even without a fresh state.
    l.cycle(PERIOD, &|| PERIOD, &mut io);
    assert_eq!(io.telemetry.unwrap().steps, 2);
}

#[test]
fn approach_targets_lie_inside_the_object_towards_each_finger() {
    let tips = [
        TaskVector::new(0.05, 0.0, 0.0),
        TaskVector::new(0.0, 0.05, 0.0),
        TaskVector::new(0.0, 0.0, 0.05),
        // Farther from its target than THUMB_STANDOFF.
        TaskVector::new(-0.06, 0.04, 0.08),
    ];
    let c = [0.0, 0.0, 0.0];
    let p = approach_plan(1, &tips, &c, 0.01).unwrap();
    assert_eq!(p.count, 2);
    assert_eq!(p.z_desired, 0.0, "z^d = 0: x^d = x(2)");
    for i in 0..4 {
        let x1 = TaskVector::from(p.waypoints[0][i]);
        let x2 = TaskVector::from(p.waypoints[1][i]);
        if i < 3 {
            assert_eq!(x1, tips[i]);
        }
        // The finger's own centre: the object's, shifted by SPREAD_KEPT of its offset along y.
        let ci = TaskVector::new(0.0, SPREAD_KEPT[i] * tips[i].y, 0.0);
        assert!(
            ((x2 - ci).norm() - 0.01).abs() < 1e-12,
            "x(2) 1 cm from the finger's centre"
        );
        assert!((x2 - ci).dot(&(tips[i] - ci)) > 0.0, "on the finger's side");
    }
    // The thumb starts its line THUMB_STANDOFF back from x(2), opposite the fingers' centroid.
    let x2 = |i: usize| TaskVector::from(p.waypoints[1][i]);
    let centroid = (x2(0) + x2(1) + x2(2)) / 3.0;
    let line = x2(3) - TaskVector::from(p.waypoints[0][3]);
    assert!((line.norm() - THUMB_STANDOFF).abs() < 1e-12);
    assert!(line.normalize().dot(&(centroid - x2(3)).normalize()) > 1.0 - 1e-12);
    assert!(approach_plan(1, &tips, &[f64::NAN, 0.0, 0.0], 0.01).is_err());
}

/// A thumb already within the standoff of its target keeps its own start as x(1).
#[test]
fn a_thumb_near_its_target_starts_where_it_is() {
    let tips = [
        TaskVector::new(0.06, -0.045, 0.1),
        TaskVector::new(0.06, 0.0, 0.1),
        TaskVector::new(0.06, 0.045, 0.1),
        TaskVector::new(0.05, 0.0, 0.02),
    ];
    let p = approach_plan(1, &tips, &[0.05, 0.0, 0.035], 0.01).unwrap();
    assert_eq!(TaskVector::from(p.waypoints[0][3]), tips[3]);
}

/// Fingers side by side (the index, middle and ring of the Allegro, 45 mm apart along the
/// palm's y) keep most of their spread: their targets do not close onto each other.
#[test]
fn approach_keeps_the_fingers_spread() {
    let tips = [
        TaskVector::new(0.06, -0.045, 0.1),
        TaskVector::new(0.06, 0.0, 0.1),
        TaskVector::new(0.06, 0.045, 0.1),
        TaskVector::new(0.09, -0.03, 0.0),
    ];
    let c = [0.04, 0.0, 0.035];
    let p = approach_plan(1, &tips, &c, 0.01).unwrap();
    let y = |i: usize| p.waypoints[1][i][1];
    for (i, spread) in SPREAD_KEPT.iter().enumerate().take(2) {
        let gap = y(i + 1) - y(i);
        // SPREAD_KEPT of the 45 mm, plus up to the approach depth along the line to the finger.
        let kept = spread * 0.045;
        assert!(
            gap >= kept - 1e-12 && gap <= kept + 0.01,
            "fingers {i}, {} stay {gap} m apart",
            i + 1
        );
    }
}

#[test]
fn bad_samples_and_plans_are_rejected() {
    assert!(StateSample::new(&[0.0; 15], &[0.0; 16], 1, 0, 0).is_err());
    let mut q = [0.0; 16];
    q[3] = f64::NAN;
    assert!(StateSample::new(&q, &[0.0; 16], 1, 0, 0).is_err());
    assert!(StateSample::new(&[0.0; 16], &[0.0; 16], 0, 0, 0).is_err());
    let w = [[0.0; 3]; 4];
    assert!(PlanInput::new(1, &[w], [FingerRole::Coupled; 4], 0.0).is_err());
    assert!(PlanInput::new(1, &[w, w], [FingerRole::Coupled; 4], 1.5).is_err());
    assert!(PlanInput::new(0, &[w, w], [FingerRole::Coupled; 4], 0.0).is_err());
    assert!(PlanInput::new(1, &[w; 9], [FingerRole::Coupled; 4], 0.0).is_err());
}

#[test]
fn deadline_and_watchdog_accounting() {
    let mut t = CycleTiming::new(1000);
    assert!(!t.record(0, 10, 900));
    assert!(t.record(1000, 1100, 2100), "ends after release + period");
    assert_eq!(t.last_jitter_ns(), 90);
    assert_eq!(t.deadline_misses(), 1);
    let w = Watchdog::new(1000, 5);
    assert!(!w.is_stale(0, 5000));
    assert!(w.is_stale(0, 5001));
}

#[test]
fn jitter_histogram_quantiles() {
    let mut h = handsync_controller::JitterHistogram::default();
    assert_eq!(h.quantile_us(0.5), None);
    for k in 0..1000u64 {
        h.record(k * 10); // 0 .. 9.99 µs
    }
    h.record(50_000_000); // 50 ms: the open last bucket
    assert_eq!(h.total(), 1001);
    assert_eq!(h.quantile_us(0.5), Some(6));
    assert_eq!(
        h.quantile_us(1.0),
        Some(handsync_controller::JITTER_BUCKETS as u64)
    );
    assert_eq!(h.max_ns(), 50_000_000);
}

/// A grasp plan lists only the fingers in contact (`keep_absent`): a finger it leaves out is
/// not made inactive but approaches the object again, uncoupled; without `keep_absent` (a task
/// goal) it is inactive.
#[test]
fn fingers_absent_from_a_grasp_plan_approach_the_object_again() {
    let chains = SpatialChain::hand();
    let tips: Vec<TaskVector> = (0..4)
        .map(|i| chains[i].position(&JointVector::from_column_slice(&q0()[i * 4..i * 4 + 4])))
        .collect();
    let centre = tips.iter().sum::<TaskVector>() / 4.0;
    let object = ObjectSample {
        position: [centre[0], centre[1], centre[2]],
        valid: true,
    };
    let mut w = [[[0.0; 3]; 4]; 2];
    for i in 0..3 {
        w[0][i] = [tips[i][0], tips[i][1], tips[i][2]];
        w[1][i] = [tips[i][0] + 0.003, tips[i][1], tips[i][2]];
    }
    let mut roles = [FingerRole::Coupled; 4];
    roles[3] = FingerRole::Inactive;
    for keep in [true, false] {
        let mut l = make_loop(Trigger::Timer);
        let mut io = FakeIo::default();
        io.object(object);
        io.deliver(sample(1, PERIOD, 0.0));
        l.cycle(PERIOD, &|| PERIOD, &mut io);
        assert_eq!(
            io.telemetry.unwrap().plan_source,
            PlanSource::BuiltInApproach
        );
        let plan = PlanInput::new(7, &w, roles, 0.0).unwrap();
        io.send(if keep {
            plan.keeping_absent_fingers()
        } else {
            plan
        });
        io.deliver(sample(2, 2 * PERIOD, 0.0));
        l.cycle(2 * PERIOD, &|| 2 * PERIOD, &mut io);
        let t = io.telemetry.unwrap();
        assert_eq!(t.plan_source, PlanSource::Bus);
        let pairs = *l.hand().plan().unwrap().pairs();
        if keep {
            assert_eq!(
                t.roles[3],
                FingerRole::Independent,
                "thumb uncoupled, not limp"
            );
            let approach =
                approach_plan(1, &tips.clone().try_into().unwrap(), &object.position, 0.01)
                    .unwrap();
            assert_eq!(*pairs[3].end(), TaskVector::from(approach.waypoints[1][3]));
        } else {
            assert_eq!(t.roles[3], FingerRole::Inactive);
        }
        assert_eq!(&t.roles[..3], &[FingerRole::Coupled; 3]);
    }
}

/// The feed hands the loop the built-in approach once, when both a joint state and the
/// object are known and no plan came before; a bus plan replaces it and is never replaced by
/// it.
#[test]
fn the_feed_hands_the_approach_once_and_only_before_any_plan() {
    let object = ObjectSample {
        position: [0.05, 0.0, 0.05],
        valid: true,
    };
    let mut feed = PlanFeed::new(SpatialChain::hand(), 0.01).unwrap();
    assert!(
        feed.on_state(&sample(1, PERIOD, 0.0)).unwrap().is_none(),
        "no object yet"
    );
    let approach = feed
        .on_object(&object)
        .unwrap()
        .expect("state and object known");
    assert_eq!(approach.source, PlanSource::BuiltInApproach);
    assert!(
        feed.on_state(&sample(2, 2 * PERIOD, 0.0))
            .unwrap()
            .is_none(),
        "once"
    );
    let w = [[[0.1, 0.0, 0.0]; 4], [[0.1, 0.0, 0.05]; 4]];
    let bus = PlanInput::new(3, &w, [FingerRole::Coupled; 4], 0.0).unwrap();
    assert_eq!(feed.on_plan(&bus).source, PlanSource::Bus);
    assert_eq!(feed.last().unwrap().generation, 3);

    // A finger the grasp plan leaves out starts from where the newest recorded state has it
    // (an older state arriving late is ignored).
    let mut bent = q0();
    bent[0..4].copy_from_slice(&[0.2, 0.6, 0.6, 0.6]);
    let late = StateSample::new(&bent, &[0.0; 16], 2, 2 * PERIOD, 2 * PERIOD).unwrap();
    feed.set_state(&sample(3, 3 * PERIOD, 0.0));
    feed.set_state(&late);
    let mut roles = [FingerRole::Coupled; 4];
    roles[0] = FingerRole::Inactive;
    let grasp = PlanInput::new(4, &w, roles, 0.0)
        .unwrap()
        .keeping_absent_fingers();
    let sent = feed.on_plan(&grasp);
    let chains = SpatialChain::hand();
    let index_now = chains[0].position(&JointVector::from_column_slice(&q0()[0..4]));
    assert_eq!(sent.roles[0], FingerRole::Independent);
    assert!((TaskVector::from(sent.waypoints[0][0]) - index_now).norm() < 1e-12);

    // A plan first: no approach after it.
    let mut feed = PlanFeed::new(SpatialChain::hand(), 0.01).unwrap();
    feed.on_plan(&bus);
    assert!(feed.on_state(&sample(1, PERIOD, 0.0)).unwrap().is_none());
    assert!(feed.on_object(&object).unwrap().is_none());

    // An approach that cannot be built is an error, and no plan.
    let mut feed = PlanFeed::new(SpatialChain::hand(), 0.01).unwrap();
    feed.on_state(&sample(1, PERIOD, 0.0)).unwrap();
    let bad = ObjectSample {
        position: [f64::NAN, 0.0, 0.0],
        valid: true,
    };
    assert!(feed.on_object(&bad).is_err());
    assert!(feed.last().is_none());
    assert!(PlanFeed::new(SpatialChain::hand(), 0.0).is_err());
}
