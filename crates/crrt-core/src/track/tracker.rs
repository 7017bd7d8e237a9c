//! The follow-the-leader loop: one swarm per feed step.

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use rayon::prelude::*;

use super::aware::Aware;
use super::cost::StepProblem;
use super::fit::descend;
use super::params::{MAX_STEPS, TrackParams};
use super::repair::{Clearance, SAFETY, repair};
use super::result::{CONTACT_TOLERANCE_MM, Contact, TrackResult, TrackStep, TrackSummary};
use super::trajectory::Trajectory;
use crate::collision::{CollisionChecker, DistanceGrid};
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
/// - The bends β ∈ [−θmax, θmax]ⁿ minimize `F = E_path + λ·E_tip` with
///   `E_path = √(mean_k |P_k − Q_k|²)` over all body points and `E_tip = |P_tip − Q(s_t)|`.
///   Pass 1 solves every step independently: [`pso::minimize`] seeded from `(seed, i)`,
///   warm-started (optionally) from the bends read off the trajectory (each section's
///   heading change over its target span), its best polished (optionally) by a local
///   descent that never raises F (Gauss–Newton steps on a majorising weighted
///   least-squares problem). Pass 2 walks the steps in order and replaces a step's
///   bends by the previous step's final bends, descended locally, when those are
///   better by more than a nanometre (follow-the-leader continuity, with
///   `warm_start`).
/// - With `repair`, a step whose posture touches is descended locally on F plus a
///   penalty on its penetration; a step still touching is solved again by an
///   obstacle-aware swarm (seeded from `(seed, steps·(1 + round) + i)`) on that
///   penalised objective, from its own and its nearest clear neighbours' postures,
///   and where its best gives nothing, descended locally again from each of those
///   neighbours' postures. A new posture is kept only if the exact check finds it
///   clear and each error stays within one body radius of the touching posture's or
///   within `repair_bound_pct` of ℓ.
/// - The collision flag is exact: a capsule of `body_radius` between each pair of
///   consecutive body points is tested with
///   [`CollisionChecker::segment_free`] (obstacles and the map border), except the
///   body on the feeder line unless `check_feeder` is set: capsules whose far end
///   targets the trajectory's start or a point before it are tested against islands
///   only (obstacles that do not reach the map's border, [`feeder_part`]), and one
///   that straddles the start is tested in full from the start on ([`checked_part`]).
/// - Deterministic: the same inputs give the same result, bit for bit, for any rayon
///   thread count and with `parallel` on or off (only `summary.time_s` varies; it is 0
///   with `timings` off). With `parallel`, the steps' swarms run concurrently on the
///   rayon pool (one swarm per task; a swarm's 40 evaluations per iteration are too
///   fine-grained to share out), and so do pass 2's descents from the swarms' bends
///   and the collision checks; only a descent from a carried-forward posture waits
///   for its predecessor.
/// - Planar only: the robot bends in the map plane (3D postures are out of scope).
/// - `progress(done, total)` is called on the calling thread with `(0, total)` first,
///   then after every step's swarm completes (in parallel too; called from inside a
///   rayon pool, only once more at the end); returning false stops the run with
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
    run(traj, checker, robot, params, progress, None)
}

/// A cheaper [`track`] that predicts its verdict, for screening candidate curves (the
/// whole-body safety rounds of [`crate::safety`]; a result to report comes from
/// [`track`]). It differs from [`track`] in three ways:
/// - no pass-1 swarm: each step's posture is the heading guess, descended locally
///   (with `warm_start`; without it the swarm runs as in [`track`]), and no posture is
///   carried forward from the step before;
/// - no repair when more than [`SCREEN_REPAIR_MAX_STEPS`] steps touch before it;
/// - no obstacle-aware swarm when more than [`SCREEN_AWARE_MAX_STEPS`] steps still
///   touch after the repair.
///
/// Where the swarm does not improve on the warm start (the usual case, see
/// [`TrackSummary::swarm_improved_steps`]) the postures are close to [`track`]'s; on
/// the three sets of `crrt bench safety` its safe verdict was [`track`]'s on every
/// round tracked in full where that was checked (BENCHMARKS.md, "Whole-body safety"). The result's `params` are `params` as given.
pub fn screen(
    traj: &Trajectory,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    progress: &dyn Fn(usize, usize) -> bool,
) -> Result<TrackResult> {
    run(traj, checker, robot, params, progress, Some(Budget::SCREEN))
}

