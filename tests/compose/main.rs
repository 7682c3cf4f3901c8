//! The compose test (issue 7, part 2): deploy/docker-compose.yml brought up with the images of
//! deploy/build-images.sh, watched from the host by a zenoh client on the router's published
//! port.
//!
//! 1. every service's liveliness shows on the bus;
//! 2. the simulated hand grasps the cuboid: joint states, grasp plans (from the sim's contacts)
//!    and ACTIVE torque commands flow, and the dashboard (monitor container) serves them live;
//! 3. once the sim has let go of the cuboid with every fingertip on it, tactile is killed
//!    (`faults.rs`): the controller stays ACTIVE, the object, when held at the kill, is still
//!    held 3 s later (judged as `handsync demo` judges the grasp), tactile rejoins;
//! 4. the grasp container is stopped mid-grasp: its liveliness goes, plans stop, and the
//!    controller stays ACTIVE on the last plan; started again, it rejoins and plans flow again;
//! 5. more faults mid-grasp (`faults.rs`): the planner cut from the network, the router
//!    restarted; each with what the stack must do and its figures printed;
//! 6. the sim container is stopped: the controller's telemetry and commands go to SAFE_STOP;
//! 7. everything comes down (also on failure). A failed step prints the logs of the services
//!    it concerns and the router's.
//!
//! `hardened.rs`: the hardened stack (QUIC, mutual TLS, ACL) under its load for 90 s.
//!
//! Ignored in `cargo test`: it needs a Docker engine and the images; `make compose-test`
//! builds them (reusing the debug binaries of `cargo test`) and runs it. Without a Docker
//! engine it prints SKIPPED and passes.
//!
//! The quality of the grasp itself (contacts made, object held, in-hand displacement) is
//! printed, not asserted, except that an object held when tactile is killed must stay held:
//! the controller's tuning is tracked separately (services/controller/tests/sim_e2e.rs).

mod faults;
mod hardened;
mod observer;
mod stack;

use handsync_proto::v1 as pb;
use observer::Observer;
use stack::{SERVICES, Stack};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs one step; on failure prints the logs of `services` and panics with the reason.
async fn step<T>(
    stack: &Stack,
    name: &str,
    services: &[&str],
    fut: impl std::future::Future<Output = Result<T, String>>,
) -> T {
    let t0 = Instant::now();
    match fut.await {
        Ok(v) => {
            eprintln!(
                "compose test: {name}: ok ({:.1} s)",
                t0.elapsed().as_secs_f64()
            );
            v
        }
        Err(e) => {
            eprintln!("compose test: {name}: FAILED: {e}");
            eprintln!("{}", stack.logs(services));
            panic!("compose test step {name:?} failed: {e}");
        }
    }
}

