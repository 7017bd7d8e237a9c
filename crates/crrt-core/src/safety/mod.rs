//! Whole-body safety (SPEC §6, beyond the paper): plan, smooth and track so that the
//! tracked body — not only the planned centreline — keeps its radius clear of
//! obstacles and inside the map.
//!
//! Planning and smoothing with the body radius keep the *curve* clear, but a
//! constant-curvature body deviates from the curve (tens of mm where the curve's
//! curvature changes within one section length), so the body sweeps into obstacles the
//! curve passes closely. [`plan_smooth_track`] therefore
//!
//! 1. plans and smooths on the map with its obstacles and border grown by a
//!    [`ClearanceField`]: `margin` everywhere except near the start and the goal, where
//!    it ramps up from 0 (an endpoint 10 mm from a wall cannot keep a margin, but the
//!    rest of the path can) — clearance as a quantity rather than all or nothing;
//! 2. between planning and smoothing, pushes the planned path's nodes into free space
//!    where the real map has room, toward `room` mm of clearance beyond the radius
//!    ([`widen_path`]; every segment, fillet and turn stays valid on the planning
//!    map), so the body's deviation from the curve has room (paths of the `curvature`
//!    turn test, the default, whose fillet curve the push measures);
//! 3. tracks on the real map with a cheaper screen of the tracker
//!    ([`crate::track::screen`]), measures every touching body point exactly, and where
//!    the body touched raises the required clearance near the touching points' targets
//!    by the body's measured deviation there (plus [`SAFETY_MM`]), then plans again — a
//!    bounded number of rounds;
//! 4. where a round's track touches at no more than [`REPUSH_MAX_STEPS`] steps, pushes
//!    the same path again (up to [`REPUSHES`] times, before re-planning) with a cost
//!    that predicts the body ([`widen_path_body`]): each curve sample is charged the
//!    clearance its touching body points' measured deviation from the curve would
//!    leave, so nodes move away from what the body hit, in the direction it hit it;
//!    each pushed path is smoothed and tracked as a round of its own;
//! 5. after the first touching round at a turning radius, plans once with the
//!    [`open_lattice`](crate::planner::open_lattice) on the same planning map — a
//!    heading lattice charged for clearance below the radius plus 50 mm on the real
//!    map and for curvature changes, where the tree's shortest path threads the body
//!    through clutter — and pushes, smooths and tracks its path as a round of its own;
//! 6. while no round is safe within the path-error bound, does 1–5 again planning and
//!    smoothing with turns of a larger radius ([`SafetyParams::turn_radii`]: 2, 1.5,
//!    3, then 2.25 and 2.5 × R_min; a larger radius is always trackable and the body deviates less
//!    from a gentler curve, but no one radius suits every map) — two radii at a time,
//!    on this thread and one other (in turn here when this thread is a rayon worker),
//!    each taking the next radius when its last one ends, appended in order up to the
//!    first radius with a good round, so the result is that of trying them in turn
//!    (above R_min the planner runs its heading lattice before the tree,
//!    [`PlannerParams::lattice_first`]: there most plans whose tree stalls find no path);
//!    Where the best of those rounds' full tracks touches on the feeder line (the
//!    straight behind the start, where the body is fed in, crosses an island:
//!    [`crate::track::feeder_part`]) and the job leaves the start heading free, the
//!    module `feeder` plans more rounds whose curves start along directions with a
//!    clear line behind the start (a straight lead-in of one or 0.6 turning radius, at
//!    R_min and 1.5 × R_min, up to three directions each) and keeps the better;
//! 7. keeps the best round: the rounds ranked by their screens (safe with the path
//!    error within bound, else safe, else the shallowest contact), the best tracked in
//!    full ([`crate::track::track`], so the kept track is the tracker's own and `crrt
//!    track` reproduces it) and kept unless its full track falls to a worse class than
//!    its screen, then the next (at most [`FULL_TRACKS`] full tracks). Where that full
//!    track, and every round's screen too, touch at more than
//!    [`SafetyParams::later_passes_max_touching`] of their steps (40 %, by default),
//!    the run keeps it and says so: steps 8–12 made no such track safe on the bench's
//!    maps. (The kept round is the shallowest; where every round's body axis reaches
//!    an obstacle, all equally deep, it may touch along most of the curve while
//!    another touches at a few steps, and then the later passes run.) The same holds
//!    where no path keeps any margin and the bare radius plans the one round: its
//!    curve is not reshaped (step 12) where its track touches at more than that.
//! 8. where that full track is not safe within the bound, does 1–5 again at 1.5 ×
//!    R_min with the planner's start heading fixed to turns of the first round's
//!    curve's ([`SafetyParams::start_headings`]: ±0.3 rad; the first edge
//!    respects it), two at a time as in 6, keeps the best of those rounds as in 7,
//!    and keeps it in place of the first only where its full track ranks above — the
//!    start heading limits the first edge's direction (along which the curve, and so
//!    the feeder line, starts) and so where the first turns fall along the body (not
//!    where 1.5 × R_min, tried with the heading free, planned no round: a start
//!    heading only narrows the paths);
//! 9. (off by default, as 11: on the 28 bench sets of BENCHMARKS.md, "Fewer passes,
//!    the same maps safe", the same runs were safe within the bound without 9 and 11,
//!    in about four fifths of the time on the maps that reach them; both remain
//!    [`SafetyParams`] options) where the kept track is still not safe within the
//!    bound, blocks the map with a disc of [`AROUND_DISC`] body radii at each of its
//!    touching body points (none near the start or the goal) and does 1–8 again on
//!    that map, once: every round so far may have taken a route the body cannot follow
//!    (a gap, an S-bend between obstacles), and the blocked map makes the planner look
//!    for another. The blocked map only adds obstacles, so its curves are clear on the
//!    real map; its best track, if safe within the bound there, is tracked in full on
//!    the real map and kept where that track is safe within the bound too
//!    ([`SafetyParams::around_contacts`]; on the five bench sets of `crrt bench
//!    safety --seed 1`, `101`, …, `401`: 93 safe runs of 100 against 92 without it,
//!    and 91 against 89 with the runs' seeds offset by 1000, at the cost of a second
//!    pass on the maps that still touch, 0.05–0.45 s, whose rounds are chosen by their
//!    screens alone: the real map's full track decides);
//! 10. where even that leaves the kept track unsafe or beyond the bound, does 1–7 once
//!     more (without step 8's start headings, which none of the maps this step saved on
//!     28 bench sets needed) with the margin ramped up over [`SafetyParams::long_ramp`]
//!     (500 mm) from the start and the goal instead of `ramp` (40 mm): paths may then
//!     pass closer to obstacles within that distance of the endpoints, which gives
//!     other routes and other approaches to the goal; kept only if its track is safe
//!     within the bound (on the ten bench sets and six fresh ones, `--seed 1`, `101`,
//!     …, `1501`: 5 of
//!     the 27 maps the policy without it left unsafe, map seeds 804, 818, 906, 1103,
//!     1217, each touching near the goal before; about 1.1 s more on a map that stays
//!     unsafe);
//! 11. (off by default, as 9) where even that leaves the kept track unsafe or beyond
//!     the bound, does 1–8 once more with the tracker's tip weight λ lowered to
//!     [`SafetyParams::low_tip_weight`] (0.2; the job's λ is 1): the body may then
//!     trade tip error for clearance within the path-error bound, which changes which
//!     rounds screen safe; kept only if its track is safe within the bound (on the ten
//!     bench sets `--seed 1`, `101`, …, `901`, before the radii 2.25 and 2.5: 182
//!     safe runs of 200 against 180, map seeds 503 and 716, of which 503 is now safe
//!     at 2.5 × R_min; none of the six unsafe maps of three fresh sets; 0.4–1.3 s more
//!     on a map that stays unsafe);
//! 12. where even that leaves the kept track unsafe or beyond the bound, reshapes the
//!     kept curve with the tracker in the loop ([`SafetyParams::shape`]; the module
//!     `shape`): a clamped cubic B-spline fitted to it over
//!     [`SHAPE_CONTROL_POINTS`] control points, whose interior points a seeded swarm
//!     moves by up to [`SHAPE_SPREAD_MM`] to minimise the screened track's summed
//!     penetration (with its path error, the curve's clearance and its curvature
//!     limit as penalties); kept only if the curve keeps the radius clear within the
//!     curvature limit and its full track is safe within the bound. Every pass
//!     before it plans curves by the map alone; this one lets the body's measured
//!     deviation — largest in the base section, which is pinned to the curve's pose
//!     — shape the curve. On the sixteen bench sets (`crrt bench safety --seed 1`,
//!     `101`, …, `1501`) it made 5 of the 22 maps every earlier step left unsafe safe
//!     within the bound (map seeds 415, 601, 915, 1017, 1409; 190 of the ten sets'
//!     200 maps, 112 of the six fresh sets' 119 that admit a path). Its objective's
//!     screens run on a lighter budget (shorter descents, no obstacle-aware swarm),
//!     which made the same five maps safe: a whole run on those 22 maps took
//!     2.4–17.5 s (mean 8.5 s, the thirteenth session's runs), against 5.3–46.5 s
//!     (mean 17.0 s, the twelfth session's) with the screen's own budget and 0.5–4.4 s
//!     without the step; the tracker's faster descents then cut a hard map's run to
//!     about 0.72–0.74 of that, and evaluations that stop once they cannot beat their
//!     particle's best (the same search and curve) to about 0.7 of that again
//!     (BENCHMARKS.md, "Shaping the curve with the tracker in the loop", "A cheaper
//!     objective for the curve shaping", "The same tracks in less time", "Stopping the
//!     shaping's evaluations once they cannot win").
//!
//! Where no path keeps the field, a raise is undone (and the next round tries another
//! planner seed), else the margin is halved down to the bare radius (with a note; once
//! only at a larger turning radius, then the radius is given up). Measured on three
//! sets of 20 cluttered maps with the goal 10 mm from the border (`crrt bench safety
//! --seed 1`, `--seed 101`, `--seed 201`): 19, 19 and 19 safe runs (18, 18 and 19
//! without the start headings' rounds; 18, 14 and 19 without those nor the open
//! lattice's rounds; 16, 12 and 17 with R_min alone and no lattice;
//! 14, 12 and 17 without the deviation-aware push; 7 on the first set for
//! the uniform policy; BENCHMARKS.md, "Whole-body safety"); the rest end with an
//! unsafe track, which the front ends report (exit 1).
//!
//! The tracker's own collision repair (see [`crate::track`]) runs inside every round.
//! [`Strategy::Uniform`] is the earlier policy (one uniform margin, falling back to the
//! bare radius), kept for comparison.

