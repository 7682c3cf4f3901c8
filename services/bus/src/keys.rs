//! Every key expression of handsync, in one place: `handsync/<hand>/<area>/<item>`.
//!
//! Services never spell a key by hand; they ask [`Keys`] for it. [`message_type_of`] maps any
//! concrete handsync key back to the protobuf type it carries, which lets generic tools
//! (`handsync bus echo`, recording) decode whatever they see.

use crate::error::{BusError, BusResult};
use handsync_proto::v1::Finger;

/// The root of every handsync key.
pub const ROOT: &str = "handsync";

/// Checks that `part` is one plain key chunk: non-empty, no `/`, no wildcard or reserved chars.
pub fn check_part(part: &str) -> BusResult<&str> {
    let why = if part.is_empty() {
        Some("empty")
    } else if part.contains('/') {
        Some("contains '/'")
    } else if part.contains(['*', '$', '#', '?', ' ']) {
        Some("contains a reserved character (* $ # ? or space)")
    } else {
        None
    };
    match why {
        Some(why) => Err(BusError::InvalidKeyPart {
            part: part.to_string(),
            why,
        }),
        None => Ok(part),
    }
}

/// Key-expression chunk of a finger: `index`, `middle`, `ring`, `thumb`.
pub fn finger_chunk(finger: Finger) -> &'static str {
    match finger {
        Finger::Index => "index",
        Finger::Middle => "middle",
        Finger::Ring => "ring",
        Finger::Thumb => "thumb",
        Finger::Unspecified => "unspecified",
    }
}

/// Parses a finger chunk (`index`, `ff`, …) back to the finger.
pub fn parse_finger(chunk: &str) -> Option<Finger> {
    match chunk {
        "index" | "ff" => Some(Finger::Index),
        "middle" | "mf" => Some(Finger::Middle),
        "ring" | "rf" => Some(Finger::Ring),
        "thumb" | "th" => Some(Finger::Thumb),
        _ => None,
    }
}

/// The fingers in controller order (ff, mf, rf, th).
pub const FINGERS: [Finger; 4] = [Finger::Index, Finger::Middle, Finger::Ring, Finger::Thumb];

/// Key expressions of one hand.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    hand: String,
}

impl Keys {
    /// Keys of the hand called `hand` (e.g. `left`).
    pub fn new(hand: &str) -> BusResult<Self> {
        Ok(Self {
            hand: check_part(hand)?.to_string(),
        })
    }

    /// The hand's name.
    pub fn hand(&self) -> &str {
        &self.hand
    }

    fn key(&self, rest: &str) -> String {
        format!("{ROOT}/{}/{rest}", self.hand)
    }

    /// `handsync/<hand>/**`: everything about this hand.
    pub fn all(&self) -> String {
        self.key("**")
    }
    /// Joint state (q, q̇, τ) from the plant.
    pub fn joints_state(&self) -> String {
        self.key("joints/state")
    }
    /// Torque command to the plant.
    pub fn joints_command(&self) -> String {
        self.key("joints/command")
    }
    /// Raw BioTac frame of one finger.
    pub fn tactile_raw(&self, finger: Finger) -> String {
        self.key(&format!("tactile/{}/raw", finger_chunk(finger)))
    }
    /// Raw BioTac frames of every finger.
    pub fn tactile_raw_all(&self) -> String {
        self.key("tactile/*/raw")
    }
    /// Estimated contact frame of one finger.
    pub fn contact(&self, finger: Finger) -> String {
        self.key(&format!("contact/{}", finger_chunk(finger)))
    }
    /// Estimated contact frames of every finger.
    pub fn contact_all(&self) -> String {
        self.key("contact/*")
    }
    /// Ground-truth contact of one finger (simulation only).
    pub fn debug_contact(&self, finger: Finger) -> String {
        self.key(&format!("debug/contact/{}", finger_chunk(finger)))
    }
    /// Ground-truth contacts of every finger.
    pub fn debug_contact_all(&self) -> String {
        self.key("debug/contact/*")
    }
    /// The kinematic teacher's script phase (demonstration mode of the sim; ground truth for
    /// judging a segmentation).
    pub fn debug_teacher(&self) -> String {
        self.key("debug/teacher")
    }
    /// Object pose and twist (motion capture or simulation).
    pub fn object_state(&self) -> String {
        self.key("object/state")
    }
    /// The grasp plan (attractors, λ, η).
    pub fn grasp_plan(&self) -> String {
        self.key("grasp/plan")
    }
    /// Queryable answering one grasp problem.
    pub fn grasp_solve(&self) -> String {
        self.key("grasp/solve")
    }
    /// Task goal for the controller.
    pub fn task_goal(&self) -> String {
        self.key("task/goal")
    }
    /// Task plan learnt from demonstration.
    pub fn task_plan(&self) -> String {
        self.key("task/plan")
    }
    /// Controller telemetry.
    pub fn controller_telemetry(&self) -> String {
        self.key("controller/telemetry")
    }
    /// Scripted disturbances of the simulated plant.
    pub fn sim_disturbance(&self) -> String {
        self.key("sim/disturbance")
    }
    /// Wrist profile of the simulated plant.
    pub fn sim_wrist(&self) -> String {
        self.key("sim/wrist")
    }
    /// What the experiment runner (`handsync lab`) is running.
    pub fn lab_status(&self) -> String {
        self.key("lab/status")
    }
    /// Periodic health of one service instance.
    pub fn health(&self, service: &str, instance: &str) -> BusResult<String> {
        Ok(self.key(&format!(
            "health/{}/{}",
            check_part(service)?,
            check_part(instance)?
        )))
    }
    /// Health of every service of this hand.
    pub fn health_all(&self) -> String {
        self.key("health/**")
    }
    /// Liveliness token of one service instance.
    pub fn alive(&self, service: &str, instance: &str) -> BusResult<String> {
        Ok(self.key(&format!(
            "alive/{}/{}",
            check_part(service)?,
            check_part(instance)?
        )))
    }
    /// Liveliness tokens of every service of this hand.
    pub fn alive_all(&self) -> String {
        self.key("alive/**")
    }
    /// Ping key of `handsync bus ping`.
    pub fn bus_ping(&self) -> String {
        self.key("bus/ping")
    }
    /// Pong key of `handsync bus ping`.
    pub fn bus_pong(&self) -> String {
        self.key("bus/pong")
    }
}

