//! `crrt bench tracking`: the paper's Table III on random scenes.
//!
//! Every scene is a seeded random paper-like map; on each, every pipeline plans with
//! continuum-RRT\* (turn test `angle` or `curvature`), smooths (`bspline`, or `fillet`
//! for curvature plans: fillets need the curvature test's guarantee) and tracks the
//! trajectory follow-the-leader with the particle swarm. The figures are the max tip
//! and path errors in % of the robot length ℓ, the form of Table III, beside the
//! paper's physical-robot 1.57–2.46 % (tip) and 2.51–3.91 % (path).

use std::io::Write;
use std::time::Instant;

use clap::Args;
use crrt_core::CrrtError;
use crrt_core::collision::CollisionChecker;
use crrt_core::kinematics::Robot;
use crrt_core::pipeline::{
    DEFAULT_MARGIN, Hooks, Pipeline as RunPipeline, PlanOptions, RobotOptions, RunOptions,
    SmoothOptions, TrackOptions,
};
use crrt_core::planner::{Algorithm, TurnConstraint};
use crrt_core::preset::Preset;
use crrt_core::smooth::SmoothMethod;
use crrt_core::track::TrackParams;
use rayon::prelude::*;
use serde::Serialize;

use super::BenchArgs;
use super::{
    GOAL, START, check_count, check_interrupt, check_out, fmt_opt, mean, paper_like_map, progress,
};
use crate::Failure;

/// `crrt bench tracking`.
#[derive(Debug, Args)]
pub struct TrackingCmd {
    #[command(flatten)]
    /// Seed, step, radius, iterations, output, timings, threads.
    pub common: BenchArgs,
    /// Number of random scenes; scene i is the paper-like map of seed S+i.
    #[arg(long, default_value_t = 6)]
    pub scenes: usize,
    /// Feed step of the tip along the trajectory in mm.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub feed_step: f64,
    /// Particles of each step's swarm.
    #[arg(long, default_value_t = 40)]
    pub particles: usize,
    /// Iterations of each step's swarm.
    #[arg(long, default_value_t = 100)]
    pub pso_iterations: usize,
}

impl TrackingCmd {
    /// The body radius: `--radius`, default 8.0 mm.
    pub fn radius(&self) -> f64 {
        self.common.radius.unwrap_or(8.0)
    }
}

/// A pipeline: the planner's turn test and the smoother.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pipeline {
    /// `angle+bspline`, `curvature+bspline`, `curvature+fillet`, `run defaults` or
    /// `paper preset`.
    pub name: &'static str,
    /// The preset the unset options come from: `defaults` or `paper`.
    pub preset: &'static str,
    /// Turn test of continuum-RRT*.
    pub turn_constraint: &'static str,
    /// Smoother.
    pub smoother: &'static str,
}

/// (turn test, smoother, name, margin, preset): the three pipelines without margin, the
/// main job's defaults (`crrt run`: curvature test, `auto` smoother, 10 mm margin), and
/// the paper preset (`crrt run --preset paper`: angle test, pure Gaussian, forward scan,
/// m = 17 B-spline, plain swarm, the 1333 mm robot, no margin).
const PIPELINES: [(TurnConstraint, SmoothMethod, &str, f64, Preset); 5] = [
    (
        TurnConstraint::Angle,
        SmoothMethod::Bspline,
        "angle+bspline",
        0.0,
        Preset::Defaults,
    ),
    (
        TurnConstraint::Curvature,
        SmoothMethod::Bspline,
        "curvature+bspline",
        0.0,
        Preset::Defaults,
    ),
    (
        TurnConstraint::Curvature,
        SmoothMethod::Fillet,
        "curvature+fillet",
        0.0,
        Preset::Defaults,
    ),
    (
        TurnConstraint::Curvature,
        SmoothMethod::Auto,
        "run defaults",
        DEFAULT_MARGIN,
        Preset::Defaults,
    ),
    (
        TurnConstraint::Angle,
        SmoothMethod::Bspline,
        "paper preset",
        0.0,
        Preset::Paper,
    ),
];

