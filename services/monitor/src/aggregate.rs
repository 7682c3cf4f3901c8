//! The dashboard's state: typed messages in, one [`Frame`] per tick out.

use crate::frame::{BusView, ContactView, Frame, GraspView, JobView, LabView, ObjectView};
use crate::geometry::{arr, distance, rotation_angle};
use crate::services::ServiceTable;
use crate::telemetry::{TelemetryWindow, finger_index};
use handsync_proto::v1::{
    ContactFrame, ContactStatus, ControllerTelemetry, GraspPlan, GraspStatus, Health, JobProgress,
    JobState, LabStatus, ObjectState, TaskGoal,
};
use std::collections::HashMap;
use std::time::Instant;

/// Jobs kept (most recent first).
pub const MAX_JOBS: usize = 8;

/// Everything the dashboard shows, folded from the bus.
#[derive(Debug)]
pub struct Aggregator {
    started: Instant,
    seq: u64,
    messages: u64,
    /// Messages dropped here (a job id that is not a plain name), beside the node's drops.
    rejected: u64,
    telemetry: TelemetryWindow,
    grasp: Option<(GraspPlan, Instant)>,
    contacts: [Option<(ContactFrame, bool, Instant)>; 4],
    object: Option<(ObjectState, Instant)>,
    goal: Option<TaskGoal>,
    services: ServiceTable,
    jobs: HashMap<String, (JobProgress, Instant)>,
    lab: Option<(LabStatus, Instant)>,
}

impl Default for Aggregator {
    fn default() -> Self {
        Self::new(Instant::now())
    }
}

fn grasp_status(s: i32) -> &'static str {
    match GraspStatus::try_from(s) {
        Ok(GraspStatus::ForceClosure) => "force-closure",
        Ok(GraspStatus::NoForceClosure) => "no-force-closure",
        Ok(GraspStatus::SolverFailure) => "solver-failure",
        Ok(GraspStatus::InvalidInput) => "invalid-input",
        _ => "unspecified",
    }
}

fn job_state(s: i32) -> &'static str {
    match JobState::try_from(s) {
        Ok(JobState::Queued) => "queued",
        Ok(JobState::Running) => "running",
        Ok(JobState::Done) => "done",
        Ok(JobState::Failed) => "failed",
        Ok(JobState::Cancelled) => "cancelled",
        _ => "unspecified",
    }
}

impl Aggregator {
    /// An empty dashboard; frame times count from `started`.
    pub fn new(started: Instant) -> Self {
        Self {
            started,
            seq: 0,
            messages: 0,
            rejected: 0,
            telemetry: TelemetryWindow::default(),
            grasp: None,
            contacts: Default::default(),
            object: None,
            goal: None,
            services: ServiceTable::default(),
            jobs: HashMap::new(),
            lab: None,
        }
    }

    /// Controller telemetry.
    pub fn on_telemetry(&mut self, t: ControllerTelemetry, now: Instant) {
        self.messages += 1;
        self.telemetry.push(t, now);
    }
    /// A grasp plan.
    pub fn on_grasp_plan(&mut self, p: GraspPlan, now: Instant) {
        self.messages += 1;
        self.grasp = Some((p, now));
    }
    /// A contact frame; `ground_truth` when it came from `debug/contact/*`. An estimated
    /// contact is never replaced by ground truth while both arrive.
    pub fn on_contact(&mut self, c: ContactFrame, ground_truth: bool, now: Instant) {
        self.messages += 1;
        let Some(i) = finger_index(c.finger) else {
            return;
        };
        if ground_truth
            && let Some((_, false, at)) = &self.contacts[i]
            && now.saturating_duration_since(*at).as_secs_f64() < 1.0
        {
            return;
        }
        self.contacts[i] = Some((c, ground_truth, now));
    }
    /// The object state.
    pub fn on_object(&mut self, o: ObjectState, now: Instant) {
        self.messages += 1;
        self.object = Some((o, now));
    }
    /// A task goal (from the task planner or the operator).
    pub fn on_goal(&mut self, g: TaskGoal) {
        self.messages += 1;
        self.goal = Some(g);
    }
    /// A health message.
    pub fn on_health(&mut self, h: Health, now: Instant) {
        self.messages += 1;
        self.services.on_health(h, now);
    }
    /// A liveliness token appeared or went.
    pub fn on_alive(&mut self, service: &str, instance: &str, alive: bool) {
        self.services.on_alive(service, instance, alive);
    }
    /// The experiment runner's status.
    pub fn on_lab_status(&mut self, s: LabStatus, now: Instant) {
        self.messages += 1;
        self.lab = Some((s, now));
    }
    /// Segmentation job progress. A job id that is not a plain name
    /// (`handsync_bus::segmenter::check_job_id`) is dropped and counted (the bus subscriber
    /// already drops those; this is the second line).
    pub fn on_job_progress(&mut self, p: JobProgress, now: Instant) {
        self.messages += 1;
        if handsync_bus::segmenter::check_job_id(&p.job_id).is_err() {
            self.rejected += 1;
            return;
        }
        self.jobs.insert(p.job_id.clone(), (p, now));
        if self.jobs.len() > MAX_JOBS {
            let oldest = self
                .jobs
                .iter()
                .min_by_key(|(_, (_, at))| *at)
                .map(|(k, _)| k.clone());
            if let Some(k) = oldest {
                self.jobs.remove(&k);
            }
        }
    }