#[ignore = "needs a Docker engine and the images of deploy/build-images.sh: run `make compose-test`"]
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compose_stack_grasps_survives_planner_restart_and_safe_stops_without_plant() {
    if !stack::ready("the compose test", "make compose-test") {
        return;
    }
    let port = handsync_bus::testing::free_port().expect("a free port");
    let monitor_port = handsync_bus::testing::free_port().expect("a free port");
    let mut stack = Stack::new(&repo(), port, monitor_port);
    let t_up = Instant::now();
    step(&stack, "compose up", SERVICES, async {
        stack.compose(&["up", "-d"]).map(|_| ())
    })
    .await;

    let obs = step(&stack, "observer connects", &[], async {
        let t0 = Instant::now();
        loop {
            match Observer::connect(&stack.endpoint()).await {
                Ok(o) => return Ok(o),
                Err(e) if t0.elapsed() > Duration::from_secs(30) => return Err(e),
                Err(_) => tokio::time::sleep(Duration::from_millis(300)).await,
            }
        }
    })
    .await;

    // 1. Liveliness of every service.
    every_service_alive(&stack, &obs).await;
    eprintln!(
        "compose test: stack up and alive after {:.1} s",
        t_up.elapsed().as_secs_f64()
    );

    // 2. The grasp: states, plans and ACTIVE control flow.
    let t_grasp = Instant::now();
    step(&stack, "joint states flow", &["sim"], async {
        obs.wait_for("joint states", Duration::from_secs(20), |s| {
            s.joint_states > 100
        })
        .await
    })
    .await;
    controller_active(&stack, &obs).await;
    step(&stack, "grasp plans flow", &["grasp", "sim"], async {
        obs.wait_for("grasp plans", Duration::from_secs(30), |s| s.plans >= 5)
            .await
    })
    .await;
    dashboard_shows_the_live_grasp(&stack).await;
    // The sim lets go of the cuboid once every fingertip is on it (at most 8 s of simulated
    // time after the first ACTIVE command): the grasp's reference. Not a failure when it does
    // not come (the grasp's quality is reported, not asserted); the tactile kill below then
    // says the hold was not checked.
    let let_go = obs
        .wait_for(
            "the sim letting go with every fingertip on the object",
            Duration::from_secs(20),
            |s| s.grasp.judge.started(),
        )
        .await;
    // Let the hand hold it alone for 2 s before disturbing it: a grasp that fails at the
    // let-go shows it by then (it fell 0.3-0.5 s after it, or slid out within 2 s).
    tokio::time::sleep(Duration::from_secs(2)).await;
    eprintln!(
        "compose test: grasp after {:.1} s ({}): {}",
        t_grasp.elapsed().as_secs_f64(),
        match &let_go {
            Ok(_) => "let go with every fingertip on it".to_string(),
            Err(e) => e.clone(),
        },
        obs.summary()
    );

    // 3. Tactile killed while the object is held (issue 17, item 8): the hold is checked.
    let r = step(
        &stack,
        "kill tactile",
        &["tactile", "controller", "sim"],
        async { faults::tactile_killed(&stack, &obs).await },
    )
    .await;
    eprintln!("compose test: {r}");

    // 4. The planner stops mid-grasp; the controller holds with the last plan.
    step(&stack, "stop grasp", &["grasp"], async {
        stack
            .compose(&["stop", "--timeout", "5", "grasp"])
            .map(|_| ())
    })
    .await;
    eprintln!(
        "compose test: grasp container exit code after stop: {:?} (137: killed after the grace period)",
        stack.exit_code("grasp")
    );
    step(&stack, "grasp's liveliness gone", &["grasp"], async {
        obs.wait_alive("grasp gone", Duration::from_secs(15), |a| {
            !a.contains("grasp")
        })
        .await
    })
    .await;
    let (plans_at_stop, modes_at_stop) = {
        let s = obs.seen.lock().unwrap();
        (s.plans, s.telemetry_modes.clone())
    };
    tokio::time::sleep(Duration::from_secs(3)).await;
    step(&stack, "controller holds without the planner", &["controller", "sim"], async {
        let (total, active) = faults::samples_since(&obs, &modes_at_stop);
        let (safe, new_plans) = {
            let s = obs.seen.lock().unwrap();
            let k = pb::ControlMode::SafeStop as i32;
            let safe = s.telemetry_modes.get(&k).copied().unwrap_or(0)
                - modes_at_stop.get(&k).copied().unwrap_or(0);
            (safe, s.plans - plans_at_stop)
        };
        eprintln!(
            "compose test: 3 s with the planner down: {total} telemetry samples, {active} ACTIVE, {safe} SAFE_STOP, {new_plans} plans"
        );
        // The controller keeps its law (ACTIVE) on the last plan, or on its built-in approach
        // when no plan was ever accepted; SAFE_STOP samples here are joint-state gaps of the
        // plant on a loaded machine, not the planner's absence, and must stay rare.
        faults::mostly_active("the planner down", total, active)?;
        if new_plans > 0 {
            Err(format!("{new_plans} plans arrived from a stopped planner"))
        } else {
            Ok(())
        }
    })
    .await;
    step(&stack, "start grasp again", &["grasp"], async {
        stack.compose(&["start", "grasp"]).map(|_| ())
    })
    .await;
    step(&stack, "grasp rejoins", &["grasp"], async {
        obs.wait_alive("grasp back", Duration::from_secs(30), |a| {
            a.contains("grasp")
        })
        .await?;
        obs.wait_for("new plans", Duration::from_secs(30), |s| {
            s.plans >= plans_at_stop + 5
        })
        .await
    })
    .await;
    eprintln!(
        "compose test: after the planner's restart: {}",
        obs.summary()
    );

    // 5. More faults mid-grasp (issue 17, item 8).
    let r = step(
        &stack,
        "cut grasp from the network",
        &["grasp", "controller"],
        async { faults::planner_cut_from_the_network(&stack, &obs).await },
    )
    .await;
    eprintln!("compose test: {r}");
    let r = step(&stack, "restart the router", SERVICES, async {
        faults::router_restarted(&stack, &obs).await
    })
    .await;
    eprintln!("compose test: {r}");

    // 6. The plant stops: the controller goes to SAFE_STOP.
    let safe_before = obs
        .seen
        .lock()
        .unwrap()
        .command_modes
        .get(&(pb::ControlMode::SafeStop as i32))
        .copied()
        .unwrap_or(0);
    let t_stop = Instant::now();
    step(&stack, "stop sim", &["sim"], async {
        stack
            .compose(&["stop", "--timeout", "5", "sim"])
            .map(|_| ())
    })
    .await;
    let to_safe = step(
        &stack,
        "controller SAFE_STOP",
        &["controller", "sim"],
        async {
            obs.wait_for(
                "SAFE_STOP telemetry and commands",
                Duration::from_secs(10),
                |s| {
                    // SAFE_STOP, and no ACTIVE sample for a second: it stays there.
                    s.last_mode
                        .is_some_and(|(m, _)| m == pb::ControlMode::SafeStop)
                        && s.last_active_at
                            .is_none_or(|t| t.elapsed() > Duration::from_secs(1))
                        && s.command_modes
                            .get(&(pb::ControlMode::SafeStop as i32))
                            .is_some_and(|n| *n > safe_before)
                },
            )
            .await
        },
    )
    .await;
    let first_safe = obs
        .seen
        .lock()
        .unwrap()
        .mode_changes
        .iter()
        .find(|(at, m)| *at >= t_stop && *m == pb::ControlMode::SafeStop)
        .map(|(at, _)| at.duration_since(t_stop).as_secs_f64());
    eprintln!(
        "compose test: first SAFE_STOP telemetry {first_safe:?} s after `stop sim` was issued; held with no ACTIVE for 1 s, {:.1} s after the stop returned",
        to_safe.as_secs_f64()
    );
    eprintln!(
        "compose test: sim container exit code after stop: {:?}",
        stack.exit_code("sim")
    );
    step(&stack, "sim's liveliness gone", &["sim"], async {
        obs.wait_alive("sim gone", Duration::from_secs(15), |a| !a.contains("sim"))
            .await
    })
    .await;
    {
        let s = obs.seen.lock().unwrap();
        if let Some(t) = &s.last_active {
            let alphas: Vec<String> = t
                .fingers
                .iter()
                .map(|f| format!("{:.2}", f.alpha))
                .collect();
            let err: Vec<String> = t
                .fingers
                .iter()
                .map(|f| format!("{:.1}", f.tracking_error * 1e3))
                .collect();
            eprintln!(
                "compose test: last ACTIVE telemetry: α [{}], tracking error mm [{}], z^c {:.3}",
                alphas.join(" "),
                err.join(" "),
                t.z_coupling
            );
        }
        let touching = s
            .contacts
            .values()
            .filter(|c| **c == pb::ContactStatus::InContact as i32)
            .count();
        let plan = s
            .last_plan
            .as_ref()
            .map(|(p, _)| (p.status, p.eta, p.message.clone()));
        eprintln!("compose test: last grasp plan (status, η, message): {plan:?}");
        eprintln!(
            "compose test: grasp quality (reported, not asserted): {touching} fingers in contact at the end, object z {:?}, {}",
            s.object_z,
            s.grasp.judge.summary()
        );
    }
    eprintln!("compose test: final: {}", obs.summary());

    // 7. Down.
    obs.close().await;
    let t_down = Instant::now();
    stack.down();
    eprintln!(
        "compose test: down in {:.1} s; whole run {:.1} s",
        t_down.elapsed().as_secs_f64(),
        t_up.elapsed().as_secs_f64()
    );
}

