//! A note for the user where an unsafe track's deepest contact sits by an endpoint that
//! keeps too little room beyond the body radius: the commonest cause on users' maps (a
//! start a few mm beyond the radius from two walls), and one the user can change.
//!
//! A body section straddling the start is part feeder line, part curve; one constant
//! curvature cannot be both, so the body leaves the curve there by several mm, often
//! 20 mm and more, when the curve turns soon after the start (BENCHMARKS.md, "Where the
//! unsafe maps touch"). An endpoint with less room than that cannot keep the body clear
//! whatever is planned.

use super::*;

/// Endpoint room (mm beyond the body radius to the nearest obstacle or the map border)
/// below which [`endpoint_note`] speaks whatever the body's deviation at the contact:
/// less than the body's usual deviation where a section straddles the start.
pub const TIGHT_ENDPOINT_MM: f64 = 5.0;

/// How near (mm, beyond two body radii) an endpoint the deepest contact must lie for
/// [`endpoint_note`] to name that endpoint.
pub const ENDPOINT_NEAR_MM: f64 = 20.0;

/// The note, if `track` (of the curve `traj`) is unsafe and its deepest contact (or, by
/// an endpoint with less than [`TIGHT_ENDPOINT_MM`] of room, that contact's target on
/// the curve) lies within two body radii plus [`ENDPOINT_NEAR_MM`] of the curve's start
/// or end, whose
/// room beyond the radius on `checker`'s map is below [`TIGHT_ENDPOINT_MM`] or below the
/// body's deviation there (the contact point's distance from its target on the curve,
/// which lies on the feeder line before the start); or, where the deepest contact is on
/// the feeder line itself (an island across it, [`crate::track::feeder_part`]), a note
/// saying so. `crrt run` adds it to its notes;
/// `crrt track` prints it (Python: the `UnsafeTrackWarning`s of `run` and `track`).
pub fn endpoint_note(
    checker: &CollisionChecker,
    traj: &Trajectory,
    track: &TrackResult,
) -> Option<String> {
    if track.summary.safe {
        return None;
    }
    let step = &track.steps[track.deepest_step()?];
    let contact = step.contact?;
    let at = v2(contact.point[0], contact.point[1]);
    let target_s = step.target_s(track.summary.robot_length_mm, contact.along_mm);
    if on_feeder(track, step, traj.start()) && !track.params.check_feeder {
        // On the feeder line, where only islands count (`track::feeder_part`).
        return Some(format!(
            "whole-body safety: the deepest contact is on the feeder line, {:.0} mm behind \
             the start at ({:.1}, {:.1}): the straight behind the start, along the curve's \
             first direction, where the body is fed in, crosses an obstacle inside the map \
             that does not reach the map's border, and a robot fed in through the start \
             cannot lie across it. A start whose line behind it is clear, or a \
             --start-heading that turns the curve's first direction, avoids it",
            traj.start() - target_s,
            at.x,
            at.y
        ));
    }
    let target = traj.eval(target_s).0;
    let deviation = (at - target).norm();
    let r = track.robot.body_radius;
    let near = 2.0 * r + ENDPOINT_NEAR_MM;
    let needed = TIGHT_ENDPOINT_MM.max(deviation);
    let end = |s: f64| traj.eval(s).0;
    // Near an endpoint: the contact; or, by an endpoint with less than
    // TIGHT_ENDPOINT_MM of room, the point of the curve it should be on (the body may
    // stray farther from the curve there than the contact's distance allows).
    [("start", end(traj.start())), ("goal", end(traj.end()))]
        .into_iter()
        .map(|(name, p)| {
            let room = checker.clearance(p, r + needed) - r;
            let tight = room < TIGHT_ENDPOINT_MM;
            let off = if tight {
                (at - p).norm().min((target - p).norm())
            } else {
                (at - p).norm()
            };
            (name, p, off, room)
        })
        .filter(|&(_, _, off, _)| off <= near)
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(name, p, _, room)| (name, (at - p).norm(), room))
        .filter(|&(_, _, room)| room < needed)
        .map(|(name, d, room)| {
            let why = if name == "start" {
                "the body section straddling the start (part feeder line, part curve) \
                 leaves the curve where the curve turns soon after it"
            } else {
                "the body leaves the curve where the curve turns near it"
            };
            format!(
                "whole-body safety: the deepest contact is {d:.1} mm from the {name}, which \
                 has only {room:.1} mm beyond the {r} mm body radius to the nearest obstacle \
                 or the map border, and the body is {deviation:.1} mm off the curve there; \
                 {why}. A {name} farther from the walls gives the body room"
            )
        })
}

/// [`endpoint_note`] for the curve of `smooth`, whose trajectory is rebuilt as `crrt
/// track` rebuilds it (the track was made on it); `None` for a safe track, or where the
/// curve will not rebuild (none is known): the note is only a note.
pub fn endpoint_note_of_smooth(
    checker: &CollisionChecker,
    smooth: &SmoothResult,
    track: &TrackResult,
) -> Option<String> {
    if track.summary.safe {
        return None;
    }
    let traj = Trajectory::from_smooth_result(smooth).ok()?;
    endpoint_note(checker, &traj, track)
}
