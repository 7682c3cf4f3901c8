//! `handsync bus echo <key>`: print decoded messages on any handsync key (like `ros2 topic echo`).

use crate::dynamic;
use anyhow::Result;
use handsync_bus::{BusConfig, message_type_of};
use std::io::Write;

/// What to print and when to stop.
#[derive(Debug, Clone)]
pub struct EchoOptions {
    /// Key expression, wildcards allowed (`handsync/left/**`).
    pub key: String,
    /// Stop after this many messages.
    pub count: Option<u64>,
    /// One JSON object per line instead of text format.
    pub json: bool,
    /// Stop after this long without reaching `count`.
    pub timeout: Option<std::time::Duration>,
}

/// Subscribes and prints until `count` messages, the timeout, or Ctrl-C. Returns how many
/// messages were printed and how many payloads could not be decoded.
pub async fn run(config: &BusConfig, opts: EchoOptions) -> Result<(u64, u64)> {
    let session = zenoh::open(config.to_zenoh()?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let sub = session
        .declare_subscriber(opts.key.clone())
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let (mut printed, mut undecodable) = (0u64, 0u64);
    let deadline = opts.timeout.map(|t| tokio::time::Instant::now() + t);
    let stdout = std::io::stdout();
    // One signal listener for the loop (a new one per pass can miss a SIGTERM between passes).
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        if opts.count.is_some_and(|c| printed >= c) {
            break;
        }
        let next = sub.recv_async();
        let sample = tokio::select! {
            s = next => match s { Ok(s) => s, Err(_) => break },
            _ = &mut shutdown => break,
            _ = async { match deadline { Some(d) => tokio::time::sleep_until(d).await, None => std::future::pending().await } } => break,
        };
        let key = sample.key_expr().as_str().to_string();
        let bytes = sample.payload().to_bytes();
        let line = match message_type_of(&key) {
            Some(ty) => match dynamic::decode(ty, &bytes) {
                Ok(m) if opts.json => format!(
                    "{{\"key\":\"{key}\",\"type\":\"{ty}\",\"message\":{}}}",
                    dynamic::to_json(&m)
                ),
                Ok(m) => format!("{key} [{ty}] {}", dynamic::to_text(&m)),
                Err(e) => {
                    undecodable += 1;
                    format!("{key}: {} bytes, not a valid {ty}: {e}", bytes.len())
                }
            },
            None => {
                undecodable += 1;
                format!(
                    "{key}: {} bytes of a key outside the handsync contract",
                    bytes.len()
                )
            }
        };
        let mut out = stdout.lock();
        if writeln!(out, "{line}").is_err() {
            break; // stdout closed (e.g. piped into head)
        }
        printed += 1;
    }
    let _ = sub.undeclare().await;
    let _ = session.close().await;
    Ok((printed, undecodable))
}
