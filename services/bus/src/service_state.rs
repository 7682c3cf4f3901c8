//! The state a service reports in its health: `Health.state` on the wire.

use std::fmt;

/// What a service's [`Health`](handsync_proto::v1::Health) says about it. On the wire it is
/// the lower-case name (`Health.state`, a string so that any zenoh client can read it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ServiceState {
    /// Up, not yet doing its job (e.g. the sim before its plant is built).
    Starting,
    /// Doing its job.
    Running,
    /// Up but not doing all of its job (e.g. its inputs went stale; the detail says why).
    Degraded,
    /// The last health before the liveliness token goes.
    Stopping,
}

impl ServiceState {
    /// Every state.
    pub const ALL: [ServiceState; 4] = [
        ServiceState::Starting,
        ServiceState::Running,
        ServiceState::Degraded,
        ServiceState::Stopping,
    ];

    /// The wire name: "starting", "running", "degraded", "stopping".
    pub fn as_str(self) -> &'static str {
        match self {
            ServiceState::Starting => "starting",
            ServiceState::Running => "running",
            ServiceState::Degraded => "degraded",
            ServiceState::Stopping => "stopping",
        }
    }

    /// The state a wire name names; `None` for anything else (a health from an unknown
    /// publisher).
    pub fn parse(name: &str) -> Option<ServiceState> {
        Self::ALL.into_iter().find(|s| s.as_str() == name)
    }
}

impl fmt::Display for ServiceState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_names_round_trip_and_strangers_are_none() {
        for s in ServiceState::ALL {
            assert_eq!(ServiceState::parse(s.as_str()), Some(s));
            assert_eq!(s.to_string(), s.as_str());
        }
        assert_eq!(ServiceState::parse("Running"), None);
        assert_eq!(ServiceState::parse(""), None);
    }
}
