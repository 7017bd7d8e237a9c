//! What a user may set for each stage: one options struct per stage, every field an
//! override (`None` or `false` keeps the default), filled alike by the CLI (clap, with
//! the `clap` feature) and by Python keywords, and resolved here, once, into the
//! stages' parameters. Limits that follow from the robot (the planner's largest turn
//! and fillet radius, the smoother's curvature limit and arc radius) are derived from
//! [`Robot`] unless overridden.

use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};
use crate::kinematics::Robot;
use crate::map::GridMap;
use crate::planner::{Algorithm, NodeScan, PlannerParams, TurnConstraint};
use crate::preset::Preset;
use crate::pso::PsoConfig;
use crate::smooth::{SmoothMethod, SmoothParams};
use crate::track::TrackParams;

/// Planner options (`crrt plan`, `crrt run`, `crrt.plan`, `crrt.run`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct PlanOptions {
    /// Start X,Y in mm (default: the map's sidecar start).
    #[cfg_attr(feature = "clap", arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true))]
    pub start: Option<[f64; 2]>,
    /// Goal X,Y in mm (default: the map's sidecar goal).
    #[cfg_attr(feature = "clap", arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true))]
    pub goal: Option<[f64; 2]>,
    /// Planner: continuum-rrt-star (default), rrt-star or rrt.
    #[cfg_attr(feature = "clap", arg(long, value_name = "NAME"))]
    pub algorithm: Option<Algorithm>,
    /// Random seed (default 0).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub seed: Option<u64>,
    /// Steering step in mm (default 30).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub step: Option<f64>,
    /// Body radius in mm kept clear of obstacles (default: the map's suggestion, else
    /// the robot's 15).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub radius: Option<f64>,
    /// Samples drawn before giving up (default 20000).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub max_iterations: Option<usize>,
    /// Distance from the goal at which a node may connect to it (mm; default = step).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub goal_tolerance: Option<f64>,
    /// Neighbour radius for parent choice and rewiring (mm; default 3 x step).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub rewire_radius: Option<f64>,
    /// Use the RRT* rule gamma*(ln n / n)^(1/2) for the neighbour radius.
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub rewire_gamma: Option<f64>,
    /// Probability of sampling the goal itself (all planners; default 0.05).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub goal_bias: Option<f64>,
    /// Bias coefficient epsilon of continuum-RRT*'s Gaussian (mm; default a quarter of
    /// the start-goal distance).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub bias_sigma: Option<f64>,
    /// Share of uniform samples mixed into continuum-RRT*'s sampling (default 0.1).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub uniform_mix: Option<f64>,
    /// Keep the uniform share fixed (by default it rises while the Gaussian stops
    /// growing the tree).
    #[cfg_attr(feature = "clap", arg(long))]
    pub fixed_mix: bool,
    /// Largest turn at a node in rad, in (0, pi] (default: the robot's max bend, 2*pi/3).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "RAD", allow_hyphen_values = true)
    )]
    pub max_turn: Option<f64>,
    /// Turn test of continuum-RRT*: curvature (exact fillet test, the default: it tracks
    /// best) or angle (the paper's).
    #[cfg_attr(feature = "clap", arg(long, value_name = "TEST"))]
    pub turn_constraint: Option<TurnConstraint>,
    /// Smallest fillet radius in mm, of the curvature test and of the fillet smoother
    /// (default: the robot's L/thetamax = 143.2).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub min_turn_radius: Option<f64>,
    /// Heading at the start in rad (counter-clockwise from +x) that the first edge must
    /// respect: the turn from it to the first edge passes the turn test (for
    /// `curvature`, a fillet of R_min between them fits on the first edge). The curve,
    /// and with it the tracked robot's feeder line, starts along the first edge, not
    /// along this heading.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "RAD", allow_hyphen_values = true)
    )]
    pub start_heading: Option<f64>,
    /// Node optimisation: on or off (default: on for continuum-rrt-star only).
    #[cfg_attr(feature = "clap", arg(long))]
    pub optimize: Option<bool>,
    /// Node optimisation's jump: farthest (default: the farthest valid later node) or
    /// forward (the paper's scan to the first blocked node).
    #[cfg_attr(feature = "clap", arg(long, value_name = "SCAN"))]
    pub node_scan: Option<NodeScan>,
    /// Iterations without a solution after which a stalled tree hands over to the
    /// heading lattice (curvature test); nonzero also checks the body radius before
    /// sampling [default: 1000; 0 turns both off].
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub fallback_after: Option<usize>,
    /// Most neighbours parent choice and rewiring consider [default: 64; 0 = no cap].
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub max_neighbours: Option<usize>,
    /// Extra clearance in mm that node-optimisation shortcuts keep beyond the body
    /// radius (room for the smoother to round corners; default 2).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub optimize_margin: Option<f64>,
    /// Extra iterations spent improving the first solution (rrt-star,
    /// continuum-rrt-star; default 0).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub refine_iterations: Option<usize>,
    /// Time budget in seconds for improving the first solution (not reproducible).
    #[cfg_attr(
        feature = "clap",
        arg(long = "refine-seconds", value_name = "S", allow_hyphen_values = true)
    )]
    pub refine_time_s: Option<f64>,
    /// The preset the unset options come from (default [`Preset::Defaults`]). On the
    /// CLI it is `--preset` (of [`RobotOptions`], shared by every command).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub preset: Option<Preset>,
}