mod around;
mod clearance;
mod feeder;
mod hint;
mod keep;
mod last_passes;
mod params;
mod radii;
mod rounds;
mod shape;
mod turning;
mod widen;

pub use around::AROUND_DISC;
use around::around_contacts;
use feeder::{feeder_pass, on_feeder, touches_on_feeder};
pub use keep::FULL_TRACKS;
use keep::*;
use last_passes::last_passes;
pub use last_passes::{LONG_RAMP_MM, LOW_TIP_WEIGHT};
pub use params::{Effort, SafetyParams, Strategy};
use radii::*;
use rounds::*;
use shape::shape_curve;
pub use shape::{
    SHAPE_CHECK_AT, SHAPE_CONTROL_POINTS, SHAPE_ITERATIONS, SHAPE_KEEP_FRACTION, SHAPE_PARTICLES,
    SHAPE_PATIENCE, SHAPE_SECOND_CHECK_AT, SHAPE_SECOND_KEEP_FRACTION, SHAPE_SPREAD_MM,
};
use turning::*;

pub use clearance::{ClearanceField, ramp_factor};
pub use hint::{ENDPOINT_NEAR_MM, TIGHT_ENDPOINT_MM, endpoint_note, endpoint_note_of_smooth};
pub use widen::{
    BODY_WEIGHT, BODY_WINDOW_MM, Deviations, Keep, MAX_SWEEPS, MOVES_MM, RoomMap, SAMPLE_MM,
    TURN_WEIGHT, Widened, widen_path, widen_path_body,
};

