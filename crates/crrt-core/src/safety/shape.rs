//! Shaping the curve with the tracker in the loop (beyond the paper; step 12 of the
//! [module docs](super)): where every round and pass leaves the kept track touching or
//! beyond the path-error bound, the kept curve itself is reshaped by what the tracked
//! body does along it.
//!
//! The curve is refitted (least squares) as a clamped cubic B-spline over
//! [`SHAPE_CONTROL_POINTS`] control points, its first and last on the start and the
//! goal, and a seeded particle swarm ([`crate::pso`]) moves the interior control points,
//! each within [`SHAPE_SPREAD_MM`] of its fitted place, to minimise
//!
//! `Σ_steps penetration + 10 · max(0, e_path% − (bound − 0.2)) + 20 · C + K`,
//!
//! the screened track's summed penetrations into the body radius (a [`screen`] on a
//! lighter budget, [`SHAPE_BUDGET`]: the objective only ranks candidates), its
//! path error over a little less than the bound, the curve's own shortfall `C` of
//! clearance (the radius plus 0.5 mm, away from the endpoints) and `K`, 1000 per unit of
//! peak curvature above 0.99 of the limit. The best curve is kept if it keeps the radius
//! clear (the smoother's exact span test), stays within the curvature limit (the exact
//! peak) and its full track ([`track`]) is safe within the bound.
//!
//! The planner and the smoother shape the curve by the map alone; the body, a chain of
//! four constant-curvature sections pinned at the base to the curve's pose, deviates
//! from it most near the base (on the 22 maps of the sixteen bench sets left unsafe
//! before this step, the deepest point of 462 of the 979 touching steps lies in the
//! base section and 272 in the second, and 920 target the curve's first 700 mm, which
//! the base sections sweep while the base enters the map), and no planner cost
//! predicts that. Here the tracker measures it for each candidate curve. The swarm polls the run's cancel hook after each
//! iteration and stops when the objective falls below 0.05, after [`SHAPE_PATIENCE`]
//! iterations without improving it, at iteration [`SHAPE_CHECK_AT`] if it is still above
//! [`SHAPE_KEEP_FRACTION`] of its value after the first, at iteration
//! [`SHAPE_SECOND_CHECK_AT`] if it is still above [`SHAPE_SECOND_KEEP_FRACTION`] of its
//! value at [`SHAPE_CHECK_AT`], or after [`SHAPE_ITERATIONS`]:
//! a deterministic budget of evaluations, the same for any thread count. Each
//! evaluation is told its particle's best so far ([`pso::minimize_capped`]) and its
//! screen stops repairing touching steps once their penetrations alone make the
//! objective no better ([`Budget::depth_cap`](crate::track::Budget)): the search and
//! its result are those of the full objective, in less time.

use nalgebra::{DMatrix, DVector};

use super::*;
use crate::pso::{self, PsoConfig};
use crate::smooth::check::span_free;
use crate::smooth::{BSpline, BsplineCurve, ResultParts, SmoothCurve, TABLE_STEP};
use crate::track::{Budget, screen_with};

/// Control points of the shaped spline (cubic, clamped): 9 polynomial spans, about one
/// per 170 mm on the bench maps' 1.4–1.7 m curves.
pub const SHAPE_CONTROL_POINTS: usize = 12;

/// How far (mm) the swarm may move each interior control point from its fitted place,
/// along each axis.
pub const SHAPE_SPREAD_MM: f64 = 60.0;

/// Particles of the shaping swarm.
pub const SHAPE_PARTICLES: usize = 24;

/// Most swarm iterations in all.
pub const SHAPE_ITERATIONS: usize = 60;

/// Swarm iterations without a better objective that end the search.
pub const SHAPE_PATIENCE: usize = 20;

/// Iteration at which a search that has not brought the objective below
/// [`SHAPE_KEEP_FRACTION`] of its value after the first iteration gives up.
pub const SHAPE_CHECK_AT: usize = 20;

