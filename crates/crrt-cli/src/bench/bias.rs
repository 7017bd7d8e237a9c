//! `crrt bench bias`: the bias coefficient ε × turn limit trade-off (the paper's Fig. 8).
//!
//! continuum-RRT\* samples a Gaussian of standard deviation ε around the goal. A small ε
//! is greedy: few iterations in open clutter, but the tree piles up in front of a wall
//! and mazes or bug traps take long or fail; a share of uniform samples
//! (`uniform_mix`, raised adaptively while the Gaussian stops growing the tree) keeps
//! them solvable. The sweep runs every sampler variant with every turn limit on seeded
//! random paper-like maps and on the shipped maze and bug trap.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::Vec2;
use crrt_core::map::{GridMap, apply_sidecar, load_map_bytes, load_map_file};
use crrt_core::planner::{Algorithm, PlannerParams, TurnConstraint, plan_with_checker};
use crrt_core::rng::Rng64;
use rayon::prelude::*;
use serde::Serialize;

use super::BenchArgs;
use super::{
    check_count, check_interrupt, check_out, fmt_opt, mean, median, paper_like_map, parse_list,
    progress,
};
use crate::Failure;

const MAZE_PNG: &[u8] = include_bytes!("../../../../maps/maze.png");
const MAZE_JSON: &str = include_str!("../../../../maps/maze.json");
const BUGTRAP_PNG: &[u8] = include_bytes!("../../../../maps/bugtrap.png");
const BUGTRAP_JSON: &str = include_str!("../../../../maps/bugtrap.json");

/// `crrt bench bias`.
#[derive(Debug, Args)]
pub struct BiasCmd {
    #[command(flatten)]
    /// Seed, step, radius, iterations, output, timings, threads.
    pub common: BenchArgs,
    /// Number of random paper-like maps (map i from seed S+i, one planner run each).
    #[arg(long, default_value_t = 10)]
    pub maps: usize,
    /// Planner runs (seeds) per fixed map: the shipped maze and bug trap and any --map.
    #[arg(long, default_value_t = 10)]
    pub repeats: usize,
    /// Bias coefficients epsilon as fractions of the start-goal distance (comma-separated).
    /// Each runs with the default uniform share and with none ("pure": the Gaussian
    /// with the default 5 % goal samples, unlike the paper preset, which has none);
    /// uniform sampling (5 % goal samples) is always added.
    #[arg(long, default_value = "0.1,0.25,0.5,0.75,1.0")]
    pub sigmas: String,
    /// Turn limits max_turn in degrees (comma-separated), each in (0, 180].
    #[arg(long, default_value = "30,60,90,120")]
    pub turns_deg: String,
    /// Leave out the shipped maze and bug trap.
    #[arg(long)]
    pub no_shipped: bool,
    /// Extra fixed maps (with sidecar start and goal), loaded like `crrt plan --map`.
    #[arg(long, value_name = "FILE")]
    pub map: Vec<PathBuf>,
}

impl BiasCmd {
    /// The body radius: `--radius`, default 10.0 mm.
    pub fn radius(&self) -> f64 {
        self.common.radius.unwrap_or(10.0)
    }
}

/// How continuum-RRT* samples.
#[derive(Debug, Clone, Serialize)]
pub struct Variant {
    /// Short name: `uniform`, `eps=0.25` (default mix) or `eps=0.25 pure` (no uniform
    /// share; the 5 % goal samples stay).
    pub name: String,
    /// ε as a fraction of the start-goal distance (`None` for uniform sampling).
    pub sigma_fraction: Option<f64>,
    /// Uniform share (floor of the adaptive mix).
    pub uniform_mix: f64,
    /// Whether the uniform share rises while the Gaussian stalls.
    pub adaptive_mix: bool,
}

/// A set of problems (random maps, or one fixed map with several planner seeds).
#[derive(Debug, Clone, Serialize)]
pub struct Group {
    /// `random`, `maze`, `bugtrap` or the map file.
    pub name: String,
    /// Runs per cell.
    pub runs_per_cell: usize,
    /// Body radius (mm).
    pub radius: f64,
    /// Start-goal distance (mm) of the first problem.
    pub distance_mm: f64,
}

