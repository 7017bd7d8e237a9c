//! A short deterministic local polish after the swarm: a compass (coordinate pattern)
//! search with a halving step.

/// First coordinate step (rad).
pub(crate) const INITIAL_STEP: f64 = 1e-3;

/// The search stops once the step is below this (rad).
pub(crate) const MIN_STEP: f64 = 1e-9;

/// Cost evaluations allowed per dimension.
pub(crate) const EVALUATIONS_PER_DIM: usize = 48;

/// Improves `x` (cost `fx`) inside `bounds`: for each coordinate in turn try `+h`, then
/// `−h`; keep the first strict improvement (and double `h`, at most to its initial
/// value) or, after a full sweep without one, halve `h`. Stops when `h < MIN_STEP` or
/// after `EVALUATIONS_PER_DIM · dim` evaluations. Returns the number of evaluations.
///
/// Never worsens the cost; serial and deterministic.
pub(crate) fn pattern_search<F>(
    cost: F,
    bounds: &[(f64, f64)],
    x: &mut [f64],
    fx: &mut f64,
) -> usize
where
    F: Fn(&[f64]) -> f64,
{
    let budget = EVALUATIONS_PER_DIM * x.len();
    let mut h = INITIAL_STEP;
    let mut evaluations = 0;
    let mut trial = x.to_vec();
    'search: while h >= MIN_STEP {
        let mut improved = false;
        for d in 0..x.len() {
            for sign in [1.0, -1.0] {
                if evaluations >= budget {
                    break 'search;
                }
                let (lo, hi) = bounds[d];
                let v = (x[d] + sign * h).clamp(lo, hi);
                if v == x[d] {
                    continue;
                }
                trial[d] = v;
                let f = cost(&trial);
                evaluations += 1;
                if f < *fx {
                    *fx = f;
                    x[d] = v;
                    improved = true;
                    break;
                }
                trial[d] = x[d];
            }
        }
        h = if improved {
            (2.0 * h).min(INITIAL_STEP)
        } else {
            0.5 * h
        };
    }
    evaluations
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polishes_a_quadratic_and_never_worsens() {
        let cost = |x: &[f64]| (x[0] - 0.3).powi(2) + 10.0 * (x[1] + 0.2).powi(2) + x[0] * x[1];
        let bounds = [(-1.0, 1.0); 2];
        // Minimum: 2(x − 0.3) + y = 0 and 20(y + 0.2) + x = 0.
        let xs = 0.8 / 1.95;
        let ys = -0.2 - xs / 20.0;
        let mut x = vec![xs + 0.004, ys - 0.003];
        let mut fx = cost(&x);
        let start = fx;
        let n = pattern_search(cost, &bounds, &mut x, &mut fx);
        assert!(n <= 2 * EVALUATIONS_PER_DIM);
        assert!(fx < start && fx == cost(&x));
        assert!(
            (x[0] - xs).abs() < 1e-4 && (x[1] - ys).abs() < 1e-4,
            "{x:?}"
        );
    }

    #[test]
    fn respects_the_bounds() {
        let cost = |x: &[f64]| -x[0];
        let mut x = vec![0.9995];
        let mut fx = cost(&x);
        pattern_search(cost, &[(-1.0, 1.0)], &mut x, &mut fx);
        assert_eq!(x[0], 1.0);
    }
}
