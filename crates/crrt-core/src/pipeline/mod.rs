//! The main job as one object: plan → smooth → track ([`Pipeline`], in the manner of
//! OMPL's `SimpleSetup`). `crrt run`, `crrt bench tracking` and Python's `crrt.run`
//! set it up from [`RunOptions`] and read its [`RunResult`]; the front ends only parse
//! arguments and write files.
//!
//! Policy beyond the paper, all in [`Pipeline::run`]:
//! - whole-body safety ([`crate::safety`]): the planner and the smoother keep the body
//!   radius plus [`RunOptions::margin`] (default [`DEFAULT_MARGIN`]) clear of obstacles
//!   where the map has room, ramped down to the bare radius near the start and the
//!   goal; where the tracked body touches, the required clearance is raised by the
//!   body's measured deviation and the job re-planned (bounded rounds, the best track
//!   kept); the margin is halved down to 0 (with a note) when no path keeps it;
//!   tracking checks the body with its radius;
//! - the smoother defaults to [`SmoothMethod::Auto`](crate::smooth::SmoothMethod::Auto);
//! - every stage's limits come from one [`Robot`].
//!
//! ```
//! use crrt_core::map::GridMap;
//! use crrt_core::pipeline::{Hooks, PlanOptions, Pipeline, RunOptions};
//! let map = GridMap::new(600, 300, 1.0, [0.0, 0.0], vec![false; 600 * 300]).unwrap();
//! let options = RunOptions {
//!     plan: PlanOptions { start: Some([40.0, 150.0]), goal: Some([560.0, 150.0]), ..Default::default() },
//!     ..Default::default()
//! };
//! let pipeline = Pipeline::new(&map, &options).unwrap();
//! let run = pipeline.run(&Hooks::default()).unwrap();
//! assert!(run.plan.success && run.failure.is_none());
//! let track = run.track.unwrap();
//! assert_eq!(track.summary.colliding_steps, 0);
//! ```

mod clearance;
mod options;

pub use clearance::PlanningClearance;
pub use options::{PlanOptions, PlanSetup, RobotOptions, SmoothOptions, TrackOptions, parse_point};

use std::borrow::Cow;

use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::kinematics::Robot;
use crate::map::GridMap;
use crate::planner::{PlanResult, PlannerParams};
use crate::safety::{Effort, Job, SafetyParams, is_good, plan_smooth_track};
use crate::smooth::{SmoothParams, SmoothResult};
use crate::track::{TrackParams, TrackResult};

/// Default clearance (mm) kept by the planner and the smoother beyond the body radius.
pub const DEFAULT_MARGIN: f64 = 10.0;

/// The tracking margin (mm) a run takes when none is given: [`DEFAULT_MARGIN`], or 0
/// with the paper preset (the paper keeps no margin).
pub fn default_margin(preset: Option<crate::preset::Preset>) -> f64 {
    match preset.unwrap_or_default() {
        crate::preset::Preset::Defaults => DEFAULT_MARGIN,
        crate::preset::Preset::Paper => 0.0,
    }
}

/// Everything a user may set for the main job.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Planner options (start, goal, body radius, …).
    pub plan: PlanOptions,
    /// Smoother options.
    pub smooth: SmoothOptions,
    /// The robot's dimensions.
    pub robot: RobotOptions,
    /// Tracking options (the swarm seed defaults to the planner's seed).
    pub track: TrackOptions,
    /// Clearance (mm) kept beyond the body radius by the planner and the smoother;
    /// default [`DEFAULT_MARGIN`] (0 with the paper preset, which has no margin); 0
    /// plans and smooths with the body radius.
    pub margin: Option<f64>,
    /// How far the safety policy goes where the first rounds leave the body touching
    /// (default [`Effort::Full`]).
    pub effort: Option<Effort>,
    /// Record the planner's tree (for pictures).
    pub record_tree: bool,
}

