//! Fillet geometry shared by the planners' `curvature` turn test and the fillet
//! smoother: the bending limits, tangent lengths `R·tan(α/2)`, the arc that rounds a
//! corner, and a conservative test that an arc keeps a radius clear of obstacles.
//!
//! Both the planner and the smoother build on this module, and it depends on neither.

use crate::collision::CollisionChecker;
use crate::geom::{Vec2, signed_turn, turn_angle, v2};

/// Default maximum bend of one section, 2π/3 (the paper's θmax).
pub const DEFAULT_MAX_TURN: f64 = 2.0 * std::f64::consts::PI / 3.0;
/// Default smallest fillet radius L/θmax = 300 / (2π/3) ≈ 143.24 mm.
pub const DEFAULT_MIN_TURN_RADIUS: f64 = 300.0 / DEFAULT_MAX_TURN;

/// Length (mm) down to which an arc near an obstacle is refined by the planner's
/// fillet test: the smoother's default `check_step`, so the planner and the fillet
/// smoother judge an arc alike.
pub const ARC_CHECK_STEP: f64 = 1.0;

/// Recursion limit of [`arc_free`] (an arc is halved at most this many times).
const MAX_DEPTH: u32 = 48;

/// Tangent length of a circular fillet of radius `r` at a corner turning by `alpha`
/// (`None` for a turn of π or more).
pub fn fillet_tangent(alpha: f64, r: f64) -> Option<f64> {
    if alpha >= std::f64::consts::PI - 1e-9 {
        None
    } else {
        Some(r * (alpha * 0.5).tan())
    }
}

/// Tangent length `r·tan(α/2)` of the fillet of radius `r` at a corner entered along
/// `incoming` and left along `outgoing` (any lengths), computed without trigonometry as
/// `r·|u × v| / (|u||v| + u·v)`. 0 for a straight corner or a zero-length direction;
/// `None` for a reversal (no fillet exists).
#[inline]
pub fn tangent_length(incoming: Vec2, outgoing: Vec2, r: f64) -> Option<f64> {
    let cross = incoming.x * outgoing.y - incoming.y * outgoing.x;
    let norms = incoming.norm() * outgoing.norm();
    let dot = incoming.dot(&outgoing);
    if norms == 0.0 || cross == 0.0 && dot >= 0.0 {
        return Some(0.0);
    }
    let denom = norms + dot;
    (denom > 1e-18 * norms).then(|| r * cross.abs() / denom)
}

/// Whether every corner of `path` admits a fillet of radius `r` whose tangent points
/// lie on its two segments: on each segment the tangent lengths of its two end corners
/// sum to at most its length (`start_dir`, if given, makes the start a corner too).
/// False for a reversal.
pub fn fillets_fit(path: &[Vec2], r: f64, start_dir: Option<Vec2>) -> bool {
    first_misfit(path, r, start_dir).is_none()
}

/// The first segment `i` (from `path[i]` to `path[i + 1]`) on which the fillets of
/// radius `r` do not fit (see [`fillets_fit`]); a reversal at corner `k` is reported as
/// the segment into it, `k − 1` (or 0 at the start).
pub fn first_misfit(path: &[Vec2], r: f64, start_dir: Option<Vec2>) -> Option<usize> {
    let n = path.len();
    if n < 2 {
        return None;
    }
    let mut tan = vec![0.0; n];
    for i in 0..n - 1 {
        let inc = if i == 0 {
            start_dir
        } else {
            Some(path[i] - path[i - 1])
        };
        if let Some(inc) = inc {
            match tangent_length(inc, path[i + 1] - path[i], r) {
                Some(t) => tan[i] = t,
                None => return Some(i.saturating_sub(1)),
            }
        }
    }
    (0..n - 1).find(|&i| tan[i] + tan[i + 1] > (path[i + 1] - path[i]).norm() * (1.0 + 1e-12))
}

/// A circular arc: `centre + radius·(cos φ, sin φ)` for φ from `phi0` to
/// `phi0 + sweep` (signed, |sweep| ≤ π).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Centre of the circle.
    pub centre: Vec2,
    /// Radius (mm).
    pub radius: f64,
    /// Polar angle of the start point about the centre.
    pub phi0: f64,
    /// Signed swept angle (positive = counter-clockwise).
    pub sweep: f64,
}

impl Arc {
    /// The point at polar angle `phi` about the centre.
    pub fn at(&self, phi: f64) -> Vec2 {
        self.centre + v2(phi.cos(), phi.sin()) * self.radius
    }
}

/// The fillet of radius `r` at corner `p` entered along `incoming` and left along
/// `outgoing` (any lengths): the arc tangent to both lines at `r·tan(α/2)` from `p`,
/// exactly the arc the fillet smoother draws. `None` for a straight corner (no arc), a
/// reversal or a zero-length direction.
pub fn corner_arc(p: Vec2, incoming: Vec2, outgoing: Vec2, r: f64) -> Option<Arc> {
    let (ui, uo) = (incoming.normalize(), outgoing.normalize());
    let alpha = turn_angle(ui, uo);
    if alpha.is_nan() || alpha <= 1e-12 {
        return None;
    }
    let t = fillet_tangent(alpha, r)?;
    let t_in = p - ui * t;
    let sign = signed_turn(ui, uo).signum();
    let centre = t_in + v2(-ui.y, ui.x) * (sign * r);
    let rel = t_in - centre;
    Some(Arc {
        centre,
        radius: r,
        phi0: rel.y.atan2(rel.x),
        sweep: sign * alpha,
    })
}

