//! The HTTP side: the page, `GET /ws` (a hello, then one frame per tick, latest-value: a slow
//! browser skips frames instead of queueing them), `GET /api/frame`, and the two commands
//! `POST /api/goal` and `POST /api/disturbance` behind the operator token.

use crate::assets;
use crate::auth::{OperatorAuth, Refusal};
use crate::commands::{self, Command};
use axum::Router;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use handsync_bus::metrics::{Counter, Gauge, MetricsRegistry};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tokio::sync::{mpsc, watch};

/// Most WebSocket clients served at once.
pub const MAX_CLIENTS: usize = 64;
/// Largest command body, bytes.
pub const MAX_BODY: usize = 16 * 1024;

/// Counters of the web side, exported as Prometheus metrics.
#[derive(Debug, Clone)]
pub struct WebMetrics {
    clients: Gauge,
    frames_sent: Counter,
    commands_sent: Counter,
    commands_refused: Counter,
    ws_refused: Counter,
}

impl WebMetrics {
    /// Registers the web counters in `registry`.
    pub fn new(registry: &MetricsRegistry) -> handsync_bus::BusResult<Self> {
        Ok(Self {
            clients: registry.gauge(
                "handsync_monitor_ws_clients",
                "WebSocket clients connected.",
            )?,
            frames_sent: registry.counter(
                "handsync_monitor_frames_sent_total",
                "Frames sent to WebSocket clients.",
            )?,
            commands_sent: registry.counter(
                "handsync_monitor_commands_total",
                "Operator commands accepted and queued for publishing.",
            )?,
            commands_refused: registry.counter(
                "handsync_monitor_commands_refused_total",
                "Operator commands refused (read-only, authentication or bad input).",
            )?,
            ws_refused: registry.counter(
                "handsync_monitor_ws_refused_total",
                "WebSocket upgrades refused: opened by a page of another origin.",
            )?,
        })
    }
}

/// What the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The latest frame, as JSON.
    pub frames: watch::Receiver<Arc<str>>,
    /// The hello message, as JSON.
    pub hello: Arc<str>,
    /// Who may send commands.
    pub auth: OperatorAuth,
    /// Where accepted commands go (the binary publishes them).
    pub commands: mpsc::Sender<Command>,
    /// Counters.
    pub metrics: WebMetrics,
    clients: Arc<AtomicUsize>,
}

impl AppState {
    /// Shared state of the app.
    pub fn new(
        frames: watch::Receiver<Arc<str>>,
        hello: Arc<str>,
        auth: OperatorAuth,
        commands: mpsc::Sender<Command>,
        metrics: WebMetrics,
    ) -> Self {
        Self {
            frames,
            hello,
            auth,
            commands,
            metrics,
            clients: Arc::new(AtomicUsize::new(0)),
        }
    }
}

/// The whole app.
pub fn router(state: AppState) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { page(assets::INDEX_HTML, "text/html; charset=utf-8") }),
        )
        .route(
            "/app.js",
            get(|| async { page(assets::APP_JS, "text/javascript; charset=utf-8") }),
        )
        .route(
            "/style.css",
            get(|| async { page(assets::STYLE_CSS, "text/css; charset=utf-8") }),
        )
        .route("/ws", get(ws))
        .route("/api/frame", get(latest_frame))
        .route("/api/hello", get(hello))
        .route("/api/login", post(login))
        .route("/api/goal", post(goal))
        .route("/api/disturbance", post(disturbance))
        .layer(axum::extract::DefaultBodyLimit::max(MAX_BODY))
        .with_state(state)
}

fn page(body: &'static str, content_type: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

fn json(status: StatusCode, body: String) -> Response {
    (status, [(header::CONTENT_TYPE, "application/json")], body).into_response()
}

fn error(status: StatusCode, why: &str) -> Response {
    json(status, serde_json::json!({ "error": why }).to_string())
}

async fn latest_frame(State(s): State<AppState>) -> Response {
    let f = s.frames.borrow().clone();
    json(StatusCode::OK, f.to_string())
}

async fn hello(State(s): State<AppState>) -> Response {
    json(StatusCode::OK, s.hello.to_string())
}

fn authorise(s: &AppState, headers: &HeaderMap) -> Result<(), Response> {
    let given = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok());
    s.auth.check(given).map_err(|r| {
        s.metrics.commands_refused.inc();
        match r {
            Refusal::ReadOnly => error(
                StatusCode::FORBIDDEN,
                "read-only monitor: start it with an operator token (HANDSYNC_MONITOR_TOKEN or --operator-token-file) to enable commands",
            ),
            Refusal::Missing | Refusal::Wrong => {
                let mut r = error(StatusCode::UNAUTHORIZED, "operator token missing or wrong");
                r.headers_mut().insert(
                    header::WWW_AUTHENTICATE,
                    HeaderValue::from_static("Bearer realm=\"handsync-monitor\""),
                );
                r
            }
        }
    })
}

async fn login(State(s): State<AppState>, headers: HeaderMap) -> Response {
    match authorise(&s, &headers) {
        Ok(()) => StatusCode::NO_CONTENT.into_response(),
        Err(r) => r,
    }
}

