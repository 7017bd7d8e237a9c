//! Small 2D geometry helpers shared by the planners and the smoother.

pub mod fillet;

/// A 2D point or vector in world millimetres.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Builds a [`Vec2`].
#[inline]
pub fn v2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// Unsigned turning angle in [0, π] between direction `a` and direction `b`.
/// Zero-length directions give 0.
#[inline]
pub fn turn_angle(a: Vec2, b: Vec2) -> f64 {
    let cross = a.x * b.y - a.y * b.x;
    let dot = a.dot(&b);
    if cross == 0.0 && dot == 0.0 {
        return 0.0;
    }
    cross.atan2(dot).abs()
}

/// Signed turning angle in (−π, π] from direction `a` to direction `b`
/// (positive = counter-clockwise).
#[inline]
pub fn signed_turn(a: Vec2, b: Vec2) -> f64 {
    let cross = a.x * b.y - a.y * b.x;
    cross.atan2(a.dot(&b))
}

/// Sum of Euclidean segment lengths of a polyline.
pub fn polyline_length(points: &[Vec2]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// Largest turning angle at the interior vertices of a polyline (0 for < 3 points).
pub fn max_turn(points: &[Vec2]) -> f64 {
    points
        .windows(3)
        .map(|w| turn_angle(w[1] - w[0], w[2] - w[1]))
        .fold(0.0, f64::max)
}

/// Squared distance from point `p` to segment `ab`.
pub fn point_segment_dist2(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_angles() {
        assert_eq!(turn_angle(v2(1.0, 0.0), v2(1.0, 0.0)), 0.0);
        assert!(
            (turn_angle(v2(1.0, 0.0), v2(0.0, 1.0)) - std::f64::consts::FRAC_PI_2).abs() < 1e-12
        );
        assert!(
            (signed_turn(v2(1.0, 0.0), v2(0.0, -1.0)) + std::f64::consts::FRAC_PI_2).abs() < 1e-12
        );
        assert!((turn_angle(v2(1.0, 0.0), v2(-1.0, 0.0)) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn segment_distance() {
        assert_eq!(
            point_segment_dist2(v2(0.0, 1.0), v2(-1.0, 0.0), v2(1.0, 0.0)),
            1.0
        );
        assert_eq!(
            point_segment_dist2(v2(3.0, 0.0), v2(-1.0, 0.0), v2(1.0, 0.0)),
            4.0
        );
    }
}