/// How much a [`screen`] spends on each step: the iterations of its local descents of
/// F (the repair's descent keeps its own), whether the obstacle-aware swarm runs at
/// all, and when the repair may stop. The shaping's objective screens with a lighter
/// one than [`Budget::SCREEN`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Budget {
    /// Most iterations of each local descent of F.
    pub descent_iterations: usize,
    /// Run the obstacle-aware swarm (up to [`SCREEN_AWARE_MAX_STEPS`] steps).
    pub aware: bool,
    /// Without the obstacle-aware swarm: repair the touching steps one at a time,
    /// deepest first, and stop once the penetrations of the steps repaired so far
    /// (`penetration_mm`, each final) sum to at least this. The steps left unrepaired
    /// keep their penetration, so the result's summed penetration is then at least
    /// the cap (and nothing else about it is the uncapped screen's); below the cap the
    /// result is the uncapped screen's, bit for bit. For an objective that only needs
    /// to know it is no better than a bound ([`crate::pso::minimize_capped`]).
    pub depth_cap: Option<f64>,
}

impl Budget {
    /// [`screen`]'s budget.
    pub const SCREEN: Budget = Budget {
        descent_iterations: super::fit::MAX_ITERATIONS,
        aware: true,
        depth_cap: None,
    };
}

/// [`screen`] with another [`Budget`].
pub(crate) fn screen_with(
    traj: &Trajectory,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    budget: Budget,
) -> Result<TrackResult> {
    run(traj, checker, robot, params, &|_, _| true, Some(budget))
}

