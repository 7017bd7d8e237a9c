//! The main job as one object: plan → smooth → track ([`Pipeline`], in the manner of
//! OMPL's `SimpleSetup`). `crrt run`, `crrt bench tracking` and Python's `crrt.run`
//! set it up from [`RunOptions`] and read its [`RunResult`]; the front ends only parse
//! arguments and write files.
//!
//! Policy beyond the paper, all in [`Pipeline::run`]:
//! - the planner and the smoother keep the body radius plus [`RunOptions::margin`]
//!   (default [`DEFAULT_MARGIN`]) clear of obstacles, room for the tracking error, and
//!   fall back to the body radius alone (with a note) when no path keeps the margin;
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

mod options;

pub use options::{PlanOptions, PlanSetup, RobotOptions, SmoothOptions, TrackOptions, parse_point};

use std::borrow::Cow;

use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::kinematics::Robot;
use crate::map::GridMap;
use crate::planner::{PlanResult, PlannerParams, plan_with_checker};
use crate::smooth::{SmoothParams, SmoothResult, smooth_path};
use crate::track::{TrackParams, TrackResult, Trajectory, track};

/// Default clearance (mm) kept by the planner and the smoother beyond the body radius.
pub const DEFAULT_MARGIN: f64 = 10.0;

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
    /// Record the planner's tree (for pictures).
    pub record_tree: bool,
}

/// A stage of the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Planning.
    Plan,
    /// Smoothing.
    Smooth,
    /// Tracking.
    Track,
}

/// Progress and cancellation hooks.
pub struct Hooks<'a> {
    /// Called when a stage starts.
    pub on_stage: &'a dyn Fn(Stage),
    /// Tracking progress `(steps done, steps)`; returning false cancels the run
    /// ([`CrrtError::Interrupted`]).
    pub track_progress: &'a dyn Fn(usize, usize) -> bool,
}

impl Default for Hooks<'_> {
    fn default() -> Self {
        Hooks {
            on_stage: &|_| {},
            track_progress: &|_, _| true,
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
        let margin = options.margin.unwrap_or(match preset.unwrap_or_default() {
            crate::preset::Preset::Defaults => DEFAULT_MARGIN,
            crate::preset::Preset::Paper => 0.0,
        });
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

    /// Runs the stages. Errors only on interruption or on input found bad by a stage;
    /// a stage that finds no solution ends the run with [`RunResult::failure`] set.
    pub fn run(&self, hooks: &Hooks) -> Result<RunResult> {
        (hooks.on_stage)(Stage::Plan);
        let mut notes = Vec::new();
        let plan = self.plan_with_margin(&mut notes)?;
        let mut run = RunResult {
            plan,
            smooth: None,
            track: None,
            notes,
            failure: None,
        };
        if !run.plan.success {
            run.failure = Some(
                run.plan
                    .reason
                    .clone()
                    .unwrap_or_else(|| "no path found".into()),
            );
            return Ok(run);
        }
        (hooks.on_stage)(Stage::Smooth);
        let params = self.smooth_params(&run.plan.params)?;
        let smoothed = match smooth_path(&run.plan.path, self.checker.as_ref(), &params) {
            Ok((_, s)) => s,
            Err(e) if !e.is_input_error() && !matches!(e, CrrtError::Interrupted) => {
                run.failure = Some(e.to_string());
                return Ok(run);
            }
            Err(e) => return Err(e),
        };
        (hooks.on_stage)(Stage::Track);
        let traj = Trajectory::from_smooth_result(&smoothed)?;
        let tracked = track(
            &traj,
            self.checker.as_ref(),
            &self.robot,
            &self.track,
            hooks.track_progress,
        )?;
        run.smooth = Some(smoothed);
        run.track = Some(tracked);
        Ok(run)
    }

    /// Plans with the clearance `radius + margin`; if that finds no path (or the start
    /// or goal lacks the room), plans with the radius alone and notes it.
    fn plan_with_margin(&self, notes: &mut Vec<String>) -> Result<PlanResult> {
        let PlanSetup {
            start,
            goal,
            params,
        } = &self.setup;
        if self.margin > 0.0 {
            let wide = PlannerParams {
                radius: params.radius + self.margin,
                ..params.clone()
            };
            match plan_with_checker(self.map, self.checker.as_ref(), *start, *goal, &wide) {
                Ok(result) if result.success => return Ok(result),
                Err(CrrtError::Interrupted) => return Err(CrrtError::Interrupted),
                _ => notes.push(format!(
                    "no path keeps the {} mm tracking margin around the {} mm body; \
                     planning with the body radius alone (the body may touch obstacles)",
                    self.margin, params.radius
                )),
            }
        }
        plan_with_checker(self.map, self.checker.as_ref(), *start, *goal, params)
    }
}
