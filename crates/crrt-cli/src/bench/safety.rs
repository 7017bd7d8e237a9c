//! `crrt bench safety`: whole-body safety of the main job on cluttered random maps.
//!
//! Map i is a 1000 × 1000 map (1 mm cells) of 15–40 obstacles (the count drawn from
//! its seed S + i) with start (20, 20) and goal (990, 990), 10 mm from the border,
//! solvable for the body radius (for a radius r above 10 mm: start (2r, 2r) and goal
//! r mm from the border, as close as the body allows; [`endpoints`]). On each, the main job (plan → smooth → track with the
//! clearance policy of [`crrt_core::safety`], all defaults, planner and swarm seeded
//! from the map seed; the default robot or the one `--sections` and `--arc-length`
//! give, its turning radius and curvature limit resolved as `crrt run` resolves them)
//! runs once, the maps one after another so each run has the whole
//! machine. Reported: runs, runs that planned, safe runs, safe runs within the path
//! error bound, colliding steps, the deepest penetration, max and median path error
//! and the time per run.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use crrt_core::CrrtError;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::kinematics::Robot;
use crrt_core::map::{MapGenParams, generate_map};
use crrt_core::pipeline::{PlanOptions, RobotOptions, SmoothOptions, TrackOptions, default_margin};
use crrt_core::planner::{PlannerParams, TURN_INFEASIBLE};
use crrt_core::preset::Preset;
use crrt_core::rng::Rng64;
use crrt_core::safety::{Effort, Job, LOW_TIP_WEIGHT, SafetyParams, Strategy, plan_smooth_track};
use crrt_core::track::{CONTACT_TOLERANCE_MM, TrackParams};
use serde::Serialize;

use super::{GOAL, SIDE, START, check_count, check_interrupt, check_out, fmt_opt, median};
use crate::Failure;