/// The outcome of one pipeline on one scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneRun {
    /// Scene index i.
    pub scene: usize,
    /// Map seed S + i.
    pub map_seed: u64,
    /// Pipeline name.
    pub pipeline: &'static str,
    /// Whether plan, smooth and track all completed.
    pub tracked: bool,
    /// The stage that failed and why (`None` when tracked).
    pub failure: Option<String>,
    /// Optimised path length (mm).
    pub path_length_mm: Option<f64>,
    /// Length of the smooth trajectory (mm).
    pub trajectory_length_mm: Option<f64>,
    /// Largest |curvature| of the trajectory (1/mm) against the robot's limit.
    pub max_curvature: Option<f64>,
    /// Max tip error over the steps, % of the robot length.
    pub max_e_tip_pct: Option<f64>,
    /// Max path error over the steps, % of the robot length.
    pub max_e_path_pct: Option<f64>,
    /// Mean tip error, % of the robot length.
    pub mean_e_tip_pct: Option<f64>,
    /// Mean path error, % of the robot length.
    pub mean_e_path_pct: Option<f64>,
    /// Feed steps.
    pub steps: Option<usize>,
    /// Steps whose body touches an obstacle or leaves the map.
    pub colliding_steps: Option<usize>,
    /// Plan + smooth + track time (s).
    pub time_s: f64,
}

/// One pipeline over all scenes.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineRow {
    /// The pipeline.
    pub pipeline: Pipeline,
    /// Share of scenes where plan, smooth and track completed.
    pub success_rate: f64,
    /// Share of scenes tracked with no colliding step.
    pub collision_free_rate: f64,
    /// Smallest and largest per-scene max tip error over tracked scenes (% of ℓ).
    pub max_e_tip_pct_range: Option<[f64; 2]>,
    /// Smallest and largest per-scene max path error over tracked scenes (% of ℓ).
    pub max_e_path_pct_range: Option<[f64; 2]>,
    /// Mean of the per-scene max tip errors (% of ℓ).
    pub mean_max_e_tip_pct: Option<f64>,
    /// Mean of the per-scene max path errors (% of ℓ).
    pub mean_max_e_path_pct: Option<f64>,
    /// Mean colliding steps per tracked scene.
    pub mean_colliding_steps: Option<f64>,
    /// Mean time per scene (s).
    pub mean_time_s: Option<f64>,
}

/// `tracking.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TrackingReport {
    /// Number of scenes.
    pub scenes: usize,
    /// Seed of the first scene.
    pub seed: u64,
    /// The robot tracked.
    pub robot: Robot,
    /// Robot length ℓ (mm).
    pub robot_length_mm: f64,
    /// Tracking parameters (the swarm seed is per scene).
    pub track_params: TrackParams,
    /// The robot of the `paper preset` pipeline (the paper preset's, ℓ = 1333 mm).
    pub paper_robot: Robot,
    /// Tracking parameters of the `paper preset` pipeline (the plain swarm).
    pub paper_track_params: TrackParams,
    /// One row per pipeline.
    pub rows: Vec<PipelineRow>,
    /// The paper's Table III ranges (physical robot): tip 1.57–2.46 %, path 2.51–3.91 %.
    pub paper_max_e_tip_pct_range: [f64; 2],
    /// See `paper_max_e_tip_pct_range`.
    pub paper_max_e_path_pct_range: [f64; 2],
    /// Every scene × pipeline, scene by scene.
    pub runs: Vec<SceneRun>,
    /// Wall-clock time (s).
    pub total_time_s: f64,
}

fn range(xs: impl Iterator<Item = f64>) -> Option<[f64; 2]> {
    xs.fold(None, |acc, x| match acc {
        None => Some([x, x]),
        Some([lo, hi]) => Some([lo.min(x), hi.max(x)]),
    })
}

