//! Prometheus metrics of a node: its [`KeyStats`](crate::KeyStats) counters plus the counters
//! and gauges a service registers, in the Prometheus text exposition format (version 0.0.4),
//! served on a plain HTTP port (`--metrics 127.0.0.1:9100`, `HANDSYNC_METRICS`).
//!
//! The HTTP side is deliberately tiny (one `GET /metrics`, `Connection: close`, bounded
//! request size and time): it is a scrape target, not a web server.

use crate::error::{BusError, BusResult};
use crate::stats::StatsRegistry;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

/// Longest request head accepted.
const MAX_REQUEST: usize = 8 * 1024;
/// A client gets this long to send its request.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);
/// Content type of the text exposition format.
pub const CONTENT_TYPE: &str = "text/plain; version=0.0.4; charset=utf-8";

/// Events a service counts and warns about without flooding its log (values refused, values
/// clamped): each counted on a [`Counter`], logged at most once a second with how many came
/// since the last warning, so a flood of them costs a log line a second.
#[derive(Debug)]
pub struct CountedWarning {
    label: &'static str,
    counter: Counter,
    last_log: Mutex<(Option<Instant>, u64)>,
}

impl CountedWarning {
    /// Events counted on `counter`, logged with `label` (what happened, or where).
    pub fn new(counter: Counter, label: &'static str) -> Self {
        Self {
            label,
            counter,
            last_log: Mutex::new((None, 0)),
        }
    }

    /// Counts `n` events described by `what`; logs them unless the last warning is under 1 s
    /// old.
    pub fn on(&self, n: u64, what: &dyn std::fmt::Display) {
        self.counter.add(n);
        let Ok(mut g) = self.last_log.lock() else {
            return;
        };
        let now = Instant::now();
        g.1 += n;
        if g.0
            .is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1))
        {
            tracing::warn!(
                count = g.1,
                "{}: {what} (and any others since the last warning)",
                self.label
            );
            *g = (Some(now), 0);
        }
    }
}

/// Messages a service refused after the bus accepted them (a value its mapping cannot use):
/// a [`CountedWarning`] of one per message, logged as "dropped".
#[derive(Debug)]
pub struct RefusalCounter(CountedWarning);

impl RefusalCounter {
    /// Refusals counted on `counter`, logged with `label` (what was refused, or where).
    pub fn new(counter: Counter, label: &'static str) -> Self {
        Self(CountedWarning::new(counter, label))
    }

    /// Counts one refusal for reason `why`; logs it unless the last warning is under 1 s old.
    pub fn on(&self, why: &dyn std::fmt::Display) {
        self.0.on(1, &format_args!("dropped: {why}"));
    }
}

/// A monotonically increasing counter registered with a [`MetricsRegistry`].
#[derive(Debug, Clone)]
pub struct Counter(Arc<AtomicU64>);

impl Counter {
    /// Adds one.
    pub fn inc(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
    /// Adds `n`.
    pub fn add(&self, n: u64) {
        self.0.fetch_add(n, Ordering::Relaxed);
    }
    /// Raises the counter to `total` if it is below (for totals counted elsewhere).
    pub fn set_total(&self, total: u64) {
        self.0.fetch_max(total, Ordering::Relaxed);
    }
    /// The current value.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// A value that goes up and down, registered with a [`MetricsRegistry`].
#[derive(Debug, Clone)]
pub struct Gauge(Arc<AtomicU64>);

impl Gauge {
    /// Sets the value.
    pub fn set(&self, v: f64) {
        self.0.store(v.to_bits(), Ordering::Relaxed);
    }
    /// The current value.
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Counter,
    Gauge,
}

#[derive(Debug)]
struct Family {
    help: String,
    kind: Kind,
    series: BTreeMap<String, Arc<AtomicU64>>,
}

/// Service-specific counters and gauges (deadline misses, solve times, ...).
#[derive(Debug, Default, Clone)]
pub struct MetricsRegistry {
    families: Arc<Mutex<BTreeMap<String, Family>>>,
}

fn valid_name(name: &str, colon: bool) -> bool {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || (colon && c == ':'));
    first_ok && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || (colon && c == ':'))
}

/// Escapes a label value: backslash, double quote and newline.
pub fn escape_label(value: &str) -> String {
    let mut out = String::with_capacity(value.len());
    for c in value.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out
}

fn label_set(labels: &[(&str, &str)]) -> BusResult<String> {
    let mut parts = Vec::with_capacity(labels.len());
    for (k, v) in labels {
        if !valid_name(k, false) || k.starts_with("__") {
            return Err(BusError::Config(format!("invalid metric label name {k:?}")));
        }
        parts.push(format!("{k}=\"{}\"", escape_label(v)));
    }
    Ok(parts.join(","))
}

fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == f64::INFINITY {
        "+Inf".into()
    } else if v == f64::NEG_INFINITY {
        "-Inf".into()
    } else {
        format!("{v}")
    }
}

impl MetricsRegistry {
    fn register(
        &self,
        name: &str,
        help: &str,
        kind: Kind,
        labels: &[(&str, &str)],
    ) -> BusResult<Arc<AtomicU64>> {
        if !valid_name(name, true) {
            return Err(BusError::Config(format!("invalid metric name {name:?}")));
        }
        let labels = label_set(labels)?;
        let mut families = self
            .families
            .lock()
            .map_err(|_| BusError::Config("metrics registry poisoned".into()))?;
        let family = families.entry(name.to_string()).or_insert_with(|| Family {
            help: help.to_string(),
            kind,
            series: BTreeMap::new(),
        });
        if family.kind != kind {
            return Err(BusError::Config(format!(
                "metric {name} is already registered as a {:?}",
                family.kind
            )));
        }
        let initial = match kind {
            Kind::Counter => 0,
            Kind::Gauge => 0f64.to_bits(),
        };
        Ok(family
            .series
            .entry(labels)
            .or_insert_with(|| Arc::new(AtomicU64::new(initial)))
            .clone())
    }

    /// A counter `name` (registering it twice returns the same counter).
    pub fn counter(&self, name: &str, help: &str) -> BusResult<Counter> {
        self.counter_with(name, help, &[])
    }
    /// A counter `name{labels}`.
    pub fn counter_with(
        &self,
        name: &str,
        help: &str,
        labels: &[(&str, &str)],
    ) -> BusResult<Counter> {
        self.register(name, help, Kind::Counter, labels)
            .map(Counter)
    }
    /// A gauge `name`.
    pub fn gauge(&self, name: &str, help: &str) -> BusResult<Gauge> {
        self.gauge_with(name, help, &[])
    }
    /// A gauge `name{labels}`.
    pub fn gauge_with(&self, name: &str, help: &str, labels: &[(&str, &str)]) -> BusResult<Gauge> {
        self.register(name, help, Kind::Gauge, labels).map(Gauge)
    }

    /// Appends every registered family; `base` labels (service, instance) go first on each series.
    pub fn render_into(&self, base: &str, out: &mut String) {
        let Ok(families) = self.families.lock() else {
            return;
        };
        for (name, f) in families.iter() {
            let kind = match f.kind {
                Kind::Counter => "counter",
                Kind::Gauge => "gauge",
            };
            let _ = writeln!(out, "# HELP {name} {}", f.help.replace('\n', " "));
            let _ = writeln!(out, "# TYPE {name} {kind}");
            for (labels, v) in &f.series {
                let raw = v.load(Ordering::Relaxed);
                let value = match f.kind {
                    Kind::Counter => raw.to_string(),
                    Kind::Gauge => fmt_value(f64::from_bits(raw)),
                };
                let sep = if base.is_empty() || labels.is_empty() {
                    ""
                } else {
                    ","
                };
                let _ = writeln!(out, "{name}{{{base}{sep}{labels}}} {value}");
            }
        }
    }
}

/// What a metrics endpoint renders: one node's identity, its per-key counters and its own
/// registry.
#[derive(Debug, Clone)]
pub struct MetricsSource {
    /// Service name (`sim`).
    pub service: String,
    /// Instance name (`left`).
    pub instance: String,
    /// Start of the node, for the uptime gauge.
    pub started: Instant,
    /// The node's per-key counters.
    pub stats: StatsRegistry,
    /// The service's own counters and gauges.
    pub metrics: MetricsRegistry,
}