/// `crrt bench safety`.
#[derive(Debug, Args)]
pub struct SafetyCmd {
    /// Number of random maps; map i has seed S+i.
    #[arg(long, default_value_t = 20)]
    pub maps: usize,
    /// Seed S of the first map (planner and swarm seeds are the map seeds, plus
    /// `--run-seed-offset`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Offset K of the runs' seeds: map seed + K seeds the planner and the swarm, so
    /// the same maps are run as a user with another `--seed` would (default 0).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub run_seed_offset: u64,
    /// Body radius (mm) the maps are solvable for and the robot has.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub radius: f64,
    /// The robot, as `crrt run` takes it (`--sections`, `--arc-length`,
    /// `--connector-length`, `--max-bend`, `--tendon-radius`, `--spacing`, `--preset`):
    /// the turning radius R_min = L/θmax and the curvature limit follow the robot, and
    /// `--preset` sets every stage's unset parameters (and, for `paper`, no margin), as
    /// in `crrt run`.
    #[command(flatten)]
    pub robot: RobotOptions,
    /// Clearance policy: `ramped` (the main job's default) or `uniform` (one margin,
    /// else the bare radius: the policy before whole-body safety).
    #[arg(long, default_value = "ramped")]
    pub strategy: String,
    /// Extra clearance (mm) asked where the map has room.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub margin: Option<f64>,
    /// Further rounds after a touching track, at each turning radius (`ramped` only).
    #[arg(long)]
    pub rounds: Option<usize>,
    /// Clearance (mm) beyond the radius toward which the planned path's nodes are
    /// pushed where the map has room (0: off).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub room: Option<f64>,
    /// Turning radii of the `ramped` rounds as multiples of R_min = L/θmax, in the
    /// order tried (default 1,2,1.5,3,2.25,2.5).
    #[arg(
        long,
        value_name = "FACTORS",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub turn_radii: Option<Vec<f64>>,
    /// No round on the open lattice's path after a touching round (`ramped` only).
    #[arg(long)]
    pub no_open_lattice: bool,
    /// Start headings tried after the turning radii, as turns (rad) of the first
    /// round's, in the order tried (default 0.3,-0.3,0.1,-0.1; `ramped` only).
    #[arg(
        long,
        value_name = "RADS",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub start_headings: Option<Vec<f64>>,
    /// No rounds at other start headings (`ramped` only).
    #[arg(long, conflicts_with = "start_headings")]
    pub no_start_headings: bool,
    /// Also plan around the contacts where every round touches (`ramped` only; off by
    /// default, as in `crrt run`: it made no more maps safe on the bench's sets).
    #[arg(long)]
    pub around_contacts: bool,
    /// Also a last pass with the tracker's tip weight lowered to LAMBDA (0.2 if not
    /// given) where every round touches (`ramped` only; off by default, as in `crrt
    /// run`: it made no more maps safe on the bench's sets).
    #[arg(long, value_name = "LAMBDA", num_args = 0..=1)]
    pub low_tip_weight: Option<Option<f64>>,
    /// No pass with the margin ramped up over 500 mm from the endpoints where every
    /// round touches (`ramped` only).
    #[arg(long)]
    pub no_long_ramp: bool,
    /// No last step reshaping the kept curve with the tracker in the loop where every
    /// pass leaves the body touching (`ramped` only).
    #[arg(long)]
    pub no_shape: bool,
    /// Largest share (0 to 1) of its steps at which the best track of the turning
    /// radii's rounds may touch for the passes after them to be tried (default 0.4; 1:
    /// on every map; `ramped` only).
    #[arg(long, value_name = "SHARE")]
    pub later_passes_max_touching: Option<f64>,
    /// `crrt run --effort`: `quick` turns off every pass after the turning radii's
    /// rounds (as --no-start-headings --no-long-ramp --no-shape together, without
    /// --around-contacts and --low-tip-weight); `full` (default) leaves the flags as given
    #[arg(long, value_name = "LEVEL")]
    pub effort: Option<Effort>,
    /// Turn the tracker's collision repair off.
    #[arg(long)]
    pub no_repair: bool,
    /// Also write each map as DIR/map-SEED.pgm with its sidecar (start, goal, radius),
    /// to rerun one with `crrt run --map`.
    #[arg(long, value_name = "DIR")]
    pub save_maps: Option<PathBuf>,
    /// Write the results as JSON (summary and per map).
    #[arg(long, value_name = "F.json")]
    pub out: Option<PathBuf>,
    /// Write 0 for every time field, so identical runs give identical files.
    #[arg(long)]
    pub no_timings: bool,
}

/// The main job on one map.
#[derive(Debug, Clone, Serialize)]
pub struct MapRun {
    /// Map index i.
    pub map: usize,
    /// Map seed S + i (also the planner's and the swarm's).
    pub map_seed: u64,
    /// Obstacles drawn.
    pub obstacles: usize,
    /// Whether a path and a track were found.
    pub completed: bool,
    /// Why not (`None` when completed).
    pub failure: Option<String>,
    /// Whether the run failed because the planner's heading lattice found no path with
    /// turns of the run's turning radius (the map admits a path for the body's width,
    /// but the planner found none the robot can bend along; `crrt plan` ends with
    /// `turn-infeasible`). Not a proof: the lattice can miss a path between its bins
    /// (map seed 2919 plans with `--run-seed-offset 1000`).
    pub turn_infeasible: bool,
    /// Whole-body safety of the track.
    pub safe: bool,
    /// Steps whose collision flag is set (the track summary's count, with the steps
    /// that touch only within the contact tolerance).
    pub colliding_steps: usize,
    /// Steps whose body touches beyond the contact tolerance (0 for a safe run).
    pub touching_steps: usize,
    /// Steps.
    pub steps: usize,
    /// Deepest penetration into the body radius (mm).
    pub max_penetration_mm: f64,
    /// Max path error (% of ℓ).
    pub max_e_path_pct: f64,
    /// Max tip error (% of ℓ).
    pub max_e_tip_pct: f64,
    /// Plan-smooth-track rounds run.
    pub rounds: usize,
    /// Largest extra clearance planned with in the chosen round (mm).
    pub extra_clearance_mm: f64,
    /// The largest margin (mm) a path kept at R_min (`SafeRun::margin_mm`): below
    /// the job's margin, a tight map.
    pub margin_mm: f64,
    /// The track's safety message (`None` when safe).
    pub message: Option<String>,
    /// The run's notes, as `crrt run` prints them (which pass, turning radius and start
    /// heading kept the track, how far the path was pushed, …).
    pub notes: Vec<String>,
    /// Time of the whole run (s).
    pub time_s: f64,
}

