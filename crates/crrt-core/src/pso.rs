//! A reusable, deterministic particle swarm optimiser (standard global-best PSO with
//! Clerc–Kennedy constriction coefficients), used by follow-the-leader tracking
//! (SPEC §6) to solve each step's posture.
//!
//! Determinism: every random number is drawn sequentially from one seeded
//! [`Rng64`] outside the parallel part; rayon only evaluates the pure cost function
//! of each particle into its own slot, and all reductions run serially in particle
//! order. The result is therefore bit-identical for any thread count and for
//! [`PsoConfig::parallel`] on or off.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result, check_non_negative, check_positive};
use crate::rng::Rng64;

/// Largest swarm [`PsoConfig::validate`] accepts (a swarm is sized by it up front).
pub const MAX_PARTICLES: usize = 10_000;
/// Largest number of swarm updates [`PsoConfig::validate`] accepts (and largest
/// `patience`).
pub const MAX_ITERATIONS: usize = 1_000_000;

/// Parameters of [`minimize`]. The defaults are 40 particles and 100 iterations (crrt's
/// choice: the paper names a "standard PSO" but gives no swarm size or iteration count)
/// with the standard constriction coefficients:
///
/// ```
/// use crrt_core::pso::PsoConfig;
/// let c = PsoConfig::default();
/// assert_eq!((c.particles, c.iterations), (40, 100));
/// assert_eq!((c.inertia, c.cognitive, c.social), (0.7298, 1.49618, 1.49618));
/// assert_eq!(c.max_velocity, 1.0);
/// assert_eq!(c.patience, None);
/// assert_eq!(c.seed, 0);
/// assert!(c.parallel);
/// assert!(c.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PsoConfig {
    /// Number of particles (≥ 1). Default 40.
    pub particles: usize,
    /// Number of swarm updates after the initial evaluation (≥ 0). Default 100.
    pub iterations: usize,
    /// Inertia weight w (finite, ≥ 0). Default 0.7298 (constriction χ).
    pub inertia: f64,
    /// Cognitive coefficient c1, pull towards the particle's own best (finite, ≥ 0).
    /// Default 1.49618 (χ·2.05).
    pub cognitive: f64,
    /// Social coefficient c2, pull towards the swarm's best (finite, ≥ 0).
    /// Default 1.49618.
    pub social: f64,
    /// Velocity clamp per dimension as a fraction of that dimension's bound range
    /// (finite, > 0). Default 1.0 (vmax = range, Eberhart and Shi's advice for the
    /// constriction coefficients; smaller values converge prematurely more often).
    pub max_velocity: f64,
    /// Stop early after this many consecutive iterations without a strict improvement
    /// of the swarm's best cost (`None`: always run `iterations`). Default `None`.
    pub patience: Option<usize>,
    /// Seed of the random stream. Default 0.
    pub seed: u64,
    /// Evaluate the particles' costs in parallel with rayon (true) or serially (false);
    /// the result is the same either way. Default true.
    pub parallel: bool,
}

impl Default for PsoConfig {
    fn default() -> Self {
        PsoConfig {
            particles: 40,
            iterations: 100,
            inertia: 0.7298,
            cognitive: 1.49618,
            social: 1.49618,
            max_velocity: 1.0,
            patience: None,
            seed: 0,
            parallel: true,
        }
    }
}

impl PsoConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_PARTICLES).contains(&self.particles) {
            return Err(CrrtError::param(
                "particles",
                format!("must be in 1..={MAX_PARTICLES}, got {}", self.particles),
            ));
        }
        if self.iterations > MAX_ITERATIONS {
            return Err(CrrtError::param(
                "iterations",
                format!("must be at most {MAX_ITERATIONS}, got {}", self.iterations),
            ));
        }
        check_non_negative("inertia", self.inertia)?;
        check_non_negative("cognitive", self.cognitive)?;
        check_non_negative("social", self.social)?;
        check_positive("max_velocity", self.max_velocity)?;
        if let Some(p) = self.patience
            && !(1..=MAX_ITERATIONS).contains(&p)
        {
            return Err(CrrtError::param(
                "patience",
                format!("must be in 1..={MAX_ITERATIONS} (or none), got {p}"),
            ));
        }
        Ok(())
    }
}

