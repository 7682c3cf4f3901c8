//! The control loop the arguments ask for (controller, IK path, adaptation, limits, trigger),
//! and its report after the stop (gains saved, counters, the jitter line the benches parse).

use std::sync::Arc;

use anyhow::Context;
use handsync_controller::{
    AdaptationParams, AdaptiveFinger, AdaptiveGains, AdaptiveLaw, AnyFingerController, ControlLoop,
    CoupledDs, DampedLeastSquares, HAND_JOINTS, HandConfig, HandController, HandFinger, IkPath,
    LoopConfig, NoGravity, PassiveDsFinger, PassiveDsParams, QpWeights, ReferenceModel,
};
use handsync_hand::{Finger, HandModel};

use crate::args::{Args, ControllerArg, IkArg};
use crate::gains::save_final_gains;

/// The service's loop type.
pub type Loop = ControlLoop<HandFinger, AnyFingerController, NoGravity>;

pub fn build_loop(
    args: &Args,
    model: Arc<HandModel>,
) -> anyhow::Result<(Loop, [f64; HAND_JOINTS])> {
    anyhow::ensure!(
        args.rate_hz.is_finite() && args.rate_hz > 0.0,
        "--rate-hz must be > 0"
    );
    let period_ns = (1e9 / args.rate_hz).round() as u64;
    let dt = period_ns as f64 * 1e-9;
    let mut torque_limit = [0.0; HAND_JOINTS];
    for f in Finger::ALL {
        let l = model.torque_limit(f);
        torque_limit[f.index() * 4..f.index() * 4 + 4].copy_from_slice(&l);
    }
    let config = HandConfig {
        torque_limit,
        ..HandConfig::default()
    };
    let mut fingers = Vec::with_capacity(4);
    for _ in 0..4 {
        fingers.push(match args.controller {
            ControllerArg::Adaptive => {
                let ik = match args.ik {
                    IkArg::Pinv => IkPath::PseudoInverse(
                        DampedLeastSquares::default().with_posture_gain(args.posture_gain)?,
                    ),
                    IkArg::Qp => IkPath::condensed_qp(QpWeights::default(), dt)?,
                };
                let mut params = AdaptationParams {
                    form: args.adaptation.form(),
                    ..AdaptationParams::default()
                };
                if let Some(clip) = args.error_clip {
                    params.error_clip = clip;
                }
                if let Some(dz) = args.dead_zone {
                    params.dead_zone = dz;
                }
                if let Some(rate) = args.adaptation_rate {
                    params.lambda_zeta = [rate; 4];
                    params.lambda_r = [rate; 4];
                }
                let law =
                    AdaptiveLaw::new(ReferenceModel::default(), params, AdaptiveGains::default())
                        .context("--adaptation-rate / --error-clip / --dead-zone")?;
                AnyFingerController::Adaptive(AdaptiveFinger::new(law, ik))
            }
            ControllerArg::PassiveDs => {
                let mut params = PassiveDsParams::default();
                if let Some(l1) = args.pds_damping {
                    params.lambda1 = l1;
                    params.lambda_perp = [l1 / 2.0; 2];
                }
                let finger = PassiveDsFinger::new(params).context("--pds-damping")?;
                AnyFingerController::PassiveDs(finger)
            }
        });
    }
    let fingers: [AnyFingerController; 4] = fingers
        .try_into()
        .map_err(|_| anyhow::anyhow!("four fingers"))?;
    let hand = HandController::new(
        HandFinger::all(model),
        fingers,
        CoupledDs::default(),
        NoGravity,
        config,
    )?;
    let trigger = args.trigger.trigger();
    let control = ControlLoop::new(
        hand,
        LoopConfig {
            period_ns,
            stale_periods: args.stale_periods,
            trigger,
        },
    )?;
    Ok((control, torque_limit))
}

/// After the stop: saves the gains (if asked) and prints the loop's counters and jitter.
pub fn finish(
    args: &Args,
    control: &Loop,
    gains_file: &std::path::Path,
    rejected_states: u64,
    skipped: u64,
) {
    if args.save_gains && args.controller == ControllerArg::Adaptive {
        save_final_gains(control, gains_file);
    }
    let t = control.telemetry();
    tracing::info!(
        cycles = t.cycles,
        deadline_misses = t.deadline_misses,
        stale_events = t.stale_events,
        rejected_states,
        callback_skips = skipped,
        "loop stopped"
    );
    let h = control.timing().jitter_histogram();
    // One machine-readable line on stdout (the jitter bench parses it).
    println!(
        "jitter: cycles {} p50_us {} p99_us {} p999_us {} max_us {:.1} deadline_misses {} trigger {:?} rate_hz {}",
        h.total(),
        h.quantile_us(0.5).unwrap_or(0),
        h.quantile_us(0.99).unwrap_or(0),
        h.quantile_us(0.999).unwrap_or(0),
        h.max_ns() as f64 * 1e-3,
        t.deadline_misses,
        args.trigger,
        args.rate_hz
    );
    let hist: Vec<String> = h.buckets().map(|(us, n)| format!("{us}:{n}")).collect();
    println!("jitter_hist_us: {}", hist.join(" "));
}
