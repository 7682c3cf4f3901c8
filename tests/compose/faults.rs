//! Issue 17, item 8: faults injected into the running stack mid-grasp, each with what the
//! system must do and the figures it is measured by.
//!
//! - **tactile killed** (SIGKILL): the controller stays ACTIVE on the plan it has, the object
//!   stays held (checked when it was held at the kill, judged as `handsync demo` judges the
//!   grasp), and the restarted tactile rejoins;
//! - **a container cut from the network** (`docker network disconnect`, the grasp planner):
//!   its liveliness goes when the router's lease on it expires, the controller stays ACTIVE,
//!   and reconnected it rejoins and plans again;
//! - **the router restarted**: every service's session comes back on its own, the controller
//!   is ACTIVE again and joint states flow; the time until every service is back is measured
//!   (the goal: 2 s).

use crate::observer::Observer;
use crate::stack::{SERVICES, Stack};
use handsync_proto::v1 as pb;
use std::process::Command;
use std::time::{Duration, Instant};

/// How far the object may move in the hand while a fault lasts and still count as held (m).
const HELD_SINK: f64 = 0.02;

/// Telemetry samples (all, ACTIVE) since `from`, from the observer's per-mode counts.
pub fn samples_since(obs: &Observer, from: &std::collections::BTreeMap<i32, u64>) -> (u64, u64) {
    let s = obs.seen.lock().unwrap();
    let active = pb::ControlMode::Active as i32;
    let total = s.telemetry_modes.values().sum::<u64>() - from.values().sum::<u64>();
    let act = s.telemetry_modes.get(&active).copied().unwrap_or(0)
        - from.get(&active).copied().unwrap_or(0);
    (total, act)
}

fn modes(obs: &Observer) -> std::collections::BTreeMap<i32, u64> {
    obs.seen.lock().unwrap().telemetry_modes.clone()
}

/// The controller ACTIVE in at least 80 % of `total` telemetry samples (at least 100 of them).
pub fn mostly_active(what: &str, total: u64, active: u64) -> Result<(), String> {
    if total < 100 {
        Err(format!(
            "{what}: controller telemetry stalled ({total} samples)"
        ))
    } else if (active as f64) < 0.8 * total as f64 {
        Err(format!(
            "{what}: controller ACTIVE in {active} of {total} samples"
        ))
    } else {
        Ok(())
    }
}

/// The grasp as the demo judges it: (held so far, displacement from the reference now (m),
/// the judge's one-line summary).
fn grasp_now(obs: &Observer) -> (bool, f64, String) {
    let s = obs.seen.lock().unwrap();
    (
        s.grasp.held(),
        s.grasp.judge.displacement(),
        s.grasp.judge.summary(),
    )
}

/// SIGKILL to the tactile service mid-grasp, 3 s without it, then started again. When the
/// object was held at the kill (`HandOverGrasp::held`: the sim had let go of it with every fingertip
/// on it, the judge had not seen it dropped and it had stayed within 15 mm), it must still
/// be held 3 s later (not dropped by the judge) and have moved less than [`HELD_SINK`] in the
/// hand meanwhile.
pub async fn tactile_killed(stack: &Stack, obs: &Observer) -> Result<String, String> {
    let before = modes(obs);
    let (held_before, d_before, judged_before) = grasp_now(obs);
    stack.compose(&["kill", "tactile"])?;
    obs.wait_alive("tactile gone", Duration::from_secs(15), |a| {
        !a.contains("tactile")
    })
    .await?;
    tokio::time::sleep(Duration::from_secs(3)).await;
    let (total, active) = samples_since(obs, &before);
    mostly_active("tactile killed", total, active)?;
    let (_, d_after, judged_after) = grasp_now(obs);
    let held_after = obs.seen.lock().unwrap().grasp.judge.lost().is_none();
    let moved = d_after - d_before;
    if held_before && !(held_after && moved.abs() < HELD_SINK) {
        return Err(format!(
            "held at the kill ({judged_before}), not 3 s later with tactile down ({judged_after}; moved {:.1} mm, held: < {:.0} mm)",
            moved * 1e3,
            HELD_SINK * 1e3
        ));
    }
    let object = if held_before {
        format!(
            "object held (in-hand displacement {:.1} mm at the kill, {:.1} mm 3 s later)",
            d_before * 1e3,
            d_after * 1e3
        )
    } else {
        format!("the object was not held at the kill ({judged_before}): hold not checked")
    };
    stack.compose(&["start", "tactile"])?;
    let back = obs
        .wait_alive("tactile back", Duration::from_secs(30), |a| {
            a.contains("tactile")
        })
        .await?;
    Ok(format!(
        "tactile killed: controller ACTIVE in {active} of {total} samples over 3 s, {object}; restarted, alive again after {:.1} s",
        back.as_secs_f64()
    ))
}

