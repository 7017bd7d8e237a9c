//! Smoothing of planned paths (SPEC §5, the paper's Section 3.3).
//!
//! Two methods behind one curve type, [`SmoothCurve`]:
//!
//! - **`bspline`** (default): a clamped uniform B-spline (degree 3 by default) whose
//!   control polygon is the path's nodes `A_k` plus local nodes `B_k`, `B_k'` on the two
//!   segments at each interior node, each at `1/m_k` of its segment from `A_k` (Eq. 12,
//!   applied along the segment). `m_k` is chosen per corner, the smallest in
//!   `[m_min, m_max]` that keeps the body radius clear near that corner (more room, more
//!   rounding, lower curvature); a fixed `m` (the paper's 17) is an option.
//! - **`fillet`**: for paths passing the `curvature` turn test, straight lines joined by
//!   circular arcs of radius `R_min`, the shapes constant-curvature sections make.
//!
//! Both are checked against obstacles conservatively with the exact
//! [`CollisionChecker`]: each piece is tested as the capsule around its chord,
//! inflated by how far the piece can stray from the chord (the Bézier hull's width, or
//! an arc's sagitta), halving pieces near obstacles down to `check_step` mm. A curve
//! reported collision-free is clear; one reported colliding may, at worst, be clear by
//! less than that inflation (hundredths of a mm at the default step). Curves are
//! sampled every `ds` mm of arc length with heading and signed curvature into a
//! [`SmoothResult`] (`smooth.json`), and evaluated at any arc length by
//! [`SmoothCurve::eval`] (≈ 0.1 µs per call for splines: table look-up, Hermite guess
//! and a Newton step).

mod adaptive;
mod bspline;
pub(crate) mod check;
mod control;
mod curve;
mod fillet;
mod kappa;
mod params;
mod result;
mod sample;

#[cfg(test)]
mod search_tests;
#[cfg(test)]
mod tests;

pub use bspline::{BSpline, MAX_DEGREE, SpanPoly, curvature};
pub use control::{ControlPolygon, m_candidates};
pub use curve::{BsplineCurve, CurvePoint, TABLE_STEP};
pub use fillet::{FilletCurve, FilletPiece, FilletWalker};
pub use params::{SmoothMethod, SmoothParams};
pub use result::{CURVATURE_LIMIT_TOL, SmoothResult, exceeds_curvature_limit};
pub use sample::SmoothCurve;

use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::geom::fillet::fillets_fit;
use crate::geom::{Vec2, turn_angle};
pub(crate) use result::ResultParts;

/// Most samples a result may hold (`length / ds`), so a tiny `ds` is refused instead of
/// exhausting memory.
pub const MAX_SAMPLES: f64 = 10_000_000.0;

/// A turn closer than this to π (rad) counts as a reversal: no curve of bounded
/// curvature follows it (a fillet would need segments about 2/gap times its radius).
pub const REVERSAL_GAP: f64 = 1e-3;

/// Most points an input path may have. Smoothing holds about 1.15 KB per path point
/// (the arc-length table and the power-form spans), so the limit costs at most about
/// 290 MB (peak RSS of `crrt smooth` on a 249 999-point path; 1.15 GB at the former
/// 1 000 000).
pub const MAX_PATH_POINTS: usize = 250_000;

fn check_sample_count(length: f64, ds: f64) -> Result<()> {
    if !(length.is_finite() && length / ds <= MAX_SAMPLES) {
        return Err(CrrtError::param(
            "ds",
            format!("{ds} mm gives more than {MAX_SAMPLES} samples on a {length} mm curve"),
        ));
    }
    Ok(())
}

