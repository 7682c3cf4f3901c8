//! The hardened stack under its real load (issue 17, item 5): deploy/docker-compose.yml with
//! deploy/docker-compose.hardened.yml over it (QUIC links with mutual TLS, one identity per
//! service, the router's default-deny ACL), fresh test secrets from gen-secrets.sh, watched
//! from the host by a zenoh client with the `observer` identity over QUIC.
//!
//! The stack comes up, every service shows its liveliness, the controller goes ACTIVE on the
//! joint states, and then it runs for 90 s (HANDSYNC_HARDENED_SECS) while the test checks
//! every 5 s that every container is still running; at the end: no service exited, joint
//! states and ACTIVE commands kept flowing through the whole window, the services' health
//! counts no undecodable payload (`decode_errors`) and their logs say none. With zenoh
//! 1.10.2's TLS links (before QUIC) services aborted (exit 134) within 10–90 s in 5 of 5 runs
//! of this stack, after `undecodable payload` warnings (eclipse-zenoh/zenoh#2557).
//!
//! `plain_stack_over_tcp_runs_under_load` runs the same checks on docker-compose.yml alone
//! (plain TCP, no identities), the baseline for the figures.
//!
//! Ignored; `make compose-test-hardened` builds the images (debug binaries) and runs the
//! hardened one. Without a Docker engine they print SKIPPED and pass.

use crate::observer::Observer;
use crate::stack::{self, SERVICES, Stack};
use crate::{controller_active, dashboard_shows_the_live_grasp, every_service_alive, repo, step};
use handsync_proto::v1 as pb;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// A port free on the host's loopback for both TCP and UDP (the router is published on both).
fn free_tcp_udp_port() -> u16 {
    for _ in 0..50 {
        let port = handsync_bus::testing::free_port().expect("a free port");
        if std::net::UdpSocket::bind(("127.0.0.1", port)).is_ok() {
            return port;
        }
    }
    panic!("no loopback port free for both TCP and UDP in 50 tries");
}

/// Panics with `why` after printing the services' and the router's last logs.
fn fail(stack: &Stack, why: String) -> ! {
    eprintln!("{}", stack.logs(SERVICES));
    panic!("{why}");
}

/// (decode errors, received) over every key counter of `h`.
fn decode_errors(h: &pb::Health) -> (u64, u64) {
    h.counters
        .iter()
        .fold((0, 0), |(d, r), c| (d + c.decode_errors, r + c.received))
}

#[ignore = "needs a Docker engine and the images of deploy/build-images.sh: run `make compose-test-hardened`"]
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hardened_stack_over_quic_runs_under_load() {
    under_load(true).await;
}

#[ignore = "needs a Docker engine and the images of deploy/build-images.sh; the baseline of the hardened one"]
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plain_stack_over_tcp_runs_under_load() {
    under_load(false).await;
}

