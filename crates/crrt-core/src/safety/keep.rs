//! Ranking the rounds and keeping one: the full tracks of the best screened rounds.

use super::*;

/// Ranks a track: safe within the path-error bound first, then safe, then shallow.
pub(super) fn rank(s: &TrackSummary, bound_pct: f64) -> (u8, f64) {
    let class = match (s.safe, s.max_e_path_pct <= bound_pct) {
        (true, true) => 0,
        (true, false) => 1,
        _ => 2,
    };
    let key = if class == 2 {
        s.max_penetration_mm
    } else {
        s.max_e_path_pct
    };
    (class, key)
}

pub(super) fn by_rank(a: (u8, f64), b: (u8, f64)) -> std::cmp::Ordering {
    a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
}

/// Most rounds the main job tracks in full, best screened first, while the full track
/// ranks in a worse class than its screen.
pub const FULL_TRACKS: usize = 3;

/// The best of `rounds` (at least one) by the full tracker: the rounds in the order
/// of their screens' rank, each tracked in full ([`track`], with `job`'s parameters,
/// so `crrt track` on the kept curve reproduces its track) until one keeps its
/// screen's class or [`FULL_TRACKS`] have been tracked; the best full track is kept.
pub(super) fn finish(
    job: &Job<'_>,
    hooks: &RoundHooks<'_>,
    rounds: Vec<Round>,
    bound_pct: f64,
    notes: Vec<String>,
) -> Result<SafeRun> {
    Ok(kept(job, pick(job, hooks, rounds, bound_pct)?, notes))
}

/// The round [`finish`] keeps, with its full track.
pub(super) struct Picked {
    pub(super) round: Round,
    pub(super) track: TrackResult,
    /// Its index among the rounds.
    pub(super) chosen: usize,
    /// Rounds screened.
    pub(super) rounds: usize,
    /// Rounds tracked in full.
    pub(super) tracked: usize,
}

/// [`finish`]'s choice among `rounds` (at least one).
pub(super) fn pick(
    job: &Job<'_>,
    hooks: &RoundHooks<'_>,
    rounds: Vec<Round>,
    bound_pct: f64,
) -> Result<Picked> {
    let n = rounds.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        by_rank(
            rank(&rounds[a].track.summary, bound_pct),
            rank(&rounds[b].track.summary, bound_pct),
        )
    });
    let mut full: Vec<(usize, TrackResult)> = Vec::new();
    for &i in order.iter().take(FULL_TRACKS) {
        let r = &rounds[i];
        (hooks.on_stage)(Stage::Track);
        let t = track(
            &r.traj,
            job.checker,
            &r.track.robot,
            &job.track,
            hooks.progress,
        )?;
        let kept_class = rank(&t.summary, bound_pct).0 <= rank(&r.track.summary, bound_pct).0;
        full.push((i, t));
        if kept_class {
            break;
        }
    }
    let best = (0..full.len())
        .min_by(|&a, &b| {
            by_rank(
                rank(&full[a].1.summary, bound_pct),
                rank(&full[b].1.summary, bound_pct),
            )
        })
        .expect("at least one round");
    let (chosen, track) = full.swap_remove(best);
    let tracked = full.len() + 1;
    let round = rounds.into_iter().nth(chosen).expect("at least one round");
    Ok(Picked {
        round,
        track,
        chosen,
        rounds: n,
        tracked,
    })
}

/// The run of a [`Picked`] round, with notes on the rounds, its turning radius and
/// start heading and its push.
pub(super) fn kept(job: &Job<'_>, p: Picked, mut notes: Vec<String>) -> SafeRun {
    let (r, n) = (p.round, p.rounds);
    let base_radius = job.planner.min_turn_radius;
    let radius = r.plan.params.min_turn_radius;
    // (A screened-only choice, `tracked` 0, leaves the count to its caller.)
    if n > 1 && p.tracked > 0 {
        notes.push(format!(
            "whole-body safety: {n} plan-smooth-track rounds (screened without the \
             first-pass swarm, {} tracked in full), kept round {}",
            p.tracked,
            p.chosen + 1
        ));
    }
    if radius != base_radius {
        notes.push(format!(
            "whole-body safety: the kept round plans and smooths with turns of radius \
             {radius} mm ({} x the {base_radius} mm asked)",
            r.turn_factor
        ));
    }
    if let (None, Some(h)) = (job.planner.start_heading, r.plan.params.start_heading) {
        notes.push(format!(
            "whole-body safety: the kept round plans with start heading {h:.4} rad (its \
             first edge respects it; the job left the start heading free)"
        ));
    }
    if r.pushed > 0.0 {
        notes.push(format!(
            "whole-body safety: path nodes pushed up to {:.1} mm into free space",
            r.pushed
        ));
    }
    SafeRun {
        plan: r.plan,
        smooth: Some(r.smooth),
        track: Some(p.track),
        extra_clearance_mm: r.extra,
        margin_mm: r.margin,
        pushed_mm: r.pushed,
        rounds: n,
        chosen: p.chosen,
        notes,
        endpoint_note: None,
        failure: None,
    }
}

/// A run that ended without a track.
pub(super) fn missed(m: Missed, notes: Vec<String>) -> SafeRun {
    let (plan, failure) = match m {
        Missed::NoPath(plan) => {
            let why = plan
                .reason
                .clone()
                .unwrap_or_else(|| "no path found".into());
            (plan, why)
        }
        Missed::NoCurve(plan, why) => (plan, why),
    };
    SafeRun {
        plan,
        smooth: None,
        track: None,
        extra_clearance_mm: 0.0,
        margin_mm: 0.0,
        pushed_mm: 0.0,
        rounds: 0,
        chosen: 0,
        notes,
        endpoint_note: None,
        failure: Some(failure),
    }
}

/// The better of two picks (`second` only where its full track ranks above `first`'s),
/// with the rounds and full tracks of both counted.
pub(super) fn better_of(first: Picked, second: Picked, bound_pct: f64) -> Picked {
    let n = first.rounds + second.rounds;
    let tracked = first.tracked + second.tracked;
    let better = by_rank(
        rank(&second.track.summary, bound_pct),
        rank(&first.track.summary, bound_pct),
    ) == std::cmp::Ordering::Less;
    let p = if better {
        Picked {
            chosen: first.rounds + second.chosen,
            ..second
        }
    } else {
        first
    };
    Picked {
        rounds: n,
        tracked,
        ..p
    }
}

/// How a ramped run chooses among its rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Choice {
    /// [`pick`]: the best screened rounds tracked in full, the best full track kept.
    Full,
    /// The best round by its screen alone, its screen as its track (for a pass whose
    /// result the caller tracks in full itself).
    Screened,
}

impl Choice {
    /// The round this choice keeps among `rounds` (at least one).
    pub(super) fn pick(
        self,
        job: &Job<'_>,
        hooks: &RoundHooks<'_>,
        rounds: Vec<Round>,
        bound_pct: f64,
    ) -> Result<Picked> {
        if self == Choice::Full {
            return pick(job, hooks, rounds, bound_pct);
        }
        let n = rounds.len();
        let chosen = (0..n)
            .min_by(|&a, &b| {
                by_rank(
                    rank(&rounds[a].track.summary, bound_pct),
                    rank(&rounds[b].track.summary, bound_pct),
                )
            })
            .expect("at least one round");
        let round = rounds.into_iter().nth(chosen).expect("at least one round");
        Ok(Picked {
            track: round.track.clone(),
            round,
            chosen,
            rounds: n,
            tracked: 0,
        })
    }
}
