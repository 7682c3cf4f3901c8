//! One job's trial queue and the per-worker drivers that empty it (see `coordinator`).

use handsync_bus::zenoh;
use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use handsync_segmenter::TrialResult;

use crate::coordinator::lock;
use crate::worker::worker_run;

/// How long one trial query may take before it is given up and re-queued.
const TRIAL_TIMEOUT: Duration = Duration::from_secs(6 * 3600);

/// What the per-worker drivers of one job share.
pub struct Shared {
    pub queue: Mutex<VecDeque<u32>>,
    pub results: Mutex<BTreeMap<u32, TrialResult>>,
    pub failure: Mutex<Option<String>>,
    pub changed: tokio::sync::Notify,
}

/// One slot of one worker: takes a trial, queries the worker, records the result; on the
/// worker's disappearance (or a query without a result) puts the trial back and stops.
pub async fn drive(
    session: zenoh::Session,
    instance: String,
    (job_id, total, cancel): (String, u32, Arc<AtomicBool>),
    order: Arc<Vec<u8>>,
    shared: Arc<Shared>,
    mut gone: tokio::sync::watch::Receiver<bool>,
) {
    let key = worker_run(&instance);
    loop {
        if *gone.borrow() || cancel.load(Ordering::Relaxed) {
            return;
        }
        let next = lock(&shared.queue).pop_front();
        let Some(trial) = next else {
            if lock(&shared.results).len() as u32 >= total {
                return;
            }
            // Others' trials are in flight; one may come back if its worker dies.
            tokio::select! {
                _ = gone.changed() => {}
                _ = tokio::time::sleep(Duration::from_millis(100)) => {}
            }
            continue;
        };
        let outcome = tokio::select! {
            r = query_trial(&session, &key, trial, &order) => r,
            _ = gone.wait_for(|g| *g) => Err(Lost("worker gone".into())),
        };
        match outcome {
            Ok(r) => {
                lock(&shared.results).insert(trial, r);
            }
            Err(Lost(why)) => {
                tracing::warn!(job = %job_id, worker = %instance, trial, "trial lost ({why}): re-queued");
                lock(&shared.queue).push_front(trial);
                shared.changed.notify_one();
                return;
            }
            Err(Failed(why)) => {
                lock(&shared.failure).get_or_insert(format!("trial {trial} on {instance}: {why}"));
            }
        }
        shared.changed.notify_one();
    }
}

enum TrialError {
    /// The worker went away: run the trial elsewhere.
    Lost(String),
    /// The trial itself failed (deterministic: re-running would fail again).
    Failed(String),
}
use TrialError::{Failed, Lost};

async fn query_trial(
    session: &zenoh::Session,
    key: &str,
    trial: u32,
    order: &[u8],
) -> Result<TrialResult, TrialError> {
    let replies = session
        .get(format!("{key}?trial={trial}"))
        .payload(order.to_vec())
        .timeout(TRIAL_TIMEOUT)
        .await
        .map_err(|e| Lost(e.to_string()))?;
    match replies.recv_async().await {
        Ok(reply) => match reply.result() {
            Ok(sample) => serde_json::from_slice::<TrialResult>(&sample.payload().to_bytes())
                .map_err(|e| Failed(format!("bad trial result: {e}"))),
            Err(e) => {
                let why = String::from_utf8_lossy(&e.payload().to_bytes()).into_owned();
                if why.contains("cancelled") || why.contains("Cancelled") {
                    Err(Lost(why))
                } else {
                    Err(Failed(why))
                }
            }
        },
        Err(_) => Err(Lost("query ended without a reply".into())),
    }
}
