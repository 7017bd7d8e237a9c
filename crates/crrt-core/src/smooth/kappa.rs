//! Exact curvature of a polynomial span: its largest |κ| and where |κ| exceeds a limit.
//!
//! On a span `r(t) = Σ c_k t^k`, `t ∈ [0, 1]`, the signed curvature is
//! `κ = X / S^{3/2}` with the polynomials `X = r' × r''` and `S = |r'|²`. Its
//! derivative is `κ' = N / S^{5/2}` with `N = X'·S − 3·X·(r'·r'')`, a polynomial of
//! degree ≤ 4p − 7. So κ is monotone between consecutive roots of `N`, and of one sign
//! between consecutive roots of `X`: the largest |κ| is at an end or a root of `N`,
//! and each piece between those roots crosses a limit at most once. Roots are isolated
//! exactly on `[0, 1]` by the derivative cascade (between consecutive roots of `P'`,
//! `P` is monotone, so a sign change brackets exactly one root, found by bisection to
//! [`T_TOL`]). The answers are exact up to rounding: the maximum is the curvature at a
//! point within `T_TOL` of the true maximiser, where κ is stationary.
//!
//! The polynomials are built from the derivative coefficients scaled to unit size (the
//! roots do not depend on the scale), so huge coordinates do not overflow.

use super::bspline::{SpanPoly, curvature};

/// Bisection tolerance on the span parameter `t ∈ [0, 1]`.
pub(crate) const T_TOL: f64 = 1e-15;

/// Most coefficients a polynomial here needs (`N` of a degree-7 span has degree 21).
const CAP: usize = 24;

/// A polynomial `Σ a_k t^k` of degree `< CAP`, on the stack.
#[derive(Clone, Copy)]
struct Poly {
    a: [f64; CAP],
    /// Number of coefficients (degree + 1; 0 for the zero polynomial).
    n: usize,
}

impl Poly {
    const ZERO: Poly = Poly {
        a: [0.0; CAP],
        n: 0,
    };

    fn from(coeffs: &[f64]) -> Poly {
        let mut p = Poly::ZERO;
        p.a[..coeffs.len()].copy_from_slice(coeffs);
        p.n = coeffs.len();
        p
    }

    fn eval(&self, t: f64) -> f64 {
        self.a[..self.n]
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * t + c)
    }

    fn derivative(&self) -> Poly {
        let mut d = Poly::ZERO;
        if self.n > 1 {
            for k in 1..self.n {
                d.a[k - 1] = self.a[k] * k as f64;
            }
            d.n = self.n - 1;
        }
        d
    }

    fn mul(&self, o: &Poly) -> Poly {
        let mut r = Poly::ZERO;
        if self.n == 0 || o.n == 0 {
            return r;
        }
        r.n = self.n + o.n - 1;
        for i in 0..self.n {
            for j in 0..o.n {
                r.a[i + j] += self.a[i] * o.a[j];
            }
        }
        r
    }

    fn lin(&self, s: f64, o: &Poly, u: f64) -> Poly {
        let mut r = Poly::ZERO;
        r.n = self.n.max(o.n);
        for k in 0..r.n {
            r.a[k] = s * self.a[k] + u * o.a[k];
        }
        r
    }

    /// Drops leading coefficients that are zero (or negligible against the largest).
    fn trimmed(mut self) -> Poly {
        let big = self.a[..self.n].iter().fold(0.0f64, |m, c| m.max(c.abs()));
        while self.n > 0 && self.a[self.n - 1].abs() <= big * 1e-300 {
            self.n -= 1;
        }
        self
    }
}

/// A short list of parameters in `[0, 1]`, on the stack.
#[derive(Clone, Copy)]
pub(crate) struct Roots {
    t: [f64; CAP],
    n: usize,
}

impl Roots {
    const EMPTY: Roots = Roots {
        t: [0.0; CAP],
        n: 0,
    };

    fn push(&mut self, t: f64) {
        if self.n < CAP && t.is_finite() {
            self.t[self.n] = t;
            self.n += 1;
        }
    }

    fn as_slice(&self) -> &[f64] {
        &self.t[..self.n]
    }
}

