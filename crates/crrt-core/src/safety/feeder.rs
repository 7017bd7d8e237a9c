//! The feeder pass (beyond the paper; after step 6 of the [module docs](super)): where
//! the kept track touches on the feeder line — the straight behind the start, along the
//! curve's first direction, lies across an island ([`crate::track::feeder_part`]) — no
//! curve starting in that direction can be safe, and the planner does not choose the
//! first direction with the body behind the start in mind. This pass picks directions
//! whose line behind the start keeps clear of islands and plans rounds whose curve
//! starts along them: a straight lead-in of up to one turning radius from the start, then the
//! plan from its end with that start heading (so the lead-in takes the fillet there).

use super::*;
use crate::planner::plan_with_distances;
use crate::track::TrackStep;

/// Directions tried around the start (3° apart).
const BINS: usize = 120;

/// Room (mm) beyond the body radius the feeder line of a direction keeps from islands:
/// the body on it deviates from it a little while it is fed in. (On 20 cluttered maps
/// with the start mid-map, 3 mm and 120 directions left more to try than 10 mm and 72:
/// 16 of the 20 runs safe against 15, before the shorter lead-in; BENCHMARKS.md, "The
/// feeder line and islands".)
const ROOM_MM: f64 = 3.0;

/// Most directions tried (the middles of the widest clear runs of bins, nearest the
/// goal's direction first).
const HEADINGS: usize = 3;

/// Turning radii of the pass's rounds, as multiples of the job's R_min.
const FACTORS: [f64; 2] = [1.0, 1.5];

/// Lengths of the lead-in tried, as shares of the turning radius: a full radius leaves
/// room for the fillet of a turn up to 90° at its end; a shorter one reaches past
/// obstacles near the start (turns up to 2·atan(0.6) ≈ 62°).
const LEADS: [f64; 2] = [1.0, 0.6];

/// Whether step `st` of `t` (of a curve starting at arc length `start_s`) has its
/// contact on the feeder line: the contact targets a point before the start.
pub(super) fn on_feeder(t: &TrackResult, st: &TrackStep, start_s: f64) -> bool {
    st.contact
        .is_some_and(|c| st.target_s(t.summary.robot_length_mm, c.along_mm) < start_s - 1e-9)
}

/// Whether `t` (of a curve starting at arc length `start_s`) touches on the feeder line:
/// some touching step's contact is on it ([`on_feeder`]).
pub(super) fn touches_on_feeder(t: &TrackResult, start_s: f64) -> bool {
    t.steps
        .iter()
        .any(|st| st.touches() && on_feeder(t, st, start_s))
}

/// Directions (rad) from `start` whose line behind it (`length` mm) keeps the radius
/// `r` plus [`ROOM_MM`] from islands on `checker` (the real map) and whose lead-in
/// (`lead` mm ahead) keeps `r` from everything on `planning` (the planning map): the middle of each run of such bins, the runs ordered by
/// the distance of their middle from `toward`'s direction, at most [`HEADINGS`].
fn clear_headings(
    checker: &CollisionChecker,
    planning: &CollisionChecker,
    start: Vec2,
    r: f64,
    length: f64,
    lead: f64,
    toward: f64,
) -> Vec<f64> {
    let dir = |k: usize| {
        let h = -PI + (k as f64 + 0.5) * 2.0 * PI / BINS as f64;
        (h, v2(h.cos(), h.sin()))
    };
    let need = r + ROOM_MM;
    let clear: Vec<bool> = (0..BINS)
        .map(|k| {
            let (_, u) = dir(k);
            checker.island_clearance(start - u * length, start, need) >= need
                && planning.segment_free(start, start + u * lead, r)
        })
        .collect();
    // Runs of clear bins, around the circle from a blocked bin; where none is blocked,
    // the bin nearest `toward`.
    let Some(first_blocked) = clear.iter().position(|&c| !c) else {
        let nearest = (0..BINS).map(|k| dir(k).0).min_by(|a, b| {
            wrap_angle(a - toward)
                .abs()
                .total_cmp(&wrap_angle(b - toward).abs())
        });
        return nearest.into_iter().collect();
    };
    let mut runs: Vec<(usize, usize)> = Vec::new(); // (first bin, length)
    let mut k = 0;
    while k < BINS {
        let i = (first_blocked + k) % BINS;
        if clear[i] {
            let mut n = 0;
            while k + n < BINS && clear[(first_blocked + k + n) % BINS] {
                n += 1;
            }
            runs.push((i, n));
            k += n;
        } else {
            k += 1;
        }
    }
    let mut mids: Vec<f64> = runs
        .iter()
        .map(|&(i, n)| {
            let (h0, _) = dir(i);
            wrap_angle(h0 + (n as f64 - 1.0) * 0.5 * 2.0 * PI / BINS as f64)
        })
        .collect();
    mids.sort_by(|a, b| {
        let off = |h: f64| wrap_angle(h - toward).abs();
        off(*a).total_cmp(&off(*b))
    });
    mids.truncate(HEADINGS);
    mids
}

