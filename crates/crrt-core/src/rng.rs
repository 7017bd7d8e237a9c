//! The seeded, portable random number generator used everywhere in crrt.

use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A seeded PCG-64 generator (portable: the same seed gives the same stream on
/// every platform), with the few draws crrt needs.
#[derive(Debug, Clone)]
pub struct Rng64(Pcg64Mcg);

impl Rng64 {
    /// A generator seeded from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng64(Pcg64Mcg::seed_from_u64(seed))
    }

    /// A raw 64-bit draw.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A child generator for stream `k`, independent of how many draws were made here.
    pub fn fork(seed: u64, k: u64) -> Self {
        Rng64::new(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17))
    }
}
