//! A local descent of F by Gauss–Newton steps on a majorising weighted least-squares
//! problem (the cheap local refinement around the swarm).
//!
//! `F = √A + λ·√B` with `A = mean_k |r_k|²` and `B = |r_tip|²`. Around the current
//! bends, `√x ≤ √x₀ + (x − x₀)/(2√x₀)` turns F into a weighted sum of squares
//! `A/(2√A₀) + λ·B/(2√B₀)` (majorise–minimise), whose Gauss–Newton step with a
//! Levenberg–Marquardt damping is taken when it lowers the true F. Bends held on a
//! bound by the gradient are left out of the step; the others are projected onto the
//! bounds. The Jacobian is by forward differences: n + 1 body evaluations per step.

use nalgebra::{DMatrix, DVector};

use super::cost::StepProblem;
use crate::geom::Vec2;

/// Forward-difference step (rad).
const FD_STEP: f64 = 1e-7;

/// Floor of √A and √B in the weights (mm), so an exact tip keeps a finite weight.
const WEIGHT_FLOOR: f64 = 1e-9;

/// Largest number of accepted or rejected steps.
const MAX_ITERATIONS: usize = 20;

/// Improves `x` (with cost `fx`, F at `x`) inside `bounds`; returns the number of cost
/// evaluations (body passes). Never raises F; deterministic.
pub(crate) fn descend(
    problem: &StepProblem<'_>,
    lambda: f64,
    bounds: &[(f64, f64)],
    x: &mut [f64],
    fx: &mut f64,
) -> usize {
    let n = x.len();
    let m = problem.points();
    let mut r = vec![Vec2::zeros(); m];
    let mut jac = vec![vec![Vec2::zeros(); m]; n];
    let mut trial = x.to_vec();
    let mut evaluations = 0;
    let mut mu = 1e-3;
    let mut fresh = true;
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for _ in 0..MAX_ITERATIONS {
        if fresh {
            // Residuals and Jacobian at x.
            if !problem.residuals(x, &mut r) {
                return evaluations;
            }
            evaluations += 1;
            for j in 0..n {
                trial.copy_from_slice(x);
                // Step inwards at the upper bound.
                let step = if x[j] + FD_STEP <= bounds[j].1 {
                    FD_STEP
                } else {
                    -FD_STEP
                };
                trial[j] += step;
                problem.residuals(&trial, &mut jac[j]);
                evaluations += 1;
                for (dj, rk) in jac[j].iter_mut().zip(&r) {
                    *dj = (*dj - rk) / step;
                }
            }
            let a = r.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
            let b = r[m - 1].norm_squared();
            let wp = 1.0 / (2.0 * a.sqrt().max(WEIGHT_FLOOR) * m as f64);
            let wt = lambda / (2.0 * b.sqrt().max(WEIGHT_FLOOR));
            h.fill(0.0);
            g.fill(0.0);
            for k in 0..m {
                let w = if k == m - 1 { wp + wt } else { wp };
                for i in 0..n {
                    let ji = jac[i][k];
                    g[i] += w * ji.dot(&r[k]);
                    for l in 0..=i {
                        h[(i, l)] += w * ji.dot(&jac[l][k]);
                    }
                }
            }
            for i in 0..n {
                for l in 0..i {
                    h[(l, i)] = h[(i, l)];
                }
            }
        }
        match damped_step(&h, &g, x, bounds, mu, &mut trial) {
            Step::Done => break,
            Step::Singular => {
                mu *= 10.0;
                fresh = false;
                continue;
            }
            Step::Trial => {}
        }
        let f = problem.cost(&trial);
        evaluations += 1;
        if f < *fx {
            let gain = *fx - f;
            x.copy_from_slice(&trial);
            *fx = f;
            mu = (mu * 0.3).max(1e-12);
            fresh = true;
            if gain <= 1e-12 * f.max(1e-12) {
                break;
            }
        } else {
            mu *= 10.0;
            fresh = false;
            if mu > 1e8 {
                break;
            }
        }
    }
    evaluations
}

/// Outcome of [`damped_step`].
pub(crate) enum Step {
    /// `trial` holds a new point to try.
    Trial,
    /// The damped system is not positive definite: raise the damping.
    Singular,
    /// No bend can move (all held on bounds, or the step rounds to nothing).
    Done,
}

/// One Levenberg–Marquardt step of the quadratic model `½δᵀHδ + gᵀδ` from `x` inside
/// `bounds`, written to `trial`: bends on a bound whose descent direction points
/// outwards stay (active set); the others take the damped Newton step
/// `(H + mu·diag H) δ = −g`, projected onto the bounds.
pub(crate) fn damped_step(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    x: &[f64],
    bounds: &[(f64, f64)],
    mu: f64,
    trial: &mut [f64],
) -> Step {
    let free: Vec<usize> = (0..x.len())
        .filter(|&i| {
            let (lo, hi) = bounds[i];
            !((x[i] <= lo && g[i] > 0.0) || (x[i] >= hi && g[i] < 0.0))
        })
        .collect();
    if free.is_empty() {
        return Step::Done;
    }
    let nf = free.len();
    let damped = DMatrix::<f64>::from_fn(nf, nf, |a, b| {
        let v = h[(free[a], free[b])];
        if a == b { v + mu * v.max(1e-12) } else { v }
    });
    let rhs = DVector::<f64>::from_fn(nf, |a, _| -g[free[a]]);
    let Some(delta) = damped.cholesky().map(|c| c.solve(&rhs)) else {
        return Step::Singular;
    };
    trial.copy_from_slice(x);
    for (a, &j) in free.iter().enumerate() {
        trial[j] = (x[j] + delta[a]).clamp(bounds[j].0, bounds[j].1);
    }
    if trial.iter().zip(x.iter()).all(|(t, v)| t == v) {
        Step::Done
    } else {
        Step::Trial
    }
}
