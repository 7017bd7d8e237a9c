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
//!    then 3 × R_min; a larger radius is always trackable and the body deviates less
//!    from a gentler curve, but no one radius suits every map) — two radii at a time,
//!    on this thread and one other, each taking the next radius when its last one
//!    ends, appended in order up to the first radius with a good round, so the result
//!    is that of trying them in turn;
//! 7. keeps the best round: the rounds ranked by their screens (safe with the path
//!    error within bound, else safe, else the shallowest contact), the best tracked in
//!    full ([`crate::track::track`], so the kept track is the tracker's own and `crrt
//!    track` reproduces it) and kept unless its full track falls to a worse class than
//!    its screen, then the next (at most [`FULL_TRACKS`] full tracks);
//! 8. where that full track is not safe within the bound, does 1–5 again at 1.5 ×
//!    R_min with the planner's start heading fixed to turns of the first round's
//!    curve's ([`SafetyParams::start_headings`]: ±0.3, then ±0.1 rad; the first edge
//!    respects it), two at a time as in 6, keeps the best of those rounds as in 7,
//!    and keeps it in place of the first only where its full track ranks above — the
//!    start heading sets the feeder line and where the first turns fall along the
//!    body (not where 1.5 × R_min, tried with the heading free, planned no round: a
//!    start heading only narrows the paths).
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

mod clearance;
mod widen;

pub use clearance::{ClearanceField, ramp_factor};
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

/// How the main job chooses the clearance it plans with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Strategy {
    /// Body radius + `margin` everywhere; if no path keeps it, the bare radius
    /// everywhere (the policy before whole-body safety). One round.
    Uniform,
    /// A [`ClearanceField`] ramped from the endpoints, raised near contacts over up to
    /// `rounds` further rounds.
    #[default]
    Ramped,
}

/// Parameters of [`plan_smooth_track`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SafetyParams {
    /// The policy.
    pub strategy: Strategy,
    /// Clearance (mm) asked beyond the body radius where the map has room.
    pub margin: f64,
    /// Distance (mm) from the start and the goal within which no margin is asked.
    pub hold: f64,
    /// Length (mm) over which the margin ramps up beyond `hold`.
    pub ramp: f64,
    /// Further plan–smooth–track rounds after touching tracks, at each turning radius
    /// of `turn_radii` (0: one round per radius). Default 1: on the three bench sets
    /// of BENCHMARKS.md, "Whole-body safety", 3 (the default before the turning
    /// radii) made no further map safe and cost time.
    pub rounds: usize,
    /// Path-error bound (% of the robot length) a track must keep to be accepted
    /// without looking further (the paper's best physical figure, 2.51 %).
    pub max_e_path_pct: f64,
    /// Clearance (mm) beyond the body radius toward which every `Ramped` round pushes
    /// the planned path's nodes where the map has room ([`widen_path`]); 0 turns it
    /// off.
    pub room: f64,
    /// Turning radii of the `Ramped` rounds as multiples (each at least 1) of the
    /// job's `min_turn_radius`, in the order tried while no round is safe within the
    /// path-error bound (the `curvature` turn test only; other tests plan with the
    /// first). Default [`TURN_RADIUS_FACTORS`].
    pub turn_radii: Vec<f64>,
    /// Whether each turning radius's first touching `Ramped` round is followed by a
    /// round on the [`open_lattice`](crate::planner::open_lattice)'s path (curvature
    /// test only). Default on: on the three bench sets of BENCHMARKS.md, "Whole-body
    /// safety", 55 safe runs of 60 with it, 51 without (at ba7d765).
    pub open_lattice: bool,
    /// Start headings for the planner (its first edge respects them), as turns (rad,
    /// counter-clockwise positive) of the start heading of the first round's curve,
    /// tried after every turning radius of `turn_radii` while no round is
    /// safe within the path-error bound: each a radius's ramped rounds of its own, at
    /// `start_heading_turn` (curvature test, and only when the job leaves the start
    /// heading free). Default [`START_HEADING_OFFSETS`]; empty turns them off.
    pub start_headings: Vec<f64>,
    /// Turning radius (a multiple, at least 1, of the job's `min_turn_radius`) of the
    /// `start_headings` rounds. Default 1.5.
    pub start_heading_turn: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        SafetyParams {
            strategy: Strategy::Ramped,
            margin: 10.0,
            hold: 5.0,
            ramp: 40.0,
            rounds: 1,
            max_e_path_pct: 2.51,
            room: 70.0,
            turn_radii: TURN_RADIUS_FACTORS.to_vec(),
            open_lattice: true,
            start_headings: START_HEADING_OFFSETS.to_vec(),
            start_heading_turn: 1.5,
        }
    }
}

