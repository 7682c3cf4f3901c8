//! deploy/docker-compose.ros2.yml, as docker-compose resolves it (`config`; no engine, no
//! images needed): the profile `ros2` holds the bridge and the handsync services and no
//! simulator, every container on the host's network (DDS), the services connected to the
//! bridge's router, and the plant-side guards of handsync-ros2 on: the 100 ms command timeout
//! and the torque clamp (`--max-torque`, which only tightens the hand model's ±0.7 N·m).
//! `ROS_DISTRO` is required. Skipped, with a message, without docker-compose.

use std::path::PathBuf;
use std::process::Command;

fn compose_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../deploy/docker-compose.ros2.yml")
}

fn compose(args: &[&str], envs: &[(&str, &str)]) -> Option<std::process::Output> {
    let mut c = Command::new("docker-compose");
    c.arg("-f").arg(compose_file()).args(args);
    for v in [
        "ROS_DISTRO",
        "HANDSYNC_ROS2_MAX_TORQUE",
        "HANDSYNC_ROS2_ROUTER",
        "HANDSYNC_ROS2_CONTROLLER",
    ] {
        c.env_remove(v);
    }
    for (k, v) in envs {
        c.env(k, v);
    }
    c.output().ok()
}

/// The service blocks of `docker-compose config`'s YAML: name → its lines (2-space indented
/// keys under `services:`).
fn services(yaml: &str) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    let mut in_services = false;
    for line in yaml.lines() {
        if !line.starts_with(' ') {
            in_services = line == "services:";
            continue;
        }
        if !in_services {
            continue;
        }
        if let Some(name) = line.strip_prefix("  ").and_then(|l| l.strip_suffix(':'))
            && !name.starts_with(' ')
        {
            out.push((name.to_string(), Vec::new()));
            continue;
        }
        if let Some((_, lines)) = out.last_mut() {
            lines.push(line.trim().to_string());
        }
    }
    out
}

/// The value that follows `flag` in a block's `command:` list.
fn arg_after<'a>(lines: &'a [String], flag: &str) -> Option<&'a str> {
    let i = lines.iter().position(|l| l == &format!("- {flag}"))?;
    lines
        .get(i + 1)
        .and_then(|l| l.strip_prefix("- "))
        .map(|v| v.trim_matches('\''))
}

#[test]
fn the_ros2_profile_runs_handsync_against_a_ros2_hand_with_its_guards() {
    let Some(version) = compose(&["version"], &[]) else {
        eprintln!("SKIPPED: no docker-compose");
        return;
    };
    assert!(version.status.success());

    // ROS_DISTRO is required.
    let out = compose(&["--profile", "ros2", "config"], &[]).unwrap();
    assert!(!out.status.success(), "config without ROS_DISTRO passed");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("ROS_DISTRO"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let out = compose(
        &["--profile", "ros2", "config"],
        &[("ROS_DISTRO", "humble")],
    )
    .unwrap();
    let yaml = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let blocks = services(&yaml);
    let mut names: Vec<&str> = blocks.iter().map(|(n, _)| n.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "bridge",
            "controller",
            "grasp",
            "monitor",
            "ros2",
            "tactile"
        ],
        "no sim, no router of its own: the bridge is the router"
    );
    for (name, lines) in &blocks {
        let has = |l: &str| lines.iter().any(|x| x == l);
        assert!(has("network_mode: host"), "{name}: not on the host network");
        assert!(has("- ros2"), "{name}: not in the ros2 profile");
        if name == "bridge" {
            assert!(has("ROS_DISTRO: humble"), "{lines:?}");
            assert!(has("- /etc/handsync/ros2/bridge.json5"), "{lines:?}");
        } else {
            assert!(
                has("HANDSYNC_ZENOH_CONNECT: tcp/127.0.0.1:7447")
                    && has("HANDSYNC_ZENOH_MODE: client"),
                "{name}: not a client of the bridge's router: {lines:?}"
            );
            assert!(has("bridge:"), "{name}: does not depend on the bridge");
        }
    }
    let ros2 = &blocks.iter().find(|(n, _)| n == "ros2").unwrap().1;
    assert_eq!(arg_after(ros2, "--command-timeout-ms"), Some("100"));
    assert_eq!(arg_after(ros2, "--max-torque"), Some("0.7"));
    assert_eq!(
        arg_after(ros2, "--controller-name"),
        Some("allegro_hand_effort_controller")
    );

    // The torque cap is the user's to tighten; the timeout is not theirs to turn off.
    let out = compose(
        &["--profile", "ros2", "config"],
        &[("ROS_DISTRO", "jazzy"), ("HANDSYNC_ROS2_MAX_TORQUE", "0.3")],
    )
    .unwrap();
    assert!(out.status.success());
    let blocks = services(&String::from_utf8_lossy(&out.stdout));
    let ros2 = &blocks.iter().find(|(n, _)| n == "ros2").unwrap().1;
    assert_eq!(arg_after(ros2, "--max-torque"), Some("0.3"));
    assert_eq!(arg_after(ros2, "--command-timeout-ms"), Some("100"));
}