/// Smooths `path` (the optimised planner path, start to goal) into a curve that keeps
/// `params.radius` clear of the obstacles of `checker`, and samples it.
///
/// Contract:
/// - the input must have ≥ 2 finite points, no two consecutive equal, no reversal
///   (a turn of π), every point inside the map and every segment clear for the body
///   radius — otherwise `CrrtError::InvalidInput { what: "path", .. }`;
/// - `bspline`: the curve starts at the first node along the first segment and ends at
///   the last node along the last segment; with the default
///   `require_collision_free = true` it is returned only if the conservative dense test
///   proves it clear (`collision_free = true`), otherwise `CrrtError::Infeasible`
///   names the corner that cannot be cleared with `m ≤ m_max`; `m_k` is the smallest
///   candidate (`m_min`, the integers between, `m_max`) found by bisection per corner,
///   which assumes clearance does not get worse as `m` grows;
/// - `fillet`: the path must pass the `curvature` turn test for `min_turn_radius`
///   (else `InvalidInput`); arcs have exactly that radius; collision as above;
/// - with `require_collision_free = false` a colliding curve is returned with
///   `collision_free = false` instead of an error;
/// - `max_curvature` is the exact max of |κ| over the curve and `exceeds_limit` lists
///   where the exact curve exceeds `curvature_limit` (not the samples: a coarse `ds`
///   misses nothing); `samples` are the sampled output;
/// - `auto` judges the B-spline by those exact values.
///
/// ```
/// use crrt_core::geom::v2;
/// use crrt_core::map::GridMap;
/// use crrt_core::collision::CollisionChecker;
/// use crrt_core::smooth::{smooth_path, SmoothParams};
/// let map = GridMap::new(400, 400, 1.0, [0.0, 0.0], vec![false; 400 * 400]).unwrap();
/// let checker = CollisionChecker::new(&map);
/// let path = [v2(30.0, 30.0), v2(200.0, 350.0), v2(370.0, 30.0)];
/// let (curve, res) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
/// assert!(res.collision_free);
/// // Open space: the corner gets the most rounding the search allows (m = m_min).
/// assert_eq!(res.m, vec![2.0]);
/// assert_eq!(res.samples.last().unwrap()[0], curve.length());
/// let sampled = res.samples.iter().map(|s| s[4].abs()).fold(0.0, f64::max);
/// assert!(res.max_curvature >= sampled);
/// ```
pub fn smooth_path(
    path: &[Vec2],
    checker: &CollisionChecker,
    params: &SmoothParams,
) -> Result<(SmoothCurve, SmoothResult)> {
    params.validate()?;
    validate_path(path, checker, params.radius)?;
    let r = params.radius;
    match params.method {
        SmoothMethod::Auto => {
            let with = |method| SmoothParams {
                method,
                ..params.clone()
            };
            let spline = smooth_path(path, checker, &with(SmoothMethod::Bspline));
            if let Ok((_, res)) = &spline
                && res.collision_free
                && res.exceeds_limit.is_empty()
            {
                return spline;
            }
            match smooth_path(path, checker, &with(SmoothMethod::Fillet)) {
                Ok(fillet) if fillet.1.collision_free => Ok(fillet),
                _ => spline,
            }
        }
        SmoothMethod::Bspline => {
            let cands = match params.m {
                Some(m) => vec![m],
                None => m_candidates(params.m_min, params.m_max),
            };
            let out = adaptive::search(path, checker, r, params.check_step, params.degree, &cands);
            if !out.free && params.require_collision_free {
                let k = out.failing.unwrap_or(0);
                let p = path[k];
                let m_top = cands.last().copied().unwrap_or(params.m_max);
                return Err(CrrtError::Infeasible(format!(
                    "no collision-free B-spline: the curve near path node {k} ({:.1}, {:.1}) \
                     comes within {r} mm of an obstacle even with m = {m_top} (raise m_max, \
                     lower the radius or re-plan with more clearance)",
                    p.x, p.y
                )));
            }
            let spline = BSpline::clamped_uniform(out.polygon.points.clone(), params.degree);
            let curve = SmoothCurve::Bspline(BsplineCurve::new(spline, curve::TABLE_STEP));
            check_sample_count(curve.length(), params.ds)?;
            let result = ResultParts {
                curve: &curve,
                control_points: out.polygon.points.iter().map(|p| [p.x, p.y]).collect(),
                collision_free: out.free,
                radius: r,
                m: out.m,
                arc_radii: Vec::new(),
                degree: params.degree,
                ds: params.ds,
                curvature_limit: params.curvature_limit,
            }
            .finish();
            Ok((curve, result))
        }
        SmoothMethod::Fillet => {
            let rmin = params.min_turn_radius;
            if !fillets_fit(path, rmin, None) {
                return Err(CrrtError::input(
                    "path",
                    format!(
                        "method fillet needs a path that passes the curvature turn test for \
                         R_min = {rmin:.3} mm: {} (plan with turn_constraint = curvature, or \
                         use method bspline)",
                        fillet_misfit(path, rmin)
                    ),
                ));
            }
            let fc = FilletCurve::new(path, rmin);
            let failing = fc.first_collision(checker, r, params.check_step);
            if let (Some(k), true) = (failing, params.require_collision_free) {
                let p = path[k];
                return Err(CrrtError::Infeasible(format!(
                    "no collision-free fillet: the arc of radius {rmin:.3} mm at path node {k} \
                     ({:.1}, {:.1}) comes within {r} mm of an obstacle (use method bspline)",
                    p.x, p.y
                )));
            }
            let arc_radii = fc
                .pieces()
                .iter()
                .filter_map(|p| match p {
                    FilletPiece::Arc { radius, .. } => Some(*radius),
                    FilletPiece::Line { .. } => None,
                })
                .collect();
            let curve = SmoothCurve::Fillet(fc);
            check_sample_count(curve.length(), params.ds)?;
            let result = ResultParts {
                curve: &curve,
                control_points: path.iter().map(|p| [p.x, p.y]).collect(),
                collision_free: failing.is_none(),
                radius: r,
                m: Vec::new(),
                arc_radii,
                degree: 0,
                ds: params.ds,
                curvature_limit: params.curvature_limit,
            }
            .finish();
            Ok((curve, result))
        }
    }
}