use std::f64::consts::PI;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result, check_non_negative};
use crate::geom::{Vec2, max_turn, polyline_length, v2};
use crate::kinematics::{Pose2, Robot, wrap_angle};
use crate::map::GridMap;
use crate::pipeline::Stage;
use crate::planner::{
    Distances, OpenCosts, PlanResult, PlannerParams, TurnConstraint, open_lattice_with,
    plan_with_distances,
};
use crate::smooth::{SmoothParams, SmoothResult, smooth_path};
use crate::track::{
    CONTACT_TOLERANCE_MM, TrackParams, TrackResult, TrackSummary, Trajectory, screen, track,
};

/// Clearance (mm) added beyond a touching point's measured deviation when the required
/// clearance is raised near a contact.
pub const SAFETY_MM: f64 = 2.0;

/// Deviation-aware pushes ([`widen_path_body`]) of a touching round's path, each with
/// the deviations of every track before it, while the track still touches.
pub const REPUSHES: usize = 2;

/// Most touching steps a round's track may have for [`REPUSHES`] to be tried: tracks
/// that touch along much of the curve were not made safe by them (BENCHMARKS.md,
/// "Whole-body safety") and each costs a track.
pub const REPUSH_MAX_STEPS: usize = 10;

/// What the main job runs: the map, endpoints and each stage's parameters. The body
/// radius is `planner.radius`; the smoother's and the robot's radius are set from it.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// The map.
    pub map: &'a GridMap,
    /// Its collision checker.
    pub checker: &'a CollisionChecker,
    /// Start (mm).
    pub start: Vec2,
    /// Goal (mm).
    pub goal: Vec2,
    /// Planner parameters; `radius` is the body radius.
    pub planner: PlannerParams,
    /// Smoother parameters (`radius` is overwritten with the body radius).
    pub smooth: SmoothParams,
    /// The robot (`body_radius` is overwritten with the body radius).
    pub robot: Robot,
    /// Tracking parameters.
    pub track: TrackParams,
}

