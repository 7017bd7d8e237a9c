//! Clamped uniform B-splines: exact evaluation (de Boor), hodographs and the
//! per-span power basis used for fast evaluation of the point and its first two
//! derivatives.

use crate::geom::Vec2;

/// Largest supported degree.
pub const MAX_DEGREE: usize = 7;

/// A planar B-spline curve `r(u) = Σ N_{i,p}(u) P_i` over a knot vector.
///
/// A clamped uniform spline (see [`BSpline::clamped_uniform`]) has `p + 1` equal knots
/// at each end and unit-spaced interior knots, so its domain is `[0, n − p]` for `n`
/// control points and each unit interval `[j, j + 1]` is one polynomial span.
///
/// ```
/// use crrt_core::geom::v2;
/// use crrt_core::smooth::BSpline;
/// let s = BSpline::clamped_uniform(
///     vec![v2(0.0, 0.0), v2(1.0, 2.0), v2(3.0, 2.0), v2(4.0, 0.0)], 3);
/// // Clamped ends interpolate the first and last control points.
/// assert_eq!(s.eval(0.0), v2(0.0, 0.0));
/// assert!((s.eval(s.domain().1) - v2(4.0, 0.0)).norm() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    knots: Vec<f64>,
    ctrl: Vec<Vec2>,
}

impl BSpline {
    /// The clamped uniform spline of `degree` (1..=[`MAX_DEGREE`]) over `ctrl`, which
    /// needs at least `degree + 1` points.
    ///
    /// # Panics
    /// If the degree is out of range or there are too few control points (the smoother
    /// validates both before building a spline).
    pub fn clamped_uniform(ctrl: Vec<Vec2>, degree: usize) -> Self {
        assert!(
            (1..=MAX_DEGREE).contains(&degree),
            "degree {degree} out of range"
        );
        assert!(
            ctrl.len() > degree,
            "need at least degree + 1 control points"
        );
        let spans = ctrl.len() - degree;
        let mut knots = Vec::with_capacity(ctrl.len() + degree + 1);
        knots.extend(std::iter::repeat_n(0.0, degree));
        knots.extend((0..=spans).map(|j| j as f64));
        knots.extend(std::iter::repeat_n(spans as f64, degree));
        BSpline {
            degree,
            knots,
            ctrl,
        }
    }

    /// The degree `p`.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The control points.
    pub fn control_points(&self) -> &[Vec2] {
        &self.ctrl
    }

