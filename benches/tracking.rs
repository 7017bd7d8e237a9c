//! Tracking benchmark (issue: kinematics and follow-the-leader tracking): full
//! follow-the-leader tracking of a 1500 mm lines-and-arcs trajectory at a 10 mm feed
//! (151 steps, default robot and swarm: 40 particles, at most 100 iterations per step,
//! patience 20) on a free map, serially and with rayon in the same run; and the same
//! with a swarm that runs every iteration (no patience, as a standard PSO).
//! Run with `cargo bench --bench tracking` (`RAYON_NUM_THREADS` sets the pool size).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use crrt_core::collision::CollisionChecker;
use crrt_core::kinematics::{Pose2, Robot, planar_arc_end, planar_arc_point, wrap_angle};
use crrt_core::map::GridMap;
use crrt_core::track::{TrackParams, Trajectory, track};

/// Samples every 5 mm of lines and arcs `(length, curvature)` from `start`, in the
/// `smooth.json` form `[s, x, y, heading, curvature]`.
fn piecewise(start: Pose2, pieces: &[(f64, f64)]) -> Vec<[f64; 5]> {
    let ds = 5.0;
    let mut out = vec![[0.0, start.x, start.y, start.heading, pieces[0].1]];
    let (mut pose, mut s0) = (start, 0.0);
    for &(len, kappa) in pieces {
        let n = (len / ds - 1e-9).ceil() as usize;
        for i in 1..=n {
            let u = (i as f64 * ds).min(len);
            let p = planar_arc_point(pose, len, kappa * len, u);
            out.push([
                s0 + u,
                p.x,
                p.y,
                wrap_angle(pose.heading + kappa * u),
                kappa,
            ]);
        }
        pose = planar_arc_end(pose, len, kappa * len);
        s0 += len;
    }
    out
}

/// 1500 mm: two S-bends with radii 180–400 mm (within the 143 mm limit).
fn trajectory() -> Trajectory {
    let samples = piecewise(
        Pose2::new(100.0, 100.0, 0.3),
        &[
            (200.0, 0.0),
            (300.0, 1.0 / 250.0),
            (150.0, 0.0),
            (350.0, -1.0 / 180.0),
            (100.0, 0.0),
            (400.0, 1.0 / 400.0),
        ],
    );
    Trajectory::from_samples(&samples).expect("valid samples")
}

/// A free 2000 × 2000 mm map of 5 mm cells around the trajectory.
fn free_checker() -> CollisionChecker {
    let map = GridMap::new(400, 400, 5.0, [-200.0, -300.0], vec![false; 160_000]).unwrap();
    CollisionChecker::new(&map)
}

fn tracking(c: &mut Criterion) {
    let traj = trajectory();
    let checker = free_checker();
    let robot = Robot::default();
    let params = |parallel: bool| TrackParams {
        parallel,
        include_body: false,
        ..TrackParams::default()
    };
    let check = track(&traj, &checker, &robot, &params(true), &|_, _| true).unwrap();
    let s = &check.summary;
    assert_eq!((s.steps, s.colliding_steps), (151, 0));
    eprintln!(
        "tracking 1500 mm: {} steps, max E_path {:.2} mm ({:.2} % of ℓ), max E_tip {:.3} mm \
         ({:.3} %), mean E_path {:.2} mm, mean E_tip {:.4} mm, {} evaluations, {} cores",
        s.steps,
        s.max_e_path_mm,
        s.max_e_path_pct,
        s.max_e_tip_mm,
        s.max_e_tip_pct,
        s.mean_e_path_mm,
        s.mean_e_tip_mm,
        s.evaluations,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    // Without patience every swarm runs all 100 iterations: the errors are the same on this
    // trajectory (the locally descended heading guess is usually the swarm's best).
    let no_patience = |parallel: bool| {
        let mut p = params(parallel);
        p.pso.patience = None;
        p
    };
    let full = track(&traj, &checker, &robot, &no_patience(true), &|_, _| true).unwrap();
    eprintln!(
        "without patience: max E_path {:.2} mm, max E_tip {:.3} mm, {} evaluations",
        full.summary.max_e_path_mm, full.summary.max_e_tip_mm, full.summary.evaluations
    );
    let mut group = c.benchmark_group("track/1500mm feed10 40x100");
    for (name, p) in [
        ("serial (baseline)", params(false)),
        ("parallel", params(true)),
        ("serial, no patience", no_patience(false)),
        ("parallel, no patience", no_patience(true)),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| black_box(track(&traj, &checker, &robot, &p, &|_, _| true).unwrap()))
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(10))
}

criterion_group! {
    name = benches;
    config = config();
    targets = tracking
}
criterion_main!(benches);