/// Keys of the segmenter, which serves every hand: `handsync/segmenter/...`.
pub mod segmenter {
    use super::ROOT;
    use crate::error::{BusError, BusResult};

    /// The longest segmentation job id.
    pub const MAX_JOB_ID: usize = 64;

    /// Checks a segmentation job id: 1 to [`MAX_JOB_ID`] characters of `A–Z a–z 0–9 . _ -`,
    /// not starting with `.`. A job id is a key chunk, a file name and text the dashboard
    /// shows: nothing in it may read as a wildcard, a path or markup.
    pub fn check_job_id(id: &str) -> BusResult<&str> {
        let why = if id.is_empty() {
            Some("empty")
        } else if id.len() > MAX_JOB_ID {
            Some("longer than 64 characters")
        } else if id.starts_with('.') {
            Some("starts with '.'")
        } else if !id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
        {
            Some("has a character outside A-Z a-z 0-9 . _ -")
        } else {
            None
        };
        match why {
            Some(why) => Err(BusError::InvalidKeyPart {
                part: id.chars().take(80).collect(),
                why,
            }),
            None => Ok(id),
        }
    }

    /// Queryable to submit a job.
    pub fn jobs_submit() -> String {
        format!("{ROOT}/segmenter/jobs/submit")
    }
    /// Progress publications of one job.
    pub fn job_progress(job_id: &str) -> BusResult<String> {
        Ok(format!(
            "{ROOT}/segmenter/jobs/{}/progress",
            check_job_id(job_id)?
        ))
    }
    /// Queryable with the result of one job.
    pub fn job_result(job_id: &str) -> BusResult<String> {
        Ok(format!(
            "{ROOT}/segmenter/jobs/{}/result",
            check_job_id(job_id)?
        ))
    }
    /// Queryable cancelling one job.
    pub fn job_cancel(job_id: &str) -> BusResult<String> {
        Ok(format!(
            "{ROOT}/segmenter/jobs/{}/cancel",
            check_job_id(job_id)?
        ))
    }
    /// Everything about jobs.
    pub fn jobs_all() -> String {
        format!("{ROOT}/segmenter/jobs/**")
    }
    /// Liveliness tokens of segmenter workers.
    pub fn workers_alive() -> String {
        format!("{ROOT}/segmenter/alive/**")
    }
}

/// Whether a concrete handsync key carries instructions a live service acts on, rather than
/// observations: torque commands, task goals and plans, grasp plans and solve requests, sim
/// disturbances and wrist profiles (the segmenter's job submissions and cancels are queries,
/// never recorded). `handsync replay` leaves these out unless `--include-commands`.
pub fn is_command_key(key: &str) -> bool {
    let parts: Vec<&str> = key.split('/').collect();
    if parts.first() != Some(&ROOT) || parts.len() < 3 {
        return false;
    }
    matches!(
        parts[2..],
        ["joints", "command"]
            | ["task", "goal"]
            | ["task", "plan"]
            | ["grasp", "plan"]
            | ["grasp", "solve"]
            | ["sim", "disturbance"]
            | ["sim", "wrist"]
    )
}

