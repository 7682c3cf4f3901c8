//! The real-time thread of the state and timer triggers: a std thread (not an async task)
//! that releases [`ControlLoop::cycle`] on each new joint state (`Trigger::State`: woken by
//! the bus callback's `unpark`, or polling the state slot with `spin`; a park timeout of one
//! period lets the watchdog run without states) or at a fixed rate with absolute deadlines
//! (`Trigger::Timer`). Its only contact with the bus side is the wait-free slots and `unpark`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::control_loop::cycle::{ControlLoop, Trigger};
use crate::finger::FingerController;
use crate::hand::GravityCompensation;
use crate::kinematics::FingerKinematics;

use super::clock::{instant_ns, now_ns, sleep_until};
use super::slot_io::SlotIo;

/// The loop and its slot ends, released by its trigger (`Trigger::Callback` is released here
/// as `Trigger::State`: the callback path is [`super::CallbackLoop`]).
pub struct RtThread<K, C, G> {
    control: ControlLoop<K, C, G>,
    io: SlotIo,
    spin: bool,
    /// Timer trigger: the first release's reference and the index of the next one.
    start: Option<Instant>,
    next: u64,
}

impl<K, C, G> RtThread<K, C, G>
where
    K: FingerKinematics,
    C: FingerController,
    G: GravityCompensation,
{
    /// `spin` (state trigger): poll the state slot instead of parking until `unpark`.
    pub fn new(control: ControlLoop<K, C, G>, io: SlotIo, spin: bool) -> Self {
        Self {
            control,
            io,
            spin,
            start: None,
            next: 1,
        }
    }

    /// Waits for the next release and runs one cycle. Allocation-free.
    pub fn iterate(&mut self) {
        let period_ns = self.control.config().period_ns;
        match self.control.config().trigger {
            Trigger::State | Trigger::Callback => {
                let period = Duration::from_nanos(period_ns);
                if self.spin {
                    let since = Instant::now();
                    while !self.io.state_is_fresh() && since.elapsed() < period {
                        std::hint::spin_loop();
                    }
                } else {
                    std::thread::park_timeout(period);
                }
                // Released by the state's arrival when there is a new one, else by the timeout.
                let release = now_ns();
                self.control.cycle(release, &now_ns, &mut self.io);
            }
            Trigger::Timer => {
                let start = *self.start.get_or_insert_with(Instant::now);
                let at = |k: u64| start + Duration::from_nanos(period_ns.saturating_mul(k));
                let deadline = at(self.next);
                sleep_until(deadline);
                self.control
                    .cycle(instant_ns(deadline), &now_ns, &mut self.io);
                self.next += 1;
                // After an overrun, skip the releases already past (each counted as missed by
                // the cycle that overran) instead of bursting.
                let now = Instant::now();
                if now > at(self.next) {
                    self.next = (now - start).as_nanos() as u64 / period_ns + 1;
                }
            }
        }
    }

    /// Iterates until `stop` is set (checked once per release); returns the loop (to save its
    /// gains, read its counters).
    pub fn run(mut self, stop: &AtomicBool) -> ControlLoop<K, C, G> {
        while !stop.load(Ordering::Acquire) {
            self.iterate();
        }
        self.control
    }

    /// The loop.
    pub fn control(&self) -> &ControlLoop<K, C, G> {
        &self.control
    }
}
