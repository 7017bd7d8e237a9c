//! `crrt bench table2`: the paper's Table II on N seeded random paper-like maps.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::planner::{Algorithm, PlanStats, PlannerParams, plan_with_checker};
use crrt_core::preset::Preset;
use crrt_core::rng::Rng64;
use rayon::prelude::*;
use serde::Serialize;

use super::BenchArgs;
use super::{
    GOAL, START, check_count, check_interrupt, check_out, fmt_opt, mean, median, ompl_log,
    paper_like_map, pct_change, progress, save_map, strip_times,
};
use crate::Failure;

/// `crrt bench table2`.
#[derive(Debug, Args)]
pub struct Table2Cmd {
    #[command(flatten)]
    /// Seed, step, radius, iterations, output, timings, threads.
    pub common: BenchArgs,
    /// Number of random maps; map i is generated from seed S+i.
    #[arg(long, default_value_t = 50)]
    pub maps: usize,
    /// Also write the runs in OMPL's benchmark log format (ompl_benchmark_statistics.py,
    /// Planner Arena).
    #[arg(long, value_name = "F.log")]
    pub ompl_log: Option<PathBuf>,
    /// Write every map as DIR/map-SEED.pgm with a sidecar DIR/map-SEED.json (for
    /// benches/ompl_compare.py); DIR is created.
    #[arg(long, value_name = "DIR")]
    pub save_maps: Option<PathBuf>,
}

impl Table2Cmd {
    /// The body radius: `--radius`, default 10.0 mm.
    pub fn radius(&self) -> f64 {
        self.common.radius.unwrap_or(10.0)
    }
}

/// The paper's Table II (continuum-RRT*, RRT*, RRT).
pub const PAPER: [PaperRow; 3] = [
    PaperRow {
        algorithm: "continuum-rrt-star",
        path_length_mm: 1506.56,
        iterations: 533.0,
        tree_nodes: 102.0,
        time_s: 296.16,
    },
    PaperRow {
        algorithm: "rrt-star",
        path_length_mm: 1540.62,
        iterations: 1653.0,
        tree_nodes: 604.0,
        time_s: 108.21,
    },
    PaperRow {
        algorithm: "rrt",
        path_length_mm: 1697.88,
        iterations: 1762.0,
        tree_nodes: 1401.0,
        time_s: 49.64,
    },
];

/// One row of the paper's Table II.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PaperRow {
    /// Planner.
    pub algorithm: &'static str,
    /// Average path length (mm).
    pub path_length_mm: f64,
    /// Average iterations.
    pub iterations: f64,
    /// Average tree nodes (read off the paper's figure, approximate).
    pub tree_nodes: f64,
    /// Average runtime (s).
    pub time_s: f64,
}

/// One planning run.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Map index i (0-based).
    pub map: usize,
    /// Seed of the map (S + i).
    pub map_seed: u64,
    /// Planner.
    pub algorithm: &'static str,
    /// Seed of the planner's random stream.
    pub planner_seed: u64,
    /// Whether a path was found.
    pub success: bool,
    /// Run statistics (time fields 0 with `--no-timings`).
    pub stats: PlanStats,
}

/// One row of the reproduced table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Planner.
    pub algorithm: &'static str,
    /// Mean returned path length over successful runs (mm).
    pub mean_path_length_mm: Option<f64>,
    /// Mean raw tree path length over successful runs (mm).
    pub mean_raw_path_length_mm: Option<f64>,
    /// Mean iterations over all runs.
    pub mean_iterations: Option<f64>,
    /// Mean tree nodes over all runs.
    pub mean_tree_nodes: Option<f64>,
    /// Mean planning time over all runs (s).
    pub mean_time_s: Option<f64>,
    /// Median planning time over all runs (s).
    pub median_time_s: Option<f64>,
    /// Share of runs that found a path, in [0, 1].
    pub success_rate: f64,
    /// Mean largest turn of the optimised path over successful runs (rad).
    pub mean_max_turn_rad: Option<f64>,
}

/// Relative cuts of continuum-RRT* against one baseline (percent; negative = fewer).
#[derive(Debug, Clone, Serialize)]
pub struct Cut {
    /// Which continuum-RRT* row (defaults or the paper preset).
    pub of: &'static str,
    /// The baseline.
    pub against: &'static str,
    /// Path length change (%): the returned paths (node-optimised against raw).
    pub length_pct: Option<f64>,
    /// Path length change of the raw tree paths (%).
    pub raw_length_pct: Option<f64>,
    /// Iterations change (%).
    pub iterations_pct: Option<f64>,
    /// The paper's path length change (%).
    pub paper_length_pct: f64,
    /// The paper's iterations change (%).
    pub paper_iterations_pct: f64,
}

