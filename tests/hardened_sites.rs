//! Two sites on the hardened bus with real zenohd routers: test secrets from gen-secrets.sh
//! (its router-a/ and router-b/ folders: each site router's own certificate, CN=router-a /
//! router-b, extendedKeyUsage serverAuth and clientAuth, signed by the bus's CA), the
//! router.json5 each site router mounts (gen-secrets.sh's, from the tracked
//! deploy/zenoh/hardened/router-site-<a|b>.json5; only its ports rewritten for the host), site
//! A's router connecting to site B's over QUIC with mutual TLS and user/password, and client
//! sessions opened the way every handsync binary opens them (`--zenoh-config <client file>` →
//! `BusConfig::to_zenoh`), each at its own site's router.
//!
//! Checked, each test with routers of its own:
//! - across the link, both ways: the sim at site A publishes joint states the controller at
//!   site B receives, and the controller at B torque commands the sim at A receives (all of
//!   them); the sim's liveliness token at A is seen at B, a forged one is not; the lab at B
//!   queries grasp/solve and only grasp at A answers (a rogue solver at A is sent no query);
//! - every identity at each site puts on one key of every family of `Keys`: at either site
//!   only the owners' messages arrive, from its own site and from the other (a forged joint
//!   state at A never reaches B, a forged command at B never reaches A): each site router
//!   enforces its own clients' allow-lists and admits what the other site's router forwards
//!   (the trust model of router-site-a.json5);
//! - a third router, site A's router config with other credentials on its link to site B: a
//!   certificate of another CA, none, a service's client certificate with router-a's password
//!   (no ACL subject), a service's certificate and password (that service, to the ACL: only
//!   what it may publish arrives), or plain TCP: none of the joint states a client of it
//!   publishes reaches a subscriber at B, while site A's keep arriving (the same third router
//!   with router-a's own certificate and password gets through: the control);
//! - plain TCP from a client to either site router is refused;
//! - the tracked site configs are router.json5 plus the site link only (no zenohd needed).
//!
//! Loopback only, multicast scouting off, free ports, every wait bounded. Needs zenohd with
//! QUIC (`make zenohd`: .deps/zenohd/bin/zenohd, or ZENOHD=path) and openssl; without them it
//! prints SKIPPED (with HANDSYNC_REQUIRE_ZENOHD=1, as in CI, it fails instead).

#[path = "support/hardened.rs"]
mod hardened;

use handsync_bus::testing::within;
use handsync_bus::{Keys, zenoh};
use hardened::{
    IDENTITIES, STEP, Zenohd, alive, ask, assert_refused, bounded, client_config, counting,
    foreign_certificate, free_tcp_udp_port, gen_secrets, key_owners, open_text, password, repo,
    rewrite, serving, test_dir, tools,
};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where a site router listens in its generated config (every interface, UDP 7447).
const LISTEN: &str = "quic/0.0.0.0:7447";
/// Where site A's router connects in its generated config (gen-secrets.sh with
/// SITE_B_ADDR=localhost).
const CONNECT_B: &str = "quic/localhost:7447";

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Site {
    A,
    B,
}

/// Site A's and site B's routers, with fresh secrets; A's connects to B's.
struct Sites {
    dir: PathBuf,
    zenohd: PathBuf,
    a: Zenohd,
    a_port: u16,
    b: Zenohd,
    b_port: u16,
}

/// Site A's generated router config (gen-secrets.sh's router-a/router.json5) listening on
/// `listen` and connecting to `connect`.
fn site_a_config(dir: &Path, listen: &str, connect: &str) -> String {
    let generated = std::fs::read_to_string(dir.join("router-a/router.json5")).unwrap();
    rewrite(&rewrite(&generated, LISTEN, listen), CONNECT_B, connect)
}

fn quic(port: u16) -> String {
    format!("quic/localhost:{port}")
}

