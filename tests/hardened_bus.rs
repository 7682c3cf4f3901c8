//! The hardened bus of deploy/zenoh/hardened with a real zenohd: test secrets from
//! gen-secrets.sh (a CA, one certificate, key and password per identity), the tracked
//! router.json5 (only its secrets folder and port rewritten for the host), and client
//! sessions opened the way every handsync binary opens them (`--zenoh-config <client file>`
//! → `BusConfig::to_zenoh`). Its links are QUIC (`quic/`, mutual TLS inside), as deployed;
//! one test runs the same router config on a `tls/` (TLS over TCP) endpoint.
//!
//! Checked, each test with a router of its own:
//! - every key family of `Keys`: each identity puts on every key; only the key's owners'
//!   messages reach a subscriber (forged joint states, commands, plans, contacts, goals,
//!   health ... are dropped), and only the owner's liveliness token is seen;
//! - wildcard puts (`handsync/left/joints/*`, `handsync/left/**`, ...) by anyone, owners
//!   included, reach no subscriber;
//! - a rogue segmenter worker or grasp solver (another identity declaring the queryables) is
//!   sent no query; the real owners answer; only the lab may submit segmentation jobs;
//! - a session with another identity's certificate and its own password matches no ACL
//!   subject: nothing it sends arrives, nothing reaches it; no client certificate, a
//!   certificate of another CA, a wrong password, plain TCP and a `tls/` link to the QUIC
//!   router are refused; the same over TLS on TCP;
//! - both directions of two links loaded as the 1 kHz streams load them (10 payloads of 3000
//!   and 1200 bytes a millisecond each way): every payload that arrives is intact (over QUIC;
//!   zenoh 1.10.2's TLS link corrupts them, eclipse-zenoh/zenoh#2557, an ignored test).
//!
//! Every wait is bounded. Needs zenohd with QUIC (`make zenohd`: .deps/zenohd/bin/zenohd, or
//! ZENOHD=path) and openssl; without them it prints SKIPPED (with HANDSYNC_REQUIRE_ZENOHD=1,
//! as in CI, it fails instead).

#[path = "support/hardened.rs"]
mod hardened;

use handsync_bus::testing::within;
use handsync_bus::{Keys, segmenter, zenoh};
use hardened::{
    IDENTITIES, STEP, Zenohd, ask, assert_refused, bounded, client_config, counting,
    foreign_certificate, free_tcp_udp_port, gen_secrets, key_owners, open_text, repo, rewrite,
    serving, test_dir, tools,
};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The link the router listens on and the clients connect with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Link {
    /// `quic/`: the hardened deployment's.
    Quic,
    /// `tls/`: TLS over TCP, the same certificates and ACL.
    Tls,
}

impl Link {
    fn scheme(self) -> &'static str {
        match self {
            Link::Quic => "quic",
            Link::Tls => "tls",
        }
    }
}

/// A zenohd with the hardened router.json5 and fresh secrets, on a port of its own.
struct Router {
    dir: PathBuf,
    port: u16,
    link: Link,
    zenohd: Zenohd,
}

impl Router {
    /// The hardened router as deployed (QUIC); `None` (after printing SKIPPED) without zenohd
    /// or openssl.
    async fn start(name: &str) -> Option<Router> {
        Router::start_on(name, Link::Quic).await
    }

    /// The same on `link`.
    async fn start_on(name: &str, link: Link) -> Option<Router> {
        let zenohd = tools()?;
        let dir = test_dir("hardened", name);
        gen_secrets(&dir, &[]).await;

        let port = free_tcp_udp_port();
        let tracked =
            std::fs::read_to_string(repo().join("deploy/zenoh/hardened/router.json5")).unwrap();
        let cfg = rewrite(
            &tracked,
            "/etc/handsync/secrets",
            dir.join("router").to_str().unwrap(),
        );
        let cfg = rewrite(
            &cfg,
            "quic/0.0.0.0:7447",
            &format!("{}/127.0.0.1:{port}", link.scheme()),
        );
        let mut router = Router {
            zenohd: Zenohd::spawn(&zenohd, &dir, "router", &cfg),
            dir,
            port,
            link,
        };
        // Wait for it: the observer's session, retried while the router starts.
        router
            .zenohd
            .wait_up("observer", &router.client_config("observer"))
            .await;
        Some(router)
    }