/// `crrt bench tracking`.
pub fn run(c: &TrackingCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let report = super::in_pool(c.common.threads, || experiment(c))?;
    super::publish(&report, c.common.out.as_deref(), out, print_report)
}

fn experiment(c: &TrackingCmd) -> Result<TrackingReport, Failure> {
    check_count("--scenes", c.scenes)?;
    check_out(c.common.out.as_deref(), "json", "--out")?;
    let timings = !c.common.no_timings;
    let robot = Robot {
        body_radius: c.radius(),
        ..Robot::default()
    };
    robot.validate()?;
    let (start, goal) = (START, GOAL);
    // One pipeline set-up per (scene seed, pipeline); the options are validated here
    // once, on the first scene's map, so bad flags fail before any work.
    let options = |k: usize, map_seed: u64| {
        let (turn, method, _, margin, preset) = PIPELINES[k];
        RunOptions {
            plan: PlanOptions {
                start: Some(start),
                goal: Some(goal),
                algorithm: Some(Algorithm::ContinuumRrtStar),
                seed: Some(map_seed),
                step: Some(c.common.step),
                radius: Some(c.radius()),
                max_iterations: Some(c.common.max_iterations),
                turn_constraint: Some(turn),
                ..PlanOptions::default()
            },
            smooth: SmoothOptions {
                method: Some(method),
                ..SmoothOptions::default()
            },
            robot: RobotOptions {
                preset: Some(preset),
                ..RobotOptions::default()
            },
            track: TrackOptions {
                feed_step: Some(c.feed_step),
                particles: Some(c.particles),
                pso_iterations: Some(c.pso_iterations),
                no_timings: !timings,
                ..TrackOptions::default()
            },
            margin: Some(margin),
            effort: None,
            record_tree: false,
        }
    };
    if c.common.seed.checked_add(c.scenes as u64 - 1).is_none() {
        return Err(Failure::input("--seed + --scenes overflows a 64-bit seed"));
    }
    let first = paper_like_map(c.common.seed, c.radius())?;
    let track_params = RunPipeline::new(&first.map, &options(0, c.common.seed))?
        .track_params()
        .clone();
    let paper = RunPipeline::new(&first.map, &options(PIPELINES.len() - 1, c.common.seed))?;
    let (paper_robot, paper_track_params) = (paper.robot().clone(), paper.track_params().clone());
    crate::interrupt::install();
    let clock = Instant::now();
    let length = robot.length();
    let pb = progress(c.scenes * PIPELINES.len(), "tracking scenes");
    let jobs: Vec<(usize, usize)> = (0..c.scenes)
        .flat_map(|i| (0..PIPELINES.len()).map(move |k| (i, k)))
        .collect();
    // Maps once per scene, in parallel; then every (scene, pipeline) in parallel.
    let maps: Vec<_> = (0..c.scenes)
        .into_par_iter()
        .map(|i| {
            check_interrupt()?;
            let g = paper_like_map(c.common.seed + i as u64, c.radius())?;
            let checker = CollisionChecker::new(&g.map);
            Ok((g.map, checker))
        })
        .collect::<Result<_, Failure>>()?;
    let results: Vec<Result<SceneRun, Failure>> = jobs
        .par_iter()
        .map(|&(i, k)| {
            check_interrupt()?;
            let (map, checker) = &maps[i];
            let name = PIPELINES[k].2;
            let length = Robot {
                body_radius: c.radius(),
                ..PIPELINES[k].4.robot()
            }
            .length();
            let map_seed = c.common.seed + i as u64;
            let t0 = Instant::now();
            let mut run = SceneRun {
                scene: i,
                map_seed,
                pipeline: name,
                tracked: false,
                failure: None,
                path_length_mm: None,
                trajectory_length_mm: None,
                max_curvature: None,
                max_e_tip_pct: None,
                max_e_path_pct: None,
                mean_e_tip_pct: None,
                mean_e_path_pct: None,
                steps: None,
                colliding_steps: None,
                time_s: 0.0,
            };
            let progress = |_: usize, _: usize| !crate::interrupt::interrupted();
            let hooks = Hooks {
                track_progress: &progress,
                ..Hooks::default()
            };
            // Only interruption and parameter errors abort the experiment; a stage that
            // cannot complete on a scene is that pipeline's failure there.
            let outcome = RunPipeline::with_checker(map, checker, &options(k, map_seed))
                .and_then(|p| p.run(&hooks));
            let result = match outcome {
                Err(CrrtError::Interrupted) => {
                    return Err(super::interrupted());
                }
                Err(e @ CrrtError::InvalidParameter { .. }) => return Err(e.into()),
                Err(e) => Err(format!("pipeline: {e}")),
                Ok(r) => {
                    if r.plan.success {
                        run.path_length_mm = Some(r.plan.stats.path_length_mm);
                    }
                    if let Some(sm) = &r.smooth {
                        run.trajectory_length_mm = Some(sm.length);
                        run.max_curvature = Some(sm.max_curvature);
                    }
                    match (r.track, r.failure) {
                        (Some(t), _) => Ok(t.summary),
                        (None, failure) => Err(failure.unwrap_or_default()),
                    }
                }
            };
            match result {
                Ok(s) => {
                    let pct = |mm: f64| mm / length * 100.0;
                    run.tracked = true;
                    run.max_e_tip_pct = Some(s.max_e_tip_pct);
                    run.max_e_path_pct = Some(s.max_e_path_pct);
                    run.mean_e_tip_pct = Some(pct(s.mean_e_tip_mm));
                    run.mean_e_path_pct = Some(pct(s.mean_e_path_mm));
                    run.steps = Some(s.steps);
                    run.colliding_steps = Some(s.colliding_steps);
                }
                Err(reason) => run.failure = Some(reason),
            }
            run.time_s = if timings {
                t0.elapsed().as_secs_f64()
            } else {
                0.0
            };
            pb.inc(1);
            Ok(run)
        })
        .collect();
    pb.finish_and_clear();
    check_interrupt()?;
    let runs: Vec<SceneRun> = results.into_iter().collect::<Result<_, _>>()?;
    let rows = PIPELINES
        .iter()
        .map(|&(turn, method, name, _, preset)| {
            let mine: Vec<&SceneRun> = runs.iter().filter(|r| r.pipeline == name).collect();
            let ok = || mine.iter().filter(|r| r.tracked);
            let n = mine.len().max(1) as f64;
            PipelineRow {
                pipeline: Pipeline {
                    name,
                    preset: preset.name(),
                    turn_constraint: turn.name(),
                    smoother: method.name(),
                },
                success_rate: ok().count() as f64 / n,
                collision_free_rate: ok().filter(|r| r.colliding_steps == Some(0)).count() as f64
                    / n,
                max_e_tip_pct_range: range(ok().filter_map(|r| r.max_e_tip_pct)),
                max_e_path_pct_range: range(ok().filter_map(|r| r.max_e_path_pct)),
                mean_max_e_tip_pct: mean(ok().filter_map(|r| r.max_e_tip_pct)),
                mean_max_e_path_pct: mean(ok().filter_map(|r| r.max_e_path_pct)),
                mean_colliding_steps: mean(
                    ok().filter_map(|r| r.colliding_steps.map(|x| x as f64)),
                ),
                mean_time_s: mean(mine.iter().map(|r| r.time_s)),
            }
        })
        .collect();
    Ok(TrackingReport {
        scenes: c.scenes,
        seed: c.common.seed,
        robot_length_mm: length,
        robot,
        track_params,
        paper_robot,
        paper_track_params,
        rows,
        paper_max_e_tip_pct_range: [1.57, 2.46],
        paper_max_e_path_pct_range: [2.51, 3.91],
        runs,
        total_time_s: if timings {
            clock.elapsed().as_secs_f64()
        } else {
            0.0
        },
    })
}

