//! `crrt bench timing`: continuum-RRT\* variants timed per map on table2's maps, one
//! plan after another on one thread — crrt's side of the native OMPL comparison
//! (`benches/ompl_native/compare.py`).
//!
//! Map i is table2's map of seed S+i (`--save-maps` writes it for the OMPL harness).
//! Every map is planned `--repeats` times with each variant, repeat k with the same
//! planner seed for every variant. Time is the planner's own (`PlanStats::time_s`:
//! search and node optimisation, plus the refinement budget where there is one),
//! excluding map generation and indexing, as the harness excludes map loading.
//!
//! Variants (all continuum-RRT\* with table2's step, radius and budget):
//! `defaults` (crrt's defaults: the curvature test), `angle` (defaults with the
//! paper's angle test), `paper` (the paper preset, [`Preset::Paper`]) and
//! `refine-<ms>` (defaults, improving the first solution for that many ms before node
//! optimisation; one per `--refine-ms` value; not reproducible, its iterations depend
//! on the machine's speed).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::v2;
use crrt_core::planner::{PlannerParams, TurnConstraint, plan_with_checker};
use crrt_core::preset::Preset;
use crrt_core::rng::Rng64;
use serde::Serialize;

use super::BenchArgs;
use super::{
    GOAL, START, check_count, check_interrupt, check_out, fmt_opt, mean, median, paper_like_map,
    parse_list, progress, save_map, write_json,
};
use crate::Failure;

/// `crrt bench timing`.
#[derive(Debug, Args)]
pub struct TimingCmd {
    #[command(flatten)]
    /// Seed, step, radius, iterations, output (timings are always measured here; one
    /// thread).
    pub common: BenchArgs,
    /// Number of random maps; map i is table2's map of seed S+i.
    #[arg(long, default_value_t = 50)]
    pub maps: usize,
    /// Plans per map and variant (repeat k uses the same planner seed for every variant).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Refinement budgets in ms (comma-separated), one `refine-<ms>` variant each; an
    /// empty list runs none.
    #[arg(long, value_name = "MS,...", default_value = "5")]
    pub refine_ms: String,
    /// Write every map as DIR/map-SEED.pgm with its sidecar (DIR is created).
    #[arg(long, value_name = "DIR")]
    pub save_maps: Option<PathBuf>,
}

impl TimingCmd {
    /// The body radius: `--radius`, default 10 mm.
    pub fn radius(&self) -> f64 {
        self.common.radius.unwrap_or(10.0)
    }
}

/// One plan.
#[derive(Debug, Clone, Serialize)]
pub struct TimedRun {
    /// Map index i.
    pub map: usize,
    /// Seed of the map (S + i).
    pub map_seed: u64,
    /// Variant name.
    pub variant: String,
    /// Repeat k.
    pub rep: usize,
    /// Planner seed.
    pub planner_seed: u64,
    /// Whether a path was found.
    pub success: bool,
    /// Planning time (s).
    pub time_s: f64,
    /// Returned (node-optimised) path length (mm).
    pub path_length_mm: f64,
    /// Raw tree path length (mm).
    pub raw_path_length_mm: f64,
    /// Iterations.
    pub iterations: usize,
    /// Tree nodes.
    pub tree_nodes: usize,
}

/// `timing.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TimingReport {
    /// Number of maps.
    pub maps: usize,
    /// Seed of the first map.
    pub seed: u64,
    /// Start and goal (mm).
    pub start: [f64; 2],
    /// Goal (mm).
    pub goal: [f64; 2],
    /// Step (mm).
    pub step: f64,
    /// Body radius (mm).
    pub radius: f64,
    /// Plans per map and variant.
    pub repeats: usize,
    /// Each variant's planner parameters (seed 0).
    pub variants: Vec<(String, PlannerParams)>,
    /// Every run, map by map, then repeat, then variant.
    pub runs: Vec<TimedRun>,
}