impl Sites {
    /// Both routers, up and linked; `None` (after printing SKIPPED) without zenohd or openssl.
    async fn start(name: &str) -> Option<Sites> {
        let zenohd = tools()?;
        let dir = test_dir("sites", name);
        gen_secrets(&dir, &[("SITE_B_ADDR", "localhost")]).await;
        let a_port = free_tcp_udp_port();
        let b_port = loop {
            let p = free_tcp_udp_port();
            if p != a_port {
                break p;
            }
        };
        // Site B first: it only listens.
        let generated = std::fs::read_to_string(dir.join("router-b/router.json5")).unwrap();
        let b_cfg = rewrite(&generated, LISTEN, &format!("quic/127.0.0.1:{b_port}"));
        let mut b = Zenohd::spawn(&zenohd, &dir, "site-b", &b_cfg);
        b.wait_up(
            "observer-b",
            &client_config(&dir, "observer", &quic(b_port)),
        )
        .await;
        let a_cfg = site_a_config(&dir, &format!("quic/127.0.0.1:{a_port}"), &quic(b_port));
        let mut a = Zenohd::spawn(&zenohd, &dir, "site-a", &a_cfg);
        a.wait_up(
            "observer-a",
            &client_config(&dir, "observer", &quic(a_port)),
        )
        .await;
        let sites = Sites {
            dir,
            zenohd,
            a,
            a_port,
            b,
            b_port,
        };
        sites.wait_linked().await;
        Some(sites)
    }

    fn port(&self, site: Site) -> u16 {
        match site {
            Site::A => self.a_port,
            Site::B => self.b_port,
        }
    }

    fn logs(&self) -> String {
        format!(
            "site A's router:\n{}\nsite B's router:\n{}",
            self.a.log(),
            self.b.log()
        )
    }

    /// A session of `identity` at `site`'s router, with its own certificate and password.
    async fn open(&self, site: Site, identity: &str) -> zenoh::Session {
        let text = client_config(&self.dir, identity, &quic(self.port(site)));
        open_text(&self.dir, &format!("{identity}-{site:?}"), &text)
            .await
            .unwrap_or_else(|e| panic!("{identity}'s session at {site:?}: {e}\n{}", self.logs()))
    }

    /// Until the observer's ping at site A reaches an observer at site B (the link is up and
    /// B's subscription reached A), bounded.
    async fn wait_linked(&self) {
        let t0 = Instant::now();
        let at_a = self.open(Site::A, "observer").await;
        let at_b = self.open(Site::B, "observer").await;
        let key = Keys::new("left").unwrap().bus_ping();
        let (sub, got) = counting(&at_b, &key).await;
        let mut linked = false;
        while t0.elapsed() < 3 * STEP {
            bounded("probe put", at_a.put(key.clone(), "link probe"))
                .await
                .unwrap();
            tokio::time::sleep(Duration::from_millis(100)).await;
            if got.lock().unwrap().contains_key("link probe") {
                linked = true;
                break;
            }
        }
        assert!(
            linked,
            "site A's router never linked to site B's:\n{}",
            self.logs()
        );
        eprintln!("site routers linked in {} ms", t0.elapsed().as_millis());
        drop(sub);
        for s in [at_a, at_b] {
            let _ = within(STEP, s.close().into_future()).await;
        }
    }