impl SafetyParams {
    /// Checks every field (finite, non-negative, bounded rounds, 1 to 8 turning radii
    /// of at least 1 × and at most 100 × the job's).
    pub fn validate(&self) -> Result<()> {
        if self.turn_radii.is_empty() || self.turn_radii.len() > 8 {
            return Err(CrrtError::param(
                "turn_radii",
                format!("needs 1 to 8 factors, got {}", self.turn_radii.len()),
            ));
        }
        if let Some(f) = self.turn_radii.iter().find(|f| !(1.0..=100.0).contains(*f)) {
            return Err(CrrtError::param(
                "turn_radii",
                format!(
                    "{f} is not a factor from 1 to 100 (a smaller turning radius than the \
                     job's is not trackable)"
                ),
            ));
        }
        if self.start_headings.len() > 8 {
            return Err(CrrtError::param(
                "start_headings",
                format!("at most 8 turns, got {}", self.start_headings.len()),
            ));
        }
        if let Some(d) = self
            .start_headings
            .iter()
            .find(|d| !(-PI..=PI).contains(*d))
        {
            return Err(CrrtError::param(
                "start_headings",
                format!("{d} is not a turn (rad) from -pi to pi"),
            ));
        }
        if !(1.0..=100.0).contains(&self.start_heading_turn) {
            return Err(CrrtError::param(
                "start_heading_turn",
                format!(
                    "{} is not a factor from 1 to 100 (a smaller turning radius than the \
                     job's is not trackable)",
                    self.start_heading_turn
                ),
            ));
        }
        check_non_negative("margin", self.margin)?;
        check_non_negative("hold", self.hold)?;
        check_non_negative("ramp", self.ramp)?;
        check_non_negative("max_e_path_pct", self.max_e_path_pct)?;
        check_non_negative("room", self.room)?;
        if self.rounds > 20 {
            return Err(CrrtError::param(
                "rounds",
                format!("{} is too many (at most 20)", self.rounds),
            ));
        }
        Ok(())
    }
}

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
    let room = ramped_room.then(|| RoomMap::new(job.map));
    let hooks = RoundHooks {
        on_stage,
        progress,
        cancel,
        room: room.as_ref().map(|m| (m, safety.room)),
    };
    match safety.strategy {
        // The earlier policy, as it was: no pushing.
        Strategy::Uniform => uniform(
            job,
            safety,
            &RoundHooks {
                room: None,
                ..hooks
            },
        ),
        Strategy::Ramped => ramped(job, safety, &hooks),
    }
}

#[derive(Clone, Copy)]
struct RoundHooks<'a> {
    on_stage: &'a dyn Fn(Stage),
    progress: &'a dyn Fn(usize, usize) -> bool,
    cancel: &'a dyn Fn() -> bool,
    /// The real map's room and the clearance beyond the radius to push the path toward.
    room: Option<(&'a RoomMap, f64)>,
}

/// One plan → smooth → track round on a planning map (`grown`) and the real map.
struct Round {
    plan: PlanResult,
    smooth: SmoothResult,
    traj: Trajectory,
    /// The screening track ([`screen`]); [`finish`] tracks the kept round in full.
    track: TrackResult,
    extra: f64,
    /// Largest distance (mm) a path node was pushed ([`widen_path`]); 0 if none.
    pushed: f64,
    /// The planned (optimised) path before any push.
    planned: Vec<Vec2>,
    /// Its turning radius as a multiple of the job's ([`SafetyParams::turn_radii`]).
    turn_factor: f64,
}

/// How a round ended without a track.
enum Missed {
    /// No path on the planning map.
    NoPath(PlanResult),
    /// A path, but no clear curve along it.
    NoCurve(PlanResult, String),
}

/// A planning map: the map a round plans and smooths on (the real map's obstacles and
/// border grown by a field), its checker, and its distance transform once computed.
struct Grown {
    map: GridMap,
    checker: CollisionChecker,
    distances: Distances,
}

