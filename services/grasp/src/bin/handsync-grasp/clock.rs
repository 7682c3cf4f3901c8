//! The plan stream's clock (`--clock`): when each input was measured, and so when the stream
//! re-solves and what counts as fresh.
//!
//! * `wall`: an input's time is when it arrived (the service's monotonic clock since start);
//!   re-solves at most once per period of wall time. For a real hand, whose publishers' clocks
//!   need not agree with this machine's.
//! * `sim`: an input's time is its header stamp on the simulation's clock (`CLOCK_SIM`), and
//!   the stream re-solves once per period of *simulated* time, on the first input at or after
//!   it. A lockstep simulation then gets the same number of plans per simulated second however
//!   fast the machine runs it (with `wall` a loaded machine, which runs the sim slower, got more).

use std::time::{Duration, Instant};

use handsync_grasp::StreamTime;
use handsync_proto::v1 as pb;

use crate::wire::InputError;

/// An input this much older than the newest one means the clock started again.
pub const CLOCK_RESET: Duration = Duration::from_secs(1);

/// Which clock the stream runs on.
#[derive(Debug, Clone, Copy)]
pub enum StreamClock {
    /// Arrival time on this machine's monotonic clock since `start`.
    Wall { start: Instant },
    /// The inputs' simulation-clock stamps.
    Sim,
}

impl StreamClock {
    /// From the `--clock` flag (`wall` or `sim`).
    pub fn named(name: &str) -> anyhow::Result<StreamClock> {
        match name {
            "wall" => Ok(StreamClock::Wall {
                start: Instant::now(),
            }),
            "sim" => Ok(StreamClock::Sim),
            other => anyhow::bail!("--clock {other}: expected wall or sim"),
        }
    }

    /// The time of a message with this header: its arrival (wall), or its stamp (sim: a
    /// header stamped on the simulation's clock, else an error).
    pub fn time_of(&self, header: Option<&pb::Header>) -> Result<StreamTime, InputError> {
        match self {
            StreamClock::Wall { start } => Ok(start.elapsed()),
            StreamClock::Sim => match header {
                Some(h) if h.clock == pb::Clock::Sim as i32 => Ok(Duration::from_nanos(h.stamp_ns)),
                _ => Err(InputError::Invalid(
                    "--clock sim: the message is not stamped on the simulation's clock".into(),
                )),
            },
        }
    }

    /// The newest input time after an input at `t`: the later of the two, or `t` when it is
    /// more than [`CLOCK_RESET`] older (a restarted simulation begins again at 0).
    pub fn advance(newest: StreamTime, t: StreamTime) -> StreamTime {
        if t + CLOCK_RESET < newest {
            t
        } else {
            newest.max(t)
        }
    }

    /// Now on this clock: the wall clock's, or (sim) the newest input's time `latest`.
    pub fn now(&self, latest: StreamTime) -> StreamTime {
        match self {
            StreamClock::Wall { start } => start.elapsed(),
            StreamClock::Sim => latest,
        }
    }

    /// Whether a re-solve of new inputs waits out the rest of the period on the wall clock
    /// (`wall`) rather than for the next input at or after it (`sim`).
    pub fn waits_on_wall(&self) -> bool {
        matches!(self, StreamClock::Wall { .. })
    }

    /// The header of a plan computed at `now`: stamped by the publisher (wall), or with
    /// `now` on the simulation's clock (sim).
    pub fn plan_header(&self, now: StreamTime) -> Option<pb::Header> {
        match self {
            StreamClock::Wall { .. } => None,
            StreamClock::Sim => Some(pb::Header {
                stamp_ns: u64::try_from(now.as_nanos()).unwrap_or(u64::MAX),
                clock: pb::Clock::Sim as i32,
                ..Default::default()
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(clock: pb::Clock, stamp_ns: u64) -> pb::Header {
        pb::Header {
            stamp_ns,
            clock: clock as i32,
            ..Default::default()
        }
    }

    #[test]
    fn the_sim_clock_reads_sim_stamps_and_refuses_others() {
        let c = StreamClock::Sim;
        let h = header(pb::Clock::Sim, 2_500_000_000);
        assert_eq!(c.time_of(Some(&h)).unwrap(), Duration::from_millis(2500));
        assert!(c.time_of(Some(&header(pb::Clock::Wall, 5))).is_err());
        assert_eq!(
            c.time_of(Some(&header(pb::Clock::Sim, 0))).unwrap(),
            Duration::ZERO
        );
        assert!(c.time_of(None).is_err());
        assert_eq!(c.now(Duration::from_secs(3)), Duration::from_secs(3));
        let p = c.plan_header(Duration::from_millis(1500)).unwrap();
        assert_eq!(
            (p.stamp_ns, p.clock),
            (1_500_000_000, pb::Clock::Sim as i32)
        );
    }

    #[test]
    fn time_moves_forward_except_when_the_simulation_starts_again() {
        let s = Duration::from_secs;
        assert_eq!(StreamClock::advance(s(5), s(6)), s(6));
        assert_eq!(
            StreamClock::advance(s(5), Duration::from_millis(4500)),
            s(5),
            "a late input"
        );
        assert_eq!(StreamClock::advance(s(30), s(0)), s(0), "a restarted sim");
    }

    #[test]
    fn the_wall_clock_reads_arrival_whatever_the_stamp() {
        let c = StreamClock::named("wall").unwrap();
        let t = c
            .time_of(Some(&header(pb::Clock::Sim, 9_000_000_000)))
            .unwrap();
        assert!(t < Duration::from_secs(9));
        assert!(c.plan_header(t).is_none());
        assert!(StreamClock::named("gps").is_err());
    }
}
