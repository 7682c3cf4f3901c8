//! When the scene lets go of the object it holds, as a person handing it over would: not
//! before `release_after` simulated seconds after the first ACTIVE command (the service's
//! `--release-after`), and then as soon as every fingertip touches the object, or at the
//! latest `grip_wait` seconds later (`--grip-wait`).

/// The hand-over's schedule, started by the first ACTIVE command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandOver {
    earliest: f64,
    latest: f64,
}

/// Why the object was let go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Release {
    /// Every fingertip touched it.
    Gripped,
    /// The grip wait ran out first.
    WaitedOut,
}

impl HandOver {
    /// Started at simulated time `now` (s).
    pub fn starting(now: f64, release_after: f64, grip_wait: f64) -> HandOver {
        HandOver {
            earliest: now + release_after,
            latest: now + release_after + grip_wait,
        }
    }

    /// Whether to let go at simulated time `now`, given whether every fingertip touches the
    /// object.
    pub fn due(&self, now: f64, gripped: bool) -> Option<Release> {
        let now = now + 1e-9;
        if now < self.earliest {
            None
        } else if gripped {
            Some(Release::Gripped)
        } else if now >= self.latest {
            Some(Release::WaitedOut)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_for_the_earliest_time_then_for_the_grip_then_gives_up() {
        let h = HandOver::starting(1.0, 3.0, 5.0);
        assert_eq!(h.due(3.9, true), None, "never before --release-after");
        assert_eq!(h.due(4.0, false), None, "no grip yet");
        assert_eq!(h.due(4.0, true), Some(Release::Gripped));
        assert_eq!(h.due(8.9, false), None);
        assert_eq!(h.due(9.0, false), Some(Release::WaitedOut));
        let no_wait = HandOver::starting(0.0, 3.0, 0.0);
        assert_eq!(no_wait.due(3.0, false), Some(Release::WaitedOut));
    }
}