/// The set-up of the experiment.
#[derive(Debug, Clone, Serialize)]
pub struct Setup {
    /// Number of maps.
    pub maps: usize,
    /// Seed of the first map.
    pub seed: u64,
    /// Map size (cells of 1 mm).
    pub map_size: [usize; 2],
    /// Start (mm).
    pub start: [f64; 2],
    /// Goal (mm).
    pub goal: [f64; 2],
    /// Steering step (mm).
    pub step: f64,
    /// Body radius (mm).
    pub radius: f64,
    /// Iteration budget per plan.
    pub max_iterations: usize,
    /// rayon threads used; absent with `--no-timings` (like the times it explains,
    /// it changes nothing else).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
}

/// `table2.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Table2Report {
    /// What was run.
    pub setup: Setup,
    /// One row per planner: continuum-RRT* (defaults), continuum-RRT* (paper preset),
    /// RRT*, RRT.
    pub rows: Vec<Row>,
    /// Both continuum-RRT* rows against RRT* and RRT, beside the paper's cuts.
    pub cuts: Vec<Cut>,
    /// The paper's Table II for reference.
    pub paper: Vec<PaperRow>,
    /// Wall-clock time of the whole experiment, map generation included (s).
    pub total_time_s: f64,
    /// Worker threads of this run (not serialised: only the times depend on it).
    #[serde(skip)]
    pub threads: usize,
    /// How the means are taken.
    pub notes: Vec<&'static str>,
    /// Every run, in map order, then planner order (RRT, RRT*, continuum-RRT*,
    /// continuum-RRT* with the paper preset).
    pub runs: Vec<Run>,
}

/// One planner configuration of the table.
#[derive(Debug, Clone)]
pub(crate) struct Variant {
    /// Row and run name (`algorithm` in the JSON).
    pub name: &'static str,
    /// Planner name in the OMPL benchmark log.
    pub log_name: &'static str,
    /// Parameters (seed 0).
    pub params: PlannerParams,
}

/// The planners in run order (RRT, RRT*, continuum-RRT* with crrt's defaults,
/// continuum-RRT* with the paper preset); run k of a map uses planner seed stream k.
/// All share the step, radius and budget; the baselines and the defaults row use
/// crrt's defaults (the curvature test, the mixed sampler, a 2 mm optimisation margin),
/// the paper row [`Preset::Paper`] (angle test, pure Gaussian, forward scan, no margin).
pub(crate) fn variants(c: &Table2Cmd) -> [Variant; 4] {
    let scenario = |p: PlannerParams| PlannerParams {
        step: c.common.step,
        radius: c.radius(),
        max_iterations: c.common.max_iterations,
        ..p
    };
    let with = |algorithm| {
        scenario(PlannerParams {
            algorithm,
            ..Preset::Defaults.planner()
        })
    };
    [
        Variant {
            name: Algorithm::Rrt.name(),
            log_name: "crrt_RRT",
            params: with(Algorithm::Rrt),
        },
        Variant {
            name: Algorithm::RrtStar.name(),
            log_name: "crrt_RRTstar",
            params: with(Algorithm::RrtStar),
        },
        Variant {
            name: Algorithm::ContinuumRrtStar.name(),
            log_name: "crrt_continuum_RRTstar",
            params: with(Algorithm::ContinuumRrtStar),
        },
        Variant {
            name: PAPER_ROW,
            log_name: "crrt_continuum_RRTstar_paper_preset",
            params: scenario(Preset::Paper.planner()),
        },
    ]
}

/// Row name of continuum-RRT* with the paper preset.
pub const PAPER_ROW: &str = "continuum-rrt-star-paper";

/// Table order: continuum-RRT* first (defaults, then the paper preset), as in the paper.
const ORDER: [usize; 4] = [2, 3, 1, 0];

/// Seed of planner `k` on the map of seed `map_seed` (independent streams per planner).
fn planner_seed(map_seed: u64, k: usize) -> u64 {
    Rng64::fork(map_seed, k as u64 + 1).next_u64()
}

fn validate(c: &Table2Cmd) -> Result<(), Failure> {
    check_count("--maps", c.maps)?;
    for v in variants(c) {
        v.params.validate()?;
    }
    check_out(c.common.out.as_deref(), "json", "--out")?;
    check_out(c.ompl_log.as_deref(), "log", "--ompl-log")?;
    if c.common.seed.checked_add(c.maps as u64 - 1).is_none() {
        return Err(Failure::input("--seed + --maps overflows a 64-bit seed"));
    }
    if let (Some(dir), Some(out)) = (&c.save_maps, &c.common.out) {
        super::check_not_a_saved_map(dir, out, c.common.seed, c.maps)?;
    }
    Ok(())
}