fn variants(c: &TimingCmd) -> Result<Vec<(String, PlannerParams)>, Failure> {
    let scenario = |p: PlannerParams| PlannerParams {
        step: c.common.step,
        radius: c.radius(),
        max_iterations: c.common.max_iterations,
        ..p
    };
    let defaults = scenario(Preset::Defaults.planner());
    let mut v = vec![
        ("defaults".to_string(), defaults.clone()),
        (
            "angle".to_string(),
            PlannerParams {
                turn_constraint: TurnConstraint::Angle,
                ..defaults.clone()
            },
        ),
        ("paper".to_string(), scenario(Preset::Paper.planner())),
    ];
    if !c.refine_ms.trim().is_empty() {
        for ms in parse_list("--refine-ms", &c.refine_ms)? {
            if ms <= 0.0 {
                return Err(Failure::input(format!(
                    "--refine-ms values must be > 0, got {ms}"
                )));
            }
            v.push((
                format!("refine-{ms}ms"),
                PlannerParams {
                    refine_time_s: Some(ms * 1e-3),
                    ..defaults.clone()
                },
            ));
        }
    }
    for (_, p) in &v {
        p.validate()?;
    }
    Ok(v)
}

/// `crrt bench timing`.
pub fn run(c: &TimingCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_count("--maps", c.maps)?;
    check_count("--repeats", c.repeats)?;
    check_out(c.common.out.as_deref(), "json", "--out")?;
    if c.common.seed.checked_add(c.maps as u64 - 1).is_none() {
        return Err(Failure::input("--seed + --maps overflows a 64-bit seed"));
    }
    let vars = variants(c)?;
    if let Some(dir) = &c.save_maps {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::input(format!(
                "cannot create --save-maps folder {}: {e}",
                dir.display()
            ))
        })?;
    }
    crate::interrupt::install();
    let clock = Instant::now();
    let (start, goal) = (v2(START[0], START[1]), v2(GOAL[0], GOAL[1]));
    let pb = progress(c.maps, "timing maps");
    let mut runs = Vec::with_capacity(c.maps * c.repeats * vars.len());
    for i in 0..c.maps {
        check_interrupt()?;
        let map_seed = c.common.seed + i as u64;
        let g = paper_like_map(map_seed, c.radius())?;
        if let Some(dir) = &c.save_maps {
            save_map(dir, &format!("map-{map_seed}"), &g.map)?;
        }
        let checker = CollisionChecker::new(&g.map);
        for rep in 0..c.repeats {
            let seed = Rng64::fork(map_seed, 1000 + rep as u64).next_u64();
            for (name, p) in &vars {
                let p = PlannerParams { seed, ..p.clone() };
                let r = plan_with_checker(&g.map, &checker, start, goal, &p)?;
                runs.push(TimedRun {
                    map: i,
                    map_seed,
                    variant: name.clone(),
                    rep,
                    planner_seed: seed,
                    success: r.success,
                    time_s: r.stats.time_s,
                    path_length_mm: r.stats.path_length_mm,
                    raw_path_length_mm: r.stats.raw_path_length_mm,
                    iterations: r.stats.iterations,
                    tree_nodes: r.stats.tree_nodes,
                });
            }
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    let report = TimingReport {
        maps: c.maps,
        seed: c.common.seed,
        start: START,
        goal: GOAL,
        step: c.common.step,
        radius: c.radius(),
        repeats: c.repeats,
        variants: vars,
        runs,
    };
    if let Some(p) = &c.common.out {
        write_json(p, &report)?;
    }
    let _ = writeln!(
        out,
        "timing: {} maps (seeds {}..={}), {} repeat(s), step {} mm, body radius {} mm, one thread, {:.2} s",
        c.maps,
        c.common.seed,
        c.common.seed + c.maps as u64 - 1,
        c.repeats,
        c.common.step,
        c.radius(),
        clock.elapsed().as_secs_f64()
    );
    let _ = writeln!(
        out,
        "{:<16} {:>10} {:>12} {:>10} {:>8}",
        "variant", "median ms", "length mm", "iters", "success"
    );
    for (name, _) in &report.variants {
        let mine: Vec<&TimedRun> = report.runs.iter().filter(|r| &r.variant == name).collect();
        let ok = mine.iter().filter(|r| r.success);
        let n = mine.len().max(1) as f64;
        let _ = writeln!(
            out,
            "{:<16} {:>10} {:>12} {:>10} {:>7.1}%",
            name,
            fmt_opt(median(mine.iter().map(|r| r.time_s * 1e3)), 3),
            fmt_opt(mean(ok.clone().map(|r| r.path_length_mm)), 2),
            fmt_opt(mean(mine.iter().map(|r| r.iterations as f64)), 1),
            ok.count() as f64 / n * 100.0
        );
    }
    if let Some(p) = &c.common.out {
        let _ = writeln!(out, "-> {}", p.display());
    }
    Ok(())
}