/// [`track`], or with a budget a [`screen`].
fn run(
    traj: &Trajectory,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
    progress: &dyn Fn(usize, usize) -> bool,
    budget: Option<Budget>,
) -> Result<TrackResult> {
    let screening = budget.is_some();
    let descent_iterations = budget.map_or(super::fit::MAX_ITERATIONS, |b| b.descent_iterations);
    params.validate()?;
    let layout = robot.body_layout()?;
    let stations = stations(traj, params.feed_step)?;
    let total = stations.len();
    check_body_storage(total, layout.len(), params.include_body)?;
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
        swarm: !(screening && params.warm_start),
        descent_iterations,
    };

    let problems = Problems::new(&ctx, &stations);

    // Pass 1: one independent swarm per step, in parallel across steps.
    let solved = if params.parallel {
        solve_parallel(&ctx, &stations, &problems, progress)?
    } else {
        let mut solved = Vec::with_capacity(total);
        for i in 0..total {
            solved.push(ctx.swarm(i, &problems.get(i))?);
            if !progress(i + 1, total) {
                return Err(CrrtError::Interrupted);
            }
        }
        solved
    };
    let mut evaluations: usize = solved.iter().map(|s| s.evaluations).sum();
    let improved: Vec<bool> = solved.iter().map(|s| s.swarm_improved).collect();
    let mut swarm_improved_steps = improved.iter().filter(|&&b| b).count();

    // Pass 2: follow-the-leader continuity. Step i's candidate is the previous step's
    // final posture, descended locally on step i's problem; it replaces the swarm's
    // when better by more than CARRY_GAIN. The candidates from the swarms' postures
    // are computed up front (in parallel); only a step whose predecessor took its
    // candidate needs one from that candidate, computed in order.
    let mut bends: Vec<Vec<f64>> = Vec::with_capacity(total);
    if params.warm_start && total > 1 && !screening {
        let carry = |i: usize, from: &[f64]| ctx.carry(&problems.get(i), from);
        let ahead: Vec<Solved> = ctx.map_steps(1..total, |i| carry(i, &solved[i - 1].bend));
        evaluations += ahead.iter().map(|c| c.evaluations).sum::<usize>();
        // Step i's candidate from the swarm's posture at i − 1 is the (i − 1)-th.
        let mut ahead = ahead.into_iter();
        let mut previous_carried = false;
        for (i, best) in solved.into_iter().enumerate() {
            let from_swarm = if i > 0 { ahead.next() } else { None };
            let candidate = match (i, previous_carried) {
                (0, _) => None,
                (_, false) => from_swarm,
                (_, true) => {
                    let c = carry(i, &bends[i - 1]);
                    evaluations += c.evaluations;
                    Some(c)
                }
            };
            previous_carried = candidate
                .as_ref()
                .is_some_and(|c| c.cost + CARRY_GAIN < best.cost);
            bends.push(match candidate {
                Some(c) if previous_carried => c.bend,
                _ => best.bend,
            });
        }
    } else {
        bends.extend(solved.into_iter().map(|s| s.bend));
    }

    // The outputs (body points, collision flags, tendon lengths), in parallel.
    let finish = |i: usize, bend: Vec<f64>| {
        let mut body = Vec::with_capacity(ctx.layout.len());
        ctx.finish(&problems.get(i), stations[i], bend, &mut body)
    };
    let mut steps: Vec<TrackStep> = ctx
        .map_steps(0..total, |i| finish(i, bends[i].clone()))
        .into_iter()
        .collect::<Result<_>>()?;

    // Repair: colliding steps descended on F plus a penetration penalty, kept when
    // the exact check then finds them free and they still follow the path (neither
    // error grows by more than the body radius, or each stays within the bound).
    let touching = |steps: &[TrackStep]| steps.iter().filter(|s| s.collision).count();
    if params.repair && !(screening && touching(&steps) > SCREEN_REPAIR_MAX_STEPS) {
        let mut colliding: Vec<usize> = (0..total).filter(|&i| steps[i].collision).collect();
        let repair_one = |i: usize, bend: &[f64]| {
            let (bend, evals) = ctx.repair(&problems.get(i), bend);
            (bend.map(|b| finish(i, b)).transpose(), evals)
        };
        // Keeps a repaired step where it is better; returns the step's penetration.
        let apply = |steps: &mut [TrackStep],
                     evaluations: &mut usize,
                     i: usize,
                     (step, evals): (Result<Option<TrackStep>>, usize)| {
            *evaluations += evals;
            if let Some(step) = step? {
                *evaluations += 1;
                if ctx.keeps(&step, &steps[i]) {
                    steps[i] = step;
                }
            }
            Ok::<_, CrrtError>(steps[i].penetration_mm.max(0.0))
        };
        match budget.and_then(|b| b.depth_cap.filter(|_| !b.aware)) {
            Some(cap) => {
                // Deepest first: those most likely to stay touching reach the cap soonest.
                colliding
                    .sort_by(|&a, &b| steps[b].penetration_mm.total_cmp(&steps[a].penetration_mm));
                let mut depth = 0.0;
                for i in colliding {
                    let out = repair_one(i, &steps[i].bend);
                    depth += apply(&mut steps, &mut evaluations, i, out)?;
                    if depth >= cap {
                        break;
                    }
                }
            }
            None => {
                let repaired = ctx.map_steps(0..colliding.len(), |c| {
                    let i = colliding[c];
                    repair_one(i, &steps[i].bend)
                });
                for (c, out) in repaired.into_iter().enumerate() {
                    apply(&mut steps, &mut evaluations, colliding[c], out)?;
                }
            }
        }
        // Steps still touching: the obstacle-aware swarm, from the ends of each run of
        // touching steps inwards. Round 0 tries the touching steps next to a clear
        // one; a later round only those next to a step the round before cleared.
        let mut cleared = vec![false; total];
        let aware_rounds = match budget {
            Some(b) if !b.aware || touching(&steps) > SCREEN_AWARE_MAX_STEPS => 0,
            _ => AWARE_ROUNDS,
        };
        for round in 0..aware_rounds {
            let next_to = |i: usize, flag: &dyn Fn(usize) -> bool| {
                (i > 0 && flag(i - 1)) || (i + 1 < total && flag(i + 1))
            };
            let retry = |i: usize| {
                steps[i].collision
                    && if round == 0 {
                        next_to(i, &|j| !steps[j].collision)
                    } else {
                        next_to(i, &|j| cleared[j])
                    }
            };
            let colliding: Vec<usize> = (0..total).filter(|&i| retry(i)).collect();
            if colliding.is_empty() {
                break;
            }
            let grid = checker.distance_grid();
            let tried = ctx.map_steps(0..colliding.len(), |c| {
                let i = colliding[c];
                let problem = problems.get(i);
                let starts = neighbour_starts(&steps, i);
                let stream = (AWARE_STREAM + round as u64) * total as u64 + i as u64;
                let (bend, evals) = ctx.aware(grid, stream, &problem, &starts, &steps[i]);
                (
                    i,
                    bend.and_then(|b| b.map(|b| finish(i, b)).transpose()),
                    evals,
                )
            });
            cleared.fill(false);
            for (i, step, evals) in tried {
                evaluations += evals;
                if let Some(step) = step? {
                    evaluations += 1;
                    if ctx.keeps(&step, &steps[i]) {
                        steps[i] = step;
                        cleared[i] = true;
                        // The obstacle-aware swarm decided this posture (its seed and
                        // size matter), unless pass 1's swarm had already counted it.
                        if !improved[i] {
                            swarm_improved_steps += 1;
                        }
                    }
                }
            }
        }
    }
    let mut summary = summarise(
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
    summary.swarm_improved_steps = Some(swarm_improved_steps);
    Ok(TrackResult {
        map: None,
        robot: robot.clone(),
        steps,
        summary,
        params: params.clone(),
    })
}