/// Runs the experiment; the report and the OMPL log text.
fn experiment(c: &Table2Cmd) -> Result<(Table2Report, String), Failure> {
    validate(c)?;
    if let Some(dir) = &c.save_maps {
        super::create_save_dir(dir)?;
    }
    crate::interrupt::install();
    let timings = !c.common.no_timings;
    let clock = Instant::now();
    let started = ompl_log::now_iso8601();
    let pb = progress(c.maps, "table2 maps");
    let (start, goal) = (v2(START[0], START[1]), v2(GOAL[0], GOAL[1]));
    let per_map: Vec<Result<Vec<Run>, Failure>> = (0..c.maps)
        .into_par_iter()
        .map(|i| {
            check_interrupt()?;
            let map_seed = c.common.seed + i as u64;
            let g = paper_like_map(map_seed, c.radius())?;
            if let Some(dir) = &c.save_maps {
                save_map(dir, &format!("map-{map_seed}"), &g.map)?;
            }
            let checker = CollisionChecker::new(&g.map);
            let mut runs = Vec::with_capacity(4);
            for (k, v) in variants(c).into_iter().enumerate() {
                check_interrupt()?;
                let seed = planner_seed(map_seed, k);
                let p = PlannerParams { seed, ..v.params };
                let r = plan_with_checker(&g.map, &checker, start, goal, &p)?;
                runs.push(Run {
                    map: i,
                    map_seed,
                    algorithm: v.name,
                    planner_seed: seed,
                    success: r.success,
                    stats: strip_times(r.stats, timings),
                });
            }
            pb.inc(1);
            Ok(runs)
        })
        .collect();
    pb.finish_and_clear();
    check_interrupt().map_err(|mut f| {
        if let Some(dir) = &c.save_maps {
            f.message = format!(
                "{}; the maps saved so far stay in {}",
                f.message,
                dir.display()
            );
        }
        f
    })?;
    let mut runs = Vec::with_capacity(4 * c.maps);
    for r in per_map {
        runs.extend(r?);
    }
    let total_time_s = if timings {
        clock.elapsed().as_secs_f64()
    } else {
        0.0
    };
    let vars = variants(c);
    let rows: Vec<Row> = ORDER.iter().map(|&k| row(vars[k].name, &runs)).collect();
    let find = |name: &str| rows.iter().find(|r| r.algorithm == name);
    let cut = |of: &'static str, against: &'static str, pl: f64, pi: f64| {
        let ours = find(of);
        let base = find(against);
        Cut {
            of,
            against,
            length_pct: pct_change(
                ours.and_then(|r| r.mean_path_length_mm),
                base.and_then(|r| r.mean_path_length_mm),
            ),
            raw_length_pct: pct_change(
                ours.and_then(|r| r.mean_raw_path_length_mm),
                base.and_then(|r| r.mean_raw_path_length_mm),
            ),
            iterations_pct: pct_change(
                ours.and_then(|r| r.mean_iterations),
                base.and_then(|r| r.mean_iterations),
            ),
            paper_length_pct: pl,
            paper_iterations_pct: pi,
        }
    };
    let ours = Algorithm::ContinuumRrtStar.name();
    let cuts = vec![
        cut(ours, "rrt-star", -2.21, -67.76),
        cut(ours, "rrt", -11.27, -69.75),
        cut(PAPER_ROW, "rrt-star", -2.21, -67.76),
        cut(PAPER_ROW, "rrt", -11.27, -69.75),
    ];
    let report = Table2Report {
        setup: Setup {
            maps: c.maps,
            seed: c.common.seed,
            map_size: [super::SIDE, super::SIDE],
            start: START,
            goal: GOAL,
            step: c.common.step,
            radius: c.radius(),
            max_iterations: c.common.max_iterations,
            threads: timings.then(rayon::current_num_threads),
        },
        rows,
        cuts,
        paper: PAPER.to_vec(),
        total_time_s,
        threads: rayon::current_num_threads(),
        notes: vec![
            "mean_path_length_mm and mean_max_turn_rad are over successful runs; iterations, tree nodes and times over all runs",
            "time_s is planning time (search + node optimisation), excluding map generation and indexing",
            "path length is the returned path: node-optimised for continuum-RRT*, the raw tree path for RRT and RRT* (as in the paper)",
            "each planner has its own random stream per map (planner_seed), so RRT and RRT* grow different trees",
            "continuum-rrt-star is crrt's defaults: curvature turn test, Gaussian (eps = d/4) with a uniform share of 0.1 raised adaptively and 5 % goal samples, node optimisation jumping to the farthest valid node with a 2 mm margin",
            "continuum-rrt-star-paper is the paper preset: angle turn test, the truncated Gaussian alone (eps = d/4, no uniform share, no goal samples), the paper's forward-scan node optimisation with no margin",
            "length_pct compares the returned paths (optimised continuum-RRT* against raw baselines, as the paper does); raw_length_pct compares raw tree paths",
        ],
        runs,
    };
    let log = ompl_log::table2_log(c, &report, &started);
    Ok((report, log))
}

