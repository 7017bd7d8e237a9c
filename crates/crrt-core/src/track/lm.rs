//! The damped Gauss–Newton (Levenberg–Marquardt) driver shared by the local descent of
//! F ([`descend`](super::fit::descend)) and the collision repair
//! ([`repair`](super::repair::repair)), with bounds by an active set, and the weighted
//! body terms both build their models from.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};

use crate::geom::Vec2;
use crate::kinematics::SectionStart;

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

/// Sets `H = Σ_k w_k J_kᵀJ_k` and `g = Σ_k w_k J_kᵀr_k` over the body residuals `r`
/// (base to tip) with the majorising weights of `F = √A + λ·√B`:
/// `w = 1/(2√A·N)` for every point, plus `λ/(2√B)` at the tip, with √A and √B floored
/// at `floor` (mm). `jac[j][k]` is ∂r_k/∂β_j, zero (and not read) for
/// `k < starts[j].k`: a bend moves only the points from its section's start on.
///
/// Each entry is one sum over k in order, as a plain sum would give it; the entries'
/// sums run side by side in one pass over the points (independent additions the
/// processor overlaps, where one sum at a time waits on each addition).
pub(crate) fn body_model(
    jac: &[Vec<Vec2>],
    starts: &[SectionStart],
    r: &[Vec2],
    lambda: f64,
    floor: f64,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    let (n, m) = (jac.len(), r.len());
    debug_assert!(starts.len() == n && starts.windows(2).all(|w| w[0].k <= w[1].k));
    let a = r.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
    let b = r[m - 1].norm_squared();
    let wp = 1.0 / (2.0 * a.sqrt().max(floor) * m as f64);
    let wt = lambda / (2.0 * b.sqrt().max(floor));
    // Row i's entries H[i][0..=i] start at i(i+1)/2, then g's n entries. -0.0 is the
    // empty sum of `Iterator::sum`, so entries equal those of a plain sum bit for bit.
    let tri = n * (n + 1) / 2;
    let mut acc = vec![-0.0; tri + n];
    let terms = Terms { jac, r, wp, wt };
    for rows in 1..=n {
        let end = starts.get(rows).map_or(m, |s| s.k.min(m));
        let points = starts[rows - 1].k.min(end)..end;
        match rows {
            1 => terms.add::<1>(points, &mut acc),
            2 => terms.add::<2>(points, &mut acc),
            3 => terms.add::<3>(points, &mut acc),
            4 => terms.add::<4>(points, &mut acc),
            5 => terms.add::<5>(points, &mut acc),
            6 => terms.add::<6>(points, &mut acc),
            _ => terms.add_any(rows, points, &mut acc),
        }
    }
    for i in 0..n {
        for l in 0..=i {
            let v = acc[i * (i + 1) / 2 + l];
            h[(i, l)] = v;
            h[(l, i)] = v;
        }
        g[i] = acc[tri + i];
    }
}

/// The terms `w_k·(J_k,i · J_k,l)` and `w_k·(J_k,i · r_k)` of [`body_model`]'s sums.
struct Terms<'a> {
    jac: &'a [Vec<Vec2>],
    r: &'a [Vec2],
    wp: f64,
    wt: f64,
}

