//! Conservative collision tests of spline pieces with the exact [`CollisionChecker`]
//! (arcs: [`crate::geom::fillet::arc_free`]).
//!
//! A polynomial piece lies in the convex hull of its Bézier control points, so within
//! `h` (the farthest inner control point's distance) of the chord between its end
//! points: the capsule of radius `r + h` around that chord contains every disc of
//! radius `r` centred on the piece. Pieces whose capsule is not free are halved
//! (de Casteljau) until they are shorter than `step`, and only a
//! short piece whose capsule still touches an obstacle counts as a collision. So "free"
//! is never wrong, whatever `step`; `step` only bounds how conservative a "not free" is.

use super::bspline::{MAX_DEGREE, SpanPoly};
use crate::collision::CollisionChecker;
use crate::geom::{Vec2, point_segment_dist2};

/// Recursion limit (a piece is halved at most this many times).
const MAX_DEPTH: u32 = 48;

/// Slack covering rounding in the control points (mm).
fn slack(pts: &[Vec2]) -> f64 {
    let scale = pts
        .iter()
        .fold(1.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    1e-9 + 1e-12 * scale
}

/// Whether a spline span keeps radius `r` clear (see the module docs).
pub(crate) fn span_free(checker: &CollisionChecker, poly: &SpanPoly, r: f64, step: f64) -> bool {
    let p = poly.degree;
    let b = poly.bezier();
    let eps = slack(&b[..=p]);
    bezier_free(checker, &b, p, r + eps, step, 0)
}

fn bezier_free(
    checker: &CollisionChecker,
    b: &[Vec2; MAX_DEGREE + 1],
    p: usize,
    r: f64,
    step: f64,
    depth: u32,
) -> bool {
    let (a, e) = (b[0], b[p]);
    let h2 = (1..p)
        .map(|i| point_segment_dist2(b[i], a, e))
        .fold(0.0, f64::max);
    if checker.segment_free(a, e, r + h2.sqrt()) {
        return true;
    }
    let polygon: f64 = (0..p).map(|i| (b[i + 1] - b[i]).norm()).sum();
    if polygon <= step || depth >= MAX_DEPTH {
        return false;
    }
    // de Casteljau at t = 1/2.
    let mut left = [Vec2::zeros(); MAX_DEGREE + 1];
    let mut right = *b;
    left[0] = b[0];
    for (k, l) in left.iter_mut().enumerate().take(p + 1).skip(1) {
        for i in 0..=p - k {
            right[i] = (right[i] + right[i + 1]) * 0.5;
        }
        *l = right[0];
    }
    bezier_free(checker, &left, p, r, step, depth + 1)
        && bezier_free(checker, &right, p, r, step, depth + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;
    use crate::map::GridMap;
    use crate::smooth::BSpline;

    /// A 200×200 map with one obstacle cell at (50, 50)–(51, 51).
    fn dot_map() -> CollisionChecker {
        let (w, h) = (200, 200);
        let mut occ = vec![false; w * h];
        occ[(h - 1 - 50) * w + 50] = true;
        CollisionChecker::new(&GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap())
    }

    #[test]
    fn spans_near_an_obstacle_are_judged_finely() {
        let c = dot_map();
        // A quarter-circle-like span passing the obstacle cell at a known distance.
        let ctrl = vec![v2(30.0, 150.0), v2(30.0, 30.0), v2(150.0, 30.0)];
        let s = BSpline::clamped_uniform(ctrl, 2);
        let poly = s.power_spans()[0];
        // Closest approach of the curve to the cell, by dense sampling.
        let mut dmin = f64::INFINITY;
        for k in 0..=20_000 {
            let q = poly.point(k as f64 / 20_000.0);
            let dx = (50.0 - q.x).max(0.0).max(q.x - 51.0);
            let dy = (50.0 - q.y).max(0.0).max(q.y - 51.0);
            dmin = dmin.min((dx * dx + dy * dy).sqrt());
        }
        assert!(span_free(&c, &poly, dmin - 0.05, 1.0));
        assert!(!span_free(&c, &poly, dmin + 0.01, 1.0));
        // A tiny step judges within a hair of the truth.
        assert!(span_free(&c, &poly, dmin - 0.002, 0.05));
    }
}
