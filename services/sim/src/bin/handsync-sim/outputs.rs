//! What the plant publishes, stamped with the SIM clock, from the simulation thread.

use crate::convert::{contact_frame, object_state, sim_ns};
use crate::counters::{BurstLog, Counters, add};
use handsync_bus::{BusMessage, BusResult, Keys, Node, Qos, TypedPublisher};
use handsync_hand::Finger;
use handsync_proto::v1 as pb;
use handsync_sim::Plant;
use tokio::runtime::Handle;

fn four<T>(v: Vec<T>) -> [T; 4] {
    v.try_into()
        .unwrap_or_else(|_| unreachable!("one publisher per finger"))
}

/// The plant's publishers.
pub struct Outputs {
    runtime: Handle,
    joints: TypedPublisher<pb::JointState>,
    object: TypedPublisher<pb::ObjectState>,
    tactile: [TypedPublisher<pb::TactileFrame>; 4],
    contacts: [TypedPublisher<pb::ContactFrame>; 4],
    /// Demonstration mode only.
    teacher: Option<TypedPublisher<pb::TeacherPhase>>,
    joint_msg: pb::JointState,
    object_name: String,
    errors: BurstLog,
}

impl Outputs {
    pub async fn declare(node: &Node, object_name: &str, teacher: bool) -> BusResult<Outputs> {
        let keys: &Keys = node.keys();
        let mut tactile = Vec::with_capacity(4);
        let mut contacts = Vec::with_capacity(4);
        for f in Finger::ALL {
            let w = pb::Finger::from(f);
            tactile.push(node.publisher(&keys.tactile_raw(w), Qos::Stream).await?);
            contacts.push(node.publisher(&keys.debug_contact(w), Qos::Stream).await?);
        }
        Ok(Outputs {
            runtime: Handle::current(),
            joints: node.publisher(&keys.joints_state(), Qos::Control).await?,
            object: node.publisher(&keys.object_state(), Qos::Stream).await?,
            tactile: four(tactile),
            contacts: four(contacts),
            teacher: match teacher {
                true => Some(node.publisher(&keys.debug_teacher(), Qos::Stream).await?),
                false => None,
            },
            joint_msg: pb::JointState {
                position: Vec::with_capacity(16),
                velocity: Vec::with_capacity(16),
                measured_torque: Vec::with_capacity(16),
                ..Default::default()
            },
            object_name: object_name.to_string(),
            errors: BurstLog::new("publish failed"),
        })
    }

    /// Stamps `msg` (next sequence, SIM clock at `t`) and puts it; returns the sequence.
    fn put<M: BusMessage>(
        runtime: &Handle,
        publisher: &TypedPublisher<M>,
        msg: &mut M,
        t: f64,
        counters: &Counters,
        errors: &mut BurstLog,
    ) -> u64 {
        let seq = publisher.stamp(msg);
        let h = msg.header_mut();
        h.stamp_ns = sim_ns(t);
        h.clock = pb::Clock::Sim as i32;
        // zenoh's put resolves at once; block_on just drives it from this plain thread.
        if let Err(e) = runtime.block_on(publisher.put_raw(msg.encode_to_vec())) {
            add(&counters.publish_errors, 1);
            errors.record(&e);
        }
        seq
    }

    /// Joint state (q, q̇, applied τ, wrist angle) at the plant's time; returns its sequence.
    pub fn joint_state(&mut self, plant: &Plant, counters: &Counters) -> u64 {
        let js = plant.joint_state();
        let m = &mut self.joint_msg;
        m.position.clear();
        m.position.extend_from_slice(js.q.as_slice());
        m.velocity.clear();
        m.velocity.extend_from_slice(js.qd.as_slice());
        m.measured_torque.clear();
        m.measured_torque.extend_from_slice(js.tau.as_slice());
        m.wrist_angle = plant.wrist_angle();
        Self::put(
            &self.runtime,
            &self.joints,
            m,
            js.time,
            counters,
            &mut self.errors,
        )
    }

    /// Object pose and twist in the palm frame (scenes with an object).
    pub fn object(&mut self, plant: &Plant, counters: &Counters) {
        let (Some(o), Some(twist)) = (plant.object_state(), plant.object_twist_in_palm()) else {
            return;
        };
        let mut m = object_state(&self.object_name, &o.pose_palm, twist);
        Self::put(
            &self.runtime,
            &self.object,
            &mut m,
            o.time,
            counters,
            &mut self.errors,
        );
    }

    /// The teacher's phase at the plant's time (demonstration mode).
    pub fn teacher_phase(
        &mut self,
        frame: &handsync_sim::teacher::TeacherFrame,
        plant: &Plant,
        counters: &Counters,
    ) {
        let Some(publisher) = &self.teacher else {
            return;
        };
        let mut m = pb::TeacherPhase {
            phase: frame.phase.label(),
            name: frame.phase.name().to_string(),
            task: frame.task as u32,
            ik_residual_m: frame.ik_residual,
            ..Default::default()
        };
        Self::put(
            &self.runtime,
            publisher,
            &mut m,
            plant.time(),
            counters,
            &mut self.errors,
        );
    }

    /// The synthetic BioTac frames of the 60 Hz tick that just happened, if one did.
    pub fn tactile(&mut self, plant: &mut Plant, counters: &Counters) {
        let Some(frames) = plant.take_tactile() else {
            return;
        };
        for f in frames {
            let mut m = pb::TactileFrame {
                header: None,
                finger: pb::Finger::from(f.finger) as i32,
                electrodes: f.reading.electrodes.to_vec(),
                pressure: f.reading.pressure,
                synthetic: f.synthetic,
            };
            Self::put(
                &self.runtime,
                &self.tactile[f.finger.index()],
                &mut m,
                f.time,
                counters,
                &mut self.errors,
            );
        }
    }

    /// Ground-truth fingertip–object contacts, palm frame.
    pub fn contacts(&mut self, plant: &Plant, counters: &Counters) {
        let all = plant.object_contacts_in_palm();
        for f in Finger::ALL {
            let mut m = contact_frame(f, all[f.index()].as_ref());
            Self::put(
                &self.runtime,
                &self.contacts[f.index()],
                &mut m,
                plant.time(),
                counters,
                &mut self.errors,
            );
        }
    }
}
