//! The last passes of the ramped policy (steps 10 and 11 of the [module docs](super)):
//! the rounds of steps 1–8 once more with one setting changed — the margin ramped up
//! over a longer distance from the endpoints (and no start headings), then a lower tip
//! weight λ (off by default) — where every round so far touches or strays beyond the
//! path-error bound.

use super::*;

/// The weight of the pass of [`SafetyParams::low_tip_weight`] (off by default; `crrt
/// bench safety --low-tip-weight` turns it on with this): on the 20 maps of the ten
/// bench sets (`crrt bench safety --seed 1`, `101`, …, `901`) left unsafe by the
/// passes before it, the whole policy with λ = 0.1 or 0.2 made two safe and 0.5 one
/// (BENCHMARKS.md, "Whole-body safety"); re-tracking their kept curves with a lower λ
/// made none (the lower weight changes which rounds screen safe). On three fresh sets
/// (`--seed 1001`, `1101`, `1201`) it saved none of the six unsafe maps.
pub const LOW_TIP_WEIGHT: f64 = 0.2;

/// Default [`SafetyParams::long_ramp`] (mm): on the 27 maps of sixteen bench sets
/// (`crrt bench safety --seed 1`, `101`, …, `1501`) that the policy without it left
/// unsafe, steps 1–8 with the margin ramped over 500 mm made five safe (map seeds 804,
/// 818, 906, 1103, 1217; each touched near the goal, 818 and 906 elsewhere too), over
/// 800 mm three, over 1000 mm four, with no margin none, with a 20 mm margin two
/// (BENCHMARKS.md, "Where it stands (ninth session)").
pub const LONG_RAMP_MM: f64 = 500.0;

/// The rounds of steps 1–8 for `job` with `safety` (1–7 where `safety` has no start
/// headings, as the longer ramp's pass; no routes around the contacts, no further
/// pass): the run if its track is safe within the bound, else `None`.
fn again(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
    choice: Choice,
) -> Result<Option<SafeRun>> {
    let (run, _) = ramped_on(job, &safety.rounds_only(), hooks, helpers, choice)?;
    let good = run
        .track
        .as_ref()
        .is_some_and(|t| is_good(&t.summary, safety.max_e_path_pct));
    Ok(good.then_some(run))
}

/// One of the last passes: the job and parameters it runs steps 1–8 with, and for its
/// note what the rounds before it had, what it changes, and how to reproduce its track.
struct Pass<'a> {
    job: Job<'a>,
    safety: SafetyParams,
    was: String,
    now: String,
    reproduce: String,
}

/// Steps 10 and 11: where the kept run so far (`rounds` of them; its track not safe
/// within the bound) can be bettered, the first of the passes of `safety` (a longer
/// ramp, then a lower tip weight) whose track is safe within the bound, with its rounds
/// counted after the `rounds` before it and a note on what it changed; else `None`.
pub(super) fn last_passes(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
    choice: Choice,
    rounds: usize,
) -> Result<Option<SafeRun>> {
    let mut passes = Vec::new();
    if let Some(ramp) = safety.long_ramp.filter(|&l| l > safety.ramp) {
        passes.push(Pass {
            job: job.clone(),
            // Without the start headings' rounds: none of the maps this pass saved on
            // the 28 bench sets kept one (BENCHMARKS.md, "Fewer passes, the same maps
            // safe").
            safety: SafetyParams {
                ramp,
                start_headings: Vec::new(),
                ..safety.clone()
            },
            was: format!(
                "the margin ramped up over {} mm from the start and the goal",
                safety.ramp
            ),
            now: format!(
                "it ramped up over {ramp} mm (less margin asked near the start and the goal)"
            ),
            reproduce: String::new(),
        });
    }
    if let Some(lambda) = safety.low_tip_weight.filter(|&l| l < job.track.lambda) {
        let mut low = job.clone();
        low.track.lambda = lambda;
        passes.push(Pass {
            job: low,
            safety: safety.clone(),
            was: format!("the tip weight lambda = {}", job.track.lambda),
            now: format!(
                "lambda = {lambda} (the body trades tip error for clearance within the \
                 path-error bound)"
            ),
            reproduce: format!(
                " (`crrt track --lambda {lambda}` on the run's smooth.json reproduces the \
                 track)"
            ),
        });
    }
    for pass in passes {
        if let Some(mut run) = again(&pass.job, &pass.safety, hooks, helpers, choice)? {
            let note = format!(
                "whole-body safety: {rounds} plan-smooth-track rounds with {} kept no track \
                 safe within the path-error bound; {} more with {}, kept its round {}{}",
                pass.was,
                run.rounds,
                pass.now,
                run.chosen + 1,
                pass.reproduce
            );
            run.notes.insert(0, note);
            run.rounds += rounds;
            run.chosen += rounds;
            return Ok(Some(run));
        }
    }
    Ok(None)
}