/// One cell of the sweep: a group × variant × turn limit.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Group name.
    pub group: String,
    /// Variant name.
    pub sampler: String,
    /// ε fraction (`None`: uniform).
    pub sigma_fraction: Option<f64>,
    /// Uniform share.
    pub uniform_mix: f64,
    /// Adaptive uniform share.
    pub adaptive_mix: bool,
    /// Turn limit (rad).
    pub max_turn_rad: f64,
    /// Runs.
    pub runs: usize,
    /// Share of runs that found a path.
    pub success_rate: f64,
    /// Mean iterations over all runs (failures count their full budget).
    pub mean_iterations: Option<f64>,
    /// Median iterations over all runs.
    pub median_iterations: Option<f64>,
    /// Mean optimised path length over successful runs (mm).
    pub mean_path_length_mm: Option<f64>,
    /// Mean tree nodes over all runs.
    pub mean_tree_nodes: Option<f64>,
    /// Mean planning time over all runs (s).
    pub mean_time_s: Option<f64>,
}

/// `bias.json`.
#[derive(Debug, Clone, Serialize)]
pub struct BiasReport {
    /// The problem sets.
    pub groups: Vec<Group>,
    /// The sampler variants.
    pub variants: Vec<Variant>,
    /// The turn limits (rad).
    pub turns_rad: Vec<f64>,
    /// Steering step (mm).
    pub step: f64,
    /// Iteration budget.
    pub max_iterations: usize,
    /// The planner's default: ε = 0.25·distance, uniform_mix 0.1 adaptive, goal_bias 0.05.
    pub default_variant: String,
    /// Every cell, group by group, variant by variant, turn by turn.
    pub cells: Vec<Cell>,
    /// Wall-clock time of the sweep (s).
    pub total_time_s: f64,
}

/// One problem: a map with start, goal, radius and a planner seed.
struct Problem {
    group: usize,
    map: usize,
    start: Vec2,
    goal: Vec2,
    radius: f64,
    seed: u64,
}

fn variants(sigmas: &[f64]) -> Vec<Variant> {
    let d = PlannerParams::default();
    let mut v = vec![Variant {
        name: "uniform".into(),
        sigma_fraction: None,
        uniform_mix: 1.0,
        adaptive_mix: false,
    }];
    for &f in sigmas {
        v.push(Variant {
            name: format!("eps={f}"),
            sigma_fraction: Some(f),
            uniform_mix: d.uniform_mix,
            adaptive_mix: d.adaptive_mix,
        });
    }
    for &f in sigmas {
        v.push(Variant {
            name: format!("eps={f} pure"),
            sigma_fraction: Some(f),
            uniform_mix: 0.0,
            adaptive_mix: false,
        });
    }
    v
}

fn fixed_map(png: &[u8], json: &str) -> Result<GridMap, Failure> {
    let mut map = load_map_bytes(png, 1.0)?;
    apply_sidecar(&mut map, json)?;
    Ok(map)
}

/// `crrt bench bias`.
pub fn run(c: &BiasCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let report = super::in_pool(c.common.threads, || sweep(c))?;
    super::publish(&report, c.common.out.as_deref(), out, print_report)
}