    async fn stop(self, sessions: impl IntoIterator<Item = zenoh::Session>) {
        for s in sessions {
            let _ = within(STEP, s.close().into_future()).await;
        }
        self.a.kill().await;
        self.b.kill().await;
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn owners_traffic_crosses_the_site_link() {
    let Some(sites) = Sites::start("crossing").await else {
        return;
    };
    let k = Keys::new("left").unwrap();
    let sim = sites.open(Site::A, "sim").await;
    let ctl = sites.open(Site::B, "controller").await;
    let (_s1, commands) = counting(&sim, &k.joints_command()).await;
    let (_s2, states) = counting(&ctl, &k.joints_state()).await;
    let states_out = bounded("publisher", sim.declare_publisher(k.joints_state()))
        .await
        .unwrap();
    let commands_out = bounded("publisher", ctl.declare_publisher(k.joints_command()))
        .await
        .unwrap();
    // Until one of each arrived (the subscriptions reach the other site), then 500 each way,
    // 2 ms apart.
    let t0 = Instant::now();
    while t0.elapsed() < STEP
        && !(states.lock().unwrap().contains_key("warm-up")
            && commands.lock().unwrap().contains_key("warm-up"))
    {
        bounded("put", states_out.put("warm-up")).await.unwrap();
        bounded("put", commands_out.put("warm-up")).await.unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let n = 500;
    for i in 0..n {
        bounded("put", states_out.put(format!("state {i}")))
            .await
            .unwrap();
        bounded("put", commands_out.put(format!("command {i}")))
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let count = |got: &hardened::Received, prefix: &str| {
        got.lock()
            .unwrap()
            .iter()
            .filter(|(m, _)| m.starts_with(prefix))
            .map(|(_, c)| *c)
            .sum::<usize>()
    };
    let t1 = Instant::now();
    while t1.elapsed() < STEP && (count(&states, "state ") < n || count(&commands, "command ") < n)
    {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (got_states, got_commands) = (count(&states, "state "), count(&commands, "command "));
    eprintln!(
        "joint states, sim at A -> controller at B: sent {n}, received {got_states}; torque \
         commands, controller at B -> sim at A: sent {n}, received {got_commands}"
    );
    assert_eq!(got_states, n, "joint states from site A at site B");
    assert_eq!(got_commands, n, "torque commands from site B at site A");

    // Liveliness and queries across the link, with rogues at site A: the tactile service
    // claims to be the sim and serves grasp/solve.
    let tactile = sites.open(Site::A, "tactile").await;
    let grasp = sites.open(Site::A, "grasp").await;
    let sim_token = k.alive("sim", "sim").unwrap();
    let _t1 = bounded(
        "declare a token",
        sim.liveliness().declare_token(sim_token.clone()),
    )
    .await
    .unwrap();
    let _t2 = bounded(
        "declare a token",
        tactile
            .liveliness()
            .declare_token(k.alive("sim", "tactile").unwrap()),
    )
    .await
    .unwrap();
    let (_q1, solved) = serving(&grasp, &k.grasp_solve(), "grasp").await;
    let (_q2, rogue) = serving(&tactile, &k.grasp_solve(), "rogue tactile").await;
    let lab = sites.open(Site::B, "lab").await;
    let observer = sites.open(Site::B, "observer").await;
    let (mut seen, mut answers) = (Vec::new(), BTreeSet::new());
    let mut queries = 0;
    let mut complete_rounds = 0;
    for _ in 0..50 {
        seen = alive(&observer, &k.alive_all()).await;
        answers.extend(ask(&lab, &k.grasp_solve()).await);
        queries += 1;
        if seen.contains(&sim_token) && answers.contains("grasp") {
            complete_rounds += 1;
            if complete_rounds >= 5 {
                break;
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let (solved, rogue) = (*solved.lock().unwrap(), *rogue.lock().unwrap());
    eprintln!(
        "at site B: liveliness tokens seen {seen:?} (declared at A: alive/sim/sim by the sim, \
         alive/sim/tactile by tactile); the lab's grasp/solve queries {queries}, answers \
         {answers:?}, queries that reached grasp at A {solved}, the rogue solver at A {rogue}"
    );
    assert_eq!(seen, vec![sim_token], "liveliness tokens seen at site B");
    assert_eq!(
        answers,
        BTreeSet::from(["grasp".to_string()]),
        "answers to grasp/solve at site B"
    );
    assert_eq!(rogue, 0, "queries that reached the rogue solver");
    sites.stop([sim, ctl, tactile, grasp, lab, observer]).await;
}

/// The test's payloads: `<site> <sender> <key>`.
fn payload(site: Site, sender: &str, key: &str) -> String {
    format!("{site:?} {sender} {key}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_owners_messages_cross_the_site_link() {
    let Some(sites) = Sites::start("owners").await else {
        return;
    };
    let owners = key_owners();
    let mut sessions = Vec::new();
    for site in [Site::A, Site::B] {
        for id in IDENTITIES {
            sessions.push((site, id, sites.open(site, id).await));
        }
    }
    // A receiver at each site, in a session of its own (a session delivers its own puts).
    let recv_a = sites.open(Site::A, "observer").await;
    let recv_b = sites.open(Site::B, "observer").await;
    let (_ra, at_a) = counting(&recv_a, "handsync/**").await;
    let (_rb, at_b) = counting(&recv_b, "handsync/**").await;
    let allowed: BTreeSet<String> = [Site::A, Site::B]
        .into_iter()
        .flat_map(|site| {
            owners
                .iter()
                .flat_map(move |(key, ids)| ids.iter().map(move |id| payload(site, id, key)))
        })
        .collect();
    let mut publishers = Vec::new();
    for (site, id, s) in &sessions {
        for (key, _) in &owners {
            let p = bounded("declare a publisher", s.declare_publisher(key.clone()))
                .await
                .unwrap();
            publishers.push((*site, *id, key.clone(), p));
        }
    }
    // Sent per origin site: (forged, owners').
    let mut sent: BTreeMap<Site, (usize, usize)> = BTreeMap::new();
    let (mut rounds, mut counted) = (0, 0);
    let everywhere =
        |m: &String| at_a.lock().unwrap().contains_key(m) && at_b.lock().unwrap().contains_key(m);
    while counted < 20 && rounds < 200 {
        for (site, id, key, p) in &publishers {
            let m = payload(*site, id, key);
            bounded("put", p.put(m.clone())).await.unwrap();
            let e = sent.entry(*site).or_default();
            if allowed.contains(&m) {
                e.1 += 1;
            } else {
                e.0 += 1;
            }
        }
        rounds += 1;
        if counted > 0 || allowed.iter().all(everywhere) {
            counted += 1;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    // (origin, receiving site) → (forged received, owners' received).
    let mut tally: BTreeMap<(Site, Site), (usize, usize)> = BTreeMap::new();
    let mut forged = Vec::new();
    for (at, got) in [(Site::A, &at_a), (Site::B, &at_b)] {
        for (m, n) in got.lock().unwrap().iter() {
            let from = if m.starts_with("A ") {
                Site::A
            } else {
                Site::B
            };
            let e = tally.entry((from, at)).or_default();
            if allowed.contains(m) {
                e.1 += n;
            } else {
                e.0 += n;
                forged.push((at, m.clone(), *n));
            }
        }
    }
    for from in [Site::A, Site::B] {
        let (f, o) = sent.get(&from).copied().unwrap_or_default();
        for at in [Site::A, Site::B] {
            let (fr, or) = tally.get(&(from, at)).copied().unwrap_or_default();
            eprintln!(
                "from site {from:?} at site {at:?} ({} key families x {} identities, {rounds} \
                 rounds): forged puts sent {f}, received {fr}; owners' puts sent {o}, received \
                 {or}",
                owners.len(),
                IDENTITIES.len()
            );
        }
    }
    assert!(
        forged.is_empty(),
        "forged messages that arrived (site, message, count): {forged:?}"
    );
    let missing: Vec<&String> = allowed.iter().filter(|m| !everywhere(m)).collect();
    assert!(
        missing.is_empty(),
        "owners' messages that did not reach both sites: {missing:?}"
    );
    drop(publishers);
    sites
        .stop(
            sessions
                .into_iter()
                .map(|(_, _, s)| s)
                .chain([recv_a, recv_b]),
        )
        .await;
}

/// How a third router links to site B in [`rogue_routers_reach_nothing_at_site_b`].
struct Rogue {
    what: &'static str,
    /// `quic` or `tcp`.
    scheme: &'static str,
    /// Its certificate and key on the link; none: no certificate (and no mutual TLS).
    cert: Option<(PathBuf, PathBuf)>,
    user: &'static str,
    password: String,
    /// Whether site B should admit the joint states it forwards (the control only).
    admitted: bool,
    /// A key its identity may publish at site B, put too: what it forwards there arrives.
    allowed: Option<String>,
}

/// Site A's router config with `rogue`'s credentials on its link to site B (listening on plain
/// TCP for its own client, its ACL off: a rogue router filters nothing).
fn rogue_config(dir: &Path, port: u16, b_port: u16, rogue: &Rogue) -> String {
    let mut cfg = site_a_config(
        dir,
        &format!("tcp/127.0.0.1:{port}"),
        &format!("{}/localhost:{b_port}", rogue.scheme),
    );
    cfg = rewrite(
        &cfg,
        "access_control: {\n    enabled: true,",
        "access_control: {\n    enabled: false,",
    );
    let own = dir.join("router-a");
    let line = |k: &str, p: &Path| format!("{k}: \"{}\"", p.display());
    let (own_cert, own_key) = (
        line("connect_certificate", &own.join("router.pem")),
        line("connect_private_key", &own.join("router-key.pem")),
    );
    match &rogue.cert {
        Some((cert, key)) => {
            cfg = rewrite(&cfg, &own_cert, &line("connect_certificate", cert));
            cfg = rewrite(&cfg, &own_key, &line("connect_private_key", key));
        }
        None => {
            assert!(cfg.contains(&own_cert) && cfg.contains(&own_key));
            cfg = cfg
                .lines()
                .filter(|l| {
                    !l.contains("connect_certificate") && !l.contains("connect_private_key")
                })
                .map(|l| format!("{l}\n"))
                .collect();
            cfg = rewrite(&cfg, "enable_mtls: true", "enable_mtls: false");
        }
    }
    let router_a_pw = password(&dir.join("router-b/users.txt"), "router-a");
    cfg = rewrite(
        &cfg,
        "user: \"router-a\",",
        &format!("user: \"{}\",", rogue.user),
    );
    rewrite(
        &cfg,
        &format!("password: \"{router_a_pw}\","),
        &format!("password: \"{}\",", rogue.password),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rogue_routers_reach_nothing_at_site_b() {
    let Some(sites) = Sites::start("rogues").await else {
        return;
    };
    let dir = sites.dir.clone();
    let k = Keys::new("left").unwrap();
    let ctl = sites.open(Site::B, "controller").await;
    let (_s1, states) = counting(&ctl, &k.joints_state()).await;
    let (_s2, commands) = counting(&ctl, &k.joints_command()).await;
    let sim = sites.open(Site::A, "sim").await;
    let router_a_pw = password(&dir.join("router-b/users.txt"), "router-a");
    let users = dir.join("router/users.txt");
    let (sim_pw, ctl_pw) = (password(&users, "sim"), password(&users, "controller"));
    let own = (
        dir.join("router-a/router.pem"),
        dir.join("router-a/router-key.pem"),
    );
    let foreign =
        foreign_certificate(&dir.join("other-ca"), "router-a", "serverAuth,clientAuth").await;
    let client = |id: &str| {
        (
            dir.join(id).join("client.pem"),
            dir.join(id).join("client-key.pem"),
        )
    };
    let rogues = [
        Rogue {
            what: "router-a's own certificate and password (the control)",
            scheme: "quic",
            cert: Some(own.clone()),
            user: "router-a",
            password: router_a_pw.clone(),
            admitted: true,
            allowed: None,
        },
        Rogue {
            what: "a certificate CN=router-a of another CA, router-a's password",
            scheme: "quic",
            cert: Some(foreign),
            user: "router-a",
            password: router_a_pw.clone(),
            admitted: false,
            allowed: None,
        },
        Rogue {
            what: "no certificate, router-a's password",
            scheme: "quic",
            cert: None,
            user: "router-a",
            password: router_a_pw.clone(),
            admitted: false,
            allowed: None,
        },
        Rogue {
            what: "the sim's client certificate, router-a's password",
            scheme: "quic",
            cert: Some(client("sim")),
            user: "router-a",
            password: router_a_pw.clone(),
            admitted: false,
            allowed: None,
        },
        Rogue {
            what: "the controller's client certificate and password",
            scheme: "quic",
            cert: Some(client("controller")),
            user: "controller",
            password: ctl_pw,
            admitted: false,
            // Linked, as the controller: held to the controller's allow-list.
            allowed: Some(k.joints_command()),
        },
        Rogue {
            what: "plain TCP, router-a's certificate and password",
            scheme: "tcp",
            cert: Some(own),
            user: "router-a",
            password: router_a_pw,
            admitted: false,
            allowed: None,
        },
    ];
    let mut failures = Vec::new();
    for (i, rogue) in rogues.iter().enumerate() {
        let port = free_tcp_udp_port();
        let name = format!("rogue-{i}");
        let b_log_mark = sites.b.log().len();
        let mut router = Zenohd::spawn(
            &sites.zenohd,
            &dir,
            &name,
            &rogue_config(&dir, port, sites.b_port, rogue),
        );
        // Its own client: the sim's user name at the rogue router, plain TCP.
        let text = format!(
            r#"{{ mode: "client", connect: {{ endpoints: ["tcp/127.0.0.1:{port}"] }},
               scouting: {{ multicast: {{ enabled: false }} }},
               transport: {{ auth: {{ usrpwd: {{ user: "sim", password: "{sim_pw}" }} }} }} }}"#
        );
        router.wait_up(&format!("{name}-client"), &text).await;
        let theirs = open_text(&dir, &format!("{name}-client"), &text)
            .await
            .expect("the rogue router's client");
        // 150 joint states each from the rogue's client and the sim at A, 20 ms apart (the
        // rogue router tries its link at start and retries every 1-4 s); the control until
        // its first arrives (bounded), then 150.
        let t0 = Instant::now();
        let (mut n, mut first) = (0, None);
        let arrived = |prefix: &str| {
            states
                .lock()
                .unwrap()
                .iter()
                .filter(|(m, _)| m.starts_with(prefix))
                .map(|(_, c)| *c)
                .sum::<usize>()
        };
        let rogue_prefix = format!("rogue {i} ");
        loop {
            bounded(
                "put",
                theirs.put(k.joints_state(), format!("{rogue_prefix}{n}")),
            )
            .await
            .unwrap();
            bounded("put", sim.put(k.joints_state(), format!("sim {i} {n}")))
                .await
                .unwrap();
            if let Some(key) = &rogue.allowed {
                bounded("put", theirs.put(key.clone(), format!("{rogue_prefix}{n}")))
                    .await
                    .unwrap();
            }
            n += 1;
            if first.is_none() && arrived(&rogue_prefix) > 0 {
                first = Some(n);
            }
            let enough = n >= first.unwrap_or(0) + 150 && (first.is_some() || !rogue.admitted);
            if enough || t0.elapsed() > 3 * STEP {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
        let (got_rogue, got_sim) = (arrived(&rogue_prefix), arrived(&format!("sim {i} ")));
        let got_allowed = commands
            .lock()
            .unwrap()
            .keys()
            .filter(|m| m.starts_with(&rogue_prefix))
            .count();
        // What site B's router logged meanwhile: the TLS handshakes it refused (distinct
        // reasons) and the links that matched no ACL subject.
        let b_log = sites.b.log();
        let new = b_log.get(b_log_mark..).unwrap_or_default();
        let mut evidence: BTreeSet<String> = new
            .split("reason: \"")
            .skip(1)
            .filter_map(|r| r.split('"').next())
            .map(|r| format!("handshake refused: {r}"))
            .collect();
        let unmatched = new
            .matches("did not match any configured ACL subject")
            .count();
        if unmatched > 0 {
            evidence.insert(format!("{unmatched} link(s) matching no ACL subject"));
        }
        let allowed = match &rogue.allowed {
            Some(key) => {
                format!("; on {key}, which its identity may publish: {got_allowed} arrived")
            }
            None => String::new(),
        };
        eprintln!(
            "third router with {}: its client's joint states sent {n}, received at site B \
             {got_rogue}; site A's sim's sent {n}, received {got_sim}{allowed}; site B's log: \
             {evidence:?}",
            rogue.what
        );
        if rogue.allowed.is_some() && got_allowed == 0 {
            failures.push(format!(
                "{}: not linked (nothing it may publish arrived)",
                rogue.what
            ));
        }
        if rogue.admitted && got_rogue == 0 {
            failures.push(format!("{}: nothing arrived (the control)", rogue.what));
        }
        if !rogue.admitted && got_rogue > 0 {
            failures.push(format!("{}: {got_rogue} joint states arrived", rogue.what));
        }
        if got_sim == 0 {
            failures.push(format!("{}: none of site A's joint states", rogue.what));
        }
        let _ = within(STEP, theirs.close().into_future()).await;
        router.kill().await;
    }
    let unmatched = sites
        .b
        .log()
        .matches("did not match any configured ACL subject")
        .count();
    eprintln!("site B's router: {unmatched} link(s) that matched no ACL subject");
    assert!(failures.is_empty(), "{failures:#?}\n{}", sites.logs());
    assert!(
        unmatched >= 1,
        "site B did not log the link with the sim's certificate and router-a's password:\n{}",
        sites.b.log()
    );
    sites.stop([ctl, sim]).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plain_tcp_to_a_site_router_is_refused() {
    let Some(sites) = Sites::start("plain-tcp").await else {
        return;
    };
    for site in [Site::A, Site::B] {
        let plain = format!(
            r#"{{ mode: "client", connect: {{ endpoints: ["tcp/127.0.0.1:{}"] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"#,
            sites.port(site)
        );
        let refused = open_text(&sites.dir, &format!("plain-{site:?}"), &plain)
            .await
            .err();
        eprintln!("a plain-TCP client at site {site:?}'s router: refused with {refused:?}");
        assert_refused(&refused, "a plain-TCP client opened a session");
        // The sim's own config, its endpoint on tcp/: refused as well.
        let own = client_config(
            &sites.dir,
            "sim",
            &format!("tcp/localhost:{}", sites.port(site)),
        );
        let refused = open_text(&sites.dir, &format!("sim-tcp-{site:?}"), &own)
            .await
            .err();
        eprintln!("the sim's identity over tcp/ at site {site:?}: refused with {refused:?}");
        assert_refused(&refused, "the sim's identity over tcp/ opened a session");
    }
    sites.stop(Vec::<zenoh::Session>::new()).await;
}

/// The `access_control` part `part` of the config at `path`, as JSON.
fn acl(path: &Path, part: &str) -> Vec<serde_json::Value> {
    let cfg = zenoh::Config::from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let json = cfg
        .get_json(&format!("access_control/{part}"))
        .unwrap_or_else(|e| panic!("{}: {part}: {e}", path.display()));
    serde_json::from_str(&json).unwrap()
}

fn ids(v: &[serde_json::Value]) -> Vec<&str> {
    v.iter().map(|r| r["id"].as_str().unwrap()).collect()
}

/// The site configs keep router.json5's rules, subjects and policies for their own clients
/// (the same identities, the same allow-lists) and add only the other site's router.
#[test]
fn site_configs_are_router_json5_plus_the_site_link() {
    let hardened = repo().join("deploy/zenoh/hardened");
    for (site, peer, peer_policy) in [("a", "router-b", "site-b"), ("b", "router-a", "site-a")] {
        let path = hardened.join(format!("router-site-{site}.json5"));
        for part in ["rules", "subjects", "policies"] {
            let base = acl(&hardened.join("router.json5"), part);
            let ours = acl(&path, part);
            assert_eq!(
                ours[..base.len()],
                base[..],
                "router-site-{site}.json5's {part} begin with router.json5's"
            );
            let added = ids(&ours[base.len()..]);
            let want = match part {
                "rules" => vec!["site-link-in", "site-link-queried"],
                "subjects" => vec![peer],
                _ => vec![peer_policy],
            };
            assert_eq!(added, want, "router-site-{site}.json5 adds to {part}");
        }
        let cfg = zenoh::Config::from_file(&path).unwrap();
        let get = |k: &str| cfg.get_json(k).unwrap();
        assert_eq!(get("access_control/enabled"), "true");
        assert_eq!(get("access_control/default_permission"), "\"deny\"");
        assert_eq!(get("transport/link/tls/enable_mtls"), "true");
        assert_eq!(get("listen/endpoints"), format!("[\"{LISTEN}\"]"));
        // Each router presents its own certificate, listening and on the link.
        assert_eq!(
            get("transport/link/tls/connect_certificate"),
            get("transport/link/tls/listen_certificate")
        );
        let subjects = acl(&path, "subjects");
        let peer_subject = subjects.last().unwrap();
        assert_eq!(peer_subject["cert_common_names"], serde_json::json!([peer]));
        if site == "b" {
            // Site B accepts site A's link: user name and certificate CN.
            assert_eq!(peer_subject["usernames"], serde_json::json!([peer]));
        }
    }
}