/// The roots of `p` inside `(0, 1)`, ascending, plus (in `extra`) those of its
/// derivative: the derivative cascade of the module docs.
fn roots_in_unit(p: &Poly, extra: &mut Roots) -> Roots {
    let p = p.trimmed();
    if p.n <= 1 {
        return Roots::EMPTY;
    }
    // The cascade P, P', P'', … down to a linear polynomial.
    let mut chain = [Poly::ZERO; CAP];
    chain[0] = p;
    let mut levels = 1;
    while chain[levels - 1].n > 2 {
        chain[levels] = chain[levels - 1].derivative().trimmed();
        levels += 1;
    }
    let mut roots = Roots::EMPTY;
    for level in (0..levels).rev() {
        let q = &chain[level];
        let mut next = Roots::EMPTY;
        let mut a = 0.0;
        let mut fa = q.eval(a);
        let ends = roots.as_slice().iter().copied().chain(std::iter::once(1.0));
        for b in ends {
            let fb = q.eval(b);
            if fa == 0.0 && a > 0.0 {
                next.push(a);
            } else if fa * fb < 0.0 {
                next.push(bisect(|t| q.eval(t), a, b, fa));
            }
            (a, fa) = (b, fb);
        }
        if level == 1 {
            for &t in next.as_slice() {
                extra.push(t);
            }
        }
        roots = next;
    }
    roots
}