/// Most touching steps before the repair with which [`screen`] still repairs (more:
/// the track is reported unrepaired, touching).
pub const SCREEN_REPAIR_MAX_STEPS: usize = 50;

/// Most touching steps after the repair with which [`screen`] still runs the
/// obstacle-aware swarm (it clears the ends of runs of touching steps, a few steps).
pub const SCREEN_AWARE_MAX_STEPS: usize = 10;

/// Most rounds of the obstacle-aware swarm over the steps that still touch, each one
/// step further into the runs of touching steps (a round that clears none ends them).
const AWARE_ROUNDS: usize = 8;

/// Starts of a touching step's obstacle-aware swarm: its own posture, then the bends
/// of the nearest clear steps before and after it.
fn neighbour_starts(steps: &[TrackStep], i: usize) -> Vec<Vec<f64>> {
    let mut starts = vec![steps[i].bend.clone()];
    if let Some(before) = steps[..i].iter().rev().find(|s| !s.collision) {
        starts.push(before.bend.clone());
    }
    if let Some(after) = steps[i + 1..].iter().find(|s| !s.collision) {
        starts.push(after.bend.clone());
    }
    starts
}

/// First seed stream of the obstacle-aware swarms (round r, step i use stream
/// `(AWARE_STREAM + r)·steps + i`; pass 1's swarms use streams `0..steps`).
const AWARE_STREAM: u64 = 1;

/// Slack (mm) of the screen before an obstacle-aware swarm's best is descended
/// exactly (see [`Context::aware`]).
const SCREEN_SLACK: f64 = 2.0;

/// How much lower (mm) the carried-forward posture's cost must be to replace the
/// swarm's: a nanometre, so round-off differences do not chain steps together.
const CARRY_GAIN: f64 = 1e-6 * 1e-3;

/// Solves pass 1 on the rayon pool while the calling thread reports progress as steps
/// complete (and stops the remaining steps once `progress` returns false). Called from
/// inside a rayon pool, the steps run on that pool directly and progress is reported
/// at the end only (blocking a pool thread on the reports could deadlock it).
fn solve_parallel(
    ctx: &Context<'_>,
    stations: &[f64],
    problems: &Problems<'_, '_>,
    progress: &dyn Fn(usize, usize) -> bool,
) -> Result<Vec<Solved>> {
    let total = stations.len();
    let solve = |i: usize| ctx.swarm(i, &problems.get(i));
    if rayon::current_thread_index().is_some() {
        let solved = (0..total)
            .into_par_iter()
            .map(solve)
            .collect::<Result<Vec<_>>>()?;
        return if progress(total, total) {
            Ok(solved)
        } else {
            Err(CrrtError::Interrupted)
        };
    }
    let stop = AtomicBool::new(false);
    let (done_tx, done_rx) = mpsc::channel::<()>();
    std::thread::scope(|scope| {
        let stop = &stop;
        let worker = scope.spawn(move || {
            (0..total)
                .into_par_iter()
                .map_with(done_tx, |done, i| {
                    if stop.load(Ordering::Relaxed) {
                        return Err(CrrtError::Interrupted);
                    }
                    let solved = solve(i);
                    // The receiver outlives every sender.
                    let _ = done.send(());
                    solved
                })
                .collect::<Result<Vec<_>>>()
        });
        let mut done = 0;
        for () in done_rx {
            done += 1;
            if !stop.load(Ordering::Relaxed) && !progress(done, total) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        let solved = worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        if stop.load(Ordering::Relaxed) {
            Err(CrrtError::Interrupted)
        } else {
            solved
        }
    })
}

/// Most body points whose targets [`Problems`] keeps for a whole run (32 MB): longer
/// runs compute each step's problem where it is needed.
const CACHED_TARGETS: usize = 2_000_000;

/// Every step's problem (its targets), computed once for a run that is not too long
/// ([`CACHED_TARGETS`]) and shared by the passes, which would each compute it again
/// (pass 1, pass 2, the outputs, the repair): the same problem either way.
struct Problems<'a, 'c> {
    ctx: &'a Context<'c>,
    stations: &'a [f64],
    kept: Vec<StepProblem<'a>>,
}

impl<'a, 'c> Problems<'a, 'c> {
    fn new(ctx: &'a Context<'c>, stations: &'a [f64]) -> Self {
        let points = stations.len().saturating_mul(ctx.layout.len());
        let kept = if points <= CACHED_TARGETS {
            ctx.map_steps(0..stations.len(), |i| ctx.problem(stations[i]))
        } else {
            Vec::new()
        };
        Problems {
            ctx,
            stations,
            kept,
        }
    }

    /// Step `i`'s problem: the kept one, else computed here.
    fn get(&self, i: usize) -> Cow<'_, StepProblem<'a>> {
        match self.kept.get(i) {
            Some(p) => Cow::Borrowed(p),
            None => Cow::Owned(self.ctx.problem(self.stations[i])),
        }
    }
}

/// A step's swarm (or carried-forward) outcome.
struct Solved {
    bend: Vec<f64>,
    cost: f64,
    evaluations: usize,
    /// Whether the swarm found a better posture than its warm start (always with no
    /// warm start; never for carried postures).
    swarm_improved: bool,
}

/// Everything a step needs, shared read-only by the pass-1 workers.
struct Context<'a> {
    traj: &'a Trajectory,
    checker: &'a CollisionChecker,
    robot: &'a Robot,
    params: &'a TrackParams,
    bounds: Vec<(f64, f64)>,
    layout: BodyLayout,
    /// Run pass 1's swarm (false: the descended heading guess only, see [`screen`]).
    swarm: bool,
    /// Most iterations of each local descent of F.
    descent_iterations: usize,
}

