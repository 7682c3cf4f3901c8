//! Smoke form of each `handsync lab` experiment: one object, one replicate, lockstep, the
//! short protocol (`Protocol::smoke`), end to end through the real service binaries on an
//! isolated loopback bus. They look for the binaries beside this test's target dir
//! (`<target>/<profile>/handsync-sim`, ...) or in HANDSYNC_BIN_DIR (e.g. target/release);
//! without them they say so and are skipped (build them: `cargo build --workspace --bins`).

use std::time::Duration;

use handsync_bus::testing::within;
use handsync_lab::service::{Binaries, LabOptions, Stepping, run};
use handsync_lab::{Controller, Experiment, InHandTask, LabObject, Protocol, Verdict};

fn options(experiment: Experiment, out: &std::path::Path) -> LabOptions {
    LabOptions {
        experiment,
        objects: vec![LabObject::Cuboid],
        tasks: Some(vec![InHandTask::Rotate30]),
        controllers: vec![Controller::Adaptive],
        replicates: 1,
        max_attempts: 1,
        stepping: Stepping::Lockstep,
        seed: 1,
        record: false,
        // The wrist-rotation smoke also checks Algorithm 1's warm start: a judged trial
        // leaves its gains for the next one.
        warm_start: experiment == Experiment::WristRotation,
        initial_gains: None,
        out: out.to_path_buf(),
        protocol: Protocol::smoke(),
        hand: "left".into(),
        listen: None,
        monitor_http: None,
        progress_bar: false,
        jobs: 1,
    }
}

/// One stack at a time: the two smoke runs share the machine's cores.
static SERIAL: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

async fn smoke(experiment: Experiment, figure: &str) {
    let _one_at_a_time = SERIAL.lock().await;
    if let Err(e) = Binaries::locate() {
        eprintln!("SKIPPED: {e}");
        return;
    }
    let out = std::env::temp_dir().join(format!(
        "handsync-lab-smoke-{}-{}",
        experiment.name(),
        std::process::id()
    ));
    let outcome = within(Duration::from_secs(120), run(options(experiment, &out)))
        .await
        .expect("the smoke run ends within 2 minutes")
        .expect("the runner runs");
    assert_eq!(outcome.trials.len(), 1);
    let t = &outcome.trials[0];
    eprintln!(
        "{experiment}: {} (max displacement {:.1} mm, error {:.1} %, {} force-closure plans, {:.1} s)",
        t.verdict,
        t.max_displacement * 1e3,
        t.tracking_error_pct,
        t.force_closure_plans,
        t.wall_s
    );
    assert!(
        !matches!(t.verdict, Verdict::Aborted { .. }),
        "the trial was judged: {}",
        t.verdict
    );
    assert!(!t.displacement.is_empty(), "object poses were recorded");
    assert!(t.force_closure_plans > 0, "the grasp service planned");
    if experiment == Experiment::InHand {
        assert!(!t.error_profile.is_empty());
    }
    for f in ["report.md", "trials.csv", "series.csv", figure] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "header and the one trial");
    if experiment == Experiment::WristRotation {
        let gains = out.join("gains").join("cuboid.json");
        let text = std::fs::read_to_string(&gains).expect("the judged trial kept its gains");
        assert!(
            text.contains("handsync-controller/adaptive-gains/v1"),
            "{text}"
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains(LabObject::Cuboid.label()));
    let _ = std::fs::remove_dir_all(&out);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wrist_rotation_smoke_runs_end_to_end() {
    smoke(Experiment::WristRotation, "fig12.png").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn in_hand_smoke_runs_end_to_end() {
    smoke(Experiment::InHand, "fig15.png").await;
}

/// `--jobs 2`: two cells at once, each on its own bus with its own services; both are judged
/// and the results come back in the run's order (cuboid, then baseball), whichever ends first.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_cells_run_at_once_on_their_own_buses() {
    let _one_at_a_time = SERIAL.lock().await;
    if let Err(e) = Binaries::locate() {
        eprintln!("SKIPPED: {e}");
        return;
    }
    let out = std::env::temp_dir().join(format!("handsync-lab-smoke-jobs-{}", std::process::id()));
    let opts = LabOptions {
        objects: vec![LabObject::Cuboid, LabObject::Baseball],
        warm_start: false,
        jobs: 2,
        ..options(Experiment::WristRotation, &out)
    };
    let outcome = within(Duration::from_secs(180), run(opts))
        .await
        .expect("the two cells end within 3 minutes")
        .expect("the runner runs");
    let objects: Vec<LabObject> = outcome.trials.iter().map(|t| t.object).collect();
    assert_eq!(objects, [LabObject::Cuboid, LabObject::Baseball]);
    for t in &outcome.trials {
        eprintln!(
            "{}: {} (max displacement {:.1} mm, {} force-closure plans, {:.1} s)",
            t.object.scene(),
            t.verdict,
            t.max_displacement * 1e3,
            t.force_closure_plans,
            t.wall_s
        );
        assert!(
            !matches!(t.verdict, Verdict::Aborted { .. }),
            "{} was judged: {}",
            t.object.scene(),
            t.verdict
        );
        assert!(t.force_closure_plans > 0, "its own grasp service planned");
    }
    assert_eq!(outcome.info.jobs, 2);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("2 jobs at once"), "{report}");
    let _ = std::fs::remove_dir_all(&out);
}