/// The container of compose service `service` and the project's network.
fn container_and_network(stack: &Stack, service: &str) -> Result<(String, String), String> {
    let out = stack.compose(&["ps", "-q", service])?;
    let id = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if id.is_empty() {
        return Err(format!("no container for {service}"));
    }
    Ok((id, format!("{}_default", stack.project())))
}

fn docker(args: &[&str]) -> Result<(), String> {
    let o = Command::new("docker")
        .args(args)
        .output()
        .map_err(|e| format!("docker {args:?}: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!(
            "docker {args:?} failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ))
    }
}

/// The grasp planner's container cut from the network until the bus sees it gone, then
/// reconnected: it must rejoin and plan again; the controller stays ACTIVE throughout.
pub async fn planner_cut_from_the_network(stack: &Stack, obs: &Observer) -> Result<String, String> {
    let (id, net) = container_and_network(stack, "grasp")?;
    let before = modes(obs);
    docker(&["network", "disconnect", &net, &id])?;
    let gone = obs
        .wait_alive("grasp gone from the bus", Duration::from_secs(40), |a| {
            !a.contains("grasp")
        })
        .await;
    let (total, active) = samples_since(obs, &before);
    let plans = obs.seen.lock().unwrap().plans;
    docker(&["network", "connect", &net, &id])?;
    let gone = gone?;
    mostly_active("planner cut off", total, active)?;
    let t_back = Instant::now();
    let back = obs
        .wait_alive("grasp back on the bus", Duration::from_secs(40), |a| {
            a.contains("grasp")
        })
        .await?;
    obs.wait_for("plans again", Duration::from_secs(30), |s| {
        s.plans >= plans + 5
    })
    .await?;
    Ok(format!(
        "grasp cut from the network: gone from the bus after {:.1} s (the router's lease), controller ACTIVE in {active} of {total} samples meanwhile; reconnected: alive after {:.1} s, planning again after {:.1} s",
        gone.as_secs_f64(),
        back.as_secs_f64(),
        t_back.elapsed().as_secs_f64()
    ))
}

/// `docker-compose restart router`: every service must reconnect by itself.
pub async fn router_restarted(stack: &Stack, obs: &Observer) -> Result<String, String> {
    let t0 = Instant::now();
    stack.compose(&["restart", "-t", "1", "router"])?;
    let restarted = t0.elapsed();
    let t1 = Instant::now();
    let back = obs
        .wait_alive("every service back", Duration::from_secs(60), |a| {
            SERVICES.iter().all(|s| a.contains(*s))
        })
        .await?;
    let states = obs.seen.lock().unwrap().joint_states;
    let active_again = obs
        .wait_for(
            "ACTIVE telemetry and joint states again",
            Duration::from_secs(30),
            |s| {
                s.joint_states > states + 100
                    && s.last_mode
                        .is_some_and(|(m, at)| m == pb::ControlMode::Active && at > t1)
            },
        )
        .await?;
    let safe_stopped = {
        let s = obs.seen.lock().unwrap();
        s.mode_changes
            .iter()
            .any(|(at, m)| *at >= t0 && *m == pb::ControlMode::SafeStop)
    };
    Ok(format!(
        "router restarted ({:.1} s for `restart`): every service back {:.1} s after it returned, ACTIVE with joint states flowing {:.1} s later; SAFE_STOP seen on the bus after the restart: {safe_stopped}",
        restarted.as_secs_f64(),
        back.as_secs_f64(),
        active_again.as_secs_f64()
    ))
}
