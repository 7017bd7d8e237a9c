//! Routes around the contacts (beyond the paper): where no round of a ramped run is
//! safe within the path-error bound, the route itself may be the trouble (a gap the
//! body cannot thread however the curve is shaped), and every round so far may have
//! taken it. [`around_contacts`] blocks the map at the kept track's contacts and runs
//! the rounds again there, so the planner looks for another route.

use super::*;
use crate::map::GridMap;

/// Radius (in body radii) of the disc blocked at each touching body point: the point
/// touches within one radius of an obstacle, so the disc closes the gap it was in up to
/// about two radii beyond the obstacle's edge.
pub const AROUND_DISC: f64 = 3.0;

/// Ends of the body segments of `track`'s touching steps (the feeder part excepted
/// unless the job checks it, as in [`touching_segments`]) that reach into the body
/// radius beyond [`CONTACT_TOLERANCE_MM`], at most one per `spacing` mm of body along
/// each step.
pub(super) fn contacts(
    job: &Job<'_>,
    track: &TrackResult,
    traj: &Trajectory,
    spacing: f64,
) -> Result<Vec<Vec2>> {
    let r = track.robot.body_radius;
    let mut points = Vec::new();
    // Arc lengths of the last segment visited (a step's first is below it) and of the
    // last point kept in this step.
    let (mut previous, mut kept) = (f64::INFINITY, f64::NEG_INFINITY);
    touching_segments(job, track, traj, |s_k, _, b| {
        if s_k <= previous {
            kept = f64::NEG_INFINITY;
        }
        previous = s_k;
        if s_k - kept >= spacing && job.checker.clearance(b, r) < r - CONTACT_TOLERANCE_MM {
            points.push(b);
            kept = s_k;
        }
    })?;
    Ok(points)
}

/// `map` with a disc of `radius` mm occupied around each of `points`, except discs
/// within `radius + keep` of `start` or `goal` (which keep room for the body there).
pub(super) fn blocked(
    map: &GridMap,
    points: &[Vec2],
    radius: f64,
    keep: f64,
    start: Vec2,
    goal: Vec2,
) -> GridMap {
    let mut out = map.clone();
    let res = map.resolution();
    let (w, h) = (map.width() as i64, map.height() as i64);
    let reach = (radius / res).ceil() as i64;
    for &p in points {
        if (p - start).norm() < radius + keep || (p - goal).norm() < radius + keep {
            continue;
        }
        let Some((col, row)) = map.cell_of(p) else {
            continue;
        };
        let (col, row) = (col as i64, row as i64);
        for r in (row - reach).max(0)..=(row + reach).min(h - 1) {
            for c in (col - reach).max(0)..=(col + reach).min(w - 1) {
                let (a, b) = map.cell_rect(c as usize, r as usize);
                let centre = (a + b) * 0.5;
                if (centre - p).norm() <= radius {
                    out.set_occupied(c as usize, r as usize, true);
                }
            }
        }
    }
    out
}

