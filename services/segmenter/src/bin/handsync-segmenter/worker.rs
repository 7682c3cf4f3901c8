//! Every segmenter process is a worker: a queryable `handsync/segmenter/workers/<instance>/run`
//! runs one trial per query and replies with its `TrialResult` as JSON; a liveliness token
//! `handsync/segmenter/alive/<instance>` (declared after the queryable) announces it.
//!
//! Query: selector parameter `trial=<index>`, payload a JSON [`WorkOrder`] (the job's
//! standardised data and sampler settings: the same bytes for every trial of a job). A trial
//! depends only on (data, settings, seed, trial index), so any worker gives the same result.

use handsync_bus::zenoh;
use std::collections::HashMap;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use handsync_bus::segmenter;
use handsync_segmenter::{Observations, SamplerSettings, TrialResult, run_trial};

/// `handsync/segmenter`, derived from the bus crate's keys.
pub fn segmenter_root() -> String {
    segmenter::workers_alive()
        .trim_end_matches("/alive/**")
        .to_string()
}

/// Liveliness token of one worker.
pub fn worker_alive(instance: &str) -> String {
    format!(
        "{}/{instance}",
        segmenter::workers_alive().trim_end_matches("/**")
    )
}

/// The run queryable of one worker.
pub fn worker_run(instance: &str) -> String {
    format!("{}/workers/{instance}/run", segmenter_root())
}

/// What a worker needs to run any trial of a job.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WorkOrder {
    pub job_id: String,
    pub seed: u64,
    pub sampler: SamplerSettings,
    /// Already standardised (the worker does not transform it again).
    pub data: Observations,
}

/// Cancel flags of the jobs this worker runs trials for.
#[derive(Clone, Default)]
pub struct CancelFlags(Arc<Mutex<HashMap<String, Arc<AtomicBool>>>>);

impl CancelFlags {
    /// The flag of `job_id` (created unset).
    pub fn of(&self, job_id: &str) -> Arc<AtomicBool> {
        match self.0.lock() {
            Ok(mut m) => m.entry(job_id.to_string()).or_default().clone(),
            Err(_) => Arc::new(AtomicBool::new(false)),
        }
    }

    /// Stops every trial of every job (shutdown).
    pub fn cancel_all(&self) {
        if let Ok(m) = self.0.lock() {
            for f in m.values() {
                f.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }
}

/// Runs one trial of a work order (blocking).
pub fn run_order(
    order: &WorkOrder,
    trial: u32,
    cancel: &AtomicBool,
) -> Result<TrialResult, String> {
    order
        .sampler
        .validate(order.data.dim())
        .map_err(|e| e.to_string())?;
    run_trial(
        &order.data,
        &order.sampler,
        order.seed,
        trial,
        &mut |_| {},
        cancel,
    )
    .map_err(|e| e.to_string())
}

async fn handle(
    query: zenoh::query::Query,
    permits: Arc<tokio::sync::Semaphore>,
    cancels: CancelFlags,
) {
    let trial = query
        .parameters()
        .get("trial")
        .and_then(|t| t.parse::<u32>().ok());
    let order = query
        .payload()
        .map(|p| serde_json::from_slice::<WorkOrder>(&p.to_bytes()));
    let reply = match (trial, order) {
        (Some(trial), Some(Ok(order))) => {
            let cancel = cancels.of(&order.job_id);
            match permits.acquire_owned().await {
                Ok(permit) => tokio::task::spawn_blocking(move || {
                    let r = run_order(&order, trial, &cancel);
                    drop(permit);
                    r
                })
                .await
                .unwrap_or_else(|e| Err(format!("trial task failed: {e}"))),
                Err(_) => Err("worker stopping".into()),
            }
        }
        (_, Some(Err(e))) => Err(format!("bad work order: {e}")),
        _ => Err("run query needs ?trial=<index> and a work-order payload".into()),
    };
    let key = query.key_expr().clone();
    let sent = match reply {
        Ok(r) => match serde_json::to_vec(&r) {
            Ok(bytes) => query.reply(key, bytes).await,
            Err(e) => query.reply_err(e.to_string()).await,
        },
        Err(e) => query.reply_err(e).await,
    };
    if let Err(e) = sent {
        tracing::debug!("run reply not sent: {e}");
    }
}

/// Serves the run queryable (until the returned task is aborted or the session closes); at
/// most `threads` trials at once, further queries wait for a slot.
pub async fn serve(
    session: &zenoh::Session,
    instance: &str,
    threads: usize,
    cancels: CancelFlags,
) -> anyhow::Result<tokio::task::JoinHandle<()>> {
    let permits = Arc::new(tokio::sync::Semaphore::new(threads.max(1)));
    let q = session
        .declare_queryable(worker_run(instance))
        .await
        .map_err(|e| anyhow::anyhow!("declaring the run queryable: {e}"))?;
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            tokio::spawn(handle(query, permits.clone(), cancels.clone()));
        }
    }))
}
