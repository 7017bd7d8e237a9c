//! [`SmoothCurve`]: the one curve type behind both methods, evaluated by arc length.

use super::bspline::{BSpline, MAX_DEGREE};
use super::curve::{BsplineCurve, CurvePoint, TABLE_STEP};
use super::fillet::FilletCurve;
use super::{SmoothMethod, SmoothResult};
use crate::error::{CrrtError, Result};
use crate::geom::v2;

/// A smoothed trajectory parametrised by arc length, from either method.
///
/// ```
/// use crrt_core::geom::v2;
/// use crrt_core::map::GridMap;
/// use crrt_core::collision::CollisionChecker;
/// use crrt_core::smooth::{smooth_path, SmoothParams};
/// let map = GridMap::new(300, 300, 1.0, [0.0, 0.0], vec![false; 300 * 300]).unwrap();
/// let checker = CollisionChecker::new(&map);
/// let path = [v2(30.0, 30.0), v2(250.0, 40.0), v2(260.0, 260.0)];
/// let (curve, _) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
/// let end = curve.eval(curve.length());
/// assert!((end.pos - v2(260.0, 260.0)).norm() < 1e-9);
/// // Samples every 10 mm by arc length, the last one exactly at the end.
/// let pts = curve.sample(10.0);
/// assert_eq!(pts.last().unwrap().s, curve.length());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum SmoothCurve {
    /// A clamped B-spline with its arc-length table.
    Bspline(BsplineCurve),
    /// Lines and circular arcs.
    Fillet(FilletCurve),
}

impl SmoothCurve {
    /// Rebuilds the exact curve a [`SmoothResult`] describes (e.g. read back from
    /// `smooth.json`): the clamped spline of `degree` over `control_points`, or the
    /// fillet of the path `control_points` with its `arc_radii`. Refuses documents that
    /// are inconsistent (bad degree or point count, non-finite points, unequal radii,
    /// or a rebuilt length that differs from `length`) with
    /// `CrrtError::InvalidInput { what: "smooth", .. }`.
    pub fn from_result(res: &SmoothResult) -> Result<SmoothCurve> {
        let bad = |reason: String| Err(CrrtError::input("smooth", reason));
        let pts: Vec<_> = res.control_points.iter().map(|p| v2(p[0], p[1])).collect();
        if pts.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return bad("control points must be finite".into());
        }
        let curve = match res.method {
            SmoothMethod::Auto => {
                return bad("`method` must name the curve built: bspline or fillet".into());
            }
            SmoothMethod::Bspline => {
                if !(2..=MAX_DEGREE).contains(&res.degree) || pts.len() <= res.degree {
                    return bad(format!(
                        "a degree-{} spline over {} control points is not supported",
                        res.degree,
                        pts.len()
                    ));
                }
                let spline = BSpline::clamped_uniform(pts, res.degree);
                SmoothCurve::Bspline(BsplineCurve::new(spline, TABLE_STEP))
            }
            SmoothMethod::Fillet => {
                if pts.len() < 2 || pts.windows(2).any(|w| w[0] == w[1]) {
                    return bad("a fillet needs at least 2 distinct consecutive points".into());
                }
                let r = res.arc_radii.first().copied().unwrap_or(1.0);
                if !(r.is_finite() && r > 0.0) || res.arc_radii.iter().any(|&q| q != r) {
                    return bad("arc_radii must be one positive radius repeated".into());
                }
                SmoothCurve::Fillet(FilletCurve::new(&pts, r))
            }
        };
        let len = curve.length();
        if !len.is_finite() || (len - res.length).abs() > 1e-6 * (1.0 + len) || res.length.is_nan()
        {
            return bad(format!(
                "the control points give a curve of length {len:.3} mm, not {:.3}",
                res.length
            ));
        }
        Ok(curve)
    }

    /// Which method built the curve.
    pub fn method(&self) -> SmoothMethod {
        match self {
            SmoothCurve::Bspline(_) => SmoothMethod::Bspline,
            SmoothCurve::Fillet(_) => SmoothMethod::Fillet,
        }
    }

    /// Total arc length (mm).
    pub fn length(&self) -> f64 {
        match self {
            SmoothCurve::Bspline(c) => c.length(),
            SmoothCurve::Fillet(c) => c.length(),
        }
    }

    /// Position, heading and signed curvature at arc length `s`, clamped to
    /// `[0, length]` (NaN gives the start). Cheap enough to call per body point.
    #[inline]
    pub fn eval(&self, s: f64) -> CurvePoint {
        match self {
            SmoothCurve::Bspline(c) => c.eval(s),
            SmoothCurve::Fillet(c) => c.eval(s),
        }
    }

    /// Largest |κ| over the whole curve, exact up to rounding (fillets: 1/radius or 0;
    /// splines: per polynomial span at its ends and the roots of κ's derivative). At
    /// least the max over any sampling.
    pub fn peak_curvature(&self) -> f64 {
        match self {
            SmoothCurve::Bspline(c) => c.peak_curvature(),
            SmoothCurve::Fillet(c) => c.peak_curvature(),
        }
    }

    /// The arc-length intervals `[s0, s1]` where the curve's `|κ| > threshold`,
    /// ascending and disjoint, from the exact curve (not from samples): fillets' arcs,
    /// or the splines' exact crossings.
    pub fn exceeding(&self, threshold: f64) -> Vec<[f64; 2]> {
        match self {
            SmoothCurve::Bspline(c) => c.exceeding(threshold),
            SmoothCurve::Fillet(c) => c.exceeding(threshold),
        }
    }

    /// The arc lengths `0, ds, 2ds, …` below the length, then the length itself
    /// (`ds > 0`; a point closer than 1e-9·ds to the end is replaced by the end; the
    /// start and the end are always both there, however large `ds`).
    pub fn sample_positions(&self, ds: f64) -> Vec<f64> {
        let len = self.length();
        let n = ((len / ds) - 1e-9).ceil().max(1.0) as usize;
        let mut v: Vec<f64> = (0..n).map(|i| i as f64 * ds).collect();
        v.push(len);
        v
    }

    /// Points every `ds` mm by arc length, the last one exactly at the end
    /// (see [`Self::sample_positions`]).
    pub fn sample(&self, ds: f64) -> Vec<CurvePoint> {
        self.sample_positions(ds)
            .into_iter()
            .map(|s| self.eval(s))
            .collect()
    }
}