/// The outcome of [`plan_smooth_track`]: the chosen round's results, as far as the run
/// got.
#[derive(Debug, Clone)]
pub struct SafeRun {
    /// The plan of the chosen round (`success = false` when no path was found).
    pub plan: PlanResult,
    /// Its smoothed trajectory, if smoothing succeeded.
    pub smooth: Option<SmoothResult>,
    /// Its track on the real map, if a trajectory was smoothed.
    pub track: Option<TrackResult>,
    /// The largest extra clearance (mm) the chosen round planned with.
    pub extra_clearance_mm: f64,
    /// The largest margin (mm) a path kept at the job's own turning radius (the first
    /// of [`SafetyParams::turn_radii`]): the job's margin where one did, a halving of it
    /// where none did, 0 where none kept any (the bare radius) or none was found there.
    /// Below the margin, the map's passages are tighter than the margin asks (on the
    /// bench's maps, most unsafe answers are there).
    pub margin_mm: f64,
    /// Largest distance (mm) the chosen round pushed a planned path node into free
    /// space ([`widen_path`]; `plan.path` is then the pushed path, `plan.raw_path` the
    /// tree's); 0 if none.
    pub pushed_mm: f64,
    /// Plan–smooth–track rounds that produced a track (each deviation-aware push of a
    /// round's path, [`widen_path_body`], counts as a round of its own).
    pub rounds: usize,
    /// Index of the chosen round among them.
    pub chosen: usize,
    /// Notes for the user (fallbacks, rounds).
    pub notes: Vec<String>,
    /// Of `notes`, the one naming a tight endpoint or the feeder line as the cause of
    /// the deepest contact ([`endpoint_note`]), for front ends that end their warning
    /// with it.
    pub endpoint_note: Option<String>,
    /// Why the run stopped before tracking (no path, no clear curve); `None` when it
    /// tracked.
    pub failure: Option<String>,
}