/// Runs the sweep.
fn sweep(c: &BiasCmd) -> Result<BiasReport, Failure> {
    check_count("--maps", c.maps)?;
    check_count("--repeats", c.repeats)?;
    check_out(c.common.out.as_deref(), "json", "--out")?;
    let sigmas = parse_list("--sigmas", &c.sigmas)?;
    if let Some(bad) = sigmas.iter().find(|&&f| f <= 0.0) {
        return Err(Failure::input(format!("--sigmas: {bad} is not > 0")));
    }
    let turns: Vec<f64> = parse_list("--turns-deg", &c.turns_deg)?
        .into_iter()
        .map(f64::to_radians)
        .collect();
    let base = PlannerParams {
        algorithm: Algorithm::ContinuumRrtStar,
        turn_constraint: TurnConstraint::Angle,
        step: c.common.step,
        radius: c.radius(),
        max_iterations: c.common.max_iterations,
        ..PlannerParams::default()
    };
    for &t in &turns {
        PlannerParams {
            max_turn: t,
            ..base.clone()
        }
        .validate()
        .map_err(|e| Failure::input(format!("--turns-deg: {e}")))?;
    }
    base.validate()?;
    crate::interrupt::install();
    let clock = Instant::now();
    let timings = !c.common.no_timings;

    // Fixed maps first (cheap to load, errors surface before the long part).
    let mut fixed: Vec<(String, GridMap)> = Vec::new();
    if !c.no_shipped {
        fixed.push(("maze".into(), fixed_map(MAZE_PNG, MAZE_JSON)?));
        fixed.push(("bugtrap".into(), fixed_map(BUGTRAP_PNG, BUGTRAP_JSON)?));
    }
    let mut inputs = Vec::new();
    for p in &c.map {
        let loaded = load_map_file(p, None)?;
        inputs.extend(loaded.files);
        fixed.push((p.display().to_string(), loaded.map));
    }
    crate::output::check_not_inputs(
        &c.common.out.iter().map(|p| p.as_path()).collect::<Vec<_>>(),
        &inputs,
    )?;
    let mut maps: Vec<GridMap> = (0..c.maps)
        .into_par_iter()
        .map(|i| paper_like_map(c.common.seed + i as u64, c.radius()).map(|g| g.map))
        .collect::<Result<_, _>>()?;
    let mut groups = vec![Group {
        name: "random".into(),
        runs_per_cell: c.maps,
        radius: c.radius(),
        distance_mm: 0.0,
    }];
    let mut problems = Vec::new();
    for (i, m) in maps.iter().enumerate() {
        let (s, g) = (m.start.unwrap_or_default(), m.goal.unwrap_or_default());
        groups[0].distance_mm = (g - s).norm();
        problems.push(Problem {
            group: 0,
            map: i,
            start: s,
            goal: g,
            radius: c.radius(),
            seed: c.common.seed + i as u64,
        });
    }
    for (name, m) in fixed {
        let (Some(s), Some(g)) = (m.start, m.goal) else {
            return Err(Failure::input(format!(
                "map {name} has no sidecar start and goal"
            )));
        };
        let radius = m.radius.unwrap_or(base.radius);
        groups.push(Group {
            name,
            runs_per_cell: c.repeats,
            radius,
            distance_mm: (g - s).norm(),
        });
        maps.push(m);
        for k in 0..c.repeats {
            problems.push(Problem {
                group: groups.len() - 1,
                map: maps.len() - 1,
                start: s,
                goal: g,
                radius,
                seed: Rng64::fork(c.common.seed, k as u64).next_u64(),
            });
        }
    }
    let checkers: Vec<CollisionChecker> = maps.par_iter().map(CollisionChecker::new).collect();
    let vars = variants(&sigmas);
    // Every job: (variant, turn, problem); results come back in job order.
    let (nt, np) = (turns.len(), problems.len());
    let jobs: Vec<(usize, usize, usize)> = (0..vars.len())
        .flat_map(|v| (0..nt).flat_map(move |t| (0..np).map(move |p| (v, t, p))))
        .collect();
    let pb = progress(jobs.len(), "bias sweep");
    let results: Vec<Result<crrt_core::planner::PlanStats, Failure>> = jobs
        .par_iter()
        .map(|&(v, t, p)| {
            check_interrupt()?;
            let pr = &problems[p];
            let var = &vars[v];
            let d = (pr.goal - pr.start).norm();
            let params = PlannerParams {
                seed: pr.seed,
                radius: pr.radius,
                max_turn: turns[t],
                bias_sigma: var.sigma_fraction.map(|f| f * d),
                uniform_mix: var.uniform_mix,
                adaptive_mix: var.adaptive_mix,
                ..base.clone()
            };
            let r =
                plan_with_checker(&maps[pr.map], &checkers[pr.map], pr.start, pr.goal, &params)?;
            pb.inc(1);
            let mut st = r.stats;
            if !r.success {
                // Mark failures for the aggregation below (path length unused then).
                st.path_length_mm = f64::NAN;
            }
            Ok(super::strip_times(st, timings))
        })
        .collect();
    pb.finish_and_clear();
    check_interrupt()?;
    let stats: Vec<_> = results.into_iter().collect::<Result<_, _>>()?;

    let mut cells = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        for (v, var) in vars.iter().enumerate() {
            for (t, &turn) in turns.iter().enumerate() {
                let mine: Vec<&crrt_core::planner::PlanStats> = jobs
                    .iter()
                    .zip(&stats)
                    .filter(|((jv, jt, jp), _)| *jv == v && *jt == t && problems[*jp].group == gi)
                    .map(|(_, s)| s)
                    .collect();
                let ok = || mine.iter().filter(|s| !s.path_length_mm.is_nan());
                cells.push(Cell {
                    group: g.name.clone(),
                    sampler: var.name.clone(),
                    sigma_fraction: var.sigma_fraction,
                    uniform_mix: var.uniform_mix,
                    adaptive_mix: var.adaptive_mix,
                    max_turn_rad: turn,
                    runs: mine.len(),
                    success_rate: ok().count() as f64 / mine.len().max(1) as f64,
                    mean_iterations: mean(mine.iter().map(|s| s.iterations as f64)),
                    median_iterations: median(mine.iter().map(|s| s.iterations as f64)),
                    mean_path_length_mm: mean(ok().map(|s| s.path_length_mm)),
                    mean_tree_nodes: mean(mine.iter().map(|s| s.tree_nodes as f64)),
                    mean_time_s: mean(mine.iter().map(|s| s.time_s)),
                });
            }
        }
    }
    Ok(BiasReport {
        groups,
        variants: vars,
        turns_rad: turns,
        step: c.common.step,
        max_iterations: c.common.max_iterations,
        default_variant: "eps=0.25".into(),
        cells,
        total_time_s: if timings {
            clock.elapsed().as_secs_f64()
        } else {
            0.0
        },
    })
}

