//! The three planners of SPEC §4: RRT and RRT* (baselines) and continuum-RRT*.
//!
//! ```
//! use crrt_core::map::GridMap;
//! use crrt_core::planner::{plan, PlannerParams};
//! use crrt_core::geom::v2;
//! let map = GridMap::new(200, 200, 1.0, [0.0, 0.0], vec![false; 200 * 200]).unwrap();
//! let res = plan(&map, v2(20.0, 20.0), v2(180.0, 180.0), &PlannerParams::default()).unwrap();
//! assert!(res.success);
//! // On a free map the optimised path is the straight segment.
//! assert_eq!(res.path.len(), 2);
//! ```

mod clearance;
mod document;
mod lattice;
mod open;
mod optimize;
mod reach;
mod search;
mod tree;
mod turn;

pub use clearance::{ClearanceField, Distances, RadiusReach};
pub use document::{PlanFile, check_path};
pub use lattice::{LATTICE_CELL, LATTICE_HEADINGS, Lattice, LatticeOutcome, MAX_BINS, Resolution};
pub use open::{MAX_OPEN_EXPANSIONS, OpenCosts, open_lattice, open_lattice_with};
pub use optimize::{NodeScan, optimize_path, optimize_path_with};
pub use reach::{QUICK_REACH_BUDGET, radius_connected, radius_connected_with};
pub use search::{
    CANCEL_POLL_ITERATIONS, STALL_PATIENCE, TURN_INFEASIBLE, plan, plan_with_checker,
    plan_with_distances, plan_with_hooks,
};
pub use tree::Tree;
pub use turn::{TurnConstraint, TurnTest};
// The fillet geometry lives in `geom::fillet` (below the planner and the smoother);
// re-exported here under its old paths.
pub use crate::geom::fillet::{DEFAULT_MAX_TURN, DEFAULT_MIN_TURN_RADIUS, fillet_tangent};

use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result, check_positive};
use crate::geom::Vec2;

/// Which planner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Plain RRT with goal bias.
    Rrt,
    /// RRT* (ChooseParent + rewire), stopping at the first solution unless refined.
    RrtStar,
    /// continuum-RRT*: Gaussian goal bias, turn-constrained parent choice and rewire,
    /// iterated node optimisation.
    #[default]
    ContinuumRrtStar,
}

impl Algorithm {
    /// All algorithms, baselines first.
    pub const ALL: [Algorithm; 3] = [
        Algorithm::Rrt,
        Algorithm::RrtStar,
        Algorithm::ContinuumRrtStar,
    ];

    /// The CLI/JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Rrt => "rrt",
            Algorithm::RrtStar => "rrt-star",
            Algorithm::ContinuumRrtStar => "continuum-rrt-star",
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = CrrtError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "rrt" => Ok(Algorithm::Rrt),
            "rrt-star" | "rrt*" => Ok(Algorithm::RrtStar),
            "continuum-rrt-star" | "continuum-rrt*" => Ok(Algorithm::ContinuumRrtStar),
            _ => Err(CrrtError::param(
                "algorithm",
                format!("unknown `{s}` (expected continuum-rrt-star, rrt-star or rrt)"),
            )),
        }
    }
}

/// Default [`PlannerParams::fallback_after`].
pub const DEFAULT_FALLBACK_AFTER: usize = 1_000;
/// Default [`PlannerParams::max_neighbours`].
pub const DEFAULT_MAX_NEIGHBOURS: usize = 64;

