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
use super::fit::{Step, damped_step};
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// Weight μ of the penetration term (1/mm): 1 mm of penetration costs 10 mm of F.
const PENALTY: f64 = 10.0;

/// Clearance (mm) aimed for beyond the body radius. Covers the gaps between the discs
/// at body points and the capsules between them (spacing²/(8·radius), 0.2 mm for the
/// default 5 mm and 15 mm) with room to spare.
pub(crate) const SAFETY: f64 = 1.0;

/// Largest number of accepted or rejected steps.
const MAX_ITERATIONS: usize = 40;

/// Forward-difference step (rad).
const FD_STEP: f64 = 1e-7;

/// Floor of √A and √B in the weights (mm).
const WEIGHT_FLOOR: f64 = 1e-9;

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

    /// Fills the state for `x`; returns `(G, C)`, or `None` for a wrong bend count.
    fn eval(
        &mut self,
        problem: &StepProblem<'_>,
        lambda: f64,
        clear: &Clearance<'_>,
        x: &[f64],
    ) -> Option<(f64, f64)> {
        if !problem.residuals(x, &mut self.r) {
            return None;
        }
        for ((p, r), q) in self.pts.iter_mut().zip(&self.r).zip(problem.targets()) {
            *p = r + q;
        }
        let m = self.r.len() as f64;
        let a = self.r.iter().map(|v| v.norm_squared()).sum::<f64>() / m;
        let b = self.r[self.r.len() - 1].norm();
        let c = clear.penetrations(&self.pts, &mut self.pen);
        Some((a.sqrt() + lambda * b + PENALTY * c, c))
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
    let n = x0.len();
    let m = problem.points();
    let mut x = x0.to_vec();
    let mut cur = State::new(m, clear.first);
    let Some((mut gx, _)) = cur.eval(problem, lambda, clear, &x) else {
        return (None, 0);
    };
    let mut evaluations = 1;
    let clear_enough = |s: &State| s.pen.iter().all(|&p| p <= 0.5 * SAFETY);
    if clear_enough(&cur) {
        return (Some(x), evaluations);
    }
    let mut probe = State::new(m, clear.first);
    let mut jac_r = vec![vec![Vec2::zeros(); m]; n];
    let mut jac_p = vec![vec![0.0; cur.pen.len()]; n];
    let mut trial = x.clone();
    let mut mu = 1e-3;
    let mut fresh = true;
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for _ in 0..MAX_ITERATIONS {
        if fresh {
            for j in 0..n {
                trial.copy_from_slice(&x);
                let step = if x[j] + FD_STEP <= bounds[j].1 {
                    FD_STEP
                } else {
                    -FD_STEP
                };
                trial[j] += step;
                probe.eval(problem, lambda, clear, &trial);
                evaluations += 1;
                for ((d, p), c) in jac_r[j].iter_mut().zip(&probe.r).zip(&cur.r) {
                    *d = (p - c) / step;
                }
                for ((d, p), c) in jac_p[j].iter_mut().zip(&probe.pen).zip(&cur.pen) {
                    *d = (p - c) / step;
                }
            }
            assemble(&cur, &jac_r, &jac_p, lambda, &mut h, &mut g);
        }
        match damped_step(&h, &g, &x, bounds, mu, &mut trial) {
            Step::Done => break,
            Step::Singular => {
                mu *= 10.0;
                fresh = false;
                continue;
            }
            Step::Trial => {}
        }
        let Some((gt, _)) = probe.eval(problem, lambda, clear, &trial) else {
            break;
        };
        evaluations += 1;
        if gt < gx {
            x.copy_from_slice(&trial);
            gx = gt;
            std::mem::swap(&mut cur, &mut probe);
            if clear_enough(&cur) {
                return (Some(x), evaluations);
            }
            mu = (mu * 0.3).max(1e-12);
            fresh = true;
        } else {
            mu *= 10.0;
            fresh = false;
            if mu > 1e8 {
                break;
            }
        }
    }
    (None, evaluations)
}

/// The Gauss–Newton model of G at `s`: `H = Σ w JᵀJ`, `g = Σ w Jᵀr` over the
/// majorised path and tip terms and the penetration terms (weight μ).
fn assemble(
    s: &State,
    jac_r: &[Vec<Vec2>],
    jac_p: &[Vec<f64>],
    lambda: f64,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    let (n, m) = (jac_r.len(), s.r.len());
    let a = s.r.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
    let b = s.r[m - 1].norm_squared();
    let wp = 1.0 / (2.0 * a.sqrt().max(WEIGHT_FLOOR) * m as f64);
    let wt = lambda / (2.0 * b.sqrt().max(WEIGHT_FLOOR));
    // Weighted dot products of two per-point sequences (the tip gets the tip weight too).
    let weighted = |u: &[Vec2], v: &[Vec2]| -> f64 {
        let w = |k: usize| if k == m - 1 { wp + wt } else { wp };
        u.iter()
            .zip(v)
            .enumerate()
            .map(|(k, (a, b))| w(k) * a.dot(b))
            .sum()
    };
    let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(p, q)| p * q).sum() };
    for i in 0..n {
        for l in 0..=i {
            let v = weighted(&jac_r[i], &jac_r[l]) + PENALTY * dot(&jac_p[i], &jac_p[l]);
            h[(i, l)] = v;
            h[(l, i)] = v;
        }
        g[i] = weighted(&jac_r[i], &s.r) + PENALTY * dot(&jac_p[i], &s.pen);
    }
}