/// The outcome of [`minimize`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsoResult {
    /// The best position found (within the bounds).
    pub best_position: Vec<f64>,
    /// Its cost (`+∞` if every evaluation was `+∞` or NaN).
    pub best_cost: f64,
    /// Swarm updates actually run (≤ `iterations`; fewer with `patience`).
    pub iterations: usize,
    /// Cost evaluations made: `particles · (iterations + 1)`.
    pub evaluations: usize,
}

/// Minimises `cost` over the box `bounds` (one `(lo, hi)` per dimension, `lo ≤ hi`)
/// with a global-best particle swarm.
///
/// Algorithm: particle `i` starts at `initial[i]` (clamped into the box) if given,
/// otherwise uniformly in the box, with a velocity uniform in `±max_velocity·range`.
/// Each iteration updates, per dimension,
/// `v ← w·v + c1·r1·(pbest − x) + c2·r2·(gbest − x)` (r1, r2 uniform in [0, 1)),
/// clamps `v` to `±max_velocity·(hi − lo)`, moves `x ← x + v`, and where `x` leaves
/// the box clamps it onto the bound and zeroes that velocity component. Then all
/// particles are evaluated (synchronous update) and personal and global bests are
/// updated.
///
/// Contract:
/// - Deterministic: the same inputs give a bit-identical result for any rayon thread
///   count and with `parallel` on or off (random numbers are drawn sequentially; only
///   the pure `cost` calls run in parallel).
/// - A NaN cost counts as `+∞`. A best is replaced only by a strictly lower cost, and
///   ties go to the lowest particle index, so a warm start at the optimum is returned
///   exactly.
/// - Every evaluated position, and the result, lie within the bounds.
/// - Errors: an invalid config (names the field), empty or bad `bounds` (non-finite
///   or `lo > hi`), more `initial` positions than particles, or an initial position
///   of the wrong dimension or non-finite.
///
/// ```
/// use crrt_core::pso::{minimize, PsoConfig};
/// let config = PsoConfig { parallel: false, ..PsoConfig::default() };
/// let sphere = |x: &[f64]| x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum::<f64>();
/// let r = minimize(&config, &[(-5.0, 5.0); 3], &[], sphere).unwrap();
/// assert!(r.best_cost < 1e-6);
/// assert_eq!(r.evaluations, 40 * 101);
/// ```
pub fn minimize<F>(
    config: &PsoConfig,
    bounds: &[(f64, f64)],
    initial: &[&[f64]],
    cost: F,
) -> Result<PsoResult>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimize_watched(config, bounds, initial, cost, &mut |_, _| true)
}

/// [`minimize`] with `watch(iterations, best_cost)` called on the caller's thread after
/// each iteration's evaluations: returning false ends the run there (to poll a cancel
/// flag that is not `Sync`, or to stop at a good enough cost). The random stream and
/// every evaluation up to that point are [`minimize`]'s, so the result is the one
/// `minimize` would reach with `iterations` set to that many.
///
/// ```
/// use crrt_core::pso::{minimize, minimize_watched, PsoConfig};
/// let config = PsoConfig { parallel: false, ..PsoConfig::default() };
/// let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
/// let r = minimize_watched(&config, &[(-5.0, 5.0); 2], &[], sphere, &mut |_, c| c > 0.1).unwrap();
/// assert!(r.best_cost <= 0.1 && r.iterations < 100);
/// let same = PsoConfig { iterations: r.iterations, ..config };
/// assert_eq!(minimize(&same, &[(-5.0, 5.0); 2], &[], sphere).unwrap(), r);
/// ```
pub fn minimize_watched<F>(
    config: &PsoConfig,
    bounds: &[(f64, f64)],
    initial: &[&[f64]],
    cost: F,
    watch: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<PsoResult>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimize_capped(config, bounds, initial, |x, _| cost(x), watch)
}