/// Where a round plans: a planning map, its checker and its distances.
#[derive(Clone, Copy)]
struct Planning<'a> {
    map: &'a GridMap,
    checker: &'a CollisionChecker,
    distances: &'a Distances,
}

impl<'a> From<&'a Grown> for Planning<'a> {
    fn from(g: &'a Grown) -> Self {
        Planning {
            map: &g.map,
            checker: &g.checker,
            distances: &g.distances,
        }
    }
}

/// Which field a planning map was grown from, where several turning radii share it:
/// the initial field, or the initial field with another margin.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pristine {
    Initial,
    Margin(f64),
}

/// The planning maps of the fields every turning radius starts from (the initial field
/// and its halved margins), grown once and shared by the radii that plan on them.
#[derive(Default)]
struct SharedGrown {
    slots: std::sync::Mutex<Vec<(Pristine, Arc<GrownSlot>)>>,
}

/// One shared planning map, grown by the first radius that asks for it.
type GrownSlot = std::sync::Mutex<Option<Arc<Grown>>>;

impl SharedGrown {
    /// The planning map of `field` (grown from `key`): the shared one, grown here by
    /// the first radius that asks (another asking meanwhile waits for it).
    fn get(&self, key: Pristine, field: &ClearanceField, map: &GridMap) -> Result<Arc<Grown>> {
        let slot = {
            let mut slots = self.slots.lock().unwrap_or_else(|e| e.into_inner());
            match slots.iter().find(|(k, _)| *k == key) {
                Some((_, s)) => Arc::clone(s),
                None => {
                    let s: Arc<GrownSlot> = Arc::default();
                    slots.push((key, Arc::clone(&s)));
                    s
                }
            }
        };
        let mut g = slot.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(g) = &*g {
            return Ok(Arc::clone(g));
        }
        let grown = Arc::new(grow(field, map)?);
        *g = Some(Arc::clone(&grown));
        Ok(grown)
    }
}

/// The planning map of `field` on `map`.
fn grow(field: &ClearanceField, map: &GridMap) -> Result<Grown> {
    let grown = field.grow(map)?;
    let checker = CollisionChecker::new(&grown);
    Ok(Grown {
        map: grown,
        checker,
        distances: Distances::new(),
    })
}

fn round(
    job: &Job<'_>,
    at: Planning<'_>,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
    again: Option<(&Round, &Deviations)>,
) -> Result<std::result::Result<Round, Missed>> {
    let plan = match again {
        Some((r, _)) => r.plan.clone(),
        None => {
            (hooks.on_stage)(Stage::Plan);
            plan_with_distances(
                at.map,
                at.checker,
                job.start,
                job.goal,
                &plan_params,
                hooks.cancel,
                at.distances,
            )?
        }
    };
    round_on(job, at.checker, plan_params, extra, hooks, again, plan)
}

/// A round on the [`open_lattice`](crate::planner::open_lattice)'s path
/// ([`OpenCosts::default`]) on the planning map (`at`), its clearance cost read from
/// the real map's room (`hooks.room`, without which there is no such round): the
/// lattice keeps to open space and changes curvature rarely where the tree's shortest
/// path may thread the body through clutter.
/// `None` when the lattice finds no path or no clear curve along it, and for paths of a
/// turn test other than `curvature` (the lattice plans only those).
fn open_round(
    job: &Job<'_>,
    at: Planning<'_>,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
) -> Result<Option<Round>> {
    let curvature = plan_params
        .turn_test()
        .is_some_and(|t| t.kind == TurnConstraint::Curvature);
    let Some((room, _)) = hooks.room.filter(|_| curvature) else {
        return Ok(None);
    };
    (hooks.on_stage)(Stage::Plan);
    let plan = open_lattice_with(
        at.map,
        at.checker,
        job.start,
        job.goal,
        &plan_params,
        &OpenCosts::default(),
        &|p| room.clearance(p),
        at.distances,
    )?;
    Ok(round_on(job, at.checker, plan_params, extra, hooks, None, plan)?.ok())
}

