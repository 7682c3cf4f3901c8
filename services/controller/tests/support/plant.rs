//! A stand-in plant for the service tests: an isolated loopback bus, the real
//! handsync-controller binary as a child, JointState out, TorqueCommand in.

#![allow(dead_code)]

use std::time::Duration;

use handsync_bus::testing::{ServiceProcess, free_port, listening_peer, within};
use handsync_bus::{Keys, Node, NodeOptions, Qos, TypedPublisher, TypedSubscriber};
use handsync_hand::{Finger, HandModel};
use handsync_proto::v1 as pb;
use tokio::sync::mpsc::Receiver;

pub const WAIT: Duration = Duration::from_secs(10);

/// A joint pose with the fingers slightly curled.
pub fn pose() -> [f64; 16] {
    let mut q = [0.0; 16];
    for i in 0..3 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.4, 0.4, 0.3]);
    }
    q[12..16].copy_from_slice(&[0.9, 0.3, 0.3, 0.3]);
    q
}

/// The fingertips at `q` (palm frame), finger order.
pub fn fingertips(q: &[f64; 16]) -> [[f64; 3]; 4] {
    let m = HandModel::allegro_left();
    Finger::ALL.map(|f| {
        let qi =
            nalgebra::SVector::<f64, 4>::from_column_slice(&q[f.index() * 4..f.index() * 4 + 4]);
        let x = m.fingertip_position(f, &qi);
        [x[0], x[1], x[2]]
    })
}

/// The mean fingertip position at `q` (a stand-in "object centre", palm frame).
pub fn object_centre(q: &[f64; 16]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for x in fingertips(q) {
        for k in 0..3 {
            c[k] += x[k] / 4.0;
        }
    }
    c
}

/// Torque limits of the model, finger-major.
pub fn torque_limits() -> [f64; 16] {
    let m = HandModel::allegro_left();
    let mut l = [0.0; 16];
    for f in Finger::ALL {
        l[f.index() * 4..f.index() * 4 + 4].copy_from_slice(&m.torque_limit(f));
    }
    l
}

pub struct Plant {
    pub node: Node,
    pub keys: Keys,
    pub endpoint: String,
    pub state: TypedPublisher<pb::JointState>,
    pub object: TypedPublisher<pb::ObjectState>,
    pub commands: Receiver<(String, pb::TorqueCommand)>,
    pub process: ServiceProcess,
    _commands_sub: TypedSubscriber,
    pub models_dir: std::path::PathBuf,
}

impl Plant {
    /// The bus, the plant's endpoints, and the controller binary started with `extra` flags.
    pub async fn start(extra: &[&str]) -> Plant {
        let (session, endpoint) = listening_peer().await.expect("listening peer");
        let node = Node::with_session(session, "left", "plant", "test", NodeOptions::default())
            .await
            .expect("plant node");
        let keys = node.keys().clone();
        let state = node
            .publisher::<pb::JointState>(&keys.joints_state(), Qos::Control)
            .await
            .expect("state publisher");
        let object = node
            .publisher::<pb::ObjectState>(&keys.object_state(), Qos::Reliable)
            .await
            .expect("object publisher");
        let (commands_sub, commands) = node
            .subscribe_channel::<pb::TorqueCommand>(&keys.joints_command(), 4096)
            .await
            .expect("command subscriber");
        let models_dir = std::env::temp_dir().join(format!(
            "handsync-ctrl-test-{}-{}",
            std::process::id(),
            free_port().expect("port")
        ));
        let listen = format!("tcp/127.0.0.1:{}", free_port().expect("port"));
        let mut cmd = ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-controller"));
        cmd.args(["--hand", "left", "--connect", &endpoint])
            .args(["--listen", &listen, "--status-every", "0"])
            // The stand-in plant (q̈ = 20 τ − 2 q̇, a joint 100× heavier than the Allegro's)
            // is tuned for Λ = 0.05; the default rate is tuned for the simulated hand.
            .args(["--adaptation-rate", "0.05"])
            .args(extra)
            .env("HANDSYNC_MODELS_DIR", &models_dir)
            .env("RUST_LOG", "warn");
        let process = ServiceProcess::spawn(&mut cmd).expect("spawn handsync-controller");
        Plant {
            node,
            keys,
            endpoint,
            state,
            object,
            commands,
            process,
            _commands_sub: commands_sub,
            models_dir,
        }
    }

    pub fn joint_state(q: &[f64; 16], qd: &[f64; 16]) -> pb::JointState {
        pb::JointState {
            header: None,
            position: q.to_vec(),
            velocity: qd.to_vec(),
            measured_torque: vec![],
            wrist_angle: 0.0,
        }
    }

    /// Publishes a state; returns its sequence number.
    pub async fn publish_state(&self, q: &[f64; 16], qd: &[f64; 16]) -> u64 {
        self.state
            .put(Self::joint_state(q, qd))
            .await
            .expect("publish state")
    }

    pub async fn publish_object(&self, c: [f64; 3]) {
        let msg = pb::ObjectState {
            position: Some(c.into()),
            name: "test".into(),
            frame: "palm".into(),
            ..Default::default()
        };
        self.object.put(msg).await.expect("publish object");
    }

    /// The next command that satisfies `pred`, within `limit`.
    pub async fn command_where(
        &mut self,
        limit: Duration,
        mut pred: impl FnMut(&pb::TorqueCommand) -> bool,
    ) -> pb::TorqueCommand {
        within(limit, async {
            loop {
                let (_, c) = self.commands.recv().await.expect("command channel open");
                if pred(&c) {
                    return c;
                }
            }
        })
        .await
        .expect("command in time")
    }

    /// Publishes states (and the object at the mean fingertip) until the controller answers
    /// one in `mode` (the first messages may go out before discovery completes).
    pub async fn until_mode(&mut self, q: &[f64; 16], mode: pb::ControlMode) -> pb::TorqueCommand {
        let centre = object_centre(q);
        within(WAIT, async {
            loop {
                self.publish_object(centre).await;
                let seq = self.publish_state(q, &[0.0; 16]).await;
                let deadline = tokio::time::Instant::now() + Duration::from_millis(20);
                while let Ok(Some((_, c))) =
                    tokio::time::timeout_at(deadline, self.commands.recv()).await
                {
                    if c.state_sequence == seq && c.mode == mode as i32 {
                        return c;
                    }
                }
            }
        })
        .await
        .expect("controller reached the mode in time")
    }

    pub async fn stop(mut self) -> Option<i32> {
        let status = self
            .process
            .terminate(Duration::from_secs(5))
            .await
            .expect("controller exits within 5 s after SIGTERM");
        let _ = std::fs::remove_dir_all(&self.models_dir);
        status.code()
    }
}
