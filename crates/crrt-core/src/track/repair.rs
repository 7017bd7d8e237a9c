//! Collision repair (beyond the paper): a step whose best posture touches an obstacle
//! is descended locally on `G = F + μ·C`, where `C = Σ_k ρ_k²` sums the squared
//! penetrations `ρ_k = max(0, c_k − clearance(P_k))` of the checked body points into
//! the clearance `c_k = body radius + SAFETY` (obstacles and the map border), or less
//! (down to the radius plus half of it) where the point's target on the curve has
//! less but still the body radius. Damped
//! Gauss–Newton steps on the majorised F (as in [`descend`](super::fit::descend)) plus
//! the penetration residuals, Jacobian by forward differences, until no point
//! penetrates by more than half its safety (a penalty balances F at a small
//! penetration rather than at none) or the descent stalls. The tracker keeps the result
//! only if the exact capsule check then finds the body collision-free.

use nalgebra::{DMatrix, DVector};

use super::cost::StepProblem;
use super::lm::{FD_STEP, Model, body_model, fd_step, minimize};
use crate::collision::{CollisionChecker, DistanceGrid};
use crate::geom::Vec2;
use crate::kinematics::SectionStart;

/// Weight μ of the penetration term (1/mm): 1 mm of penetration costs 10 mm of F.
const PENALTY: f64 = 10.0;

/// Clearance (mm) aimed for beyond the body radius. Covers the gaps between the discs
/// at body points and the capsules between them (spacing²/(8·radius), 0.2 mm for the
/// default 5 mm and 15 mm) with room to spare.
pub(crate) const SAFETY: f64 = 1.0;

/// Least clearance (mm) asked beyond the body radius: of a point whose target only
/// just keeps the radius (see [`Clearance::new`]).
pub(crate) const LEAST_SAFETY: f64 = 0.1 * SAFETY;

/// Clearance (mm) beyond the body radius a point asked less than the full safety must
/// keep to be clear enough (the penalty balances it short of what it is asked).
const LEAST_KEPT: f64 = 0.01;

/// Floor (mm) of the errors in the majorising weights of F: an exact tip (E_tip ≈ 0,
/// as at the goal) would otherwise weigh so much that the model allows no step away
/// from it, and a body touching the border at the goal could never be repaired.
const WEIGHT_FLOOR: f64 = 0.1;

/// Largest number of accepted or rejected steps.
const MAX_ITERATIONS: usize = 40;

/// What the repair keeps clear: body points `first..` against `checker`, each with
/// its own clearance `demand` (see [`Clearance::new`]), `radius` being the body's.
pub(crate) struct Clearance<'a> {
    pub checker: &'a CollisionChecker,
    pub radius: f64,
    pub first: usize,
    /// Clearance asked of body points `first..`, in order.
    demand: Vec<f64>,
    /// The checker's sampled clearance if it is built: a point it shows clear of its
    /// demand by more than a cell needs no exact query.
    grid: Option<&'a DistanceGrid>,
}

impl<'a> Clearance<'a> {
    /// Asks body point k (from `first`) for the body radius plus [`SAFETY`], or for
    /// the clearance its target on the curve `targets[k]` has where that keeps the
    /// radius but not the safety (at least [`LEAST_SAFETY`] beyond the radius): a
    /// target that only just keeps the radius (the goal 10 mm from the border for a
    /// 10 mm body) cannot be left by the safety without leaving the curve, and asking
    /// it would keep the tip from the goal and every other contact of that step
    /// unrepaired; asking nothing beyond the radius would let the penalty balance the
    /// tip a little inside it. (A target within the radius — the curve itself
    /// touching — is asked the radius plus the safety: the body must leave the curve
    /// there anyway.)
    pub fn new(checker: &'a CollisionChecker, radius: f64, first: usize, targets: &[Vec2]) -> Self {
        let want = radius + SAFETY;
        let demand = targets
            .iter()
            .skip(first)
            .map(|&q| {
                let c = checker.clearance(q, want);
                if c < radius {
                    want
                } else {
                    c.max(radius + LEAST_SAFETY)
                }
            })
            .collect();
        Clearance {
            checker,
            radius,
            first,
            demand,
            grid: checker.built_distance_grid(),
        }
    }

    /// Penetrations of the body points `pts[first.max(k)..]` into the matching part of
    /// `out` (the rest untouched); returns their part of `C` (all of it for `k = 0`).
    /// A point flagged in `far` (by [`Clearance::penetrations_marking`] for a posture
    /// this one differs from by less than `slack` at every point) is not queried: its
    /// penetration is 0, as the query would give.
    fn penetrations_from(&self, pts: &[Vec2], out: &mut [f64], k: usize, far: &[bool]) -> f64 {
        let mut sum = 0.0;
        let skip = k.saturating_sub(self.first);
        let pts = &pts[self.first..];
        let points = out.iter_mut().zip(pts).zip(&self.demand).zip(far);
        for (((o, &p), &c), &far) in points.skip(skip) {
            *o = if far {
                0.0
            } else {
                self.penetration(self.lower(p), p, c)
            };
            sum += *o * *o;
        }
        sum
    }