async fn under_load(hardened: bool) {
    let name = if hardened { "hardened" } else { "plain" };
    if !stack::ready(
        &format!("the {name} compose test"),
        "make compose-test-hardened",
    ) {
        return;
    }
    let secs: u64 = std::env::var("HANDSYNC_HARDENED_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(90);

    // Fresh secrets; the containers see their own folder at /etc/handsync/secrets, the
    // observer on the host its own folder where it was written.
    let secrets =
        std::env::temp_dir().join(format!("handsync-hardened-stack-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&secrets);
    let out = std::process::Command::new("bash")
        .arg(repo().join("deploy/zenoh/hardened/gen-secrets.sh"))
        .arg(&secrets)
        .output()
        .expect("run gen-secrets.sh");
    assert!(
        out.status.success(),
        "gen-secrets.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let port = free_tcp_udp_port();
    let monitor_port = handsync_bus::testing::free_port().expect("a free port");
    let observer_cfg = secrets.join("observer-host.json5");
    let generated = std::fs::read_to_string(secrets.join("observer/client.json5")).unwrap();
    assert!(generated.contains("quic/router:7447"));
    std::fs::write(
        &observer_cfg,
        generated
            .replace(
                "/etc/handsync/secrets",
                secrets.join("observer").to_str().unwrap(),
            )
            .replace("quic/router:7447", &format!("quic/localhost:{port}")),
    )
    .unwrap();

    let mut stack = if hardened {
        Stack::hardened(&repo(), port, monitor_port, &secrets)
    } else {
        Stack::new(&repo(), port, monitor_port).renamed("handsync-plain-test")
    };
    let t_up = Instant::now();
    step(&stack, &format!("compose up ({name})"), SERVICES, async {
        stack.compose(&["up", "-d"]).map(|_| ())
    })
    .await;
    let obs = step(&stack, "observer connects", &[], async {
        let t0 = Instant::now();
        loop {
            let o = if hardened {
                Observer::connect_config(&observer_cfg).await
            } else {
                Observer::connect(&stack.endpoint()).await
            };
            match o {
                Ok(o) => return Ok(o),
                Err(e) if t0.elapsed() > Duration::from_secs(30) => return Err(e),
                Err(_) => tokio::time::sleep(Duration::from_millis(300)).await,
            }
        }
    })
    .await;
    every_service_alive(&stack, &obs).await;
    controller_active(&stack, &obs).await;
    dashboard_shows_the_live_grasp(&stack).await;
    eprintln!(
        "{name} compose test: up, alive, ACTIVE after {:.1} s (router at port {})",
        t_up.elapsed().as_secs_f64(),
        stack.port()
    );

    // The load: the stack as deployed, for `secs`; every container checked every 5 s.
    let counts = |obs: &Observer| {
        let s = obs.seen.lock().unwrap();
        let active = pb::ControlMode::Active as i32;
        (
            s.joint_states,
            s.command_modes.get(&active).copied().unwrap_or(0),
            s.command_modes.values().sum::<u64>(),
            s.plans,
        )
    };
    let (states0, active0, commands0, plans0) = counts(&obs);
    let modes0 = obs.seen.lock().unwrap().telemetry_modes.clone();
    let t0 = Instant::now();
    let mut checks = 0;
    let mut min_states_per_5s = u64::MAX;
    let mut last_states = states0;
    step(&stack, "the stack runs under load", SERVICES, async {
        while t0.elapsed() < Duration::from_secs(secs) {
            tokio::time::sleep(Duration::from_secs(5)).await;
            let states = stack.states()?;
            for svc in std::iter::once(&"router").chain(SERVICES) {
                let Some((status, code, restarts)) = states.get(*svc) else {
                    return Err(format!("{svc}: no container"));
                };
                if status != "running" || *restarts > 0 {
                    return Err(format!(
                        "{svc} {status} (exit code {code}, restarts {restarts}) after {:.1} s",
                        t0.elapsed().as_secs_f64()
                    ));
                }
            }
            checks += 1;
            let (states, ..) = counts(&obs);
            min_states_per_5s = min_states_per_5s.min(states - last_states);
            last_states = states;
        }
        Ok(())
    })
    .await;
    let window = t0.elapsed().as_secs_f64();
    let (states1, active1, commands1, plans1) = counts(&obs);
    let (total, active) = crate::faults::samples_since(&obs, &modes0);
    let health: BTreeMap<String, pb::Health> = obs.seen.lock().unwrap().health.clone();
    let mut undecodable_logged = BTreeMap::new();
    for svc in SERVICES {
        let log = stack.full_log(svc).unwrap_or_default();
        undecodable_logged.insert(*svc, log.matches("undecodable payload").count());
    }
    let per_service: BTreeMap<&String, (u64, u64)> = health
        .iter()
        .map(|(svc, h)| (svc, decode_errors(h)))
        .collect();
    eprintln!(
        "{name} compose test: {window:.1} s under load, {checks} checks of 7 containers: all \
         running, 0 restarts; joint states {} ({:.0}/s, fewest between two checks {min_states_per_5s}), \
         torque commands {} of which ACTIVE {}, grasp plans {}, controller telemetry {total} of \
         which ACTIVE {active}",
        states1 - states0,
        (states1 - states0) as f64 / window,
        commands1 - commands0,
        active1 - active0,
        plans1 - plans0,
    );
    eprintln!(
        "{name} compose test: services' health (decode errors, payloads received): \
         {per_service:?}; `undecodable payload` lines in their logs: {undecodable_logged:?}"
    );
    eprintln!("{name} compose test: final: {}", obs.summary());

    let fail = |why: String| fail(&stack, why);
    if let Some(svc) = SERVICES.iter().find(|s| !health.contains_key(**s)) {
        fail(format!("no health report from {svc}"));
    }
    let decode: u64 = per_service.values().map(|(d, _)| d).sum();
    if decode > 0 || undecodable_logged.values().any(|n| *n > 0) {
        fail(format!(
            "undecodable payloads: health {per_service:?}, logs {undecodable_logged:?}"
        ));
    }
    // Joint states in every 5 s between checks (1 kHz of simulated time at the plant, which a
    // loaded machine slows; a dead link gives none), the controller mostly ACTIVE on them.
    if min_states_per_5s < 100 {
        fail(format!(
            "joint states stalled: {min_states_per_5s} between two checks"
        ));
    }
    if let Err(e) = crate::faults::mostly_active("under load", total, active) {
        fail(e);
    }

    obs.close().await;
    stack.down();
    let _ = std::fs::remove_dir_all(&secrets);
    eprintln!(
        "{name} compose test: whole run {:.1} s",
        t_up.elapsed().as_secs_f64()
    );
}