async fn send(
    s: &AppState,
    headers: &HeaderMap,
    body: &[u8],
    parse: fn(&[u8]) -> crate::MonitorResult<Command>,
) -> Response {
    if let Err(r) = authorise(s, headers) {
        return r;
    }
    let cmd = match parse(body) {
        Ok(c) => c,
        Err(e) => {
            s.metrics.commands_refused.inc();
            return error(StatusCode::BAD_REQUEST, &e.to_string());
        }
    };
    let what = cmd.describe();
    match s.commands.try_send(cmd) {
        Ok(()) => {
            s.metrics.commands_sent.inc();
            tracing::info!("operator command: {what}");
            json(
                StatusCode::ACCEPTED,
                serde_json::json!({ "sent": what }).to_string(),
            )
        }
        Err(_) => error(
            StatusCode::SERVICE_UNAVAILABLE,
            "command queue full or closed, try again",
        ),
    }
}

async fn goal(State(s): State<AppState>, headers: HeaderMap, body: Bytes) -> Response {
    send(&s, &headers, &body, commands::parse_goal).await
}

async fn disturbance(State(s): State<AppState>, headers: HeaderMap, body: Bytes) -> Response {
    send(&s, &headers, &body, commands::parse_disturbance).await
}

/// Whether a WebSocket may open: a browser names the page that opens it in `Origin`, and only
/// the dashboard's own page (`http://` or `https://` + this request's `Host`) may read the bus
/// through it, not another site the operator has open. A request without `Origin` is not a
/// browser page's (tools, tests) and is let in; `Origin: null` is refused.
pub fn origin_allowed(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return true;
    };
    let (Ok(origin), Some(Ok(host))) = (
        origin.to_str(),
        headers.get(header::HOST).map(|h| h.to_str()),
    ) else {
        return false;
    };
    origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .is_some_and(|o| o.eq_ignore_ascii_case(host))
}

async fn ws(State(s): State<AppState>, headers: HeaderMap, upgrade: WebSocketUpgrade) -> Response {
    if !origin_allowed(&headers) {
        s.metrics.ws_refused.inc();
        let shown: String = headers
            .get(header::ORIGIN)
            .and_then(|o| o.to_str().ok())
            .unwrap_or("?")
            .chars()
            .take(100)
            .collect();
        // Logged once per burst: at most once a second.
        static LAST_LOG_S: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let now_s = handsync_bus::wall_clock_ns() / 1_000_000_000;
        if LAST_LOG_S.swap(now_s, Ordering::Relaxed) != now_s {
            tracing::warn!("WebSocket from origin {shown:?} refused (not the dashboard's page)");
        }
        return error(
            StatusCode::FORBIDDEN,
            "WebSocket refused: opened by a page of another origin than the dashboard",
        );
    }
    if s.clients.fetch_add(1, Ordering::SeqCst) >= MAX_CLIENTS {
        s.clients.fetch_sub(1, Ordering::SeqCst);
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "too many dashboard clients",
        );
    }
    upgrade.on_upgrade(move |socket| async move {
        s.metrics
            .clients
            .set(s.clients.load(Ordering::SeqCst) as f64);
        stream(socket, &s).await;
        let left = s.clients.fetch_sub(1, Ordering::SeqCst) - 1;
        s.metrics.clients.set(left as f64);
    })
}

