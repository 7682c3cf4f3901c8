//! `handsync bus ping` / `handsync bus pong`: joint-state round trips through zenoh.
//!
//! The pong side republishes every payload it receives on `…/bus/ping` to `…/bus/pong`
//! unchanged; the ping side sends one joint state at a time and times its echo.

use anyhow::{Context, Result, bail};
use handsync_bus::{BusConfig, Keys, Percentiles};
use handsync_proto::{Header, JointState};
use prost::Message;
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};

/// Serves pongs until Ctrl-C/SIGTERM; announces itself as `alive/pong/<pid>`.
pub async fn pong(config: &BusConfig) -> Result<()> {
    let keys = Keys::new(&config.hand)?;
    let (session, publisher, sub) = open_leg(config, keys.bus_pong(), keys.bus_ping()).await?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive("pong", &std::process::id().to_string())?)
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // One signal listener for the loop (a new one per pass can miss a SIGTERM between passes).
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            s = sub.recv_async() => match s {
                Ok(s) => { let _ = publisher.put(s.payload().clone()).await; }
                Err(_) => break,
            },
            _ = &mut shutdown => break,
        }
    }
    let _ = session.close().await;
    Ok(())
}

/// Round-trip statistics of one ping run.
#[derive(Debug, Clone)]
pub struct PingReport {
    /// Round trips.
    pub rtt: Percentiles,
    /// Pings that got no answer within the per-ping timeout.
    pub lost: u64,
}

/// Sends `count` pings (after `warmup` unmeasured ones) and waits for each echo.
pub async fn ping(
    config: &BusConfig,
    count: usize,
    warmup: usize,
    wait_for_pong: Duration,
) -> Result<PingReport> {
    let keys = Keys::new(&config.hand)?;
    let (session, publisher, sub) = open_leg(config, keys.bus_ping(), keys.bus_pong()).await?;

    // Wait for a responder to match both directions.
    let t0 = Instant::now();
    loop {
        let matched = publisher
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false);
        if matched {
            // Probe until an echo comes back (the pong subscriber on our side must be known too).
            let probe = state(0).encode_to_vec();
            let _ = publisher.put(probe).await;
            if tokio::time::timeout(Duration::from_millis(50), sub.recv_async())
                .await
                .is_ok()
            {
                break;
            }
        }
        if t0.elapsed() > wait_for_pong {
            bail!(
                "no `handsync bus pong` answered on {} within {wait_for_pong:?}",
                keys.bus_ping()
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    while sub.try_recv().ok().flatten().is_some() {}

    let mut rtts = Vec::with_capacity(count);
    let mut lost = 0;
    for i in 0..(warmup + count) as u64 {
        let payload = state(i + 1).encode_to_vec();
        let sent = Instant::now();
        publisher
            .put(payload)
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let got = loop {
            match tokio::time::timeout(Duration::from_secs(1), sub.recv_async()).await {
                Ok(Ok(s)) => {
                    let m = JointState::decode(&*s.payload().to_bytes()).context("pong payload")?;
                    if m.header.map(|h| h.sequence) == Some(i + 1) {
                        break true;
                    }
                }
                _ => break false,
            }
        };
        if !got {
            lost += 1;
        } else if i as usize >= warmup {
            rtts.push(sent.elapsed());
        }
    }
    let _ = session.close().await;
    let rtt = Percentiles::of(&mut rtts).context("no round trip completed")?;
    Ok(PingReport { rtt, lost })
}

/// A session with an express real-time publisher on `out` and a subscriber on `back`.
async fn open_leg(
    config: &BusConfig,
    out: String,
    back: String,
) -> Result<(
    zenoh::Session,
    zenoh::pubsub::Publisher<'static>,
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
)> {
    let err = |e: zenoh::Error| anyhow::anyhow!("{e}");
    let session = zenoh::open(config.to_zenoh()?).await.map_err(err)?;
    let publisher = session
        .declare_publisher(out)
        .priority(Priority::RealTime)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .await
        .map_err(err)?;
    let sub = session.declare_subscriber(back).await.map_err(err)?;
    Ok((session, publisher, sub))
}

fn state(sequence: u64) -> JointState {
    JointState {
        header: Some(Header {
            sequence,
            stamp_ns: handsync_bus::wall_clock_ns(),
            source: "ping".into(),
            clock: 1,
        }),
        position: vec![0.1; 16],
        velocity: vec![0.0; 16],
        measured_torque: vec![0.0; 16],
        wrist_angle: 0.0,
    }
}