impl Context<'_> {
    /// `f` of every step in `range`, in order: on the rayon pool with `parallel`.
    fn map_steps<T: Send>(
        &self,
        range: std::ops::Range<usize>,
        f: impl Fn(usize) -> T + Sync + Send,
    ) -> Vec<T> {
        if self.params.parallel {
            range.into_par_iter().map(f).collect()
        } else {
            range.map(f).collect()
        }
    }

    /// The posture `from` (another step's bends), descended locally on `problem` with
    /// `refine`.
    fn carry(&self, problem: &StepProblem<'_>, from: &[f64]) -> Solved {
        let mut bend = from.to_vec();
        let mut cost = problem.cost(&bend);
        let mut evaluations = 1;
        if self.params.refine {
            evaluations += descend(
                problem,
                self.params.lambda,
                &self.bounds,
                &mut bend,
                &mut cost,
                self.descent_iterations,
            );
        }
        Solved {
            bend,
            cost,
            evaluations,
            swarm_improved: false,
        }
    }

    /// The repair of a colliding posture (see [`repair`]): the new bends if every body
    /// point off the feeder line (or every point, with `check_feeder`) clears the body
    /// radius plus [`SAFETY`], and the evaluations made.
    fn repair(&self, problem: &StepProblem<'_>, bend: &[f64]) -> (Option<Vec<f64>>, usize) {
        let clear = Clearance::new(
            self.checker,
            self.robot.body_radius,
            self.first_checked(problem),
            problem.targets(),
        );
        repair(problem, self.params.lambda, &self.bounds, &clear, bend)
    }

    /// Whether a repaired posture `new` replaces the touching `was`: the exact check
    /// finds it clear and it still follows the path (neither error grows by more than
    /// the body radius, or each stays within `repair_bound_pct` of ℓ).
    fn keeps(&self, new: &TrackStep, was: &TrackStep) -> bool {
        !new.collision && self.follows(new.e_path, new.e_tip, was)
    }

    /// Whether errors `e_path` and `e_tip` still follow the path as [`Context::keeps`]
    /// asks of a posture replacing `was`.
    fn follows(&self, e_path: f64, e_tip: f64, was: &TrackStep) -> bool {
        let slack = self.robot.body_radius;
        let bound = self.params.repair_bound_pct / 100.0 * self.robot.length();
        let within = |new: f64, was: f64| new <= was + slack || new <= bound;
        within(e_path, was.e_path) && within(e_tip, was.e_tip)
    }

    /// Index of the first body point the repair and the obstacle-aware swarm keep
    /// clear: the first off the feeder line (targeting the trajectory's start or a
    /// point after it, as [`checked_part`] tests the capsules from the start on), or 0
    /// with `check_feeder`.
    fn first_checked(&self, problem: &StepProblem<'_>) -> usize {
        if self.params.check_feeder {
            return 0;
        }
        let start = self.traj.start() - 1e-9;
        (0..problem.points())
            .find(|&k| problem.target_s(k) >= start)
            .unwrap_or(problem.points())
    }

    /// The obstacle-aware swarm of a touching step (the tracking swarm's settings,
    /// seeded from the run's seed and seed stream `stream`), started from `starts`
    /// (the step's posture, then its clear neighbours', [`neighbour_starts`]) and the
    /// heading guess, its best polished by the exact [`repair`] descent; where that
    /// gives nothing [`Context::keeps`] could keep, the same descent from each
    /// neighbour's posture. Returns the first bends that clear the body radius plus
    /// [`SAFETY`] by that descent's test with errors within `keeps`'s bounds against
    /// `was`, and the evaluations made. The swarm's best is not descended when it
    /// penetrates the body radius by more than [`SCREEN_SLACK`] plus a cell on the
    /// grid, or its errors leave those bounds by more than [`SCREEN_SLACK`].
    fn aware(
        &self,
        grid: &DistanceGrid,
        stream: u64,
        problem: &StepProblem<'_>,
        starts: &[Vec<f64>],
        was: &TrackStep,
    ) -> (Result<Option<Vec<f64>>>, usize) {
        let target = self.robot.body_radius + SAFETY + grid.resolution();
        let aware = Aware {
            grid,
            target,
            radius: self.robot.body_radius,
            first: self.first_checked(problem),
        };
        let mut from: Vec<&[f64]> = starts.iter().map(Vec::as_slice).collect();
        let guess = problem.heading_guess(self.traj, self.robot);
        from.push(&guess);
        let config = PsoConfig {
            seed: Rng64::fork(self.params.seed, stream).next_u64(),
            parallel: false,
            ..self.params.pso.clone()
        };
        let swarm = match aware.minimize(problem, &config, &self.bounds, &from) {
            Ok(swarm) => swarm,
            Err(e) => return (Err(e), 0),
        };
        // The exact descent is costly: only for a best that is nearly clear on the grid
        // and whose errors the rule could keep (with a little room for the descent).
        let e = problem.errors(&swarm.best_position);
        let room = self.robot.body_radius + SCREEN_SLACK;
        let bound = self.params.repair_bound_pct / 100.0 * self.robot.length() + SCREEN_SLACK;
        let within = |new: f64, was: f64| new <= was + room || new <= bound;
        let depth = aware.depth(problem, &swarm.best_position);
        let mut evaluations = swarm.evaluations + 1;
        let screened = within(e.e_path, was.e_path) && within(e.e_tip, was.e_tip);
        let mut tries = Vec::with_capacity(starts.len());
        if screened && depth <= SCREEN_SLACK + grid.resolution() {
            tries.push(swarm.best_position.as_slice());
        }
        // Then the descent from the neighbours' postures (the swarm started from them
        // but its penalty, a cell beyond the descent's, may have led it elsewhere): a
        // clear posture with larger errors may lie next to the one the step had.
        tries.extend(starts.iter().skip(1).map(Vec::as_slice));
        for x in tries {
            let (bend, evals) = self.repair(problem, x);
            evaluations += evals;
            if let Some(bend) = bend {
                let e = problem.errors(&bend);
                if self.follows(e.e_path, e.e_tip, was) {
                    return (Ok(Some(bend)), evaluations);
                }
            }
        }
        (Ok(None), evaluations)
    }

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
            if !self.swarm {
                // Screening: the guess, within the bounds, descended.
                for (v, &(lo, hi)) in guess.iter_mut().zip(&self.bounds) {
                    *v = v.clamp(lo, hi);
                }
                return Ok(self.carry(problem, &guess));
            }
            if params.refine {
                let mut fx = problem.cost(&guess);
                evaluations += 1 + descend(
                    problem,
                    params.lambda,
                    &self.bounds,
                    &mut guess,
                    &mut fx,
                    self.descent_iterations,
                );
            }
            initial.push(guess);
        }
        let config = PsoConfig {
            seed: Rng64::fork(params.seed, step as u64).next_u64(),
            parallel: false,
            ..params.pso.clone()
        };
        let starts: Vec<&[f64]> = initial.iter().map(Vec::as_slice).collect();
        // Each evaluation stops once it cannot beat its particle's best: the swarm's
        // result is `pso::minimize`'s with `problem.cost`, bit for bit.
        let capped = |b: &[f64], cap: f64| problem.cost_capped(b, cap);
        let swarm = pso::minimize_capped(&config, &self.bounds, &starts, capped, &mut |_, _| true)?;
        evaluations += swarm.evaluations;
        // The swarm keeps its start unless a strictly lower cost turns up (ties go to
        // the start, particle 0), so an unchanged best means no improvement.
        let swarm_improved = initial.first().is_none_or(|start| {
            let clamped = start
                .iter()
                .zip(&self.bounds)
                .map(|(v, &(lo, hi))| v.clamp(lo, hi));
            !clamped.eq(swarm.best_position.iter().copied())
        });
        let mut bend = swarm.best_position;
        let mut cost = swarm.best_cost;
        if params.refine {
            evaluations += descend(
                problem,
                params.lambda,
                &self.bounds,
                &mut bend,
                &mut cost,
                self.descent_iterations,
            );
        }
        Ok(Solved {
            bend,
            cost,
            evaluations,
            swarm_improved,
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
        let base = problem.base();
        let (errors, tip) = problem.errors_into(&bend, body)?;
        let start = params.checked_from(self.traj.start());
        // The checked part of capsule k, and whether it is the whole capsule.
        let part = |k: usize| {
            let (s0, s1) = (problem.target_s(k), problem.target_s(k + 1));
            checked_part(body[k], body[k + 1], s0, s1, start)
        };
        let r = robot.body_radius;
        // The part of capsule k on the feeder line, which keeps clear of islands only
        // (obstacles that do not reach the map's border, [`feeder_part`]).
        let feeder = |k: usize| {
            let (s0, s1) = (problem.target_s(k), problem.target_s(k + 1));
            feeder_part(body[k], body[k + 1], s0, s1, start)
        };
        let pieces = body.len().saturating_sub(1);
        let collision = (0..pieces)
            .filter_map(part)
            .any(|(a, b, _)| !self.checker.segment_free(a, b, r))
            || (0..pieces)
                .filter_map(feeder)
                .any(|(a, b, _)| self.checker.island_clearance(a, b, r) < r);
        // The depth (and where it is) is measured only where the exact test found
        // contact: the first capsule reaching deepest, and its end nearer an obstacle
        // (its far end where the capsule straddles the start; on the feeder line, the
        // end nearer an island, its near end where it straddles the start).
        let (penetration_mm, contact) = if collision {
            let mut deepest: Option<(f64, usize)> = None;
            let mut deeper = |depth: f64, j: usize| {
                if deepest.is_none_or(|(d, _)| depth > d) {
                    deepest = Some((depth, j));
                }
            };
            for k in 0..pieces {
                if let Some((a, b, whole)) = feeder(k) {
                    let depth = r - self.checker.island_clearance(a, b, r);
                    if depth > 0.0 {
                        let island = |p: Vec2| self.checker.island_clearance(p, p, r);
                        let nearer_b = whole && island(body[k + 1]) < island(body[k]);
                        deeper(depth, if nearer_b { k + 1 } else { k });
                    }
                }
                let Some((a, b, whole)) = part(k) else {
                    continue;
                };
                let depth = r - self.checker.segment_clearance(a, b, r);
                let nearer_b = self.checker.clearance(b, r) < self.checker.clearance(a, r);
                deeper(depth, if nearer_b || !whole { k + 1 } else { k });
            }
            match deepest {
                Some((depth, j)) => {
                    let p = body[j];
                    let contact = Contact {
                        point: [p.x, p.y],
                        along_mm: self.layout.d()[j],
                    };
                    (depth.max(0.0), Some(contact))
                }
                None => (0.0, None),
            }
        } else {
            (0.0, None)
        };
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
            penetration_mm,
            contact,
            body: params
                .include_body
                .then(|| body.iter().map(|p| [p.x, p.y]).collect()),
        })
    }
}