/// A planning problem resolved from [`PlanOptions`]: where from, where to, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSetup {
    /// Start (mm).
    pub start: Vec2,
    /// Goal (mm).
    pub goal: Vec2,
    /// Validated planner parameters.
    pub params: PlannerParams,
}

impl PlanOptions {
    /// These options with `preset` filled in unless they name their own.
    pub fn or_preset(mut self, preset: Option<Preset>) -> Self {
        self.preset = self.preset.or(preset);
        self
    }

    /// The planning problem on `map` for `robot`: start and goal from the options or
    /// the map's defaults; the body radius from the options, the map's suggestion or
    /// the robot; the largest turn and the fillet radius from the robot unless set.
    ///
    /// ```
    /// use crrt_core::kinematics::Robot;
    /// use crrt_core::map::GridMap;
    /// use crrt_core::pipeline::PlanOptions;
    /// let map = GridMap::new(100, 100, 1.0, [0.0, 0.0], vec![false; 100 * 100]).unwrap();
    /// let o = PlanOptions { start: Some([10.0, 10.0]), goal: Some([90.0, 90.0]), ..Default::default() };
    /// let short = Robot { arc_length: 250.0, ..Robot::default() };
    /// let setup = o.resolve(&map, &short).unwrap();
    /// assert_eq!(setup.params.min_turn_radius, short.min_turn_radius());
    /// ```
    pub fn resolve(&self, map: &GridMap, robot: &Robot) -> Result<PlanSetup> {
        let start = point(self.start, map.start, "start")?;
        let goal = point(self.goal, map.goal, "goal")?;
        let params = self.params(robot, map.radius)?;
        Ok(PlanSetup {
            start,
            goal,
            params,
        })
    }

    /// The validated planner parameters of [`PlanOptions::resolve`] alone, with
    /// `map_radius` the map's suggested body radius (if any): what needs no start or
    /// goal (a benchmark drawing its own maps).
    pub fn params(&self, robot: &Robot, map_radius: Option<f64>) -> Result<PlannerParams> {
        let d = self.preset.unwrap_or_default().planner();
        let params = PlannerParams {
            algorithm: self.algorithm.unwrap_or(d.algorithm),
            seed: self.seed.unwrap_or(d.seed),
            step: self.step.unwrap_or(d.step),
            radius: self.radius.or(map_radius).unwrap_or(robot.body_radius),
            max_iterations: self.max_iterations.unwrap_or(d.max_iterations),
            goal_tolerance: self.goal_tolerance,
            rewire_radius: self.rewire_radius,
            rewire_gamma: self.rewire_gamma,
            goal_bias: self.goal_bias.unwrap_or(d.goal_bias),
            bias_sigma: self.bias_sigma,
            uniform_mix: self.uniform_mix.unwrap_or(d.uniform_mix),
            adaptive_mix: d.adaptive_mix && !self.fixed_mix,
            max_turn: self.max_turn.unwrap_or(robot.max_bend),
            turn_constraint: self.turn_constraint.unwrap_or(d.turn_constraint),
            min_turn_radius: self.min_turn_radius.unwrap_or(robot.min_turn_radius()),
            start_heading: self.start_heading,
            optimize: self.optimize,
            node_scan: self.node_scan.unwrap_or(d.node_scan),
            fallback_after: self.fallback_after.unwrap_or(d.fallback_after),
            max_neighbours: self.max_neighbours.unwrap_or(d.max_neighbours),
            optimize_margin: self.optimize_margin.unwrap_or(d.optimize_margin),
            refine_iterations: self.refine_iterations.unwrap_or(d.refine_iterations),
            refine_time_s: self.refine_time_s,
            ..d
        };
        params.validate()?;
        Ok(params)
    }
}