/// Describes the first segment whose corner tangents do not fit for radius `rmin`.
fn fillet_misfit(path: &[Vec2], rmin: f64) -> String {
    let n = path.len();
    let tan = |k: usize| -> f64 {
        if k == 0 || k + 1 >= n {
            return 0.0;
        }
        let a = turn_angle(path[k] - path[k - 1], path[k + 1] - path[k]);
        rmin * (a * 0.5).tan()
    };
    for i in 0..n - 1 {
        let need = tan(i) + tan(i + 1);
        let have = (path[i + 1] - path[i]).norm();
        if need > have * (1.0 + 1e-12) {
            return format!(
                "segment {i}–{} is {have:.2} mm long but its corners need {need:.2} mm",
                i + 1
            );
        }
    }
    "a corner turns too sharply".to_string()
}

/// Checks an input path: ≥ 2 finite points, no duplicate consecutive points, no
/// reversals, inside the map and clear for radius `r` (segment by segment).
pub fn validate_path(path: &[Vec2], checker: &CollisionChecker, r: f64) -> Result<()> {
    let bad = |reason: String| Err(CrrtError::input("path", reason));
    if path.len() < 2 {
        return bad(format!("needs at least 2 points, got {}", path.len()));
    }
    if path.len() > MAX_PATH_POINTS {
        return bad(format!(
            "has {} points, above the limit of {MAX_PATH_POINTS}",
            path.len()
        ));
    }
    for (i, p) in path.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return bad(format!("point {i} ({}, {}) is not finite", p.x, p.y));
        }
        if !checker.point_free(*p, 0.0) {
            let why = if checker.obstacle_distance(*p, 1.0) == 0.0 {
                "lies in an obstacle"
            } else {
                "lies outside the map"
            };
            return bad(format!("point {i} ({:.3}, {:.3}) {why}", p.x, p.y));
        }
    }
    for i in 0..path.len() - 1 {
        let (a, b) = (path[i], path[i + 1]);
        if (b - a).norm() <= 1e-9 * (1.0 + a.norm()) {
            return bad(format!(
                "points {i} and {} coincide ({:.3}, {:.3})",
                i + 1,
                a.x,
                a.y
            ));
        }
        let turn = if i + 2 < path.len() {
            turn_angle(b - a, path[i + 2] - b)
        } else {
            0.0
        };
        if turn >= std::f64::consts::PI - REVERSAL_GAP {
            return bad(format!(
                "the path reverses at point {} ({:.3}, {:.3}): it turns by {turn:.6} rad, \
                 within {REVERSAL_GAP} rad of a full reversal",
                i + 1,
                b.x,
                b.y
            ));
        }
        if !checker.segment_free(a, b, r) {
            return bad(format!(
                "segment {i}–{} from ({:.1}, {:.1}) to ({:.1}, {:.1}) comes within {r} mm of an \
                 obstacle or the map border",
                i + 1,
                a.x,
                a.y,
                b.x,
                b.y
            ));
        }
    }
    Ok(())
}