/// The rest of a round from its plan: push, smooth, track.
fn round_on(
    job: &Job<'_>,
    grown_checker: &CollisionChecker,
    plan_params: PlannerParams,
    extra: f64,
    hooks: &RoundHooks<'_>,
    again: Option<(&Round, &Deviations)>,
    plan: PlanResult,
) -> Result<std::result::Result<Round, Missed>> {
    if !plan.success {
        return Ok(Err(Missed::NoPath(plan)));
    }
    let optimised = match again {
        Some((r, _)) => r.planned.clone(),
        None => plan.path.clone(),
    };
    let smooth_params = SmoothParams {
        radius: plan_params.radius,
        ..job.smooth.clone()
    };
    let mut plan = plan;
    let mut pushed = 0.0;
    let mut planned = None;
    // Only for the `curvature` test: its fillet curve is what widen_path's cost
    // measures (the B-spline the `angle` test's paths get rounds corners its own way).
    let turn = plan_params
        .turn_test()
        .filter(|t| t.kind == TurnConstraint::Curvature);
    if let (Some((room, target)), Some(turn)) = (hooks.room, turn) {
        let keep = Keep {
            checker: grown_checker,
            radius: plan_params.radius,
            turn: Some(turn),
            start_dir: plan_params.start_heading.map(|h| v2(h.cos(), h.sin())),
        };
        let target = plan_params.radius + target;
        match again {
            Some((r, dev)) => {
                // The same (pushed) path again, charged where the body touched.
                let body_target = job.planner.radius + SAFETY_MM;
                let w = widen_path_body(
                    &plan.path,
                    room,
                    target,
                    TURN_WEIGHT,
                    &keep,
                    dev,
                    body_target,
                );
                if w.max_move_mm <= 0.0 {
                    return Ok(Err(Missed::NoCurve(plan, "nothing to push".into())));
                }
                plan.path = w.path;
                pushed = plan
                    .path
                    .iter()
                    .zip(&r.planned)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max);
            }
            None => {
                let w = widen_path(&plan.path, room, target, TURN_WEIGHT, &keep);
                if w.max_move_mm > 0.0 {
                    pushed = w.max_move_mm;
                    planned = Some(std::mem::replace(&mut plan.path, w.path));
                }
            }
        }
    } else if again.is_some() {
        return Ok(Err(Missed::NoCurve(plan, "nothing to push".into())));
    }
    (hooks.on_stage)(Stage::Smooth);
    let smooth = loop {
        match smooth_path(&plan.path, grown_checker, &smooth_params) {
            Ok((_, s)) => break s,
            Err(e) if !e.is_input_error() && !matches!(e, CrrtError::Interrupted) => {
                // No clear curve along the pushed path: the planned one, if it was pushed.
                match planned.take() {
                    Some(p) => {
                        plan.path = p;
                        pushed = 0.0;
                    }
                    None => return Ok(Err(Missed::NoCurve(plan, e.to_string()))),
                }
            }
            Err(e) => return Err(e),
        }
    };
    if pushed > 0.0 {
        plan.stats.path_length_mm = polyline_length(&plan.path);
        plan.stats.max_turn_rad = max_turn(&plan.path);
    }
    let traj = Trajectory::from_smooth_result(&smooth)?;
    let robot = Robot {
        body_radius: job.planner.radius,
        ..job.robot.clone()
    };
    (hooks.on_stage)(Stage::Track);
    let track = screen(&traj, job.checker, &robot, &job.track, hooks.progress)?;
    Ok(Ok(Round {
        plan,
        smooth,
        traj,
        track,
        extra,
        pushed,
        planned: optimised,
        turn_factor: 1.0,
    }))
}