fn point(given: Option<[f64; 2]>, default: Option<Vec2>, which: &str) -> Result<Vec2> {
    given.map(|p| v2(p[0], p[1])).or(default).ok_or_else(|| {
        CrrtError::param(
            which,
            format!(
                "no {which} given (pass --{which} X,Y or {which}=(x, y); the map has no \
                 default {which})"
            ),
        )
    })
}

/// Smoother options (`crrt smooth`, `crrt run`, `crrt.smooth`, `crrt.run`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct SmoothOptions {
    /// Smoother: auto (default: the B-spline if it keeps within the curvature limit,
    /// else the fillet if that is collision-free), bspline (adaptive local nodes, the
    /// paper's) or fillet (lines + arcs of radius R_min; needs a path planned with
    /// --turn-constraint curvature).
    #[cfg_attr(feature = "clap", arg(long, value_name = "METHOD"))]
    pub method: Option<SmoothMethod>,
    /// A fixed m for every corner instead of the adaptive search (the paper used 17).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub m: Option<f64>,
    /// Smallest adaptive m (default 2).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub m_min: Option<f64>,
    /// Largest adaptive m (default 64).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub m_max: Option<f64>,
    /// B-spline degree (default 3).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub degree: Option<usize>,
    /// Sample spacing by arc length in mm (default 5).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub ds: Option<f64>,
    /// Curvature limit in 1/mm reported against (default: 1 / the fillet radius, the
    /// robot's thetamax/L = 0.00698).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub curvature_limit: Option<f64>,
    /// Length in mm below which the collision check stops halving a curve piece
    /// (default 1).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub check_step: Option<f64>,
    /// Body radius kept clear (mm; default: the plan's, else the map's suggestion, else
    /// the robot's). The CLI's `--radius` of `crrt smooth`.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub radius: Option<f64>,
    /// Arc radius of the fillet (mm; default: the plan's `min_turn_radius`, else the
    /// robot's L/θmax). On the CLI it is the planner's `--min-turn-radius`.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub min_turn_radius: Option<f64>,
    /// Return a curve that is not proven clear (flagged) instead of failing.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub allow_unproven: bool,
    /// The preset the unset options come from (default [`Preset::Defaults`]; its
    /// smoother is `auto` here, the paper preset's the B-spline with m = 17).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub preset: Option<Preset>,
}

impl SmoothOptions {
    /// These options with `preset` filled in unless they name their own.
    pub fn or_preset(mut self, preset: Option<Preset>) -> Self {
        self.preset = self.preset.or(preset);
        self
    }

