//! Planning benchmarks (issue: foundation): map load + index, plan time per algorithm on
//! the paper-like map (10 mm body radius), capsule queries and kd-tree queries.
//! Run with `cargo bench --bench planning`; figures go to BENCHMARKS.md as ratios against
//! the baselines measured in the same run.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::map::load_map;
use crrt_core::nn::PointIndex;
use crrt_core::planner::{Algorithm, PlannerParams, plan_with_checker};
use crrt_core::rng::Rng64;

fn paper_map() -> crrt_core::map::GridMap {
    load_map(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/paper.png"),
        None,
    )
    .expect("maps/paper.png")
}

fn load_and_index(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/paper.png");
    c.bench_function("map/load+index 1000x1000", |b| {
        b.iter(|| {
            let map = load_map(&path, None).unwrap();
            black_box(CollisionChecker::new(&map))
        })
    });
}

fn planners(c: &mut Criterion) {
    let map = paper_map();
    let checker = CollisionChecker::new(&map);
    let (s, g) = (v2(20.0, 20.0), v2(990.0, 990.0));
    let mut group = c.benchmark_group("plan/paper-map r=10");
    for alg in Algorithm::ALL {
        let mut seed = 0u64;
        group.bench_function(alg.name(), |b| {
            b.iter(|| {
                seed = (seed + 1) % 16;
                let p = PlannerParams {
                    algorithm: alg,
                    seed,
                    radius: 10.0,
                    ..Default::default()
                };
                black_box(plan_with_checker(&map, &checker, s, g, &p).unwrap())
            })
        });
    }
    group.finish();
}

/// Issue 13's maps: 50 generated 1000 × 1000 maps (15–40 obstacles), start (20, 20),
/// goal (990, 990), body radius 10 mm; each criterion iteration plans on the next map
/// (seed 3), so the figure is a mean over maps. Defaults (curvature test, lattice
/// fallback) against the same without the fallback and neighbour cap, and the angle test.
fn generated_maps(c: &mut Criterion) {
    use crrt_core::map::{MapGenParams, generate_map};
    use crrt_core::planner::TurnConstraint;
    let maps: Vec<_> = (0..50u64)
        .map(|m| {
            let map = generate_map(&MapGenParams {
                obstacles: Some(15 + (m * 7 % 26) as usize),
                start: Some(v2(20.0, 20.0)),
                goal: Some(v2(990.0, 990.0)),
                radius: 10.0,
                seed: 500 + m,
                ..Default::default()
            })
            .expect("generated map")
            .map;
            let checker = CollisionChecker::new(&map);
            (map, checker)
        })
        .collect();
    let base = PlannerParams {
        seed: 3,
        radius: 10.0,
        ..Default::default()
    };
    let variants = [
        ("continuum-rrt-star curvature (default)", base.clone()),
        (
            "continuum-rrt-star curvature, no fallback or cap",
            PlannerParams {
                fallback_after: 0,
                max_neighbours: 0,
                ..base.clone()
            },
        ),
        (
            "continuum-rrt-star angle",
            PlannerParams {
                turn_constraint: TurnConstraint::Angle,
                ..base.clone()
            },
        ),
    ];
    let mut group = c.benchmark_group("plan/generated maps r=10");
    for (name, p) in variants {
        let mut k = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % maps.len();
                let (map, checker) = &maps[k];
                black_box(
                    plan_with_checker(map, checker, v2(20.0, 20.0), v2(990.0, 990.0), &p).unwrap(),
                )
            })
        });
    }
    group.finish();
}

fn queries(c: &mut Criterion) {
    let map = paper_map();
    let checker = CollisionChecker::new(&map);
    let mut rng = Rng64::new(1);
    let segs: Vec<_> = (0..1024)
        .map(|_| {
            let a = v2(rng.range(20.0, 980.0), rng.range(20.0, 980.0));
            let t = rng.range(0.0, std::f64::consts::TAU);
            (a, a + v2(t.cos(), t.sin()) * 30.0)
        })
        .collect();
    let mut group = c.benchmark_group("collision/capsule 30mm x1024");
    group.bench_function("paper map r=10", |b| {
        b.iter(|| {
            segs.iter()
                .filter(|(a, q)| checker.segment_free(*a, *q, 10.0))
                .count()
        })
    });
    // A cluttered map (3 % random occupied cells, ~30 000 rectangles).
    let mut occ_rng = Rng64::new(2);
    let occ = (0..1_000_000).map(|_| occ_rng.uniform() < 0.03).collect();
    let clutter = crrt_core::map::GridMap::new(1000, 1000, 1.0, [0.0, 0.0], occ).unwrap();
    let cc = CollisionChecker::new(&clutter);
    group.bench_function("clutter map r=2", |b| {
        b.iter(|| {
            segs.iter()
                .filter(|(a, q)| cc.segment_free(*a, *q, 2.0))
                .count()
        })
    });
    group.finish();

    let mut idx = PointIndex::new();
    let pts: Vec<_> = (0..2000)
        .map(|_| v2(rng.range(0.0, 1000.0), rng.range(0.0, 1000.0)))
        .collect();
    for (i, p) in pts.iter().enumerate() {
        idx.insert(*p, i);
    }
    let qs: Vec<_> = (0..1024)
        .map(|_| v2(rng.range(0.0, 1000.0), rng.range(0.0, 1000.0)))
        .collect();
    let mut group = c.benchmark_group("nn/2000 points x1024 queries");
    group.bench_function("kd-tree nearest", |b| {
        b.iter(|| qs.iter().map(|q| idx.nearest(*q).unwrap().0).sum::<usize>())
    });
    group.bench_function("brute-force nearest", |b| {
        b.iter(|| {
            qs.iter()
                .map(|q| {
                    (0..pts.len())
                        .min_by(|&i, &j| {
                            (pts[i] - q)
                                .norm_squared()
                                .total_cmp(&(pts[j] - q).norm_squared())
                        })
                        .unwrap()
                })
                .sum::<usize>()
        })
    });
    group.bench_function("kd-tree within 90 mm", |b| {
        b.iter(|| qs.iter().map(|q| idx.within(*q, 90.0).len()).sum::<usize>())
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = load_and_index, planners, generated_maps, queries
}
criterion_main!(benches);
