//! `submit`: sends a job over the bus, follows its progress, fetches and prints the result.

use handsync_bus::zenoh;
use std::time::Duration;

use anyhow::{Context, bail};
use handsync_bus::{decode, segmenter};
use handsync_proto::v1 as pb;
use prost::Message;
use zenoh::query::QueryTarget;

use crate::local::JobArgs;

/// Options of `submit`.
#[derive(Debug, Clone, clap::Args)]
pub struct SubmitArgs {
    #[command(flatten)]
    pub job: JobArgs,
    /// Job id (default: generated here).
    #[arg(long)]
    pub job_id: Option<String>,
    /// Give up waiting for the result after this many seconds.
    #[arg(long, default_value_t = 3600)]
    pub timeout_s: u64,
    /// Print the result as JSON (the SegmentationResult fields) instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Sends a query to every matching queryable and returns the first successful reply, or the
/// error replies joined.
pub async fn ask(
    session: &zenoh::Session,
    key: &str,
    payload: Option<Vec<u8>>,
    target: QueryTarget,
    timeout: Duration,
) -> anyhow::Result<Vec<u8>> {
    let mut get = session.get(key).target(target).timeout(timeout);
    if let Some(p) = payload {
        get = get.payload(p);
    }
    let replies = get.await.map_err(|e| anyhow::anyhow!("query {key}: {e}"))?;
    let mut errors = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => return Ok(sample.payload().to_bytes().into_owned()),
            Err(e) => errors.push(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned()),
        }
    }
    if errors.is_empty() {
        bail!("no segmenter answered {key}");
    }
    bail!("{}", errors.join("; "))
}

fn state_name(s: i32) -> String {
    pb::JobState::try_from(s).map_or(format!("{s}"), |s| {
        s.as_str_name().trim_start_matches("JOB_STATE_").to_string()
    })
}

/// Submits, follows progress until the job ends, prints the result.
pub async fn submit(session: &zenoh::Session, args: &SubmitArgs) -> anyhow::Result<()> {
    let id = args.job_id.clone().unwrap_or_else(|| {
        format!(
            "job-{}-{}",
            std::process::id(),
            handsync_bus::wall_clock_ns() / 1_000_000
        )
    });
    let progress_key = segmenter::job_progress(&id)?;
    let progress = session
        .declare_subscriber(progress_key)
        .await
        .map_err(|e| anyhow::anyhow!("progress subscriber: {e}"))?;
    let job = args.job.job(&id)?;
    let reply = ask(
        session,
        &segmenter::jobs_submit(),
        Some(job.encode_to_vec()),
        // One coordinator: the nearest complete jobs/submit queryable.
        QueryTarget::BestMatching,
        Duration::from_secs(30),
    )
    .await
    .context("submit")?;
    let accepted: pb::JobProgress = decode(&reply)?;
    println!(
        "job {} {} ({})",
        accepted.job_id,
        state_name(accepted.state),
        accepted.message
    );
    let deadline = tokio::time::Instant::now() + Duration::from_secs(args.timeout_s);
    let mut last = accepted.state;
    let result_key = segmenter::job_result(&id)?;
    loop {
        let ended = [
            pb::JobState::Done as i32,
            pb::JobState::Failed as i32,
            pb::JobState::Cancelled as i32,
        ]
        .contains(&last);
        if ended {
            break;
        }
        tokio::select! {
            s = progress.recv_async() => {
                let Ok(s) = s else { bail!("progress subscriber closed") };
                match decode::<pb::JobProgress>(&s.payload().to_bytes()) {
                    Ok(p) => {
                        println!("[{}] {}/{} trials, best joint log-lik {:.3}: {}", state_name(p.state), p.trials_done, p.trials_total, p.best_log_likelihood, p.message);
                        last = p.state;
                    }
                    Err(e) => eprintln!("undecodable progress: {e}"),
                }
            }
            // A missed final publication must not hang the client: poll the result too.
            _ = tokio::time::sleep(Duration::from_secs(2)) => {
                if let Ok(b) = ask(session, &result_key, None, QueryTarget::All, Duration::from_secs(5)).await
                    && let Ok(r) = decode::<pb::SegmentationResult>(&b) {
                    last = r.state;
                }
            }
            _ = tokio::time::sleep_until(deadline) => bail!("no result within {} s", args.timeout_s),
        }
    }
    let bytes = ask(
        session,
        &result_key,
        None,
        QueryTarget::All,
        Duration::from_secs(30),
    )
    .await?;
    let r: pb::SegmentationResult = decode(&bytes)?;
    if args.json {
        let seqs: Vec<Vec<u32>> = r
            .state_sequences
            .iter()
            .map(|s| s.data.iter().map(|&v| v as u32).collect())
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "job_id": r.job_id,
                "state": state_name(r.state),
                "num_states": r.num_states,
                "log_likelihood": r.log_likelihood,
                "hamming_error": r.hamming_error,
                "emission": r.emission,
                "state_sequences": seqs,
                "plan_segments": r.plan.as_ref().map_or(0, |p| p.segments.len()),
            })
        );
    } else {
        println!(
            "job {}: {}, emission model {}, states found: {}, joint log-lik {:.3}",
            r.job_id,
            state_name(r.state),
            r.emission,
            r.num_states,
            r.log_likelihood
        );
        if r.hamming_error >= 0.0 {
            println!("Hamming error: {:.2} %", 100.0 * r.hamming_error);
        }
        if let Some(plan) = &r.plan {
            for s in &plan.segments {
                let roles: Vec<String> = ["ff", "mf", "rf", "th"]
                    .iter()
                    .zip(&s.roles)
                    .map(|(f, &r)| {
                        let name = pb::FingerRole::try_from(r)
                            .map_or("?", |r| r.as_str_name())
                            .trim_start_matches("FINGER_ROLE_");
                        format!("{f}={name}")
                    })
                    .collect();
                println!(
                    "  steps {}..{} state {}: {}",
                    s.start_index,
                    s.end_index,
                    s.state,
                    roles.join(" ")
                );
            }
        }
    }
    if r.state != pb::JobState::Done as i32 {
        bail!("job ended {}", state_name(r.state));
    }
    if let Some(path) = &args.job.plan
        && let Some(plan) = &r.plan
    {
        handsync_segmenter::write_atomically(path, &plan.encode_to_vec())
            .with_context(|| format!("writing {}", path.display()))?;
        println!(
            "plan (handsync.v1.TaskPlan, protobuf) written to {}",
            path.display()
        );
    }
    Ok(())
}

/// Cancels a job: prints the coordinator's answer.
pub async fn cancel(session: &zenoh::Session, id: &str) -> anyhow::Result<()> {
    let b = ask(
        session,
        &segmenter::job_cancel(id)?,
        None,
        QueryTarget::All,
        Duration::from_secs(10),
    )
    .await?;
    let p: pb::JobProgress = decode(&b)?;
    println!("job {}: {} ({})", p.job_id, state_name(p.state), p.message);
    Ok(())
}
