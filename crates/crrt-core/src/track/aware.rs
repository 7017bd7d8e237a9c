//! Obstacle-aware swarm (beyond the paper): a step whose posture still touches after
//! the local repair is solved again by a particle swarm on `G = F + μ·Σ_k ρ_k²`, where
//! `ρ_k = max(0, c − clearance(P_k))` is body point k's penetration into the clearance
//! `c` (the body radius, [`SAFETY`](super::repair::SAFETY) and one map cell), measured
//! on the map's sampled clearance ([`DistanceGrid`]: an evaluation costs about as much
//! as one of F). The global search can find postures on the other side of the curve
//! that a local descent from the touching posture cannot reach; the tracker then
//! polishes its best with the exact repair descent and keeps it only if the exact
//! capsule check finds it clear and its errors stay within the repair's bounds.

use super::cost::StepProblem;
use crate::collision::DistanceGrid;
use crate::error::Result;
use crate::geom::Vec2;
use crate::pso::{self, PsoConfig, PsoResult};

/// Weight μ of the penetration term (1/mm), as in the repair: 1 mm of penetration
/// costs 10 mm of F.
const PENALTY: f64 = 10.0;

/// What the obstacle-aware swarm keeps clear: body points `first..` with clearance
/// `target` on `grid`, `radius` being the body's.
pub(crate) struct Aware<'a> {
    pub grid: &'a DistanceGrid,
    pub target: f64,
    pub radius: f64,
    pub first: usize,
}

impl Aware<'_> {
    /// Body point k's penalty at `p`.
    #[inline]
    fn penalty(&self, k: usize, p: Vec2) -> f64 {
        if k < self.first {
            return 0.0;
        }
        let rho = (self.target - self.grid.clearance(p)).max(0.0);
        PENALTY * rho * rho
    }

    /// `G` of `betas` on `problem`, in full (the swarm's evaluations stop early; the
    /// tests compare its result with the swarm's on this).
    #[cfg(test)]
    pub fn cost(&self, problem: &StepProblem<'_>, betas: &[f64]) -> f64 {
        problem.cost_plus(betas, |k, p| self.penalty(k, p))
    }

    /// Deepest penetration (mm) of the checked body points of `betas` into the body
    /// radius, on the grid (negative when every point clears it).
    pub fn depth(&self, problem: &StepProblem<'_>, betas: &[f64]) -> f64 {
        let mut least = f64::INFINITY;
        problem.cost_plus(betas, |k, p| {
            if k >= self.first {
                least = least.min(self.grid.clearance(p));
            }
            0.0
        });
        self.radius - least
    }

    /// The swarm of `config` on `G`, started from `starts` (at most the swarm's size;
    /// the rest start at random). Deterministic: `config.parallel` should be off.
    pub fn minimize(
        &self,
        problem: &StepProblem<'_>,
        config: &PsoConfig,
        bounds: &[(f64, f64)],
        starts: &[&[f64]],
    ) -> Result<PsoResult> {
        let starts = &starts[..starts.len().min(config.particles)];
        // Each evaluation stops once it cannot beat its particle's best: the result
        // is `pso::minimize`'s with `cost`, bit for bit.
        let capped =
            |b: &[f64], cap: f64| problem.cost_plus_capped(b, cap, |k, p| self.penalty(k, p));
        pso::minimize_capped(config, bounds, starts, capped, &mut |_, _| true)
    }
}