/// Plans, smooths and tracks `job` with the clearance policy of `safety` (see the
/// module docs). `on_stage` is called as each round's stages start; `progress(done,
/// total)` is the tracker's progress of each round (false cancels); `cancel` is polled
/// while planning (true cancels).
///
/// Errors: invalid parameters or input a stage finds bad (a start or goal without room
/// for the body), and [`CrrtError::Interrupted`] through `progress`. A run that finds
/// no path even with the bare body radius, or no clear curve along it, is `Ok` with
/// [`SafeRun::failure`] set. Deterministic: round k plans with seed `seed + k`.
pub fn plan_smooth_track(
    job: &Job<'_>,
    safety: &SafetyParams,
    on_stage: &dyn Fn(Stage),
    progress: &dyn Fn(usize, usize) -> bool,
    cancel: &dyn Fn() -> bool,
) -> Result<SafeRun> {
    safety.validate()?;
    let ramped_room = safety.strategy == Strategy::Ramped && safety.room > 0.0;
    // The room's distance transform, and with it the checker's distance grid (which
    // every repair reads and the first obstacle-aware swarm would build anyway: built
    // now, off the path of the rounds, its repairs take the grid's bounds from the
    // first round on, with the same answers), sharing the transform they have in common.
    let room = if ramped_room {
        let edt = job.checker.transform_with_grid(job.map);
        Some(RoomMap::from_transform(job.map, edt))
    } else {
        job.checker.distance_grid();
        None
    };
    let hooks = RoundHooks {
        on_stage,
        progress,
        cancel,
        room: room.as_ref().map(|m| (m, safety.room)),
    };
    let mut run = match safety.strategy {
        // The earlier policy, as it was: no pushing.
        Strategy::Uniform => uniform(
            job,
            safety,
            &RoundHooks {
                room: None,
                ..hooks
            },
        )?,
        Strategy::Ramped => ramped(job, safety, &hooks)?,
    };
    if let (Some(smooth), Some(t)) = (&run.smooth, &run.track)
        && let Some(note) = endpoint_note_of_smooth(job.checker, smooth, t)
    {
        run.notes.push(note.clone());
        run.endpoint_note = Some(note);
    }
    Ok(run)
}

/// The earlier policy: radius + margin on the real map, else the bare radius.
fn uniform(job: &Job<'_>, safety: &SafetyParams, hooks: &RoundHooks<'_>) -> Result<SafeRun> {
    let r = job.planner.radius;
    let mut notes = Vec::new();
    if safety.margin > 0.0 {
        let wide = PlannerParams {
            radius: r + safety.margin,
            ..job.planner.clone()
        };
        // An endpoint without room for the wider body is no error here.
        let real = Planning {
            map: job.map,
            checker: job.checker,
            distances: &Distances::new(),
        };
        match round(job, real, wide, safety.margin, hooks, None) {
            Ok(Ok(done)) => return finish(job, hooks, vec![done], safety.max_e_path_pct, notes),
            Err(CrrtError::Interrupted) => return Err(CrrtError::Interrupted),
            _ => {}
        }
        notes.push(format!(
            "no path keeps the {} mm tracking margin around the {r} mm body; planning with \
             the body radius alone (the body may touch obstacles)",
            safety.margin
        ));
    }
    bare(job, safety, notes, hooks)
}

/// Plans with the bare radius on the real map.
fn bare(
    job: &Job<'_>,
    safety: &SafetyParams,
    notes: Vec<String>,
    hooks: &RoundHooks<'_>,
) -> Result<SafeRun> {
    let params = job.planner.clone();
    Ok(
        match round(
            job,
            Planning {
                map: job.map,
                checker: job.checker,
                distances: &Distances::new(),
            },
            params,
            0.0,
            hooks,
            None,
        )? {
            Ok(done) => finish(job, hooks, vec![done], safety.max_e_path_pct, notes)?,
            Err(m) => missed(m, notes),
        },
    )
}

/// Default [`SafetyParams::turn_radii`]: turning radii of the `Ramped` rounds, as
/// multiples of the job's `min_turn_radius` (R_min, the robot's L/θmax by default), in
/// the order tried while no round is safe within the path-error bound. A larger radius
/// is always trackable (the robot's limits are unchanged) and lowers the body's
/// deviation from the curve, but no one radius suits every map, and larger ones more
/// often find no path (BENCHMARKS.md, "Whole-body safety"). 2.25 and 2.5 were added
/// last: on the 200 maps of the ten bench sets (`--seed 1`, …, `901`) they made map
/// seeds 711, 517 and 503 safe (711 is safe at 2.25 × R_min with every planner seed
/// tried, at no radius of the first four; 503 was safe before only through the
/// low-tip-weight pass, now at 2.5 × R_min with less path error), and on three sets
/// fresh for them (`--seed 1301`,
/// `1401`, `1501`) map seed 1407 (55 of 60 against 54); they cost time only where
/// no round at the first four is safe within the bound.
pub const TURN_RADIUS_FACTORS: [f64; 6] = [1.0, 2.0, 1.5, 3.0, 2.25, 2.5];

