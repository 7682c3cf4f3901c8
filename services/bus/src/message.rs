//! The contract every bus payload meets: a prost message with a header and a validity check.
//!
//! Validation happens at the boundary (in the subscriber, before any consumer sees the value):
//! wrong sizes and non-finite numbers never reach an algorithm.

use handsync_proto::v1::*;
use handsync_proto::{NUM_ELECTRODES, NUM_JOINTS};

/// A protobuf message that travels on the handsync bus.
pub trait BusMessage: prost::Message + Default + Clone + Send + Sync + 'static {
    /// Fully qualified protobuf type name, e.g. `handsync.v1.JointState`.
    const TYPE_NAME: &'static str;
    /// The header, when set.
    fn header(&self) -> Option<&Header>;
    /// The header, created when missing (publishers stamp it).
    fn header_mut(&mut self) -> &mut Header;
    /// Checks the message's content: sizes, finiteness, ranges. `Err` carries the reason.
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }
}

fn finite(name: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!("{name}[{i}] is not finite ({})", values[i])),
        None => Ok(()),
    }
}

fn sized(name: &str, values: &[f64], n: usize) -> Result<(), String> {
    if values.len() != n {
        return Err(format!("{name} has {} values, expected {n}", values.len()));
    }
    finite(name, values)
}

fn finite_vec3(name: &str, v: &Option<Vec3>) -> Result<(), String> {
    match v {
        Some(v) => finite(name, &[v.x, v.y, v.z]),
        None => Ok(()),
    }
}

fn finite_quat(name: &str, q: &Option<Quat>) -> Result<(), String> {
    match q {
        Some(q) => finite(name, &[q.w, q.x, q.y, q.z]),
        None => Ok(()),
    }
}

macro_rules! bus_message {
    ($ty:ident, $name:literal) => {
        bus_message!($ty, $name, |_m: &$ty| Ok(()));
    };
    ($ty:ident, $name:literal, $validate:expr) => {
        impl BusMessage for $ty {
            const TYPE_NAME: &'static str = $name;
            fn header(&self) -> Option<&Header> {
                self.header.as_ref()
            }
            fn header_mut(&mut self) -> &mut Header {
                self.header.get_or_insert_with(Header::default)
            }
            fn validate(&self) -> Result<(), String> {
                let check: fn(&$ty) -> Result<(), String> = $validate;
                check(self)
            }
        }
    };
}

