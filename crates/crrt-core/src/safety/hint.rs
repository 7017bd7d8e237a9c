//! A note for the user where an unsafe track's deepest contact sits by an endpoint that
//! keeps little room beyond the body radius: the commonest cause on users' maps (a start
//! a few mm beyond the radius from two walls), and one the user can change.
//!
//! A body section straddling the start is part feeder line, part curve; one constant
//! curvature cannot be both, so the body leaves the curve there by several mm when the
//! curve turns soon after the start (BENCHMARKS.md, "Where the unsafe maps touch"). An
//! endpoint with less room than that cannot keep the body clear whatever is planned.

use super::*;

/// Endpoint room (mm beyond the body radius to the nearest obstacle or the map border)
/// below which [`endpoint_note`] speaks: less than the body's usual deviation where a
/// section straddles the start.
pub const TIGHT_ENDPOINT_MM: f64 = 5.0;

/// How near (mm, beyond two body radii) an endpoint the deepest contact must lie for
/// [`endpoint_note`] to name that endpoint.
pub const ENDPOINT_NEAR_MM: f64 = 20.0;

/// The note, if `track` is unsafe and its deepest contact lies within two body radii
/// plus [`ENDPOINT_NEAR_MM`] of `start` or `goal` (the curve's ends), whose room beyond
/// the radius on `checker`'s map is below [`TIGHT_ENDPOINT_MM`]. `crrt run` adds it to
/// its notes; `crrt track` prints it (Python: the `UnsafeTrackWarning` of `track`).
pub fn endpoint_note(
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    track: &TrackResult,
) -> Option<String> {
    if track.summary.safe {
        return None;
    }
    let step = &track.steps[track.deepest_step()?];
    let contact = step.contact?;
    let at = v2(contact.point[0], contact.point[1]);
    let r = track.robot.body_radius;
    let near = 2.0 * r + ENDPOINT_NEAR_MM;
    [("start", start), ("goal", goal)]
        .into_iter()
        .map(|(name, p)| (name, p, (at - p).norm()))
        .filter(|&(_, _, d)| d <= near)
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(name, p, d)| (name, d, checker.clearance(p, r + TIGHT_ENDPOINT_MM) - r))
        .filter(|&(_, _, room)| room < TIGHT_ENDPOINT_MM)
        .map(|(name, d, room)| {
            let why = if name == "start" {
                "the body section straddling the start (part feeder line, part curve) \
                 can leave the curve by more than that where the curve turns soon after it"
            } else {
                "the body can leave the curve by more than that where the curve turns near it"
            };
            format!(
                "whole-body safety: the deepest contact is {d:.1} mm from the {name}, which \
                 has only {room:.1} mm beyond the {r} mm body radius to the nearest obstacle \
                 or the map border; {why}. A {name} farther from the walls gives the body room"
            )
        })
}
