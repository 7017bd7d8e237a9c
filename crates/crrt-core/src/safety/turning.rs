//! The ramped rounds at one turning radius, and raising the required clearance near
//! contacts.

use super::*;
use crate::track::checked_part;

/// One turning radius of [`ramped`]: the job planning and smoothing with it, its
/// factor, and whether it is the first tried.
pub(super) struct Turning<'j, 'a> {
    pub(super) job: &'j Job<'a>,
    pub(super) factor: f64,
    pub(super) first: bool,
}

/// The ramped rounds of `at.job` (one turning radius) from the field `initial`,
/// appended to `rounds`: true when one is safe within the path-error bound. Where no
/// path keeps the margin, the `first` radius halves it down to the bare radius (left
/// to the caller, with a note each time); a later one halves it once, then gives up.
pub(super) fn ramped_at(
    at: &Turning<'_, '_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    initial: &ClearanceField,
    shared: &SharedGrown,
    rounds: &mut Vec<Round>,
    notes: &mut Vec<String>,
) -> Result<bool> {
    let (job, first) = (at.job, at.first);
    let r = job.planner.radius;
    let mut margin = safety.margin;
    let mut field = initial.clone();
    // Which shared field `field` is, if it is one (not raised).
    let mut pristine = Some(Pristine::Initial);
    // The field before the latest raise, to return to if no path keeps the raise.
    let mut before: Option<(ClearanceField, Option<Pristine>)> = None;
    // Rounds at this radius.
    let mut tracked = 0;
    // Whether the open lattice's round ran (after the first touching round).
    let mut open_tried = !safety.open_lattice;
    // The last round index: `rounds` more after the first, and one more for each
    // halving of the margin that would otherwise go untried.
    let mut last = safety.rounds;
    for k in 0.. {
        if k > last {
            break;
        }
        if margin <= 0.0 && before.is_none() && tracked == 0 {
            break; // the bare radius: planned by the caller, on the real map
        }
        let grown = match pristine {
            Some(key) => shared.get(key, &field, job.map)?,
            None => Arc::new(grow(&field, job.map)?),
        };
        let planning = Planning::from(&*grown);
        // A plan that finds no path here only lowers the margin: the lattice grows from
        // the start alone (see `PlannerParams::lattice_from_goal`). Above R_min, most
        // plans whose tree stalls find no path: the lattice goes first
        // (`PlannerParams::lattice_first`).
        let params = PlannerParams {
            seed: job.planner.seed.wrapping_add(k as u64),
            lattice_from_goal: false,
            lattice_first: at.factor > 1.0,
            ..job.planner.clone()
        };
        // An endpoint without room on the grown map counts as no path.
        let done = match round(
            job,
            planning,
            params.clone(),
            field.max_extra(),
            hooks,
            None,
        ) {
            Ok(Ok(done)) => Some(Round {
                turn_factor: at.factor,
                margin,
                ..done
            }),
            Ok(Err(_)) | Err(CrrtError::InvalidPoint { .. }) => None,
            Err(e) => return Err(e),
        };
        let Some(done) = done else {
            if let Some((previous, was)) = before.take() {
                // No path keeps the latest raise: back to the field before it (the
                // next round plans with another seed).
                field = previous;
                pristine = was;
                continue;
            }
            if tracked > 0 {
                continue;
            }
            if !first && margin < safety.margin {
                return Ok(false);
            }
            // No path keeps the margin: halve it (down to the bare radius at the
            // first turning radius, once at a later one).
            let half = if margin > 2.0 { margin * 0.5 } else { 0.0 };
            if first {
                notes.push(format!(
                    "no path keeps the {margin} mm tracking margin around the {r} mm body \
                     where the map has room; trying {half} mm"
                ));
            }
            margin = half;
            field = initial.with_margin(job.map, margin);
            pristine = Some(Pristine::Margin(margin));
            last = last.max(k + 1);
            continue;
        };
        tracked += 1;
        let s = &done.track.summary;
        let good = is_good(s, safety.max_e_path_pct);
        // A touching track: push the same path again where the body touched (and
        // again, with every track's deviations, while it still touches).
        let mut agains: Vec<Round> = Vec::new();
        if !s.safe && s.colliding_steps <= REPUSH_MAX_STEPS && hooks.room.is_some() {
            let mut points = Vec::new();
            for _ in 0..REPUSHES {
                let last = agains.last().unwrap_or(&done);
                if last.track.summary.safe {
                    break;
                }
                points.extend(deviations(job, last)?);
                let dev = Deviations::new(points.clone());
                match round(
                    job,
                    planning,
                    params.clone(),
                    field.max_extra(),
                    hooks,
                    Some((last, &dev)),
                ) {
                    Ok(Ok(again)) => agains.push(Round {
                        turn_factor: at.factor,
                        margin,
                        ..again
                    }),
                    Ok(Err(_)) | Err(CrrtError::InvalidPoint { .. }) => break,
                    Err(e) => return Err(e),
                }
            }
        }
        if !s.safe && k < last {
            before = Some((field.clone(), pristine.take()));
            raise_at_contacts(&mut field, job, &done)?;
        }
        rounds.push(done);
        if good {
            return Ok(true);
        }
        let mut good = false;
        for again in agains {
            let s = &again.track.summary;
            good |= is_good(s, safety.max_e_path_pct);
            rounds.push(again);
        }
        // The first touching round: the open lattice's path on the same planning map, as
        // a round of its own.
        if !good && !open_tried {
            open_tried = true;
            let extra = rounds.last().map_or(0.0, |r| r.extra);
            match open_round(job, planning, params.clone(), extra, hooks) {
                Ok(Some(open)) => {
                    let s = &open.track.summary;
                    good = is_good(s, safety.max_e_path_pct);
                    rounds.push(Round {
                        turn_factor: at.factor,
                        margin,
                        ..open
                    });
                }
                Ok(None) | Err(CrrtError::InvalidPoint { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        if good {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Calls `visit(s_k, a, b)` for every checked body segment `a`–`b` of `track`'s
/// touching steps (in order, base to tip), `s_k` being the arc length of its end's
/// target on `traj` (the part on the feeder line left out unless the job checks the
/// feeder, as the tracker's collision check does: [`checked_part`]).
pub(super) fn touching_segments(
    job: &Job<'_>,
    track: &TrackResult,
    traj: &Trajectory,
    mut visit: impl FnMut(f64, Vec2, Vec2),
) -> Result<()> {
    let robot = &track.robot;
    let layout = robot.body_layout()?;
    let length = robot.length();
    let start = job.track.checked_from(traj.start());
    let d = layout.d();
    for step in track.steps.iter().filter(|s| s.collision) {
        let base = Pose2 {
            x: step.base[0],
            y: step.base[1],
            heading: step.base[2],
        };
        let pts = layout.planar(base, &step.bend)?;
        for (k, w) in pts.windows(2).enumerate() {
            let (s0, s_k) = (step.target_s(length, d[k]), step.target_s(length, d[k + 1]));
            if let Some((a, b, _)) = checked_part(w[0], w[1], s0, s_k, start) {
                visit(s_k, a, b);
            }
        }
    }
    Ok(())
}

/// The deviations from the curve of the body points of `done`'s touching steps that
/// come within [`SAFETY_MM`] of their radius from obstacles (for [`widen_path_body`];
/// arc length from the curve's start).
pub(super) fn deviations(job: &Job<'_>, done: &Round) -> Result<Vec<(f64, Vec2, f64)>> {
    let r = done.track.robot.body_radius;
    let start_s = done.traj.start();
    let mut points = Vec::new();
    touching_segments(job, &done.track, &done.traj, |s_k, a, b| {
        let c = job.checker.segment_clearance(a, b, r + SAFETY_MM);
        if c < r + SAFETY_MM {
            let (q, _) = done.traj.eval(s_k);
            points.push((s_k - start_s, b - q, c));
        }
    })?;
    Ok(points)
}

/// Raises the required clearance near the target of every touching body point by that
/// point's deviation from its target plus its penetration and [`SAFETY_MM`].
pub(super) fn raise_at_contacts(
    field: &mut ClearanceField,
    job: &Job<'_>,
    done: &Round,
) -> Result<()> {
    let r = done.track.robot.body_radius;
    let mut raises = Vec::new();
    touching_segments(job, &done.track, &done.traj, |s_k, a, b| {
        let pen = r - job.checker.segment_clearance(a, b, r);
        if pen > CONTACT_TOLERANCE_MM {
            let (q, _) = done.traj.eval(s_k);
            let dev = (b - q).norm();
            raises.push((q, done.extra + dev + pen + SAFETY_MM));
        }
    })?;
    // Each reaches 20 mm beyond its extra clearance and the body radius.
    field.raise_all(job.map, raises, r + 20.0);
    Ok(())
}