    /// Messages folded in since start.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// The frame of this tick; `dropped` is what the monitor's node rejected so far (the
    /// frame adds what the aggregator itself dropped).
    pub fn frame(&mut self, now: Instant, dropped: u64) -> Frame {
        self.seq += 1;
        let age = |at: &Instant| now.saturating_duration_since(*at).as_secs_f64();
        let grasp = self.grasp.as_ref().map(|(p, at)| {
            let mut lambda = vec![None; 4];
            for f in &p.fingers {
                if let Some(i) = finger_index(f.finger) {
                    lambda[i] = Some(arr(&f.lambda));
                }
            }
            GraspView {
                status: grasp_status(p.status).into(),
                eta: p.eta,
                lambda,
                stale: p.stale,
                solve_us: p.solve_time_us,
                message: p.message.clone(),
                age_s: age(at),
            }
        });
        let contacts = self
            .contacts
            .iter()
            .map(|c| {
                c.as_ref().map(|(c, gt, at)| ContactView {
                    touching: c.status == ContactStatus::InContact as i32,
                    point: arr(&c.point),
                    normal: arr(&c.normal),
                    force: c.force,
                    frame: c.frame.clone(),
                    origin: if *gt { "debug/contact" } else { "contact" },
                    age_s: age(at),
                })
            })
            .collect();
        let object = self.object.as_ref().map(|(o, at)| {
            let p = arr(&o.position);
            let goal = self.goal.as_ref();
            ObjectView {
                name: o.name.clone(),
                position: p,
                goal: goal.map(|g| g.name.clone()),
                goal_zd: goal.map(|g| g.z_desired),
                pos_err_mm: goal
                    .and_then(|g| g.object_target_position.as_ref())
                    .map(|t| distance(p, [t.x, t.y, t.z]) * 1e3),
                rot_err_deg: goal
                    .and_then(|g| rotation_angle(&o.orientation, &g.object_target_orientation))
                    .map(f64::to_degrees),
                age_s: age(at),
            }
        });
        let mut jobs: Vec<JobView> = self
            .jobs
            .values()
            .map(|(p, at)| JobView {
                id: p.job_id.clone(),
                state: job_state(p.state).into(),
                done: p.trials_done,
                total: p.trials_total,
                best_ll: p.best_log_likelihood,
                message: p.message.clone(),
                age_s: age(at),
            })
            .collect();
        jobs.sort_by(|a, b| a.age_s.total_cmp(&b.age_s).then(a.id.cmp(&b.id)));
        Frame {
            kind: "frame",
            t: now.saturating_duration_since(self.started).as_secs_f64(),
            seq: self.seq,
            controller: self.telemetry.tick(now),
            grasp,
            contacts,
            object,
            services: self.services.views(now),
            jobs,
            lab: self.lab.as_ref().map(|(s, at)| LabView {
                experiment: s.experiment.clone(),
                object: s.object.clone(),
                task: s.task.clone(),
                controller: s.controller.clone(),
                attempt: s.attempt,
                successes: s.successes,
                replicates: s.replicates,
                max_attempts: s.max_attempts,
                phase: s.phase.clone(),
                verdict: s.verdict.clone(),
                age_s: age(at),
            }),
            bus: BusView {
                messages: self.messages,
                dropped: dropped + self.rejected,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_proto::v1::{Finger, FingerPlan, Quat, Vec3};
    use std::time::Duration;

    fn v(x: f64, y: f64, z: f64) -> Option<Vec3> {
        Some(Vec3 { x, y, z })
    }

    #[test]
    fn object_error_against_the_goal() {
        let t0 = Instant::now();
        let mut a = Aggregator::new(t0);
        a.on_object(
            ObjectState {
                name: "cuboid".into(),
                position: v(0.1, 0.0, 0.0),
                orientation: Some(Quat {
                    w: 1.0,
                    ..Default::default()
                }),
                ..Default::default()
            },
            t0,
        );
        let f = a.frame(t0, 0);
        let o = f.object.unwrap();
        assert_eq!((o.goal, o.pos_err_mm), (None, None), "no goal yet");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        a.on_goal(TaskGoal {
            name: "rotate".into(),
            z_desired: 0.8,
            object_target_position: v(0.1, 0.003, 0.004),
            object_target_orientation: Some(Quat {
                w: s,
                x: s,
                ..Default::default()
            }),
            ..Default::default()
        });
        let o = a.frame(t0, 0).object.unwrap();
        assert_eq!(o.goal.as_deref(), Some("rotate"));
        assert!((o.pos_err_mm.unwrap() - 5.0).abs() < 1e-9);
        assert!((o.rot_err_deg.unwrap() - 90.0).abs() < 1e-6);
    }

    #[test]
    fn grasp_contacts_and_frame_json() {
        let t0 = Instant::now();
        let mut a = Aggregator::new(t0);
        a.on_grasp_plan(
            GraspPlan {
                status: GraspStatus::ForceClosure as i32,
                eta: 0.25,
                fingers: vec![FingerPlan {
                    finger: Finger::Ring as i32,
                    lambda: v(1.0, 0.1, -0.1),
                    ..Default::default()
                }],
                ..Default::default()
            },
            t0,
        );
        let contact = |gt_force: f64| ContactFrame {
            finger: Finger::Thumb as i32,
            status: ContactStatus::InContact as i32,
            normal: v(0.0, 0.0, 1.0),
            force: gt_force,
            ..Default::default()
        };
        a.on_contact(contact(1.0), false, t0);
        a.on_contact(contact(9.0), true, t0 + Duration::from_millis(10));
        let f = a.frame(t0 + Duration::from_millis(20), 3);
        let g = f.grasp.as_ref().unwrap();
        assert_eq!(g.status, "force-closure");
        assert_eq!(g.lambda[2], Some([1.0, 0.1, -0.1]));
        assert_eq!(g.lambda[0], None);
        let c = f.contacts[3].as_ref().unwrap();
        assert_eq!(
            (c.force, c.origin),
            (1.0, "contact"),
            "the estimate wins over ground truth"
        );
        assert!(c.touching);
        assert!(f.contacts[0].is_none());
        assert_eq!(f.bus.dropped, 3);
        assert_eq!(f.bus.messages, 3);
        // Ground truth takes over once the estimate stops.
        a.on_contact(contact(9.0), true, t0 + Duration::from_secs(2));
        let f = a.frame(t0 + Duration::from_secs(2), 0);
        assert_eq!(f.contacts[3].as_ref().unwrap().origin, "debug/contact");
        let json = serde_json::to_value(&f).unwrap();
        assert_eq!(json["type"], "frame");
        assert_eq!(json["seq"], 2);
        assert!(json["controller"].is_null());
        assert_eq!(json["grasp"]["eta"], 0.25);
        assert_eq!(json["contacts"].as_array().unwrap().len(), 4);
    }

    #[test]
    fn jobs_are_bounded_and_newest_first() {
        let t0 = Instant::now();
        let mut a = Aggregator::new(t0);
        for i in 0..(MAX_JOBS + 3) {
            a.on_job_progress(
                JobProgress {
                    job_id: format!("job{i}"),
                    state: JobState::Running as i32,
                    trials_done: i as u32,
                    trials_total: 20,
                    ..Default::default()
                },
                t0 + Duration::from_millis(i as u64),
            );
        }
        a.on_job_progress(JobProgress::default(), t0);
        a.on_job_progress(
            JobProgress {
                job_id: "<img src=x onerror=alert(1)>".into(),
                ..Default::default()
            },
            t0,
        );
        let f = a.frame(t0 + Duration::from_secs(1), 0);
        assert_eq!(f.jobs.len(), MAX_JOBS);
        assert_eq!(f.jobs[0].id, format!("job{}", MAX_JOBS + 2));
        assert_eq!(f.jobs[0].state, "running");
        assert!(f.jobs.iter().all(|j| j.id != "job0"));
        assert_eq!(
            f.bus.dropped, 2,
            "the empty and the markup job id are dropped, counted"
        );
    }

    #[test]
    fn the_lab_status_reaches_the_frame() {
        let t0 = Instant::now();
        let mut a = Aggregator::new(t0);
        assert!(a.frame(t0, 0).lab.is_none());
        a.on_lab_status(
            LabStatus {
                experiment: "in-hand".into(),
                object: "ring".into(),
                task: "rotate-30deg".into(),
                attempt: 3,
                successes: 2,
                replicates: 10,
                ..Default::default()
            },
            t0,
        );
        let lab = a.frame(t0, 0).lab.expect("lab status");
        assert_eq!(
            (lab.object.as_str(), lab.attempt, lab.successes),
            ("ring", 3, 2)
        );
    }
}
