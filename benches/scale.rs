//! Scale benchmarks (issue: reliability): map load + index and plan time as the map
//! grows from 1000 to 10 000 cells per side (300 obstacles each), and as the obstacle
//! count grows on a 2000 x 2000 map (30, 300, 1000 obstacles; 3000 leave no gap the
//! 15 mm body fits through).
//!
//! Run with `cargo bench --bench scale` (a few minutes on 2 cores). The maps are drawn
//! once by `crrt_core::map::generate_map` (seed 1, solvable for the default 15 mm body
//! radius) into `target/scale-maps/` with their sidecars and reused by later runs;
//! delete that folder to redraw them. Figures go to BENCHMARKS.md.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use crrt_core::collision::CollisionChecker;
use crrt_core::map::{GridMap, MapGenParams, MapSidecar, generate_map, load_map};
use crrt_core::planner::{PlannerParams, plan_with_checker};

/// Sides (cells, 1 mm each) of the growing-map series, all with [`OBSTACLES`] obstacles.
const SIDES: [usize; 4] = [1000, 2000, 5000, 10_000];
/// Obstacles in the growing-map series (a few hundred, as in the target).
const OBSTACLES: usize = 300;
/// Side of the obstacle-count series, and its counts.
const COUNT_SIDE: usize = 2000;
const COUNTS: [usize; 3] = [30, 300, 1000];
/// Seeds cycled through by the planning benchmark (a mean over seeds).
const SEEDS: u64 = 8;

fn map_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("scale-maps")
}

/// The map file for `side` x `side` cells and `obstacles` obstacles, drawn on first use.
fn map_file(side: usize, obstacles: usize) -> PathBuf {
    let dir = map_dir();
    let png = dir.join(format!("scale-{side}-{obstacles}.png"));
    if png.is_file() && png.with_extension("json").is_file() {
        return png;
    }
    std::fs::create_dir_all(&dir).expect("create target/scale-maps");
    let g = generate_map(&MapGenParams {
        width: side,
        height: side,
        obstacles: Some(obstacles),
        seed: 1,
        ..MapGenParams::default()
    })
    .expect("solvable scale map");
    let m = &g.map;
    let img = image::GrayImage::from_fn(side as u32, side as u32, |x, y| {
        image::Luma([if m.is_occupied(x as usize, y as usize) {
            0
        } else {
            255
        }])
    });
    // Write under a temporary name first so an interrupted run leaves no half map.
    let tmp = dir.join(format!(".scale-{side}-{obstacles}.tmp.png"));
    img.save(&tmp).expect("write scale map");
    let side_json = MapSidecar {
        start: m.start.map(|p| [p.x, p.y]),
        goal: m.goal.map(|p| [p.x, p.y]),
        resolution: None,
        radius: m.radius,
    };
    std::fs::write(
        png.with_extension("json"),
        serde_json::to_string_pretty(&side_json).unwrap(),
    )
    .expect("write sidecar");
    std::fs::rename(&tmp, &png).expect("rename scale map");
    png
}

fn load_and_index(path: &Path) -> (GridMap, CollisionChecker) {
    let map = load_map(path, None).expect("load scale map");
    let checker = CollisionChecker::new(&map);
    (map, checker)
}

/// Planner parameters for a map of `side` cells: the step grows with the map (30 mm per
/// 1000 cells) so that a path takes about as many steps on every size.
fn params(side: usize, seed: u64) -> PlannerParams {
    PlannerParams {
        seed,
        step: 30.0 * side as f64 / 1000.0,
        ..PlannerParams::default()
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .without_plots()
}

/// Load + index, then plan, for each map of `series` ((label, side, file)).
fn bench_series(c: &mut Criterion, name: &str, series: &[(String, usize, PathBuf)]) {
    let mut group = c.benchmark_group(format!("scale/{name}/load+index"));
    group.sampling_mode(SamplingMode::Flat);
    for (label, _, path) in series {
        group.bench_with_input(BenchmarkId::from_parameter(label), path, |b, p| {
            b.iter(|| black_box(load_and_index(p)))
        });
    }
    group.finish();
    let mut group = c.benchmark_group(format!("scale/{name}/plan"));
    for (label, side, path) in series {
        let (map, checker) = load_and_index(path);
        let (start, goal) = (map.start.expect("start"), map.goal.expect("goal"));
        for seed in 0..SEEDS {
            let r = plan_with_checker(&map, &checker, start, goal, &params(*side, seed)).unwrap();
            assert!(r.success, "{label} seed {seed}: {:?}", r.reason);
        }
        let mut seed = 0;
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                seed = (seed + 1) % SEEDS;
                black_box(plan_with_checker(
                    &map,
                    &checker,
                    start,
                    goal,
                    &params(*side, seed),
                ))
            })
        });
    }
    group.finish();
}

fn by_side(c: &mut Criterion) {
    let series: Vec<_> = SIDES
        .iter()
        .map(|&s| (format!("{s}x{s}"), s, map_file(s, OBSTACLES)))
        .collect();
    bench_series(c, &format!("{OBSTACLES} obstacles"), &series);
}

fn by_count(c: &mut Criterion) {
    let series: Vec<_> = COUNTS
        .iter()
        .map(|&n| {
            (
                format!("{n} obstacles"),
                COUNT_SIDE,
                map_file(COUNT_SIDE, n),
            )
        })
        .collect();
    bench_series(c, &format!("{COUNT_SIDE}x{COUNT_SIDE}"), &series);
}

criterion_group! {
    name = benches;
    config = config();
    targets = by_side, by_count
}
criterion_main!(benches);
