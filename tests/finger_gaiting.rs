//! `handsync lab finger-gaiting`, learning stage, end to end on an isolated loopback bus:
//! the sim's teacher makes two short demonstrations (one rolling task each), the runner
//! records them from the bus into the segmenter's format, and the segmenter service learns
//! the task segments and finger roles. Checks what Section VII-D says the segmentation finds:
//! a contributing segment with every finger in contact, one where the thumb updates and one
//! where the index does, against the teacher's phases. Needs the service binaries
//! (`cargo build --workspace --bins`), else SKIPPED.

use std::time::Duration;

use handsync_bus::testing::within;
use handsync_lab::gaiting::plan_summary;
use handsync_lab::service::Binaries;
use handsync_lab::service::gaiting::{GaitingOptions, learn};
use handsync_segmenter::FingerRole;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn demonstrations_from_the_teacher_segment_into_the_papers_three_phases() {
    match Binaries::locate() {
        Ok(b) if b.segmenter.is_some() => {}
        Ok(_) => {
            eprintln!("SKIPPED: handsync-segmenter is not built");
            return;
        }
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    }
    let out = std::env::temp_dir().join(format!("handsync-finger-gaiting-{}", std::process::id()));
    let opts = GaitingOptions {
        demos: 3,
        rolling_tasks: 2,
        seed: 1,
        trials: 6,
        iterations: 400,
        out: out.clone(),
        hand: "left".into(),
        listen: None,
        record: false,
    };
    let learned = within(Duration::from_secs(300), learn(&opts))
        .await
        .expect("learning ends within 5 minutes")
        .expect("demonstrations and segmentation run");
    eprintln!("{}", plan_summary(&learned.outcome));
    assert_eq!(learned.demonstrations.len(), 3);
    for (name, stats) in &learned.demonstrations {
        assert!(
            stats.mocap > 500,
            "{name}: {} motion-capture samples",
            stats.mocap
        );
        assert!(
            stats.pressure > 100,
            "{name}: {} pressure samples",
            stats.pressure
        );
        assert!(
            out.join("demonstrations")
                .join(format!("{name}.mocap.csv"))
                .is_file()
        );
    }
    // Against the teacher's phases after optimal label matching (chance: about two thirds of
    // the steps wrong). Short runs of the sampler leave extra short-lived states (the README's
    // table: 21–36 %), so the bound is loose; the roles below are the plan's substance.
    let hamming = learned
        .outcome
        .hamming
        .expect("the teacher's phases label every sample");
    assert!(hamming < 0.45, "Hamming error {hamming}");
    let plan = learned.outcome.plan.as_ref().expect("a plan");
    // Segmenter finger order: thumb, index, middle, ring.
    use FingerRole::{Contributing as C, Detached as D};
    let has = |thumb: FingerRole, index: FingerRole| {
        plan.segments
            .iter()
            .any(|s| s.roles[0] == thumb && s.roles[1] == index)
    };
    assert!(has(C, C), "a segment where thumb and index contribute");
    assert!(has(D, C), "a segment where the thumb updates");
    assert!(has(C, D), "a segment where the index updates");
    assert!(learned.plan_path.is_file(), "the wire plan is written");
    let _ = std::fs::remove_dir_all(&out);
}