    /// The smoothing parameters for a path planned with `plan` (its radius and fillet
    /// radius are the defaults) on `map` for `robot`.
    ///
    /// ```
    /// use crrt_core::kinematics::Robot;
    /// use crrt_core::pipeline::SmoothOptions;
    /// use crrt_core::smooth::SmoothMethod;
    /// let short = Robot { arc_length: 250.0, ..Robot::default() };
    /// let p = SmoothOptions::default().resolve(&short, None, None).unwrap();
    /// assert_eq!(p.method, SmoothMethod::Auto);
    /// assert_eq!(p.curvature_limit, short.curvature_limit());
    /// ```
    pub fn resolve(
        &self,
        robot: &Robot,
        plan: Option<&PlannerParams>,
        map_radius: Option<f64>,
    ) -> Result<SmoothParams> {
        let preset = self.preset.unwrap_or_default();
        let d = preset.smooth();
        let min_turn_radius = self
            .min_turn_radius
            .or(plan.map(|p| p.min_turn_radius))
            .unwrap_or(robot.min_turn_radius());
        // κmax = θmax / L = 1 / R_min; computed from the robot when R_min is the robot's,
        // so the default limit is exactly `Robot::curvature_limit`.
        let derived_limit = if min_turn_radius == robot.min_turn_radius() {
            robot.curvature_limit()
        } else {
            1.0 / min_turn_radius
        };
        let p = SmoothParams {
            method: self.method.unwrap_or(match preset {
                Preset::Defaults => SmoothMethod::Auto,
                Preset::Paper => d.method,
            }),
            degree: self.degree.unwrap_or(d.degree),
            ds: self.ds.unwrap_or(d.ds),
            m_min: self.m_min.unwrap_or(d.m_min),
            m_max: self.m_max.unwrap_or(d.m_max),
            m: self.m.or(d.m),
            radius: self
                .radius
                .or(plan.map(|p| p.radius))
                .or(map_radius)
                .unwrap_or(robot.body_radius),
            curvature_limit: self.curvature_limit.unwrap_or(derived_limit),
            min_turn_radius,
            check_step: self.check_step.unwrap_or(d.check_step),
            require_collision_free: !self.allow_unproven,
        };
        p.validate()?;
        Ok(p)
    }
}

/// Robot options (`crrt plan|smooth|track|run`, `crrt.Robot`): the robot's dimensions.
/// The body radius is each stage's `radius`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct RobotOptions {
    /// Number of sections (default 4).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub sections: Option<usize>,
    /// Arc length L of one section in mm (default 300).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub arc_length: Option<f64>,
    /// Length of the rigid connector before each section in mm (default 15).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub connector_length: Option<f64>,
    /// Largest bend of one section in rad, in (0, pi] (default 2*pi/3).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "RAD", allow_hyphen_values = true)
    )]
    pub max_bend: Option<f64>,
    /// Distance of the tendons from the backbone in mm (default 8).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub tendon_radius: Option<f64>,
    /// Spacing of the discretised body points in mm (default 5).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub spacing: Option<f64>,
    /// Parameter preset of every stage: defaults (crrt's) or paper (the paper's
    /// pipeline as it describes it: angle test, pure Gaussian, forward-scan node
    /// optimisation without margin, m = 17 B-spline, plain swarm, 1333 mm robot; see
    /// crrt_core::preset). Options given explicitly override it.
    #[cfg_attr(feature = "clap", arg(long, value_name = "NAME"))]
    pub preset: Option<Preset>,
}

impl RobotOptions {
    /// The robot with body radius `body_radius`, validated.
    pub fn resolve(&self, body_radius: f64) -> Result<Robot> {
        let d = self.preset.unwrap_or_default().robot();
        let r = Robot {
            sections: self.sections.unwrap_or(d.sections),
            arc_length: self.arc_length.unwrap_or(d.arc_length),
            connector_length: self.connector_length.unwrap_or(d.connector_length),
            max_bend: self.max_bend.unwrap_or(d.max_bend),
            tendon_radius: self.tendon_radius.unwrap_or(d.tendon_radius),
            body_radius,
            spacing: self.spacing.unwrap_or(d.spacing),
        };
        r.validate()?;
        Ok(r)
    }
}