/// Default [`SafetyParams::start_headings`]: turns (rad) of the start heading of the
/// first round's curve, in the order tried, each a start heading the rounds' plans
/// must respect. The start heading limits the first edge's direction, along which
/// the curve and its feeder line start, and so where the first turns fall along the
/// body. On the three bench sets of BENCHMARKS.md, "Whole-body
/// safety", these four at 1.5 × R_min made two more maps safe (map seeds 12 and 107,
/// both by the turn of 0.3 rad); at 1 × R_min they made none, nor did any one turn of
/// ±0.1, ±0.2 or −0.3 rad alone at 1.5 × R_min. On two further sets (`--seed 301`,
/// `--seed 401`) they made no map safe: a source of other routes, not a cure. The turns
/// of ±0.1 rad, tried last until the eighteenth session, changed no track on the 560
/// runs of 28 bench sets (BENCHMARKS.md, "Fewer passes, the same maps safe"), and
/// are no longer tried.
pub const START_HEADING_OFFSETS: [f64; 2] = [0.3, -0.3];

/// Default [`SafetyParams::later_passes_max_touching`]: on the 47 maps of 28 bench sets
/// (`crrt bench safety --seed 1`, `101`, …, `2501`, and `--seed 1`, `101` with
/// `--run-seed-offset 1000`) whose turning radii's rounds left no track safe within
/// the bound, the passes after them made 25 safe within the bound, whose best track
/// had touched at 0.7–33 % of its steps, and none of the 8 that touched at 53–70 %,
/// which they took 1.8–6.0 s each on (BENCHMARKS.md, "Giving up sooner where the body
/// touches along most of the curve"). On the 68 sets of the twenty-second session
/// (1360 runs), the 46 maps they saved had touched at 0.6–33 % of their steps, and none
/// of the 6 at 34–48 % (1.6–5.4 s each), three of which (44–48 %) 0.4 now stops at.
pub const LATER_PASSES_MAX_TOUCHING: f64 = 0.4;

/// Whether the passes after the turning radii's rounds may be tried after a best
/// track with summary `s`: it touches at no more than `max_touching` of its steps.
fn later_passes_may_help(s: &TrackSummary, max_touching: f64) -> bool {
    s.colliding_steps as f64 <= max_touching * s.steps as f64
}

/// Whether a best track with summary `s` is one the later passes are not tried on: not
/// safe within the bound, and touching at more than
/// [`SafetyParams::later_passes_max_touching`] of its steps.
fn past_later_passes(safety: &SafetyParams, s: &TrackSummary) -> bool {
    !is_good(s, safety.max_e_path_pct)
        && !later_passes_may_help(s, safety.later_passes_max_touching)
}

/// `job` planning and smoothing with turns of `factor` × its radius (and the
/// smoother's curvature limit divided by `factor`).
fn with_turn_radius<'a>(job: &Job<'a>, factor: f64) -> Job<'a> {
    let mut at = job.clone();
    if factor != 1.0 {
        at.planner.min_turn_radius = factor * job.planner.min_turn_radius;
        at.smooth.min_turn_radius = factor * job.planner.min_turn_radius;
        at.smooth.curvature_limit = job.smooth.curvature_limit / factor;
    }
    at
}

