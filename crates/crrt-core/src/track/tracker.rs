//! The follow-the-leader loop: one swarm per feed step.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use super::cost::StepProblem;
use super::fit::descend;
use super::params::{MAX_STEPS, TrackParams};
use super::refine::pattern_search;
use super::result::{TrackResult, TrackStep, TrackSummary};
use super::trajectory::Trajectory;
use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::geom::Vec2;
use crate::kinematics::{Bend, Robot, wrap_angle};
use crate::pso::{self, PsoConfig};
use crate::rng::Rng64;

/// Relative slack below which the trajectory's length counts as a multiple of the feed
/// step (so 1500 / 10 gives 150 full steps, not a 151st of 1e-13 mm).
const STEP_SLACK: f64 = 1e-6;

/// Tracks `traj` follow-the-leader with `robot`'s planar body: the tip advances by
/// `feed_step` from the trajectory's start to its end, and at each step a particle
/// swarm finds the section bends that keep the body on the trajectory.
///
/// Contract (SPEC §6):
/// - Steps are at `s_i = start + i·feed_step` while below the end, then exactly at the
///   end. At tip position `s_t` the base is at the trajectory's pose at `s_t − ℓ` (on the
///   feeder line while `s_t − start < ℓ`), and body point k (at arc length d_k along
///   the body, see [`BodyLayout::d`](crate::kinematics::BodyLayout::d)) targets
///   `Q_k = Q(s_t − ℓ + d_k)`.
/// - The bends β ∈ [−θmax, θmax]ⁿ minimise `F = E_path + λ·E_tip` with
///   `E_path = √(mean_k |P_k − Q_k|²)` over all body points and `E_tip = |P_tip − Q(s_t)|`,
///   by [`pso::minimize`] seeded from `(seed, i)`, warm-started (optionally) from the
///   previous step's bends and from the trajectory's heading change over each section,
///   then (optionally) polished by a pattern search that never raises F.
/// - The collision flag is exact: a capsule of `body_radius` between each pair of
///   consecutive body points is tested with
///   [`CollisionChecker::segment_free`] (obstacles and the map border), except the
///   capsules entirely on the feeder line unless `check_feeder` is set.
/// - Deterministic: the same inputs give the same result, bit for bit, for any rayon
///   thread count and with `parallel` on or off (only `summary.time_s` varies; it is 0
///   with `timings` off).
/// - Planar only: the robot bends in the map plane (3D postures are out of scope).
/// - `progress(done, total)` is called on the calling thread with `(0, total)` before
///   the first step and after every step; returning false stops the run (at the next
///   step at the latest) with [`CrrtError::Interrupted`]. With `parallel` on and called
///   from outside the rayon pool, the loop itself runs on a pool worker.
///
/// Errors: an invalid robot or parameter (named), or more than
/// [`MAX_STEPS`](super::MAX_STEPS) steps.
///
/// ```
/// use crrt_core::collision::CollisionChecker;
/// use crrt_core::geom::v2;
/// use crrt_core::kinematics::Robot;
/// use crrt_core::map::GridMap;
/// use crrt_core::pso::PsoConfig;
/// use crrt_core::track::{track, TrackParams, Trajectory};
///
/// // A free 400 × 100 mm map (5 mm cells) and a straight 300 mm trajectory along it.
/// let map = GridMap::new(80, 20, 5.0, [0.0, 0.0], vec![false; 1600]).unwrap();
/// let checker = CollisionChecker::new(&map);
/// let traj = Trajectory::from_polyline(&[v2(50.0, 50.0), v2(350.0, 50.0)]).unwrap();
/// let robot = Robot { sections: 2, ..Robot::default() };
/// let params = TrackParams {
///     feed_step: 50.0,
///     pso: PsoConfig { particles: 10, iterations: 20, ..PsoConfig::default() },
///     ..TrackParams::default()
/// };
/// let result = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
/// assert_eq!(result.steps.len(), 7); // s = 0, 50, …, 300
/// let last = result.steps.last().unwrap();
/// assert_eq!(last.s, 300.0);
/// assert!(last.e_tip < 1e-6 && last.bend.iter().all(|b| b.abs() < 1e-6));
/// assert_eq!(result.summary.colliding_steps, 0);
/// ```
pub fn track(
    traj: &Trajectory,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    progress: &dyn Fn(usize, usize) -> bool,
) -> Result<TrackResult> {
    params.validate()?;
    robot.validate()?;
    let stations = stations(traj, params.feed_step)?;
    if !params.parallel || rayon::current_thread_index().is_some() {
        return run(traj, checker, robot, params, &stations, progress);
    }
    // Called from outside the thread pool: run the loop on a pool worker, so that each
    // swarm iteration's parallel evaluation forks locally (work stealing between
    // running workers) instead of waking the pool from outside 100 times per step.
    // `progress` stays on the calling thread; the worker reports through a channel and
    // stops at its next step once `progress` has returned false.
    let cancel = AtomicBool::new(false);
    let (sender, receiver) = mpsc::channel::<(usize, usize)>();
    let mut outcome = None;
    rayon::in_place_scope(|scope| {
        let (cancel, outcome) = (&cancel, &mut outcome);
        scope.spawn(move |_| {
            let report = |done, total| {
                // The receiver outlives the loop: a failed send cannot happen.
                let _ = sender.send((done, total));
                !cancel.load(Ordering::Relaxed)
            };
            *outcome = Some(run(traj, checker, robot, params, &stations, &report));
        });
        for (done, total) in receiver {
            if !cancel.load(Ordering::Relaxed) && !progress(done, total) {
                cancel.store(true, Ordering::Relaxed);
            }
        }
    });
    outcome.unwrap_or(Err(CrrtError::Interrupted))
}

