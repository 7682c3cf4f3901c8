//! The segmentation job service end to end: real `handsync-segmenter` processes on an
//! isolated loopback mesh (debug-build sized jobs; every wait bounded).

mod service;

use std::time::Duration;

use handsync_bus::{segmenter, testing, zenoh};
use handsync_proto::v1 as pb;
use prost::Message;
use service::*;

async fn workers_seen(session: &zenoh::Session) -> usize {
    match session
        .liveliness()
        .get(segmenter::workers_alive())
        .timeout(Duration::from_secs(1))
        .await
    {
        Ok(r) => {
            let mut n = 0;
            while let Ok(reply) = r.recv_async().await {
                n += reply.result().is_ok() as usize;
            }
            n
        }
        Err(_) => 0,
    }
}

async fn wait_workers(session: &zenoh::Session, n: usize) {
    testing::wait_until(WAIT, async || workers_seen(session).await >= n)
        .await
        .expect("workers never appeared");
}

/// A peer connected to every endpoint (peers do not forward between their neighbours).
async fn mesh_peer(endpoints: &[&str]) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    let list = serde_json::to_string(endpoints).unwrap();
    for (k, v) in [
        ("mode", "\"peer\""),
        ("connect/endpoints", list.as_str()),
        ("listen/endpoints", "[]"),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
    ] {
        c.insert_json5(k, v).unwrap();
    }
    zenoh::open(c).await.expect("probe session")
}