/// Ranks a track: safe within the path-error bound first, then safe, then shallow.
fn rank(s: &TrackSummary, bound_pct: f64) -> (u8, f64) {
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

fn by_rank(a: (u8, f64), b: (u8, f64)) -> std::cmp::Ordering {
    a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
}

/// Most rounds the main job tracks in full, best screened first, while the full track
/// ranks in a worse class than its screen.
pub const FULL_TRACKS: usize = 3;

/// The best of `rounds` (at least one) by the full tracker: the rounds in the order
/// of their screens' rank, each tracked in full ([`track`], with `job`'s parameters,
/// so `crrt track` on the kept curve reproduces its track) until one keeps its
/// screen's class or [`FULL_TRACKS`] have been tracked; the best full track is kept.
fn finish(
    job: &Job<'_>,
    hooks: &RoundHooks<'_>,
    rounds: Vec<Round>,
    bound_pct: f64,
    notes: Vec<String>,
) -> Result<SafeRun> {
    Ok(kept(job, pick(job, hooks, rounds, bound_pct)?, notes))
}

/// The round [`finish`] keeps, with its full track.
struct Picked {
    round: Round,
    track: TrackResult,
    /// Its index among the rounds.
    chosen: usize,
    /// Rounds screened.
    rounds: usize,
    /// Rounds tracked in full.
    tracked: usize,
}

/// [`finish`]'s choice among `rounds` (at least one).
fn pick(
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
fn kept(job: &Job<'_>, p: Picked, mut notes: Vec<String>) -> SafeRun {
    let (r, n) = (p.round, p.rounds);
    let base_radius = job.planner.min_turn_radius;
    let radius = r.plan.params.min_turn_radius;
    if n > 1 {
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
        pushed_mm: r.pushed,
        rounds: n,
        chosen: p.chosen,
        notes,
        failure: None,
    }
}

/// A run that ended without a track.
fn missed(m: Missed, notes: Vec<String>) -> SafeRun {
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
        pushed_mm: 0.0,
        rounds: 0,
        chosen: 0,
        notes,
        failure: Some(failure),
    }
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
/// often find no path (BENCHMARKS.md, "Whole-body safety").
pub const TURN_RADIUS_FACTORS: [f64; 4] = [1.0, 2.0, 1.5, 3.0];

/// Default [`SafetyParams::start_headings`]: turns (rad) of the start heading of the
/// first round's curve, in the order tried, each a start heading the rounds' plans
/// must respect. The start heading sets the feeder line and where the first turns
/// fall along the body. On the three bench sets of BENCHMARKS.md, "Whole-body
/// safety", these four at 1.5 × R_min made two more maps safe (map seeds 12 and 107,
/// both by the turn of 0.3 rad); at 1 × R_min they made none, nor did any one turn of
/// ±0.1, ±0.2 or −0.3 rad alone at 1.5 × R_min. On two further sets (`--seed 301`,
/// `--seed 401`) they made no map safe: a source of other routes, not a cure.
pub const START_HEADING_OFFSETS: [f64; 4] = [0.3, -0.3, 0.1, -0.1];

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
    ramped_on(job, safety, hooks, HELPERS)
}

/// Threads besides the caller's that run the turning radii (and the start headings) of
/// the main job: two at a time on the 2 cores the job is meant for.
const HELPERS: usize = 1;

/// [`ramped`] with `helpers` threads besides this one running radii (0: in turn here).
fn ramped_on(
    job: &Job<'_>,
    safety: &SafetyParams,
    hooks: &RoundHooks<'_>,
    helpers: usize,
) -> Result<SafeRun> {
    let r = job.planner.radius;
    let curvature = job
        .planner
        .turn_test()
        .is_some_and(|t| t.kind == TurnConstraint::Curvature);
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
    if rounds.is_empty() {
        notes.push(format!(
            "no path keeps any margin around the {r} mm body; planning with the body radius \
             alone (the body may touch obstacles)"
        ));
        return bare(job, safety, notes, hooks);
    }
    let h0 = rounds[0].traj.pose(rounds[0].traj.start()).heading;
    let f = safety.start_heading_turn;
    // A start heading only narrows the paths a job may plan: where the turning radius
    // of the start headings' rounds, tried with the heading free, planned no round
    // (no path keeps its field, or no clear curve along one), neither would they.
    let none_at_f = factors.contains(&f) && !rounds.iter().any(|r| r.turn_factor == f);
    let bound = safety.max_e_path_pct;
    let first = pick(job, hooks, rounds, bound)?;
    let free_start = curvature && job.planner.start_heading.is_none();
    if good
        || !free_start
        || none_at_f
        || safety.start_headings.is_empty()
        || is_good(&first.track.summary, bound)
    {
        return Ok(kept(job, first, notes));
    }
    // Then other start headings, turned from that of the first round's curve, at their
    // own turning radius: kept only where their best full track ranks above the
    // radii's.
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
        return Ok(kept(job, first, notes));
    }
    let second = pick(job, hooks, more, bound)?;
    let n = first.rounds + second.rounds;
    let tracked = first.tracked + second.tracked;
    let better = by_rank(
        rank(&second.track.summary, bound),
        rank(&first.track.summary, bound),
    ) == std::cmp::Ordering::Less;
    let p = if better {
        Picked {
            chosen: first.rounds + second.chosen,
            ..second
        }
    } else {
        first
    };
    Ok(kept(
        job,
        Picked {
            rounds: n,
            tracked,
            ..p
        },
        notes,
    ))
}

