//! Collision repair (beyond the paper): a step whose best posture touches an obstacle
//! is descended locally on `G = F + μ·C`, where `C = Σ_k ρ_k²` sums the squared
//! penetrations `ρ_k = max(0, c_k − clearance(P_k))` of the checked body points into
//! the clearance `c_k = body radius + SAFETY` (obstacles and the map border), or less
//! (down to the radius plus half of it) where the point's target on the curve has
//! less but still the body radius. Damped
//! Gauss–Newton steps on the majorised F (as in [`descend`](super::fit::descend)) plus
//! the penetration residuals, Jacobian in closed form (the body's,
//! [`StepProblem::jacobian`], times each penetrating point's clearance gradient,
//! [`CollisionChecker::clearance_gradient`]: no body pass of its own), until no point
//! penetrates by more than half its safety (a penalty balances F at a small
//! penetration rather than at none) or the descent stalls. The tracker keeps the result
//! only if the exact capsule check then finds the body collision-free.

use nalgebra::{DMatrix, DVector};

use super::cost::StepProblem;
use super::lm::{Model, body_model, minimize};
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

    /// Penetrations of the body points `pts[first..]` into `out` and their gradients
    /// in the points into `grad` (zero where a point does not penetrate, or where its
    /// centre is inside an obstacle or outside the map: the clearance is 0 there and
    /// flat); returns `C`.
    fn penetrations(&self, pts: &[Vec2], out: &mut [f64], grad: &mut [Vec2]) -> f64 {
        let mut sum = 0.0;
        let pts = &pts[self.first..];
        for (((o, g), &p), &c) in out
            .iter_mut()
            .zip(grad.iter_mut())
            .zip(pts)
            .zip(&self.demand)
        {
            (*o, *g) = self.penetration(p, c);
            sum += *o * *o;
        }
        sum
    }

    /// The penetration of `p` into clearance `c` and its gradient in `p`.
    #[inline]
    fn penetration(&self, p: Vec2, c: f64) -> (f64, Vec2) {
        // Shown clear by the grid's lower bound: the exact query would give `c` (its
        // distances above `c` are capped at `c`), so no penetration.
        if self.grid.is_some_and(|g| g.lower_bound(p) > c) {
            return (0.0, Vec2::zeros());
        }
        let (d, dir) = self.checker.clearance_gradient(p, c);
        if d < c {
            (c - d, -dir)
        } else {
            (0.0, Vec2::zeros())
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

/// Residuals, body points, penetrations and their gradients of one posture, and where
/// its sections start.
struct State {
    r: Vec<Vec2>,
    pts: Vec<Vec2>,
    pen: Vec<f64>,
    /// ∂ρ_k/∂P_k of the checked points.
    grad: Vec<Vec2>,
    starts: Vec<SectionStart>,
}

impl State {
    fn new(m: usize, first: usize, sections: usize) -> Self {
        let checked = m - first.min(m);
        State {
            r: vec![Vec2::zeros(); m],
            pts: vec![Vec2::zeros(); m],
            pen: vec![0.0; checked],
            grad: vec![Vec2::zeros(); checked],
            starts: vec![SectionStart::default(); sections],
        }
    }

    /// Fills the state for `x`; returns `G`, or `None` for a wrong bend count.
    fn eval(&mut self, problem: &StepProblem<'_>, clear: &Clearance<'_>, x: &[f64]) -> Option<f64> {
        if !problem.residuals(x, &mut self.r, &mut self.starts) {
            return None;
        }
        let targets = problem.targets();
        for ((p, r), q) in self.pts.iter_mut().zip(&self.r).zip(targets) {
            *p = r + q;
        }
        let c = clear.penetrations(&self.pts, &mut self.pen, &mut self.grad);
        Some(problem.cost_of_residuals(&self.r) + PENALTY * c)
    }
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
    let mut cur = State::new(m, clear.first, n);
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
        trial: State::new(m, clear.first, n),
        cur,
    };
    let evaluations = 1 + minimize(&mut model, bounds, &mut x, &mut gx, MAX_ITERATIONS);
    (clear.clear_enough(&model.cur.pen).then_some(x), evaluations)
}

/// [`Model`] of G: the state at the current bends (`cur`) and at the last trial point
/// (`trial`).
struct Repair<'a, 'p> {
    problem: &'a StepProblem<'p>,
    lambda: f64,
    clear: &'a Clearance<'a>,
    jac_r: Vec<Vec<Vec2>>,
    jac_p: Vec<Vec<f64>>,
    cur: State,
    trial: State,
}

impl Model for Repair<'_, '_> {
    /// The Jacobians in closed form at the current state (no body evaluation): the
    /// residuals' ([`StepProblem::jacobian`]) and the penetrations',
    /// `∂ρ_k/∂β_j = ∂ρ_k/∂P_k · ∂P_k/∂β_j`.
    fn linearise(
        &mut self,
        x: &[f64],
        _bounds: &[(f64, f64)],
        h: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
    ) -> Option<usize> {
        let c = &self.cur;
        self.problem.jacobian(x, &c.r, &c.starts, &mut self.jac_r);
        let first = self.clear.first;
        for ((jp, jr), start) in self.jac_p.iter_mut().zip(&self.jac_r).zip(&c.starts) {
            // Points before section j do not move.
            let moved = start.k.max(first) - first;
            jp[..moved].fill(0.0);
            let points = jp[moved..].iter_mut().zip(&c.grad[moved..]);
            for ((d, gk), jk) in points.zip(&jr[first + moved..]) {
                *d = gk.dot(jk);
            }
        }
        body_model(
            &self.jac_r,
            &c.starts,
            &c.r,
            self.lambda,
            WEIGHT_FLOOR,
            h,
            g,
        );
        let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(p, q)| p * q).sum() };
        for i in 0..x.len() {
            for l in 0..=i {
                let v = PENALTY * dot(&self.jac_p[i], &self.jac_p[l]);
                h[(i, l)] += v;
                if l != i {
                    h[(l, i)] += v;
                }
            }
            g[i] += PENALTY * dot(&self.jac_p[i], &c.pen);
        }
        Some(0)
    }

    fn value(&mut self, x: &[f64]) -> Option<f64> {
        self.trial.eval(self.problem, self.clear, x)
    }

    fn accepted(&mut self, _f: f64, _gain: f64) -> bool {
        std::mem::swap(&mut self.cur, &mut self.trial);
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
        let (mut pen, mut grad) = (vec![0.0; 4], vec![Vec2::zeros(); 4]);
        clear.penetrations(&targets, &mut pen, &mut grad);
        assert!((pen[0] - LEAST_SAFETY).abs() < 1e-9, "{}", pen[0]);
        assert_eq!(pen[1], 0.0);
        assert!(pen[2] > 0.0);
        assert!(!clear.clear_enough(&[pen[0], 0.0, 0.0, 0.0]));
        assert!(clear.clear_enough(&[LEAST_SAFETY - 2.0 * LEAST_KEPT, 0.0, 0.0, 0.0]));
        // The point asked 10.3 mm, moved to 9.8 mm from the cell, is not clear enough
        // (0.5 mm short: it must keep 10.01 mm).
        let mut moved = targets;
        moved[4] = v2(50.5, 60.8);
        clear.penetrations(&moved, &mut pen, &mut grad);
        assert!((pen[3] - 0.5).abs() < 1e-9, "{}", pen[3]);
        // Above the cell: the penetrations grow downwards, toward it; the point with
        // room has none.
        for g in [grad[2], grad[3]] {
            assert!((g - v2(0.0, -1.0)).norm() < 1e-12, "{g:?}");
        }
        assert_eq!(grad[1], Vec2::zeros());
        assert!(!clear.clear_enough(&[0.0, 0.0, 0.0, pen[3]]));
        assert!(clear.clear_enough(&[0.0, 0.5, 0.0, 0.28]));
        assert!(!clear.clear_enough(&[0.0, 0.5, 0.0, 0.3]));
        assert!(!clear.clear_enough(&[0.0, 0.51, 0.0, 0.0]));
    }

    #[test]
    fn the_penetrations_jacobian_in_closed_form_is_their_derivative() {
        use crate::kinematics::Robot;
        use crate::track::trajectory::Trajectory;
        // A straight path at y = 200 past a 10 × 10 mm block at x ∈ [1000, 1010),
        // y ∈ [205, 215): the body around the block penetrates its clearance, and a
        // 2 × 2 mm block at (1250, 192) below the path too.
        let (w, h) = (2000, 400);
        let mut cells = vec![false; w * h];
        let mut block = |x0: usize, y0: usize, x1: usize, y1: usize| {
            for y in y0..y1 {
                for x in x0..x1 {
                    cells[(h - 1 - y) * w + x] = true;
                }
            }
        };
        block(1000, 205, 1010, 215);
        block(1250, 192, 1252, 194);
        let checker = CollisionChecker::new(&GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap());
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        let traj = Trajectory::from_polyline(&[v2(100.0, 200.0), v2(1900.0, 200.0)]).unwrap();
        let problem = StepProblem::new(&layout, &traj, 1300.0, robot.length(), 1.0);
        let first = problem.targets().iter().position(|q| q.x > 0.0).unwrap();
        let clear = Clearance::new(&checker, 10.0, first, problem.targets());
        let (n, m) = (robot.sections, problem.points());
        for (t, x) in [[0.002, -0.003, 0.004, -0.002], [-0.004, 0.003, 0.0, 0.005]]
            .iter()
            .enumerate()
        {
            let mut model = Repair {
                problem: &problem,
                lambda: 1.0,
                clear: &clear,
                jac_r: vec![vec![Vec2::zeros(); m]; n],
                jac_p: vec![vec![0.0; m - first]; n],
                cur: State::new(m, first, n),
                trial: State::new(m, first, n),
            };
            model.cur.eval(&problem, &clear, x).unwrap();
            let touching = model.cur.pen.iter().filter(|&&p| p > 0.0).count();
            assert!(touching >= 4, "trial {t}: {touching} points penetrate");
            let (mut hm, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n));
            assert_eq!(model.linearise(x, &[], &mut hm, &mut g), Some(0));
            let e = 1e-6;
            for j in 0..n {
                let at = |d: f64| {
                    let mut y = x.to_vec();
                    y[j] += d;
                    let mut s = State::new(m, first, n);
                    s.eval(&problem, &clear, &y).unwrap();
                    s.pen
                };
                let (up, down) = (at(e), at(-e));
                for k in 0..m - first {
                    let fd = (up[k] - down[k]) / (2.0 * e);
                    let got = model.jac_p[j][k];
                    assert!(
                        (got - fd).abs() <= 1e-4 * (1.0 + fd.abs()),
                        "trial {t}, bend {j}, point {k}: {got} vs {fd}"
                    );
                }
                assert!(model.jac_p[j].iter().any(|&d| d.abs() > 1.0), "bend {j}");
            }
        }
    }
}