/// Planner parameters. Defaults follow SPEC §4:
///
/// ```
/// use crrt_core::planner::PlannerParams;
/// let p = PlannerParams::default();
/// assert_eq!((p.step, p.radius, p.max_iterations), (30.0, 15.0, 20_000));
/// assert_eq!((p.goal_bias, p.uniform_mix), (0.05, 0.1));
/// assert!((p.max_turn - 2.0 * std::f64::consts::PI / 3.0).abs() < 1e-15);
/// // The exact fillet test tracked best (BENCHMARKS.md), so it is the default.
/// assert_eq!(p.turn_constraint, crrt_core::planner::TurnConstraint::Curvature);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerParams {
    /// Which planner.
    pub algorithm: Algorithm,
    /// Seed of the random stream.
    pub seed: u64,
    /// Steering step (mm).
    pub step: f64,
    /// Body radius kept clear of obstacles (mm); 0 plans for a point.
    pub radius: f64,
    /// Samples drawn before giving up.
    pub max_iterations: usize,
    /// Distance from the goal at which a node may connect to it (mm; default = step).
    pub goal_tolerance: Option<f64>,
    /// Neighbour radius for ChooseParent and rewire (mm; default 3·step).
    pub rewire_radius: Option<f64>,
    /// If set, the neighbour radius follows the RRT* rule γ·(ln n / n)^½ (at least `step`,
    /// at most the fixed radius) instead of the fixed radius.
    pub rewire_gamma: Option<f64>,
    /// Probability of sampling the goal itself (all three planners; for continuum-RRT*
    /// this is beyond the paper, which relies on the Gaussian alone).
    pub goal_bias: f64,
    /// Bias coefficient ε (mm) of continuum-RRT*'s Gaussian; default a quarter of the start–goal
    /// distance.
    pub bias_sigma: Option<f64>,
    /// Share of uniform samples mixed into continuum-RRT*'s Gaussian sampling (the floor
    /// when `adaptive_mix` is on).
    pub uniform_mix: f64,
    /// Raise the uniform share (up to 0.9) while Gaussian samples stop growing the tree.
    pub adaptive_mix: bool,
    /// Largest turn at a node (rad), in (0, π].
    pub max_turn: f64,
    /// Which turn test continuum-RRT* applies.
    pub turn_constraint: TurnConstraint,
    /// Smallest fillet radius for the `curvature` test (mm), L/θmax.
    pub min_turn_radius: f64,
    /// Optional heading (rad, from +x, counter-clockwise) the first edge must respect.
    pub start_heading: Option<f64>,
    /// Run node optimisation (default: only for continuum-RRT*).
    pub optimize: Option<bool>,
    /// Which node a node-optimisation pass jumps to: the farthest valid one (default) or
    /// the paper's forward scan to the first blocked one ([`NodeScan`]). Written to JSON
    /// only when not the default.
    #[serde(skip_serializing_if = "NodeScan::is_farthest")]
    pub node_scan: NodeScan,
    /// Extra clearance (mm) that node-optimisation shortcuts keep beyond `radius`, so
    /// the smoother has room to round the corners they create (beyond the paper).
    pub optimize_margin: f64,
    /// RRT*/continuum-RRT*: extra iterations spent improving the first solution.
    pub refine_iterations: usize,
    /// RRT*/continuum-RRT*: a time budget (s) for improving the first solution (alone
    /// or together with `refine_iterations`, whichever ends first; alone it is not
    /// capped by an iteration count, and [`PlanStats::ended_by`] says which limit ended
    /// the run). Results then depend on the machine's speed, so runs are no longer
    /// reproducible.
    pub refine_time_s: Option<f64>,
    /// The planner's looks at the map (beyond the paper), on unless 0. Before any
    /// sampling, the body-radius check ([`radius_connected`], and only when that does
    /// not connect the full flood fill of [`ClearanceField::radius_reach`]) answers at
    /// once when no body of `radius` can reach the goal. For continuum-RRT* with the
    /// `curvature` test, a search with no solution after `fallback_after` iterations
    /// whose last [`STALL_PATIENCE`] iterations added no node in new ground (a
    /// step-sized cell it had not reached) has stalled: a heading lattice ([`Lattice`])
    /// then finds a curvature-bounded path, or shows that none exists at its
    /// resolution (grown from the start, and where the start's heading is free from
    /// the goal too); sampling resumes only if it is not conclusive.
    pub fallback_after: usize,
    /// Most neighbours ChooseParent and rewire consider (the nearest ones within the
    /// neighbour radius), so an iteration stays O(log n) however dense the tree grows;
    /// 0 = no cap.
    pub max_neighbours: usize,
    /// Record the tree's edges in the result (for pictures); not part of the JSON.
    #[serde(skip)]
    pub record_tree: bool,
    /// Where the heading lattice after a stall runs out of states grown from the start
    /// (the start's heading free), grow it from the goal too before saying that no path
    /// exists: a bin keeps the first state to reach it, so the two searches can
    /// disagree (on two of the 1360 maps of the 68 bench sets, 1717 and 4801, only the
    /// one from the goal finds a path with turns of R_min). On by default; the
    /// whole-body safety's ramped rounds turn it off (a plan there that finds no path
    /// only makes them try a lower margin; run there too, the second search left the
    /// safe maps of the 68 sets at 1298, one gained and one lost, for a second lattice
    /// search in every such plan). Not part of the JSON.
    #[serde(skip, default = "default_lattice_from_goal")]
    pub lattice_from_goal: bool,
    /// Run the checks that follow a stalled search (the flood fill where the radius is
    /// unproved, then the heading lattice) before the tree rather than after its stall:
    /// where they prove that no path exists, the plan fails without sampling; where
    /// the lattice finds a path, the tree still searches and that path is taken only if
    /// it stalls, as without this. So the result differs only where the lattice finds
    /// no path but the tree would have. Off by default; the whole-body safety's ramped
    /// rounds turn it on at turning radii above the job's R_min, where most plans that
    /// stall find no path. Needs `fallback_after > 0`. Not part of the JSON.
    #[serde(skip)]
    pub lattice_first: bool,
}