/// The ramped field, raised near contacts round after round, at each turning radius
/// of [`SafetyParams::turn_radii`] in turn (the `curvature` turn test only; other tests
/// plan with the job's radius alone).
fn ramped(job: &Job<'_>, safety: &SafetyParams, hooks: &RoundHooks<'_>) -> Result<SafeRun> {
    let (mut run, gave_up) = ramped_on(job, safety, hooks, HELPERS, Choice::Full)?;
    let bound = safety.max_e_path_pct;
    if safety.shape
        && !gave_up
        && let (Some(smooth), Some(t)) = (&run.smooth, &run.track)
        && !is_good(&t.summary, bound)
        && let Some(shaped) = shape_curve(job, safety, hooks, smooth, t)?
    {
        run.notes.push(format!(
            "whole-body safety: no round's track was safe within the path-error bound; \
             the kept curve reshaped with the tracker in the loop (a clamped cubic \
             B-spline over {SHAPE_CONTROL_POINTS} control points, moved up to {:.1} mm \
             from their fit to the curve, {} screened tracks): its track is safe within \
             the bound",
            shaped.moved_mm, shaped.evaluations
        ));
        run.smooth = Some(shaped.smooth);
        run.track = Some(shaped.track);
    }
    if safety.later_passes_on()
        && !gave_up
        && run
            .track
            .as_ref()
            .is_some_and(|t| !is_good(&t.summary, bound))
    {
        run.notes.push(format!(
            "whole-body safety: no later pass ({}, where they apply) made a track safe \
             within the path-error bound; the kept track is the best round's",
            safety.later_passes_named()
        ));
    }
    if let Some(s) = run.track.as_ref().map(|t| &t.summary)
        && s.safe
        && s.max_e_path_pct > bound
    {
        run.notes.push(format!(
            "whole-body safety: no round kept the body clear with the max path error \
             within {bound} % of the robot length; the kept track is safe with {:.2} % \
             (the body's clearance comes first)",
            s.max_e_path_pct
        ));
    }
    Ok(run)
}

/// Threads besides the caller's that run the turning radii (and the start headings) of
/// the main job: two at a time on the 2 cores the job is meant for.
const HELPERS: usize = 1;