/// `safety.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SafetyReport {
    /// Maps.
    pub maps: usize,
    /// Seed of the first map.
    pub seed: u64,
    /// Offset of the runs' seeds from the map seeds (0: the map seeds).
    pub run_seed_offset: u64,
    /// Body radius (mm).
    pub radius: f64,
    /// The preset every stage's unset parameters came from (`defaults` unless
    /// `--preset`).
    pub preset: Preset,
    /// The robot (with the body radius).
    pub robot: Robot,
    /// Clearance policy.
    pub safety: SafetyParams,
    /// Tracking parameters (the seed is per map).
    pub track_params: TrackParams,
    /// Runs that produced a track.
    pub completed: usize,
    /// Completed runs whose track is safe.
    pub safe: usize,
    /// Safe runs with max path error within `safety.max_e_path_pct`.
    pub safe_within_bound: usize,
    /// Maps on which the planner found no path with turns of R_min
    /// ([`MapRun::turn_infeasible`]); the target counts the others.
    pub turn_infeasible: usize,
    /// `safe_within_bound` as a percentage of the maps not turn-infeasible (`None` if
    /// every map is).
    pub safe_within_bound_pct: Option<f64>,
    /// Colliding steps (collision flags) over all runs.
    pub colliding_steps: usize,
    /// Steps touching beyond the contact tolerance over all runs.
    pub touching_steps: usize,
    /// Deepest penetration over all runs (mm).
    pub max_penetration_mm: f64,
    /// Largest and median per-run max path error (% of ℓ).
    pub max_e_path_pct: Option<f64>,
    /// See `max_e_path_pct`.
    pub median_e_path_pct: Option<f64>,
    /// Mean and largest time per run (s).
    pub mean_time_s: Option<f64>,
    /// See `mean_time_s`.
    pub max_time_s: Option<f64>,
    /// Runs that took longer than [`RUN_TIME_BOUND_S`], the bound on a whole
    /// run on 2 cores (wall-clock time: it moves between machines and batches; 0 with
    /// `--no-timings`).
    pub runs_over_time_bound: usize,
    /// Completed runs on tight maps: no path kept the full margin at R_min
    /// (`margin_mm` below the margin).
    pub tight: usize,
    /// Of those, safe with the max path error within the bound.
    pub tight_safe_within_bound: usize,
    /// Every map.
    pub runs: Vec<MapRun>,
}

/// The time (s) a whole run should stay within on 2 cores (the whole-body safety
/// issue's bound), against which [`SafetyReport::runs_over_time_bound`] counts.
pub const RUN_TIME_BOUND_S: f64 = 1.0;

/// The bench's start and goal for a body of radius `radius`: (20, 20) and (990, 990)
/// up to 10 mm; beyond, the start 2r and the goal r from both walls of their corners
/// (the goal as close to the walls as the body allows, as at 10 mm).
pub fn endpoints(radius: f64) -> (Vec2, Vec2) {
    let start = START[0].max(2.0 * radius);
    let goal = GOAL[0].min(SIDE as f64 - radius);
    (v2(start, start), v2(goal, goal))
}

/// `crrt bench safety`.
pub fn run(c: &SafetyCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let report = experiment(c)?;
    super::publish(&report, c.out.as_deref(), out, print_report)
}

/// The obstacle count of map seed `seed`: uniform in 15..=40.
fn obstacles(seed: u64) -> usize {
    15 + (Rng64::fork(seed, 0x5afe).next_u64() % 26) as usize
}

