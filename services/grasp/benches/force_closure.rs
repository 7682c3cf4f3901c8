//! Setup + solve time of the force-closure LP (Eq. 15), per problem class, fresh vs reused
//! clarabel solver. Prints median and p99 over many solves of slightly perturbed grasps
//! (synthetic: a thumb-index-middle(-ring) grasp with its contacts jittered by up to ±1 mm and
//! its normals by a few degrees, as successive tactile updates would).
//!
//! Run: `cargo bench -p handsync-grasp` (optionally `-- <iterations>`). setup/solve columns are
//! the library's own `SolveTiming` (LP setup incl. G, F, rank check; clarabel `solve()`).
//!
//! The `service` rows are the steady-state re-solve inside `handsync-grasp`: one
//! [`GraspPlanner`] (clarabel updated in place) fed a SLOWLY MOVING contact set (synthetic: each
//! contact drifts by ≤ 0.5 mm and its normal by ≤ 2° along smooth sinusoids, a step per tactile
//! frame), normals only as the tactile service sends them, frames completed in the fitted
//! plane, then Eq. 16 attractors: exactly the `GraspPlanner::plan` call the service makes per
//! contact set (protobuf decoding/encoding and the bus are not in the span).

use std::time::{Duration, Instant};

use handsync_grasp::{
    ContactFrame, ContactObservation, DesiredObjectVelocity, ForceClosureSolver, Friction,
    GraspPlanner, GraspProblem, ModelChoice, PlannerConfig, SolverOptions, SolverReuse, Stiffness,
    solve_force_closure,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BASE_POSITIONS: [[f64; 3]; 4] = [
    [0.035, 0.0, 0.0],
    [-0.02, 0.025, 0.004],
    [-0.025, -0.018, -0.003],
    [-0.005, 0.0, 0.03],
];
const BASE_NORMALS: [[f64; 3]; 4] = [
    [-1.0, 0.1, 0.0],
    [0.6, -1.0, 0.0],
    [0.7, 0.8, 0.0],
    [0.0, 0.0, -1.0],
];
/// Planar fourth finger (the spatial one sits above the plane).
const PLANAR_FOURTH: ([f64; 3], [f64; 3]) = ([0.01, -0.03, 0.0], [-0.2, 1.0, 0.0]);

type Raw = Vec<(Vector3<f64>, Vector3<f64>)>;

/// Jittered contact positions and normals (outside the timed span).
fn raw_contacts(rng: &mut ChaCha8Rng, n: usize, planar: bool) -> Raw {
    (0..n)
        .map(|i| {
            let (p0, n0) = if planar && i == 3 {
                PLANAR_FOURTH
            } else {
                (BASE_POSITIONS[i], BASE_NORMALS[i])
            };
            let mut p = Vector3::from(p0);
            let mut nn = Vector3::from(n0).normalize();
            for k in 0..3 {
                p[k] += rng.random_range(-0.001..0.001);
                nn[k] += rng.random_range(-0.05..0.05);
            }
            if planar {
                p.z = 0.0;
                nn.z = 0.0;
            }
            (p, nn)
        })
        .collect()
}

/// Contact frames + validated problem (inside the timed span, as the service would do).
fn problem(raw: &Raw, planar: bool) -> GraspProblem {
    let contacts: Vec<ContactFrame> = raw
        .iter()
        .map(|&(p, nn)| {
            if planar {
                ContactFrame::from_normal_in_plane(p, nn, Vector3::z()).unwrap()
            } else {
                ContactFrame::from_normal(p, nn).unwrap()
            }
        })
        .collect();
    let mu = Friction::new(0.8, 5.7f64.to_radians()).unwrap();
    let b = if planar {
        GraspProblem::planar(contacts, Vector3::zeros(), mu).plane_normal(Vector3::z())
    } else {
        GraspProblem::spatial(contacts, Vector3::zeros(), mu)
    };
    b.build().unwrap()
}

/// CPU time consumed by this thread (excludes time the OS scheduler gave to other processes).
fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_THREAD_CPUTIME_ID is valid on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

struct Stats {
    total: Vec<Duration>,
    cpu: Vec<Duration>,
    setup: Vec<Duration>,
    solve: Vec<Duration>,
    iterations: Vec<u32>,
    force_closure: usize,
}

fn pct<T: Copy + Ord>(v: &mut [T], q: f64) -> T {
    v.sort_unstable();
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

enum Mode {
    Stateless,
    Fresh,
    InPlace,
    Service,
}

/// Contact k of a slowly moving set at step `step` (outside the timed span).
fn drifting_contacts(step: usize, n: usize, planar: bool) -> Vec<ContactObservation> {
    let t = step as f64;
    (0..n)
        .map(|i| {
            let (p0, n0) = if planar && i == 3 {
                PLANAR_FOURTH
            } else {
                (BASE_POSITIONS[i], BASE_NORMALS[i])
            };
            let ph = i as f64 * 1.3;
            let mut p = Vector3::from(p0)
                + Vector3::new(
                    (0.011 * t + ph).sin(),
                    (0.007 * t + ph).cos(),
                    (0.005 * t + ph).sin(),
                ) * 0.0005;
            let angle = 2f64.to_radians() * (0.013 * t + ph).sin();
            let axis = if planar {
                Vector3::z_axis()
            } else {
                nalgebra::Unit::new_normalize(Vector3::new(ph.cos(), ph.sin(), 1.0))
            };
            let mut nn =
                nalgebra::Rotation3::from_axis_angle(&axis, angle) * Vector3::from(n0).normalize();
            if planar {
                p.z = 0.0;
                nn.z = 0.0;
            }
            ContactObservation {
                position: p,
                normal: nn,
                tangents: None,
            }
        })
        .collect()
}

fn run_service(n: usize, planar: bool, iters: usize) -> Stats {
    let mut config = PlannerConfig::new(
        Friction::new(0.8, 5.7f64.to_radians()).unwrap(),
        Stiffness::isotropic(200.0).unwrap(),
    );
    config.model = if planar {
        ModelChoice::Planar
    } else {
        ModelChoice::Spatial
    };
    let mut planner = GraspPlanner::new(config).unwrap();
    let warmup = 200;
    let mut s = Stats {
        total: Vec::with_capacity(iters),
        cpu: Vec::with_capacity(iters),
        setup: Vec::with_capacity(iters),
        solve: Vec::with_capacity(iters),
        iterations: Vec::with_capacity(iters),
        force_closure: 0,
    };
    let com = Vector3::zeros();
    for k in 0..warmup + iters {
        let obs = drifting_contacts(k, n, planar);
        let c0 = thread_cpu_time();
        let t0 = Instant::now();
        let out = planner
            .plan(&obs, &com, &DesiredObjectVelocity::Hold)
            .unwrap();
        let total = t0.elapsed();
        let cpu = thread_cpu_time() - c0;
        if k >= warmup {
            assert!(out.reused_solver, "steady state must reuse the solver");
            s.total.push(total);
            s.cpu.push(cpu);
            s.setup.push(out.lp_timing.setup);
            s.solve.push(out.lp_timing.solve);
            s.iterations.push(out.iterations);
            s.force_closure += out.outcome.is_force_closure() as usize;
        }
    }
    s
}

fn run(mode: &Mode, n: usize, planar: bool, iters: usize) -> Stats {
    if matches!(mode, Mode::Service) {
        return run_service(n, planar, iters);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut solver = ForceClosureSolver::new(SolverOptions {
        reuse: if matches!(mode, Mode::InPlace) {
            SolverReuse::InPlace
        } else {
            SolverReuse::Fresh
        },
        ..Default::default()
    })
    .unwrap();
    let warmup = 200;
    let mut s = Stats {
        total: Vec::with_capacity(iters),
        cpu: Vec::with_capacity(iters),
        setup: Vec::with_capacity(iters),
        solve: Vec::with_capacity(iters),
        iterations: Vec::with_capacity(iters),
        force_closure: 0,
    };
    for k in 0..warmup + iters {
        let raw = raw_contacts(&mut rng, n, planar);
        let c0 = thread_cpu_time();
        let t0 = Instant::now();
        let p = problem(&raw, planar);
        let (fc, timing, it) = match mode {
            Mode::Stateless => {
                let sol = solve_force_closure(&p).unwrap();
                (sol.outcome.is_force_closure(), sol.timing, sol.iterations)
            }
            _ => {
                let sol = solver.solve(&p).unwrap();
                (sol.outcome.is_force_closure(), sol.timing, sol.iterations)
            }
        };
        let total = t0.elapsed();
        let cpu = thread_cpu_time() - c0;
        if k >= warmup {
            s.total.push(total);
            s.cpu.push(cpu);
            s.setup.push(timing.setup);
            s.solve.push(timing.solve);
            s.iterations.push(it);
            s.force_closure += fc as usize;
        }
    }
    s
}

fn main() {
    let iters: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(3000);
    println!("force-closure LP (Eq. 15), {iters} solves each after 200 warm-up; times in µs");
    println!("span timed: contact frames + GraspProblem::build + LP setup + clarabel solve");
    println!(
        "service = GraspPlanner::plan on a slowly moving contact set (in place; + plane fit, Eq. 16)"
    );
    println!(
        "wall = Instant; cpu = this thread's CPU time over the same span (excludes preemption)"
    );
    println!(
        "{:<22} {:<10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10} {:>6} {:>5}",
        "problem",
        "solver",
        "wall p50",
        "wall p99",
        "cpu p50",
        "cpu p99",
        "setup p50",
        "solve p50",
        "iters",
        "FC%"
    );
    for (n, planar) in [(3, true), (4, true), (3, false), (4, false)] {
        let name = format!(
            "{} n_f={n} ({}x{})",
            if planar { "planar" } else { "spatial" },
            if planar { 3 } else { 6 },
            3 * n + 1
        );
        for (mode, label) in [
            (Mode::Stateless, "stateless"),
            (Mode::Fresh, "fresh"),
            (Mode::InPlace, "in-place"),
            (Mode::Service, "service"),
        ] {
            let mut s = run(&mode, n, planar, iters);
            println!(
                "{:<22} {:<10} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>6} {:>5.0}",
                name,
                label,
                us(pct(&mut s.total, 0.5)),
                us(pct(&mut s.total, 0.99)),
                us(pct(&mut s.cpu, 0.5)),
                us(pct(&mut s.cpu, 0.99)),
                us(pct(&mut s.setup, 0.5)),
                us(pct(&mut s.solve, 0.5)),
                pct(&mut s.iterations, 0.5),
                100.0 * s.force_closure as f64 / iters as f64
            );
        }
    }
}
