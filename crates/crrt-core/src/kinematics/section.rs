//! One constant-curvature section (SPEC §2, Eqs. 1, 2 and 7, corrected).
//!
//! A section of arc length `L` bent by θ in the plane at angle φ from its local x axis
//! has the end frame `T = Rz(φ)·Ry(θ)·Rz(−φ)` at
//! `p = (L/θ)·(cos φ (1−cos θ), sin φ (1−cos θ), sin θ)`. The backbone leaves the base
//! along the local z axis. The paper's printed Eq. 1 flips the sign of the y-entries of
//! the rotation (its third column is not the tangent of its own position column); the
//! form here is the one whose third column is the arc's end tangent.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::series::{sinc, versinc, versine};

/// The pose parameters of one section: bending angle θ and bending-plane angle φ.
///
/// The canonical form (see [`Bend::normalized`]) has θ ≥ 0, φ ∈ (−π, π] and φ = 0
/// when θ = 0. The kinematic maps accept any finite values.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Bend {
    /// Bending angle θ (rad), in [0, θmax] for a feasible section.
    pub theta: f64,
    /// Bending-plane angle φ (rad), measured from the local x axis towards local y.
    pub phi: f64,
}

impl Bend {
    /// The straight section (θ = 0, φ = 0).
    pub const STRAIGHT: Bend = Bend {
        theta: 0.0,
        phi: 0.0,
    };

    /// A bend from θ and φ (taken as given, not normalised).
    pub fn new(theta: f64, phi: f64) -> Self {
        Bend { theta, phi }
    }

    /// The bend of the planar case (SPEC §2): signed bend β gives θ = |β|, with φ = 0
    /// for β ≥ 0 (turning left, counter-clockwise in the map) and φ = π for β < 0.
    ///
    /// ```
    /// use crrt_core::kinematics::Bend;
    /// assert_eq!(Bend::from_planar(0.5), Bend::new(0.5, 0.0));
    /// assert_eq!(Bend::from_planar(-0.5), Bend::new(0.5, std::f64::consts::PI));
    /// ```
    pub fn from_planar(beta: f64) -> Self {
        if beta >= 0.0 {
            Bend::new(beta, 0.0)
        } else {
            Bend::new(-beta, PI)
        }
    }

    /// The signed planar bend β of this bend if it lies in the map plane (φ within
    /// [`PLANAR_TOLERANCE`] of 0 or ±π, or θ = 0), else `None`. Inverse of
    /// [`Bend::from_planar`]. A negative θ is handled like its normalised form.
    pub fn as_planar(&self) -> Option<f64> {
        let b = self.normalized();
        if b.theta == 0.0 {
            return Some(0.0);
        }
        if b.phi.abs() <= PLANAR_TOLERANCE {
            Some(b.theta)
        } else if PI - b.phi.abs() <= PLANAR_TOLERANCE {
            Some(-b.theta)
        } else {
            None
        }
    }

    /// The canonical form of the same arc: θ ≥ 0 (a negative θ is the same arc bent
    /// towards φ + π), φ wrapped into (−π, π], and φ = 0 when θ = 0.
    pub fn normalized(&self) -> Self {
        let (theta, phi) = if self.theta < 0.0 {
            (-self.theta, self.phi + PI)
        } else {
            (self.theta, self.phi)
        };
        if theta == 0.0 {
            Bend::STRAIGHT
        } else {
            Bend::new(theta, wrap_angle(phi))
        }
    }
}

/// Angle tolerance (rad) of [`Bend::as_planar`].
pub const PLANAR_TOLERANCE: f64 = 1e-9;

/// Wraps an angle into (−π, π]. Non-finite input is returned unchanged.
///
/// ```
/// use crrt_core::kinematics::wrap_angle;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_angle(-PI), PI);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let w = if (-PI..=PI).contains(&a) {
        a
    } else {
        a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor()
    };
    if w <= -PI {
        w + 2.0 * PI
    } else if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