/// The part of the body capsule `a`–`b` (its ends targeting arc lengths `s0` ≤ `s1`)
/// that the collision check tests when the body before `start` (the feeder line) is
/// not checked, with whether it is the whole capsule: none if `b` targets a point
/// before `start` (by more than 1e-9 mm), the whole capsule if `a` targets `start` or
/// a point after it, and otherwise the part from the point at the start's fraction of
/// the targets' span to `b` (the disc at `b` where `b` targets the start). The feeder
/// line is the insertion channel, checked against islands only ([`feeder_part`]): a
/// start within a body-point spacing plus the radius of a wall would otherwise "touch"
/// while the body is still in the channel. `start` None checks every capsule.
pub fn checked_part(
    a: Vec2,
    b: Vec2,
    s0: f64,
    s1: f64,
    start: Option<f64>,
) -> Option<(Vec2, Vec2, bool)> {
    match split_at_start(s0, s1, start) {
        Split::Checked => Some((a, b, true)),
        Split::Feeder => None,
        Split::At(t) => Some((a + (b - a) * t, b, false)),
    }
}

/// Where a capsule whose ends target `s0` ≤ `s1` lies against the start (`start`, None:
/// everything is checked): [`checked_part`] and [`feeder_part`] from one test.
enum Split {
    /// From the start on (or everything checked).
    Checked,
    /// Wholly before the start (by more than 1e-9 mm), on the feeder line.
    Feeder,
    /// Straddling the start, at this fraction of the way from `a` to `b`.
    At(f64),
}

