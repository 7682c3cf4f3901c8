//! The runner's own peer on an isolated loopback bus: it listens on the rendezvous every
//! service it starts connects to (multicast scouting off; gossip over it lets the services
//! mesh directly, as under `handsync demo`).

use handsync_bus::{BusConfig, BusLayer, Mode, Node, NodeOptions, testing::free_port};

use super::error::RunError;

/// Opens the runner's node of job `job` (`lab/lab-<pid>-<job>`) on `listen`, or on a free
/// loopback port; returns the node and the rendezvous.
pub async fn open(
    hand: &str,
    listen: Option<&str>,
    job: usize,
) -> Result<(Node, String), RunError> {
    let rendezvous = match listen {
        Some(l) => l.to_string(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let cfg = BusConfig::from_layers(
        BusLayer::default(),
        BusLayer::default(),
        BusLayer {
            hand: Some(hand.to_string()),
            mode: Some(Mode::Peer),
            connect: Some(vec![]),
            listen: Some(vec![rendezvous.clone()]),
            multicast_scouting: Some(false),
            ..Default::default()
        },
    )?;
    let session = zenoh::open(cfg.to_zenoh()?)
        .await
        .map_err(|e| handsync_bus::BusError::Zenoh(e.to_string()))?;
    let node = Node::with_session(
        session,
        hand,
        "lab",
        &format!("lab-{}-{job}", std::process::id()),
        NodeOptions::default(),
    )
    .await?;
    Ok((node, rendezvous))
}