    /// The knot vector.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The parameter domain `[u_p, u_n]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.ctrl.len()])
    }

    /// Number of non-empty knot intervals (polynomial spans).
    pub fn span_count(&self) -> usize {
        self.span_intervals().count()
    }

    /// Index `l` of the knot interval `[t_l, t_{l+1})` holding `u` (the last non-empty
    /// interval for `u` at or past the end), `u` clamped to the domain.
    fn find_interval(&self, u: f64) -> usize {
        let (lo, hi) = (self.degree, self.ctrl.len() - 1);
        if u >= self.knots[hi + 1] {
            // Last non-empty interval.
            let mut l = hi;
            while l > lo && self.knots[l] >= self.knots[l + 1] {
                l -= 1;
            }
            return l;
        }
        if u <= self.knots[lo] {
            let mut l = lo;
            while l < hi && self.knots[l + 1] <= self.knots[l] {
                l += 1;
            }
            return l;
        }
        // Largest l in [lo, hi] with t_l <= u.
        let (mut a, mut b) = (lo, hi + 1);
        while b - a > 1 {
            let mid = (a + b) / 2;
            if self.knots[mid] <= u {
                a = mid
            } else {
                b = mid
            }
        }
        a
    }

    /// The point `r(u)` by de Boor's algorithm (`u` clamped to the domain).
    pub fn eval(&self, u: f64) -> Vec2 {
        let (u0, u1) = self.domain();
        let u = u.clamp(u0, u1);
        let p = self.degree;
        let l = self.find_interval(u);
        de_boor(p, &self.ctrl[l - p..=l], &self.knots[l - p..=l + p + 1], u)
    }

    /// The hodograph `r'(u)` as a spline of degree `p − 1` (for `p ≥ 1`).
    pub fn derivative(&self) -> BSpline {
        let p = self.degree;
        assert!(p >= 1, "the hodograph of a degree-0 spline is not a spline");
        let n = self.ctrl.len();
        let ctrl = (0..n - 1)
            .map(|i| {
                let den = self.knots[i + p + 1] - self.knots[i + 1];
                if den > 0.0 {
                    (self.ctrl[i + 1] - self.ctrl[i]) * (p as f64 / den)
                } else {
                    Vec2::zeros()
                }
            })
            .collect();
        BSpline {
            degree: p - 1,
            knots: self.knots[1..self.knots.len() - 1].to_vec(),
            ctrl,
        }
    }

    /// `(r, r', r'')` at `u` by de Boor on the hodographs: the reference the fast
    /// power-form evaluation is tested against (r'' is 0 for degree 1).
    pub fn eval_derivs(&self, u: f64) -> (Vec2, Vec2, Vec2) {
        let d1 = self.derivative();
        let r1 = if d1.degree == 0 {
            d1.ctrl[d1.find_interval(u)]
        } else {
            d1.eval(u)
        };
        let r2 = if d1.degree >= 1 {
            let d2 = d1.derivative();
            if d2.degree == 0 {
                d2.ctrl[d2.find_interval(u)]
            } else {
                d2.eval(u)
            }
        } else {
            Vec2::zeros()
        };
        (self.eval(u), r1, r2)
    }

    /// Indices `l` of the non-empty knot intervals, in order: power span `j` of
    /// [`Self::power_spans`] is interval `span_intervals()[j]` and depends only on
    /// control points `l − p ..= l`.
    pub fn span_intervals(&self) -> impl Iterator<Item = usize> + '_ {
        (self.degree..self.ctrl.len()).filter(|&l| self.knots[l + 1] > self.knots[l])
    }

    /// All spans in power form (see [`Self::power_span`]).
    pub fn power_spans(&self) -> Vec<SpanPoly> {
        self.span_intervals().map(|l| self.power_span(l)).collect()
    }

    /// Knot interval `l` (with `t_l < t_{l+1}`) in power form. Computed locally from
    /// the `p + 1` control points and `2p + 2` knots it depends on (see
    /// `power_span_local`).
    pub fn power_span(&self, l: usize) -> SpanPoly {
        let p = self.degree;
        power_span_local(p, &self.ctrl[l - p..=l], &self.knots[l - p..=l + p + 1])
    }
}

/// de Boor's algorithm on one knot interval: `pts` are the `q + 1` control points and
/// `kts` the `2q + 2` knots of the interval `[kts[q], kts[q+1]]` holding `u`.
fn de_boor(q: usize, pts: &[Vec2], kts: &[f64], u: f64) -> Vec2 {
    let mut d = [Vec2::zeros(); MAX_DEGREE + 1];
    d[..=q].copy_from_slice(&pts[..=q]);
    for r in 1..=q {
        for j in (r..=q).rev() {
            let den = kts[j + q + 1 - r] - kts[j];
            let a = if den > 0.0 { (u - kts[j]) / den } else { 0.0 };
            d[j] = d[j - 1] * (1.0 - a) + d[j] * a;
        }
    }
    d[q]
}

/// One span in power form from its local data: `pts` the `p + 1` control points and
/// `kts` the `2p + 2` knots of the interval `[kts[p], kts[p+1]]` (non-empty). The
/// coefficients are `c_k = r^(k)(t_l)·h^k / k!`, the exact derivatives at the span start
/// (right limits) from the repeated hodograph construction.
pub(crate) fn power_span_local(p: usize, pts: &[Vec2], kts: &[f64]) -> SpanPoly {
    debug_assert_eq!(pts.len(), p + 1);
    debug_assert_eq!(kts.len(), 2 * p + 2);
    let (a, b) = (kts[p], kts[p + 1]);
    let h = b - a;
    let mut d = [Vec2::zeros(); MAX_DEGREE + 1];
    d[..=p].copy_from_slice(pts);
    let mut c = [Vec2::zeros(); MAX_DEGREE + 1];
    let mut scale = 1.0; // h^k / k!
    for k in 0..=p {
        let q = p - k;
        let kk = &kts[k..2 * p + 2 - k];
        if k > 0 {
            scale *= h / k as f64;
        }
        c[k] = de_boor(q, &d[..=q], kk, a) * scale;
        // Hodograph control points of the next order.
        for i in 0..q {
            let den = kk[i + q + 1] - kk[i + 1];
            d[i] = if den > 0.0 {
                (d[i + 1] - d[i]) * (q as f64 / den)
            } else {
                Vec2::zeros()
            };
        }
    }
    SpanPoly {
        u0: a,
        h,
        degree: p,
        c,
    }
}