/// See [`SHAPE_CHECK_AT`]. On the 22 maps of the sixteen bench sets this step was
/// measured on, the five it made safe had reached 0 by then or were at 4 and 12 % of
/// their first value (the first reached 0 only at iteration 45); of the rest, those at
/// 40–70 % (map seeds 14, 118, 408) stayed far from 0 through 60 iterations.
pub const SHAPE_KEEP_FRACTION: f64 = 0.3;

/// Iteration at which a search that has not brought the objective below
/// [`SHAPE_SECOND_KEEP_FRACTION`] of its value at [`SHAPE_CHECK_AT`] gives up.
pub const SHAPE_SECOND_CHECK_AT: usize = 40;

/// See [`SHAPE_SECOND_CHECK_AT`]. On the 48 bench sets of BENCHMARKS.md ("Twenty fresh
/// sets, and a second check in the curve shaping", nineteenth session), every search
/// that made its map safe had reached 0.05 by iteration 33 but one (map seed 1801: 39.2
/// at iteration 20, 9.84 at 40, which is 0.25 of it, and 0 at 46); of the 13 that ran
/// all 60 iterations and made nothing safe, 10 were at 0.46–0.96 of their value at 20
/// (ending at 3.3–184) and 3 at 0.11–0.27.
pub const SHAPE_SECOND_KEEP_FRACTION: f64 = 0.4;

/// Objective below which the search stops: the screened track touches by less than the
/// tracker's contact tolerance over a few steps and the curve keeps nearly all its room.
const GOOD_ENOUGH: f64 = 0.05;

/// The objective's screens advance the tip by this many of the job's feed steps (the
/// kept track, by the job's own): half the steps, half the cost of an evaluation, and
/// the body's deviation changes little over 20 mm.
const SHAPE_FEED_FACTOR: f64 = 2.0;

/// What each of the objective's screens spends on a step: local descents of at most 5
/// iterations (the tracker's run 20) and no obstacle-aware swarm (the repair's descent
/// still runs). The objective only has to rank candidate curves; the kept curve's
/// track is the tracker's own, in full. On the 22 maps this step runs on (those the
/// earlier steps leave unsafe on the sixteen bench sets), it made the same five safe
/// as the screen's own budget, with other curves, and the whole run took 2.4–17.5 s
/// (mean 8.5 s) against the twelfth session's 5.3–46.5 s (mean 17.0 s; on one machine
/// in turn, map 601 7.5 s against 30.7 s, map 815 15.3 s against 40.5 s; BENCHMARKS.md,
/// "A cheaper objective for the curve shaping"); without the swarm but 20 iterations it
/// also made the five safe, 13.0 s per run on average; with 2 iterations 601 and 1017
/// stayed unsafe.
const SHAPE_BUDGET: Budget = Budget {
    descent_iterations: 5,
    aware: false,
    depth_cap: None,
};

/// Relative (and absolute, mm) slack of the objective's cap on the screen's summed
/// penetration ([`Objective::cost`]).
const CAP_SLACK: f64 = 1e-9;

/// Points of the kept curve, evenly spaced by arc length, the spline is fitted to.
const FIT_SAMPLES: usize = 200;

/// Clearance (mm) beyond the body radius the objective asks of the curve away from the
/// endpoints (the final check asks the radius, as the smoother does).
const CURVE_ROOM_MM: f64 = 0.5;

/// How far (mm) the shaped curve may come within the body radius in the final exact
/// check: half the tracker's contact tolerance
/// ([`CONTACT_TOLERANCE_MM`]). A start 10 mm from the map's
/// border for a 10 mm body lies exactly at the radius, and the exact span test (which
/// adds its own rounding slack) would refuse every curve leaving it.
const CURVE_TOLERANCE_MM: f64 = 0.5 * CONTACT_TOLERANCE_MM;

/// Path error (% of ℓ) the objective aims below the bound by.
const BOUND_SLACK_PCT: f64 = 0.2;

/// Weight of the path error above the aim (per %).
const PATH_WEIGHT: f64 = 10.0;

