//! Service health from two sources: liveliness tokens (`alive/<service>/<instance>`, present
//! or withdrawn) and the periodic `Health` messages (state, counters, uptime).
//!
//! Status: withdrawn token or a "stopping" health → `down`; token present and health fresh →
//! `up` (or `degraded` when the service says so); token present, health older than
//! [`STALE_AFTER`] → `stale`; no token seen and health stale → `down`.

use crate::frame::ServiceView;
use handsync_bus::ServiceState;
use handsync_proto::v1::Health;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Health older than this is stale (services publish every second).
pub const STALE_AFTER: Duration = Duration::from_secs(3);

#[derive(Debug, Default)]
struct Entry {
    alive: Option<bool>,
    health: Option<(Health, Instant)>,
}

/// Every service instance seen.
#[derive(Debug, Default)]
pub struct ServiceTable {
    entries: BTreeMap<String, Entry>,
}

/// `(service, instance)` of a liveliness key: `handsync/<hand>/alive/<service>/<instance>`
/// or `handsync/segmenter/alive/<instance>` (a segmenter worker).
pub fn parse_alive_key(key: &str) -> Option<(String, String)> {
    let parts: Vec<&str> = key.split('/').collect();
    match parts.as_slice() {
        ["handsync", "segmenter", "alive", instance] => {
            Some(("segmenter-worker".into(), instance.to_string()))
        }
        ["handsync", _, "alive", service, instance] => {
            Some((service.to_string(), instance.to_string()))
        }
        _ => None,
    }
}

impl ServiceTable {
    /// A liveliness token appeared (`true`) or was withdrawn (`false`).
    pub fn on_alive(&mut self, service: &str, instance: &str, alive: bool) {
        self.entries
            .entry(format!("{service}/{instance}"))
            .or_default()
            .alive = Some(alive);
    }

    /// A health message arrived.
    pub fn on_health(&mut self, h: Health, now: Instant) {
        if h.service.is_empty() {
            return;
        }
        let name = format!("{}/{}", h.service, h.instance);
        self.entries.entry(name).or_default().health = Some((h, now));
    }

    /// Every instance, sorted by name.
    pub fn views(&self, now: Instant) -> Vec<ServiceView> {
        self.entries
            .iter()
            .map(|(name, e)| {
                let age = e
                    .health
                    .as_ref()
                    .map(|(_, at)| now.saturating_duration_since(*at));
                let fresh = age.is_some_and(|a| a <= STALE_AFTER);
                let state = e
                    .health
                    .as_ref()
                    .map(|(h, _)| h.state.clone())
                    .unwrap_or_default();
                let reported = ServiceState::parse(&state);
                let status = match e.alive {
                    Some(false) => "down",
                    _ if reported == Some(ServiceState::Stopping) => "down",
                    Some(true) if fresh && reported == Some(ServiceState::Degraded) => "degraded",
                    Some(true) if fresh => "up",
                    Some(true) => "stale",
                    None if fresh => "up",
                    None => "down",
                };
                let (mut received, mut published, mut dropped) = (0, 0, 0);
                if let Some((h, _)) = &e.health {
                    for c in &h.counters {
                        received += c.received;
                        published += c.published;
                        dropped += c.decode_errors + c.invalid;
                    }
                }
                ServiceView {
                    name: name.clone(),
                    status,
                    alive: e.alive.unwrap_or(false),
                    state,
                    detail: e
                        .health
                        .as_ref()
                        .map(|(h, _)| h.detail.clone())
                        .unwrap_or_default(),
                    health_age_s: age.map(|a| a.as_secs_f64()),
                    uptime_s: e
                        .health
                        .as_ref()
                        .map_or(0.0, |(h, _)| h.uptime_ms as f64 / 1e3),
                    received,
                    published,
                    dropped,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_proto::v1::KeyCounters;

    fn health(service: &str, state: &str) -> Health {
        Health {
            service: service.into(),
            instance: "left".into(),
            uptime_ms: 2500,
            state: state.into(),
            counters: vec![
                KeyCounters {
                    received: 10,
                    decode_errors: 1,
                    invalid: 2,
                    ..Default::default()
                },
                KeyCounters {
                    published: 7,
                    ..Default::default()
                },
            ],
            ..Default::default()
        }
    }

    fn status_of(t: &ServiceTable, name: &str, now: Instant) -> &'static str {
        t.views(now)
            .into_iter()
            .find(|v| v.name == name)
            .unwrap()
            .status
    }

    #[test]
    fn liveliness_and_health_give_the_status() {
        let mut t = ServiceTable::default();
        let t0 = Instant::now();
        t.on_alive("sim", "left", true);
        assert_eq!(
            status_of(&t, "sim/left", t0),
            "stale",
            "alive, no health yet"
        );
        t.on_health(health("sim", "running"), t0);
        assert_eq!(status_of(&t, "sim/left", t0), "up");
        let v = &t.views(t0)[0];
        assert_eq!((v.received, v.published, v.dropped), (10, 7, 3));
        assert_eq!(v.uptime_s, 2.5);
        assert_eq!(
            status_of(&t, "sim/left", t0 + Duration::from_secs(5)),
            "stale"
        );
        t.on_health(health("sim", "degraded"), t0);
        assert_eq!(status_of(&t, "sim/left", t0), "degraded");
        t.on_alive("sim", "left", false);
        assert_eq!(status_of(&t, "sim/left", t0), "down", "token withdrawn");
    }

    #[test]
    fn health_alone_and_stopping() {
        let mut t = ServiceTable::default();
        let t0 = Instant::now();
        t.on_health(health("grasp", "running"), t0);
        assert_eq!(status_of(&t, "grasp/left", t0), "up");
        assert_eq!(
            status_of(&t, "grasp/left", t0 + Duration::from_secs(4)),
            "down"
        );
        t.on_alive("grasp", "left", true);
        t.on_health(health("grasp", "stopping"), t0);
        assert_eq!(status_of(&t, "grasp/left", t0), "down");
        t.on_health(health("", "running"), t0);
        assert_eq!(t.views(t0).len(), 1, "nameless health ignored");
    }

    #[test]
    fn alive_keys() {
        assert_eq!(
            parse_alive_key("handsync/left/alive/sim/left"),
            Some(("sim".into(), "left".into()))
        );
        assert_eq!(
            parse_alive_key("handsync/segmenter/alive/seg-1"),
            Some(("segmenter-worker".into(), "seg-1".into()))
        );
        assert_eq!(parse_alive_key("handsync/left/alive/sim"), None);
        assert_eq!(parse_alive_key("other/left/alive/a/b"), None);
    }
}
