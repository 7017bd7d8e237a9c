//! Hot-path micro-benchmarks not covered by `benches/planning.rs`: sampling (uniform,
//! truncated Gaussian), node optimisation, smoothing of a typical optimised path, one
//! particle-swarm step on a cost of the tracking cost's size, a whole track, and the
//! distance transform of a map.
//! Each group has a baseline measured in the same run; ratios go to BENCHMARKS.md.
//! Run with `cargo bench --bench hotpaths`.
//!
//! ChooseParent + rewire has no micro-benchmark: it is internal to the planner's search
//! loop (`planner/search.rs`) and not reachable through the public API; the whole-plan
//! benchmarks of `benches/planning.rs` (RRT vs RRT* vs continuum-RRT*) measure it.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use crrt_core::collision::{CollisionChecker, distance_transform};
use crrt_core::geom::{Vec2, v2};
use crrt_core::kinematics::{Pose2, Robot};
use crrt_core::map::{GridMap, MapGenParams, generate_map};
use crrt_core::planner::{Algorithm, PlanResult, PlannerParams, optimize_path, plan_with_checker};
use crrt_core::pso::{PsoConfig, minimize};
use crrt_core::rng::Rng64;
use crrt_core::sampling::{BoundSampler, Sampler, truncated_normal};
use crrt_core::smooth::{SmoothParams, smooth_path};
use crrt_core::track::{TrackParams, Trajectory, track};

/// Body radius of the smoothing and tracking scenes (the built-in map's suggestion:
/// the goal is 10 mm from the border, so the spline needs a little room there).
const RADIUS: f64 = 8.0;

/// A paper-like map (1000 × 1000, start (20, 20), goal (990, 990)) and a continuum-RRT*
/// plan on it whose optimised path has 10–20 nodes and smooths collision-free: the first
/// such map seed from 0 (deterministic).
fn scene() -> (GridMap, CollisionChecker, PlannerParams, PlanResult) {
    for seed in 0..200 {
        let g = generate_map(&MapGenParams {
            start: Some(v2(20.0, 20.0)),
            goal: Some(v2(990.0, 990.0)),
            radius: RADIUS,
            seed,
            ..MapGenParams::default()
        })
        .unwrap();
        let checker = CollisionChecker::new(&g.map);
        let params = PlannerParams {
            algorithm: Algorithm::ContinuumRrtStar,
            seed,
            radius: RADIUS,
            ..PlannerParams::default()
        };
        let (s, goal) = (g.map.start.unwrap(), g.map.goal.unwrap());
        let plan = plan_with_checker(&g.map, &checker, s, goal, &params).unwrap();
        let smooth = SmoothParams {
            radius: RADIUS,
            ..SmoothParams::default()
        };
        if plan.success
            && (10..=20).contains(&plan.path.len())
            && smooth_path(&plan.path, &checker, &smooth).is_ok()
        {
            eprintln!(
                "scene: map seed {seed}, {} optimised nodes, {} raw nodes",
                plan.path.len(),
                plan.raw_path.len()
            );
            return (g.map, checker, params, plan);
        }
    }
    panic!("no scene with a 10-20 node path in 200 seeds");
}

fn sampling(c: &mut Criterion) {
    let (lo, hi, goal) = (v2(0.0, 0.0), v2(1000.0, 1000.0), v2(990.0, 990.0));
    let sigma = 0.25 * (goal - v2(20.0, 20.0)).norm();
    let mut group = c.benchmark_group("sampling x1024");
    let mut rng = Rng64::new(1);
    group.bench_function("raw uniform pair (baseline)", |b| {
        b.iter(|| {
            let mut acc = Vec2::zeros();
            for _ in 0..1024 {
                acc += v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
            }
            black_box(acc)
        })
    });
    let uniform = Sampler::Uniform { goal_bias: 0.05 };
    group.bench_function("Sampler::Uniform (5 % goal)", |b| {
        b.iter(|| {
            let mut acc = Vec2::zeros();
            for _ in 0..1024 {
                acc += uniform.sample(&mut rng, black_box(lo), hi, goal);
            }
            black_box(acc)
        })
    });
    let gauss = Sampler::GoalGaussian {
        sigma,
        uniform_mix: 0.1,
        goal_bias: 0.05,
    };
    group.bench_function("Sampler::GoalGaussian (eps = d/4, mix 0.1)", |b| {
        b.iter(|| {
            let mut acc = Vec2::zeros();
            for _ in 0..1024 {
                acc += gauss.sample(&mut rng, black_box(lo), hi, goal);
            }
            black_box(acc)
        })
    });
    let bound = BoundSampler::new(gauss, lo, hi, goal);
    group.bench_function("BoundSampler GoalGaussian (the planner's)", |b| {
        b.iter(|| {
            let mut acc = Vec2::zeros();
            for _ in 0..1024 {
                acc += black_box(&bound).sample_with_mix(&mut rng, 0.1).0;
            }
            black_box(acc)
        })
    });
    group.bench_function("truncated_normal 1D", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for _ in 0..1024 {
                acc += truncated_normal(&mut rng, black_box(990.0), sigma, 0.0, 1000.0);
            }
            black_box(acc)
        })
    });
    group.finish();
}