/// A stage of the pipeline (more may come: match with a wildcard arm).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// Planning.
    Plan,
    /// Smoothing.
    Smooth,
    /// Tracking.
    Track,
    /// Reshaping the kept curve with the tracker in the loop: the whole-body safety
    /// policy's last step, where every round leaves the body touching (a search of up
    /// to [`SHAPE_ITERATIONS`](crate::safety::SHAPE_ITERATIONS) swarm iterations, no
    /// tracking progress; its curve's full track follows as [`Stage::Track`]).
    Shape,
}

impl Stage {
    /// The stage's name: `"plan"`, `"smooth"`, `"track"` or `"shape"`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Plan => "plan",
            Stage::Smooth => "smooth",
            Stage::Track => "track",
            Stage::Shape => "shape",
        }
    }
}

/// Progress and cancellation hooks.
pub struct Hooks<'a> {
    /// Called when a stage starts.
    pub on_stage: &'a dyn Fn(Stage),
    /// Tracking progress `(steps done, steps)`; returning false cancels the run
    /// ([`CrrtError::Interrupted`]).
    pub track_progress: &'a dyn Fn(usize, usize) -> bool,
    /// Polled while planning; returning true cancels the run
    /// ([`CrrtError::Interrupted`]).
    pub cancel: &'a dyn Fn() -> bool,
}

impl Default for Hooks<'_> {
    fn default() -> Self {
        Hooks {
            on_stage: &|_| {},
            track_progress: &|_, _| true,
            cancel: &|| false,
        }
    }
}

/// The outcome of [`Pipeline::run`]: the three documents as far as the run got.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The plan (`plan.json`); `success = false` when no path was found.
    pub plan: PlanResult,
    /// The trajectory (`smooth.json`), when the plan succeeded and smoothing did too.
    pub smooth: Option<SmoothResult>,
    /// The track (`track.json`), when a trajectory was smoothed.
    pub track: Option<TrackResult>,
    /// What the run decided on the user's behalf (e.g. dropping the margin).
    pub notes: Vec<String>,
    /// Of `notes`, the one naming a tight endpoint or the feeder line as the cause of
    /// the deepest contact ([`crate::safety::endpoint_note`]), if any.
    pub endpoint_note: Option<String>,
    /// Largest distance (mm) the kept round pushed a path node into free space
    /// (`plan.path` is then the pushed path); 0 if none.
    pub pushed_mm: f64,
    /// Why the run stopped before tracking (no path, no clear curve); `None` when it
    /// tracked.
    pub failure: Option<String>,
}

/// plan → smooth → track on one map, with every option resolved and validated up
/// front (bad input fails before any work).
pub struct Pipeline<'m> {
    map: &'m GridMap,
    checker: Cow<'m, CollisionChecker>,
    setup: PlanSetup,
    smooth: SmoothOptions,
    robot: Robot,
    track: TrackParams,
    margin: f64,
    effort: Effort,
}

impl<'m> Pipeline<'m> {
    /// Resolves `options` on `map` (indexing the map for collision checks).
    pub fn new(map: &'m GridMap, options: &RunOptions) -> Result<Self> {
        Self::build(map, Cow::Owned(CollisionChecker::new(map)), options)
    }

    /// Like [`Pipeline::new`], reusing a checker built for `map`.
    pub fn with_checker(
        map: &'m GridMap,
        checker: &'m CollisionChecker,
        options: &RunOptions,
    ) -> Result<Self> {
        Self::build(map, Cow::Borrowed(checker), options)
    }