/// One polynomial span of a spline in power form, `r(t) = Σ c_k t^k`, `t ∈ [0, 1]`,
/// mapped to the spline parameter by `u = u0 + t·h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpanPoly {
    /// Spline parameter at the span start.
    pub u0: f64,
    /// Parameter length of the span.
    pub h: f64,
    /// Polynomial degree.
    pub degree: usize,
    /// Power-basis coefficients (only `0..=degree` are used).
    pub c: [Vec2; MAX_DEGREE + 1],
}

impl SpanPoly {
    /// The point at local parameter `t`.
    #[inline]
    pub fn point(&self, t: f64) -> Vec2 {
        let mut r = self.c[self.degree];
        for k in (0..self.degree).rev() {
            r = r * t + self.c[k];
        }
        r
    }

    /// `(r, dr/dt, d²r/dt²)` at local parameter `t` (Horner, one pass).
    #[inline]
    pub fn derivs(&self, t: f64) -> (Vec2, Vec2, Vec2) {
        let p = self.degree;
        let mut r = self.c[p];
        let mut d1 = Vec2::zeros();
        let mut d2 = Vec2::zeros();
        for k in (0..p).rev() {
            d2 = d2 * t + d1;
            d1 = d1 * t + r;
            r = r * t + self.c[k];
        }
        (r, d1, d2 * 2.0)
    }

    /// The Bézier (Bernstein) control points of the span on `t ∈ [0, 1]`
    /// (`b_i = Σ_{k≤i} C(i,k)/C(p,k)·c_k`); the span lies in their convex hull.
    pub fn bezier(&self) -> [Vec2; MAX_DEGREE + 1] {
        let p = self.degree;
        let mut b = [Vec2::zeros(); MAX_DEGREE + 1];
        for (i, bi) in b.iter_mut().enumerate().take(p + 1) {
            let mut acc = Vec2::zeros();
            for k in 0..=i {
                acc += self.c[k] * (binomial(i, k) / binomial(p, k));
            }
            *bi = acc;
        }
        b
    }

    /// `|dr/dt|` at `t`.
    #[inline]
    pub fn speed(&self, t: f64) -> f64 {
        let p = self.degree;
        let mut d1 = self.c[p] * p as f64;
        for k in (1..p).rev() {
            d1 = d1 * t + self.c[k] * k as f64;
        }
        d1.norm()
    }
}