/// The rotation `R = Rz(φ)·Ry(θ)·Rz(−φ)` of a section's end frame: a rotation by θ
/// about the axis `(−sin φ, cos φ, 0)`. Its third column `(cos φ sin θ, sin φ sin θ,
/// cos θ)` is the backbone's end tangent.
pub fn section_rotation(bend: Bend) -> Rotation3<f64> {
    let (st, ct) = bend.theta.sin_cos();
    let (sp, cp) = bend.phi.sin_cos();
    let v = versine(bend.theta); // 1 − cos θ, without cancellation
    #[rustfmt::skip]
    let m = Matrix3::new(
        1.0 - v * cp * cp, -v * cp * sp,      cp * st,
        -v * cp * sp,      1.0 - v * sp * sp, sp * st,
        -cp * st,          -sp * st,          ct,
    );
    Rotation3::from_matrix_unchecked(m)
}

/// Position of the backbone point at arc length `s` ∈ [0, L] along a section of arc
/// length `arc_length` (Eq. 2 with θ replaced by θ·s/L), in the section's base frame.
///
/// Contract: finite for every finite input; no division by θ (uses [`sinc`],
/// [`versinc`]); at `s = L` it is the translation of [`section_transform`].
pub fn arc_point(bend: Bend, arc_length: f64, s: f64) -> Vector3<f64> {
    let a = if arc_length == 0.0 {
        0.0
    } else {
        bend.theta * (s / arc_length)
    };
    let (sp, cp) = bend.phi.sin_cos();
    let q = s * versinc(a);
    Vector3::new(cp * q, sp * q, s * sinc(a))
}

/// Unit tangent of the backbone at arc length `s` (the derivative of [`arc_point`]
/// with respect to `s`), in the section's base frame.
pub fn arc_tangent(bend: Bend, arc_length: f64, s: f64) -> Vector3<f64> {
    let a = if arc_length == 0.0 {
        0.0
    } else {
        bend.theta * (s / arc_length)
    };
    let (sa, ca) = a.sin_cos();
    let (sp, cp) = bend.phi.sin_cos();
    Vector3::new(cp * sa, sp * sa, ca)
}

/// The homogeneous transform of one bent section (corrected Eq. 1): rotation
/// [`section_rotation`] and translation [`arc_point`] at `s = L`.
///
/// Contract: for every finite θ (including 0 and values near 0) the result is finite;
/// θ = 0 gives the pure translation `(0, 0, L)`.
///
/// ```
/// use crrt_core::kinematics::{section_transform, Bend};
/// let t = section_transform(Bend::new(0.0, 1.0), 300.0);
/// assert_eq!(t.translation.vector, nalgebra::Vector3::new(0.0, 0.0, 300.0));
/// ```
pub fn section_transform(bend: Bend, arc_length: f64) -> IsometryMatrix3<f64> {
    let p = arc_point(bend, arc_length, arc_length);
    IsometryMatrix3::from_parts(Translation3::from(p), section_rotation(bend))
}

