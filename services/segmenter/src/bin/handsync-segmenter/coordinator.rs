//! The process that accepts a job coordinates it: it sends its trials, one query per trial,
//! to every worker its liveliness subscriber sees (itself included), `slots` at a time per
//! worker; a trial whose worker disappears (token gone, or the query ends without a result) goes
//! back in the queue and runs elsewhere. The best trial is chosen by `select_best` (ties to the
//! lowest index), so the result does not depend on who ran what.

use handsync_bus::zenoh;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use handsync_bus::{Node, Qos, TypedPublisher, segmenter};
use handsync_proto::v1 as pb;
use handsync_segmenter::TrialResult;

use crate::dispatch::{Shared, drive};
use prost::Message;
use zenoh::sample::SampleKind;

use crate::outcome::{outcome_of_trials, result_to_wire};
use crate::wire::{JobInput, job_input};
use crate::worker::{CancelFlags, WorkOrder};
use handsync_segmenter::JobOutcome;

/// State of one coordinated job.
struct Status {
    state: pb::JobState,
    done: u32,
    best: f64,
    message: String,
    outcome: Option<JobOutcome>,
}

struct Job {
    id: String,
    total: u32,
    cancel: Arc<AtomicBool>,
    status: Mutex<Status>,
}

/// The coordinator side of one process.
pub struct Coordinator {
    node: Arc<Node>,
    instance: String,
    plans_dir: PathBuf,
    slots: usize,
    jobs: Mutex<HashMap<String, Arc<Job>>>,
    cancels: CancelFlags,
    counter: AtomicU64,
}

pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Coordinator {
    pub fn new(
        node: Arc<Node>,
        instance: &str,
        plans_dir: PathBuf,
        slots: usize,
        cancels: CancelFlags,
    ) -> Arc<Self> {
        Arc::new(Self {
            node,
            instance: instance.to_string(),
            plans_dir,
            slots: slots.max(1),
            jobs: Mutex::new(HashMap::new()),
            cancels,
            counter: AtomicU64::new(0),
        })
    }

    fn header(&self) -> Option<pb::Header> {
        Some(pb::Header {
            stamp_ns: handsync_bus::wall_clock_ns(),
            sequence: 0,
            source: self.node.source(),
            clock: pb::Clock::Wall as i32,
        })
    }

    fn progress_of(&self, job: &Job) -> pb::JobProgress {
        let s = lock(&job.status);
        pb::JobProgress {
            header: self.header(),
            job_id: job.id.clone(),
            state: s.state as i32,
            trials_done: s.done,
            trials_total: job.total,
            best_log_likelihood: s.best,
            message: s.message.clone(),
        }
    }

    /// Serves jobs/submit and jobs/** (result, cancel) until the returned tasks are aborted.
    pub async fn serve(self: &Arc<Self>) -> anyhow::Result<Vec<tokio::task::JoinHandle<()>>> {
        let session = self.node.session();
        let submit = session
            .declare_queryable(segmenter::jobs_submit())
            .complete(true)
            .await
            .map_err(|e| anyhow::anyhow!("declaring jobs/submit: {e}"))?;
        let jobs = session
            .declare_queryable(segmenter::jobs_all())
            .await
            .map_err(|e| anyhow::anyhow!("declaring jobs/**: {e}"))?;
        let me = self.clone();
        let t1 = tokio::spawn(async move {
            while let Ok(q) = submit.recv_async().await {
                me.on_submit(q).await;
            }
        });
        let me = self.clone();
        let t2 = tokio::spawn(async move {
            while let Ok(q) = jobs.recv_async().await {
                me.on_job_query(q).await;
            }
        });
        Ok(vec![t1, t2])
    }

    async fn on_submit(self: &Arc<Self>, q: zenoh::query::Query) {
        match self.accept(&q) {
            Ok(progress) => {
                if let Err(e) = q
                    .reply(q.key_expr().clone(), progress.encode_to_vec())
                    .await
                {
                    tracing::warn!("submit reply not sent: {e}");
                }
            }
            Err(why) => {
                tracing::warn!("job rejected: {why}");
                if let Err(e) = q.reply_err(why).await {
                    tracing::warn!("submit error reply not sent: {e}");
                }
            }
        }
    }

    fn accept(self: &Arc<Self>, q: &zenoh::query::Query) -> Result<pb::JobProgress, String> {
        let bytes = q
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .ok_or("empty submit: the payload must be a handsync.v1.SegmentationJob")?;
        let job = pb::SegmentationJob::decode(bytes.as_slice())
            .map_err(|e| format!("malformed handsync.v1.SegmentationJob: {e}"))?;
        let input = job_input(&job).map_err(|e| format!("invalid job: {e}"))?;
        let id = if job.job_id.is_empty() {
            format!(
                "{}-{}-{}",
                self.instance,
                handsync_bus::wall_clock_ns() / 1_000_000,
                self.counter.fetch_add(1, Ordering::Relaxed)
            )
        } else {
            job.job_id.clone()
        };
        segmenter::job_progress(&id).map_err(|e| format!("invalid job id: {e}"))?;
        let new = Arc::new(Job {
            id: id.clone(),
            total: input.settings.protocol.trials,
            cancel: self.cancels.of(&id),
            status: Mutex::new(Status {
                state: pb::JobState::Queued,
                done: 0,
                best: f64::NAN,
                message: format!("accepted by {}", self.node.source()),
                outcome: None,
            }),
        });
        {
            let mut jobs = lock(&self.jobs);
            if jobs.contains_key(&id) || self.plans_dir.join(format!("{id}.json")).exists() {
                return Err(format!("job id {id:?} already exists"));
            }
            jobs.insert(id.clone(), new.clone());
        }
        tracing::info!(job = %id, trials = new.total, "job accepted");
        let reply = self.progress_of(&new);
        let me = self.clone();
        tokio::spawn(async move { me.run(new, input).await });
        Ok(reply)
    }

    async fn on_job_query(self: &Arc<Self>, q: zenoh::query::Query) {
        let prefix = segmenter::jobs_all();
        let prefix = prefix.trim_end_matches("**");
        let rest = q.key_expr().as_str().strip_prefix(prefix).unwrap_or("");
        let Some((id, what)) = rest.split_once('/') else {
            return;
        };
        if what == "cancel" {
            // Every process stops its own trials of the job; the coordinator answers.
            self.cancels
                .of(id)
                .store(true, std::sync::atomic::Ordering::Relaxed);
        }
        let job = lock(&self.jobs).get(id).cloned();
        let key = q.key_expr().clone();
        let sent = match (what, job) {
            ("result", Some(job)) => {
                let msg = {
                    let s = lock(&job.status);
                    match &s.outcome {
                        Some(o) => result_to_wire(o),
                        None => pb::SegmentationResult {
                            job_id: job.id.clone(),
                            state: s.state as i32,
                            hamming_error: -1.0,
                            ..Default::default()
                        },
                    }
                };
                q.reply(key, with_header(msg, self.header()).encode_to_vec())
                    .await
            }
            ("result", None) => match self.persisted(id) {
                Some(o) => {
                    q.reply(
                        key,
                        with_header(result_to_wire(&o), self.header()).encode_to_vec(),
                    )
                    .await
                }
                None => return,
            },
            ("cancel", Some(job)) => {
                job.cancel.store(true, Ordering::Relaxed);
                {
                    let mut s = lock(&job.status);
                    if s.state == pb::JobState::Queued || s.state == pb::JobState::Running {
                        s.message = "cancel requested".into();
                    }
                }
                q.reply(key, self.progress_of(&job).encode_to_vec()).await
            }
            _ => return,
        };
        if let Err(e) = sent {
            tracing::warn!("reply not sent: {e}");
        }
    }

    fn persisted(&self, id: &str) -> Option<JobOutcome> {
        segmenter::job_result(id).ok()?;
        let text = std::fs::read(self.plans_dir.join(format!("{id}.json"))).ok()?;
        serde_json::from_slice(&text).ok()
    }

    async fn run(self: Arc<Self>, job: Arc<Job>, input: JobInput) {
        let key = match segmenter::job_progress(&job.id) {
            Ok(k) => k,
            Err(e) => return tracing::error!("{e}"),
        };
        let publisher: Option<TypedPublisher<pb::JobProgress>> =
            match self.node.publisher(&key, Qos::Reliable).await {
                Ok(p) => Some(p),
                Err(e) => {
                    tracing::error!("progress publisher: {e}");
                    None
                }
            };
        lock(&job.status).state = pb::JobState::Running;
        self.publish(&job, &publisher).await;
        let result = self.distribute(&job, &input, &publisher).await;
        let final_state = match result {
            Ok(results) => match outcome_of_trials(&job.id, &input, results) {
                Ok(o) => {
                    // Written whole or not at all (temporary file, fsync, rename); a result
                    // that could not be saved is a failed job, never DONE.
                    let path = self.plans_dir.join(format!("{}.json", job.id));
                    let saved = serde_json::to_vec_pretty(&o)
                        .map_err(|e| e.to_string())
                        .and_then(|b| {
                            handsync_segmenter::write_atomically(&path, &b)
                                .map_err(|e| e.to_string())
                        });
                    let mut s = lock(&job.status);
                    s.best = o.log_likelihood;
                    match saved {
                        Ok(()) => {
                            s.message =
                                format!("done: {} states, saved {}", o.num_states, path.display());
                            s.outcome = Some(o);
                            pb::JobState::Done
                        }
                        Err(e) => {
                            s.message = format!(
                                "failed: segmented ({} states) but the result was not saved: {e}",
                                o.num_states
                            );
                            pb::JobState::Failed
                        }
                    }
                }
                Err(e) => {
                    lock(&job.status).message = e;
                    pb::JobState::Failed
                }
            },
            Err(e) if job.cancel.load(Ordering::Relaxed) => {
                lock(&job.status).message = format!("cancelled ({e})");
                pb::JobState::Cancelled
            }
            Err(e) => {
                lock(&job.status).message = e;
                pb::JobState::Failed
            }
        };
        lock(&job.status).state = final_state;
        tracing::info!(job = %job.id, state = ?final_state, "{}", lock(&job.status).message);
        self.publish(&job, &publisher).await;
    }

    async fn publish(&self, job: &Job, publisher: &Option<TypedPublisher<pb::JobProgress>>) {
        if let Some(p) = publisher
            && let Err(e) = p.put(self.progress_of(job)).await
        {
            tracing::warn!("progress not published: {e}");
        }
    }

    /// Runs every trial somewhere; returns all results or the reason it could not.
    async fn distribute(
        &self,
        job: &Arc<Job>,
        input: &JobInput,
        publisher: &Option<TypedPublisher<pb::JobProgress>>,
    ) -> Result<Vec<TrialResult>, String> {
        let order = WorkOrder {
            job_id: job.id.clone(),
            seed: input.settings.protocol.seed,
            sampler: input.settings.sampler.clone(),
            data: input.observations.clone(),
        };
        let order = Arc::new(serde_json::to_vec(&order).map_err(|e| e.to_string())?);
        let shared = Arc::new(Shared {
            queue: Mutex::new((0..job.total).collect()),
            results: Mutex::new(BTreeMap::new()),
            failure: Mutex::new(None),
            changed: tokio::sync::Notify::new(),
        });
        let session = self.node.session().clone();
        let alive = session
            .liveliness()
            .declare_subscriber(segmenter::workers_alive())
            .history(true)
            .await
            .map_err(|e| format!("liveliness subscriber: {e}"))?;
        let mut workers: HashMap<String, tokio::sync::watch::Sender<bool>> = HashMap::new();
        let mut reported = 0;
        loop {
            if job.cancel.load(Ordering::Relaxed) {
                return Err("cancel requested".into());
            }
            if let Some(e) = lock(&shared.failure).take() {
                return Err(e);
            }
            let done = lock(&shared.results).len() as u32;
            if done > reported {
                reported = done;
                {
                    let mut s = lock(&job.status);
                    s.done = done;
                    s.best = lock(&shared.results)
                        .values()
                        .map(|r| r.joint_log_likelihood)
                        .fold(f64::NAN, f64::max);
                    s.message = format!("{done}/{} trials, {} workers", job.total, workers.len());
                }
                self.publish(job, publisher).await;
            }
            if done == job.total {
                break;
            }
            tokio::select! {
                sample = alive.recv_async() => {
                    let Ok(sample) = sample else { return Err("liveliness subscriber closed".into()) };
                    let Some(instance) = sample.key_expr().as_str().rsplit('/').next().map(str::to_string) else { continue };
                    match sample.kind() {
                        SampleKind::Put => {
                            let (tx, rx) = tokio::sync::watch::channel(false);
                            if let Some(old) = workers.insert(instance.clone(), tx) {
                                let _ = old.send(true);
                            }
                            tracing::info!(job = %job.id, worker = %instance, "worker joins");
                            for _ in 0..self.slots {
                                tokio::spawn(drive(
                                    session.clone(),
                                    instance.clone(),
                                    (job.id.clone(), job.total, job.cancel.clone()),
                                    order.clone(),
                                    shared.clone(),
                                    rx.clone(),
                                ));
                            }
                        }
                        SampleKind::Delete => {
                            if let Some(tx) = workers.remove(&instance) {
                                tracing::warn!(job = %job.id, worker = %instance, "worker gone: its trials are re-queued");
                                let _ = tx.send(true);
                            }
                        }
                    }
                }
                _ = shared.changed.notified() => {}
                _ = tokio::time::sleep(Duration::from_millis(200)) => {}
            }
        }
        for tx in workers.values() {
            let _ = tx.send(true);
        }
        let results = std::mem::take(&mut *lock(&shared.results));
        Ok(results.into_values().collect())
    }
}

fn with_header(mut m: pb::SegmentationResult, h: Option<pb::Header>) -> pb::SegmentationResult {
    m.header = h;
    m
}