/// The binomial coefficient as a float (small arguments).
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Signed curvature `(x'y'' − y'x'')/|r'|³` (0 where the speed vanishes).
#[inline]
pub fn curvature(d1: Vec2, d2: Vec2) -> f64 {
    let s2 = d1.norm_squared();
    if s2 <= 0.0 {
        return 0.0;
    }
    (d1.x * d2.y - d1.y * d2.x) / (s2 * s2.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    fn zigzag(n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                v2(
                    i as f64 * 10.0,
                    if i % 2 == 0 { 0.0 } else { 7.0 + i as f64 },
                )
            })
            .collect()
    }

    #[test]
    fn clamped_ends_interpolate_and_are_tangent() {
        for p in 1..=5 {
            let ctrl = zigzag(9);
            let s = BSpline::clamped_uniform(ctrl.clone(), p);
            let (u0, u1) = s.domain();
            assert!((s.eval(u0) - ctrl[0]).norm() < 1e-12);
            assert!((s.eval(u1) - ctrl[8]).norm() < 1e-12);
            let (_, d0, _) = s.eval_derivs(u0);
            let (_, d1, _) = s.eval_derivs(u1);
            let e0 = ctrl[1] - ctrl[0];
            let e1 = ctrl[8] - ctrl[7];
            assert!((d0.x * e0.y - d0.y * e0.x).abs() < 1e-9 * d0.norm() * e0.norm());
            assert!(d0.dot(&e0) > 0.0);
            assert!((d1.x * e1.y - d1.y * e1.x).abs() < 1e-9 * d1.norm() * e1.norm());
            assert!(d1.dot(&e1) > 0.0);
        }
    }

    #[test]
    fn power_spans_match_de_boor() {
        for p in 2..=MAX_DEGREE {
            let s = BSpline::clamped_uniform(zigzag(12), p);
            let spans = s.power_spans();
            assert_eq!(spans.len(), s.span_count());
            for sp in &spans {
                for k in 0..=8 {
                    let t = k as f64 / 8.0;
                    let u = sp.u0 + t * sp.h;
                    let (r, d1, d2) = s.eval_derivs(u);
                    let (q, e1, e2) = sp.derivs(t);
                    assert!((r - q).norm() < 1e-9, "p={p} u={u}");
                    // Near knots the reference picks the next span; derivatives agree
                    // up to C^(p-1) continuity, so compare inside the span.
                    if k > 0 && k < 8 {
                        assert!((d1 * sp.h - e1).norm() < 1e-8);
                        assert!((d2 * sp.h * sp.h - e2).norm() < 1e-7);
                        assert!((sp.speed(t) - e1.norm()).abs() < 1e-9);
                    }
                    assert!((sp.point(t) - q).norm() < 1e-12);
                }
                // The Bézier form reproduces the span (de Casteljau at a few t).
                let b = sp.bezier();
                for k in 0..=4 {
                    let t = k as f64 / 4.0;
                    let mut d = b;
                    for r in 1..=p {
                        for i in 0..=p - r {
                            d[i] = d[i] * (1.0 - t) + d[i + 1] * t;
                        }
                    }
                    assert!((d[0] - sp.point(t)).norm() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let s = BSpline::clamped_uniform(zigzag(10), 3);
        let (u0, u1) = s.domain();
        let h = 1e-5;
        for k in 1..60 {
            let u = u0 + (u1 - u0) * (k as f64 + 0.37) / 61.0;
            let (_, d1, d2) = s.eval_derivs(u);
            let fd1 = (s.eval(u + h) - s.eval(u - h)) / (2.0 * h);
            let fd2 = (s.eval(u + h) - s.eval(u) * 2.0 + s.eval(u - h)) / (h * h);
            assert!((d1 - fd1).norm() < 1e-6 * (1.0 + d1.norm()));
            assert!((d2 - fd2).norm() < 1e-2 * (1.0 + d2.norm()));
        }
    }

    /// Whether `q` lies in the convex hull of `pts` (small sets; brute force over the
    /// hull's edges from a gift wrap).
    fn in_hull(q: Vec2, pts: &[Vec2]) -> bool {
        let hull = convex_hull(pts);
        if hull.len() < 3 {
            // Degenerate (collinear) hull: the segment between the extreme points.
            let (a, b) = (hull[0], *hull.last().unwrap());
            return crate::geom::point_segment_dist2(q, a, b) < 1e-18;
        }
        (0..hull.len()).all(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
            let e = b - a;
            e.x * (q.y - a.y) - e.y * (q.x - a.x) >= -1e-9 * e.norm()
        })
    }

    fn convex_hull(pts: &[Vec2]) -> Vec<Vec2> {
        let mut p: Vec<Vec2> = pts.to_vec();
        p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        p.dedup();
        if p.len() < 3 {
            return p;
        }
        let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).x * (b - o).y - (a - o).y * (b - o).x;
        let mut lower: Vec<Vec2> = Vec::new();
        for &q in &p {
            while lower.len() >= 2
                && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0
            {
                lower.pop();
            }
            lower.push(q);
        }
        let mut upper: Vec<Vec2> = Vec::new();
        for &q in p.iter().rev() {
            while upper.len() >= 2
                && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0
            {
                upper.pop();
            }
            upper.push(q);
        }
        lower.pop();
        upper.pop();
        lower.extend(upper);
        lower
    }

    #[test]
    fn spans_lie_in_local_convex_hulls() {
        let ctrl = zigzag(11);
        for p in 2..=4 {
            let s = BSpline::clamped_uniform(ctrl.clone(), p);
            for (j, sp) in s.power_spans().iter().enumerate() {
                let local = &ctrl[j..=j + p];
                for k in 0..=50 {
                    let q = sp.point(k as f64 / 50.0);
                    assert!(in_hull(q, local), "p={p} span {j} t={k}");
                    assert!(in_hull(q, &ctrl));
                }
            }
        }
    }

    #[test]
    fn circle_polygon_curvature_approaches_inverse_radius() {
        let r = 100.0;
        let n = 400;
        let ctrl: Vec<Vec2> = (0..=n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::PI;
                v2(r * a.cos(), r * a.sin())
            })
            .collect();
        let s = BSpline::clamped_uniform(ctrl, 3);
        let (u0, u1) = s.domain();
        // Away from the clamped ends the curvature is 1/R within a fraction of a percent.
        for k in 10..=90 {
            let u = u0 + (u1 - u0) * k as f64 / 100.0;
            let (_, d1, d2) = s.eval_derivs(u);
            let kappa = curvature(d1, d2);
            assert!((kappa * r - 1.0).abs() < 1e-3, "kappa {kappa}");
        }
    }
}