/// Whether an arc keeps radius `r` clear of obstacles and the map border.
///
/// An arc of angle `Δ ≤ π` lies within its sagitta `R(1 − cos(Δ/2))` of its chord, so
/// the capsule of radius `r + sagitta` around the chord contains every disc of radius
/// `r` centred on the arc. Arcs whose capsule is not free are halved at the mid-angle
/// until they are shorter than `step`, and only a short piece whose capsule still
/// touches an obstacle counts as a collision. So "free" is never wrong, whatever
/// `step`; `step` only bounds how conservative a "not free" is.
pub fn arc_free(checker: &CollisionChecker, arc: &Arc, r: f64, step: f64) -> bool {
    // Slack covering rounding in the end points.
    let scale = 1.0f64.max(arc.centre.x.abs()).max(arc.centre.y.abs());
    let eps = 1e-9 + 1e-12 * scale + 1e-12 * arc.radius;
    arc_part_free(
        checker,
        arc,
        arc.phi0,
        arc.phi0 + arc.sweep,
        r + eps,
        step,
        0,
    )
}

fn arc_part_free(
    checker: &CollisionChecker,
    arc: &Arc,
    fa: f64,
    fb: f64,
    r: f64,
    step: f64,
    depth: u32,
) -> bool {
    let d = (fb - fa).abs();
    let sagitta = arc.radius * (1.0 - (0.5 * d).cos());
    if checker.segment_free(arc.at(fa), arc.at(fb), r + sagitta) {
        return true;
    }
    if arc.radius * d <= step || depth >= MAX_DEPTH {
        return false;
    }
    let fm = 0.5 * (fa + fb);
    arc_part_free(checker, arc, fa, fm, r, step, depth + 1)
        && arc_part_free(checker, arc, fm, fb, r, step, depth + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::GridMap;

    /// A 200×200 map with one obstacle cell at (50, 50)–(51, 51).
    fn dot_map() -> CollisionChecker {
        let (w, h) = (200, 200);
        let mut occ = vec![false; w * h];
        occ[(h - 1 - 50) * w + 50] = true;
        CollisionChecker::new(&GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap())
    }

    #[test]
    fn arcs_near_an_obstacle_are_judged_finely() {
        let c = dot_map();
        // Circle of radius 30 about (20, 20): the cell's nearest corner (50, 50) is
        // 30·√2 from the centre, so the arc is 30(√2 − 1) from it.
        let arc = Arc {
            centre: v2(20.0, 20.0),
            radius: 30.0,
            phi0: 0.0,
            sweep: std::f64::consts::FRAC_PI_2,
        };
        let d = 30.0 * (std::f64::consts::SQRT_2 - 1.0);
        assert!(arc_free(&c, &arc, d - 0.01, 1.0));
        assert!(!arc_free(&c, &arc, d + 1e-6, 1.0));
    }

    #[test]
    fn tangent_lengths_match_the_trigonometric_form() {
        for deg in [1.0f64, 30.0, 90.0, 120.0, 179.0] {
            let a = deg.to_radians();
            let out = v2(a.cos(), a.sin()) * 7.0;
            let t = tangent_length(v2(3.0, 0.0), out, 100.0).unwrap();
            assert!((t - fillet_tangent(a, 100.0).unwrap()).abs() < 1e-9 * t.max(1.0));
        }
        assert_eq!(tangent_length(v2(1.0, 0.0), v2(2.0, 0.0), 100.0), Some(0.0));
        assert_eq!(tangent_length(v2(1.0, 0.0), v2(-2.0, 0.0), 100.0), None);
    }

    #[test]
    fn corner_arcs_touch_both_lines() {
        let p = v2(100.0, 0.0);
        let arc = corner_arc(p, v2(1.0, 0.0), v2(0.0, 1.0), 50.0).unwrap();
        assert!((arc.centre - v2(50.0, 50.0)).norm() < 1e-12);
        assert!((arc.at(arc.phi0) - v2(50.0, 0.0)).norm() < 1e-12);
        assert!((arc.at(arc.phi0 + arc.sweep) - v2(100.0, 50.0)).norm() < 1e-12);
        assert!(corner_arc(p, v2(1.0, 0.0), v2(1.0, 0.0), 50.0).is_none());
    }

    #[test]
    fn misfits_name_the_segment() {
        let path = [v2(0.0, 0.0), v2(99.0, 0.0), v2(99.0, 100.0)];
        assert_eq!(first_misfit(&path, 100.0, None), Some(0));
        assert!(fillets_fit(&path, 99.0, None));
        assert_eq!(
            first_misfit(&[v2(0.0, 0.0), v2(10.0, 0.0), v2(0.0, 0.0)], 1.0, None),
            Some(0)
        );
    }
}
