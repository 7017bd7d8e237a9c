//! Singularity-free helpers for arcs whose bend angle may be zero.
//!
//! Every constant-curvature formula has the form `(L/θ)·f(θ)` with `f(0) = 0`. Written
//! through [`sinc`] and [`versinc`] it never divides by θ near 0 and stays accurate to a
//! few ulps for every θ, including θ = 0, subnormal θ and θ = π.

/// Below this |x|, [`sinc`] uses its Taylor series (truncation error < x⁶/5040 ≈ 2e-22).
pub const SERIES_THRESHOLD: f64 = 1e-3;

/// `sin(x)/x`, with `sinc(0) = 1`.
///
/// Contract: finite for every finite `x`, even in `x`, accurate to ~2 ulps. Below
/// [`SERIES_THRESHOLD`] it evaluates `1 − x²/6 + x⁴/120`, so it never divides by a
/// small number.
///
/// ```
/// use crrt_core::kinematics::sinc;
/// assert_eq!(sinc(0.0), 1.0);
/// assert!((sinc(std::f64::consts::PI / 2.0) - 2.0 / std::f64::consts::PI).abs() < 1e-15);
/// ```
#[inline]
pub fn sinc(x: f64) -> f64 {
    if x.abs() < SERIES_THRESHOLD {
        let x2 = x * x;
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)
    } else {
        x.sin() / x
    }
}

/// `(sin x, cos x, sinc x)` from one `sin_cos` (for a chord of half-angle `x`: its
/// direction turned by `x` and its length factor); `sinc x` exactly as [`sinc`] below
/// [`SERIES_THRESHOLD`], `sin x / x` above it.
///
/// ```
/// use crrt_core::kinematics::{sin_cos_sinc, sinc};
/// let (s, c, k) = sin_cos_sinc(0.7);
/// assert_eq!((s, c), 0.7f64.sin_cos());
/// assert!((k - sinc(0.7)).abs() < 1e-16);
/// assert_eq!(sin_cos_sinc(1e-4).2, sinc(1e-4));
/// ```
#[inline]
pub fn sin_cos_sinc(x: f64) -> (f64, f64, f64) {
    let (s, c) = x.sin_cos();
    let k = if x.abs() < SERIES_THRESHOLD {
        sinc(x)
    } else {
        s / x
    };
    (s, c, k)
}

/// `(1 − cos x)/x`, with value 0 at `x = 0`.
///
/// Contract: finite for every finite `x`, odd in `x`. Evaluated as
/// `sin(x/2)·sinc(x/2)` (from `1 − cos x = 2 sin²(x/2)`), which has neither the
/// cancellation of `1 − cos x` near 0 nor a division by a small `x`.
///
/// ```
/// use crrt_core::kinematics::versinc;
/// assert_eq!(versinc(0.0), 0.0);
/// assert!((versinc(1e-9) - 0.5e-9).abs() < 1e-24);
/// ```
#[inline]
pub fn versinc(x: f64) -> f64 {
    let h = 0.5 * x;
    h.sin() * sinc(h)
}

/// `1 − cos x` without cancellation near 0 (as `2 sin²(x/2)`).
#[inline]
pub fn versine(x: f64) -> f64 {
    let s = (0.5 * x).sin();
    2.0 * s * s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinc_matches_direct_formula_away_from_zero() {
        for &x in &[1e-3, 2e-3, 0.1, 1.0, 2.0, std::f64::consts::PI, -0.7] {
            let direct = f64::sin(x) / x;
            assert!((sinc(x) - direct).abs() <= 1e-15, "x = {x}");
        }
    }

    #[test]
    fn sinc_is_continuous_at_the_series_threshold() {
        let below = sinc(SERIES_THRESHOLD * (1.0 - 1e-12));
        let above = sinc(SERIES_THRESHOLD);
        assert!((below - above).abs() < 1e-15);
    }

    #[test]
    fn versinc_matches_direct_formula_away_from_zero() {
        for &x in &[0.1, 1.0, 2.0, std::f64::consts::PI, -0.7] {
            let direct = (1.0 - f64::cos(x)) / x;
            assert!((versinc(x) - direct).abs() <= 1e-15, "x = {x}");
        }
    }

    #[test]
    fn tiny_arguments_give_no_nan() {
        for &x in &[0.0, -0.0, 1e-300, 5e-324, 1e-9, -1e-9, 1e-4] {
            assert!(sinc(x).is_finite());
            assert!(versinc(x).is_finite());
            assert!(versine(x).is_finite());
            assert!((sinc(x) - 1.0).abs() < 1e-8);
            // versinc(x) = x/2 − x³/24 + …
            assert!((versinc(x) - x / 2.0).abs() <= x.abs().powi(3) / 20.0);
        }
    }
}