/// Weight of the curve's clearance shortfall (per mm, summed over its samples).
const CURVE_WEIGHT: f64 = 20.0;

/// Weight of the peak curvature above [`CURVATURE_AIM`] of the limit (per unit of the
/// limit).
const CURVATURE_WEIGHT: f64 = 1000.0;

/// Fraction of the curvature limit the objective keeps the curve below.
const CURVATURE_AIM: f64 = 0.99;

/// Seed offset of the shaping swarm from the tracker's seed.
const SHAPE_SEED: u64 = 0x5ea9e;

/// The shaping swarm's best objective at the iterations its checks compare.
#[derive(Debug, Default)]
struct Progress {
    first: Option<f64>,
    at_check: Option<f64>,
}

impl Progress {
    /// Records `best` after iteration `i` (from 1, in order); true where the search
    /// gives up there: at [`SHAPE_CHECK_AT`] above [`SHAPE_KEEP_FRACTION`] of its first
    /// value, at [`SHAPE_SECOND_CHECK_AT`] above [`SHAPE_SECOND_KEEP_FRACTION`] of its
    /// value at [`SHAPE_CHECK_AT`].
    fn stalled(&mut self, i: usize, best: f64) -> bool {
        let above = |fraction: f64, of: Option<f64>| of.is_some_and(|v| best > fraction * v);
        if i == 1 {
            self.first = Some(best);
        }
        if i == SHAPE_CHECK_AT {
            self.at_check = Some(best);
            return above(SHAPE_KEEP_FRACTION, self.first);
        }
        i == SHAPE_SECOND_CHECK_AT && above(SHAPE_SECOND_KEEP_FRACTION, self.at_check)
    }
}

/// A reshaped curve whose full track is safe within the bound.
pub(super) struct Shaped {
    pub(super) smooth: SmoothResult,
    pub(super) track: TrackResult,
    /// Largest distance (mm) a control point moved from its fitted place.
    pub(super) moved_mm: f64,
    /// Objective evaluations made.
    pub(super) evaluations: usize,
}

/// The clamped cubic spline basis: `basis[j][i]` is control point i's weight at the
/// j-th of `n` parameters spread evenly over the domain.
fn basis(points: usize, n: usize) -> Vec<Vec<f64>> {
    let unit = |i: usize| {
        let mut ctrl = vec![v2(0.0, 0.0); points];
        ctrl[i] = v2(1.0, 0.0);
        BSpline::clamped_uniform(ctrl, 3)
    };
    let splines: Vec<BSpline> = (0..points).map(unit).collect();
    let (u0, u1) = splines[0].domain();
    (0..n)
        .map(|j| {
            let u = u0 + (u1 - u0) * j as f64 / (n - 1) as f64;
            splines.iter().map(|s| s.eval(u).x).collect()
        })
        .collect()
}

/// Control points of the spline fitted to `traj` (least squares on points evenly
/// spaced by arc length), the first and last set to its ends; `None` if the normal
/// equations are singular.
fn fit(traj: &Trajectory, points: usize) -> Option<Vec<Vec2>> {
    let b = basis(points, FIT_SAMPLES);
    let (s0, len) = (traj.start(), traj.length());
    let targets: Vec<Vec2> = (0..FIT_SAMPLES)
        .map(|j| traj.eval(s0 + len * j as f64 / (FIT_SAMPLES - 1) as f64).0)
        .collect();
    let m = DMatrix::from_fn(FIT_SAMPLES, points, |j, i| b[j][i]);
    let mt = m.transpose();
    let lu = (&mt * &m).lu();
    let solve = |f: fn(&Vec2) -> f64| {
        lu.solve(&(&mt * DVector::from_iterator(FIT_SAMPLES, targets.iter().map(f))))
    };
    let (xs, ys) = (solve(|p| p.x)?, solve(|p| p.y)?);
    let mut ctrl: Vec<Vec2> = (0..points).map(|i| v2(xs[i], ys[i])).collect();
    ctrl[0] = targets[0];
    ctrl[points - 1] = targets[FIT_SAMPLES - 1];
    Some(ctrl)
}