fn experiment(c: &SafetyCmd) -> Result<SafetyReport, Failure> {
    check_count("--maps", c.maps)?;
    check_out(c.out.as_deref(), "json", "--out")?;
    if c.seed.checked_add(c.maps as u64 - 1).is_none() {
        return Err(Failure::input("--seed + --maps overflows a 64-bit seed"));
    }
    if let Some(dir) = &c.save_maps {
        if let Some(out) = &c.out {
            super::check_not_a_saved_map(dir, out, c.seed, c.maps)?;
        }
        super::create_save_dir(dir)?;
    }
    let d = SafetyParams::default();
    let preset = c.robot.preset;
    let safety = SafetyParams {
        strategy: match c.strategy.as_str() {
            "ramped" => Strategy::Ramped,
            "uniform" => Strategy::Uniform,
            s => {
                return Err(Failure::input(format!(
                    "--strategy: unknown `{s}` (expected ramped or uniform)"
                )));
            }
        },
        margin: c.margin.unwrap_or(default_margin(preset)),
        rounds: c.rounds.unwrap_or(d.rounds),
        room: c.room.unwrap_or(d.room),
        turn_radii: c.turn_radii.clone().unwrap_or(d.turn_radii.clone()),
        open_lattice: !c.no_open_lattice,
        start_headings: if c.no_start_headings {
            Vec::new()
        } else {
            c.start_headings.clone().unwrap_or(d.start_headings.clone())
        },
        around_contacts: c.around_contacts,
        low_tip_weight: c.low_tip_weight.map(|l| l.unwrap_or(LOW_TIP_WEIGHT)),
        long_ramp: d.long_ramp.filter(|_| !c.no_long_ramp),
        shape: !c.no_shape,
        later_passes_max_touching: c
            .later_passes_max_touching
            .unwrap_or(d.later_passes_max_touching),
        ..d
    };
    let safety = c.effort.unwrap_or_default().apply(safety);
    safety.validate()?;
    let (start, goal) = endpoints(c.radius);
    let robot = c.robot.resolve(c.radius)?;
    let timings = !c.no_timings;
    let track_params = TrackOptions {
        no_repair: c.no_repair,
        no_timings: c.no_timings,
        ..TrackOptions::default()
    }
    .or_preset(preset)
    .resolve()?;
    // The planner's and the smoother's parameters as `crrt run` resolves them for this
    // robot (R_min = L/θmax, the curvature limit, the largest turn).
    let planner = PlanOptions {
        radius: Some(c.radius),
        ..PlanOptions::default()
    }
    .or_preset(preset)
    .params(&robot, None)?;
    let smooth =
        SmoothOptions::default()
            .or_preset(preset)
            .resolve(&robot, Some(&planner), None)?;
    crate::interrupt::install();
    let pb = super::progress(c.maps, "safety maps");
    let mut runs = Vec::with_capacity(c.maps);
    for i in 0..c.maps {
        check_interrupt()?;
        let map_seed = c.seed + i as u64;
        let run_seed = map_seed.wrapping_add(c.run_seed_offset);
        let count = obstacles(map_seed);
        let generated = generate_map(&MapGenParams {
            width: SIDE,
            height: SIDE,
            resolution: 1.0,
            obstacles: Some(count),
            start: Some(start),
            goal: Some(goal),
            radius: c.radius,
            min_turn_radius: None,
            seed: map_seed,
        })
        .map_err(|e| Failure::input(format!("map seed {map_seed}: {e}")))?;
        if let Some(dir) = &c.save_maps {
            super::save_map(dir, &format!("map-{map_seed}"), &generated.map)?;
        }
        let t0 = Instant::now();
        let map = &generated.map;
        let checker = CollisionChecker::new(map);
        let job = Job {
            map,
            checker: &checker,
            start,
            goal,
            planner: PlannerParams {
                seed: run_seed,
                ..planner.clone()
            },
            smooth: smooth.clone(),
            robot: robot.clone(),
            track: TrackParams {
                seed: run_seed,
                ..track_params.clone()
            },
        };
        let mut run = MapRun {
            map: i,
            map_seed,
            obstacles: count,
            completed: false,
            failure: None,
            turn_infeasible: false,
            safe: false,
            colliding_steps: 0,
            touching_steps: 0,
            steps: 0,
            max_penetration_mm: 0.0,
            max_e_path_pct: 0.0,
            max_e_tip_pct: 0.0,
            rounds: 0,
            extra_clearance_mm: 0.0,
            margin_mm: 0.0,
            message: None,
            notes: Vec::new(),
            time_s: 0.0,
        };
        match plan_smooth_track(
            &job,
            &safety,
            &|_| {},
            &|_, _| !crate::interrupt::interrupted(),
            &crate::interrupt::interrupted,
        ) {
            Ok(done) => {
                run.notes = done.notes.clone();
                match (&done.track, &done.failure) {
                    (Some(track), None) => {
                        let s = &track.summary;
                        run.completed = true;
                        run.safe = s.safe;
                        run.colliding_steps = s.colliding_steps;
                        run.touching_steps = track.touching_steps();
                        run.steps = s.steps;
                        run.max_penetration_mm = s.max_penetration_mm;
                        run.max_e_path_pct = s.max_e_path_pct;
                        run.max_e_tip_pct = s.max_e_tip_pct;
                        run.rounds = done.rounds;
                        run.extra_clearance_mm = done.extra_clearance_mm;
                        run.margin_mm = done.margin_mm;
                        run.message = track.safety_message();
                    }
                    _ => {
                        run.failure = done.failure.clone();
                        run.turn_infeasible = done.plan.stats.ended_by == TURN_INFEASIBLE;
                    }
                }
            }
            Err(CrrtError::Interrupted) => {
                return Err(Failure::no_solution("interrupted (Ctrl-C)"));
            }
            Err(e @ CrrtError::InvalidParameter { .. }) => return Err(e.into()),
            Err(e) => run.failure = Some(e.to_string()),
        }
        if timings {
            run.time_s = t0.elapsed().as_secs_f64();
        }
        runs.push(run);
        pb.inc(1);
    }
    pb.finish_and_clear();
    let done: Vec<&MapRun> = runs.iter().filter(|r| r.completed).collect();
    let safe: Vec<&&MapRun> = done.iter().filter(|r| r.safe).collect();
    let times = || runs.iter().map(|r| r.time_s);
    let turn_infeasible = runs.iter().filter(|r| r.turn_infeasible).count();
    let safe_within_bound = safe
        .iter()
        .filter(|r| r.max_e_path_pct <= safety.max_e_path_pct)
        .count();
    let turnable = runs.len() - turn_infeasible;
    let tight: Vec<&&MapRun> = done
        .iter()
        .filter(|r| r.margin_mm < safety.margin)
        .collect();
    let tight_safe_within_bound = tight
        .iter()
        .filter(|r| r.safe && r.max_e_path_pct <= safety.max_e_path_pct)
        .count();
    Ok(SafetyReport {
        maps: c.maps,
        seed: c.seed,
        run_seed_offset: c.run_seed_offset,
        radius: c.radius,
        preset: preset.unwrap_or_default(),
        robot,
        track_params,
        completed: done.len(),
        safe: safe.len(),
        safe_within_bound,
        turn_infeasible,
        safe_within_bound_pct: (turnable > 0)
            .then(|| 100.0 * safe_within_bound as f64 / turnable as f64),
        safety,
        colliding_steps: done.iter().map(|r| r.colliding_steps).sum(),
        touching_steps: done.iter().map(|r| r.touching_steps).sum(),
        max_penetration_mm: done
            .iter()
            .map(|r| r.max_penetration_mm)
            .fold(0.0, f64::max),
        max_e_path_pct: done.iter().map(|r| r.max_e_path_pct).reduce(f64::max),
        median_e_path_pct: median(done.iter().map(|r| r.max_e_path_pct)),
        mean_time_s: super::mean(times()),
        max_time_s: times().reduce(f64::max),
        runs_over_time_bound: times().filter(|&t| t > RUN_TIME_BOUND_S).count(),
        tight: tight.len(),
        tight_safe_within_bound,
        runs,
    })
}

