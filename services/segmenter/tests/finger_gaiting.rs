//! Synthetic finger gaiting end to end: the sticky HDP-HMM finds the paper's three segments
//! (contributing, thumb updating, index updating) with the right finger roles, and the plan
//! survives a JSON round trip.

use std::sync::atomic::AtomicBool;

use handsync_segmenter::{
    CONTRIBUTING, FingerRole, INDEX_UPDATING, SegmentSettings, SyntheticGaiting, THUMB_UPDATING,
    TaskPlan, segment,
};

#[test]
fn synthetic_finger_gaiting_gives_three_segments_with_the_right_roles() {
    let demos: Vec<_> = (0..2)
        .map(|i| {
            SyntheticGaiting {
                seed: 100 + i,
                cycles: 3,
                ..Default::default()
            }
            .generate(&format!("gait-{i}"))
        })
        .collect();
    let mut settings = SegmentSettings::default();
    settings.observation.rate_hz = 25.0;
    settings.sampler.truncation = 8;
    settings.sampler.iterations = 300;
    settings.sampler.burn_in = 150;
    settings.protocol.trials = 4;
    settings.protocol.threads = 2;
    let out = segment(&demos, &settings, &|_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.num_states, 3, "trials {:?}", out.trials);
    let h = out.hamming_merged.unwrap();
    assert!(h < 0.08, "Hamming error {h}");
    use FingerRole::{Contributing as C, Detached as D};
    let mut seen = Vec::new();
    for r in &out.roles {
        let label = r
            .matched_label
            .expect("every segment matches a true segment");
        let expected = match label {
            CONTRIBUTING => [C, C, C, C],
            THUMB_UPDATING => [D, C, C, C],
            INDEX_UPDATING => [C, D, C, C],
            other => panic!("unknown label {other}"),
        };
        assert_eq!(r.roles, expected, "segment {} (label {label})", r.segment);
        seen.push(label);
    }
    seen.sort();
    assert_eq!(seen, vec![CONTRIBUTING, THUMB_UPDATING, INDEX_UPDATING]);

    let plan = &out.plan;
    assert_eq!(plan.order.len(), 3);
    // Detached fingers get attractors; contributing ones do not. The thumb's attractor lies
    // off the object centre, near its contact radius (≈ 28 mm).
    for s in &plan.segments {
        for f in 0..4 {
            assert_eq!(s.attractors[f].is_some(), s.roles[f] == D);
        }
        if s.roles[0] == D {
            let a = s.attractors[0].unwrap();
            let r = (a[1] * a[1] + a[2] * a[2]).sqrt();
            assert!((0.02..0.04).contains(&r), "thumb attractor radius {r}");
        }
    }
    // The contributing segment carries the object's roll.
    let contributing = out
        .roles
        .iter()
        .find(|r| r.matched_label == Some(CONTRIBUTING))
        .unwrap();
    let w = plan.segments[contributing.segment].object_velocity;
    assert!(
        w[3..].iter().map(|v| v * v).sum::<f64>().sqrt() > 0.1,
        "{w:?}"
    );

    let path = std::env::temp_dir().join(format!("handsync-plan-{}.json", std::process::id()));
    plan.save_json(&path).unwrap();
    let back = TaskPlan::load_json(&path).unwrap();
    assert_eq!(back.order, plan.order);
    assert_eq!(back.runs.len(), plan.runs.len());
    for (a, b) in back.segments.iter().zip(&plan.segments) {
        assert_eq!(a.roles, b.roles);
        assert_eq!(a.state, b.state);
        for (x, y) in a.attractors.iter().zip(&b.attractors) {
            assert_eq!(x.is_some(), y.is_some());
            if let (Some(x), Some(y)) = (x, y) {
                assert!(x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-12));
            }
        }
    }
}
