//! A B-spline parametrised by arc length: a table of short parameter intervals with
//! Gauss–Legendre lengths, and `eval(s)` by Hermite interpolation of `t(s)` plus a
//! bracketed Newton correction.

use super::bspline::{BSpline, SpanPoly, curvature};
use super::kappa;
use crate::geom::Vec2;

/// A point of a smooth curve at arc length `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Arc length from the start (mm).
    pub s: f64,
    /// Position (mm).
    pub pos: Vec2,
    /// Heading `atan2(y', x')` in (−π, π] (rad, from +x, counter-clockwise).
    pub heading: f64,
    /// Signed curvature (1/mm, positive turning left).
    pub curvature: f64,
}

/// Sub-interval length of the arc-length table built by the smoother (mm).
pub const TABLE_STEP: f64 = 2.0;

/// 4-point Gauss–Legendre nodes and weights on [0, 1].
const GL4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Arc length of `poly` over `t ∈ [a, b]` by 4-point Gauss–Legendre.
#[inline]
fn gl_length(poly: &SpanPoly, a: f64, b: f64) -> f64 {
    let h = b - a;
    GL4.iter()
        .map(|&(x, w)| w * poly.speed(a + h * x))
        .sum::<f64>()
        * h
}

/// One sub-interval of a span: `t ∈ [t0, t1]`, arc length `len` and the speeds
/// `|dr/dt|` at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    t0: f64,
    t1: f64,
    len: f64,
    v0: f64,
    v1: f64,
}

/// Number of uniform sub-intervals of a span so that pieces are about `step` long
/// (from the largest of 9 sampled speeds, with 10 % slack; at least 2).
fn subdivisions(poly: &SpanPoly, step: f64) -> usize {
    let vmax = (0..=8)
        .map(|k| poly.speed(k as f64 / 8.0))
        .fold(0.0, f64::max);
    ((vmax * 1.1 / step).ceil() as usize).clamp(2, 1 << 20)
}

/// One row of the arc-length table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    span: u32,
    s0: f64,
    piece: Piece,
}

/// A clamped B-spline with its arc-length table (see [`BsplineCurve::eval`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BsplineCurve {
    spline: BSpline,
    spans: Vec<SpanPoly>,
    rows: Vec<Row>,
    /// First row of each span, then the number of rows.
    span_rows: Vec<u32>,
    /// Largest |κ| of each span (exact, see [`kappa`]).
    span_peaks: Vec<f64>,
    length: f64,
    step: f64,
    peak_curvature: f64,
}

impl BsplineCurve {
    /// Tabulates `spline` with sub-intervals about `step` mm long (uniform in the
    /// parameter within each span; [`TABLE_STEP`] is the smoother's choice).
    pub fn new(spline: BSpline, step: f64) -> Self {
        let spans = spline.power_spans();
        let mut rows = Vec::new();
        let mut span_rows = Vec::with_capacity(spans.len() + 1);
        let mut span_peaks = Vec::with_capacity(spans.len());
        let mut s = 0.0;
        for (j, poly) in spans.iter().enumerate() {
            span_rows.push(rows.len() as u32);
            let n = subdivisions(poly, step);
            let (mut t0, mut v0) = (0.0, poly.speed(0.0));
            for i in 1..=n {
                let t1 = if i == n { 1.0 } else { i as f64 / n as f64 };
                let v1 = poly.speed(t1);
                let piece = Piece {
                    t0,
                    t1,
                    len: gl_length(poly, t0, t1),
                    v0,
                    v1,
                };
                rows.push(Row {
                    span: j as u32,
                    s0: s,
                    piece,
                });
                s += piece.len;
                (t0, v0) = (t1, v1);
            }
            span_peaks.push(kappa::span_peak(poly));
        }
        span_rows.push(rows.len() as u32);
        let peak_curvature = span_peaks.iter().copied().fold(0.0, f64::max);
        BsplineCurve {
            spline,
            spans,
            rows,
            span_rows,
            span_peaks,
            length: s,
            step,
            peak_curvature,
        }
    }

    /// The underlying spline.
    pub fn spline(&self) -> &BSpline {
        &self.spline
    }

    /// The spans in power form (span `j` covers knot interval `j + p`).
    pub fn spans(&self) -> &[SpanPoly] {
        &self.spans
    }

    /// Total arc length (mm).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Sub-interval length of the table (mm).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Largest |κ| over the whole curve: exact up to rounding (per span, at its ends and
    /// at the roots of κ's derivative, found to 1e-15 in the span parameter).
    pub fn peak_curvature(&self) -> f64 {
        self.peak_curvature
    }

    /// The arc-length intervals `[s0, s1]` where `|κ| > threshold`, ascending,
    /// disjoint and merged across span joints: exact up to rounding (the ends are the
    /// crossings, found to 1e-15 in the span parameter, converted by the arc-length
    /// table's Gauss–Legendre integral).
    pub fn exceeding(&self, threshold: f64) -> Vec<[f64; 2]> {
        let mut out: Vec<[f64; 2]> = Vec::new();
        let mut local = Vec::new();
        for (j, span) in self.spans.iter().enumerate() {
            if self.span_peaks[j] <= threshold {
                continue;
            }
            local.clear();
            kappa::span_exceeding(span, threshold, &mut local);
            for iv in &local {
                let piece = [self.arc_length_at(j, iv[0]), self.arc_length_at(j, iv[1])];
                match out.last_mut() {
                    Some(last) if last[1] >= piece[0] - 1e-12 * (1.0 + piece[0]) => {
                        last[1] = piece[1].max(last[1]);
                    }
                    _ => out.push(piece),
                }
            }
        }
        out
    }