async fn stream(mut socket: WebSocket, s: &AppState) {
    let mut frames = s.frames.clone();
    frames.mark_changed();
    if socket
        .send(Message::Text(s.hello.as_ref().into()))
        .await
        .is_err()
    {
        return;
    }
    loop {
        tokio::select! {
            changed = frames.changed() => {
                if changed.is_err() {
                    break;
                }
                let f = frames.borrow_and_update().clone();
                if socket.send(Message::Text(f.as_ref().into())).await.is_err() {
                    break;
                }
                s.metrics.frames_sent.inc();
            }
            m = socket.recv() => match m {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                _ => {}
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::Body;
    use axum::http::Request;
    use tower::ServiceExt;

    #[test]
    fn only_the_dashboards_own_page_opens_the_websocket() {
        let with = |pairs: &[(header::HeaderName, &str)]| {
            let mut h = HeaderMap::new();
            for (k, v) in pairs {
                h.insert(k.clone(), HeaderValue::from_str(v).unwrap());
            }
            origin_allowed(&h)
        };
        let host = (header::HOST, "127.0.0.1:8080");
        assert!(
            with(std::slice::from_ref(&host)),
            "no Origin: not a browser page"
        );
        assert!(with(&[
            host.clone(),
            (header::ORIGIN, "http://127.0.0.1:8080")
        ]));
        assert!(with(&[
            host.clone(),
            (header::ORIGIN, "https://127.0.0.1:8080")
        ]));
        for bad in [
            "http://evil.example",
            "http://127.0.0.1:8081",
            "http://127.0.0.1:8080.evil.example",
            "null",
            "file://",
        ] {
            assert!(!with(&[host.clone(), (header::ORIGIN, bad)]), "{bad}");
        }
        assert!(
            !with(&[(header::ORIGIN, "http://127.0.0.1:8080")]),
            "no Host"
        );
    }

    fn app(auth: OperatorAuth) -> (Router, mpsc::Receiver<Command>, MetricsRegistry) {
        let (_tx, frames) = watch::channel(Arc::<str>::from("{\"type\":\"frame\",\"seq\":7}"));
        let (ctx, crx) = mpsc::channel(4);
        let reg = MetricsRegistry::default();
        let state = AppState::new(
            frames,
            Arc::from("{\"type\":\"hello\"}"),
            auth,
            ctx,
            WebMetrics::new(&reg).unwrap(),
        );
        (router(state), crx, reg)
    }

    async fn call(app: &Router, req: Request<Body>) -> (StatusCode, String) {
        let r = app.clone().oneshot(req).await.unwrap();
        let status = r.status();
        let body = axum::body::to_bytes(r.into_body(), 1 << 20).await.unwrap();
        (status, String::from_utf8_lossy(&body).into_owned())
    }

    fn post(path: &str, token: Option<&str>, body: &str) -> Request<Body> {
        let mut b = Request::post(path).header("content-type", "application/json");
        if let Some(t) = token {
            b = b.header("authorization", format!("Bearer {t}"));
        }
        b.body(Body::from(body.to_string())).unwrap()
    }

    const GOAL: &str = r#"{"name":"grasp","z_desired":1.0}"#;
    const PUSH: &str = r#"{"kind":"push_object","duration_s":0.2,"vector":[0,0,1]}"#;

    #[tokio::test]
    async fn serves_the_page_and_the_latest_frame() {
        let (app, _, _) = app(OperatorAuth::read_only());
        let (s, body) = call(&app, Request::get("/").body(Body::empty()).unwrap()).await;
        assert_eq!(s, StatusCode::OK);
        assert!(body.contains("<canvas"));
        let (s, body) = call(&app, Request::get("/app.js").body(Body::empty()).unwrap()).await;
        assert_eq!(s, StatusCode::OK);
        assert!(body.contains("WebSocket"));
        let (s, body) = call(
            &app,
            Request::get("/api/frame").body(Body::empty()).unwrap(),
        )
        .await;
        assert_eq!(
            (s, body.as_str()),
            (StatusCode::OK, "{\"type\":\"frame\",\"seq\":7}")
        );
        let (s, _) = call(&app, Request::get("/nope").body(Body::empty()).unwrap()).await;
        assert_eq!(s, StatusCode::NOT_FOUND);
    }

    #[tokio::test]
    async fn read_only_rejects_every_command() {
        let (app, mut rx, reg) = app(OperatorAuth::read_only());
        for path in ["/api/goal", "/api/disturbance", "/api/login"] {
            let (s, body) = call(&app, post(path, Some("whatever-token"), GOAL)).await;
            assert_eq!(s, StatusCode::FORBIDDEN, "{path}");
            assert!(body.contains("read-only"));
        }
        assert!(rx.try_recv().is_err(), "nothing was sent");
        let mut text = String::new();
        reg.render_into("", &mut text);
        assert!(
            text.contains("handsync_monitor_commands_refused_total{} 3"),
            "{text}"
        );
    }

    #[tokio::test]
    async fn commands_need_the_token_and_valid_bodies() {
        let (app, mut rx, _) = app(OperatorAuth::with_token("operator-secret").unwrap());
        let (s, _) = call(&app, post("/api/goal", None, GOAL)).await;
        assert_eq!(s, StatusCode::UNAUTHORIZED);
        let (s, _) = call(&app, post("/api/disturbance", Some("wrong-secret"), PUSH)).await;
        assert_eq!(s, StatusCode::UNAUTHORIZED);
        assert!(rx.try_recv().is_err());

        let (s, _) = call(&app, post("/api/login", Some("operator-secret"), "")).await;
        assert_eq!(s, StatusCode::NO_CONTENT);
        let (s, body) = call(&app, post("/api/goal", Some("operator-secret"), GOAL)).await;
        assert_eq!(s, StatusCode::ACCEPTED, "{body}");
        assert!(matches!(rx.try_recv().unwrap(), Command::Goal(g) if g.name == "grasp"));
        let (s, _) = call(
            &app,
            post("/api/disturbance", Some("operator-secret"), PUSH),
        )
        .await;
        assert_eq!(s, StatusCode::ACCEPTED);
        assert!(matches!(rx.try_recv().unwrap(), Command::Disturbance(_)));

        let (s, body) = call(
            &app,
            post(
                "/api/goal",
                Some("operator-secret"),
                r#"{"name":"x","z_desired":2}"#,
            ),
        )
        .await;
        assert_eq!(s, StatusCode::BAD_REQUEST);
        assert!(body.contains("outside [0, 1]"));
        let big = format!("{{\"name\":\"{}\"}}", "a".repeat(MAX_BODY * 2));
        let (s, _) = call(&app, post("/api/goal", Some("operator-secret"), &big)).await;
        assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE);
        assert!(rx.try_recv().is_err(), "nothing more was sent");
        let r = app
            .clone()
            .oneshot(Request::get("/api/goal").body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::METHOD_NOT_ALLOWED);
    }
}