/// Aggregates the runs named `name`.
fn row(name: &'static str, runs: &[Run]) -> Row {
    let mine: Vec<&Run> = runs.iter().filter(|r| r.algorithm == name).collect();
    let ok = || mine.iter().filter(|r| r.success);
    let n = mine.len().max(1) as f64;
    Row {
        algorithm: name,
        mean_path_length_mm: mean(ok().map(|r| r.stats.path_length_mm)),
        mean_raw_path_length_mm: mean(ok().map(|r| r.stats.raw_path_length_mm)),
        mean_iterations: mean(mine.iter().map(|r| r.stats.iterations as f64)),
        mean_tree_nodes: mean(mine.iter().map(|r| r.stats.tree_nodes as f64)),
        mean_time_s: mean(mine.iter().map(|r| r.stats.time_s)),
        median_time_s: median(mine.iter().map(|r| r.stats.time_s)),
        success_rate: ok().count() as f64 / n,
        mean_max_turn_rad: mean(ok().map(|r| r.stats.max_turn_rad)),
    }
}

/// `crrt bench table2`.
pub fn run(c: &Table2Cmd, out: &mut dyn Write) -> Result<(), Failure> {
    let (report, log) = super::in_pool(c.common.threads, || experiment(c))?;
    if let Some(p) = &c.ompl_log {
        crate::output::write_atomic(p, log.as_bytes())?;
    }
    super::publish(&report, c.common.out.as_deref(), out, print_table)?;
    if let Some(p) = &c.ompl_log {
        let _ = writeln!(out, "-> {} (OMPL benchmark log)", p.display());
    }
    Ok(())
}

fn print_table(r: &Table2Report, out: &mut dyn Write) {
    let s = &r.setup;
    let _ = writeln!(
        out,
        "Table II: {} random {}x{} maps (seeds {}..={}), start ({}, {}), goal ({}, {}), step {} mm, body radius {} mm, {} thread(s), {:.2} s",
        s.maps,
        s.map_size[0],
        s.map_size[1],
        s.seed,
        s.seed + s.maps as u64 - 1,
        s.start[0],
        s.start[1],
        s.goal[0],
        s.goal[1],
        s.step,
        s.radius,
        r.threads,
        r.total_time_s
    );
    let _ = writeln!(
        out,
        "{:<20} {:>12} {:>10} {:>10} {:>10} {:>10} {:>8} {:>9}",
        "algorithm", "length mm", "iters", "nodes", "mean ms", "median ms", "success", "max turn"
    );
    for row in &r.rows {
        let _ = writeln!(
            out,
            "{:<20} {:>12} {:>10} {:>10} {:>10} {:>10} {:>7.1}% {:>9}",
            row.algorithm,
            fmt_opt(row.mean_path_length_mm, 2),
            fmt_opt(row.mean_iterations, 1),
            fmt_opt(row.mean_tree_nodes, 1),
            fmt_opt(row.mean_time_s.map(|t| t * 1e3), 3),
            fmt_opt(row.median_time_s.map(|t| t * 1e3), 3),
            row.success_rate * 100.0,
            fmt_opt(row.mean_max_turn_rad, 3)
        );
    }
    let _ = writeln!(out, "paper (Table II):");
    for p in &r.paper {
        let _ = writeln!(
            out,
            "{:<20} {:>12.2} {:>10.0} {:>9.0}~ {:>10.0} {:>10} {:>8} {:>9}",
            p.algorithm,
            p.path_length_mm,
            p.iterations,
            p.tree_nodes,
            p.time_s * 1e3,
            "-",
            "-",
            "-"
        );
    }
    for c in &r.cuts {
        let _ = writeln!(
            out,
            "{:<24} vs {:<9} length {:>8} % (raw {:>8} %; paper {:+.2} %), iterations {:>8} % (paper {:+.2} %)",
            c.of,
            c.against,
            signed(c.length_pct),
            signed(c.raw_length_pct),
            c.paper_length_pct,
            signed(c.iterations_pct),
            c.paper_iterations_pct
        );
    }
}

/// `+1.23` / `-4.56`, or `-` when absent.
fn signed(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:+.2}"))
}