fn outcome_json(path: &std::path::Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).expect("read outcome")).expect("json");
    v.as_object_mut().expect("object").remove("job_id");
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_worker_mid_job_still_gives_the_single_worker_result() {
    let dir = std::env::temp_dir().join(format!("segsvc-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (ea, eb) = (endpoint(), endpoint());
    let mut a = worker("wa", &ea, &[], &dir);
    let mut b = worker("wb", &eb, &[&ea], &dir);
    let probe = mesh_peer(&[&ea, &eb]).await;
    wait_workers(&probe, 2).await;

    let (trials, iterations, seed) = (8, 40, 11);
    let mut args = job_args(trials, iterations, seed);
    args.extend(["--job-id".into(), "kill1".into()]);
    let (mut sub, mut lines) = submit(&[&ea, &eb], &args);
    let head = read_until(&mut lines, "accepted by segmenter/").await;
    let coordinator = if head.iter().any(|l| l.contains("segmenter/wa")) {
        "wa"
    } else {
        "wb"
    };
    // Mid-job: at least one trial finished, more to run. Progress may skip a count (two
    // trials ending between two progress messages), so any of 1/8 … 7/8 will do.
    let mid_job = |l: &str| (1..8).any(|k| l.contains(&format!("[RUNNING] {k}/8 trials")));
    let _ = read_until_line(&mut lines, "1/8 … 7/8 trials", mid_job).await;
    let victim = if coordinator == "wa" { &mut b } else { &mut a };
    victim.child().start_kill().expect("kill");
    let _ = victim.child().wait().await;
    let rest = read_until(&mut lines, "DONE").await;
    assert!(exit_ok(&mut sub).await, "submit failed: {rest:#?}");
    let persisted = dir.join("kill1.json");
    wait_file(&persisted).await;

    // The same job on one process, no bus.
    let local = dir.join("local.json");
    let mut cmd = tokio::process::Command::new(BIN);
    bus_env(&mut cmd)
        .stdout(std::process::Stdio::null())
        .arg("segment")
        .args(job_args(trials, iterations, seed))
        .arg("--outcome")
        .arg(&local);
    let st = tokio::time::timeout(WAIT, cmd.status())
        .await
        .expect("segment in time")
        .expect("segment ran");
    assert!(st.success());
    let (dist, single) = (outcome_json(&persisted), outcome_json(&local));
    assert_eq!(
        dist["trials"].as_array().map(Vec::len),
        Some(trials as usize)
    );
    assert_eq!(
        dist, single,
        "distributed result differs from the single-worker run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submit_progress_result_and_cancel() {
    let dir = std::env::temp_dir().join(format!("segsvc-rt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let ea = endpoint();
    let _a = worker("solo", &ea, &[], &dir);
    let probe = testing::connected_peer(&ea).await.expect("probe session");
    wait_workers(&probe, 1).await;

    // Round trip: progress lines, the result, the persisted outcome.
    let mut args = job_args(3, 20, 5);
    args.extend(["--job-id".into(), "rt1".into()]);
    let (mut sub, mut lines) = submit(&[&ea], &args);
    let out = read_until(&mut lines, "states found").await;
    assert!(out.iter().any(|l| l.contains("QUEUED")), "{out:#?}");
    assert!(out.iter().any(|l| l.contains("3/3 trials")), "{out:#?}");
    assert!(out.iter().any(|l| l.contains("DONE")), "{out:#?}");
    assert!(exit_ok(&mut sub).await);
    wait_file(&dir.join("rt1.json")).await;
    let r = probe
        .get(segmenter::job_result("rt1").unwrap())
        .timeout(Duration::from_secs(5))
        .await
        .unwrap()
        .recv_async()
        .await
        .expect("a result reply");
    let r = pb::SegmentationResult::decode(&*r.result().expect("ok reply").payload().to_bytes())
        .expect("a SegmentationResult");
    assert_eq!(r.state, pb::JobState::Done as i32);
    assert_eq!(r.state_sequences.len(), 2);
    assert!(r.num_states >= 1);
    assert!(
        (0.0..=1.0).contains(&r.hamming_error),
        "labels are known: {}",
        r.hamming_error
    );
    let plan = r.plan.expect("a plan");
    assert!(!plan.segments.is_empty());
    assert!(plan.segments.iter().all(|s| s.roles.len() == 4));
    assert_eq!(plan.source_job, "rt1");

    // Cancel: a long job, cancelled once running.
    let mut args = job_args(50, 2000, 5);
    args.extend(["--job-id".into(), "long1".into()]);
    let (mut sub, mut lines) = submit(&[&ea], &args);
    let _ = read_until(&mut lines, "RUNNING").await;
    let mut cmd = tokio::process::Command::new(BIN);
    bus_env(&mut cmd).args(["cancel", "long1", "--connect", &ea]);
    let out = tokio::time::timeout(WAIT, cmd.output())
        .await
        .expect("cancel in time")
        .expect("cancel ran");
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("cancel requested"));
    let _ = read_until(&mut lines, "CANCELLED").await;
    assert!(!exit_ok(&mut sub).await, "a cancelled job is not a success");
    assert!(!dir.join("long1.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

async fn submit_raw(session: &zenoh::Session, payload: Vec<u8>) -> Result<Vec<u8>, String> {
    let replies = session
        .get(segmenter::jobs_submit())
        .payload(payload)
        .timeout(Duration::from_secs(10))
        .await
        .map_err(|e| e.to_string())?;
    let reply = tokio::time::timeout(WAIT, replies.recv_async())
        .await
        .map_err(|_| "no reply in time".to_string())?
        .map_err(|_| "no reply".to_string())?;
    match reply.result() {
        Ok(s) => Ok(s.payload().to_bytes().into_owned()),
        Err(e) => Err(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned()),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_jobs_get_a_clear_error() {
    let dir = std::env::temp_dir().join(format!("segsvc-bad-{}", std::process::id()));
    let ea = endpoint();
    let mut a = worker("judge", &ea, &[], &dir);
    let probe = testing::connected_peer(&ea).await.expect("probe session");
    wait_workers(&probe, 1).await;

    let e = submit_raw(&probe, vec![0xff, 0x01, 0x02])
        .await
        .unwrap_err();
    assert!(e.contains("malformed handsync.v1.SegmentationJob"), "{e}");

    let seq = |dim: u32, data: Vec<f64>| pb::Sequence {
        dim,
        data,
        labels: vec![],
    };
    let job = |demos: Vec<pb::Demonstration>, trials: u32| pb::SegmentationJob {
        demonstrations: demos,
        settings: Some(pb::SegmentationSettings {
            trials,
            iterations: 4,
            ..Default::default()
        }),
        ..Default::default()
    };
    let demo = |seqs| pb::Demonstration {
        name: "d".into(),
        rate_hz: 50.0,
        sequences: seqs,
        ..Default::default()
    };
    let cases = [
        (job(vec![], 2), "no demonstrations"),
        (
            job(vec![demo(vec![seq(2, vec![0.0, f64::NAN, 1.0, 2.0])])], 2),
            "not finite",
        ),
        (
            job(vec![demo(vec![seq(3, vec![0.0; 7])])], 2),
            "multiple of dim",
        ),
        (
            job(
                vec![
                    demo(vec![seq(2, vec![0.0; 8])]),
                    demo(vec![seq(3, vec![0.0; 9])]),
                ],
                2,
            ),
            "differs",
        ),
        (job(vec![demo(vec![])], 2), "no sequences"),
    ];
    for (j, why) in cases {
        let e = submit_raw(&probe, j.encode_to_vec()).await.unwrap_err();
        assert!(e.contains(why), "expected {why:?} in {e:?}");
    }
    let mut bad_id = job(
        vec![demo(vec![seq(2, (0..40).map(f64::from).collect())])],
        2,
    );
    bad_id.job_id = "a/b".into();
    let e = submit_raw(&probe, bad_id.encode_to_vec())
        .await
        .unwrap_err();
    assert!(e.contains("invalid job id"), "{e}");

    // Still serving: a valid ψ-only job (no kinematics: no plan) is accepted and finishes.
    let mut ok = job(
        vec![demo(vec![seq(
            2,
            (0..80).map(|i| (i % 7) as f64).collect(),
        )])],
        2,
    );
    ok.job_id = "psi-only".into();
    let reply = submit_raw(&probe, ok.encode_to_vec())
        .await
        .expect("accepted");
    let p = pb::JobProgress::decode(&*reply).expect("JobProgress");
    assert_eq!(p.job_id, "psi-only");
    assert_eq!(p.state, pb::JobState::Queued as i32);
    wait_file(&dir.join("psi-only.json")).await;
    assert!(a.exited().unwrap().is_none(), "the service must still run");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A result that cannot be saved (the plans folder is blocked by a regular file) is a FAILED
/// job with the reason, not DONE; nothing half-written is left behind.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_save_is_a_failed_job() {
    let dir = std::env::temp_dir().join(format!("segsvc-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let blocker = dir.join("not-a-folder");
    std::fs::write(&blocker, b"a file where the plans folder should be").unwrap();
    let ea = endpoint();
    let _a = worker("nosave", &ea, &[], &blocker.join("plans"));
    let probe = testing::connected_peer(&ea).await.expect("probe session");
    wait_workers(&probe, 1).await;
    let mut args = job_args(2, 10, 3);
    args.extend(["--job-id".into(), "nosave1".into()]);
    let (mut sub, mut lines) = submit(&[&ea], &args);
    let out = read_until(&mut lines, "FAILED").await;
    let failed = out.iter().find(|l| l.contains("FAILED")).unwrap();
    assert!(failed.contains("not saved"), "{out:#?}");
    assert!(!out.iter().any(|l| l.contains("DONE")), "{out:#?}");
    assert!(!exit_ok(&mut sub).await, "submit reports the failed job");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "only the blocking file: no partial result"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