/// The rounds of `safety` again on `job`'s map blocked at the contacts of `best` (discs
/// of [`AROUND_DISC`] body radii, none reaching within two body radii of the start or
/// the goal), with no further blocking: the run if its track, tracked in full on the real map, is safe
/// within the bound, else `None`. The blocked map only adds obstacles, so its plans
/// and curves are clear on the real map too.
pub(super) fn around_contacts(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
    best: &Picked,
) -> Result<Option<SafeRun>> {
    let r = job.planner.radius;
    let points = contacts(job, &best.track, &best.round.traj, r)?;
    if points.is_empty() {
        return Ok(None);
    }
    let disc = AROUND_DISC * r;
    let map = blocked(job.map, &points, disc, 2.0 * r, job.start, job.goal);
    let checker = CollisionChecker::new(&map);
    let room = hooks.room.map(|(_, mm)| (RoomMap::new(&map), mm));
    let hooks_b = RoundHooks {
        room: room.as_ref().map(|(m, mm)| (m, *mm)),
        ..*hooks
    };
    let job_b = Job {
        map: &map,
        checker: &checker,
        ..job.clone()
    };
    let safety_b = safety.rounds_only();
    // Screened only: the one track that decides is the real map's, below.
    let run = match ramped_on(&job_b, &safety_b, &hooks_b, helpers, Choice::Screened) {
        Ok((run, _)) => run,
        Err(CrrtError::Interrupted) => return Err(CrrtError::Interrupted),
        // The blocked map is not the user's input: whatever it refuses (no room at an
        // endpoint, say) just means no other route.
        Err(_) => return Ok(None),
    };
    let bound = safety.max_e_path_pct;
    let (Some(smooth), Some(screened)) = (run.smooth, run.track) else {
        return Ok(None);
    };
    if !is_good(&screened.summary, bound) {
        return Ok(None);
    }
    // The kept track is the tracker's own on the real map (as `crrt track` gives it).
    let traj = Trajectory::from_smooth_result(&smooth)?;
    (hooks.on_stage)(Stage::Track);
    let t = track(
        &traj,
        job.checker,
        &screened.robot,
        &job.track,
        hooks.progress,
    )?;
    if !is_good(&t.summary, bound) {
        return Ok(None);
    }
    let mut notes = run.notes;
    notes.push(format!(
        "whole-body safety: {} plan-smooth-track rounds, then {} on the map blocked at \
         the contacts of the best track ({} discs of {disc} mm at its touching body \
         points); kept the blocked map's round {}, tracked in full on the real map",
        best.rounds,
        run.rounds,
        points.len(),
        run.chosen + 1
    ));
    Ok(Some(SafeRun {
        plan: run.plan,
        smooth: Some(smooth),
        track: Some(t),
        rounds: best.rounds + run.rounds,
        chosen: best.rounds + run.chosen,
        notes,
        ..run
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    #[test]
    fn discs_are_blocked_at_the_contacts_but_not_near_the_endpoints() {
        let map = GridMap::new(200, 100, 1.0, [0.0, 0.0], vec![false; 200 * 100]).unwrap();
        let (start, goal) = (v2(10.0, 10.0), v2(190.0, 90.0));
        let points = [v2(100.0, 50.0), v2(30.0, 20.0), v2(150.0, 60.0)];
        let out = blocked(&map, &points, 15.0, 10.0, start, goal);
        let occupied = |x: f64, y: f64| {
            let (c, r) = out.cell_of(v2(x, y)).unwrap();
            out.is_occupied(c, r)
        };
        // Discs of 15 mm at (100, 50) and (150, 60); (30, 20) is within 15 + 10 mm of
        // the start and is left free.
        assert!(occupied(100.0, 50.0) && occupied(114.0, 50.0) && occupied(100.0, 36.0));
        assert!(!occupied(116.5, 50.0) && !occupied(100.0, 33.5));
        assert!(occupied(150.0, 60.0));
        assert!(!occupied(30.0, 20.0) && !occupied(10.0, 10.0));
        // The map itself is unchanged, and no cell outside the discs was touched.
        assert_eq!(map.occupied_count(), 0);
        let cells = out.occupied_count();
        let area = 2.0 * std::f64::consts::PI * 15.0 * 15.0;
        assert!(
            (cells as f64 - area).abs() < 0.05 * area,
            "{cells} cells, {area}"
        );
        // In world coordinates, on a map of 5 mm cells with its origin elsewhere.
        let map = GridMap::new(40, 20, 5.0, [100.0, 50.0], vec![false; 40 * 20]).unwrap();
        let far = (v2(110.0, 60.0), v2(290.0, 140.0));
        let out = blocked(&map, &[v2(200.0, 100.0)], 15.0, 10.0, far.0, far.1);
        let (c, r) = out.cell_of(v2(200.0, 100.0)).unwrap();
        assert!(out.is_occupied(c, r));
        let (c, r) = out.cell_of(v2(218.0, 100.0)).unwrap();
        assert!(!out.is_occupied(c, r));
        let area = std::f64::consts::PI * 15.0 * 15.0 / 25.0;
        let cells = out.occupied_count() as f64;
        assert!((cells - area).abs() <= 0.35 * area, "{cells} cells, {area}");
    }
}
