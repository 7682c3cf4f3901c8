//! What the test sees of the stack: a zenoh client on the host, connected to the router's
//! published port, recording what the services expose on the bus (liveliness, controller
//! telemetry and commands, grasp plans, joint and object states, ground-truth contacts), and
//! the grasp judged as `handsync demo` judges it.

use handsync_bus::{BusConfig, BusLayer, Mode, Node, TypedSubscriber, zenoh};
use handsync_proto::v1 as pb;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Everything recorded so far.
#[derive(Debug, Default)]
pub struct Seen {
    /// Controller telemetry samples per mode.
    pub telemetry_modes: BTreeMap<i32, u64>,
    /// Mode of the last telemetry and when it arrived.
    pub last_mode: Option<(pb::ControlMode, Instant)>,
    /// Mode changes in telemetry: (when, new mode).
    pub mode_changes: Vec<(Instant, pb::ControlMode)>,
    /// The last ACTIVE telemetry, and when it arrived.
    pub last_active: Option<pb::ControllerTelemetry>,
    pub last_active_at: Option<Instant>,
    /// Torque commands per mode.
    pub command_modes: BTreeMap<i32, u64>,
    /// Grasp plans received, and when the last one arrived.
    pub plans: u64,
    pub last_plan: Option<(pb::GraspPlan, Instant)>,
    /// Grasp plans per status.
    pub plan_status: BTreeMap<i32, u64>,
    /// Joint states received.
    pub joint_states: u64,
    pub last_joint_state: Option<Instant>,
    /// First and last object height (m).
    pub object_z: Option<(f64, f64)>,
    /// Last ground-truth contact status per finger.
    pub contacts: BTreeMap<i32, i32>,
    /// Services with a liveliness token now (`alive/<service>/<instance>`), from the
    /// liveliness subscriber: (service, instance).
    pub alive: BTreeSet<(String, String)>,
    /// The last health report of each service.
    pub health: BTreeMap<String, pb::Health>,
    /// The grasp, judged from the object's pose and the ground-truth contacts.
    pub grasp: handsync_lab::service::HandOverGrasp,
}

/// The observer's session and subscriptions.
pub struct Observer {
    node: Node,
    pub seen: Arc<Mutex<Seen>>,
    _subs: Vec<TypedSubscriber>,
    _alive: zenoh::pubsub::Subscriber<()>,
}

fn mode_of(m: i32) -> pb::ControlMode {
    pb::ControlMode::try_from(m).unwrap_or(pb::ControlMode::Unspecified)
}

impl Observer {
    /// Connects to the router at `endpoint` as a client.
    pub async fn connect(endpoint: &str) -> Result<Observer, String> {
        let layer = BusLayer {
            mode: Some(Mode::Client),
            connect: Some(vec![endpoint.to_string()]),
            listen: Some(vec![]),
            multicast_scouting: Some(false),
            ..Default::default()
        };
        Observer::connect_with(layer, endpoint).await
    }

    /// Connects with the zenoh client config file `config` (the hardened bus's, with its
    /// certificate and password), as the services do.
    pub async fn connect_config(config: &std::path::Path) -> Result<Observer, String> {
        let layer = BusLayer {
            zenoh_config: Some(config.to_path_buf()),
            ..Default::default()
        };
        Observer::connect_with(layer, &config.display().to_string()).await
    }