    fn log(&self) -> String {
        self.zenohd.log()
    }

    /// `identity`'s generated client config, pointed at this router: its text.
    fn client_config(&self, identity: &str) -> String {
        client_config(
            &self.dir,
            identity,
            &format!("{}/localhost:{}", self.link.scheme(), self.port),
        )
    }

    /// A session of `identity` with its own certificate and password.
    async fn open(&self, identity: &str) -> Result<zenoh::Session, String> {
        self.open_text(identity, &self.client_config(identity))
            .await
    }

    /// A session with the client config `text` (written as `name`).
    async fn open_text(&self, name: &str, text: &str) -> Result<zenoh::Session, String> {
        open_text(&self.dir, name, text).await
    }

    /// A session of every identity.
    async fn open_all(&self) -> BTreeMap<&'static str, zenoh::Session> {
        let mut out = BTreeMap::new();
        for id in IDENTITIES {
            let s = self
                .open(id)
                .await
                .unwrap_or_else(|e| panic!("{id}'s session: {e}\n{}", self.log()));
            out.insert(id, s);
        }
        out
    }

    async fn stop(self, sessions: impl IntoIterator<Item = zenoh::Session>) {
        for s in sessions {
            let _ = within(STEP, s.close().into_future()).await;
        }
        self.zenohd.kill().await;
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The test's payloads: `<sender> <key>`.
fn payload(sender: &str, key: &str) -> String {
    format!("{sender} {key}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_each_keys_owner_may_publish_it() {
    let Some(router) = Router::start("owners").await else {
        return;
    };
    let sessions = router.open_all().await;
    // The receiver in a session of its own: a session delivers its own puts locally.
    let receiver = router.open("observer").await.expect("receiver session");
    let (_sub, got) = counting(&receiver, "handsync/**").await;

    let owners = key_owners();
    let allowed: BTreeSet<String> = owners
        .iter()
        .flat_map(|(key, ids)| ids.iter().map(move |id| payload(id, key)))
        .collect();
    // Declared publishers, as the services publish (node.publisher).
    let mut publishers = Vec::new();
    for (id, s) in &sessions {
        for (key, _) in &owners {
            let p = bounded("declare a publisher", s.declare_publisher(key.clone()))
                .await
                .unwrap();
            publishers.push((*id, key.clone(), p));
        }
    }
    // Until every owner's message arrived once (the subscriber's declaration takes a moment to
    // reach the router), then 20 counted rounds: every identity on every key.
    let (mut sent_forged, mut sent_allowed) = (0usize, 0usize);
    let mut rounds = 0;
    let mut counted = 0;
    while counted < 20 && rounds < 200 {
        for (id, key, p) in &publishers {
            let m = payload(id, key);
            bounded("put", p.put(m.clone())).await.unwrap();
            if allowed.contains(&m) {
                sent_allowed += 1;
            } else {
                sent_forged += 1;
            }
        }
        rounds += 1;
        if counted > 0 || allowed.iter().all(|m| got.lock().unwrap().contains_key(m)) {
            counted += 1;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let got = got.lock().unwrap().clone();
    let forged: BTreeMap<&String, &usize> =
        got.iter().filter(|(m, _)| !allowed.contains(*m)).collect();
    let received_allowed: usize = got
        .iter()
        .filter(|(m, _)| allowed.contains(*m))
        .map(|(_, n)| n)
        .sum();
    eprintln!(
        "{} key families x {} identities, {rounds} rounds: forged puts sent {sent_forged}, \
         received {}; owners' puts sent {sent_allowed}, received {received_allowed}",
        owners.len(),
        IDENTITIES.len(),
        forged.values().copied().sum::<usize>()
    );
    assert!(
        forged.is_empty(),
        "forged messages that arrived: {forged:?}\n{}",
        router.log()
    );
    let missing: Vec<&String> = allowed.iter().filter(|m| !got.contains_key(*m)).collect();
    assert!(
        missing.is_empty(),
        "owners' messages that never arrived: {missing:?}"
    );

    // Liveliness: every identity claims to be the sim and a segmenter worker; only the sim's
    // and the segmenter's tokens are seen (the dashboard and the coordinator trust them).
    let k = Keys::new("left").unwrap();
    let worker_alive = |id: &str| format!("handsync/segmenter/alive/{id}");
    let mut tokens = Vec::new();
    for (id, s) in &sessions {
        for key in [k.alive("sim", id).unwrap(), worker_alive(id)] {
            let t = bounded("declare a token", s.liveliness().declare_token(key))
                .await
                .unwrap();
            tokens.push(t);
        }
    }
    let want = BTreeSet::from([k.alive("sim", "sim").unwrap(), worker_alive("segmenter")]);
    let mut seen = BTreeSet::new();
    for _ in 0..50 {
        seen.clear();
        for key in [k.alive_all(), segmenter::workers_alive()] {
            let replies = bounded(
                "liveliness query",
                receiver
                    .liveliness()
                    .get(key)
                    .timeout(Duration::from_secs(2)),
            )
            .await
            .unwrap();
            while let Ok(Ok(r)) = within(STEP, replies.recv_async()).await {
                if let Ok(sample) = r.result() {
                    seen.insert(sample.key_expr().to_string());
                }
            }
        }
        if want.is_subset(&seen) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    eprintln!(
        "liveliness tokens alive/sim/<identity> and segmenter/alive/<identity> declared: {}, \
         seen: {seen:?}",
        tokens.len()
    );
    assert_eq!(seen, want, "liveliness tokens seen");

    drop(tokens);
    drop(publishers);
    router.stop(sessions.into_values().chain([receiver])).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wildcard_puts_reach_no_subscriber() {
    let Some(router) = Router::start("wildcards").await else {
        return;
    };
    let sessions = router.open_all().await;
    let k = Keys::new("left").unwrap();
    // The plant's and the controller's inputs, in sessions of their own.
    let plant = router.open("sim").await.expect("plant session");
    let ctl = router.open("controller").await.expect("controller session");
    let (_s1, to_plant) = counting(&plant, &k.joints_command()).await;
    let (_s2, to_ctl) = counting(&ctl, &k.joints_state()).await;
    let (_s3, goals) = counting(&ctl, &k.task_goal()).await;

    let wildcards = [
        "handsync/left/joints/*",
        "handsync/*/joints/command",
        "handsync/*/joints/state",
        "handsync/left/**",
        "handsync/**",
        "**",
        "handsync/left/*/command",
        "handsync/left/task/*",
    ];
    let mut sent = 0;
    let legit = [
        (&sessions["sim"], k.joints_state(), "sim"),
        (&sessions["controller"], k.joints_command(), "controller"),
        (&sessions["monitor"], k.task_goal(), "monitor"),
    ];
    let arrived = |m: &str| {
        to_plant.lock().unwrap().contains_key(m)
            || to_ctl.lock().unwrap().contains_key(m)
            || goals.lock().unwrap().contains_key(m)
    };
    let mut rounds = 0;
    let mut counted = 0;
    while counted < 20 && rounds < 200 {
        for (id, s) in &sessions {
            for w in wildcards {
                bounded("wildcard put", s.put(w, format!("{id} {w}")))
                    .await
                    .unwrap();
                sent += 1;
            }
        }
        for (s, key, id) in &legit {
            bounded("put", s.put(key.clone(), id.to_string()))
                .await
                .unwrap();
        }
        rounds += 1;
        if counted > 0 || legit.iter().all(|(_, _, id)| arrived(id)) {
            counted += 1;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    // At each subscriber, every message must come from an owner of its key. A wildcard that
    // only its sender's own keys include (the sim's `handsync/*/joints/state`: its joint
    // states, any hand) is allowed and arrives only there.
    let mut forged = BTreeMap::new();
    let mut own_wildcards = BTreeMap::new();
    for (got, owners) in [
        (&to_plant, &["controller"][..]),
        (&to_ctl, &["sim"][..]),
        (&goals, &["monitor", "lab"][..]),
    ] {
        for (m, n) in got.lock().unwrap().iter() {
            let sender = m.split(' ').next().unwrap_or_default();
            if !owners.contains(&sender) {
                forged.insert(m.clone(), *n);
            } else if m.contains(' ') {
                own_wildcards.insert(m.clone(), *n);
            }
        }
    }
    eprintln!(
        "wildcard puts ({} expressions x {} identities, {rounds} rounds): sent {sent}; \
         received by a non-owner's key's subscriber {}; an owner's wildcard over its own key \
         family, received there: {own_wildcards:?}",
        wildcards.len(),
        sessions.len(),
        forged.values().sum::<usize>(),
    );
    assert!(
        forged.is_empty(),
        "wildcard puts that reached a key their sender does not own: {forged:?}"
    );
    for (_, _, id) in &legit {
        assert!(arrived(id), "{id}'s own put on its exact key never arrived");
    }
    router
        .stop(sessions.into_values().chain([plant, ctl]))
        .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rogue_workers_and_solvers_are_sent_no_query() {
    let Some(router) = Router::start("queryables").await else {
        return;
    };
    let sessions = router.open_all().await;
    let k = Keys::new("left").unwrap();
    let worker = "handsync/segmenter/workers/w1/run";
    let submit = segmenter::jobs_submit();
    let result = segmenter::job_result("j1").unwrap();
    let solve = k.grasp_solve();

    // The owners.
    let seg = &sessions["segmenter"];
    let (_q1, seg_submit) = serving(seg, &submit, "segmenter").await;
    let (_q2, seg_jobs) = serving(seg, &segmenter::jobs_all(), "segmenter").await;
    let (_q3, seg_worker) = serving(seg, worker, "segmenter").await;
    let (_q4, grasp_solve) = serving(&sessions["grasp"], &solve, "grasp").await;
    // The rogues: every other identity serves the same keys (the worker under its own name
    // too, as a new worker would).
    let mut rogue = Vec::new();
    for (id, s) in sessions.iter().filter(|(id, _)| **id != "segmenter") {
        let mut keys = vec![
            worker.to_string(),
            format!("handsync/segmenter/workers/{id}/run"),
            submit.clone(),
            segmenter::jobs_all(),
        ];
        if *id != "grasp" {
            keys.push(solve.clone());
        }
        for key in keys {
            let (q, n) = serving(s, &key, &format!("rogue {id}")).await;
            rogue.push((*id, key, q, n));
        }
    }
    // A second worker of the segmenter's identity, in a session of its own: a real one.
    let seg2 = router.open("segmenter").await.expect("second worker");
    let (_q5, seg_worker2) =
        serving(&seg2, "handsync/segmenter/workers/w2/run", "segmenter w2").await;

    // The coordinator dispatches trials; the lab submits, fetches results, asks grasp/solve.
    // (In a session of its own: the lab's rogue queryables would answer it locally.)
    let lab = &router.open("lab").await.expect("lab session");
    let asks = [
        (seg, "handsync/segmenter/workers/*/run".to_string()),
        (lab, submit.clone()),
        (lab, result.clone()),
        (lab, solve.clone()),
    ];
    let mut answers: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut queries = 0;
    for round in 0..40 {
        for (s, key) in &asks {
            for a in ask(s, key).await {
                answers.entry(key.clone()).or_default().insert(a);
            }
            queries += 1;
        }
        let complete = answers
            .get(asks[0].1.as_str())
            .is_some_and(|a| a.len() >= 2)
            && asks.iter().all(|(_, key)| answers.contains_key(key));
        if complete && round >= 9 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    // Identities the router does not let query these keys: their queries reach nobody.
    let mut refused_asks = 0;
    for id in [
        "monitor",
        "grasp",
        "sim",
        "controller",
        "tactile",
        "observer",
    ] {
        // A session of its own: the rogue's own queryables would answer it locally.
        let asker = router.open(id).await.expect("asker session");
        for key in [&submit, &result] {
            let got = ask(&asker, key).await;
            assert!(got.is_empty(), "{id}'s query on {key} got {got:?}");
            refused_asks += 1;
        }
        let _ = within(STEP, asker.close().into_future()).await;
    }
    let n = |c: &Arc<Mutex<usize>>| *c.lock().unwrap();
    let rogue_queries: usize = rogue.iter().map(|(_, _, _, c)| n(c)).sum();
    let reached: Vec<(&str, &String, usize)> = rogue
        .iter()
        .filter(|(_, _, _, c)| n(c) > 0)
        .map(|(id, key, _, c)| (*id, key, n(c)))
        .collect();
    eprintln!(
        "queries by their allowed askers: {queries}; answers {answers:?}; \
         queries that reached the owners: submit {}, jobs/** {}, worker w1 {}, worker w2 {}, \
         grasp/solve {}; rogue queryables: {}, queries they got: {rogue_queries}; \
         queries by identities not allowed to ask: {refused_asks}, answered 0",
        n(&seg_submit),
        n(&seg_jobs),
        n(&seg_worker),
        n(&seg_worker2),
        n(&grasp_solve),
        rogue.len(),
    );
    assert_eq!(
        rogue_queries, 0,
        "queries that reached rogue queryables: {reached:?}"
    );
    let want = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    assert_eq!(
        answers.get("handsync/segmenter/workers/*/run"),
        Some(&want(&["segmenter", "segmenter w2"])),
        "trial dispatch"
    );
    assert_eq!(
        answers.get(&submit),
        Some(&want(&["segmenter"])),
        "jobs/submit"
    );
    assert_eq!(
        answers.get(&result),
        Some(&want(&["segmenter"])),
        "jobs/j1/result"
    );
    assert_eq!(answers.get(&solve), Some(&want(&["grasp"])), "grasp/solve");
    drop(rogue);
    router.stop(sessions.into_values().chain([seg2])).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn borrowed_or_missing_certificates_are_refused() {
    refusals(Link::Quic).await;
}

/// The same router config on a `tls/` endpoint (TLS over TCP, as before QUIC): the same
/// identities are refused. (Its links are not used under load: eclipse-zenoh/zenoh#2557.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn over_tls_on_tcp_borrowed_or_missing_certificates_are_refused() {
    refusals(Link::Tls).await;
}

async fn refusals(link: Link) {
    let Some(router) = Router::start_on(&format!("identities-{}", link.scheme()), link).await
    else {
        return;
    };
    eprintln!("router on {}/", link.scheme());
    let dir = router.dir.clone();
    let sim = router.open("sim").await.expect("sim session");
    let ctl = router.open("controller").await.expect("controller session");
    let k = Keys::new("left").unwrap();
    let (_s1, states) = counting(&ctl, &k.joints_state()).await;

    // grasp's own user and password with the sim's certificate and key (taken from its
    // container): the session opens, but it is no one to the ACL.
    let grasp = router.client_config("grasp");
    let borrowed = grasp.replace(
        dir.join("grasp/client").to_str().unwrap(),
        dir.join("sim/client").to_str().unwrap(),
    );
    assert_ne!(borrowed, grasp);
    let mismatched = router.open_text("grasp-with-sim-cert", &borrowed).await;
    let mut forged_sent = 0;
    let mut forged_got = 0;
    let mut delivered_to_it = 0;
    match &mismatched {
        Ok(s) => {
            let (_s2, to_it) = counting(s, &k.joints_state()).await;
            for _ in 0..100 {
                bounded("sim put", sim.put(k.joints_state(), "sim"))
                    .await
                    .unwrap();
                bounded("forged put", s.put(k.joints_state(), "forged"))
                    .await
                    .unwrap();
                forged_sent += 1;
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            tokio::time::sleep(Duration::from_millis(500)).await;
            forged_got = states.lock().unwrap().get("forged").copied().unwrap_or(0);
            // (Its own puts reach its own subscriber inside the session, without the router.)
            delivered_to_it = to_it.lock().unwrap().get("sim").copied().unwrap_or(0);
            assert!(
                states.lock().unwrap().contains_key("sim"),
                "the sim's joint states never reached the controller"
            );
            assert_eq!(
                forged_got, 0,
                "joint states of grasp with the sim's certificate"
            );
            assert_eq!(delivered_to_it, 0, "joint states delivered to it");
            assert!(
                router
                    .log()
                    .contains("did not match any configured ACL subject"),
                "the router did not log the unmatched session:\n{}",
                router.log()
            );
        }
        Err(e) => eprintln!("grasp's password with the sim's certificate: refused ({e})"),
    }
    eprintln!(
        "grasp's password with the sim's certificate: session {}, forged joint states sent \
         {forged_sent}, received {forged_got}; joint states delivered to it {delivered_to_it}",
        if mismatched.is_ok() {
            "opened, matching no ACL subject"
        } else {
            "refused"
        }
    );

    // No client certificate at all (the sim's password): refused in the TLS handshake.
    let sim_cfg = router.client_config("sim");
    let no_cert: String = sim_cfg
        .lines()
        .filter(|l| !l.contains("connect_certificate") && !l.contains("connect_private_key"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(no_cert, sim_cfg);
    let refused = router.open_text("no-cert", &no_cert).await.err();
    eprintln!("no client certificate: refused with {refused:?}");
    assert_refused(&refused, "a client without a certificate opened a session");

    // A certificate named "sim" from another CA (the sim's password): refused.
    let (other_cert, other_key) =
        foreign_certificate(&dir.join("other-ca"), "sim", "clientAuth").await;
    let foreign = sim_cfg
        .replace(
            dir.join("sim/client.pem").to_str().unwrap(),
            other_cert.to_str().unwrap(),
        )
        .replace(
            dir.join("sim/client-key.pem").to_str().unwrap(),
            other_key.to_str().unwrap(),
        );
    assert_ne!(foreign, sim_cfg);
    let refused = router.open_text("other-ca", &foreign).await.err();
    eprintln!("a certificate of another CA: refused with {refused:?}");
    assert_refused(&refused, "a certificate of another CA opened a session");

    // The sim's certificate with a wrong password: refused.
    let pw_line = sim_cfg
        .lines()
        .find(|l| l.contains("password: "))
        .unwrap()
        .to_string();
    let bad = sim_cfg.replace(
        &pw_line,
        r#"    auth: { usrpwd: { user: "sim", password: "not-the-password" } },"#,
    );
    let refused = router.open_text("bad-password", &bad).await.err();
    eprintln!("a wrong password: refused with {refused:?}");
    assert_refused(&refused, "a wrong password opened a session");

    // Plain TCP: refused.
    let plain = format!(
        r#"{{ mode: "client", connect: {{ endpoints: ["tcp/127.0.0.1:{}"] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"#,
        router.port
    );
    let refused = router.open_text("plain-tcp", &plain).await.err();
    eprintln!("a plain-TCP client: refused with {refused:?}");
    assert_refused(&refused, "a plain-TCP client opened a session");

    // The sim's own identity over the other link: the router listens on its one link only.
    let other_link = match link {
        Link::Quic => Link::Tls,
        Link::Tls => Link::Quic,
    };
    let here = format!("{}/localhost:{}", link.scheme(), router.port);
    assert!(sim_cfg.contains(&here));
    let elsewhere = sim_cfg.replace(
        &here,
        &format!("{}/localhost:{}", other_link.scheme(), router.port),
    );
    let refused = router.open_text("other-link", &elsewhere).await.err();
    eprintln!(
        "the sim's identity over {}/: refused with {refused:?}",
        other_link.scheme()
    );
    assert_refused(
        &refused,
        "a session over the link the router does not listen on",
    );

    let mut all = vec![sim, ctl];
    all.extend(mismatched);
    router.stop(all).await;
}

/// A payload whose bytes all follow from its sequence number: `seq` then `len - 8` bytes of
/// `seq * 31 + i`.
fn patterned(seq: u64, len: usize) -> Vec<u8> {
    let mut v = seq.to_le_bytes().to_vec();
    v.extend((0..len - 8).map(|i| (seq.wrapping_mul(31).wrapping_add(i as u64)) as u8));
    v
}

fn is_patterned(b: &[u8]) -> bool {
    b.len() >= 8 && {
        let seq = u64::from_le_bytes(b[..8].try_into().unwrap());
        b == patterned(seq, b.len()).as_slice()
    }
}

/// (received, not intact) of the payloads on `key` at `session`.
type Tally = Arc<Mutex<(u64, u64)>>;

/// Counts the payloads on `key` at `session`: intact means patterned and `len` bytes long
/// (another key's payload, 3000 for 1200 bytes or the reverse, is not).
async fn tally(
    session: &zenoh::Session,
    key: String,
    len: usize,
) -> (zenoh::pubsub::Subscriber<()>, Tally) {
    let t: Tally = Default::default();
    let c = t.clone();
    let sub = bounded(
        "declare a subscriber",
        session.declare_subscriber(key).callback(move |m| {
            let b = m.payload().to_bytes();
            let mut c = c.lock().unwrap();
            c.0 += 1;
            if b.len() != len || !is_patterned(&b) {
                c.1 += 1;
            }
        }),
    )
    .await
    .unwrap();
    (sub, t)
}

/// Both directions of two links busy at once, as the 1 kHz joint states and torque commands
/// (and the tactile frames and plans beside them) keep them: two sessions (the sim's and the
/// controller's identities) each put 10 payloads (3000 and 1200 bytes) per millisecond on one
/// key and receive the other's, for 15 s (HANDSYNC_DUPLEX_SECS). Every payload that arrives
/// must be intact and on its own key, and at least a quarter of each direction's must
/// arrive (the rest may be dropped by congestion control on a loaded machine).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn quic_links_carry_duplex_load_intact() {
    duplex(Link::Quic, 15).await;
}

/// The same for 60 s (HANDSYNC_DUPLEX_SECS): `cargo test --test hardened_bus
/// duplex_load_intact_long -- --ignored --nocapture`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "60 s; the 15 s form runs by default"]
async fn quic_links_carry_duplex_load_intact_long() {
    duplex(Link::Quic, 60).await;
}

/// The same over TLS on TCP, which can fail: zenoh 1.10.2's TLS link reads and writes one
/// rustls stream from two tasks at once (an `UnsafeCell`, eclipse-zenoh/zenoh#2557), and under
/// this load payloads arrived corrupted or on the wrong subscriber and processes aborted
/// (docs/reliability.md: SIGSEGV of the test process after 8–38 s in 3 of 3 runs on
/// 2026-12-17; on 2026-12-18 one 30 s run passed, at 1.3–1.5 puts/ms instead of 10 on a loaded
/// machine). Kept to check a zenoh upgrade: `cargo test --test hardened_bus tls_links --
/// --ignored --nocapture`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "fails with zenoh 1.10.2's TLS link (eclipse-zenoh/zenoh#2557)"]
async fn tls_links_carry_duplex_load_intact() {
    duplex(Link::Tls, 30).await;
}

async fn duplex(link: Link, default_secs: u64) {
    let Some(router) = Router::start_on(&format!("duplex-{}", link.scheme()), link).await else {
        return;
    };
    let secs: u64 = std::env::var("HANDSYNC_DUPLEX_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default_secs);
    let (state_len, command_len) = (3000, 1200);
    let k = Keys::new("left").unwrap();
    let sim = router.open("sim").await.expect("sim session");
    let ctl = router.open("controller").await.expect("controller session");
    let (_sub1, at_ctl) = tally(&ctl, k.joints_state(), state_len).await;
    let (_sub2, at_sim) = tally(&sim, k.joints_command(), command_len).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let run = |s: zenoh::Session, key: String, len: usize| {
        tokio::spawn(async move {
            let p = bounded("publisher", s.declare_publisher(key))
                .await
                .unwrap();
            let t0 = std::time::Instant::now();
            let mut seq = 0u64;
            while t0.elapsed() < Duration::from_secs(secs) {
                for _ in 0..10 {
                    bounded("put", p.put(patterned(seq, len))).await.unwrap();
                    seq += 1;
                }
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
            (s, seq)
        })
    };
    let t0 = std::time::Instant::now();
    let a = run(sim, k.joints_state(), state_len);
    let b = run(ctl, k.joints_command(), command_len);
    let (sim, sent_states) = within(Duration::from_secs(secs + 30), a)
        .await
        .unwrap()
        .unwrap();
    let (ctl, sent_commands) = within(Duration::from_secs(secs + 30), b)
        .await
        .unwrap()
        .unwrap();
    let elapsed = t0.elapsed().as_secs_f64();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (got_states, bad_states) = *at_ctl.lock().unwrap();
    let (got_commands, bad_commands) = *at_sim.lock().unwrap();
    eprintln!(
        "{secs} s ({elapsed:.1} s) over {}/: joint states sent {sent_states}, received \
         {got_states}, not intact {bad_states}; commands sent {sent_commands}, received \
         {got_commands}, not intact {bad_commands}",
        link.scheme()
    );
    assert_eq!(
        bad_states + bad_commands,
        0,
        "payloads corrupted or on the wrong key"
    );
    assert!(
        got_states * 4 >= sent_states && got_commands * 4 >= sent_commands,
        "less than a quarter arrived: states {got_states} of {sent_states}, commands \
         {got_commands} of {sent_commands}"
    );
    router.stop([sim, ctl]).await;
}