/// The protobuf type carried by a concrete handsync key, or `None` for keys outside the contract.
pub fn message_type_of(key: &str) -> Option<&'static str> {
    let parts: Vec<&str> = key.split('/').collect();
    if parts.first() != Some(&ROOT) || parts.len() < 3 {
        return None;
    }
    if parts[1] == "segmenter" {
        return match parts[2..] {
            ["jobs", "submit"] => Some("handsync.v1.SegmentationJob"),
            ["jobs", _, "progress"] => Some("handsync.v1.JobProgress"),
            ["jobs", _, "result"] => Some("handsync.v1.SegmentationResult"),
            ["health", _, _] => Some("handsync.v1.Health"),
            _ => None,
        };
    }
    let t = match parts[2..] {
        ["joints", "state"] => "handsync.v1.JointState",
        ["joints", "command"] => "handsync.v1.TorqueCommand",
        ["tactile", _, "raw"] => "handsync.v1.TactileFrame",
        ["contact", _] => "handsync.v1.ContactFrame",
        ["debug", "contact", _] => "handsync.v1.ContactFrame",
        ["debug", "teacher"] => "handsync.v1.TeacherPhase",
        ["object", "state"] => "handsync.v1.ObjectState",
        ["grasp", "plan"] => "handsync.v1.GraspPlan",
        ["grasp", "solve"] => "handsync.v1.GraspProblem",
        ["task", "goal"] => "handsync.v1.TaskGoal",
        ["task", "plan"] => "handsync.v1.TaskPlan",
        ["controller", "telemetry"] => "handsync.v1.ControllerTelemetry",
        ["sim", "disturbance"] => "handsync.v1.Disturbance",
        ["sim", "wrist"] => "handsync.v1.WristProfile",
        ["lab", "status"] => "handsync.v1.LabStatus",
        ["health", _, _] => "handsync.v1.Health",
        ["bus", "ping"] | ["bus", "pong"] => "handsync.v1.JointState",
        _ => return None,
    };
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn job_ids_are_plain_names() {
        for ok in ["kill1", "psi-only", "seg-12-1765950000000-3", "a.b_c"] {
            assert!(segmenter::check_job_id(ok).is_ok(), "{ok}");
        }
        let long = "x".repeat(65);
        for bad in [
            "",
            "a/b",
            "*",
            "..",
            ".hidden",
            "<img src=x onerror=alert(1)>",
            "<svg\tonload=alert(1)>",
            "job\u{2028}",
            long.as_str(),
        ] {
            assert!(segmenter::check_job_id(bad).is_err(), "{bad:?}");
        }
        assert!(segmenter::job_progress("<b>").is_err());
    }

    #[test]
    fn command_keys_are_the_instructions() {
        let k = Keys::new("left").unwrap();
        for key in [
            k.joints_command(),
            k.task_goal(),
            k.task_plan(),
            k.grasp_plan(),
            k.grasp_solve(),
            k.sim_disturbance(),
            k.sim_wrist(),
        ] {
            assert!(is_command_key(&key), "{key}");
        }
        for key in [
            k.joints_state(),
            k.object_state(),
            k.tactile_raw(Finger::Index),
            k.controller_telemetry(),
            k.health("sim", "left").unwrap(),
            "handsync/segmenter/jobs/submit".to_string(),
            "other/left/joints/command".to_string(),
        ] {
            assert!(!is_command_key(&key), "{key}");
        }
    }

    #[test]
    fn keys_follow_the_convention() {
        let k = Keys::new("left").unwrap();
        assert_eq!(k.joints_state(), "handsync/left/joints/state");
        assert_eq!(
            k.tactile_raw(Finger::Thumb),
            "handsync/left/tactile/thumb/raw"
        );
        assert_eq!(k.contact(Finger::Index), "handsync/left/contact/index");
        assert_eq!(
            k.health("sim", "a1").unwrap(),
            "handsync/left/health/sim/a1"
        );
        assert_eq!(
            segmenter::job_progress("j1").unwrap(),
            "handsync/segmenter/jobs/j1/progress"
        );
    }

    #[test]
    fn bad_parts_are_rejected() {
        for bad in ["", "a/b", "*", "x$y", "a b"] {
            assert!(Keys::new(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn every_key_maps_back_to_its_type() {
        let k = Keys::new("right").unwrap();
        let cases = [
            (k.joints_state(), "handsync.v1.JointState"),
            (k.joints_command(), "handsync.v1.TorqueCommand"),
            (k.tactile_raw(Finger::Ring), "handsync.v1.TactileFrame"),
            (k.contact(Finger::Middle), "handsync.v1.ContactFrame"),
            (k.debug_contact(Finger::Thumb), "handsync.v1.ContactFrame"),
            (k.object_state(), "handsync.v1.ObjectState"),
            (k.debug_teacher(), "handsync.v1.TeacherPhase"),
            (k.grasp_plan(), "handsync.v1.GraspPlan"),
            (k.task_goal(), "handsync.v1.TaskGoal"),
            (k.controller_telemetry(), "handsync.v1.ControllerTelemetry"),
            (k.health("grasp", "x").unwrap(), "handsync.v1.Health"),
            (k.lab_status(), "handsync.v1.LabStatus"),
            (segmenter::jobs_submit(), "handsync.v1.SegmentationJob"),
        ];
        for (key, ty) in cases {
            assert_eq!(message_type_of(&key), Some(ty), "{key}");
        }
        assert_eq!(message_type_of("other/left/joints/state"), None);
        assert_eq!(message_type_of("handsync/left/unknown"), None);
    }

    #[test]
    fn finger_chunks_round_trip() {
        for f in FINGERS {
            assert_eq!(parse_finger(finger_chunk(f)), Some(f));
        }
    }
}
