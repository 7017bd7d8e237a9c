//! Tendon lengths of a section (Eqs. 5, 8) and their inverse (Eq. 9, derived with atan2).
//!
//! Each section is driven by three tendons at distance `r` from the backbone. Tendon
//! `i` (1-based, index `i − 1` here) sits at angle `π/2 + (i−1)·2π/3` from the
//! section's local x axis, so its length is
//! `L_i = L + r·θ·cos(φ + π/2 − (i−1)·2π/3)`: a tendon on the inside of the bend is
//! shorter, one on the outside longer, and the three changes sum to zero.

use std::f64::consts::FRAC_PI_2;

use super::section::{Bend, wrap_angle};
use crate::error::{CrrtError, Result};

/// Number of tendons per section.
pub const TENDONS_PER_SECTION: usize = 3;

/// Angular spacing of the tendons around the backbone (2π/3).
pub const TENDON_SPACING: f64 = 2.0 * std::f64::consts::FRAC_PI_3;

/// The length changes `ΔL_i = r·θ·cos(φ + π/2 − (i−1)·2π/3)` of the three tendons
/// (Eq. 4/5 with the sign convention of Eq. 5). They sum to zero (up to rounding).
///
/// ```
/// use crrt_core::kinematics::{tendon_deltas, Bend};
/// let d = tendon_deltas(Bend::new(1.0, 0.0), 8.0);
/// assert!(d[0].abs() < 1e-15);          // tendon 1 lies in the neutral plane
/// assert!((d[1] - 8.0 * 3f64.sqrt() / 2.0).abs() < 1e-12);
/// assert!((d.iter().sum::<f64>()).abs() < 1e-12);
/// ```
pub fn tendon_deltas(bend: Bend, tendon_radius: f64) -> [f64; 3] {
    let k = tendon_radius * bend.theta;
    std::array::from_fn(|i| k * (bend.phi + FRAC_PI_2 - i as f64 * TENDON_SPACING).cos())
}

/// The three tendon lengths `L_i = L + ΔL_i` of a section (Eq. 8).
pub fn tendon_lengths(bend: Bend, arc_length: f64, tendon_radius: f64) -> [f64; 3] {
    tendon_deltas(bend, tendon_radius).map(|d| arc_length + d)
}