/// Step: every service's liveliness token on the bus (60 s).
async fn every_service_alive(stack: &Stack, obs: &Observer) {
    step(stack, "every service alive", SERVICES, async {
        obs.wait_alive(
            "sim, tactile, grasp, controller, segmenter, monitor",
            Duration::from_secs(60),
            |a| SERVICES.iter().all(|s| a.contains(*s)),
        )
        .await
    })
    .await;
}

/// Step: the controller's telemetry ACTIVE and more than 50 ACTIVE commands (30 s).
async fn controller_active(stack: &Stack, obs: &Observer) {
    step(stack, "controller ACTIVE", &["controller", "sim"], async {
        obs.wait_for(
            "ACTIVE telemetry and commands",
            Duration::from_secs(30),
            |s| {
                s.last_mode
                    .is_some_and(|(m, _)| m == pb::ControlMode::Active)
                    && s.command_modes
                        .get(&(pb::ControlMode::Active as i32))
                        .is_some_and(|n| *n > 50)
            },
        )
        .await
    })
    .await;
}

/// Step: the dashboard (monitor container) serves a live frame (20 s).
async fn dashboard_shows_the_live_grasp(stack: &Stack) {
    step(
        stack,
        "dashboard shows the live grasp",
        &["monitor"],
        async {
            let addr = stack.monitor_addr();
            let t0 = Instant::now();
            loop {
                let seen = dashboard_frame(&addr).await;
                match &seen {
                    Ok(f) if dashboard_is_live(f) => return Ok(()),
                    _ if t0.elapsed() > Duration::from_secs(20) => {
                        return Err(format!("GET http://{addr}/api/frame: {seen:?}"));
                    }
                    _ => tokio::time::sleep(Duration::from_millis(500)).await,
                }
            }
        },
    )
    .await;
}