fn default_lattice_from_goal() -> bool {
    true
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            algorithm: Algorithm::ContinuumRrtStar,
            seed: 0,
            step: 30.0,
            radius: 15.0,
            max_iterations: 20_000,
            goal_tolerance: None,
            rewire_radius: None,
            rewire_gamma: None,
            goal_bias: 0.05,
            bias_sigma: None,
            uniform_mix: 0.1,
            adaptive_mix: true,
            max_turn: DEFAULT_MAX_TURN,
            turn_constraint: TurnConstraint::Curvature,
            min_turn_radius: DEFAULT_MIN_TURN_RADIUS,
            start_heading: None,
            optimize: None,
            node_scan: NodeScan::Farthest,
            optimize_margin: 2.0,
            refine_iterations: 0,
            refine_time_s: None,
            fallback_after: DEFAULT_FALLBACK_AFTER,
            max_neighbours: DEFAULT_MAX_NEIGHBOURS,
            record_tree: false,
            lattice_from_goal: true,
            lattice_first: false,
        }
    }
}

impl PlannerParams {
    /// Checks every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        check_positive("step", self.step)?;
        crate::error::check_non_negative("radius", self.radius)?;
        let max = crate::map::MAX_EXTENT_MM;
        crate::error::check_at_most("step", self.step, max)?;
        crate::error::check_at_most("radius", self.radius, max)?;
        if self.max_iterations == 0 || self.max_iterations > 100_000_000 {
            return Err(CrrtError::param(
                "max_iterations",
                "must be in 1..=100000000",
            ));
        }
        if let Some(t) = self.goal_tolerance {
            check_positive("goal_tolerance", t)?;
        }
        if let Some(r) = self.rewire_radius {
            check_positive("rewire_radius", r)?;
        }
        if let Some(g) = self.rewire_gamma {
            check_positive("rewire_gamma", g)?;
        }
        if let Some(s) = self.bias_sigma {
            check_positive("bias_sigma", s)?;
        }
        for (name, v) in [
            ("goal_bias", self.goal_bias),
            ("uniform_mix", self.uniform_mix),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(CrrtError::param(
                    name,
                    format!("must be in [0, 1], got {v}"),
                ));
            }
        }
        if !(self.max_turn > 0.0 && self.max_turn <= std::f64::consts::PI) {
            return Err(CrrtError::param(
                "max_turn",
                format!("must be in (0, π], got {}", self.max_turn),
            ));
        }
        check_positive("min_turn_radius", self.min_turn_radius)?;
        crate::error::check_non_negative("optimize_margin", self.optimize_margin)?;
        if self.refine_iterations > 100_000_000 {
            return Err(CrrtError::param(
                "refine_iterations",
                "must be at most 100000000",
            ));
        }
        if let Some(t) = self.refine_time_s {
            crate::error::check_non_negative("refine_time_s", t)?;
        }
        if let Some(h) = self.start_heading
            && !h.is_finite()
        {
            return Err(CrrtError::param("start_heading", "must be finite"));
        }
        Ok(())
    }

    /// Goal tolerance in effect.
    pub fn goal_tolerance(&self) -> f64 {
        self.goal_tolerance.unwrap_or(self.step)
    }

    /// Fixed neighbour radius in effect.
    pub fn rewire_radius(&self) -> f64 {
        self.rewire_radius.unwrap_or(3.0 * self.step)
    }

    /// Whether node optimisation runs.
    pub fn optimize(&self) -> bool {
        self.optimize
            .unwrap_or(self.algorithm == Algorithm::ContinuumRrtStar)
    }

    /// The turn test continuum-RRT* applies (`None` for the baselines).
    pub fn turn_test(&self) -> Option<TurnTest> {
        (self.algorithm == Algorithm::ContinuumRrtStar).then_some(TurnTest {
            kind: self.turn_constraint,
            max_turn: self.max_turn,
            min_radius: self.min_turn_radius,
        })
    }
}