/// The root of `f` in `[a, b]` where `f(a) = fa` and `f(b)` have opposite signs.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, fa: f64) -> f64 {
    let pos = fa > 0.0;
    for _ in 0..64 {
        if b - a <= T_TOL {
            break;
        }
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if (fm > 0.0) == pos {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The polynomials of the module docs for one span: `(N, X)`, scaled.
fn curvature_polys(span: &SpanPoly) -> (Poly, Poly) {
    let p = span.degree;
    let scale = (1..=p)
        .map(|k| span.c[k].abs().max())
        .fold(0.0f64, f64::max);
    let s = if scale > 0.0 && scale.is_finite() {
        1.0 / scale
    } else {
        1.0
    };
    // Derivative k of each coordinate: coefficient of t^i is c_{i+k}·(i+k)!/i!.
    let deriv = |k: usize, coord: usize| {
        let mut a = [0.0; CAP];
        let n = (p + 1).saturating_sub(k);
        for (i, ai) in a.iter_mut().enumerate().take(n) {
            let fall: f64 = (i + 1..=i + k).map(|v| v as f64).product();
            *ai = span.c[i + k][coord] * s * fall;
        }
        Poly::from(&a[..n])
    };
    let (x1, y1) = (deriv(1, 0), deriv(1, 1));
    let (x2, y2) = (deriv(2, 0), deriv(2, 1));
    let (x3, y3) = (deriv(3, 0), deriv(3, 1));
    let cross = x1.mul(&y2).lin(1.0, &y1.mul(&x2), -1.0);
    let cross_d = x1.mul(&y3).lin(1.0, &y1.mul(&x3), -1.0);
    let speed2 = x1.mul(&x1).lin(1.0, &y1.mul(&y1), 1.0);
    let dot = x1.mul(&x2).lin(1.0, &y1.mul(&y2), 1.0);
    let n = cross_d.mul(&speed2).lin(1.0, &cross.mul(&dot), -3.0);
    (n, cross)
}

/// |κ| at local parameter `t`.
fn abs_kappa(span: &SpanPoly, t: f64) -> f64 {
    let (_, d1, d2) = span.derivs(t);
    curvature(d1, d2).abs()
}

/// The split points of a span: `0`, the roots of `N`, `N'` and `X` in `(0, 1)`, and `1`,
/// ascending. Between consecutive ones |κ| is monotone.
fn split_points(span: &SpanPoly, with_sign: bool) -> Roots {
    let (n, cross) = curvature_polys(span);
    let mut all = Roots::EMPTY;
    all.push(0.0);
    let roots = roots_in_unit(&n, &mut all);
    for &t in roots.as_slice() {
        all.push(t);
    }
    if with_sign {
        let mut ignore = Roots::EMPTY;
        for &t in roots_in_unit(&cross, &mut ignore).as_slice() {
            all.push(t);
        }
    }
    all.push(1.0);
    let v = &mut all.t[..all.n];
    v.sort_by(f64::total_cmp);
    all
}

/// The largest |κ| on the span `t ∈ [0, 1]` (exact up to rounding, see the module docs).
pub(crate) fn span_peak(span: &SpanPoly) -> f64 {
    split_points(span, false)
        .as_slice()
        .iter()
        .map(|&t| abs_kappa(span, t))
        .fold(0.0, f64::max)
}

/// The parameter intervals `[t0, t1] ⊆ [0, 1]` of the span where `|κ| > threshold`,
/// ascending and disjoint (ends exact to [`T_TOL`]).
pub(crate) fn span_exceeding(span: &SpanPoly, threshold: f64, out: &mut Vec<[f64; 2]>) {
    let pts = split_points(span, true);
    let g = |t: f64| abs_kappa(span, t) - threshold;
    let ts = pts.as_slice();
    for w in ts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let (ga, gb) = (g(a), g(b));
        let piece = match (ga > 0.0, gb > 0.0) {
            (true, true) => [a, b],
            (true, false) => [a, bisect(g, a, b, ga)],
            (false, true) => [bisect(g, a, b, ga), b],
            (false, false) => continue,
        };
        match out.last_mut() {
            Some(last) if last[1] >= piece[0] => last[1] = piece[1],
            _ => out.push(piece),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;
    use crate::smooth::BSpline;

    /// The largest |κ| over `n + 1` uniform parameters of the span (de Boor reference).
    fn dense_peak(s: &BSpline, j: usize, n: usize) -> f64 {
        let sp = s.power_spans()[j];
        (0..=n)
            .map(|k| {
                let u = sp.u0 + sp.h * k as f64 / n as f64;
                let (_, d1, d2) = s.eval_derivs(u.min(sp.u0 + sp.h * (1.0 - 1e-12)));
                curvature(d1, d2).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn span_peaks_match_dense_de_boor_evaluation() {
        // A sharp corner, a gentle one and an S-bend, degrees 2..=7.
        let ctrl = vec![
            v2(0.0, 0.0),
            v2(40.0, 0.0),
            v2(50.0, 0.0),
            v2(50.0, 3.0),
            v2(50.0, 90.0),
            v2(52.0, 100.0),
            v2(120.0, 110.0),
            v2(160.0, 60.0),
            v2(200.0, 160.0),
            v2(260.0, 150.0),
        ];
        for p in 2..=7 {
            let s = BSpline::clamped_uniform(ctrl.clone(), p);
            for (j, sp) in s.power_spans().iter().enumerate() {
                let exact = span_peak(sp);
                let dense = dense_peak(&s, j, 200_000);
                assert!(
                    exact >= dense * (1.0 - 1e-12),
                    "p={p} span {j}: exact {exact} below dense {dense}"
                );
                assert!(
                    exact <= dense * (1.0 + 1e-6),
                    "p={p} span {j}: exact {exact} above dense {dense}"
                );
            }
        }
    }

    #[test]
    fn exceeding_intervals_bracket_the_dense_truth() {
        let ctrl = vec![
            v2(0.0, 0.0),
            v2(40.0, 0.0),
            v2(50.0, 0.0),
            v2(50.0, 10.0),
            v2(55.0, 90.0),
            v2(120.0, 100.0),
        ];
        let s = BSpline::clamped_uniform(ctrl, 3);
        for sp in s.power_spans() {
            let peak = span_peak(&sp);
            for frac in [0.2, 0.5, 0.9, 1.1] {
                let thr = peak * frac;
                let mut iv = Vec::new();
                span_exceeding(&sp, thr, &mut iv);
                if frac > 1.0 {
                    assert!(iv.is_empty());
                    continue;
                }
                let n = 100_000;
                for k in 0..=n {
                    let t = k as f64 / n as f64;
                    let over = abs_kappa(&sp, t) > thr;
                    let inside = iv.iter().any(|i| i[0] <= t && t <= i[1]);
                    // Within a hair of a crossing either verdict is rounding.
                    let near = iv
                        .iter()
                        .any(|i| (t - i[0]).abs() < 1e-9 || (t - i[1]).abs() < 1e-9);
                    assert!(over == inside || near, "t={t} over={over} iv={iv:?}");
                }
                for i in &iv {
                    for &t in i {
                        if t > 0.0 && t < 1.0 {
                            assert!((abs_kappa(&sp, t) - thr).abs() <= 1e-9 * thr);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn straight_and_huge_spans() {
        let line = BSpline::clamped_uniform(vec![v2(0.0, 0.0), v2(1.0, 1.0), v2(3.0, 3.0)], 2);
        assert_eq!(span_peak(&line.power_spans()[0]), 0.0);
        // Huge coordinates neither panic nor hang.
        let huge = BSpline::clamped_uniform(
            vec![
                v2(0.0, 0.0),
                v2(1e300, 0.0),
                v2(1e300, 1e300),
                v2(0.0, 1e300),
            ],
            3,
        );
        let k = span_peak(&huge.power_spans()[0]);
        assert!(!k.is_nan());
    }
}