fn fmt_range(r: Option<[f64; 2]>) -> String {
    r.map_or_else(|| "-".into(), |[a, b]| format!("{a:.2}-{b:.2}"))
}

fn print_report(r: &TrackingReport, out: &mut dyn Write) {
    let _ = writeln!(
        out,
        "Table III form: {} random scenes (seeds {}..={}), robot {} x {} mm sections (length {} mm), body radius {} mm, swarm {} x {} (patience {}), repair {}, feed {} mm, {:.2} s",
        r.scenes,
        r.seed,
        r.seed + r.scenes as u64 - 1,
        r.robot.sections,
        r.robot.arc_length,
        r.robot_length_mm,
        r.robot.body_radius,
        r.track_params.pso.particles,
        r.track_params.pso.iterations,
        r.track_params
            .pso
            .patience
            .map_or_else(|| "none".to_string(), |p| p.to_string()),
        if r.track_params.repair { "on" } else { "off" },
        r.track_params.feed_step,
        r.total_time_s
    );
    let _ = writeln!(
        out,
        "paper preset: the paper's pipeline (angle test, pure Gaussian, forward scan, m = 17 B-spline, no margin), plain swarm {} x {} without warm start, descent, patience or repair, robot {} x ({} + {}) mm = {} mm",
        r.paper_track_params.pso.particles,
        r.paper_track_params.pso.iterations,
        r.paper_robot.sections,
        r.paper_robot.connector_length,
        r.paper_robot.arc_length,
        r.paper_robot.length()
    );
    let _ = write!(out, "{:<6}", "scene");
    for (_, _, name, _, _) in PIPELINES {
        let _ = write!(out, " | {:^30}", name);
    }
    let _ = writeln!(out);
    let _ = write!(out, "{:<6}", "");
    for _ in PIPELINES {
        let _ = write!(
            out,
            " | {:>9} {:>9} {:>10}",
            "tip max%", "path max%", "collisions"
        );
    }
    let _ = writeln!(out);
    for i in 0..r.scenes {
        let _ = write!(out, "{:<6}", i);
        for (_, _, name, _, _) in PIPELINES {
            if let Some(run) = r.runs.iter().find(|x| x.scene == i && x.pipeline == name) {
                if run.tracked {
                    let _ = write!(
                        out,
                        " | {:>9} {:>9} {:>10}",
                        fmt_opt(run.max_e_tip_pct, 2),
                        fmt_opt(run.max_e_path_pct, 2),
                        format!(
                            "{}/{}",
                            run.colliding_steps.unwrap_or(0),
                            run.steps.unwrap_or(0)
                        )
                    );
                } else {
                    let _ = write!(out, " | {:^30}", "failed");
                }
            }
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "\n{:<18} {:>8} {:>14} {:>13} {:>14} {:>11} {:>9}",
        "pipeline", "success", "collision-free", "tip max %", "path max %", "mean coll.", "mean s"
    );
    for row in &r.rows {
        let _ = writeln!(
            out,
            "{:<18} {:>7.0}% {:>13.0}% {:>13} {:>14} {:>11} {:>9}",
            row.pipeline.name,
            row.success_rate * 100.0,
            row.collision_free_rate * 100.0,
            fmt_range(row.max_e_tip_pct_range),
            fmt_range(row.max_e_path_pct_range),
            fmt_opt(row.mean_colliding_steps, 1),
            fmt_opt(row.mean_time_s, 2)
        );
    }
    let _ = writeln!(
        out,
        "{:<18} {:>8} {:>14} {:>13} {:>14}",
        "paper (physical)",
        "",
        "",
        fmt_range(Some(r.paper_max_e_tip_pct_range)),
        fmt_range(Some(r.paper_max_e_path_pct_range))
    );
    for run in r.runs.iter().filter(|x| !x.tracked) {
        let _ = writeln!(
            out,
            "scene {} {}: {}",
            run.scene,
            run.pipeline,
            run.failure.as_deref().unwrap_or("failed")
        );
    }
}