fn optimisation_and_smoothing(c: &mut Criterion) {
    let (_map, checker, params, plan) = scene();
    let turn = params.turn_test();
    let r = params.radius + params.optimize_margin;
    let mut group = c.benchmark_group("path");
    group.bench_function("optimize_path, no turn test (baseline)", |b| {
        b.iter(|| {
            black_box(optimize_path(
                black_box(&plan.raw_path),
                &checker,
                r,
                None,
                None,
            ))
        })
    });
    group.bench_function("optimize_path, angle test (continuum-RRT*)", |b| {
        b.iter(|| {
            black_box(optimize_path(
                black_box(&plan.raw_path),
                &checker,
                r,
                turn.as_ref(),
                None,
            ))
        })
    });
    let fixed = SmoothParams {
        radius: RADIUS,
        m: Some(17.0),
        require_collision_free: false,
        ..SmoothParams::default()
    };
    group.bench_function("smooth_path, fixed m = 17 (baseline)", |b| {
        b.iter(|| black_box(smooth_path(black_box(&plan.path), &checker, &fixed).unwrap()))
    });
    let adaptive = SmoothParams {
        radius: RADIUS,
        ..SmoothParams::default()
    };
    group.bench_function("smooth_path, adaptive m + collision proof", |b| {
        b.iter(|| black_box(smooth_path(black_box(&plan.path), &checker, &adaptive).unwrap()))
    });
    group.finish();
}

/// A cost of the tracking cost's size and shape: 4 planar sections, the discretised
/// body (≈ 250 points every 5 mm), RMS distance to fixed targets plus the tip error.
struct BodyCost {
    layout: crrt_core::kinematics::BodyLayout,
    base: Pose2,
    targets: Vec<Vec2>,
}

impl BodyCost {
    fn new() -> Self {
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        let base = Pose2::new(100.0, 100.0, 0.3);
        let targets = layout.planar(base, &[0.4, -0.2, 0.7, -0.5]).unwrap();
        BodyCost {
            layout,
            base,
            targets,
        }
    }

    fn cost(&self, betas: &[f64]) -> f64 {
        let mut sum = 0.0;
        let mut last = Vec2::zeros();
        let _ = self.layout.planar_visit(self.base, betas, |k, p| {
            sum += (p - self.targets[k]).norm_squared();
            last = p;
        });
        let tip = (last - self.targets[self.targets.len() - 1]).norm();
        (sum / self.targets.len() as f64).sqrt() + tip
    }
}

fn pso_step(c: &mut Criterion) {
    let cost = BodyCost::new();
    let bounds = vec![(-2.0944, 2.0944); 4];
    let mut group = c.benchmark_group("pso");
    group.bench_function("one body cost evaluation (baseline)", |b| {
        b.iter(|| black_box(cost.cost(black_box(&[0.1, 0.2, 0.3, 0.4]))))
    });
    for parallel in [false, true] {
        let config = PsoConfig {
            iterations: 1,
            parallel,
            ..PsoConfig::default()
        };
        let name = if parallel {
            "minimize, 40 particles x 1 iteration, rayon"
        } else {
            "minimize, 40 particles x 1 iteration, serial"
        };
        group.bench_function(name, |b| {
            b.iter(|| black_box(minimize(&config, &bounds, &[], |x| cost.cost(x)).unwrap()))
        });
    }
    group.finish();
}

fn whole_track(c: &mut Criterion) {
    let (_map, checker, _params, plan) = scene();
    let smooth = SmoothParams {
        radius: RADIUS,
        ..SmoothParams::default()
    };
    let (_, smoothed) = smooth_path(&plan.path, &checker, &smooth).unwrap();
    let traj = Trajectory::from_samples(&smoothed.samples).unwrap();
    let robot = Robot {
        body_radius: RADIUS,
        ..Robot::default()
    };
    let mut group = c.benchmark_group("track");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    let mut plain = TrackParams {
        warm_start: false,
        refine: false,
        repair: false,
        include_body: false,
        timings: false,
        ..TrackParams::default()
    };
    plain.pso.patience = None;
    group.bench_function(
        "whole track, plain swarm 40 x 100 (standard PSO as in the paper; baseline)",
        |b| b.iter(|| black_box(track(&traj, &checker, &robot, &plain, &|_, _| true).unwrap())),
    );
    let default = TrackParams {
        include_body: false,
        timings: false,
        ..TrackParams::default()
    };
    group.bench_function(
        "whole track, defaults (warm start, refinement, patience, repair)",
        |b| b.iter(|| black_box(track(&traj, &checker, &robot, &default, &|_, _| true).unwrap())),
    );
    group.finish();
}

fn distance_transforms(c: &mut Criterion) {
    let (map, ..) = scene();
    let (w, h, occ) = (map.width(), map.height(), map.occupancy());
    let mut group = c.benchmark_group("distance transform (1000 x 1000 cells)");
    group.bench_function("one pass counting the occupied cells (baseline)", |b| {
        b.iter(|| black_box(occ.iter().filter(|&&o| o).count()))
    });
    group.bench_function("distance_transform", |b| {
        b.iter(|| black_box(distance_transform(w, h, occ)))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Sized for a 2-core machine: short warm-up, 20 samples, 2 s per benchmark.
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = sampling, optimisation_and_smoothing, pso_step, whole_track, distance_transforms
}
criterion_main!(benches);