    async fn connect_with(layer: BusLayer, what: &str) -> Result<Observer, String> {
        let cfg = BusConfig::from_layers(BusLayer::default(), BusLayer::default(), layer)
            .map_err(|e| e.to_string())?;
        let node = Node::start(&cfg, "observer", "compose-test")
            .await
            .map_err(|e| format!("observer client ({what}): {e}"))?;
        let keys = node.keys().clone();
        let seen = Arc::new(Mutex::new(Seen::default()));
        let mut subs = Vec::new();
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::ControllerTelemetry, _>(
                &keys.controller_telemetry(),
                move |t, _| {
                    let mut s = s.lock().unwrap();
                    let mode = mode_of(t.mode);
                    *s.telemetry_modes.entry(t.mode).or_insert(0) += 1;
                    if s.last_mode.map(|(m, _)| m) != Some(mode) {
                        s.mode_changes.push((Instant::now(), mode));
                    }
                    s.last_mode = Some((mode, Instant::now()));
                    if mode == pb::ControlMode::Active {
                        s.last_active = Some(t);
                        s.last_active_at = Some(Instant::now());
                    }
                },
            )
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::TorqueCommand, _>(&keys.joints_command(), move |c, _| {
                *s.lock().unwrap().command_modes.entry(c.mode).or_insert(0) += 1;
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::GraspPlan, _>(&keys.grasp_plan(), move |p, _| {
                let mut s = s.lock().unwrap();
                s.plans += 1;
                *s.plan_status.entry(p.status).or_insert(0) += 1;
                s.last_plan = Some((p, Instant::now()));
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::JointState, _>(&keys.joints_state(), move |_, _| {
                let mut s = s.lock().unwrap();
                s.joint_states += 1;
                s.last_joint_state = Some(Instant::now());
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::ObjectState, _>(&keys.object_state(), move |o, _| {
                let z = o.position.map(|p| p.z).unwrap_or(f64::NAN);
                let mut s = s.lock().unwrap();
                let first = s.object_z.map_or(z, |(f, _)| f);
                s.object_z = Some((first, z));
                s.grasp.object(&o);
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::ContactFrame, _>(&keys.debug_contact_all(), move |c, _| {
                let mut s = s.lock().unwrap();
                s.contacts.insert(c.finger, c.status);
                s.grasp.contact(&c);
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        let s = seen.clone();
        subs.push(
            node.subscribe::<pb::Health, _>(&keys.health_all(), move |h, _| {
                s.lock().unwrap().health.insert(h.service.clone(), h);
            })
            .await
            .map_err(|e| e.to_string())?,
        );
        // Liveliness as events (tokens appearing and going, with the ones already there),
        // rather than repeated queries that a loaded machine can time out.
        let s = seen.clone();
        let alive = node
            .session()
            .liveliness()
            .declare_subscriber(keys.alive_all())
            .history(true)
            .callback(move |sample| {
                let parts: Vec<&str> = sample.key_expr().as_str().rsplitn(3, '/').collect();
                if parts.len() == 3 {
                    let id = (parts[1].to_string(), parts[0].to_string());
                    let mut s = s.lock().unwrap();
                    match sample.kind() {
                        zenoh::sample::SampleKind::Put => s.alive.insert(id),
                        zenoh::sample::SampleKind::Delete => s.alive.remove(&id),
                    };
                }
            })
            .await
            .map_err(|e| e.to_string())?;
        Ok(Observer {
            node,
            seen,
            _subs: subs,
            _alive: alive,
        })
    }

    /// Services with a liveliness token on the bus now.
    pub fn alive(&self) -> BTreeSet<String> {
        let s = self.seen.lock().unwrap();
        s.alive.iter().map(|(svc, _)| svc.clone()).collect()
    }

    /// Polls `cond` on what was seen every 100 ms, up to `limit`; Err says what was awaited.
    pub async fn wait_for(
        &self,
        what: &str,
        limit: Duration,
        cond: impl Fn(&Seen) -> bool,
    ) -> Result<Duration, String> {
        let t0 = Instant::now();
        loop {
            if cond(&self.seen.lock().unwrap()) {
                return Ok(t0.elapsed());
            }
            if t0.elapsed() > limit {
                return Err(format!(
                    "timed out after {limit:?} waiting for {what}; seen: {}",
                    self.summary()
                ));
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Polls liveliness until `cond(alive set)` holds, up to `limit`.
    pub async fn wait_alive(
        &self,
        what: &str,
        limit: Duration,
        cond: impl Fn(&BTreeSet<String>) -> bool,
    ) -> Result<Duration, String> {
        let t0 = Instant::now();
        loop {
            let alive = self.alive();
            if cond(&alive) {
                return Ok(t0.elapsed());
            }
            if t0.elapsed() > limit {
                return Err(format!(
                    "timed out after {limit:?} waiting for {what}; alive: {alive:?}"
                ));
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }

    /// One line of what was seen, for reports.
    pub fn summary(&self) -> String {
        let s = self.seen.lock().unwrap();
        let named = |m: &BTreeMap<i32, u64>| -> BTreeMap<String, u64> {
            m.iter()
                .map(|(k, v)| (format!("{:?}", mode_of(*k)), *v))
                .collect()
        };
        format!(
            "telemetry {:?}, commands {:?}, plans {} {:?}, joint states {}, object z {:?}, contacts {:?}, {}",
            named(&s.telemetry_modes),
            named(&s.command_modes),
            s.plans,
            s.plan_status,
            s.joint_states,
            s.object_z,
            s.contacts,
            s.grasp.judge.summary()
        )
    }

    /// Closes the observer's session.
    pub async fn close(self) {
        let _ = self.node.stop().await;
    }
}
