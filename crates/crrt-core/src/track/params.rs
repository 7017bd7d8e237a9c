//! [`TrackParams`]: the parameters of follow-the-leader tracking.

use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result, check_non_negative, check_positive};
use crate::pso::PsoConfig;

/// Upper bound on the number of feed steps of one run (guards against a tiny
/// `feed_step` asking for an absurd amount of work and memory).
pub const MAX_STEPS: usize = 1_000_000;

/// The default swarm patience of tracking: iterations without a strict improvement of
/// the swarm's best after which a step's swarm stops.
pub const DEFAULT_PATIENCE: usize = 20;

/// Parameters of [`track`](super::track). The defaults: a 10 mm feed, λ = 1 and a
/// 40-particle swarm run for at most 100 iterations (crrt's choices: the paper gives
/// none of these numbers), plus what is beyond the paper: the warm start, the local
/// refinement, the collision repair, and a swarm that stops after [`DEFAULT_PATIENCE`]
/// iterations without improvement (a third of the work for the same errors on the
/// tracking benchmark; the warm-started, descended particle is usually the best
/// already). The paper's plain swarm is [`Preset::Paper`](crate::preset::Preset::Paper)'s
/// `track()`: all four off.
///
/// ```
/// use crrt_core::pso::PsoConfig;
/// use crrt_core::track::TrackParams;
/// let p = TrackParams::default();
/// assert_eq!((p.feed_step, p.lambda, p.seed), (10.0, 1.0, 0));
/// assert_eq!(p.pso, PsoConfig { patience: Some(20), ..PsoConfig::default() });
/// assert_eq!((p.pso.particles, p.pso.iterations), (40, 100));
/// assert!(p.include_body && p.warm_start && p.parallel && p.refine && p.repair && p.timings);
/// assert!(!p.check_feeder);
/// p.validate().unwrap();
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrackParams {
    /// Distance the tip advances along the trajectory per step (mm, > 0). The first step
    /// is at the trajectory's start, the last exactly at its end. Default 10.
    pub feed_step: f64,
    /// Weight λ of the tip error in the cost `F = E_path + λ·E_tip` (Eq. 18; ≥ 0).
    /// Default 1.
    pub lambda: f64,
    /// The particle swarm run at every step (validated; its `seed` is not used, each
    /// step's swarm seed derives from [`TrackParams::seed`], and its `parallel` is not
    /// used: parallelism is across steps, see [`TrackParams::parallel`]). Default:
    /// [`PsoConfig::default`] with `patience` [`DEFAULT_PATIENCE`] (`None` runs every
    /// iteration, as the paper's standard PSO does).
    pub pso: PsoConfig,
    /// Seed of the run: step `i`'s swarm is seeded from `(seed, i)`. Default 0.
    pub seed: u64,
    /// Store the body points of every step in the result (for plotting). Default true.
    pub include_body: bool,
    /// Start each step's swarm with an informed particle besides the random ones, the
    /// bends read off the trajectory (each section's heading change over its arc's
    /// target span), and let the previous step's bends, descended locally, replace a
    /// step's when they are better. Off (with `refine`, `repair` and the patience off
    /// too) gives the paper's plain swarm. Default true.
    pub warm_start: bool,
    /// Solve the steps' swarms concurrently with rayon (one swarm per task). The result
    /// is bit-identical either way and for any thread count. Default true.
    pub parallel: bool,
    /// Polish the informed starts and the swarm's best bends with a local descent of F
    /// (damped Gauss–Newton steps on a majorising weighted least-squares problem, at
    /// most 20 steps of n + 2 body evaluations; it never raises F). Default true.
    pub refine: bool,
    /// Repair colliding steps (beyond the paper): a step whose posture touches an
    /// obstacle is descended locally on F plus a penalty on the body's penetration
    /// into the body radius + 1 mm, and the result replaces the posture if the exact
    /// check then finds it collision-free and it still follows the path: neither
    /// E_path nor E_tip grows by more than the body radius, or each stays within
    /// `repair_bound_pct` of the robot length (a posture that clears an obstacle only
    /// by leaving the path is not a repair). A step still touching then goes to the
    /// obstacle-aware swarm (up to eight rounds, each one step further into the runs
    /// of touching steps): a swarm on F plus a penalty on the penetration into the
    /// radius + 1 mm + one map cell, measured on the map's sampled clearance, started
    /// from the step's posture, its nearest clear neighbours' and the heading guess,
    /// its best descended as above and kept by the same rule; where that keeps
    /// nothing, the descent from each of those neighbours' postures in turn. Off
    /// reports the best-F posture whatever it touches. Default true.
    pub repair: bool,
    /// Error bound (% of the robot length ℓ) within which a repaired posture is kept
    /// even if its E_path or E_tip grew by more than the body radius: whole-body safety
    /// is worth path error up to this bound. Default 2.51, the paper's best physical
    /// max path error (Table III); 0 keeps only the body-radius rule.
    pub repair_bound_pct: f64,
    /// Also check the part of the body that is still on the feeder line (whose targets
    /// lie before the trajectory's start) against every obstacle and the map border.
    /// It is the insertion channel, usually outside the map, so by default it is
    /// checked against islands only, obstacles that do not reach the map's border
    /// ([`crate::track::feeder_part`]; a capsule reaching past the start is checked
    /// from the start on). Default false.
    pub check_feeder: bool,
    /// Measure the run time (`summary.time_s`); false writes 0 so that identical runs
    /// give byte-identical output. Default true.
    pub timings: bool,
}

/// Default [`TrackParams::repair_bound_pct`]: the paper's best physical max path error,
/// 2.51 % of the robot length (Table III).
pub const DEFAULT_REPAIR_BOUND_PCT: f64 = 2.51;

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            feed_step: 10.0,
            lambda: 1.0,
            pso: PsoConfig {
                patience: Some(DEFAULT_PATIENCE),
                ..PsoConfig::default()
            },
            seed: 0,
            include_body: true,
            warm_start: true,
            parallel: true,
            refine: true,
            repair: true,
            repair_bound_pct: DEFAULT_REPAIR_BOUND_PCT,
            check_feeder: false,
            timings: true,
        }
    }
}

impl TrackParams {
    /// Where the collision check starts along the curve whose first sample is at arc
    /// length `curve_start`: there, unless `check_feeder` also checks the body on the
    /// feeder line (`None`: the whole body). See [`crate::track::checked_part`].
    pub fn checked_from(&self, curve_start: f64) -> Option<f64> {
        (!self.check_feeder).then_some(curve_start)
    }

    /// Checks every field; the error names the first bad one (swarm fields as
    /// `pso.<field>`).
    ///
    /// ```
    /// use crrt_core::track::TrackParams;
    /// let bad = TrackParams { feed_step: 0.0, ..TrackParams::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("`feed_step`"));
    /// let mut bad = TrackParams::default();
    /// bad.pso.particles = 0;
    /// assert!(bad.validate().unwrap_err().to_string().contains("`pso.particles`"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        check_positive("feed_step", self.feed_step)?;
        check_non_negative("lambda", self.lambda)?;
        check_non_negative("repair_bound_pct", self.repair_bound_pct)?;
        self.pso.validate().map_err(|e| match e {
            CrrtError::InvalidParameter { name, reason } => {
                CrrtError::param(&format!("pso.{name}"), reason)
            }
            other => other,
        })
    }
}
