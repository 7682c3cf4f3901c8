//! The loop's monotonic clock (ns since the first reading in this process) and the
//! absolute-deadline sleep of the timer trigger.

use std::sync::OnceLock;
use std::time::Instant;

static EPOCH: OnceLock<Instant> = OnceLock::new();

/// The loop's monotonic clock: ns since the first call in this process.
pub fn now_ns() -> u64 {
    EPOCH.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

/// `t` on the loop's clock (0 for instants before its epoch).
pub fn instant_ns(t: Instant) -> u64 {
    let epoch = *EPOCH.get_or_init(Instant::now);
    t.saturating_duration_since(epoch).as_nanos() as u64
}

/// Sleeps to an absolute deadline: clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC, which is
/// the clock `Instant` uses on Linux, so a late wake-up does not shift the next deadline.
pub fn sleep_until(deadline: Instant) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn sleep_until_reaches_the_deadline_and_the_clock_is_monotonic() {
        let a = now_ns();
        let deadline = Instant::now() + Duration::from_millis(3);
        sleep_until(deadline);
        assert!(Instant::now() >= deadline);
        let b = now_ns();
        assert!(b >= a + 3_000_000, "{a} → {b}");
        assert!(instant_ns(deadline) <= b);
        // A deadline in the past returns at once.
        sleep_until(Instant::now() - Duration::from_millis(1));
    }
}
