//! The hand-off-free path (`Trigger::Callback`): the cycle runs in the thread that delivers
//! the joint state (the zenoh callback), which then publishes the command itself: no thread
//! wake-up between sensor and torque. A watchdog thread ticks every
//! [`CallbackLoop::watchdog_tick`] and runs a cycle only when none ran for 1.5 periods, so a
//! joint state that stops arriving still ends in SAFE_STOP as with the other triggers. The two threads share the loop through a
//! [`TryExclusive`]: neither ever waits; a state that arrives while the watchdog is inside a
//! cycle is read by the next cycle (counted in [`CallbackLoop::skipped`]).

use std::sync::atomic::{AtomicU64, Ordering};

use handsync_bus::SlotReader;

use crate::control_loop::cycle::ControlLoop;
use crate::control_loop::samples::CommandOut;
use crate::finger::FingerController;
use crate::hand::GravityCompensation;
use crate::kinematics::FingerKinematics;

use super::clock::now_ns;
use super::exclusive::TryExclusive;
use super::slot_io::SlotIo;

struct Core<K, C, G> {
    control: ControlLoop<K, C, G>,
    io: SlotIo,
    commands: SlotReader<CommandOut>,
}

impl<K, C, G> Core<K, C, G>
where
    K: FingerKinematics,
    C: FingerController,
    G: GravityCompensation,
{
    fn cycle(&mut self, release_ns: u64) -> Option<CommandOut> {
        self.control.cycle(release_ns, &now_ns, &mut self.io);
        let (command, fresh) = self.commands.read();
        fresh.then_some(command)
    }
}

/// The loop run by whoever delivers its inputs.
pub struct CallbackLoop<K, C, G> {
    core: TryExclusive<Core<K, C, G>>,
    period_ns: u64,
    /// End of the last cycle, loop clock.
    last_cycle_ns: AtomicU64,
    skipped: AtomicU64,
}

impl<K, C, G> CallbackLoop<K, C, G>
where
    K: FingerKinematics + Send,
    C: FingerController + Send,
    G: GravityCompensation + Send,
{
    /// The loop, its slot ends (no publisher to wake) and the command slot's reader, from
    /// which each cycle's command is handed back to the caller.
    pub fn new(
        control: ControlLoop<K, C, G>,
        io: SlotIo,
        commands: SlotReader<CommandOut>,
    ) -> Self {
        let period_ns = control.config().period_ns;
        Self {
            core: TryExclusive::new(Core {
                control,
                io,
                commands,
            }),
            period_ns,
            last_cycle_ns: AtomicU64::new(0),
            skipped: AtomicU64::new(0),
        }
    }

    /// Called by the thread that just wrote a joint state into the state slot (its arrival
    /// on the loop clock): runs one cycle here and returns the command to publish, if the
    /// cycle wrote one. `None` at once when the watchdog is inside a cycle. Allocation-free.
    pub fn on_state(&self, arrival_ns: u64) -> Option<CommandOut> {
        match self.core.try_with(|c| c.cycle(arrival_ns)) {
            Some(command) => {
                self.last_cycle_ns.store(now_ns(), Ordering::Release);
                command
            }
            None => {
                self.skipped.fetch_add(1, Ordering::Relaxed);
                None
            }
        }
    }

    /// The watchdog's tick: a cycle (and its command, e.g. SAFE_STOP's zero torque) when none
    /// ran for 1.5 periods; nothing otherwise.
    pub fn on_watchdog_tick(&self) -> Option<CommandOut> {
        let now = now_ns();
        let last = self.last_cycle_ns.load(Ordering::Acquire);
        if now.saturating_sub(last) < self.period_ns + self.period_ns / 2 {
            return None;
        }
        let command = self.core.try_with(|c| c.cycle(now))?;
        self.last_cycle_ns.store(now_ns(), Ordering::Release);
        command
    }

    /// How often the watchdog thread should call [`CallbackLoop::on_watchdog_tick`]: two
    /// periods, so a stale joint state is noticed within `stale_periods` + 2 periods. (Ticking
    /// every period puts a second 1 kHz wake-up beside the states' on a small machine.)
    pub fn watchdog_tick(&self) -> std::time::Duration {
        std::time::Duration::from_nanos(2 * self.period_ns)
    }

    /// Joint states whose cycle was left to the next one (the watchdog held the loop).
    pub fn skipped(&self) -> u64 {
        self.skipped.load(Ordering::Relaxed)
    }

    /// Runs `f` on the loop, waiting (spinning) until no cycle runs: for shutdown, not for
    /// the real-time path.
    pub fn with_loop<R>(&self, f: impl FnOnce(&mut ControlLoop<K, C, G>) -> R) -> R {
        self.core.with_spin(|c| f(&mut c.control))
    }
}