/// Statistics of one planning run (SPEC §4).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanStats {
    /// Loop passes (samples drawn), whether or not a node was added; for
    /// [`open_lattice`], the states it expanded.
    pub iterations: usize,
    /// Nodes in the tree (including start and, on success, goal); 0 for
    /// [`open_lattice`].
    pub tree_nodes: usize,
    /// Length of the optimised path (mm).
    pub path_length_mm: f64,
    /// Length of the raw tree path (mm).
    pub raw_path_length_mm: f64,
    /// Nodes of the optimised path.
    pub path_nodes: usize,
    /// Largest turn of the optimised path (rad).
    pub max_turn_rad: f64,
    /// Total planning time (s), excluding map loading and indexing.
    pub time_s: f64,
    /// Time spent growing the tree (s).
    pub search_time_s: f64,
    /// Time spent in node optimisation (s).
    pub optimize_time_s: f64,
    /// What produced the path: `tree` (the sampling planner), `lattice` (the heading
    /// lattice after the tree stalled) or `open-lattice` ([`open_lattice`]); empty on
    /// failure.
    #[serde(default)]
    pub solver: String,
    /// Which limit ended the run: `first-solution`, `max-iterations`,
    /// `refine-iterations`, `refine-time`, `lattice` (a lattice path), `open-lattice`
    /// ([`open_lattice`], whether or not it found a path),
    /// `radius-unreachable` (proved up front) or `turn-infeasible` (proved by the
    /// lattice after a stall).
    #[serde(default)]
    pub ended_by: String,
}

/// The result of a planning run, with the start, goal and parameters it was planned
/// with: the `plan.json` document ([`PlanResult::to_json`], [`PlanResult::from_json`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// Whether a path was found.
    pub success: bool,
    /// Why not, on failure.
    pub reason: Option<String>,
    /// The (optimised) path from start to goal; empty on failure.
    pub path: Vec<Vec2>,
    /// The tree path before optimisation; empty on failure.
    pub raw_path: Vec<Vec2>,
    /// Run statistics.
    pub stats: PlanStats,
    /// Tree edges (parent, child) when `record_tree` was set.
    pub tree_edges: Vec<(Vec2, Vec2)>,
    /// The start planned from.
    pub start: Vec2,
    /// The goal planned to.
    pub goal: Vec2,
    /// Every planner parameter, as used.
    pub params: PlannerParams,
    /// Where the map came from (the map's [`MapSource`](crate::map::MapSource)), written
    /// as the document's first key `map` when known.
    pub map: Option<crate::map::MapSource>,
    /// The clearance beyond `params.radius` the path was planned with, when `crrt run`
    /// planned it (`planning_clearance` in `plan.json`); `None` from the planner itself.
    pub planning_clearance: Option<crate::pipeline::PlanningClearance>,
}