/// The tracking loop on the current thread (see [`track`]).
fn run(
    traj: &Trajectory,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    stations: &[f64],
    progress: &dyn Fn(usize, usize) -> bool,
) -> Result<TrackResult> {
    let layout = robot.body_layout()?;
    let total = stations.len();
    if !progress(0, total) {
        return Err(CrrtError::Interrupted);
    }
    let clock = Instant::now();
    let length = robot.length();
    let bounds = vec![(-robot.max_bend, robot.max_bend); robot.sections];
    let mut steps: Vec<TrackStep> = Vec::with_capacity(total);
    let mut evaluations = 0;
    let mut body: Vec<Vec2> = Vec::with_capacity(layout.len());
    for (i, &s_t) in stations.iter().enumerate() {
        let problem = StepProblem::new(&layout, traj, s_t, length, params.lambda);
        let (bend, evals) = solve_step(
            &problem,
            steps.last().map(|p| p.bend.as_slice()),
            traj,
            robot,
            params,
            &bounds,
            i,
        )?;
        evaluations += evals;
        steps.push(finish_step(
            &problem, checker, robot, params, traj, s_t, bend, &layout, &mut body,
        )?);
        if !progress(i + 1, total) {
            return Err(CrrtError::Interrupted);
        }
    }
    let summary = summarise(
        &steps,
        length,
        traj.length(),
        evaluations,
        if params.timings {
            clock.elapsed().as_secs_f64()
        } else {
            0.0
        },
    );
    Ok(TrackResult {
        robot: robot.clone(),
        steps,
        summary,
        params: params.clone(),
    })
}

/// Solves one step: informed starts (previous bends, heading guess), each polished
/// locally, seed the swarm; its best is polished again. Returns the bends and the
/// number of cost evaluations.
fn solve_step(
    problem: &StepProblem<'_>,
    previous: Option<&[f64]>,
    traj: &Trajectory,
    robot: &Robot,
    params: &TrackParams,
    bounds: &[(f64, f64)],
    step: usize,
) -> Result<(Vec<f64>, usize)> {
    let mut evaluations = 0;
    let polish = |x: &mut Vec<f64>, fx: &mut f64| {
        descend(problem, params.lambda, bounds, x, fx)
            + pattern_search(|b| problem.cost(b), bounds, x, fx)
    };
    let mut initial: Vec<Vec<f64>> = Vec::new();
    if params.warm_start {
        initial.extend(previous.map(<[f64]>::to_vec));
        initial.push(problem.heading_guess(traj, robot));
        initial.truncate(params.pso.particles);
        if params.refine {
            for x in &mut initial {
                let mut fx = problem.cost(x);
                evaluations += 1 + descend(problem, params.lambda, bounds, x, &mut fx);
            }
        }
    }
    let config = PsoConfig {
        seed: Rng64::fork(params.seed, step as u64).next_u64(),
        parallel: params.parallel,
        ..params.pso.clone()
    };
    let starts: Vec<&[f64]> = initial.iter().map(Vec::as_slice).collect();
    let swarm = pso::minimize(&config, bounds, &starts, |b| problem.cost(b))?;
    evaluations += swarm.evaluations;
    let mut bend = swarm.best_position;
    let mut cost = swarm.best_cost;
    if params.refine {
        evaluations += polish(&mut bend, &mut cost);
    }
    Ok((bend, evaluations))
}