fn print_report(r: &BiasReport, out: &mut dyn Write) {
    let _ = writeln!(
        out,
        "Bias sweep (continuum-RRT*, step {} mm, budget {} iterations, {:.2} s): mean iterations / mean path length mm / success",
        r.step, r.max_iterations, r.total_time_s
    );
    for g in &r.groups {
        let _ = writeln!(
            out,
            "\n{} ({} runs per cell, body radius {} mm, start-goal {:.1} mm)",
            g.name, g.runs_per_cell, g.radius, g.distance_mm
        );
        let _ = write!(out, "{:<15}", "sampler");
        for t in &r.turns_rad {
            let _ = write!(
                out,
                " | {:^22}",
                format!("max turn {:.0} deg", t.to_degrees())
            );
        }
        let _ = writeln!(out);
        for v in &r.variants {
            let mark = if v.name == r.default_variant {
                "*"
            } else {
                " "
            };
            let _ = write!(out, "{:<15}", format!("{}{mark}", v.name));
            for t in &r.turns_rad {
                if let Some(c) = r
                    .cells
                    .iter()
                    .find(|c| c.group == g.name && c.sampler == v.name && c.max_turn_rad == *t)
                {
                    let _ = write!(
                        out,
                        " | {:>6} {:>7} {:>5.0}%",
                        fmt_opt(c.mean_iterations, 0),
                        fmt_opt(c.mean_path_length_mm, 0),
                        c.success_rate * 100.0
                    );
                }
            }
            let _ = writeln!(out);
        }
    }
    let _ = writeln!(
        out,
        "\n* the planner's default (eps = 0.25 x start-goal distance, uniform_mix 0.1 adaptive, 5 % goal samples)"
    );
}
