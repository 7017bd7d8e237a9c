//! The damped Gauss–Newton (Levenberg–Marquardt) driver shared by the local descent of
//! F ([`descend`](super::fit::descend)) and the collision repair
//! ([`repair`](super::repair::repair)), with bounds by an active set, and the weighted
//! body terms both build their models from.

use nalgebra::{DMatrix, DVector};

use crate::geom::Vec2;

/// Forward-difference step (rad).
pub(crate) const FD_STEP: f64 = 1e-7;

/// Floor of √A and √B in the weights (mm) of the local descent, so an exact tip keeps
/// a finite weight.
pub(crate) const WEIGHT_FLOOR: f64 = 1e-9;

/// A problem for [`minimize`]: an objective and its Gauss–Newton model.
pub(crate) trait Model {
    /// Builds `H` and `g` of the quadratic model `½δᵀHδ + gᵀδ` at `x` (the start, or
    /// the last accepted point); returns the body evaluations used, or `None` if the
    /// model cannot be built (stop).
    fn linearise(
        &mut self,
        x: &[f64],
        bounds: &[(f64, f64)],
        h: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
    ) -> Option<usize>;

    /// The objective at `x` (one body evaluation), `None` if it cannot be evaluated.
    fn value(&mut self, x: &[f64]) -> Option<f64>;

    /// The point of the last [`Model::value`] was accepted with objective `f`, `gain`
    /// below the previous one; returns true to stop.
    fn accepted(&mut self, f: f64, gain: f64) -> bool;
}

/// Minimises `model` from `x` (objective `fx`) inside `bounds`, at most `iterations`
/// accepted or rejected steps; returns the evaluations made. Never raises the
/// objective; deterministic.
pub(crate) fn minimize(
    model: &mut impl Model,
    bounds: &[(f64, f64)],
    x: &mut [f64],
    fx: &mut f64,
    iterations: usize,
) -> usize {
    let n = x.len();
    let mut trial = x.to_vec();
    let mut evaluations = 0;
    let mut mu = 1e-3;
    let mut fresh = true;
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for _ in 0..iterations {
        if fresh {
            match model.linearise(x, bounds, &mut h, &mut g) {
                Some(e) => evaluations += e,
                None => break,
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
        let Some(f) = model.value(&trial) else { break };
        evaluations += 1;
        if f < *fx {
            let gain = *fx - f;
            x.copy_from_slice(&trial);
            *fx = f;
            if model.accepted(f, gain) {
                break;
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
    evaluations
}

/// The forward-difference step for bend `j` at `x`: inwards at the upper bound.
pub(crate) fn fd_step(x: &[f64], j: usize, bounds: &[(f64, f64)]) -> f64 {
    if x[j] + FD_STEP <= bounds[j].1 {
        FD_STEP
    } else {
        -FD_STEP
    }
}

/// Sets `H = Σ_k w_k J_kᵀJ_k` and `g = Σ_k w_k J_kᵀr_k` over the body residuals `r`
/// (base to tip) with the majorising weights of `F = √A + λ·√B`:
/// `w = 1/(2√A·N)` for every point, plus `λ/(2√B)` at the tip, with √A and √B floored
/// at `floor` (mm). `jac[j][k]` is ∂r_k/∂β_j.
pub(crate) fn body_model(
    jac: &[Vec<Vec2>],
    r: &[Vec2],
    lambda: f64,
    floor: f64,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    let (n, m) = (jac.len(), r.len());
    let a = r.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
    let b = r[m - 1].norm_squared();
    let wp = 1.0 / (2.0 * a.sqrt().max(floor) * m as f64);
    let wt = lambda / (2.0 * b.sqrt().max(floor));
    let weighted = |u: &[Vec2], v: &[Vec2]| -> f64 {
        let w = |k: usize| if k == m - 1 { wp + wt } else { wp };
        u.iter()
            .zip(v)
            .enumerate()
            .map(|(k, (p, q))| w(k) * p.dot(q))
            .sum()
    };
    for i in 0..n {
        for l in 0..=i {
            let v = weighted(&jac[i], &jac[l]);
            h[(i, l)] = v;
            h[(l, i)] = v;
        }
        g[i] = weighted(&jac[i], r);
    }
}

/// Outcome of [`damped_step`].
enum Step {
    /// `trial` holds a new point to try.
    Trial,
    /// The damped system is not positive definite: raise the damping.
    Singular,
    /// No bend can move (all held on bounds, or the step rounds to nothing).
    Done,
}

/// One Levenberg–Marquardt step of the quadratic model from `x` inside `bounds`,
/// written to `trial`: bends on a bound whose descent direction points outwards stay
/// (active set); the others take the damped Newton step `(H + mu·diag H) δ = −g`,
/// projected onto the bounds.
fn damped_step(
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