fn print_report(r: &SafetyReport, out: &mut dyn Write) {
    let _ = writeln!(
        out,
        "whole-body safety, {} maps from seed {}{}, body radius {} mm, robot {} sections of \
         {} mm (R_min {:.1} mm){}, strategy {:?}, margin {} mm, rounds {} per turning radius, turning radii {} x R_min, open lattice {}, other start \
         headings {}, around contacts {}, long ramp {}, low tip weight {}, curve shaping {}, later passes where the best track touches at <= {} % of its steps",
        r.maps,
        r.seed,
        match r.run_seed_offset {
            0 => String::new(),
            k => format!(" (run seeds: map seed + {k})"),
        },
        r.radius,
        r.robot.sections,
        r.robot.arc_length,
        r.robot.min_turn_radius(),
        match r.preset {
            Preset::Defaults => String::new(),
            p => format!(", preset {p}"),
        },
        r.safety.strategy,
        r.safety.margin,
        r.safety.rounds,
        r.safety
            .turn_radii
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        if r.safety.open_lattice { "on" } else { "off" },
        if r.safety.start_headings.is_empty() {
            "off".to_string()
        } else {
            format!(
                "turned by {} rad at {} x R_min",
                r.safety
                    .start_headings
                    .iter()
                    .map(f64::to_string)
                    .collect::<Vec<_>>()
                    .join(", "),
                r.safety.start_heading_turn
            )
        },
        if r.safety.around_contacts {
            "on"
        } else {
            "off"
        },
        match r.safety.long_ramp {
            Some(l) => format!("{l} mm"),
            None => "off".to_string(),
        },
        match r.safety.low_tip_weight {
            Some(l) => format!("lambda = {l}"),
            None => "off".to_string(),
        },
        if r.safety.shape { "on" } else { "off" },
        100.0 * r.safety.later_passes_max_touching,
    );
    let _ = writeln!(
        out,
        "completed {}, safe {}, safe with max path error <= {} %: {}{}",
        r.completed,
        r.safe,
        r.safety.max_e_path_pct,
        r.safe_within_bound,
        match r.safe_within_bound_pct {
            Some(p) => format!(
                " ({p:.1} % of {}{})",
                r.maps - r.turn_infeasible,
                match r.turn_infeasible {
                    0 => String::new(),
                    n => format!(
                        "; on {n} more the planner finds no path with turns of R_min, as \
                         `crrt run` says"
                    ),
                }
            ),
            None => String::new(),
        }
    );
    let _ = writeln!(
        out,
        "touching steps {} ({} flagged, with grazes within the {} mm tolerance), deepest penetration {:.2} mm, max path error {} % (median {} %), time per run mean {} s, max {} s, {} over {} s",
        r.touching_steps,
        r.colliding_steps,
        CONTACT_TOLERANCE_MM,
        r.max_penetration_mm,
        fmt_opt(r.max_e_path_pct, 2),
        fmt_opt(r.median_e_path_pct, 2),
        fmt_opt(r.mean_time_s, 3),
        fmt_opt(r.max_time_s, 3),
        r.runs_over_time_bound,
        RUN_TIME_BOUND_S,
    );
    if r.tight > 0 {
        let _ = writeln!(
            out,
            "tight maps (no path keeps the {} mm margin at R_min): {}, of which safe with max \
             path error <= {} %: {}; other maps: {} of {}",
            r.safety.margin,
            r.tight,
            r.safety.max_e_path_pct,
            r.tight_safe_within_bound,
            r.safe_within_bound - r.tight_safe_within_bound,
            r.completed - r.tight,
        );
    }
    for m in &r.runs {
        let _ = writeln!(
            out,
            "  map {:>3} seed {:>4} obstacles {:>2}: {}",
            m.map,
            m.map_seed,
            m.obstacles,
            match &m.failure {
                Some(f) => format!("failed: {f}"),
                None => format!(
                    "{} {:>3}/{:>3} touching, depth {:5.2} mm, e_path {:.2} %, rounds {}, margin {:.2} mm, extra {:.1} mm, {:.3} s",
                    if m.safe { "safe  " } else { "UNSAFE" },
                    m.touching_steps,
                    m.steps,
                    m.max_penetration_mm,
                    m.max_e_path_pct,
                    m.rounds,
                    m.margin_mm,
                    m.extra_clearance_mm,
                    m.time_s
                ),
            }
        );
    }
}