/// [`minimize_watched`] for a cost that can stop early: `cost(x, cap)` is given the
/// particle's own best cost so far as `cap` (`+∞` at the first evaluation) and may
/// return any value `≥ cap` instead of its cost once it knows the cost is at least
/// `cap` (a lower bound reached part way). A position whose cost is not below its
/// particle's best changes nothing (bests are replaced only by strictly lower costs),
/// so the result is bit-identical to [`minimize_watched`] with the full cost, for any
/// thread count; only the time differs.
///
/// ```
/// use crrt_core::pso::{minimize_capped, minimize_watched, PsoConfig};
/// let config = PsoConfig { parallel: false, ..PsoConfig::default() };
/// // The sphere summed term by term, stopping once the sum reaches the cap.
/// let capped = |x: &[f64], cap: f64| {
///     let mut sum = 0.0;
///     for v in x {
///         sum += v * v;
///         if sum >= cap {
///             break;
///         }
///     }
///     sum
/// };
/// let full = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
/// let bounds = [(-5.0, 5.0); 3];
/// let a = minimize_capped(&config, &bounds, &[], capped, &mut |_, _| true).unwrap();
/// let b = minimize_watched(&config, &bounds, &[], full, &mut |_, _| true).unwrap();
/// assert_eq!(a, b);
/// ```
pub fn minimize_capped<F>(
    config: &PsoConfig,
    bounds: &[(f64, f64)],
    initial: &[&[f64]],
    cost: F,
    watch: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<PsoResult>
where
    F: Fn(&[f64], f64) -> f64 + Sync,
{
    config.validate()?;
    check_bounds(bounds)?;
    let dim = bounds.len();
    let n = config.particles;
    check_initial(initial, dim, n)?;

    let vmax: Vec<f64> = bounds
        .iter()
        .map(|&(lo, hi)| config.max_velocity * (hi - lo))
        .collect();
    let mut rng = Rng64::new(config.seed);

    // Flat n×dim arrays: particle i owns [i·dim, (i+1)·dim).
    let mut x = vec![0.0; n * dim];
    let mut v = vec![0.0; n * dim];
    for i in 0..n {
        let xi = &mut x[i * dim..(i + 1) * dim];
        let vi = &mut v[i * dim..(i + 1) * dim];
        for d in 0..dim {
            let (lo, hi) = bounds[d];
            xi[d] = match initial.get(i) {
                Some(p) => p[d].clamp(lo, hi),
                None => rng.range(lo, hi).clamp(lo, hi),
            };
            vi[d] = rng.range(-vmax[d], vmax[d]);
        }
    }

    let mut costs = vec![f64::INFINITY; n];
    let mut pcost = vec![f64::INFINITY; n];
    evaluate(config.parallel, dim, &x, &pcost, &mut costs, &cost);
    let mut pbest = x.clone();
    pcost.copy_from_slice(&costs);
    let mut g = argmin(&pcost);
    let mut gbest = pbest[g * dim..(g + 1) * dim].to_vec();
    let mut gcost = pcost[g];

    let mut iterations = 0;
    let mut stall = 0;
    let (w, c1, c2) = (config.inertia, config.cognitive, config.social);
    while iterations < config.iterations {
        for i in 0..n {
            let base = i * dim;
            for d in 0..dim {
                let k = base + d;
                let r1 = rng.uniform();
                let r2 = rng.uniform();
                let vel = w * v[k] + c1 * r1 * (pbest[k] - x[k]) + c2 * r2 * (gbest[d] - x[k]);
                let vel = vel.clamp(-vmax[d], vmax[d]);
                let (lo, hi) = bounds[d];
                let pos = x[k] + vel;
                if pos < lo {
                    x[k] = lo;
                    v[k] = 0.0;
                } else if pos > hi {
                    x[k] = hi;
                    v[k] = 0.0;
                } else {
                    x[k] = pos;
                    v[k] = vel;
                }
            }
        }
        evaluate(config.parallel, dim, &x, &pcost, &mut costs, &cost);
        iterations += 1;

        for i in 0..n {
            if costs[i] < pcost[i] {
                pcost[i] = costs[i];
                pbest[i * dim..(i + 1) * dim].copy_from_slice(&x[i * dim..(i + 1) * dim]);
            }
        }
        g = argmin(&pcost);
        if pcost[g] < gcost {
            gcost = pcost[g];
            gbest.copy_from_slice(&pbest[g * dim..(g + 1) * dim]);
            stall = 0;
        } else {
            stall += 1;
            if config.patience.is_some_and(|p| stall >= p) {
                break;
            }
        }
        if !watch(iterations, gcost) {
            break;
        }
    }

    Ok(PsoResult {
        best_position: gbest,
        best_cost: gcost,
        iterations,
        evaluations: n * (iterations + 1),
    })
}

/// Evaluates every particle's cost into `costs` (NaN → +∞), each capped at its best
/// `caps`, in parallel or serially. `dim ≥ 1` (checked by [`check_bounds`]).
fn evaluate<F>(parallel: bool, dim: usize, x: &[f64], caps: &[f64], costs: &mut [f64], cost: &F)
where
    F: Fn(&[f64], f64) -> f64 + Sync,
{
    let eval = |((c, p), &cap): ((&mut f64, &[f64]), &f64)| {
        let value = cost(p, cap);
        *c = if value.is_nan() { f64::INFINITY } else { value };
    };
    if parallel {
        costs
            .par_iter_mut()
            .zip(x.par_chunks(dim))
            .zip(caps.par_iter())
            .for_each(eval);
    } else {
        costs
            .iter_mut()
            .zip(x.chunks(dim))
            .zip(caps.iter())
            .for_each(eval);
    }
}

/// Index of the smallest value; ties go to the lowest index (values are never NaN).
fn argmin(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &c) in values.iter().enumerate().skip(1) {
        if c < values[best] {
            best = i;
        }
    }
    best
}

