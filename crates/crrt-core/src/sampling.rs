//! Samplers: uniform with goal bias (RRT, RRT*) and the exact O(1) truncated Gaussian
//! heuristic bias of continuum-RRT* (Eqs. 10–11).

use crate::geom::{Vec2, v2};
use crate::rng::Rng64;

/// Standard normal CDF Φ(x), accurate in both tails (via `erfc`).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// Inverse standard normal CDF Φ⁻¹(p) for p ∈ (0, 1): Acklam's rational approximation
/// refined by one Halley step on `erfc`, giving close to full double precision.
/// (Coefficients as published, hence the allowed excess precision.)
/// Returns ±∞ at 0 and 1.
#[allow(clippy::excessive_precision)]
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let plow = 0.02425;
    let x = if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // Halley refinement.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// Draws from N(mu, sigma²) truncated to [lo, hi] by inverse CDF: exact and O(1).
/// Requires `lo <= mu <= hi` is *not* needed; any `lo < hi` works while the interval
/// keeps representable probability mass. For many draws from one distribution,
/// [`TruncatedNormal`] computes the CDF bounds once (same results).
pub fn truncated_normal(rng: &mut Rng64, mu: f64, sigma: f64, lo: f64, hi: f64) -> f64 {
    TruncatedNormal::new(mu, sigma, lo, hi).draw(rng)
}

/// N(mu, sigma²) truncated to [lo, hi], with Φ at both bounds computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruncatedNormal {
    mu: f64,
    sigma: f64,
    lo: f64,
    hi: f64,
    /// Standardised bounds, mirrored into the lower tail when `flip`.
    a: f64,
    b: f64,
    flip: bool,
    /// Φ(a), Φ(b).
    fa: f64,
    fb: f64,
}

impl TruncatedNormal {
    /// The distribution (see [`truncated_normal`] for the requirements).
    pub fn new(mu: f64, sigma: f64, lo: f64, hi: f64) -> Self {
        let (a, b) = ((lo - mu) / sigma, (hi - mu) / sigma);
        // Work in the lower tail where Φ is most precise.
        let flip = a > 0.0;
        let (a, b) = if flip { (-b, -a) } else { (a, b) };
        TruncatedNormal {
            mu,
            sigma,
            lo,
            hi,
            a,
            b,
            flip,
            fa: normal_cdf(a),
            fb: normal_cdf(b),
        }
    }

    /// One draw (one uniform number from `rng`).
    pub fn draw(&self, rng: &mut Rng64) -> f64 {
        let u = self.fa + rng.uniform() * (self.fb - self.fa);
        let z = normal_quantile(u).clamp(self.a, self.b);
        let z = if self.flip { -z } else { z };
        (self.mu + self.sigma * z).clamp(self.lo, self.hi)
    }
}

/// How random samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampler {
    /// Uniform over the map, returning the goal itself with probability `goal_bias`.
    Uniform {
        /// Probability of sampling the goal.
        goal_bias: f64,
    },
    /// The heuristic bias: an isotropic Gaussian of std `sigma` centred on the goal,
    /// truncated to the map, mixed with a share `uniform_mix` of uniform samples.
    GoalGaussian {
        /// Bias coefficient ε (mm).
        sigma: f64,
        /// Probability of a uniform sample instead.
        uniform_mix: f64,
        /// Probability of sampling the goal itself (before the mix is drawn).
        goal_bias: f64,
    },
}

impl Sampler {
    /// One sample in the rectangle `[lo, hi]`.
    pub fn sample(&self, rng: &mut Rng64, lo: Vec2, hi: Vec2, goal: Vec2) -> Vec2 {
        let mix = match *self {
            Sampler::GoalGaussian { uniform_mix, .. } => uniform_mix,
            Sampler::Uniform { .. } => 0.0,
        };
        self.sample_with_mix(rng, lo, hi, goal, mix).0
    }

    /// One sample, with the uniform share of `GoalGaussian` overridden by `mix`; also
    /// returns whether the sample came from the Gaussian. For many samples in one
    /// rectangle, [`BoundSampler`] does the same faster.
    pub fn sample_with_mix(
        &self,
        rng: &mut Rng64,
        lo: Vec2,
        hi: Vec2,
        goal: Vec2,
        mix: f64,
    ) -> (Vec2, bool) {
        BoundSampler::new(*self, lo, hi, goal).sample_with_mix(rng, mix)
    }
}

/// A [`Sampler`] bound to the rectangle `[lo, hi]` and a goal, with the truncated
/// Gaussian's CDF bounds computed once: the same draws as [`Sampler::sample_with_mix`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundSampler {
    sampler: Sampler,
    lo: Vec2,
    hi: Vec2,
    goal: Vec2,
    /// The Gaussian's x and y marginals (`GoalGaussian` only).
    axes: Option<[TruncatedNormal; 2]>,
}

impl BoundSampler {
    /// Binds `sampler` to the rectangle and goal.
    pub fn new(sampler: Sampler, lo: Vec2, hi: Vec2, goal: Vec2) -> Self {
        let axes = match sampler {
            Sampler::GoalGaussian { sigma, .. } => Some([
                TruncatedNormal::new(goal.x, sigma, lo.x, hi.x),
                TruncatedNormal::new(goal.y, sigma, lo.y, hi.y),
            ]),
            Sampler::Uniform { .. } => None,
        };
        BoundSampler {
            sampler,
            lo,
            hi,
            goal,
            axes,
        }
    }

    /// See [`Sampler::sample_with_mix`].
    pub fn sample_with_mix(&self, rng: &mut Rng64, mix: f64) -> (Vec2, bool) {
        let (lo, hi, goal) = (self.lo, self.hi, self.goal);
        let uniform = |rng: &mut Rng64| v2(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
        match (self.sampler, &self.axes) {
            (Sampler::GoalGaussian { goal_bias, .. }, Some([ax, ay])) => {
                if goal_bias > 0.0 && rng.uniform() < goal_bias {
                    (goal, true)
                } else if rng.uniform() < mix {
                    (uniform(rng), false)
                } else {
                    let x = ax.draw(rng);
                    let y = ay.draw(rng);
                    (v2(x, y), true)
                }
            }
            (Sampler::Uniform { goal_bias }, _)
            | (Sampler::GoalGaussian { goal_bias, .. }, None) => {
                if rng.uniform() < goal_bias {
                    (goal, false)
                } else {
                    (uniform(rng), false)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_inverts_cdf() {
        for &p in &[
            1e-300,
            1e-12,
            0.001,
            0.02,
            0.3,
            0.5,
            0.77,
            0.99,
            1.0 - 1e-12,
        ] {
            let x = normal_quantile(p);
            let back = normal_cdf(x);
            assert!(((back - p) / p).abs() < 1e-9, "p={p} x={x} back={back}");
        }
    }

    #[test]
    fn truncated_normal_moments_and_bounds() {
        let mut rng = Rng64::new(5);
        let (mu, s, lo, hi) = (990.0, 300.0, 0.0, 1000.0);
        let n = 200_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = truncated_normal(&mut rng, mu, s, lo, hi);
            assert!((lo..=hi).contains(&x));
            sum += x;
        }
        // Mean of a normal truncated to [a, b]: mu + s (φ(a) − φ(b)) / (Φ(b) − Φ(a)).
        let (a, b) = ((lo - mu) / s, (hi - mu) / s);
        let phi = |x: f64| (-x * x / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let want = mu + s * (phi(a) - phi(b)) / (normal_cdf(b) - normal_cdf(a));
        let got = sum / n as f64;
        assert!((got - want).abs() < 2.0, "mean {got} vs {want}");
    }
}
