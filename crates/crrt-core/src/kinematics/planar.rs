//! The planar case (SPEC §2 "Planar case"): sections bending in the map plane.
//!
//! A section's local z axis is its heading in the map and its local x axis is the
//! heading's left normal, so the map plane is the local x–z plane and φ ∈ {0, π}. A
//! signed bend β ∈ [−θmax, θmax] turns left (counter-clockwise) for β > 0. From a pose
//! (x, y, ψ) an arc of length `L` and bend β ends at
//! `(x, y) + (L/β)·(sin(ψ+β) − sin ψ, cos ψ − cos(ψ+β))` with heading ψ + β, evaluated
//! here in the equivalent singularity-free chord form
//! `(x, y) + L·sinc(β/2)·(cos(ψ + β/2), sin(ψ + β/2))`.

use serde::{Deserialize, Serialize};

use super::series::sin_cos_sinc;
use crate::geom::{Vec2, v2};

/// A pose in the map plane: position (mm) and heading ψ (rad, counter-clockwise from
/// the world x axis; not wrapped, so headings stay continuous along a body).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x (mm).
    pub x: f64,
    /// y (mm).
    pub y: f64,
    /// Heading ψ (rad).
    pub heading: f64,
}

impl Pose2 {
    /// A pose from its parts.
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        Pose2 { x, y, heading }
    }

    /// A pose at `position` with `heading`.
    pub fn at(position: Vec2, heading: f64) -> Self {
        Pose2::new(position.x, position.y, heading)
    }

    /// The position as a vector.
    pub fn position(&self) -> Vec2 {
        v2(self.x, self.y)
    }

    /// The unit heading direction `(cos ψ, sin ψ)`.
    pub fn direction(&self) -> Vec2 {
        let (s, c) = self.heading.sin_cos();
        v2(c, s)
    }

    /// The pose moved `distance` straight ahead along its heading.
    pub fn advanced(&self, distance: f64) -> Pose2 {
        Pose2::at(self.position() + self.direction() * distance, self.heading)
    }
}

/// Point at arc length `s` along a planar arc of total length `arc_length` and signed
/// bend `beta` starting at `pose` (the local bend at `s` is `β·s/L`).
///
/// Contract: finite for every finite input, including β = 0 (straight) and `L = 0`
/// with `s = 0`; equals the closed form `(L/β)(sin(ψ+β) − sin ψ, cos ψ − cos(ψ+β))`
/// at `s = L`.
pub fn planar_arc_point(pose: Pose2, arc_length: f64, beta: f64, s: f64) -> Vec2 {
    let a = if arc_length == 0.0 {
        0.0
    } else {
        beta * (s / arc_length)
    };
    // The chord turned by a/2 from the heading: one sin_cos of a/2 gives its direction
    // (the heading's rotated) and its length.
    let (sh, ch, k) = sin_cos_sinc(0.5 * a);
    pose.position() + rotate(pose.direction(), ch, sh) * (s * k)
}

/// `v` turned counter-clockwise by the angle whose cosine and sine are `c` and `s`.
#[inline(always)]
pub(crate) fn rotate(v: Vec2, c: f64, s: f64) -> Vec2 {
    v2(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// End pose of a planar arc of length `arc_length` and signed bend `beta` from `pose`:
/// position [`planar_arc_point`] at `s = L`, heading ψ + β.
///
/// ```
/// use crrt_core::kinematics::{planar_arc_end, Pose2};
/// use std::f64::consts::FRAC_PI_2;
/// // A quarter circle of radius 100 turning left from the origin heading +x.
/// let end = planar_arc_end(Pose2::new(0.0, 0.0, 0.0), 100.0 * FRAC_PI_2, FRAC_PI_2);
/// assert!((end.x - 100.0).abs() < 1e-12 && (end.y - 100.0).abs() < 1e-12);
/// assert_eq!(end.heading, FRAC_PI_2);
/// ```
pub fn planar_arc_end(pose: Pose2, arc_length: f64, beta: f64) -> Pose2 {
    Pose2::at(
        planar_arc_point(pose, arc_length, beta, arc_length),
        pose.heading + beta,
    )
}

/// End pose of one planar section from `pose`: a straight connector of length
/// `connector_length` followed by an arc of length `arc_length` and bend `beta`.
pub fn planar_section_end(pose: Pose2, connector_length: f64, arc_length: f64, beta: f64) -> Pose2 {
    planar_arc_end(pose.advanced(connector_length), arc_length, beta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn matches_the_closed_form_for_nonzero_bends() {
        let pose = Pose2::new(12.0, -7.0, 0.8);
        for &beta in &[2.0 * PI / 3.0, 1.0, 0.01, -0.3, -2.0] {
            let l = 300.0;
            let end = planar_arc_end(pose, l, beta);
            let (psi, r) = (pose.heading, l / beta);
            let x = pose.x + r * ((psi + beta).sin() - psi.sin());
            let y = pose.y + r * (psi.cos() - (psi + beta).cos());
            assert!(
                (end.x - x).abs() < 1e-9 && (end.y - y).abs() < 1e-9,
                "β={beta}"
            );
            assert_eq!(end.heading, psi + beta);
        }
    }

    #[test]
    fn straight_and_tiny_bends_are_finite() {
        let pose = Pose2::new(1.0, 2.0, -0.4);
        for &beta in &[0.0, -0.0, 1e-300, -1e-300, 1e-9, -1e-9] {
            let end = planar_arc_end(pose, 300.0, beta);
            assert!(end.x.is_finite() && end.y.is_finite());
            let straight = pose.advanced(300.0);
            assert!((end.position() - straight.position()).norm() < 300.0 * beta.abs() + 1e-12);
        }
    }

    #[test]
    fn left_turn_is_counter_clockwise() {
        let end = planar_arc_end(Pose2::new(0.0, 0.0, 0.0), 300.0, 1.0);
        assert!(end.y > 0.0);
        let end = planar_arc_end(Pose2::new(0.0, 0.0, 0.0), 300.0, -1.0);
        assert!(end.y < 0.0);
    }

    #[test]
    fn points_lie_on_the_circle() {
        let pose = Pose2::new(5.0, 5.0, 1.0);
        let (l, beta) = (300.0, 1.7);
        let r = l / beta;
        // Centre on the left normal at distance r.
        let centre = pose.position() + v2(-pose.heading.sin(), pose.heading.cos()) * r;
        for k in 0..=10 {
            let p = planar_arc_point(pose, l, beta, l * k as f64 / 10.0);
            assert!(((p - centre).norm() - r).abs() < 1e-10);
        }
    }

    #[test]
    fn section_end_adds_the_connector() {
        let end = planar_section_end(Pose2::new(0.0, 0.0, 0.0), 15.0, 300.0, 0.0);
        assert!((end.x - 315.0).abs() < 1e-12 && end.y.abs() < 1e-12);
    }
}