/// Tracking options (`crrt track`, `crrt run`, `crrt.track`, `crrt.run`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct TrackOptions {
    /// Tip advance per step in mm (default 10).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "MM", allow_hyphen_values = true)
    )]
    pub feed_step: Option<f64>,
    /// Weight of the tip error in the cost F = E_path + lambda * E_tip (default 1).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub lambda: Option<f64>,
    /// Particles of the swarm (default 40).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub particles: Option<usize>,
    /// Iterations of the swarm per step (at most; default 100; see --patience).
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub pso_iterations: Option<usize>,
    /// Stop a step's swarm after this many iterations without improvement [default: 20;
    /// 0 runs every iteration].
    #[cfg_attr(feature = "clap", arg(long, allow_hyphen_values = true))]
    pub patience: Option<usize>,
    /// Include every step's body points in track.json (left out by default: they are
    /// ~95 % of the file and follow from `base` and `bend`).
    ///
    /// The one default of the CLI (`--body`), `crrt run`, Python's `crrt.track` and
    /// `crrt.run` (`include_body=True`): off, since the bodies are 56 MB of a 60 MB
    /// track.json on the 28 m nav2 depot map. Every body can be recomputed from its
    /// step's `base` and `bend` with the recorded robot. (`TrackParams::default()`, for
    /// Rust callers of `track` itself, keeps `include_body` on.)
    #[cfg_attr(feature = "clap", arg(long))]
    pub body: bool,
    /// Report the best-fit posture of every step even where it touches an obstacle
    /// (by default such a step is re-solved with a penalty on the body's penetration and
    /// replaced when that is collision-free).
    #[cfg_attr(feature = "clap", arg(long))]
    pub no_repair: bool,
    /// Random seed of the swarm (default 0; `crrt run` uses its `--seed`).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub seed: Option<u64>,
    /// Swarm inertia weight.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub inertia: Option<f64>,
    /// Swarm cognitive weight.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub cognitive: Option<f64>,
    /// Swarm social weight.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub social: Option<f64>,
    /// Swarm velocity clamp, as a fraction of the search range.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub max_velocity: Option<f64>,
    /// Warm start (default on).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub warm_start: Option<bool>,
    /// Solve steps concurrently (default on; results do not depend on it).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub parallel: Option<bool>,
    /// Local descent of starts and swarm bests (default on).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub refine: Option<bool>,
    /// Also check the body on the feeder line, the straight run behind the trajectory's
    /// start where the robot is fed in, against walls that reach the map's border and
    /// the border itself (default off: it is checked against islands only, obstacles
    /// that do not reach the border; the walls are the port it comes in through).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "BOOL",
            num_args = 0..=1,
            default_missing_value = "true",
            action = clap::ArgAction::Set
        )
    )]
    pub check_feeder: Option<bool>,
    /// Write 0 for the time fields (the CLI's `--no-timings`).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub no_timings: bool,
    /// The preset the unset options come from (default [`Preset::Defaults`]).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub preset: Option<Preset>,
}

impl TrackOptions {
    /// These options with `preset` filled in unless they name their own.
    pub fn or_preset(mut self, preset: Option<Preset>) -> Self {
        self.preset = self.preset.or(preset);
        self
    }

    /// The tracking parameters, validated.
    pub fn resolve(&self) -> Result<TrackParams> {
        let d = self.preset.unwrap_or_default().track();
        let p = TrackParams {
            feed_step: self.feed_step.unwrap_or(d.feed_step),
            lambda: self.lambda.unwrap_or(d.lambda),
            pso: PsoConfig {
                particles: self.particles.unwrap_or(d.pso.particles),
                iterations: self.pso_iterations.unwrap_or(d.pso.iterations),
                inertia: self.inertia.unwrap_or(d.pso.inertia),
                cognitive: self.cognitive.unwrap_or(d.pso.cognitive),
                social: self.social.unwrap_or(d.pso.social),
                max_velocity: self.max_velocity.unwrap_or(d.pso.max_velocity),
                patience: self
                    .patience
                    .map_or(d.pso.patience, |n| (n > 0).then_some(n)),
                ..d.pso.clone()
            },
            seed: self.seed.unwrap_or(d.seed),
            include_body: self.body,
            warm_start: self.warm_start.unwrap_or(d.warm_start),
            parallel: self.parallel.unwrap_or(d.parallel),
            refine: self.refine.unwrap_or(d.refine),
            repair: d.repair && !self.no_repair,
            repair_bound_pct: d.repair_bound_pct,
            check_feeder: self.check_feeder.unwrap_or(d.check_feeder),
            timings: !self.no_timings,
        };
        p.validate()?;
        Ok(p)
    }
}

/// Parses `X,Y` into two finite numbers (the CLI's points).
pub fn parse_point(s: &str) -> std::result::Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!("expected X,Y in mm, got `{s}`"));
    }
    let num = |t: &str| -> std::result::Result<f64, String> {
        let v: f64 = t
            .parse()
            .map_err(|_| format!("`{t}` is not a number (expected X,Y in mm)"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{t}` is not a finite number"))
        }
    };
    Ok([num(parts[0])?, num(parts[1])?])
}
