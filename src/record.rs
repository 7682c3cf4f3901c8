//! `handsync record` / `handsync replay`: every handsync message in an MCAP file, with its
//! protobuf schema (the compiled `FileDescriptorSet`), so Foxglove and other MCAP tools open it.
//!
//! One MCAP channel per key (topic = the zenoh key), one schema per protobuf type
//! (encoding `protobuf`, name `handsync.v1.<Type>`). `log_time` is the wall-clock receive time;
//! `publish_time` and `sequence` come from the message header when it has one. Payloads are
//! stored byte for byte as they travelled, and replayed the same way — except the command keys
//! (`handsync_bus::is_command_key`: torque commands, goals, plans, disturbances), which replay
//! leaves out unless asked: a recording replayed next to a live hand must not drive it.

use anyhow::{Context, Result, anyhow};
use handsync_bus::{BusConfig, is_command_key, message_type_of, wall_clock_ns};
use prost::Message;
use std::collections::{BTreeMap, HashMap};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Only the header of any handsync message (every message has it as field 1).
#[derive(Clone, PartialEq, prost::Message)]
struct HeaderOnly {
    #[prost(message, optional, tag = "1")]
    header: Option<handsync_proto::Header>,
}

/// What to record and when to stop.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Output file.
    pub out: PathBuf,
    /// Key expression recorded (default `handsync/**`).
    pub key: String,
    /// Stop after this many messages.
    pub count: Option<u64>,
    /// Stop after this long.
    pub duration: Option<Duration>,
}

/// What a recording holds.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordStats {
    /// Messages written.
    pub messages: u64,
    /// Samples on keys outside the handsync contract (not written).
    pub skipped: u64,
    /// Messages per topic.
    pub per_topic: BTreeMap<String, u64>,
    /// Samples the subscriber delivered (written + skipped, unless `count` cut it short).
    pub received: u64,
}

struct Sample {
    key: String,
    payload: Vec<u8>,
    received_ns: u64,
}

/// Writes samples into an MCAP file (off the zenoh threads).
struct McapSink {
    writer: mcap::Writer<BufWriter<std::fs::File>>,
    schemas: HashMap<&'static str, u16>,
    channels: HashMap<String, u16>,
    stats: RecordStats,
}

impl McapSink {
    fn create(path: &Path) -> Result<Self> {
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let writer = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("handsync ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        Ok(Self {
            writer,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            stats: RecordStats::default(),
        })
    }

    fn write(&mut self, s: &Sample) -> Result<()> {
        let Some(ty) = message_type_of(&s.key) else {
            self.stats.skipped += 1;
            return Ok(());
        };
        let schema = match self.schemas.get(ty) {
            Some(id) => *id,
            None => {
                let id =
                    self.writer
                        .add_schema(ty, "protobuf", handsync_proto::FILE_DESCRIPTOR_SET)?;
                self.schemas.insert(ty, id);
                id
            }
        };
        let channel = match self.channels.get(&s.key) {
            Some(id) => *id,
            None => {
                let id = self
                    .writer
                    .add_channel(schema, &s.key, "protobuf", &BTreeMap::new())?;
                self.channels.insert(s.key.clone(), id);
                id
            }
        };
        let header = HeaderOnly::decode(&*s.payload).ok().and_then(|h| h.header);
        let sequence = header.as_ref().map(|h| h.sequence as u32).unwrap_or(0);
        let publish_time = header
            .map(|h| h.stamp_ns)
            .filter(|t| *t > 0)
            .unwrap_or(s.received_ns);
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence,
                log_time: s.received_ns,
                publish_time,
            },
            &s.payload,
        )?;
        self.stats.messages += 1;
        *self.stats.per_topic.entry(s.key.clone()).or_default() += 1;
        Ok(())
    }

    /// Writes the summary and footer, flushes and fsyncs the file: complete on disk.
    fn finish(mut self) -> Result<RecordStats> {
        self.writer.finish()?;
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| anyhow!("flushing the recording: {}", e.error()))?;
        file.sync_all().context("syncing the recording")?;
        Ok(self.stats)
    }
}