/// The fitted control points moved by `offsets` (x, y per interior point).
fn moved(fitted: &[Vec2], offsets: &[f64]) -> Vec<Vec2> {
    let mut ctrl = fitted.to_vec();
    for (i, c) in ctrl.iter_mut().enumerate().skip(1).take(fitted.len() - 2) {
        *c += v2(offsets[2 * (i - 1)], offsets[2 * (i - 1) + 1]);
    }
    ctrl
}

/// What the objective needs of the job, shared by the swarm's evaluations.
struct Objective<'a> {
    job: &'a Job<'a>,
    robot: Robot,
    params: TrackParams,
    fitted: Vec<Vec2>,
    aim_pct: f64,
}

impl Objective<'_> {
    /// The curve of `ctrl`, its samples every `ds` and their trajectory; `None` if the
    /// samples do not make one.
    fn curve(&self, ctrl: Vec<Vec2>) -> Option<(SmoothCurve, Vec<Vec2>, Trajectory)> {
        let spline = BSpline::clamped_uniform(ctrl, 3);
        let curve = SmoothCurve::Bspline(BsplineCurve::new(spline, TABLE_STEP));
        let points = curve.sample(self.job.smooth.ds);
        let samples: Vec<[f64; 5]> = points
            .iter()
            .map(|p| [p.s, p.pos.x, p.pos.y, p.heading, p.curvature])
            .collect();
        let traj = Trajectory::from_samples(&samples).ok()?;
        Some((curve, points.iter().map(|p| p.pos).collect(), traj))
    }

    /// The objective of the module docs for `offsets`, or a value of at least `cap`
    /// once it is known to be at least `cap` ([`pso::minimize_capped`]): the curve's
    /// terms come first, then the screen stops repairing once its penetrations alone
    /// make up the rest.
    fn cost(&self, offsets: &[f64], cap: f64) -> f64 {
        let Some((curve, points, traj)) = self.curve(moved(&self.fitted, offsets)) else {
            return f64::INFINITY;
        };
        let limit = self.job.smooth.curvature_limit;
        let bend = (curve.peak_curvature() / limit - CURVATURE_AIM).max(0.0) * CURVATURE_WEIGHT;
        let r = self.robot.body_radius;
        let (start, goal) = (self.job.start, self.job.goal);
        // Curve points within two radii of the start or the goal are asked only the
        // radius (an endpoint 10 mm from a wall keeps no more).
        let near_end = 2.0 * r;
        let mut short = 0.0;
        for &q in &points {
            let ask = if (q - start).norm() < near_end || (q - goal).norm() < near_end {
                r
            } else {
                r + CURVE_ROOM_MM
            };
            short += (ask - self.job.checker.clearance(q, ask)).max(0.0);
        }
        let curve_terms = CURVE_WEIGHT * short + bend;
        // What the penetrations may sum to before the cost is known to reach `cap`,
        // with a relative slack far above the sums' rounding: below it the screen is
        // the uncapped one, so a particle's best is replaced exactly as without a cap.
        let depth_cap = (cap - curve_terms) * (1.0 + CAP_SLACK) + CAP_SLACK;
        if depth_cap <= 0.0 {
            return curve_terms;
        }
        let budget = Budget {
            depth_cap: depth_cap.is_finite().then_some(depth_cap),
            ..SHAPE_BUDGET
        };
        let Ok(t) = screen_with(&traj, self.job.checker, &self.robot, &self.params, budget) else {
            return f64::INFINITY;
        };
        let depth: f64 = t.steps.iter().map(|s| s.penetration_mm.max(0.0)).sum();
        depth
            + PATH_WEIGHT * (t.summary.max_e_path_pct - self.aim_pct).max(0.0)
            + CURVE_WEIGHT * short
            + bend
    }
}