/// A section's bend and backbone length from its three tendon lengths (the inverse of
/// [`tendon_lengths`], Eq. 9).
///
/// With `a = r θ cos φ = (L₂ − L₃)/√3` and `b = r θ sin φ = (L₂ + L₃ − 2 L₁)/3`,
/// θ = √(a² + b²)/r (the paper's `2A/(3r)`) and φ = atan2(b, a); the backbone length
/// is the mean `(L₁ + L₂ + L₃)/3`. Only differences of the lengths enter θ and φ, so
/// there is no cancellation against `L`. The bend is canonical (φ = 0 when θ = 0).
///
/// Contract: for `lengths = tendon_lengths(b, L, r)` with θ ≥ 0 it returns `(b, L)`
/// up to rounding. Errors: `tendon_radius` not finite and > 0, or a non-finite length.
///
/// ```
/// use crrt_core::kinematics::{bend_from_tendons, tendon_lengths, Bend};
/// let b = Bend::new(1.2, -2.5);
/// let (back, len) = bend_from_tendons(tendon_lengths(b, 300.0, 8.0), 8.0).unwrap();
/// assert!((back.theta - 1.2).abs() < 1e-12 && (back.phi + 2.5).abs() < 1e-12);
/// assert!((len - 300.0).abs() < 1e-12);
/// ```
pub fn bend_from_tendons(lengths: [f64; 3], tendon_radius: f64) -> Result<(Bend, f64)> {
    crate::error::check_positive("tendon_radius", tendon_radius)?;
    if let Some(i) = lengths.iter().position(|l| !l.is_finite()) {
        return Err(CrrtError::input(
            "tendon lengths",
            format!("tendon {} has non-finite length {}", i + 1, lengths[i]),
        ));
    }
    let [l1, l2, l3] = lengths;
    let a = (l2 - l3) / 3f64.sqrt();
    let b = (l2 + l3 - 2.0 * l1) / 3.0;
    let theta = a.hypot(b) / tendon_radius;
    let bend = if theta == 0.0 {
        Bend::STRAIGHT
    } else {
        Bend::new(theta, wrap_angle(b.atan2(a)))
    };
    Ok((bend, (l1 + l2 + l3) / 3.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};
    use std::f64::consts::PI;

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0x7e4d_0115),
            failure_persistence: None,
            ..Config::default()
        }
    }

    #[test]
    fn matches_the_papers_eq4_forms() {
        // ΔL₁ = rθ cos(φ + π/2), ΔL₂ = rθ cos(φ − π/6), ΔL₃ = rθ cos(φ − 5π/6).
        let (r, theta, phi) = (8.0, 1.3, 0.4);
        let d = tendon_deltas(Bend::new(theta, phi), r);
        let want = [
            r * theta * (phi + PI / 2.0).cos(),
            r * theta * (phi - PI / 6.0).cos(),
            r * theta * (phi - 5.0 * PI / 6.0).cos(),
        ];
        for i in 0..3 {
            assert!((d[i] - want[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn inner_tendon_shortens() {
        // Bending towards −x (planar right turn, φ = π): tendon 2 (at 210°) is inside.
        let d = tendon_deltas(Bend::new(1.0, PI), 8.0);
        assert!(d[1] < 0.0 && d[2] > 0.0);
    }

    #[test]
    fn straight_section_has_equal_tendons() {
        let l = tendon_lengths(Bend::STRAIGHT, 300.0, 8.0);
        assert_eq!(l, [300.0; 3]);
        let (b, len) = bend_from_tendons(l, 8.0).unwrap();
        assert_eq!(b, Bend::STRAIGHT);
        assert_eq!(len, 300.0);
    }

    #[test]
    fn inverse_rejects_bad_input() {
        let e = bend_from_tendons([300.0; 3], 0.0).unwrap_err();
        assert!(e.to_string().contains("tendon_radius"));
        assert!(bend_from_tendons([300.0, f64::NAN, 300.0], 8.0).is_err());
    }

    #[test]
    fn tiny_bends_have_no_nan() {
        for &theta in &[0.0, 1e-300, 1e-9] {
            let l = tendon_lengths(Bend::new(theta, 1.0), 300.0, 8.0);
            let (b, _) = bend_from_tendons(l, 8.0).unwrap();
            assert!(b.theta.is_finite() && b.phi.is_finite());
        }
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn tendon_changes_sum_to_zero(
            theta in 0.0..=PI,
            phi in -PI..=PI,
            r in 0.1f64..50.0,
        ) {
            let d = tendon_deltas(Bend::new(theta, phi), r);
            prop_assert!(d.iter().sum::<f64>().abs() < 1e-12 * (1.0 + r * theta));
        }

        #[test]
        fn tendon_lengths_round_trip(
            theta in 0.0..=(2.0 * PI / 3.0),
            phi in -PI..=PI,
            len in 10.0f64..1000.0,
            r in 0.5f64..50.0,
        ) {
            let b = Bend::new(theta, phi).normalized();
            let (back, back_len) = bend_from_tendons(tendon_lengths(b, len, r), r).unwrap();
            // Absolute tendon-length rounding is ~ulp(len); θ inherits it over r.
            let tol = 1e-13 * len / r;
            prop_assert!((back.theta - b.theta).abs() < tol);
            prop_assert!((back_len - len).abs() < 1e-12 * len);
            if b.theta > 1e-6 {
                prop_assert!(wrap_angle(back.phi - b.phi).abs() < tol / b.theta);
            }
        }
    }
}