    /// [`Clearance::penetrations_from`] of every point, flagging in `far` those the
    /// grid's lower bound shows clear of their demand by more than `slack`: no point
    /// closer than `slack` to them can penetrate (clearance is 1-Lipschitz).
    fn penetrations_marking(
        &self,
        pts: &[Vec2],
        out: &mut [f64],
        far: &mut [bool],
        slack: f64,
    ) -> f64 {
        let mut sum = 0.0;
        let pts = &pts[self.first..];
        for (((o, &p), &c), f) in out.iter_mut().zip(pts).zip(&self.demand).zip(far) {
            let lower = self.lower(p);
            *f = lower > c + slack;
            *o = self.penetration(lower, p, c);
            sum += *o * *o;
        }
        sum
    }

    /// The grid's lower bound on the clearance of `p` (−∞ without the grid).
    #[inline]
    fn lower(&self, p: Vec2) -> f64 {
        self.grid.map_or(f64::NEG_INFINITY, |g| g.lower_bound(p))
    }

    /// The penetration of `p` into clearance `c`, `lower` being [`Clearance::lower`]
    /// of `p`.
    #[inline]
    fn penetration(&self, lower: f64, p: Vec2, c: f64) -> f64 {
        // Shown clear by the grid's lower bound: the exact query would give `c` (its
        // distances above `c` are capped at `c`), so no penetration.
        if lower > c {
            0.0
        } else {
            (c - self.checker.clearance(p, c)).max(0.0)
        }
    }

    /// Whether every point keeps half the safety beyond the radius, or — one asked
    /// less — its demand less half the safety but at least [`LEAST_KEPT`] (a penalty
    /// balances F at a small penetration rather than at none).
    fn clear_enough(&self, pen: &[f64]) -> bool {
        pen.iter()
            .zip(&self.demand)
            .all(|(&p, &c)| p <= (0.5 * SAFETY).min(c - self.radius - LEAST_KEPT))
    }
}

/// Residuals, body points and penetrations of one posture, where its sections start,
/// and which checked points are far enough from every obstacle that a finite-difference
/// probe from this posture cannot make them penetrate.
struct State {
    r: Vec<Vec2>,
    pts: Vec<Vec2>,
    pen: Vec<f64>,
    starts: Vec<SectionStart>,
    far: Vec<bool>,
    /// How far a probe can move a point ([`probe_slack`]), for `far`.
    slack: f64,
}

impl State {
    fn new(m: usize, first: usize, sections: usize, slack: f64) -> Self {
        let checked = m - first.min(m);
        State {
            r: vec![Vec2::zeros(); m],
            pts: vec![Vec2::zeros(); m],
            pen: vec![0.0; checked],
            starts: vec![SectionStart::default(); sections],
            far: vec![false; checked],
            slack,
        }
    }

    /// Fills the state for `x`, flagging the points no probe of [`probe_slack`] from it
    /// can make penetrate; returns `G`, or `None` for a wrong bend count.
    fn eval(&mut self, problem: &StepProblem<'_>, clear: &Clearance<'_>, x: &[f64]) -> Option<f64> {
        if !problem.residuals(x, &mut self.r, &mut self.starts) {
            return None;
        }
        self.points_from_residuals(problem, 0);
        let c = clear.penetrations_marking(&self.pts, &mut self.pen, &mut self.far, self.slack);
        Some(problem.cost_of_residuals(&self.r) + PENALTY * c)
    }

    /// Fills the residuals, points and penetrations from section `from` on (its first
    /// point `start.k`, `start` recorded for bends equal to `x` before `from`), each
    /// equal to what [`State::eval`] would give; the rest is left as it was. The points
    /// `far` flags (of a posture within [`probe_slack`] of this one at every point) are
    /// not queried. `None` for a wrong bend count.
    fn eval_from(
        &mut self,
        problem: &StepProblem<'_>,
        clear: &Clearance<'_>,
        (from, start): (usize, SectionStart),
        x: &[f64],
        far: &[bool],
    ) -> Option<()> {
        if !problem.residuals_from(from, start, x, &mut self.r) {
            return None;
        }
        self.points_from_residuals(problem, start.k);
        clear.penetrations_from(&self.pts, &mut self.pen, start.k, far);
        Some(())
    }