/// The tip positions of the steps: `start + i·feed` below the end, then the end.
pub(crate) fn stations(traj: &Trajectory, feed: f64) -> Result<Vec<f64>> {
    let intervals = (traj.length() / feed - STEP_SLACK).ceil().max(1.0);
    if intervals >= MAX_STEPS as f64 {
        return Err(CrrtError::param(
            "feed_step",
            format!(
                "{feed} mm gives {intervals:.0} steps along the {:.1} mm trajectory, above \
                 the limit of {MAX_STEPS}",
                traj.length()
            ),
        ));
    }
    let n = intervals as usize;
    let mut s: Vec<f64> = (0..n).map(|i| traj.start() + i as f64 * feed).collect();
    s.push(traj.end());
    Ok(s)
}

/// Builds the step's output from the chosen bends (errors recomputed by the same pure
/// cost function, body points, collision flag, tendon lengths).
#[allow(clippy::too_many_arguments)]
fn finish_step(
    problem: &StepProblem<'_>,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    traj: &Trajectory,
    s_t: f64,
    bend: Vec<f64>,
    layout: &crate::kinematics::BodyLayout,
    body: &mut Vec<Vec2>,
) -> Result<TrackStep> {
    let errors = problem.errors(&bend);
    let base = problem.base();
    let tip = layout.planar_into(base, &bend, body)?.position();
    let start = traj.start() - 1e-9;
    let collision = body.windows(2).enumerate().any(|(k, w)| {
        (params.check_feeder || problem.target_s(k + 1) >= start)
            && !checker.segment_free(w[0], w[1], robot.body_radius)
    });
    let bends: Vec<Bend> = bend.iter().map(|&b| Bend::from_planar(b)).collect();
    Ok(TrackStep {
        s: s_t,
        base: [base.x, base.y, wrap_angle(base.heading)],
        theta: bends.iter().map(|b| b.theta).collect(),
        phi: bends.iter().map(|b| b.phi).collect(),
        tendon_lengths: robot.planar_tendon_lengths(&bend),
        bend,
        tip: [tip.x, tip.y],
        e_path: errors.e_path,
        e_tip: errors.e_tip,
        cost: errors.cost,
        collision,
        body: params
            .include_body
            .then(|| body.iter().map(|p| [p.x, p.y]).collect()),
    })
}

fn summarise(
    steps: &[TrackStep],
    robot_length: f64,
    trajectory_length: f64,
    evaluations: usize,
    time_s: f64,
) -> TrackSummary {
    let n = steps.len().max(1) as f64;
    let max = |f: fn(&TrackStep) -> f64| steps.iter().map(f).fold(0.0, f64::max);
    let mean = |f: fn(&TrackStep) -> f64| steps.iter().map(f).sum::<f64>() / n;
    let max_e_path_mm = max(|s| s.e_path);
    let max_e_tip_mm = max(|s| s.e_tip);
    TrackSummary {
        max_e_path_mm,
        max_e_tip_mm,
        mean_e_path_mm: mean(|s| s.e_path),
        mean_e_tip_mm: mean(|s| s.e_tip),
        max_e_path_pct: 100.0 * max_e_path_mm / robot_length,
        max_e_tip_pct: 100.0 * max_e_tip_mm / robot_length,
        colliding_steps: steps.iter().filter(|s| s.collision).count(),
        steps: steps.len(),
        robot_length_mm: robot_length,
        trajectory_length_mm: trajectory_length,
        evaluations,
        time_s,
    }
}