    /// Arc length at local parameter `t` of span `j` (`t = 0` and `t = 1` give the
    /// table's span ends exactly).
    fn arc_length_at(&self, j: usize, t: f64) -> f64 {
        let (lo, hi) = (self.span_rows[j] as usize, self.span_rows[j + 1] as usize);
        let rows = &self.rows[lo..hi];
        if t >= 1.0 {
            let last = &rows[rows.len() - 1];
            return (last.s0 + last.piece.len).min(self.length);
        }
        let i = rows.partition_point(|r| r.piece.t0 <= t).saturating_sub(1);
        let row = &rows[i];
        if t <= row.piece.t0 {
            return row.s0;
        }
        let ds = gl_length(&self.spans[j], row.piece.t0, t.min(row.piece.t1));
        (row.s0 + ds.min(row.piece.len)).min(self.length)
    }

    /// Position, heading and curvature at arc length `s` (clamped to `[0, length]`;
    /// NaN gives the start). Accurate to about 1e-9 mm in `s`; O(log n) for the
    /// table look-up plus a few polynomial evaluations.
    pub fn eval(&self, s: f64) -> CurvePoint {
        let s = if s.is_nan() {
            0.0
        } else {
            s.clamp(0.0, self.length)
        };
        let i = self.rows.partition_point(|r| r.s0 <= s).saturating_sub(1);
        let row = &self.rows[i];
        let poly = &self.spans[row.span as usize];
        let t = solve_t(poly, &row.piece, s - row.s0);
        let (pos, d1, d2) = poly.derivs(t);
        CurvePoint {
            s,
            pos,
            heading: d1.y.atan2(d1.x),
            curvature: curvature(d1, d2),
        }
    }
}

/// The parameter `t ∈ [t0, t1]` at arc length `ds` into `piece`.
fn solve_t(poly: &SpanPoly, piece: &Piece, ds: f64) -> f64 {
    let Piece {
        t0,
        t1,
        len,
        v0,
        v1,
    } = *piece;
    if len <= 0.0 || ds <= 0.0 {
        return t0;
    }
    if ds >= len {
        return t1;
    }
    let x = ds / len;
    let dt = t1 - t0;
    // Cubic Hermite guess of t(s) with slopes dt/ds = 1/v at both ends.
    let mut t = if v0 > 1e-12 * len / dt && v1 > 1e-12 * len / dt {
        let (m0, m1) = (len / v0, len / v1);
        let (x2, x3) = (x * x, x * x * x);
        t0 * (2.0 * x3 - 3.0 * x2 + 1.0)
            + m0 * (x3 - 2.0 * x2 + x)
            + t1 * (-2.0 * x3 + 3.0 * x2)
            + m1 * (x3 - x2)
    } else {
        t0 + x * dt
    };
    let (mut lo, mut hi) = (t0, t1);
    if !(t > lo && t < hi) {
        t = t0 + x * dt;
    }
    for _ in 0..6 {
        let f = gl_length(poly, t0, t) - ds;
        if f.abs() <= 1e-11 * (1.0 + len) {
            break;
        }
        if f > 0.0 {
            hi = t;
        } else {
            lo = t;
        }
        let v = poly.speed(t);
        let next = if v > 0.0 { t - f / v } else { f64::NAN };
        t = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    fn curve() -> BsplineCurve {
        let ctrl = vec![
            v2(0.0, 0.0),
            v2(50.0, 0.0),
            v2(100.0, 0.0),
            v2(100.0, 6.0),
            v2(100.0, 94.0),
            v2(100.0, 100.0),
            v2(40.0, 100.0),
            v2(0.0, 100.0),
        ];
        BsplineCurve::new(BSpline::clamped_uniform(ctrl, 3), 1.0)
    }

    #[test]
    fn eval_by_arc_length_is_consistent() {
        let c = curve();
        let n = 400;
        let mut prev = c.eval(0.0);
        assert_eq!(prev.pos, v2(0.0, 0.0));
        let mut chords = 0.0;
        for k in 1..=n {
            let p = c.eval(c.length() * k as f64 / n as f64);
            let d = (p.pos - prev.pos).norm();
            // Each step is one n-th of the length, up to the chord/arc difference.
            assert!(d <= c.length() / n as f64 + 1e-9);
            assert!(d >= c.length() / n as f64 * 0.999);
            chords += d;
            prev = p;
        }
        assert!((prev.pos - v2(0.0, 100.0)).norm() < 1e-9);
        assert!((chords - c.length()).abs() < 1e-3 * c.length());
    }

    #[test]
    fn heading_and_curvature_match_finite_differences() {
        let c = curve();
        let h = 1e-3;
        for k in 1..50 {
            let s = c.length() * k as f64 / 50.0;
            let (a, p, b) = (c.eval(s - h), c.eval(s), c.eval(s + h));
            let fd_dir = b.pos - a.pos;
            let fd_heading = fd_dir.y.atan2(fd_dir.x);
            assert!((fd_heading - p.heading).abs() < 1e-5);
            // |dr/ds| = 1 under an arc-length parametrisation.
            assert!((fd_dir.norm() / (2.0 * h) - 1.0).abs() < 1e-6);
            let dturn = crate::geom::signed_turn(p.pos - a.pos, b.pos - p.pos) / h;
            assert!((dturn - p.curvature).abs() < 1e-3 * (1.0 + p.curvature.abs()) + 1e-6);
        }
        assert!(c.peak_curvature() > 0.0);
    }
}