impl MetricsSource {
    /// The whole exposition: bus counters per key (summed over subscriptions of one key),
    /// uptime, then the service's registry.
    pub fn render(&self) -> String {
        let base = format!(
            "service=\"{}\",instance=\"{}\"",
            escape_label(&self.service),
            escape_label(&self.instance)
        );
        let mut per_key: BTreeMap<String, [u64; 4]> = BTreeMap::new();
        for c in self.stats.snapshot() {
            let e = per_key.entry(c.key).or_default();
            e[0] += c.received;
            e[1] += c.published;
            e[2] += c.decode_errors;
            e[3] += c.invalid;
        }
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# HELP handsync_uptime_seconds Seconds since the node started.\n# TYPE handsync_uptime_seconds gauge\nhandsync_uptime_seconds{{{base}}} {}",
            self.started.elapsed().as_secs_f64()
        );
        let families = [
            (
                "handsync_messages_received_total",
                "Samples that arrived on a subscribed key.",
            ),
            (
                "handsync_messages_published_total",
                "Samples published on a key.",
            ),
            (
                "handsync_decode_errors_total",
                "Samples dropped because they did not decode.",
            ),
            (
                "handsync_invalid_messages_total",
                "Samples dropped because their content was invalid.",
            ),
        ];
        for (i, (name, help)) in families.iter().enumerate() {
            let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} counter");
            for (key, v) in &per_key {
                let _ = writeln!(
                    out,
                    "{name}{{{base},key=\"{}\"}} {}",
                    escape_label(key),
                    v[i]
                );
            }
        }
        self.metrics.render_into(&base, &mut out);
        out
    }
}

/// A running metrics endpoint; dropping it stops serving.
#[derive(Debug)]
pub struct MetricsServer {
    addr: SocketAddr,
    task: tokio::task::JoinHandle<()>,
}

impl MetricsServer {
    /// The address actually bound (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for MetricsServer {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Serves `source` on `addr`: `GET /metrics` (and `HEAD`); everything else 404/405/400.
pub async fn serve_metrics(addr: SocketAddr, source: MetricsSource) -> BusResult<MetricsServer> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| BusError::Config(format!("metrics: cannot listen on {addr}: {e}")))?;
    let addr = listener
        .local_addr()
        .map_err(|e| BusError::Config(format!("metrics: {e}")))?;
    let source = Arc::new(source);
    let task = tokio::spawn(async move {
        loop {
            let Ok((stream, _)) = listener.accept().await else {
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            };
            let source = source.clone();
            tokio::spawn(async move {
                if let Err(e) = answer(stream, &source).await {
                    tracing::debug!("metrics request failed: {e}");
                }
            });
        }
    });
    tracing::info!("metrics on http://{addr}/metrics");
    Ok(MetricsServer { addr, task })
}

async fn read_head(stream: &mut tokio::net::TcpStream) -> std::io::Result<Option<String>> {
    let mut buf = Vec::with_capacity(512);
    let mut chunk = [0u8; 1024];
    loop {
        let n = stream.read(&mut chunk).await?;
        if n == 0 {
            return Ok(None);
        }
        buf.extend_from_slice(&chunk[..n]);
        if buf.windows(4).any(|w| w == b"\r\n\r\n") || buf.windows(2).any(|w| w == b"\n\n") {
            return Ok(Some(String::from_utf8_lossy(&buf).into_owned()));
        }
        if buf.len() > MAX_REQUEST {
            return Ok(None);
        }
    }
}

/// The status line and body for a request line `METHOD PATH VERSION`.
fn respond(request_line: &str, source: &MetricsSource) -> (&'static str, String, bool) {
    let mut parts = request_line.split_whitespace();
    let (Some(method), Some(target), Some(version)) = (parts.next(), parts.next(), parts.next())
    else {
        return ("400 Bad Request", "bad request\n".into(), false);
    };
    if !version.starts_with("HTTP/1.") {
        return ("400 Bad Request", "bad request\n".into(), false);
    }
    let head = match method {
        "GET" => false,
        "HEAD" => true,
        _ => return ("405 Method Not Allowed", "only GET\n".into(), false),
    };
    let path = target.split('?').next().unwrap_or("");
    match path {
        "/metrics" => ("200 OK", source.render(), head),
        "/" => ("200 OK", "handsync metrics: GET /metrics\n".into(), head),
        _ => ("404 Not Found", "not found: try /metrics\n".into(), head),
    }
}