fn split_at_start(s0: f64, s1: f64, start: Option<f64>) -> Split {
    let Some(start) = start else {
        return Split::Checked;
    };
    if s1 < start - 1e-9 {
        Split::Feeder
    } else if s0 >= start - 1e-9 {
        Split::Checked
    } else {
        Split::At(((start - s0) / (s1 - s0)).clamp(0.0, 1.0))
    }
}

/// The part of the body capsule `a`–`b` (its ends targeting `s0` ≤ `s1`) on the feeder
/// line before `start`, which [`checked_part`] leaves out, with whether it is the whole
/// capsule: none if `a` targets `start` or a point after it (or `start` is None:
/// everything is checked), the whole capsule if `b` targets a point before `start` (by
/// more than 1e-9 mm), else the part from `a` to the point at the start's fraction of
/// the targets' span. The collision check keeps it clear of islands (obstacles that do
/// not reach the map's border, [`CollisionChecker::island_clearance`]): the robot is fed
/// in from outside along the feeder line, through walls that reach the border, and it
/// cannot lie across an island.
pub fn feeder_part(
    a: Vec2,
    b: Vec2,
    s0: f64,
    s1: f64,
    start: Option<f64>,
) -> Option<(Vec2, Vec2, bool)> {
    match split_at_start(s0, s1, start) {
        Split::Checked => None,
        Split::Feeder => Some((a, b, true)),
        Split::At(t) => Some((a, a + (b - a) * t, false)),
    }
}