impl Terms<'_> {
    /// The weight of point k: the tip's carries the tip term too.
    #[inline(always)]
    fn weight(&self, k: usize) -> f64 {
        if k == self.r.len() - 1 {
            self.wp + self.wt
        } else {
            self.wp
        }
    }

    /// Adds the terms of `points` for the first `A` rows to `acc` (laid out as in
    /// [`body_model`]), point by point: `A` is a constant, so the entries' sums stay in
    /// registers.
    #[inline(always)]
    fn add<const A: usize>(&self, points: Range<usize>, acc: &mut [f64]) {
        let tri = self.jac.len() * (self.jac.len() + 1) / 2;
        let mut hh = [[0.0; A]; A];
        let mut gg = [0.0; A];
        for i in 0..A {
            for l in 0..=i {
                hh[i][l] = acc[i * (i + 1) / 2 + l];
            }
            gg[i] = acc[tri + i];
        }
        let rows: [&[Vec2]; A] = std::array::from_fn(|i| &self.jac[i][points.clone()]);
        let r = &self.r[points.clone()];
        for (t, k) in points.enumerate() {
            let w = self.weight(k);
            for i in 0..A {
                let ji = rows[i][t];
                for l in 0..=i {
                    hh[i][l] += w * ji.dot(&rows[l][t]);
                }
                gg[i] += w * ji.dot(&r[t]);
            }
        }
        for i in 0..A {
            for l in 0..=i {
                acc[i * (i + 1) / 2 + l] = hh[i][l];
            }
            acc[tri + i] = gg[i];
        }
    }

    /// [`Terms::add`] for any number of rows (the same sums, not kept in registers).
    fn add_any(&self, rows: usize, points: Range<usize>, acc: &mut [f64]) {
        let tri = self.jac.len() * (self.jac.len() + 1) / 2;
        for k in points {
            let w = self.weight(k);
            for i in 0..rows {
                let ji = self.jac[i][k];
                let row = i * (i + 1) / 2;
                for l in 0..=i {
                    acc[row + l] += w * ji.dot(&self.jac[l][k]);
                }
                acc[tri + i] += w * ji.dot(&self.r[k]);
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    /// `H` and `g` as plain sums over every point (the zero entries included).
    fn plain(jac: &[Vec<Vec2>], r: &[Vec2], lambda: f64) -> (DMatrix<f64>, DVector<f64>) {
        let (n, m) = (jac.len(), r.len());
        let a = r.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
        let wp = 1.0 / (2.0 * a.sqrt() * m as f64);
        let wt = lambda / (2.0 * r[m - 1].norm());
        let w = |k: usize| if k == m - 1 { wp + wt } else { wp };
        let sum = |u: &[Vec2], v: &[Vec2]| -> f64 { (0..m).map(|k| w(k) * u[k].dot(&v[k])).sum() };
        let h = DMatrix::from_fn(n, n, |i, l| sum(&jac[i], &jac[l]));
        let g = DVector::from_fn(n, |i, _| sum(&jac[i], r));
        (h, g)
    }

    #[test]
    fn the_model_equals_plain_sums_bit_for_bit_for_few_and_many_bends() {
        for n in [1, 4, 6, 9] {
            let m = 8 * n + 3;
            // Bend j moves points 1 + 8j.. (a body whose sections have 8 points each).
            let from: Vec<usize> = (0..n).map(|j| 1 + 8 * j).collect();
            let starts: Vec<SectionStart> = from
                .iter()
                .map(|&k| SectionStart {
                    k,
                    ..SectionStart::default()
                })
                .collect();
            let wobble = |x: f64| v2((1.3 * x).sin() * 40.0, (0.7 * x).cos() * 25.0);
            let jac: Vec<Vec<Vec2>> = (0..n)
                .map(|j| {
                    (0..m)
                        .map(|k| {
                            if k < from[j] {
                                Vec2::zeros()
                            } else {
                                wobble((k * 7 + j) as f64)
                            }
                        })
                        .collect()
                })
                .collect();
            let r: Vec<Vec2> = (0..m).map(|k| wobble(k as f64 + 0.5) * 0.1).collect();
            let (mut h, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n));
            body_model(&jac, &starts, &r, 1.0, 1e-9, &mut h, &mut g);
            let (want_h, want_g) = plain(&jac, &r, 1.0);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(h.as_slice()), bits(want_h.as_slice()), "H, {n} bends");
            assert_eq!(bits(g.as_slice()), bits(want_g.as_slice()), "g, {n} bends");
            assert!(
                h.iter().all(|v| *v != 0.0),
                "{n} bends: every entry is a real sum"
            );
        }
    }
}
