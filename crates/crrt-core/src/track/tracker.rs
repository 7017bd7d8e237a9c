//! The follow-the-leader loop: one swarm per feed step.

use std::time::Instant;

use rayon::prelude::*;

use super::cost::StepProblem;
use super::fit::descend;
use super::params::{MAX_STEPS, TrackParams};
use super::result::{TrackResult, TrackStep, TrackSummary};
use super::trajectory::Trajectory;
use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::geom::Vec2;
use crate::kinematics::{Bend, BodyLayout, Robot, wrap_angle};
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
///   `E_path = √(mean_k |P_k − Q_k|²)` over all body points and `E_tip = |P_tip − Q(s_t)|`.
///   Pass 1 solves every step independently: [`pso::minimize`] seeded from `(seed, i)`,
///   warm-started (optionally) from the bends read off the trajectory (each section's
///   heading change over its target span), its best polished (optionally) by a local
///   descent that never raises F (Gauss–Newton steps on a majorising weighted
///   least-squares problem). Pass 2 walks the steps in order and replaces a step's
///   bends by the previous step's, descended locally, when those are better
///   (follow-the-leader continuity, with `warm_start`).
/// - The collision flag is exact: a capsule of `body_radius` between each pair of
///   consecutive body points is tested with
///   [`CollisionChecker::segment_free`] (obstacles and the map border), except the
///   capsules entirely on the feeder line unless `check_feeder` is set.
/// - Deterministic: the same inputs give the same result, bit for bit, for any rayon
///   thread count and with `parallel` on or off (only `summary.time_s` varies; it is 0
///   with `timings` off). With `parallel`, pass 1 runs the steps' swarms concurrently
///   on the rayon pool (one swarm per task; a swarm's 40 evaluations per iteration are
///   too fine-grained to share out).
/// - Planar only: the robot bends in the map plane (3D postures are out of scope).
/// - `progress(done, total)` is called on the calling thread with `(0, total)` first,
///   then as pass-1 steps complete (after every step serially, after every chunk of
///   `4 × threads` steps in parallel); returning false stops the run with
///   [`CrrtError::Interrupted`].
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
    let layout = robot.body_layout()?;
    let stations = stations(traj, params.feed_step)?;
    let total = stations.len();
    if !progress(0, total) {
        return Err(CrrtError::Interrupted);
    }
    let clock = Instant::now();
    let ctx = Context {
        traj,
        checker,
        robot,
        params,
        bounds: vec![(-robot.max_bend, robot.max_bend); robot.sections],
        layout,
    };

    // Pass 1: one independent swarm per step, in parallel across steps. Chunks only
    // pace the progress reports; every step's result is independent of them.
    let chunk = if params.parallel {
        PROGRESS_CHUNK_PER_THREAD * rayon::current_num_threads()
    } else {
        1
    };
    let mut solved: Vec<Solved> = Vec::with_capacity(total);
    let mut lo = 0;
    while lo < total {
        let hi = (lo + chunk).min(total);
        let swarm = |i: usize| ctx.swarm(i, &ctx.problem(stations[i]));
        if params.parallel {
            let part: Result<Vec<Solved>> = (lo..hi).into_par_iter().map(swarm).collect();
            solved.extend(part?);
        } else {
            for i in lo..hi {
                solved.push(swarm(i)?);
            }
        }
        lo = hi;
        if !progress(lo, total) {
            return Err(CrrtError::Interrupted);
        }
    }

    // Pass 2, in step order: the previous step's posture, descended locally, replaces
    // the swarm's if it is better (follow-the-leader continuity).
    let mut evaluations = solved.iter().map(|s| s.evaluations).sum();
    let mut steps: Vec<TrackStep> = Vec::with_capacity(total);
    let mut body: Vec<Vec2> = Vec::with_capacity(ctx.layout.len());
    for (i, (&s_t, mut best)) in stations.iter().zip(solved).enumerate() {
        let problem = ctx.problem(s_t);
        if let (true, Some(prev)) = (params.warm_start && i > 0, steps.last()) {
            let mut x = prev.bend.clone();
            let mut fx = problem.cost(&x);
            evaluations += 1;
            if params.refine {
                evaluations += descend(&problem, params.lambda, &ctx.bounds, &mut x, &mut fx);
            }
            if fx < best.cost {
                best.bend = x;
            }
        }
        steps.push(ctx.finish(&problem, s_t, best.bend, &mut body)?);
    }
    let summary = summarise(
        &steps,
        robot.length(),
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

/// Pass-1 steps per rayon thread between two progress reports.
const PROGRESS_CHUNK_PER_THREAD: usize = 4;

/// A step's swarm outcome.
struct Solved {
    bend: Vec<f64>,
    cost: f64,
    evaluations: usize,
}

/// Everything a step needs, shared read-only by the pass-1 workers.
struct Context<'a> {
    traj: &'a Trajectory,
    checker: &'a CollisionChecker,
    robot: &'a Robot,
    params: &'a TrackParams,
    bounds: Vec<(f64, f64)>,
    layout: BodyLayout,
}

impl Context<'_> {
    fn problem(&self, s_t: f64) -> StepProblem<'_> {
        StepProblem::new(
            &self.layout,
            self.traj,
            s_t,
            self.robot.length(),
            self.params.lambda,
        )
    }

    /// Pass 1 of step `step`: the heading guess (descended locally with `refine`)
    /// seeds a serial swarm seeded from `(seed, step)`, whose best is descended again.
    fn swarm(&self, step: usize, problem: &StepProblem<'_>) -> Result<Solved> {
        let params = self.params;
        let mut evaluations = 0;
        let mut initial = Vec::new();
        if params.warm_start {
            let mut guess = problem.heading_guess(self.traj, self.robot);
            if params.refine {
                let mut fx = problem.cost(&guess);
                evaluations +=
                    1 + descend(problem, params.lambda, &self.bounds, &mut guess, &mut fx);
            }
            initial.push(guess);
        }
        let config = PsoConfig {
            seed: Rng64::fork(params.seed, step as u64).next_u64(),
            parallel: false,
            ..params.pso.clone()
        };
        let starts: Vec<&[f64]> = initial.iter().map(Vec::as_slice).collect();
        let swarm = pso::minimize(&config, &self.bounds, &starts, |b| problem.cost(b))?;
        evaluations += swarm.evaluations;
        let mut bend = swarm.best_position;
        let mut cost = swarm.best_cost;
        if params.refine {
            evaluations += descend(problem, params.lambda, &self.bounds, &mut bend, &mut cost);
        }
        Ok(Solved {
            bend,
            cost,
            evaluations,
        })
    }

    /// The step's output from the chosen bends (errors recomputed by the same pure cost
    /// function, body points, collision flag, tendon lengths).
    fn finish(
        &self,
        problem: &StepProblem<'_>,
        s_t: f64,
        bend: Vec<f64>,
        body: &mut Vec<Vec2>,
    ) -> Result<TrackStep> {
        let (robot, params) = (self.robot, self.params);
        let errors = problem.errors(&bend);
        let base = problem.base();
        let tip = self.layout.planar_into(base, &bend, body)?.position();
        let start = self.traj.start() - 1e-9;
        let collision = body.windows(2).enumerate().any(|(k, w)| {
            (params.check_feeder || problem.target_s(k + 1) >= start)
                && !self.checker.segment_free(w[0], w[1], robot.body_radius)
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