/// Most body points a result may store (steps × points per body, with `include_body`).
const MAX_STORED_BODY_POINTS: usize = 20_000_000;

/// Refuses a run whose stored bodies would exceed [`MAX_STORED_BODY_POINTS`].
fn check_body_storage(steps: usize, points: usize, include_body: bool) -> Result<()> {
    let stored = steps.saturating_mul(points);
    if include_body && stored > MAX_STORED_BODY_POINTS {
        return Err(CrrtError::param(
            "include_body",
            format!(
                "{steps} steps of {points} body points each ({stored} points) are above the \
                 limit of {MAX_STORED_BODY_POINTS}: leave the body out, or use a larger \
                 feed_step or spacing"
            ),
        ));
    }
    Ok(())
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
    let colliding_steps = steps.iter().filter(|s| s.collision).count();
    let max_penetration_mm = max(|s| s.penetration_mm);
    TrackSummary {
        max_e_path_mm,
        max_e_tip_mm,
        mean_e_path_mm: mean(|s| s.e_path),
        mean_e_tip_mm: mean(|s| s.e_tip),
        max_e_path_pct: 100.0 * max_e_path_mm / robot_length,
        max_e_tip_pct: 100.0 * max_e_tip_mm / robot_length,
        colliding_steps,
        safe: max_penetration_mm <= CONTACT_TOLERANCE_MM,
        max_penetration_mm,
        steps: steps.len(),
        robot_length_mm: robot_length,
        trajectory_length_mm: trajectory_length,
        evaluations,
        swarm_improved_steps: None,
        time_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;
    use crate::map::GridMap;

    #[test]
    fn kept_problems_equal_those_computed_where_needed() {
        let map = GridMap::new(300, 100, 5.0, [0.0, 0.0], vec![false; 30_000]).unwrap();
        let checker = CollisionChecker::new(&map);
        let traj = Trajectory::from_polyline(&[v2(50.0, 250.0), v2(1450.0, 250.0)]).unwrap();
        let robot = Robot::default();
        let params = TrackParams::default();
        let ctx = Context {
            traj: &traj,
            checker: &checker,
            robot: &robot,
            params: &params,
            bounds: vec![(-robot.max_bend, robot.max_bend); robot.sections],
            layout: robot.body_layout().unwrap(),
            swarm: true,
            descent_iterations: 1,
        };
        let stations = stations(&traj, 100.0).unwrap();
        let kept = Problems::new(&ctx, &stations);
        assert_eq!(kept.kept.len(), stations.len());
        let none = Problems {
            ctx: &ctx,
            stations: &stations,
            kept: Vec::new(),
        };
        for (i, &s_t) in stations.iter().enumerate() {
            let (a, b) = (kept.get(i), none.get(i));
            assert!(matches!((&a, &b), (Cow::Borrowed(_), Cow::Owned(_))));
            assert_eq!(a.targets(), b.targets());
            assert_eq!(a.base(), b.base());
            assert_eq!(a.targets(), ctx.problem(s_t).targets());
        }
    }
}
