//! `handsync lab` stopped by SIGTERM (or Ctrl-C) takes the services it started with it: none
//! is left running on the bus. Spawns the real binary; needs the service binaries (see
//! tests/lab_smoke.rs) and is skipped, saying so, without them.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use handsync_bus::testing::sigterm_pid;

/// A process's state letter and parent pid, from /proc/<pid>/stat (`None`: gone).
fn stat(pid: u32) -> Option<(String, u32)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // pid (comm) state ppid …: comm may hold spaces, so read after the last ')'.
    let mut fields = stat.rsplit_once(')')?.1.split_whitespace();
    let state = fields.next()?.to_string();
    Some((state, fields.next()?.parse().ok()?))
}

/// Whether `pid` still runs (a zombie has stopped).
fn alive(pid: u32) -> bool {
    stat(pid).is_some_and(|(state, _)| state != "Z")
}

/// Live (not zombie) processes whose parent is `parent`.
fn children_of(parent: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&pid| stat(pid).is_some_and(|(state, ppid)| ppid == parent && state != "Z"))
        .collect()
}

#[test]
fn sigterm_stops_the_experiment_and_every_service_it_started() {
    if let Err(e) = handsync_lab::service::Binaries::locate() {
        eprintln!("SKIPPED: {e}");
        return;
    }
    let out = std::env::temp_dir().join(format!("handsync-lab-interrupt-{}", std::process::id()));
    let mut lab = Command::new(env!("CARGO_BIN_EXE_handsync"))
        .args([
            "lab",
            "wrist-rotation",
            "--objects",
            "cuboid",
            "--replicates",
            "1",
        ])
        .args(["--controller", "adaptive", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("handsync lab starts");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut services = Vec::new();
    while Instant::now() < deadline && services.len() < 2 {
        std::thread::sleep(Duration::from_millis(100));
        services = children_of(lab.id());
    }
    assert!(
        !services.is_empty(),
        "the experiment started its services within 60 s"
    );
    assert!(sigterm_pid(lab.id()), "SIGTERM sent");
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = lab.try_wait().expect("wait") {
            break s;
        }
        assert!(
            Instant::now() < deadline,
            "handsync lab exits within 20 s of SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(
        !status.success(),
        "an interrupted experiment is not a success"
    );
    let deadline = Instant::now() + Duration::from_secs(10);
    while services.iter().any(|&p| alive(p)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let left: Vec<u32> = services.into_iter().filter(|&p| alive(p)).collect();
    assert!(left.is_empty(), "services left running: {left:?}");
    let _ = std::fs::remove_dir_all(&out);
}