/// [`ramped`] with `helpers` threads besides this one running radii (0: in turn here),
/// but for the curve shaping; and whether it gave up after the turning radii's rounds
/// ([`SafetyParams::later_passes_max_touching`]), which the shaping then skips too.
fn ramped_on(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
    choice: Choice,
) -> Result<(SafeRun, bool)> {
    let r = job.planner.radius;
    let curvature = plans_curvature(job);
    let factors = if curvature {
        &safety.turn_radii[..]
    } else {
        &safety.turn_radii[..1]
    };
    let mut notes = Vec::new();
    let mut rounds: Vec<Round> = Vec::new();
    // One distance transform of the map for the push and every field.
    let (start, goal, hold) = (job.start, job.goal, r + safety.hold);
    let initial = match hooks.room {
        Some((room, _)) => ClearanceField::ramped_with(
            job.map,
            Arc::clone(room.distances()),
            start,
            goal,
            safety.margin,
            hold,
            safety.ramp,
        ),
        None => ClearanceField::ramped(job.map, start, goal, safety.margin, hold, safety.ramp),
    };
    let turnings: Vec<(Job<'_>, f64)> = factors
        .iter()
        .map(|&f| (with_turn_radius(job, f), f))
        .collect();
    let at = Radii {
        safety,
        hooks,
        initial: &initial,
        helpers,
        shared: SharedGrown::default(),
    };
    let good = at.run(&turnings, true, &mut rounds, &mut notes)?;
    // The largest margin a path kept at the job's own turning radius.
    let at_first = rounds
        .iter()
        .filter(|r| r.turn_factor == factors[0])
        .map(|r| r.margin)
        .fold(0.0, f64::max);
    if rounds.is_empty() {
        notes.push(format!(
            "no path keeps any margin around the {r} mm body; planning with the body radius \
             alone (the body may touch obstacles)"
        ));
        let mut run = bare(job, safety, notes, hooks)?;
        // As after the rounds below: a track touching along most of the curve is one
        // the curve shaping (the one later pass here) made safe on none of the maps.
        let gave_up = safety.shape
            && run
                .track
                .as_ref()
                .is_some_and(|t| past_later_passes(safety, &t.summary));
        if let Some(t) = run.track.as_ref().filter(|_| gave_up) {
            run.notes.push(format!(
                "whole-body safety: the track touches at {} of its {} steps, more than {} % \
                 of them; the curve shaping was not tried, as it made no such track safe on \
                 the bench's maps (the exhaustive effort tries it)",
                t.summary.colliding_steps,
                t.summary.steps,
                100.0 * safety.later_passes_max_touching
            ));
        }
        return Ok((run, gave_up));
    }
    let h0 = rounds[0].traj.pose(rounds[0].traj.start()).heading;
    let f = safety.start_heading_turn;
    // A start heading only narrows the paths a job may plan: where the turning radius
    // of the start headings' rounds, tried with the heading free, planned no round
    // (no path keeps its field, or no clear curve along one), neither would they.
    let none_at_f = factors.contains(&f) && !rounds.iter().any(|r| r.turn_factor == f);
    let bound = safety.max_e_path_pct;
    // Whether some round's screen touches at few enough steps for the later passes:
    // the kept round is the shallowest, and where every round's body axis reaches an
    // obstacle (the full radius deep) it may be one touching along most of the curve.
    let max_touching = safety.later_passes_max_touching;
    let some_may = rounds
        .iter()
        .any(|r| later_passes_may_help(&r.track.summary, max_touching));
    let first = choice.pick(job, hooks, rounds, bound)?;
    // The body touched on the feeder line: rounds whose curves start along directions
    // with a clear line behind the start (the module `feeder`).
    let first = if curvature
        && job.planner.start_heading.is_none()
        && !job.track.check_feeder
        && touches_on_feeder(&first.track, first.round.traj.start())
    {
        feeder_pass(
            job, hooks, &initial, &at.shared, choice, first, bound, &mut notes,
        )?
    } else {
        first
    };
    let t = &first.track.summary;
    let gave_up = safety.later_passes_on() && past_later_passes(safety, t) && !some_may;
    if gave_up {
        notes.push(format!(
            "whole-body safety: the best round's track touches at {} of its {} steps, and \
             every round's at more than {} % of them; the later passes ({}) were not \
             tried, as none made such a track safe on the bench's maps (the exhaustive \
             effort tries them)",
            t.colliding_steps,
            t.steps,
            100.0 * safety.later_passes_max_touching,
            safety.later_passes_named()
        ));
    }
    let free_start = curvature && job.planner.start_heading.is_none();
    let p = if good
        || gave_up
        || !free_start
        || none_at_f
        || safety.start_headings.is_empty()
        || is_good(&first.track.summary, bound)
    {
        first
    } else {
        // Then other start headings, turned from that of the first round's curve, at
        // their own turning radius: kept only where their best full track ranks above
        // the radii's.
        let headings: Vec<(Job<'_>, f64)> = safety
            .start_headings
            .iter()
            .map(|&d| {
                let mut at = with_turn_radius(job, f);
                at.planner.start_heading = Some(wrap_angle(h0 + d));
                (at, f)
            })
            .collect();
        let mut more = Vec::new();
        at.run(&headings, false, &mut more, &mut notes)?;
        if more.is_empty() {
            first
        } else {
            better_of(first, choice.pick(job, hooks, more, bound)?, bound)
        }
    };
    // The later passes' own runs, where they ran and kept a track; else the best round.
    let go_on = !gave_up && !is_good(&p.track.summary, bound);
    let around = if go_on && safety.around_contacts {
        around_contacts(job, safety, hooks, helpers, &p)?
    } else {
        None
    };
    let later = if go_on && around.is_none() {
        last_passes(job, safety, hooks, helpers, choice, p.rounds)?
    } else {
        None
    };
    let (mut run, gave_up) = match around.or(later) {
        Some(mut run) => {
            notes.append(&mut run.notes);
            run.notes = notes;
            (run, false)
        }
        None => (kept(job, p, notes), gave_up),
    };
    run.margin_mm = at_first;
    Ok((run, gave_up))
}

/// Whether `job` plans with the `curvature` turn test (curves of bounded curvature,
/// which the other turning radii and the curve shaping are for).
fn plans_curvature(job: &Job<'_>) -> bool {
    job.planner
        .turn_test()
        .is_some_and(|t| t.kind == TurnConstraint::Curvature)
}

/// Whether a track is safe with its path error within `bound_pct`.
pub(crate) fn is_good(s: &TrackSummary, bound_pct: f64) -> bool {
    s.safe && s.max_e_path_pct <= bound_pct
}

#[cfg(test)]
mod tests;