async fn answer(mut stream: tokio::net::TcpStream, source: &MetricsSource) -> std::io::Result<()> {
    let head = match tokio::time::timeout(REQUEST_TIMEOUT, read_head(&mut stream)).await {
        Ok(r) => r?,
        Err(_) => None,
    };
    let (status, body, head_only) = match head {
        Some(h) => respond(h.lines().next().unwrap_or(""), source),
        None => ("400 Bad Request", "bad request\n".into(), false),
    };
    let mut reply = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {CONTENT_TYPE}\r\nContent-Length: {}\r\n",
        body.len()
    );
    if status.starts_with("405") {
        reply.push_str("Allow: GET, HEAD\r\n");
    }
    reply.push_str("Connection: close\r\n\r\n");
    if !head_only {
        reply.push_str(&body);
    }
    stream.write_all(reply.as_bytes()).await?;
    stream.shutdown().await
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source() -> MetricsSource {
        let stats = StatsRegistry::default();
        let a = stats.register("handsync/left/joints/state");
        let b = stats.register("handsync/left/joints/state");
        a.on_received();
        b.on_received();
        b.on_decode_error(&"bad");
        stats
            .register("handsync/left/joints/command")
            .on_published();
        MetricsSource {
            service: "sim".into(),
            instance: "le\"ft".into(),
            started: Instant::now(),
            stats,
            metrics: MetricsRegistry::default(),
        }
    }

    #[test]
    fn renders_key_counters_summed_per_key() {
        let s = source();
        let text = s.render();
        assert!(text.contains("# TYPE handsync_messages_received_total counter"));
        assert!(text.contains(
            "handsync_messages_received_total{service=\"sim\",instance=\"le\\\"ft\",key=\"handsync/left/joints/state\"} 2"
        ), "{text}");
        assert!(text.contains("handsync_decode_errors_total{service=\"sim\",instance=\"le\\\"ft\",key=\"handsync/left/joints/state\"} 1"));
        assert!(text.contains("handsync_messages_published_total{service=\"sim\",instance=\"le\\\"ft\",key=\"handsync/left/joints/command\"} 1"));
        assert_eq!(
            text.matches("handsync_messages_received_total{").count(),
            2,
            "one series per key"
        );
    }

    #[test]
    fn service_metrics_render_with_labels_and_types() {
        let s = source();
        let misses = s
            .metrics
            .counter("handsync_deadline_misses_total", "Missed deadlines.")
            .unwrap();
        misses.add(3);
        misses.set_total(2);
        assert_eq!(misses.get(), 3);
        let solve = s
            .metrics
            .gauge_with("handsync_solve_seconds", "Last solve.", &[("solver", "lp")])
            .unwrap();
        solve.set(0.25);
        s.metrics
            .gauge("handsync_nan", "not a number")
            .unwrap()
            .set(f64::NAN);
        let text = s.render();
        assert!(text.contains("# TYPE handsync_deadline_misses_total counter"));
        assert!(
            text.contains(
                "handsync_deadline_misses_total{service=\"sim\",instance=\"le\\\"ft\"} 3"
            )
        );
        assert!(text.contains(
            "handsync_solve_seconds{service=\"sim\",instance=\"le\\\"ft\",solver=\"lp\"} 0.25"
        ));
        assert!(text.contains("} NaN"));
    }

    #[test]
    fn bad_names_and_kind_clashes_are_errors() {
        let r = MetricsRegistry::default();
        assert!(r.counter("9bad", "").is_err());
        assert!(r.counter("bad-name", "").is_err());
        assert!(r.counter_with("ok", "", &[("__x", "v")]).is_err());
        r.counter("dual", "").unwrap();
        assert!(r.gauge("dual", "").is_err());
        let a = r.counter("same", "").unwrap();
        r.counter("same", "").unwrap().inc();
        assert_eq!(a.get(), 1, "registering twice returns the same series");
    }

    #[test]
    fn request_routing() {
        let s = source();
        assert_eq!(respond("GET /metrics HTTP/1.1", &s).0, "200 OK");
        assert!(respond("HEAD /metrics HTTP/1.1", &s).2);
        assert_eq!(respond("GET /nope HTTP/1.1", &s).0, "404 Not Found");
        assert_eq!(
            respond("POST /metrics HTTP/1.1", &s).0,
            "405 Method Not Allowed"
        );
        assert_eq!(respond("garbage", &s).0, "400 Bad Request");
        assert_eq!(respond("GET /metrics SPDY/3", &s).0, "400 Bad Request");
    }

    #[tokio::test]
    async fn serves_over_http() {
        let s = source();
        let server = serve_metrics("127.0.0.1:0".parse().unwrap(), s)
            .await
            .unwrap();
        let mut c = tokio::net::TcpStream::connect(server.local_addr())
            .await
            .unwrap();
        c.write_all(b"GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n")
            .await
            .unwrap();
        let mut reply = String::new();
        tokio::time::timeout(Duration::from_secs(5), c.read_to_string(&mut reply))
            .await
            .unwrap()
            .unwrap();
        assert!(reply.starts_with("HTTP/1.1 200 OK\r\n"), "{reply}");
        assert!(reply.contains("version=0.0.4"));
        assert!(reply.contains("handsync_uptime_seconds{service=\"sim\""));
        // A second server on the same port is a clear error.
        let again = serve_metrics(server.local_addr(), source()).await;
        assert!(again.unwrap_err().to_string().contains("cannot listen on"));
    }
}