    /// The body points `k..` from their residuals.
    fn points_from_residuals(&mut self, problem: &StepProblem<'_>, k: usize) {
        for ((p, r), q) in self.pts[k..]
            .iter_mut()
            .zip(&self.r[k..])
            .zip(&problem.targets()[k..])
        {
            *p = r + q;
        }
    }
}

/// How far (mm) a body point can move in one finite-difference probe ([`fd_step`] on
/// one bend), with a margin: a bend's change moves each point by at most the change
/// times the body's length from the base.
fn probe_slack(problem: &StepProblem<'_>) -> f64 {
    let length = problem.layout_length();
    2.0 * FD_STEP * length + 1e-9
}

/// Descends `G` from `x0`; returns the posture reached once no checked point
/// penetrates the clearance by more than `SAFETY / 2` (`None` if that is not reached)
/// and the number of body evaluations made. Deterministic.
pub(crate) fn repair(
    problem: &StepProblem<'_>,
    lambda: f64,
    bounds: &[(f64, f64)],
    clear: &Clearance<'_>,
    x0: &[f64],
) -> (Option<Vec<f64>>, usize) {
    let (n, m) = (x0.len(), problem.points());
    let mut x = x0.to_vec();
    let slack = probe_slack(problem);
    let mut cur = State::new(m, clear.first, n, slack);
    let Some(mut gx) = cur.eval(problem, clear, &x) else {
        return (None, 0);
    };
    if clear.clear_enough(&cur.pen) {
        return (Some(x), 1);
    }
    let mut model = Repair {
        problem,
        lambda,
        clear,
        jac_r: vec![vec![Vec2::zeros(); m]; n],
        jac_p: vec![vec![0.0; cur.pen.len()]; n],
        probe: State::new(m, clear.first, n, slack),
        cur,
        point: x.clone(),
    };
    let evaluations = 1 + minimize(&mut model, bounds, &mut x, &mut gx, MAX_ITERATIONS);
    (clear.clear_enough(&model.cur.pen).then_some(x), evaluations)
}

/// [`Model`] of G: the state at the current bends (`cur`) and at the last probe.
struct Repair<'a, 'p> {
    problem: &'a StepProblem<'p>,
    lambda: f64,
    clear: &'a Clearance<'a>,
    jac_r: Vec<Vec<Vec2>>,
    jac_p: Vec<Vec<f64>>,
    cur: State,
    probe: State,
    point: Vec<f64>,
}

