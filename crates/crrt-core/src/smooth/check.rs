//! Conservative collision tests of curve pieces with the exact [`CollisionChecker`].
//!
//! A curve piece of arc length `ℓ` between points `a` and `b` (chord `c = |b − a|`)
//! lies in the ellipse with foci `a`, `b` and major axis `ℓ` (every point `q` on it has
//! `|q − a| + |q − b| ≤ ℓ`), so within `h = √(ℓ² − c²)/2` of the chord. The capsule of
//! radius `r + h` around the chord therefore contains every disc of radius `r` centred
//! on the piece: "free" answers are never wrong, whatever the chord length.

use super::bspline::SpanPoly;
use super::curve::{Piece, for_each_piece};
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// Relative safety on Gauss–Legendre lengths before they enter the ellipse bound.
const LEN_SAFETY: f64 = 1e-7;

/// Half the minor axis of the ellipse bounding a piece of length `len` over `chord`.
#[inline]
pub(crate) fn chord_deviation(len: f64, chord: f64) -> f64 {
    let l = len * (1.0 + LEN_SAFETY) + 1e-12;
    ((l * l - chord * chord).max(0.0)).sqrt() * 0.5
}

/// Whether the disc of radius `r` around every point of the piece from `p0` to `p1`
/// (arc length `len`) is free.
#[inline]
pub(crate) fn piece_free(checker: &CollisionChecker, p0: Vec2, p1: Vec2, len: f64, r: f64) -> bool {
    let h = chord_deviation(len, (p1 - p0).norm());
    checker.segment_free(p0, p1, r + h)
}

/// Slack for the on-segment shortcut (rounding in the control points).
fn slack(pts: &[Vec2]) -> f64 {
    let scale = pts
        .iter()
        .fold(1.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    1e-9 + 1e-12 * scale
}

/// Whether a spline span keeps radius `r` clear. `ctrl` are the span's `p + 1`
/// control points (the span lies in their convex hull), `collinear` says they lie on
/// one path segment by construction.
///
/// Three conservative tests in turn: a collinear span is inside the capsule around its
/// extreme control points; any span is inside the disc around the centroid of its
/// control points reaching the farthest one (accepted when the distance field proves
/// that disc plus `r` clear); otherwise each sub-interval of the dense table is checked
/// by [`piece_free`].
pub(crate) fn span_free(
    checker: &CollisionChecker,
    poly: &SpanPoly,
    ctrl: &[Vec2],
    collinear: bool,
    r: f64,
    step: f64,
) -> bool {
    let eps = slack(ctrl);
    if collinear {
        let (a, b) = (ctrl[0], ctrl[ctrl.len() - 1]);
        let d = b - a;
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        let mut pl = a;
        let mut ph = a;
        for &q in ctrl {
            let x = (q - a).dot(&d);
            if x < lo {
                (lo, pl) = (x, q);
            }
            if x > hi {
                (hi, ph) = (x, q);
            }
        }
        if checker.segment_free(pl, ph, r + eps) {
            return true;
        }
    }
    let n = ctrl.len() as f64;
    let centre = ctrl.iter().fold(Vec2::zeros(), |acc, q| acc + q) / n;
    let reach = ctrl.iter().map(|q| (q - centre).norm()).fold(0.0, f64::max);
    if checker.clearance_lower_bound(centre) >= reach + r + eps {
        return true;
    }
    for_each_piece(poly, step, |pc: &Piece| {
        piece_free(checker, pc.p0, pc.p1, pc.len, r)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    #[test]
    fn deviation_bound_covers_a_circular_arc() {
        // Arc of radius 10 over 60°: sagitta R(1 − cos 30°).
        let r: f64 = 10.0;
        let a = std::f64::consts::FRAC_PI_3;
        let len = r * a;
        let chord = 2.0 * r * (a / 2.0).sin();
        let sagitta = r * (1.0 - (a / 2.0).cos());
        let h = chord_deviation(len, chord);
        assert!(h >= sagitta && h < 1.3 * sagitta, "{h} vs {sagitta}");
        // A straight piece gets (almost) no inflation.
        assert!(chord_deviation(1.0, 1.0) < 1e-3);
        let _ = v2(0.0, 0.0);
    }
}