    fn build(
        map: &'m GridMap,
        checker: Cow<'m, CollisionChecker>,
        options: &RunOptions,
    ) -> Result<Self> {
        // `--preset` (the robot options' preset) for every stage that names none.
        let preset = options.robot.preset;
        let options = &RunOptions {
            plan: options.plan.clone().or_preset(preset),
            smooth: options.smooth.clone().or_preset(preset),
            track: options.track.clone().or_preset(preset),
            ..options.clone()
        };
        // The body radius: the planner's option, else the map's suggestion, else the
        // robot's default.
        let robot_default = options.robot.resolve(Robot::default().body_radius)?;
        let mut setup = options.plan.resolve(map, &robot_default)?;
        setup.params.record_tree = options.record_tree;
        let robot = options.robot.resolve(setup.params.radius)?;
        let margin = options.margin.unwrap_or(default_margin(preset));
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(CrrtError::param(
                "margin",
                format!("must be a finite number of mm, at least 0, got {margin}"),
            ));
        }
        // Validated now with the body radius, so that bad input fails before planning.
        options.smooth.resolve(&robot, Some(&setup.params), None)?;
        let mut track_options = options.track.clone();
        track_options.seed = track_options.seed.or(Some(setup.params.seed));
        let track = track_options.resolve()?;
        Ok(Pipeline {
            map,
            checker,
            setup,
            smooth: options.smooth.clone(),
            robot,
            track,
            margin,
            effort: options.effort.unwrap_or_default(),
        })
    }

    /// The planning problem (start, goal and parameters with the body radius).
    pub fn setup(&self) -> &PlanSetup {
        &self.setup
    }

    /// The robot tracked (with the body radius).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The tracking parameters.
    pub fn track_params(&self) -> &TrackParams {
        &self.track
    }

    /// The map's collision checker.
    pub fn checker(&self) -> &CollisionChecker {
        self.checker.as_ref()
    }

    /// The smoothing parameters for a path planned with `plan`.
    pub fn smooth_params(&self, plan: &PlannerParams) -> Result<SmoothParams> {
        self.smooth.resolve(&self.robot, Some(plan), None)
    }

    /// Runs the stages with the whole-body safety policy of [`crate::safety`]
    /// (planning and smoothing on obstacles grown by the margin, ramped from the
    /// endpoints; re-planning near contacts over bounded rounds). Errors only on
    /// interruption or on input found bad by a stage; a stage that finds no solution
    /// ends the run with [`RunResult::failure`] set. A track that is not safe is still
    /// returned: see [`TrackResult::safety_message`].
    pub fn run(&self, hooks: &Hooks) -> Result<RunResult> {
        let job = Job {
            map: self.map,
            checker: self.checker.as_ref(),
            start: self.setup.start,
            goal: self.setup.goal,
            planner: self.setup.params.clone(),
            smooth: self.smooth_params(&self.setup.params)?,
            robot: self.robot.clone(),
            track: self.track.clone(),
        };
        let full = SafetyParams {
            margin: self.margin,
            ..SafetyParams::default()
        };
        let safety = self.effort.apply(full.clone());
        let mut done = plan_smooth_track(
            &job,
            &safety,
            hooks.on_stage,
            hooks.track_progress,
            hooks.cancel,
        )?;
        if self.effort == Effort::Quick
            && let Some(t) = &done.track
            && !is_good(&t.summary, safety.max_e_path_pct)
        {
            done.notes.push(format!(
                "effort quick: no round at the turning radii kept the body clear within \
                 {} % path error, and the later passes ({}) were not tried; the full \
                 effort (the default) may find a safe track",
                safety.max_e_path_pct,
                full.later_passes_named()
            ));
        }
        // Every document records the user's map (the rounds plan on grown copies), and
        // the plan and the trajectory the clearance they were made with.
        let source = self.map.source.clone();
        let clearance = PlanningClearance {
            margin_mm: self.margin,
            max_extra_mm: done.extra_clearance_mm,
        };
        done.plan.map = source.clone();
        done.plan.planning_clearance = Some(clearance);
        if let Some(s) = &mut done.smooth {
            s.map = source.clone();
            s.planning_clearance = Some(clearance);
        }
        if let Some(t) = &mut done.track {
            t.map = source;
        }
        Ok(RunResult {
            plan: done.plan,
            smooth: done.smooth,
            track: done.track,
            notes: done.notes,
            endpoint_note: done.endpoint_note,
            pushed_mm: done.pushed_mm,
            failure: done.failure,
        })
    }
}