bus_message!(JointState, "handsync.v1.JointState", |m| {
    sized("position", &m.position, NUM_JOINTS)?;
    sized("velocity", &m.velocity, NUM_JOINTS)?;
    if !m.measured_torque.is_empty() {
        sized("measured_torque", &m.measured_torque, NUM_JOINTS)?;
    }
    finite("wrist_angle", &[m.wrist_angle])
});
bus_message!(TorqueCommand, "handsync.v1.TorqueCommand", |m| sized(
    "torque", &m.torque, NUM_JOINTS
));
bus_message!(TactileFrame, "handsync.v1.TactileFrame", |m| {
    sized("electrodes", &m.electrodes, NUM_ELECTRODES)?;
    finite("pressure", &[m.pressure])
});
bus_message!(ContactFrame, "handsync.v1.ContactFrame", |m| {
    finite_vec3("point", &m.point)?;
    finite_vec3("normal", &m.normal)?;
    finite_vec3("tangent", &m.tangent)?;
    finite_vec3("bitangent", &m.bitangent)?;
    finite("force", &[m.force])
});
bus_message!(ObjectState, "handsync.v1.ObjectState", |m| {
    finite_vec3("position", &m.position)?;
    finite_quat("orientation", &m.orientation)?;
    finite_vec3("linear_velocity", &m.linear_velocity)?;
    finite_vec3("angular_velocity", &m.angular_velocity)
});
bus_message!(GraspProblem, "handsync.v1.GraspProblem", |m| {
    finite_vec3("object_com", &m.object_com)?;
    finite(
        "scalars",
        &[
            m.nominal_friction,
            m.normal_error_rad,
            m.stiffness,
            m.time_step,
        ],
    )
});
bus_message!(GraspPlan, "handsync.v1.GraspPlan", |m| finite(
    "eta",
    &[m.eta]
));
bus_message!(TaskGoal, "handsync.v1.TaskGoal", |m| {
    finite("z_desired", &[m.z_desired])?;
    if !(0.0..=1.0).contains(&m.z_desired) {
        return Err(format!("z_desired {} is outside [0, 1]", m.z_desired));
    }
    Ok(())
});
bus_message!(TaskPlan, "handsync.v1.TaskPlan");
bus_message!(Demonstration, "handsync.v1.Demonstration");
bus_message!(SegmentationJob, "handsync.v1.SegmentationJob");
bus_message!(JobProgress, "handsync.v1.JobProgress", |m| {
    crate::keys::segmenter::check_job_id(&m.job_id)
        .map(|_| ())
        .map_err(|e| format!("job_id: {e}"))
});
bus_message!(SegmentationResult, "handsync.v1.SegmentationResult");
bus_message!(ControllerTelemetry, "handsync.v1.ControllerTelemetry");
bus_message!(Health, "handsync.v1.Health");
bus_message!(Disturbance, "handsync.v1.Disturbance", |m| {
    finite_vec3("vector", &m.vector)?;
    if !matches!(m.frame.as_str(), "" | "world" | "palm") {
        return Err(format!("frame {:?}: expected world or palm", m.frame));
    }
    finite("scalars", &[m.duration_s, m.mass_fraction])
});
bus_message!(WristProfile, "handsync.v1.WristProfile", |m| finite(
    "scalars",
    &[m.target_angle, m.duration_s]
));
bus_message!(TeacherPhase, "handsync.v1.TeacherPhase", |m| finite(
    "ik_residual_m",
    &[m.ik_residual_m]
));
bus_message!(LabStatus, "handsync.v1.LabStatus", |m| {
    if m.successes > m.attempt {
        return Err(format!(
            "{} successes in {} attempts",
            m.successes, m.attempt
        ));
    }
    Ok(())
});

#[cfg(test)]
mod tests {
    use super::*;

    fn joint_state() -> JointState {
        JointState {
            position: vec![0.0; NUM_JOINTS],
            velocity: vec![0.0; NUM_JOINTS],
            ..Default::default()
        }
    }

    #[test]
    fn joint_state_sizes_and_finiteness_are_checked() {
        assert!(joint_state().validate().is_ok());
        let mut short = joint_state();
        short.position.pop();
        assert!(short.validate().unwrap_err().contains("15 values"));
        let mut nan = joint_state();
        nan.velocity[3] = f64::NAN;
        assert!(nan.validate().unwrap_err().contains("velocity[3]"));
        let mut inf = joint_state();
        inf.measured_torque = vec![f64::INFINITY; NUM_JOINTS];
        assert!(inf.validate().is_err());
    }

    #[test]
    fn task_goal_range() {
        let mut g = TaskGoal {
            z_desired: 1.5,
            ..Default::default()
        };
        assert!(g.validate().is_err());
        g.z_desired = 0.3;
        assert!(g.validate().is_ok());
    }

    #[test]
    fn disturbance_frames_are_world_or_palm() {
        let mut d = Disturbance {
            frame: "palm".into(),
            ..Default::default()
        };
        assert!(d.validate().is_ok());
        d.frame = "object".into();
        assert!(d.validate().is_err());
    }

    #[test]
    fn header_mut_creates_header() {
        let mut m = TorqueCommand::default();
        assert!(m.header().is_none());
        m.header_mut().sequence = 7;
        assert_eq!(m.header().map(|h| h.sequence), Some(7));
    }
}
