//! The real-time thread: a std thread (not tokio) that runs `ControlLoop::cycle` on each new
//! joint state (`--trigger state`: woken by `unpark` from the zenoh callback, park_timeout of
//! one period so the watchdog runs without state) or at a fixed rate with absolute deadlines
//! (`--trigger timer`); `--spin` polls the state slot instead of parking. Its only contact with
//! the bus side is wait-free slots and `unpark`.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::Thread;
use std::time::{Duration, Instant};

use handsync_bus::{SlotReader, SlotWriter};
use handsync_controller::{
    CommandOut, ControlLoop, FingerController, FingerKinematics, GravityCompensation, LoopIo,
    LoopTelemetry, ObjectSample, PlanInput, StateSample, Trigger,
};

static EPOCH: OnceLock<Instant> = OnceLock::new();

/// The loop's monotonic clock: ns since the first call in this process.
pub fn now_ns() -> u64 {
    EPOCH.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

/// The loop's slot ends.
pub struct SlotIo {
    pub state: SlotReader<StateSample>,
    pub object: SlotReader<ObjectSample>,
    pub plan: SlotReader<PlanInput>,
    pub command: SlotWriter<CommandOut>,
    pub telemetry: SlotWriter<LoopTelemetry>,
    /// The command publisher thread, unparked after each command.
    pub publisher: Thread,
}

impl LoopIo for SlotIo {
    fn read_state(&mut self) -> (StateSample, bool) {
        self.state.read()
    }
    fn read_object(&mut self) -> ObjectSample {
        self.object.read().0
    }
    fn read_plan(&mut self) -> PlanInput {
        self.plan.read().0
    }
    fn write_command(&mut self, command: &CommandOut) {
        self.command.write(*command);
        self.publisher.unpark();
    }
    fn write_telemetry(&mut self, telemetry: &LoopTelemetry) {
        self.telemetry.write(*telemetry);
    }
}

/// Runs cycles until `stop` is set; returns the loop (for saving gains). `spin` (state
/// trigger): polls the state slot instead of parking until the callback's `unpark`.
pub fn run<K, C, G>(
    mut control: ControlLoop<K, C, G>,
    mut io: SlotIo,
    stop: Arc<AtomicBool>,
    spin: bool,
) -> ControlLoop<K, C, G>
where
    K: FingerKinematics,
    C: FingerController,
    G: GravityCompensation,
{
    let period_ns = control.config().period_ns;
    let period = Duration::from_nanos(period_ns);
    match control.config().trigger {
        Trigger::State => {
            while !stop.load(Ordering::Acquire) {
                if spin {
                    let since = Instant::now();
                    while !io.state.is_fresh() && since.elapsed() < period {
                        std::hint::spin_loop();
                    }
                } else {
                    std::thread::park_timeout(period);
                }
                // Released by the state's arrival when there is a new one, else by the timeout.
                let release = now_ns();
                control.cycle(release, &now_ns, &mut io);
            }
        }
        Trigger::Timer => {
            let start = Instant::now();
            let mut k: u64 = 1;
            while !stop.load(Ordering::Acquire) {
                let deadline = start + Duration::from_nanos(period_ns.saturating_mul(k));
                sleep_until(deadline);
                let release = now_ns_of(deadline);
                control.cycle(release, &now_ns, &mut io);
                k += 1;
                // After an overrun, skip the releases already past (each counted as missed by
                // the cycle that overran) instead of bursting.
                let now = Instant::now();
                if now > start + Duration::from_nanos(period_ns.saturating_mul(k)) {
                    let behind = (now - start).as_nanos() as u64 / period_ns;
                    k = behind + 1;
                }
            }
        }
    }
    control
}

fn now_ns_of(t: Instant) -> u64 {
    let epoch = *EPOCH.get_or_init(Instant::now);
    t.saturating_duration_since(epoch).as_nanos() as u64
}

/// Sleeps to an absolute deadline: clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC, which is
/// the clock `Instant` uses on Linux.
fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline <= now {
        return;
    }
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid out-pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let wait = deadline - now;
    // tv_nsec is a c_long: i64 here, i32 on 32-bit targets.
    #[allow(clippy::useless_conversion)]
    let total = i64::from(ts.tv_nsec) + i64::from(wait.subsec_nanos());
    let target = libc::timespec {
        tv_sec: ts.tv_sec
            + wait.as_secs() as libc::time_t
            + (total / 1_000_000_000) as libc::time_t,
        tv_nsec: (total % 1_000_000_000) as _,
    };
    loop {
        // SAFETY: valid timespec; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &target,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            break;
        }
    }
}