fn check_bounds(bounds: &[(f64, f64)]) -> Result<()> {
    if bounds.is_empty() {
        return Err(CrrtError::param("bounds", "need at least one dimension"));
    }
    for (d, &(lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(CrrtError::param(
                "bounds",
                format!("dimension {d}: ({lo}, {hi}) must be finite with lo <= hi"),
            ));
        }
    }
    Ok(())
}

fn check_initial(initial: &[&[f64]], dim: usize, particles: usize) -> Result<()> {
    if initial.len() > particles {
        return Err(CrrtError::param(
            "initial",
            format!(
                "{} initial positions for {particles} particles",
                initial.len()
            ),
        ));
    }
    for (i, p) in initial.iter().enumerate() {
        if p.len() != dim {
            return Err(CrrtError::param(
                "initial",
                format!("position {i} has {} values, expected {dim}", p.len()),
            ));
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(CrrtError::param(
                "initial",
                format!("position {i} is not finite"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn sphere(x: &[f64]) -> f64 {
        x.iter()
            .enumerate()
            .map(|(i, v)| (v - 0.1 * i as f64).powi(2))
            .sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn serial() -> PsoConfig {
        PsoConfig {
            parallel: false,
            ..PsoConfig::default()
        }
    }

    #[test]
    fn finds_the_sphere_minimum_in_4d() {
        let r = minimize(&serial(), &[(-5.0, 5.0); 4], &[], sphere).unwrap();
        assert!(r.best_cost < 1e-6, "cost {}", r.best_cost);
        for (i, v) in r.best_position.iter().enumerate() {
            assert!((v - 0.1 * i as f64).abs() < 1e-3);
        }
        assert_eq!((r.iterations, r.evaluations), (100, 4040));
    }

    #[test]
    fn finds_the_rosenbrock_minimum_in_4d() {
        let config = PsoConfig {
            // Rosenbrock 4D has a local minimum (f ≈ 3.70) near (−0.78, 0.61, 0.38,
            // 0.15); 40 particles × 4000 iterations escaped it for 40 of 40 seeds.
            particles: 40,
            iterations: 4000,
            seed: 7,
            ..serial()
        };
        let r = minimize(&config, &[(-2.0, 2.0); 4], &[], rosenbrock).unwrap();
        assert!(r.best_cost < 1e-6, "cost {}", r.best_cost);
        for v in &r.best_position {
            assert!((v - 1.0).abs() < 1e-2, "{:?}", r.best_position);
        }
    }

    #[test]
    fn a_capped_cost_gives_the_full_costs_result_and_sees_each_particles_best() {
        let config = PsoConfig {
            particles: 12,
            iterations: 50,
            seed: 9,
            ..PsoConfig::default()
        };
        let bounds = [(-2.0, 2.0); 4];
        let full = minimize(&config, &bounds, &[], rosenbrock).unwrap();
        let firsts = AtomicUsize::new(0);
        // Whatever the cost is at or above its cap, return something else above it.
        let capped = |x: &[f64], cap: f64| {
            if cap == f64::INFINITY {
                firsts.fetch_add(1, Ordering::Relaxed);
            }
            let c = rosenbrock(x);
            if c >= cap { cap + 1e6 } else { c }
        };
        let out = minimize_capped(&config, &bounds, &[], capped, &mut |_, _| true).unwrap();
        assert_eq!(out, full);
        // The cap is +inf only at each particle's first evaluation (rosenbrock is
        // finite), so the later ones were capped by a best.
        assert_eq!(firsts.load(Ordering::Relaxed), config.particles);
    }

    #[test]
    fn identical_for_any_thread_count_and_serial() {
        let config = PsoConfig {
            iterations: 60,
            seed: 42,
            ..PsoConfig::default()
        };
        let bounds = [(-2.0, 2.0); 4];
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| minimize(&config, &bounds, &[], rosenbrock).unwrap())
        };
        let one = run(1);
        let two = run(2);
        let four = run(4);
        let ser = minimize(
            &PsoConfig {
                parallel: false,
                ..config.clone()
            },
            &bounds,
            &[],
            rosenbrock,
        )
        .unwrap();
        for other in [&two, &four, &ser] {
            assert_eq!(one.best_cost.to_bits(), other.best_cost.to_bits());
            let a: Vec<u64> = one.best_position.iter().map(|v| v.to_bits()).collect();
            let b: Vec<u64> = other.best_position.iter().map(|v| v.to_bits()).collect();
            assert_eq!(a, b);
            assert_eq!(one.evaluations, other.evaluations);
        }
    }

    #[test]
    fn different_seeds_differ() {
        let a = minimize(&serial(), &[(-2.0, 2.0); 4], &[], rosenbrock).unwrap();
        let b = minimize(
            &PsoConfig {
                seed: 1,
                ..serial()
            },
            &[(-2.0, 2.0); 4],
            &[],
            rosenbrock,
        )
        .unwrap();
        assert_ne!(a.best_position, b.best_position);
    }

    #[test]
    fn every_evaluation_respects_the_bounds() {
        let bounds = [(-1.0, 0.5), (2.0, 3.0), (0.0, 0.0)];
        let outside = AtomicUsize::new(0);
        // The minimum (10, −10, 5) lies outside the box: particles pile onto the walls.
        let cost = |x: &[f64]| {
            if x.iter()
                .zip(&bounds)
                .any(|(v, &(lo, hi))| *v < lo || *v > hi)
            {
                outside.fetch_add(1, Ordering::Relaxed);
            }
            (x[0] - 10.0).powi(2) + (x[1] + 10.0).powi(2) + (x[2] - 5.0).powi(2)
        };
        let r = minimize(&PsoConfig::default(), &bounds, &[&[9.0, -9.0, 1.0]], cost).unwrap();
        assert_eq!(outside.load(Ordering::Relaxed), 0);
        assert_eq!(r.best_position, vec![0.5, 2.0, 0.0]);
    }

    #[test]
    fn warm_start_at_the_optimum_returns_it() {
        let opt = vec![0.0, 0.1, 0.2, 0.30000000000000004];
        assert_eq!(sphere(&opt), 0.0);
        let r = minimize(&serial(), &[(-5.0, 5.0); 4], &[opt.as_slice()], sphere).unwrap();
        assert_eq!(r.best_position, opt);
        assert_eq!(r.best_cost, 0.0);
    }

    #[test]
    fn warm_start_speeds_up_convergence() {
        let short = PsoConfig {
            iterations: 5,
            ..serial()
        };
        let near = vec![1.001, 0.999, 1.0, 1.002];
        let cold = minimize(&short, &[(-2.0, 2.0); 4], &[], rosenbrock).unwrap();
        let warm = minimize(&short, &[(-2.0, 2.0); 4], &[near.as_slice()], rosenbrock).unwrap();
        assert!(warm.best_cost <= rosenbrock(&near));
        assert!(warm.best_cost < cold.best_cost);
    }

    #[test]
    fn nan_costs_count_as_infinite() {
        // NaN everywhere except near x = 0.25, where the cost is finite.
        let cost = |x: &[f64]| {
            if (x[0] - 0.25).abs() < 0.2 {
                (x[0] - 0.25).abs()
            } else {
                f64::NAN
            }
        };
        let r = minimize(&serial(), &[(-1.0, 1.0)], &[], cost).unwrap();
        assert!(r.best_cost.is_finite() && r.best_cost < 1e-3);
        let all_nan = minimize(&serial(), &[(-1.0, 1.0)], &[], |_| f64::NAN).unwrap();
        assert_eq!(all_nan.best_cost, f64::INFINITY);
        assert!((-1.0..=1.0).contains(&all_nan.best_position[0]));
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        assert_eq!(argmin(&[3.0, 1.0, 1.0, 2.0]), 1);
        assert_eq!(argmin(&[f64::INFINITY; 3]), 0);
        // A flat cost keeps particle 0's start, which is the warm start.
        let start = vec![0.3, -0.7];
        let r = minimize(&serial(), &[(-1.0, 1.0); 2], &[start.as_slice()], |_| 1.0).unwrap();
        assert_eq!(r.best_position, start);
    }

    #[test]
    fn patience_stops_early() {
        let config = PsoConfig {
            patience: Some(3),
            iterations: 1000,
            ..serial()
        };
        let r = minimize(&config, &[(-1.0, 1.0); 2], &[], |_| 1.0).unwrap();
        assert_eq!(r.iterations, 3);
        assert_eq!(r.evaluations, 40 * 4);
    }

    #[test]
    fn zero_iterations_evaluates_the_initial_swarm_only() {
        let config = PsoConfig {
            iterations: 0,
            ..serial()
        };
        let r = minimize(&config, &[(-1.0, 1.0)], &[&[0.5]], |x| x[0].abs()).unwrap();
        assert_eq!((r.iterations, r.evaluations), (0, 40));
        assert!(r.best_cost <= 0.5);
    }

    #[test]
    fn invalid_input_names_the_parameter() {
        let name_of = |e: CrrtError| match e {
            CrrtError::InvalidParameter { name, .. } => name,
            other => panic!("unexpected {other}"),
        };
        let d = PsoConfig::default();
        let bad_configs = [
            (
                PsoConfig {
                    particles: 0,
                    ..d.clone()
                },
                "particles",
            ),
            (
                PsoConfig {
                    inertia: f64::NAN,
                    ..d.clone()
                },
                "inertia",
            ),
            (
                PsoConfig {
                    cognitive: -1.0,
                    ..d.clone()
                },
                "cognitive",
            ),
            (
                PsoConfig {
                    social: f64::INFINITY,
                    ..d.clone()
                },
                "social",
            ),
            (
                PsoConfig {
                    max_velocity: 0.0,
                    ..d.clone()
                },
                "max_velocity",
            ),
            (
                PsoConfig {
                    patience: Some(0),
                    ..d.clone()
                },
                "patience",
            ),
        ];
        for (config, name) in bad_configs {
            let e = minimize(&config, &[(0.0, 1.0)], &[], |_| 0.0).unwrap_err();
            assert_eq!(name_of(e), name);
        }
        let f = |_: &[f64]| 0.0;
        assert_eq!(name_of(minimize(&d, &[], &[], f).unwrap_err()), "bounds");
        assert_eq!(
            name_of(minimize(&d, &[(1.0, 0.0)], &[], f).unwrap_err()),
            "bounds"
        );
        assert_eq!(
            name_of(minimize(&d, &[(0.0, f64::NAN)], &[], f).unwrap_err()),
            "bounds"
        );
        let two: &[&[f64]] = &[&[0.0, 0.0]];
        assert_eq!(
            name_of(minimize(&d, &[(0.0, 1.0)], two, f).unwrap_err()),
            "initial"
        );
        let nan: &[&[f64]] = &[&[f64::NAN]];
        assert_eq!(
            name_of(minimize(&d, &[(0.0, 1.0)], nan, f).unwrap_err()),
            "initial"
        );
        let many: Vec<&[f64]> = vec![&[0.0]; 41];
        assert_eq!(
            name_of(minimize(&d, &[(0.0, 1.0)], &many, f).unwrap_err()),
            "initial"
        );
    }
}
