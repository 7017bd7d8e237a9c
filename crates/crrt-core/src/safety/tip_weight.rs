//! The last pass of the ramped policy (step 10 of the [module docs](super)): the rounds
//! again with a lower tip weight λ, where every round so far touches.

use super::*;

/// Default [`SafetyParams::low_tip_weight`]: on the 20 maps of the ten bench sets
/// (`crrt bench safety --seed 1`, `101`, …, `901`) left unsafe by the passes before
/// it, the whole policy with λ = 0.1 or 0.2 made two safe and 0.5 one
/// (BENCHMARKS.md, "Whole-body safety"); re-tracking their kept curves with a lower λ
/// made none (the lower weight changes which rounds screen safe). On three fresh sets
/// (`--seed 1001`, `1101`, `1201`) it saved none of the six unsafe maps.
pub const LOW_TIP_WEIGHT: f64 = 0.2;

/// The rounds of `safety` again with the tracker's tip weight at `lambda` (no routes
/// around the contacts, no further pass): the run if its track is safe within the
/// bound, else `None`.
pub(super) fn low_tip_weight(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
    choice: Choice,
    lambda: f64,
) -> Result<Option<SafeRun>> {
    let mut low = job.clone();
    low.track.lambda = lambda;
    let once = SafetyParams {
        around_contacts: false,
        low_tip_weight: None,
        ..safety.clone()
    };
    let run = ramped_on(&low, &once, hooks, helpers, choice)?;
    let good = run
        .track
        .as_ref()
        .is_some_and(|t| is_good(&t.summary, safety.max_e_path_pct));
    Ok(good.then_some(run))
}