/// Step 12: the kept curve `smooth` (with its track `kept`) reshaped as the module docs
/// say, if its full track is safe within the bound; `None` otherwise, and without a
/// search where the job does not plan with the `curvature` turn test (as the other
/// turning radii: the paper's `angle` test makes no curvature-bounded curve to keep),
/// where the kept curve already exceeds its curvature limit, or where the job fixes
/// the start heading (which the shaped spline's first control points would not keep).
pub(super) fn shape_curve(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    smooth: &SmoothResult,
    kept: &TrackResult,
) -> Result<Option<Shaped>> {
    if !plans_curvature(job)
        || !smooth.exceeds_limit.is_empty()
        || job.planner.start_heading.is_some()
    {
        return Ok(None);
    }
    let traj = Trajectory::from_smooth_result(smooth)?;
    let Some(fitted) = fit(&traj, SHAPE_CONTROL_POINTS) else {
        return Ok(None);
    };
    let robot = kept.robot.clone();
    let bound = safety.max_e_path_pct;
    let objective = Objective {
        job,
        params: TrackParams {
            feed_step: SHAPE_FEED_FACTOR * job.track.feed_step,
            parallel: false,
            include_body: false,
            timings: false,
            ..job.track.clone()
        },
        robot,
        fitted,
        aim_pct: bound - BOUND_SLACK_PCT,
    };
    let dim = 2 * (objective.fitted.len() - 2);
    let bounds = vec![(-SHAPE_SPREAD_MM, SHAPE_SPREAD_MM); dim];
    let zero = vec![0.0; dim];
    let config = PsoConfig {
        particles: SHAPE_PARTICLES,
        iterations: SHAPE_ITERATIONS,
        seed: job.track.seed.wrapping_add(SHAPE_SEED),
        parallel: true,
        patience: Some(SHAPE_PATIENCE),
        ..PsoConfig::default()
    };
    let (mut cancelled, mut progress) = (false, Progress::default());
    (hooks.on_stage)(Stage::Shape);
    let out = pso::minimize_capped(
        &config,
        &bounds,
        &[&zero],
        |x, cap| objective.cost(x, cap),
        &mut |i, best| {
            cancelled = (hooks.cancel)();
            let stalled = progress.stalled(i, best);
            !cancelled && !stalled && best >= GOOD_ENOUGH
        },
    )?;
    if cancelled {
        return Err(CrrtError::Interrupted);
    }
    let (best, evaluations) = (out.best_position, out.evaluations);
    let ctrl = moved(&objective.fitted, &best);
    let moved_mm = best.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let r = objective.robot.body_radius;
    let spline = BsplineCurve::new(BSpline::clamped_uniform(ctrl.clone(), 3), TABLE_STEP);
    let free = spline.spans().iter().all(|s| {
        span_free(
            job.checker,
            s,
            r - CURVE_TOLERANCE_MM,
            job.smooth.check_step,
        )
    });
    let limit = job.smooth.curvature_limit;
    let curve = SmoothCurve::Bspline(spline);
    let result = ResultParts {
        curve: &curve,
        control_points: ctrl.iter().map(|p| [p.x, p.y]).collect(),
        collision_free: free,
        radius: r,
        m: Vec::new(),
        arc_radii: Vec::new(),
        degree: 3,
        ds: job.smooth.ds,
        curvature_limit: limit,
    }
    .finish();
    if !free || !result.exceeds_limit.is_empty() {
        return Ok(None);
    }
    // The kept track is the tracker's own on the document's samples (as `crrt track`
    // on smooth.json gives it).
    let traj = Trajectory::from_smooth_result(&result)?;
    (hooks.on_stage)(Stage::Track);
    let t = track(&traj, job.checker, &kept.robot, &job.track, hooks.progress)?;
    Ok(is_good(&t.summary, bound).then_some(Shaped {
        smooth: result,
        track: t,
        moved_mm,
        evaluations,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clamped cubic spline's curve as a trajectory, and the spline.
    fn spline_traj(ctrl: &[Vec2]) -> (BsplineCurve, Trajectory) {
        let curve = BsplineCurve::new(BSpline::clamped_uniform(ctrl.to_vec(), 3), TABLE_STEP);
        let samples: Vec<[f64; 5]> = SmoothCurve::Bspline(curve.clone())
            .sample(2.0)
            .iter()
            .map(|p| [p.s, p.pos.x, p.pos.y, p.heading, p.curvature])
            .collect();
        (curve, Trajectory::from_samples(&samples).unwrap())
    }

    #[test]
    fn a_curve_is_refitted_closely_with_its_ends_kept() {
        // A gentle S of 12 control points 130 mm apart along x.
        let ctrl: Vec<Vec2> = (0..SHAPE_CONTROL_POINTS)
            .map(|i| {
                v2(
                    20.0 + 130.0 * i as f64,
                    300.0 + 60.0 * (0.5 * i as f64).sin(),
                )
            })
            .collect();
        let (_, traj) = spline_traj(&ctrl);
        let fitted = fit(&traj, SHAPE_CONTROL_POINTS).unwrap();
        assert_eq!(fitted[0], ctrl[0]);
        assert_eq!(
            fitted[SHAPE_CONTROL_POINTS - 1],
            ctrl[SHAPE_CONTROL_POINTS - 1]
        );
        let (_, back) = spline_traj(&fitted);
        // Every point of the refitted curve lies close to the original curve.
        let worst = (0..=100)
            .map(|j| {
                let p = back.eval(back.length() * j as f64 / 100.0).0;
                (0..=2000)
                    .map(|k| (traj.eval(traj.length() * k as f64 / 2000.0).0 - p).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(worst < 1.0, "refitted curve strays {worst} mm");
        assert!((back.length() - traj.length()).abs() < 1.0);
    }

    /// Whether a search with best objectives `trace` (iterations 1, 2, …) gives up,
    /// and after which iteration.
    fn gives_up(trace: &[f64]) -> Option<usize> {
        let mut progress = Progress::default();
        (1..=trace.len()).find(|&i| progress.stalled(i, trace[i - 1]))
    }

    /// A trace through `points` (iteration, best), constant between them.
    fn trace(points: &[(usize, f64)]) -> Vec<f64> {
        (1..=SHAPE_ITERATIONS)
            .map(|i| points.iter().rev().find(|p| p.0 <= i).unwrap().1)
            .collect()
    }

    #[test]
    fn a_search_gives_up_where_it_stalls_at_either_check() {
        // Map seed 1801's search (which made it safe): 175 after the first iteration,
        // 39.2 at the first check, 9.84 at the second, 0 at 46.
        let saved = trace(&[(1, 175.2), (10, 70.0), (20, 39.2), (40, 9.84), (46, 0.0)]);
        assert_eq!(gives_up(&saved), None);
        // Map seed 2120's (which did not): 73.5 at the first check, 70.4 at the second.
        let stalled = trace(&[(1, 388.5), (10, 94.0), (20, 73.5), (40, 70.4), (60, 69.7)]);
        assert_eq!(gives_up(&stalled), Some(SHAPE_SECOND_CHECK_AT));
        // Above 0.3 of the first value at the first check.
        let slow = trace(&[(1, 100.0), (20, 31.0)]);
        assert_eq!(gives_up(&slow), Some(SHAPE_CHECK_AT));
        let fast = trace(&[(1, 100.0), (20, 29.0), (40, 11.0)]);
        assert_eq!(gives_up(&fast), None);
        // Exactly at the fraction goes on.
        let at = trace(&[(1, 100.0), (20, 30.0), (40, 12.0)]);
        assert_eq!(gives_up(&at), None);
    }

    #[test]
    fn offsets_move_only_the_interior_control_points() {
        let fitted: Vec<Vec2> = (0..4).map(|i| v2(i as f64, 0.0)).collect();
        let out = moved(&fitted, &[1.0, 2.0, -3.0, 4.0]);
        assert_eq!(
            out,
            vec![v2(0.0, 0.0), v2(2.0, 2.0), v2(-1.0, 4.0), v2(3.0, 0.0)]
        );
    }
}