/// `GET /api/frame` of the dashboard, as JSON (plain HTTP/1.0 over a socket; bounded).
async fn dashboard_frame(addr: &str) -> Result<serde_json::Value, String> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let io = async {
        let mut s = tokio::net::TcpStream::connect(addr).await?;
        s.write_all(b"GET /api/frame HTTP/1.0\r\nHost: monitor\r\n\r\n")
            .await?;
        let mut buf = Vec::new();
        s.read_to_end(&mut buf).await?;
        Ok::<_, std::io::Error>(buf)
    };
    let buf = tokio::time::timeout(Duration::from_secs(5), io)
        .await
        .map_err(|_| "timed out".to_string())?
        .map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&buf);
    let body = text
        .split_once("\r\n\r\n")
        .map(|(_, b)| b)
        .ok_or("no HTTP body")?;
    serde_json::from_str(body).map_err(|e| format!("{e}: {body:.200}"))
}

/// The dashboard's frame carries controller telemetry and shows the sim and controller up.
fn dashboard_is_live(f: &serde_json::Value) -> bool {
    let up = |svc: &str| {
        f["services"].as_array().is_some_and(|a| {
            a.iter().any(|s| {
                s["name"].as_str().is_some_and(|n| n.starts_with(svc)) && s["status"] == "up"
            })
        })
    };
    !f["controller"].is_null() && up("sim/") && up("controller/")
}
