//! Collision repair (beyond the paper): a step whose best posture touches an obstacle
//! is descended locally on `G = F + μ·C`, where `C = Σ_k ρ_k²` sums the squared
//! penetrations `ρ_k = max(0, c − clearance(P_k))` of the checked body points into the
//! clearance `c = body radius + SAFETY` (obstacles and the map border). Damped
//! Gauss–Newton steps on the majorised F (as in [`descend`](super::fit::descend)) plus
//! the penetration residuals, Jacobian by forward differences, until no point
//! penetrates by more than half the safety (a penalty balances F at a small
//! penetration rather than at none) or the descent stalls. The tracker keeps the result
//! only if the exact capsule check then finds the body collision-free.

use nalgebra::{DMatrix, DVector};

use super::cost::StepProblem;
use super::lm::{Model, body_model, fd_step, minimize};
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// Weight μ of the penetration term (1/mm): 1 mm of penetration costs 10 mm of F.
const PENALTY: f64 = 10.0;

/// Clearance (mm) aimed for beyond the body radius. Covers the gaps between the discs
/// at body points and the capsules between them (spacing²/(8·radius), 0.2 mm for the
/// default 5 mm and 15 mm) with room to spare.
pub(crate) const SAFETY: f64 = 1.0;

/// Floor (mm) of the errors in the majorising weights of F: an exact tip (E_tip ≈ 0,
/// as at the goal) would otherwise weigh so much that the model allows no step away
/// from it, and a body touching the border at the goal could never be repaired.
const WEIGHT_FLOOR: f64 = 0.1;

/// Largest number of accepted or rejected steps.
const MAX_ITERATIONS: usize = 40;

/// What the repair keeps clear: body points `first..` against `checker` with
/// clearance `target`.
pub(crate) struct Clearance<'a> {
    pub checker: &'a CollisionChecker,
    pub target: f64,
    pub first: usize,
}

impl Clearance<'_> {
    /// Penetrations of the body points `pts[first..]` into `out`; returns `C`.
    fn penetrations(&self, pts: &[Vec2], out: &mut [f64]) -> f64 {
        let mut sum = 0.0;
        for (o, &p) in out.iter_mut().zip(&pts[self.first..]) {
            *o = (self.target - self.checker.clearance(p, self.target)).max(0.0);
            sum += *o * *o;
        }
        sum
    }
}

/// Residuals, body points and penetrations of one posture.
struct State {
    r: Vec<Vec2>,
    pts: Vec<Vec2>,
    pen: Vec<f64>,
}

impl State {
    fn new(m: usize, first: usize) -> Self {
        State {
            r: vec![Vec2::zeros(); m],
            pts: vec![Vec2::zeros(); m],
            pen: vec![0.0; m - first.min(m)],
        }
    }

    /// Whether no checked point penetrates the clearance by more than `SAFETY / 2`
    /// (a penalty balances F at a small penetration rather than at none).
    fn clear_enough(&self) -> bool {
        self.pen.iter().all(|&p| p <= 0.5 * SAFETY)
    }

    /// Fills the state for `x`; returns `G`, or `None` for a wrong bend count.
    fn eval(&mut self, problem: &StepProblem<'_>, clear: &Clearance<'_>, x: &[f64]) -> Option<f64> {
        if !problem.residuals(x, &mut self.r) {
            return None;
        }
        for ((p, r), q) in self.pts.iter_mut().zip(&self.r).zip(problem.targets()) {
            *p = r + q;
        }
        let c = clear.penetrations(&self.pts, &mut self.pen);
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
    let mut cur = State::new(m, clear.first);
    let Some(mut gx) = cur.eval(problem, clear, &x) else {
        return (None, 0);
    };
    if cur.clear_enough() {
        return (Some(x), 1);
    }
    let mut model = Repair {
        problem,
        lambda,
        clear,
        jac_r: vec![vec![Vec2::zeros(); m]; n],
        jac_p: vec![vec![0.0; cur.pen.len()]; n],
        probe: State::new(m, clear.first),
        cur,
        point: x.clone(),
    };
    let evaluations = 1 + minimize(&mut model, bounds, &mut x, &mut gx, MAX_ITERATIONS);
    (model.cur.clear_enough().then_some(x), evaluations)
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
            self.probe.eval(self.problem, self.clear, &self.point)?;
            let (p, c) = (&self.probe, &self.cur);
            for ((d, a), b) in self.jac_r[j].iter_mut().zip(&p.r).zip(&c.r) {
                *d = (a - b) / step;
            }
            for ((d, a), b) in self.jac_p[j].iter_mut().zip(&p.pen).zip(&c.pen) {
                *d = (a - b) / step;
            }
        }
        body_model(&self.jac_r, &self.cur.r, self.lambda, WEIGHT_FLOOR, h, g);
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
        self.cur.clear_enough()
    }
}