/// The pose parameters (θ, φ) of a section from its end transform (Eq. 7, with atan2).
///
/// θ = atan2(|t_xy|, t_z) from the tangent column t = R·ẑ (accurate near 0 and π,
/// unlike `arccos t_z`). φ comes from the direction of the end point's displacement
/// in the base x–y plane, which is `(cos φ, sin φ)·L·(1−cos θ)/θ` and stays
/// informative up to θ = π, where the rotation alone cannot tell φ from φ + π; if that
/// displacement is zero the tangent's x–y direction is used. The result is canonical
/// (θ ∈ [0, π], φ ∈ (−π, π], φ = 0 when θ = 0).
///
/// Contract: for `t = section_transform(b, L)` with `L > 0`, θ ∈ [0, π] and
/// φ ∈ (−π, π], returns `b` up to rounding (and φ = 0 when θ = 0). Transforms that are
/// not a constant-curvature section give the parameters of the tangent and in-plane
/// displacement, with no guarantee.
pub fn bend_from_transform(t: &IsometryMatrix3<f64>) -> Bend {
    let r = t.rotation.matrix();
    let (tx, ty, tz) = (r[(0, 2)], r[(1, 2)], r[(2, 2)]);
    let theta = tx.hypot(ty).atan2(tz);
    if theta == 0.0 {
        return Bend::STRAIGHT;
    }
    let p = &t.translation.vector;
    let phi = if p.x != 0.0 || p.y != 0.0 {
        p.y.atan2(p.x)
    } else {
        ty.atan2(tx)
    };
    Bend::new(theta, wrap_angle(phi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    const L: f64 = 300.0;
    const THETA_MAX: f64 = 2.0 * PI / 3.0;

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0x5ec7_1011),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// `Rz(φ)·Ry(θ)·Rz(−φ)` built from nalgebra's elementary rotations.
    fn reference_rotation(b: Bend) -> Rotation3<f64> {
        let z = Vector3::z_axis();
        let y = Vector3::y_axis();
        Rotation3::from_axis_angle(&z, b.phi)
            * Rotation3::from_axis_angle(&y, b.theta)
            * Rotation3::from_axis_angle(&z, -b.phi)
    }

    fn assert_is_rotation(r: &Rotation3<f64>) {
        let m = r.matrix();
        let err = (m.transpose() * m - Matrix3::identity()).abs().max();
        assert!(err < 1e-14, "RᵀR − I = {err}");
        assert!((m.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn rotation_equals_rz_ry_rz_product() {
        for &theta in &[0.0, 1e-9, 0.3, 1.0, THETA_MAX, PI] {
            for &phi in &[0.0, 0.4, -1.2, PI / 2.0, PI, -3.0] {
                let b = Bend::new(theta, phi);
                let got = section_rotation(b);
                let want = reference_rotation(b);
                assert!((got.matrix() - want.matrix()).abs().max() < 1e-15);
                assert_is_rotation(&got);
            }
        }
    }

    #[test]
    fn third_column_is_the_arc_end_tangent() {
        // Central finite difference of the position along the arc, normalised.
        let h = 1e-4;
        for &theta in &[0.2, 1.0, THETA_MAX, 3.0] {
            for &phi in &[0.3, -2.0, PI / 2.0, 2.5] {
                let b = Bend::new(theta, phi);
                let d = (arc_point(b, L, L + h) - arc_point(b, L, L - h)) / (2.0 * h);
                let tangent = d.normalize();
                let col = section_rotation(b).matrix().column(2).into_owned();
                assert!((tangent - col).norm() < 1e-8, "θ={theta}, φ={phi}");
                assert!((arc_tangent(b, L, L) - col).norm() < 1e-15);
                assert!((d.norm() - 1.0).abs() < 1e-8, "arc-length parametrised");
            }
        }
    }

    #[test]
    fn papers_printed_eq1_tangent_column_is_wrong() {
        // Regression note: Eq. 1 as printed has third column (cφ sθ, −sφ sθ, cθ); for
        // φ ∉ {0, π} it disagrees with the derivative of its own position column.
        let b = Bend::new(1.0, 0.7);
        let printed = Vector3::new(
            b.phi.cos() * b.theta.sin(),
            -b.phi.sin() * b.theta.sin(),
            b.theta.cos(),
        );
        let true_tangent = arc_tangent(b, L, L);
        assert!((printed - true_tangent).norm() > 0.5);
    }

    #[test]
    fn rotation_maps_base_frame_consistently_with_axis_angle() {
        let b = Bend::new(1.1, -0.8);
        let axis = Unit::new_normalize(Vector3::new(-b.phi.sin(), b.phi.cos(), 0.0));
        let aa = Rotation3::from_axis_angle(&axis, b.theta);
        assert!((aa.matrix() - section_rotation(b).matrix()).abs().max() < 1e-15);
    }

    #[test]
    fn straight_and_near_straight_sections_have_no_nan() {
        for &theta in &[0.0, 1e-300, 5e-324, 1e-9, 1e-6, 1e-3] {
            for &phi in &[0.0, 1.0, PI] {
                let t = section_transform(Bend::new(theta, phi), L);
                assert!(t.translation.vector.iter().all(|v| v.is_finite()));
                assert!(t.rotation.matrix().iter().all(|v| v.is_finite()));
                let p = t.translation.vector;
                assert!((p - Vector3::new(0.0, 0.0, L)).norm() <= L * theta + 1e-12);
                let back = bend_from_transform(&t);
                assert!(back.theta.is_finite() && back.phi.is_finite());
                assert!((back.theta - theta).abs() <= 1e-15 + 1e-12 * theta);
            }
        }
        let t = section_transform(Bend::STRAIGHT, L);
        assert_eq!(bend_from_transform(&t), Bend::STRAIGHT);
    }

    #[test]
    fn chord_length_matches_the_circle() {
        // |p| = 2ρ sin(θ/2) with ρ = L/θ.
        for &theta in &[0.1, 1.0, THETA_MAX, PI] {
            let p = section_transform(Bend::new(theta, 0.9), L)
                .translation
                .vector;
            let chord = 2.0 * (L / theta) * (theta / 2.0).sin();
            assert!((p.norm() - chord).abs() < 1e-12);
        }
    }

    #[test]
    fn full_half_turn_keeps_phi() {
        let b = Bend::new(PI, -2.0);
        let back = bend_from_transform(&section_transform(b, L));
        assert!((back.theta - PI).abs() < 1e-12);
        assert!((back.phi - b.phi).abs() < 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        for &a in &[-10.0, -PI, -3.0, 0.0, 3.0, PI, 7.0, 100.0, -PI - 1e-12] {
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} → {w}");
            let k = (a - w) / (2.0 * PI);
            assert!((k - k.round()).abs() < 1e-9);
        }
    }

    #[test]
    fn normalized_bends() {
        assert_eq!(Bend::new(0.0, 2.0).normalized(), Bend::STRAIGHT);
        let n = Bend::new(-0.5, 0.0).normalized();
        assert_eq!(n, Bend::new(0.5, PI));
        assert_eq!(Bend::new(0.5, 0.3).as_planar(), None);
        assert_eq!(Bend::new(0.5, -PI).as_planar(), Some(-0.5));
        assert_eq!(Bend::new(0.0, 0.3).as_planar(), Some(0.0));
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn transform_round_trips_to_bend(
            theta in 0.0..=THETA_MAX,
            phi in -PI..=PI,
            len in 1.0f64..1000.0,
        ) {
            let b = Bend::new(theta, phi).normalized();
            let back = bend_from_transform(&section_transform(b, len));
            prop_assert!((back.theta - b.theta).abs() < 1e-12);
            if b.theta > 1e-12 {
                let dphi = wrap_angle(back.phi - b.phi).abs();
                prop_assert!(dphi < 1e-9, "φ {} → {}", b.phi, back.phi);
            }
            prop_assert!(back.phi > -PI && back.phi <= PI);
        }

        #[test]
        fn section_rotation_is_orthonormal(theta in 0.0..=PI, phi in -PI..=PI) {
            let r = section_rotation(Bend::new(theta, phi));
            let m = r.matrix();
            prop_assert!((m.transpose() * m - Matrix3::identity()).abs().max() < 1e-14);
            prop_assert!((m.determinant() - 1.0).abs() < 1e-14);
        }

        #[test]
        fn planar_bend_round_trips(beta in -THETA_MAX..=THETA_MAX) {
            prop_assert_eq!(Bend::from_planar(beta).as_planar(), Some(beta));
        }
    }
}