/// Records until `count` messages, the duration, or Ctrl-C/SIGTERM. On a signal or at the
/// duration the subscriber is undeclared first, then every sample it had delivered is written
/// (drained) and the file closed complete (summary, footer, fsync): every message received
/// before the signal is in the file.
pub async fn record(config: &BusConfig, opts: RecordOptions) -> Result<RecordStats> {
    // Listening from the start: a signal while the session opens still ends it cleanly.
    let shutdown = handsync_bus::cli::shutdown_signal();
    let session = zenoh::open(config.to_zenoh()?)
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let (tx, rx) = std::sync::mpsc::channel::<Sample>();
    let received = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let counted = received.clone();
    let sub = session
        .declare_subscriber(opts.key.clone())
        .callback(move |s| {
            counted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let _ = tx.send(Sample {
                key: s.key_expr().as_str().to_string(),
                payload: s.payload().to_bytes().into_owned(),
                received_ns: wall_clock_ns(),
            });
        })
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let out = opts.out.clone();
    let count = opts.count;
    let (stop_tx, stop_rx) = std::sync::mpsc::channel::<()>();
    let writer = tokio::task::spawn_blocking(move || -> Result<RecordStats> {
        let mut sink = McapSink::create(&out)?;
        let full = |sink: &McapSink| count.is_some_and(|c| sink.stats.messages >= c);
        loop {
            if full(&sink) {
                break;
            }
            if stop_rx.try_recv().is_ok() {
                // The subscriber is gone: write whatever it delivered before it went.
                while let Ok(s) = rx.try_recv() {
                    if full(&sink) {
                        break;
                    }
                    sink.write(&s)?;
                }
                break;
            }
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(s) => sink.write(&s)?,
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
        sink.finish()
    });
    let deadline = opts.duration.map(|d| tokio::time::Instant::now() + d);
    let mut writer = writer;
    let finished = tokio::select! {
        r = &mut writer => Some(r),
        _ = shutdown => None,
        _ = async { match deadline { Some(d) => tokio::time::sleep_until(d).await, None => std::future::pending().await } } => None,
    };
    // No more samples after this; then the writer drains what was delivered and closes.
    let _ = sub.undeclare().await;
    let result = match finished {
        Some(r) => r,
        None => {
            let _ = stop_tx.send(());
            writer.await
        }
    };
    let _ = session.close().await;
    let mut stats = result.map_err(|e| anyhow!("recorder thread: {e}"))??;
    stats.received = received.load(std::sync::atomic::Ordering::Relaxed);
    Ok(stats)
}

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The recording.
    pub path: PathBuf,
    /// 1.0 replays at the recorded rate, 2.0 twice as fast; 0 as fast as possible.
    pub speed: f64,
    /// Also republish the command keys (`handsync_bus::is_command_key`); off by default.
    pub include_commands: bool,
}

/// What a replay sent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReplayStats {
    /// Messages republished.
    pub sent: u64,
    /// Messages on command keys left out (without `include_commands`).
    pub commands_left_out: u64,
}

/// Republishes every message of a recording on its recorded key (command keys only with
/// `include_commands`).
pub async fn replay(config: &BusConfig, opts: ReplayOptions) -> Result<ReplayStats> {
    if !(opts.speed >= 0.0 && opts.speed.is_finite()) {
        anyhow::bail!("--speed must be a finite number ≥ 0 (got {})", opts.speed);
    }
    let bytes =
        std::fs::read(&opts.path).with_context(|| format!("reading {}", opts.path.display()))?;
    let session = zenoh::open(config.to_zenoh()?)
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let mut publishers: HashMap<String, zenoh::pubsub::Publisher<'static>> = HashMap::new();
    let started = Instant::now();
    let mut first: Option<u64> = None;
    let mut stats = ReplayStats::default();
    for m in mcap::MessageStream::new(&bytes)
        .with_context(|| format!("{} is not an MCAP file", opts.path.display()))?
    {
        let m = m.with_context(|| format!("reading {}", opts.path.display()))?;
        if !opts.include_commands && is_command_key(&m.channel.topic) {
            stats.commands_left_out += 1;
            continue;
        }
        let t0 = *first.get_or_insert(m.log_time);
        if opts.speed > 0.0 {
            let due =
                Duration::from_nanos(((m.log_time.saturating_sub(t0)) as f64 / opts.speed) as u64);
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                tokio::time::sleep(wait).await;
            }
        }
        let topic = m.channel.topic.clone();
        if !publishers.contains_key(&topic) {
            let p = session
                .declare_publisher(topic.clone())
                .await
                .map_err(|e| anyhow!("{e}"))?;
            // Give discovery a moment so the first messages reach subscribers already there.
            let t = Instant::now();
            while t.elapsed() < Duration::from_millis(500)
                && !p
                    .matching_status()
                    .await
                    .map(|m| m.matching())
                    .unwrap_or(false)
            {
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
            publishers.insert(topic.clone(), p);
        }
        if let Some(p) = publishers.get(&topic) {
            p.put(m.data.into_owned())
                .await
                .map_err(|e| anyhow!("{e}"))?;
            stats.sent += 1;
        }
    }
    for (_, p) in publishers {
        let _ = p.undeclare().await;
    }
    let _ = session.close().await;
    Ok(stats)
}