/// The pass's rounds for `job` (its start heading free) on the planning map of the
/// initial field (`shared`, `initial`): for each direction of [`clear_headings`] and
/// each turning radius of [`FACTORS`], the plan from the lead-in's end with that start
/// heading, the start put in front, smoothed and screened (no push: it would move the
/// lead-in). Rounds that find no path or no clear curve are left out. Also returns how
/// many directions were clear (at either radius).
fn feeder_rounds(
    job: &Job<'_>,
    hooks: &RoundHooks<'_>,
    initial: &ClearanceField,
    shared: &SharedGrown,
) -> Result<(Vec<Round>, usize)> {
    let r = job.planner.radius;
    let grown = shared.get(Pristine::Initial, initial, job.map)?;
    let planning = Planning::from(&*grown);
    let toward = (job.goal - job.start).y.atan2((job.goal - job.start).x);
    let no_push = RoundHooks {
        room: None,
        ..*hooks
    };
    let mut rounds = Vec::new();
    let mut directions = 0;
    for (&f, &share) in FACTORS
        .iter()
        .flat_map(|f| LEADS.iter().map(move |l| (f, l)))
    {
        let at = with_turn_radius(job, f);
        let lead = share * at.planner.min_turn_radius;
        let headings = clear_headings(
            job.checker,
            planning.checker,
            job.start,
            r,
            job.robot.length(),
            lead,
            toward,
        );
        directions = directions.max(headings.len());
        for (k, &h) in headings.iter().enumerate() {
            let u = v2(h.cos(), h.sin());
            let entry = job.start + u * lead;
            let params = PlannerParams {
                start_heading: Some(h),
                seed: job.planner.seed.wrapping_add(k as u64),
                lattice_from_goal: false,
                lattice_first: f > 1.0,
                ..at.planner.clone()
            };
            (hooks.on_stage)(Stage::Plan);
            let mut plan = match plan_with_distances(
                planning.map,
                planning.checker,
                entry,
                job.goal,
                &params,
                hooks.cancel,
                planning.distances,
            ) {
                Ok(p) if p.success => p,
                Ok(_) | Err(CrrtError::InvalidPoint { .. }) => continue,
                Err(e) => return Err(e),
            };
            // The plan is the user's: from the start (its tree grows from the lead-in's
            // end, the first edge is the lead-in).
            plan.start = job.start;
            plan.path.insert(0, job.start);
            plan.raw_path.insert(0, job.start);
            plan.stats.path_length_mm = polyline_length(&plan.path);
            plan.stats.raw_path_length_mm = polyline_length(&plan.raw_path);
            plan.stats.path_nodes = plan.path.len();
            plan.stats.max_turn_rad = max_turn(&plan.path);
            let params = PlannerParams {
                start_heading: None,
                ..params
            };
            if let Ok(round) = round_on(
                &at,
                planning.checker,
                params,
                initial.max_extra(),
                &no_push,
                None,
                plan,
            )? {
                rounds.push(Round {
                    turn_factor: f,
                    ..round
                });
            }
        }
    }
    Ok((rounds, directions))
}

/// The pass where `first` (the best of the turning radii's rounds, fully tracked)
/// touches on the feeder line: [`feeder_rounds`], the better of their best and `first`
/// kept, and a note in `notes` on what it found.
#[allow(clippy::too_many_arguments)]
pub(super) fn feeder_pass(
    job: &Job<'_>,
    hooks: &RoundHooks<'_>,
    initial: &ClearanceField,
    shared: &SharedGrown,
    choice: Choice,
    first: Picked,
    bound: f64,
    notes: &mut Vec<String>,
) -> Result<Picked> {
    let (more, directions) = feeder_rounds(job, hooks, initial, shared)?;
    let n = more.len();
    let p = if more.is_empty() {
        first
    } else {
        better_of(first, choice.pick(job, hooks, more, bound)?, bound)
    };
    let what = if directions == 0 {
        "no direction from the start has a line behind it that keeps the body radius from \
         the obstacles inside the map (with a clear lead-in ahead), so no curve from this \
         start can be fed in clear: a start with a clear line behind it is needed"
            .to_string()
    } else if n == 0 {
        format!(
            "{directions} direction(s) from the start have a clear line behind it, but no \
             curve starting along one (a straight lead-in of up to one turning radius, then \
             a plan with that heading) was found"
        )
    } else {
        let kept = if p.chosen + 1 > p.rounds - n {
            "one of them kept"
        } else {
            "none kept"
        };
        format!(
            "{n} more rounds with curves starting along {directions} direction(s) whose line \
             behind the start is clear (a straight lead-in of up to one turning radius), \
             {kept}"
        )
    };
    notes.push(format!(
        "whole-body safety: the body touched on the feeder line (an obstacle inside the map \
         across the straight behind the start); {what}"
    ));
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_open_start_offers_the_direction_nearest_the_goal_and_a_blocked_one_none() {
        // An empty 1 m square: every direction's line behind the start is clear.
        let free = GridMap::new(100, 100, 10.0, [0.0, 0.0], vec![false; 100 * 100]).unwrap();
        let c = CollisionChecker::new(&free);
        let start = v2(500.0, 500.0);
        let h = clear_headings(&c, &c, start, 10.0, 1260.0, 143.0, 0.7);
        assert_eq!(h.len(), 1);
        assert!((h[0] - 0.7).abs() <= PI / BINS as f64, "{h:?}");
        // A ring of islands 100 mm around the start blocks every line behind it.
        let cells: Vec<bool> = (0..100 * 100)
            .map(|i| {
                let (x, y) = (
                    (i % 100) as f64 * 10.0 + 5.0,
                    (99 - i / 100) as f64 * 10.0 + 5.0,
                );
                ((v2(x, y) - start).norm() - 100.0).abs() < 10.0
            })
            .collect();
        let ring = GridMap::new(100, 100, 10.0, [0.0, 0.0], cells).unwrap();
        let c = CollisionChecker::new(&ring);
        assert!(clear_headings(&c, &c, start, 10.0, 1260.0, 50.0, 0.7).is_empty());
    }
}