impl Model for Repair<'_, '_> {
    fn linearise(
        &mut self,
        x: &[f64],
        bounds: &[(f64, f64)],
        h: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
    ) -> Option<usize> {
        for j in 0..x.len() {
            self.point.copy_from_slice(x);
            let step = fd_step(x, j, bounds);
            self.point[j] += step;
            // Points before section j do not move: their entries stay zero.
            let start = self.cur.starts[j];
            let (k, kp) = (start.k, start.k.saturating_sub(self.clear.first));
            self.probe.eval_from(
                self.problem,
                self.clear,
                (j, start),
                &self.point,
                &self.cur.far,
            )?;
            let (p, c) = (&self.probe, &self.cur);
            for ((d, a), b) in self.jac_r[j][k..].iter_mut().zip(&p.r[k..]).zip(&c.r[k..]) {
                *d = (a - b) / step;
            }
            let jac_p = self.jac_p[j].iter_mut().skip(kp);
            for ((d, a), b) in jac_p.zip(p.pen.iter().skip(kp)).zip(c.pen.iter().skip(kp)) {
                *d = (a - b) / step;
            }
        }
        let (jac, starts) = (&self.jac_r, &self.cur.starts);
        body_model(jac, starts, &self.cur.r, self.lambda, WEIGHT_FLOOR, h, g);
        let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(p, q)| p * q).sum() };
        for i in 0..x.len() {
            for l in 0..=i {
                let v = PENALTY * dot(&self.jac_p[i], &self.jac_p[l]);
                h[(i, l)] += v;
                if l != i {
                    h[(l, i)] += v;
                }
            }
            g[i] += PENALTY * dot(&self.jac_p[i], &self.cur.pen);
        }
        Some(x.len())
    }

    fn value(&mut self, x: &[f64]) -> Option<f64> {
        self.probe.eval(self.problem, self.clear, x)
    }

    fn accepted(&mut self, _f: f64, _gain: f64) -> bool {
        std::mem::swap(&mut self.cur, &mut self.probe);
        self.clear.clear_enough(&self.cur.pen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;
    use crate::map::GridMap;

    #[test]
    fn each_point_is_asked_the_clearance_its_target_has_between_the_radius_and_the_safety() {
        // 100 × 100 mm, one occupied cell at x ∈ [50, 51), y ∈ [50, 51).
        let mut cells = vec![false; 100 * 100];
        cells[(99 - 50) * 100 + 50] = true;
        let checker =
            CollisionChecker::new(&GridMap::new(100, 100, 1.0, [0.0, 0.0], cells).unwrap());
        let r = 10.0;
        let targets = [
            v2(5.0, 50.0),  // a feeder point, skipped (first = 1)
            v2(90.0, 90.0), // 10 mm from the border: the radius and the least safety
            v2(30.0, 30.0), // room: the radius plus the safety
            v2(50.5, 60.0), // 9 mm from the cell, within the radius: radius + safety
            v2(50.5, 61.3), // 10.3 mm from the cell: that
        ];
        let clear = Clearance::new(&checker, r, 1, &targets);
        assert_eq!(clear.demand.len(), 4);
        assert_eq!(clear.demand[0], r + LEAST_SAFETY);
        assert_eq!(clear.demand[1], r + SAFETY);
        assert_eq!(clear.demand[2], r + SAFETY);
        assert!((clear.demand[3] - 10.3).abs() < 1e-9, "{}", clear.demand[3]);
        // Points on their targets: the one with room is clear; the one 10 mm from the
        // border is short of its least safety only, the one within the radius is not.
        let mut pen = vec![0.0; 4];
        clear.penetrations_from(&targets, &mut pen, 0, &[false; 4]);
        assert!((pen[0] - LEAST_SAFETY).abs() < 1e-9, "{}", pen[0]);
        assert_eq!(pen[1], 0.0);
        assert!(pen[2] > 0.0);
        assert!(!clear.clear_enough(&[pen[0], 0.0, 0.0, 0.0]));
        assert!(clear.clear_enough(&[LEAST_SAFETY - 2.0 * LEAST_KEPT, 0.0, 0.0, 0.0]));
        // The point asked 10.3 mm, moved to 9.8 mm from the cell, is not clear enough
        // (0.5 mm short: it must keep 10.01 mm).
        let mut moved = targets;
        moved[4] = v2(50.5, 60.8);
        clear.penetrations_from(&moved, &mut pen, 0, &[false; 4]);
        assert!((pen[3] - 0.5).abs() < 1e-9, "{}", pen[3]);
        assert!(!clear.clear_enough(&[0.0, 0.0, 0.0, pen[3]]));
        assert!(clear.clear_enough(&[0.0, 0.5, 0.0, 0.28]));
        assert!(!clear.clear_enough(&[0.0, 0.5, 0.0, 0.3]));
        assert!(!clear.clear_enough(&[0.0, 0.51, 0.0, 0.0]));
    }

    #[test]
    fn points_marked_far_are_skipped_with_the_penetrations_they_would_have() {
        // 200 × 200 mm, an occupied 10 × 10 mm block at x, y ∈ [100, 110).
        let mut cells = vec![false; 200 * 200];
        for y in 100..110 {
            for x in 100..110 {
                cells[(199 - y) * 200 + x] = true;
            }
        }
        let checker =
            CollisionChecker::new(&GridMap::new(200, 200, 1.0, [0.0, 0.0], cells).unwrap());
        checker.distance_grid();
        let r = 10.0;
        // Far from everything, beside the block (inside the clearance), just clear of
        // it by the safety, and near the border.
        let pts = [
            v2(40.0, 40.0),
            v2(105.0, 118.0),
            v2(105.0, 121.2),
            v2(150.0, 40.0),
            v2(189.5, 150.0),
        ];
        let clear = Clearance::new(&checker, r, 0, &pts);
        let (mut pen, mut far) = (vec![0.0; 5], vec![false; 5]);
        let sum = clear.penetrations_marking(&pts, &mut pen, &mut far, 1e-4);
        assert_eq!(far, [true, false, false, true, false]);
        let mut plain = vec![0.0; 5];
        let want = clear.penetrations_from(&pts, &mut plain, 0, &[false; 5]);
        assert_eq!(pen, plain);
        assert_eq!(sum.to_bits(), want.to_bits());
        assert!(pen[1] > 0.0 && pen[0] == 0.0 && pen[3] == 0.0);
        // Every point moved by less than the slack: the far ones skipped, the same
        // penetrations bit for bit as querying them all.
        let moved: Vec<Vec2> = pts.iter().map(|p| p + v2(6e-5, -7e-5)).collect();
        let (mut skipped, mut all) = (vec![9.0; 5], vec![9.0; 5]);
        let a = clear.penetrations_from(&moved, &mut skipped, 0, &far);
        let b = clear.penetrations_from(&moved, &mut all, 0, &[false; 5]);
        assert_eq!(skipped, all);
        assert_eq!(a.to_bits(), b.to_bits());
    }
}