/// Whether a track is safe with its path error within `bound_pct`.
fn is_good(s: &TrackSummary, bound_pct: f64) -> bool {
    s.safe && s.max_e_path_pct <= bound_pct
}

/// What runs the ramped rounds of several jobs (turning radii, start headings) for
/// [`ramped_on`]: the safety parameters, the caller's hooks, the initial field, and
/// how many threads besides the caller's take jobs.
struct Radii<'r, 'h> {
    safety: &'r SafetyParams,
    hooks: &'r RoundHooks<'h>,
    initial: &'r ClearanceField,
    helpers: usize,
    /// The planning maps of the fields every job starts from, grown once.
    shared: SharedGrown,
}

/// What one job's [`ramped_at`] gave: whether a round is good, its rounds and its
/// notes.
type JobRun = (bool, Vec<Round>, Vec<String>);

/// Which jobs [`Radii::run`] has handed out and what they gave.
struct Taken {
    /// The next job to hand out.
    next: usize,
    /// The first job with a good round (the number of jobs while none).
    good: usize,
    /// Each job's result, once it ended.
    done: Vec<Option<Result<JobRun>>>,
    /// Whether the caller cancelled (through this thread's hooks).
    cancelled: bool,
}

impl Radii<'_, '_> {
    /// The ramped rounds of each of `jobs` (a job and its turning-radius factor),
    /// appended to `rounds` in order up to the first job with a good round; true when
    /// one is safe within the path-error bound. `first_is_first`: whether the first job
    /// is the first tried at all (it may halve the margin down to the bare radius).
    ///
    /// Two at a time: this thread (with the caller's hooks) and `helpers` others
    /// (quiet) each take the next job not yet started when their last one ends, while
    /// no earlier job has a good round; a job after one with a good round is cancelled
    /// (its flag in `stops`). Each job's rounds depend on nothing the others do, and
    /// they are appended in the order of `jobs`: the result is the sequential one,
    /// whatever the timing or the number of threads. Errors: the first in that order
    /// ([`CrrtError::Interrupted`] when the caller cancelled).
    fn run(
        &self,
        jobs: &[(Job<'_>, f64)],
        first_is_first: bool,
        rounds: &mut Vec<Round>,
        notes: &mut Vec<String>,
    ) -> Result<bool> {
        use std::sync::Mutex;
        let (safety, hooks, initial, shared) =
            (self.safety, self.hooks, self.initial, &self.shared);
        let n = jobs.len();
        let stops: Vec<AtomicBool> = (0..n).map(|_| AtomicBool::new(false)).collect();
        let taken = Mutex::new(Taken {
            next: 0,
            good: n,
            done: (0..n).map(|_| None).collect(),
            cancelled: false,
        });
        let lock = || taken.lock().unwrap_or_else(|e| e.into_inner());
        // Hands out the next job that may still be needed.
        let take = || {
            let mut t = lock();
            (t.next < t.good && !t.cancelled).then(|| {
                t.next += 1;
                t.next - 1
            })
        };
        // Records job `i`'s result; a good one cancels every later job.
        let put = |i: usize, res: Result<JobRun>| {
            let mut t = lock();
            if matches!(res, Ok((true, ..))) && i < t.good {
                t.good = i;
                for s in &stops[i + 1..] {
                    s.store(true, Ordering::Relaxed);
                }
            }
            t.done[i] = Some(res);
        };
        let run = |i: usize, hooks: &RoundHooks<'_>| {
            let at = Turning {
                job: &jobs[i].0,
                factor: jobs[i].1,
                first: first_is_first && i == 0,
            };
            let (mut rounds, mut notes) = (Vec::new(), Vec::new());
            ramped_at(&at, safety, hooks, initial, shared, &mut rounds, &mut notes)
                .map(|good| (good, rounds, notes))
        };
        std::thread::scope(|scope| {
            for _ in 0..self.helpers.min(n.saturating_sub(1)) {
                let (take, put, run, stops) = (&take, &put, &run, &stops);
                let room = hooks.room;
                scope.spawn(move || {
                    while let Some(i) = take() {
                        let stop = &stops[i];
                        let quiet = RoundHooks {
                            on_stage: &|_| {},
                            progress: &|_, _| !stop.load(Ordering::Relaxed),
                            cancel: &|| stop.load(Ordering::Relaxed),
                            room,
                        };
                        put(i, run(i, &quiet));
                    }
                });
            }
            while let Some(i) = take() {
                let stop = &stops[i];
                let mine = RoundHooks {
                    on_stage: hooks.on_stage,
                    progress: &|done, total| {
                        !stop.load(Ordering::Relaxed) && (hooks.progress)(done, total)
                    },
                    cancel: &|| stop.load(Ordering::Relaxed) || (hooks.cancel)(),
                    room: hooks.room,
                };
                let res = run(i, &mine);
                if matches!(res, Err(CrrtError::Interrupted)) && !stop.load(Ordering::Relaxed) {
                    // The caller cancelled: so is every job.
                    lock().cancelled = true;
                    for s in &stops {
                        s.store(true, Ordering::Relaxed);
                    }
                }
                put(i, res);
            }
        });
        let t = taken.into_inner().unwrap_or_else(|e| e.into_inner());
        if t.cancelled {
            return Err(CrrtError::Interrupted);
        }
        for res in t.done.into_iter().take(t.good.saturating_add(1).min(n)) {
            let (good, rounds_i, notes_i) = res.expect("every job up to the first good one ran")?;
            rounds.extend(rounds_i);
            notes.extend(notes_i);
            if good {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// One turning radius of [`ramped`]: the job planning and smoothing with it, its
/// factor, and whether it is the first tried.
struct Turning<'j, 'a> {
    job: &'j Job<'a>,
    factor: f64,
    first: bool,
}

/// The ramped rounds of `at.job` (one turning radius) from the field `initial`,
/// appended to `rounds`: true when one is safe within the path-error bound. Where no
/// path keeps the margin, the `first` radius halves it down to the bare radius (left
/// to the caller, with a note each time); a later one halves it once, then gives up.
fn ramped_at(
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
        let params = PlannerParams {
            seed: job.planner.seed.wrapping_add(k as u64),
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

/// Calls `visit(s_k, a, b)` for every checked body segment `a`–`b` of `done`'s touching
/// steps, `s_k` being the arc length of its end's target on the curve (segments on the
/// feeder line skipped unless the job checks the feeder).
fn touching_segments(
    job: &Job<'_>,
    done: &Round,
    mut visit: impl FnMut(f64, Vec2, Vec2),
) -> Result<()> {
    let robot = &done.track.robot;
    let layout = robot.body_layout()?;
    let length = robot.length();
    let start_s = done.traj.start() - 1e-9;
    for step in done.track.steps.iter().filter(|s| s.collision) {
        let base = Pose2 {
            x: step.base[0],
            y: step.base[1],
            heading: step.base[2],
        };
        let pts = layout.planar(base, &step.bend)?;
        for (k, w) in pts.windows(2).enumerate() {
            let s_k = step.s - length + layout.d()[k + 1];
            if !job.track.check_feeder && s_k < start_s {
                continue;
            }
            visit(s_k, w[0], w[1]);
        }
    }
    Ok(())
}

/// The deviations from the curve of the body points of `done`'s touching steps that
/// come within [`SAFETY_MM`] of their radius from obstacles (for [`widen_path_body`];
/// arc length from the curve's start).
fn deviations(job: &Job<'_>, done: &Round) -> Result<Vec<(f64, Vec2, f64)>> {
    let r = done.track.robot.body_radius;
    let start_s = done.traj.start();
    let mut points = Vec::new();
    touching_segments(job, done, |s_k, a, b| {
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
fn raise_at_contacts(field: &mut ClearanceField, job: &Job<'_>, done: &Round) -> Result<()> {
    let r = done.track.robot.body_radius;
    let mut raises = Vec::new();
    touching_segments(job, done, |s_k, a, b| {
        let pen = r - job.checker.segment_clearance(a, b, r);
        if pen > CONTACT_TOLERANCE_MM {
            let (q, _) = done.traj.eval(s_k);
            let dev = (b - q).norm();
            raises.push((q, done.extra + dev + pen + SAFETY_MM));
        }
    })?;
    // Largest first: a raise leaves the cells a larger one reached as they are (the
    // field is the same in any order), so later ones mostly skip.
    raises.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (q, extra) in raises {
        field.raise_near(job.map, q, r + extra + 20.0, extra);
    }
    Ok(())
}

#[cfg(test)]
mod tests;
