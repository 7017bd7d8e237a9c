//! The shared tree-growing loop behind RRT, RRT* and continuum-RRT*.

use std::time::Instant;

use super::clearance::{ClearanceField, Distances, RadiusReach};
use super::lattice::{Lattice, LatticeOutcome};
use super::reach::{QuickBlock, radius_blocked, radius_connected};
use super::tree::Tree;
use super::turn::{TurnConstraint, TurnTest};
use super::{Algorithm, PlanResult, PlanStats, PlannerParams, optimize_path_with};
use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, max_turn, polyline_length, v2};
use crate::map::GridMap;
use crate::nn::PointIndex;
use crate::rng::Rng64;
use crate::sampling::{BoundSampler, Sampler};

/// [`PlanStats::ended_by`] of a plan that failed because the heading lattice found no
/// path with turns of the curvature test's radius (the goal reachable for the body's
/// width only).
pub const TURN_INFEASIBLE: &str = "turn-infeasible";

/// Plans from `start` to `goal` on `map` (indexes the map first).
///
/// Errors on bad parameters or an unusable start/goal; an unreachable goal is not an
/// error but a result with `success = false` and a reason, after `max_iterations`.
pub fn plan(map: &GridMap, start: Vec2, goal: Vec2, params: &PlannerParams) -> Result<PlanResult> {
    params.validate()?;
    let checker = CollisionChecker::new(map);
    plan_with_checker(map, &checker, start, goal, params)
}

/// Like [`plan`], reusing a prebuilt [`CollisionChecker`] for `map`.
pub fn plan_with_checker(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
) -> Result<PlanResult> {
    plan_with_hooks(map, checker, start, goal, params, &never_cancel)
}

/// How many search iterations pass between two polls of the cancel hook of
/// [`plan_with_hooks`].
pub const CANCEL_POLL_ITERATIONS: usize = 256;

fn never_cancel() -> bool {
    false
}

/// Like [`plan_with_checker`], polling `cancel` every [`CANCEL_POLL_ITERATIONS`]
/// search iterations (and before and after the checks that follow a stalled search, or
/// precede the search with [`PlannerParams::lattice_first`]):
/// when it returns true the planner stops and returns [`CrrtError::Interrupted`].
/// A hook that never returns true gives exactly [`plan_with_checker`]'s result.
pub fn plan_with_hooks(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    cancel: &dyn Fn() -> bool,
) -> Result<PlanResult> {
    plan_with_distances(map, checker, start, goal, params, cancel, &Distances::new())
}

/// Like [`plan_with_hooks`], taking the map's distance transform (for the full flood
/// fill and the lattice, where they run) from `distances`, which must belong to `map`:
/// the same result, without computing it again for another plan on the same map.
pub fn plan_with_distances(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    cancel: &dyn Fn() -> bool,
    distances: &Distances,
) -> Result<PlanResult> {
    params.validate()?;
    check_endpoints(map, checker, start, goal, params.radius)?;
    let t0 = Instant::now();
    // Radius feasibility up front: the cheap sufficient check; only when it does not
    // connect, the cheap necessary one; only when that gives up, the full flood fill
    // (whose distance transform the lattice reuses).
    let mut field = None;
    // Whether the body radius is proved to connect start and goal.
    let mut radius_proved = params.fallback_after == 0;
    if params.fallback_after > 0 && radius_connected(map, checker, start, goal, params.radius) {
        radius_proved = true;
    } else if params.fallback_after > 0 {
        let blocked = match radius_blocked(map, checker, start, goal, params.radius) {
            // Not proved either way: the full flood fill runs if the tree stalls.
            QuickBlock::Open => None,
            QuickBlock::Blocked { nearest, distance } => Some((nearest, distance)),
            QuickBlock::Unknown => {
                let f = distances.field(map);
                let reach = f.radius_reach(start, goal, params.radius);
                field = Some(f);
                radius_proved = true;
                match reach {
                    RadiusReach::Unreachable { nearest, distance } => Some((nearest, distance)),
                    RadiusReach::Reachable => None,
                }
            }
        };
        if let Some((nearest, distance)) = blocked {
            let stats = PlanStats {
                tree_nodes: 1,
                time_s: t0.elapsed().as_secs_f64(),
                search_time_s: t0.elapsed().as_secs_f64(),
                ended_by: "radius-unreachable".into(),
                ..Default::default()
            };
            let reason = radius_reason(params.radius, nearest, distance);
            return Ok(failed(map, start, goal, params, reason, stats, Vec::new()));
        }
    }
    let mut search = Search::new(map, checker, start, goal, params);
    search.cancel = cancel;
    // A stall matters to the lattice, and to the full flood fill if the radius is
    // still unproved.
    let lattice_fallback = params
        .turn_test()
        .is_some_and(|t| t.kind == TurnConstraint::Curvature);
    if params.fallback_after > 0 && (lattice_fallback || !radius_proved) {
        search.stall_at = params.fallback_after;
    }
    let checks = Checks {
        field,
        radius_proved,
        distances,
    };
    let start_dir = search.start_dir;
    let mut decide = Some(move || fallback(map, checker, checks, start, goal, params, start_dir));
    // The checks after a stall, made before the search (`PlannerParams::lattice_first`).
    let early = if params.lattice_first && search.stall_at != usize::MAX {
        if cancel() {
            return Err(CrrtError::Interrupted);
        }
        decide.take().map(|f| f())
    } else {
        None
    };
    let proved_early = matches!(early, Some(Fallback::Fail(..)));
    let mut goal_node = if proved_early { None } else { search.run() };
    let mut lattice_path = None;
    let mut failure = None;
    if goal_node.is_none() && (search.stalled || proved_early) {
        if cancel() {
            return Err(CrrtError::Interrupted);
        }
        let decided = early.or_else(|| decide.take().map(|f| f()));
        match decided {
            Some(Fallback::Fail(reason, ended_by)) => {
                search.ended_by = ended_by;
                failure = Some(reason);
            }
            Some(Fallback::Path(p)) => {
                search.ended_by = "lattice";
                lattice_path = Some(p);
            }
            Some(Fallback::Resume) | None => {
                search.stall_at = usize::MAX;
                search.stalled = false;
                goal_node = search.run();
            }
        }
    }
    if search.cancelled || cancel() {
        return Err(CrrtError::Interrupted);
    }
    let search_time = t0.elapsed().as_secs_f64();
    let tree_nodes = search.tree.len();
    let tree_edges = if params.record_tree {
        search.tree.edges()
    } else {
        Vec::new()
    };
    let mut stats = PlanStats {
        iterations: search.iterations,
        tree_nodes,
        search_time_s: search_time,
        ended_by: search.ended_by.to_string(),
        ..Default::default()
    };
    let (raw_path, solver) = match (goal_node, lattice_path) {
        (Some(g), _) => (search.tree.path_to(g), "tree"),
        (None, Some(p)) => (p, "lattice"),
        (None, None) => {
            stats.time_s = t0.elapsed().as_secs_f64();
            let reason = failure.unwrap_or_else(|| {
                format!(
                    "no path found within {} iterations ({} tree nodes); the goal may be unreachable for body radius {} mm",
                    params.max_iterations, tree_nodes, params.radius
                )
            });
            return Ok(failed(map, start, goal, params, reason, stats, tree_edges));
        }
    };
    stats.solver = solver.to_string();
    let t1 = Instant::now();
    let path = if params.optimize() {
        optimize_path_with(
            &raw_path,
            checker,
            params.radius + params.optimize_margin,
            params.turn_test().as_ref(),
            search.start_dir,
            params.node_scan,
        )
    } else {
        raw_path.clone()
    };
    stats.optimize_time_s = t1.elapsed().as_secs_f64();
    stats.time_s = t0.elapsed().as_secs_f64();
    stats.path_length_mm = polyline_length(&path);
    stats.raw_path_length_mm = polyline_length(&raw_path);
    stats.path_nodes = path.len();
    stats.max_turn_rad = max_turn(&path);
    Ok(PlanResult {
        success: true,
        path,
        raw_path,
        ..pathless(map, start, goal, params, stats, tree_edges)
    })
}

/// The result of a run that found no path, for `reason`.
pub(crate) fn failed(
    map: &GridMap,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    reason: String,
    stats: PlanStats,
    tree_edges: Vec<(Vec2, Vec2)>,
) -> PlanResult {
    PlanResult {
        reason: Some(reason),
        ..pathless(map, start, goal, params, stats, tree_edges)
    }
}

/// Every planner's result on `map` from `start` to `goal` before its outcome: no
/// success, no reason, no paths (a successful run sets `success` and its paths over it,
/// [`failed`] its reason).
pub(crate) fn pathless(
    map: &GridMap,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    stats: PlanStats,
    tree_edges: Vec<(Vec2, Vec2)>,
) -> PlanResult {
    PlanResult {
        success: false,
        reason: None,
        path: Vec::new(),
        raw_path: Vec::new(),
        stats,
        tree_edges,
        start,
        goal,
        params: params.clone(),
        map: map.source.clone(),
        planning_clearance: None,
    }
}

/// The reason given when the flood fill proves the goal unreachable for body radius `r`.
fn radius_reason(r: f64, nearest: Vec2, distance: f64) -> String {
    format!(
        "the goal is unreachable for body radius {r} mm: no passage at least {} mm wide \
         joins start and goal (flood fill over the map's distance transform); the free \
         space around the start comes closest to the goal at ({:.0}, {:.0}), {:.0} mm \
         from it",
        2.0 * r,
        nearest.x,
        nearest.y,
        distance
    )
}

/// What the checks after a stalled search decided.
enum Fallback {
    /// A proof that no path exists: the reason and [`PlanStats::ended_by`].
    Fail(String, &'static str),
    /// A lattice path (raw, before node optimisation).
    Path(Vec<Vec2>),
    /// Nothing conclusive: keep sampling.
    Resume,
}

/// What the up-front checks leave to the checks after a stall.
struct Checks<'a> {
    /// The distance transform, if the up-front checks built it.
    field: Option<ClearanceField<'a>>,
    /// Whether they proved the body radius connects start and goal.
    radius_proved: bool,
    /// The map's distance transform, for what still needs it.
    distances: &'a Distances,
}

/// The checks after a stall (see [`PlannerParams::fallback_after`]): the full
/// body-radius flood fill if the up-front checks left the radius unproved, then for
/// continuum-RRT* with the `curvature` test the heading lattice.
fn fallback(
    map: &GridMap,
    checker: &CollisionChecker,
    checks: Checks<'_>,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    start_dir: Option<Vec2>,
) -> Fallback {
    let r = params.radius;
    let distances = checks.distances;
    let mut field = checks.field;
    if !checks.radius_proved {
        let f = distances.field(map);
        if let RadiusReach::Unreachable { nearest, distance } = f.radius_reach(start, goal, r) {
            return Fallback::Fail(radius_reason(r, nearest, distance), "radius-unreachable");
        }
        field = Some(f);
    }
    let Some(turn) = params
        .turn_test()
        .filter(|t| t.kind == TurnConstraint::Curvature)
    else {
        return Fallback::Resume;
    };
    let field = field.unwrap_or_else(|| distances.field(map));
    let heading = params.start_heading.filter(|_| start_dir.is_some());
    let lattice = Lattice::new(map, &field, checker, turn, r, heading);
    match lattice.search(start, goal, heading.is_some()) {
        LatticeOutcome::Path(p) => Fallback::Path(p),
        LatticeOutcome::Refused => Fallback::Resume,
        LatticeOutcome::Exhausted { nearest, distance } => {
            // With the start's heading free, the search from the goal may still find one.
            let both = heading.is_none() && params.lattice_from_goal;
            if both && let Some(p) = from_goal(&lattice, start, goal) {
                return Fallback::Path(p);
            }
            let ends = if both {
                ", grown from the start and from the goal,"
            } else {
                ""
            };
            let res = lattice.resolution();
            Fallback::Fail(
                format!(
                    "the goal is reachable for body radius {r} mm, but no path with turns of \
                     radius >= {:.2} mm (R_min = L/θmax) was found: a heading lattice over {:.0} \
                     mm x {:.0}° bins (arcs of R_min){ends} finds none (a lattice can miss a path \
                     that runs between its bins; another --seed may find one); the closest they \
                     come to the goal is ({:.0}, {:.0}), {:.0} mm from it, so the passage or \
                     pocket there is likely too tight to turn in",
                    turn.min_radius, res.cell, res.heading_deg, nearest.x, nearest.y, distance
                ),
                TURN_INFEASIBLE,
            )
        }
    }
}

/// The lattice's path grown back from `goal` to `start` (the start's heading free),
/// reversed, if it finds one and it passes the exact tests. Where the search from the
/// start exhausts, the one from the goal may not: a bin keeps the first state to reach
/// it, so which states a search keeps depends on the end it grows from (in the plans
/// of the 79 bench maps whose runs halve the margin, the two searches disagreed in 93
/// of the 632 where both finished within 50,000 expansions, either way).
fn from_goal(lattice: &Lattice<'_>, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
    match lattice.search(goal, start, false) {
        LatticeOutcome::Path(mut p) => {
            p.reverse();
            lattice.valid(&p, None).then_some(p)
        }
        _ => None,
    }
}

/// Refuses a start or a goal [`check_endpoint`] refuses, and a goal on the start.
pub(crate) fn check_endpoints(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    r: f64,
) -> Result<()> {
    check_endpoint(map, checker, "start", start, r)?;
    check_endpoint(map, checker, "goal", goal, r)?;
    if (goal - start).norm() == 0.0 {
        return Err(CrrtError::InvalidPoint {
            which: "goal".into(),
            x: goal.x,
            y: goal.y,
            reason: "coincides with the start".into(),
        });
    }
    Ok(())
}

/// Refuses a start or goal that is not finite, outside the map, or within the body
/// radius of an obstacle.
pub(crate) fn check_endpoint(
    map: &GridMap,
    checker: &CollisionChecker,
    which: &str,
    p: Vec2,
    r: f64,
) -> Result<()> {
    let bad = |reason: String| CrrtError::InvalidPoint {
        which: which.into(),
        x: p.x,
        y: p.y,
        reason,
    };
    if !p.x.is_finite() || !p.y.is_finite() {
        return Err(bad("coordinates must be finite numbers".into()));
    }
    if !map.contains(p) {
        let (lo, hi) = map.bounds();
        return Err(bad(format!(
            "outside the map [{}, {}] x [{}, {}] mm",
            lo.x, hi.x, lo.y, hi.y
        )));
    }
    if map.cell_of(p).is_some_and(|(c, r)| map.is_occupied(c, r)) {
        return Err(bad("inside an obstacle".into()));
    }
    if !checker.point_free(p, r) {
        return Err(bad(format!(
            "within the body radius ({r} mm) of an obstacle or the map border"
        )));
    }
    Ok(())
}

/// Iterations without new ground (a node in a step-sized cell the tree had not
/// reached) that make a search past [`PlannerParams::fallback_after`] a stall.
pub const STALL_PATIENCE: usize = 300;

/// Most cells of [`Search`]'s ground grid (larger maps get larger cells).
const MAX_GROUND_CELLS: usize = 1 << 20;

struct Search<'a> {
    checker: &'a CollisionChecker,
    params: &'a PlannerParams,
    turn: Option<TurnTest>,
    start_dir: Option<Vec2>,
    sampler: Sampler,
    /// `sampler` bound to the map and goal.
    bound: BoundSampler,
    rng: Rng64,
    goal: Vec2,
    tree: Tree,
    index: PointIndex,
    iterations: usize,
    /// Running share of Gaussian samples that grew the tree.
    gauss_success: f64,
    /// Iterations without new ground after which a search without a solution stops
    /// (see [`PlannerParams::fallback_after`]).
    stall_at: usize,
    /// Which cells (of side `ground_cell`, `ground_nx` to a row) hold a tree node.
    ground: Vec<bool>,
    ground_cell: f64,
    ground_nx: usize,
    ground_lo: Vec2,
    /// The last iteration that added a node in a cell of `ground` without one.
    last_spread: usize,
    /// Whether the last [`Search::run`] stopped at `stall_at`.
    stalled: bool,
    /// Which limit ended the search ([`PlanStats::ended_by`]).
    ended_by: &'static str,
    /// The cancel hook of [`plan_with_hooks`], polled every [`CANCEL_POLL_ITERATIONS`].
    cancel: &'a dyn Fn() -> bool,
    /// Whether the last [`Search::run`] stopped because `cancel` returned true.
    cancelled: bool,
}

impl<'a> Search<'a> {
    fn new(
        map: &GridMap,
        checker: &'a CollisionChecker,
        start: Vec2,
        goal: Vec2,
        params: &'a PlannerParams,
    ) -> Self {
        let (lo, hi) = map.bounds();
        let sampler = match params.algorithm {
            Algorithm::ContinuumRrtStar => Sampler::GoalGaussian {
                sigma: params.bias_sigma.unwrap_or(0.25 * (goal - start).norm()),
                uniform_mix: params.uniform_mix,
                goal_bias: params.goal_bias,
            },
            _ => Sampler::Uniform {
                goal_bias: params.goal_bias,
            },
        };
        let turn = params.turn_test();
        let start_dir = params
            .start_heading
            .filter(|_| turn.is_some())
            .map(|h| v2(h.cos(), h.sin()));
        let mut index = PointIndex::new();
        index.insert(start, 0);
        let size = hi - lo;
        let ground_cell = params
            .step
            .max((size.x * size.y / MAX_GROUND_CELLS as f64).sqrt());
        let ground_nx = ((size.x / ground_cell).ceil() as usize).max(1);
        let ground_ny = ((size.y / ground_cell).ceil() as usize).max(1);
        let ground = vec![false; ground_nx * ground_ny];
        Search {
            checker,
            params,
            turn,
            start_dir,
            sampler,
            bound: BoundSampler::new(sampler, lo, hi, goal),
            rng: Rng64::new(params.seed),
            goal,
            tree: Tree::new(start),
            index,
            iterations: 0,
            gauss_success: 0.5,
            stall_at: usize::MAX,
            ground,
            ground_cell,
            ground_nx,
            ground_lo: lo,
            last_spread: 0,
            stalled: false,
            ended_by: "max-iterations",
            cancel: &never_cancel,
            cancelled: false,
        }
    }

    /// Records the newest node's cell in `ground`, noting the iteration if it is new.
    fn mark_ground(&mut self) {
        let p = self.tree.nodes[self.tree.len() - 1].p - self.ground_lo;
        let (ix, iy) = (
            (p.x / self.ground_cell) as usize,
            (p.y / self.ground_cell) as usize,
        );
        let ny = self.ground.len() / self.ground_nx;
        let i = iy.min(ny - 1) * self.ground_nx + ix.min(self.ground_nx - 1);
        if !self.ground[i] {
            self.ground[i] = true;
            self.last_spread = self.iterations;
        }
    }

    fn free(&self, a: Vec2, b: Vec2) -> bool {
        self.checker.segment_free(a, b, self.params.radius)
    }

    /// Whether the fillet at node `n` for an edge from `n` to `c` keeps the body radius
    /// clear (see [`TurnTest::fillet_free`]; true without a turn test). The start's
    /// corner under a start heading is not checked: its arc begins behind the start.
    /// Called after the cheaper tangent and segment tests.
    fn fillet_free(&self, n: usize, c: Vec2) -> bool {
        let node = &self.tree.nodes[n];
        match (self.turn, node.parent) {
            (Some(t), Some(par)) => t.fillet_free(
                self.checker,
                self.params.radius,
                node.p,
                node.p - self.tree.nodes[par].p,
                c - node.p,
            ),
            _ => true,
        }
    }

    /// [`Search::fillet_free`] for moving `j` under `new`: the fillet at `new`, and
    /// those at `j` towards each of its children.
    fn rewire_fillets_free(&self, new: usize, j: usize) -> bool {
        let Some(t) = self.turn else { return true };
        let (pnew, pj) = (self.tree.nodes[new].p, self.tree.nodes[j].p);
        self.fillet_free(new, pj)
            && self.tree.nodes[j].children.iter().all(|&g| {
                let pg = self.tree.nodes[g].p;
                t.fillet_free(self.checker, self.params.radius, pj, pj - pnew, pg - pj)
            })
    }

    fn incoming(&self, n: usize) -> Option<Vec2> {
        if n == 0 {
            self.start_dir
        } else {
            self.tree.incoming(n)
        }
    }

    /// Whether `c` may become a (leaf) child of `n` under the turn test; returns the
    /// tangent length the new edge takes at `n`.
    fn attach(&self, n: usize, c: Vec2) -> Option<f64> {
        let Some(t) = self.turn else { return Some(0.0) };
        let node = &self.tree.nodes[n];
        let out = c - node.p;
        let tan = t.corner(self.incoming(n), out)?;
        if t.kind == TurnConstraint::Curvature {
            if tan > out.norm() {
                return None;
            }
            if let Some(par) = node.parent
                && tan + node.tan_at_parent > (node.p - self.tree.nodes[par].p).norm()
            {
                return None;
            }
        }
        Some(tan)
    }

    /// Turn check for moving `j` (with its subtree) under `new`: the corner at `new`,
    /// and the corners at `j` towards each of its children. Returns the new tangents.
    fn rewire_turns(&self, new: usize, j: usize) -> Option<(f64, Vec<(usize, f64)>)> {
        let Some(t) = self.turn else {
            return Some((0.0, Vec::new()));
        };
        let pj = self.tree.nodes[j].p;
        let tan_new = self.attach(new, pj)?;
        let dir = pj - self.tree.nodes[new].p;
        let curvature = t.kind == TurnConstraint::Curvature;
        let mut tans = Vec::with_capacity(self.tree.nodes[j].children.len());
        let mut max_child = 0.0f64;
        for &g in &self.tree.nodes[j].children {
            let pg = self.tree.nodes[g].p;
            let tg = t.corner(Some(dir), pg - pj)?;
            if curvature {
                let beyond = self.tree.nodes[g]
                    .children
                    .iter()
                    .map(|&h| self.tree.nodes[h].tan_at_parent)
                    .fold(0.0, f64::max);
                if tg + beyond > (pg - pj).norm() {
                    return None;
                }
            }
            max_child = max_child.max(tg);
            tans.push((g, tg));
        }
        if curvature && tan_new + max_child > dir.norm() {
            return None;
        }
        Some((tan_new, tans))
    }

    fn neighbour_radius(&self) -> f64 {
        let fixed = self.params.rewire_radius();
        match self.params.rewire_gamma {
            Some(g) => {
                let n = self.tree.len() as f64 + 1.0;
                (g * (n.ln() / n).sqrt()).clamp(self.params.step.min(fixed), fixed)
            }
            None => fixed,
        }
    }

    /// Cheapest valid parent among `cands` for a leaf at `x` (sorted by cost, then id).
    fn choose_parent(&self, x: Vec2, cands: &[usize]) -> Option<(usize, f64)> {
        let mut scored: Vec<(f64, usize)> = cands
            .iter()
            .map(|&j| {
                (
                    self.tree.nodes[j].cost + (x - self.tree.nodes[j].p).norm(),
                    j,
                )
            })
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        scored.into_iter().find_map(|(_, j)| {
            let tan = self.attach(j, x)?;
            (self.free(self.tree.nodes[j].p, x) && self.fillet_free(j, x)).then_some((j, tan))
        })
    }

    /// Uniform share of the next sample: continuum-RRT*'s floor `uniform_mix`, raised
    /// while Gaussian samples stop growing the tree (walls between tree and goal), so
    /// mazes and bug traps stay solvable. Beyond the paper; deterministic.
    fn mix(&self) -> f64 {
        match self.sampler {
            Sampler::GoalGaussian { uniform_mix, .. } if self.params.adaptive_mix => {
                (1.0 - 2.0 * self.gauss_success).clamp(uniform_mix, uniform_mix.max(0.9))
            }
            Sampler::GoalGaussian { uniform_mix, .. } => uniform_mix,
            Sampler::Uniform { .. } => 0.0,
        }
    }

    fn run(&mut self) -> Option<usize> {
        let star = self.params.algorithm != Algorithm::Rrt;
        let mut goal_node: Option<usize> = None;
        // A start already within reach of the goal.
        if (self.goal - self.tree.nodes[0].p).norm() <= self.params.goal_tolerance()
            && self.free(self.tree.nodes[0].p, self.goal)
            && let Some(tan) = self.attach(0, self.goal)
        {
            goal_node = Some(self.tree.add(self.goal, 0, tan));
        }
        let refine =
            star && (self.params.refine_iterations > 0 || self.params.refine_time_s.is_some());
        // A time budget alone is not capped by an iteration count.
        let refine_budget =
            if self.params.refine_time_s.is_some() && self.params.refine_iterations == 0 {
                usize::MAX
            } else {
                self.params.refine_iterations
            };
        let mut budget = self.params.max_iterations;
        let mut refine_started: Option<Instant> = None;
        if goal_node.is_some() {
            if !refine {
                self.ended_by = "first-solution";
                return goal_node;
            }
            budget = refine_budget;
            refine_started = Some(Instant::now());
        }
        self.ended_by = if refine_started.is_some() {
            "refine-iterations"
        } else {
            "max-iterations"
        };
        while self.iterations < budget {
            if let (Some(t0), Some(limit)) = (refine_started, self.params.refine_time_s)
                && t0.elapsed().as_secs_f64() >= limit
            {
                self.ended_by = "refine-time";
                break;
            }
            if goal_node.is_none()
                && self.iterations >= self.stall_at
                && self.iterations - self.last_spread >= STALL_PATIENCE
            {
                self.stalled = true;
                break;
            }
            if self.iterations.is_multiple_of(CANCEL_POLL_ITERATIONS) && (self.cancel)() {
                self.cancelled = true;
                break;
            }
            self.iterations += 1;
            let mix = self.mix();
            let (sample, gaussian) = self.bound.sample_with_mix(&mut self.rng, mix);
            let before = self.tree.len();
            let had_goal = goal_node.is_some();
            self.extend(sample, star, &mut goal_node);
            if self.tree.len() > before {
                self.mark_ground();
            }
            if gaussian {
                let grew = (self.tree.len() > before) as u8 as f64;
                self.gauss_success += 0.02 * (grew - self.gauss_success);
            }
            if !had_goal && goal_node.is_some() {
                if !refine {
                    self.ended_by = "first-solution";
                    break;
                }
                self.ended_by = "refine-iterations";
                budget = self.iterations.saturating_add(refine_budget);
                refine_started = Some(Instant::now());
            }
        }
        goal_node
    }

    /// One RRT/RRT* extension towards `sample`, connecting (or improving) the goal.
    fn extend(&mut self, sample: Vec2, star: bool, goal_node: &mut Option<usize>) {
        let Some((near, _)) = self.index.nearest(sample) else {
            return;
        };
        let pn = self.tree.nodes[near].p;
        let d = (sample - pn).norm();
        if d == 0.0 {
            return;
        }
        let x_new = if d > self.params.step {
            pn + (sample - pn) * (self.params.step / d)
        } else {
            sample
        };
        let at_goal = (x_new - self.goal).norm() == 0.0;
        if !at_goal && self.index.nearest(x_new).is_some_and(|(_, d2)| d2 == 0.0) {
            return;
        }
        let neighbours = if star {
            let mut ids = self.index.within_nearest(
                x_new,
                self.neighbour_radius(),
                self.params.max_neighbours,
            );
            if !ids.contains(&near) {
                ids.push(near);
            }
            ids
        } else {
            vec![near]
        };
        let Some((parent, tan)) = self.choose_parent(x_new, &neighbours) else {
            return;
        };
        if at_goal {
            // The sample landed exactly on the goal: connect it there.
            self.connect_goal(parent, tan, goal_node);
            return;
        }
        let new = self.tree.add(x_new, parent, tan);
        self.index.insert(x_new, new);
        if star {
            self.rewire(new, &neighbours, parent);
        }
        if (x_new - self.goal).norm() <= self.params.goal_tolerance()
            && self.free(x_new, self.goal)
            && let Some(tan) = self.attach(new, self.goal)
            && self.fillet_free(new, self.goal)
        {
            self.connect_goal(new, tan, goal_node);
        }
    }

    /// Makes the goal a (leaf) child of `parent`, or moves it there if that is cheaper.
    fn connect_goal(&mut self, parent: usize, tan: f64, goal_node: &mut Option<usize>) {
        let cost = self.tree.nodes[parent].cost + (self.goal - self.tree.nodes[parent].p).norm();
        match *goal_node {
            None => *goal_node = Some(self.tree.add(self.goal, parent, tan)),
            Some(g) if cost < self.tree.nodes[g].cost => self.tree.reparent(g, parent, tan),
            _ => {}
        }
    }

    fn rewire(&mut self, new: usize, neighbours: &[usize], parent: usize) {
        let pnew = self.tree.nodes[new].p;
        for &j in neighbours {
            if j == parent || j == 0 {
                continue;
            }
            let pj = self.tree.nodes[j].p;
            let via = self.tree.nodes[new].cost + (pj - pnew).norm();
            if via >= self.tree.nodes[j].cost - 1e-9 {
                continue;
            }
            let Some((tan_new, child_tans)) = self.rewire_turns(new, j) else {
                continue;
            };
            if !self.free(pnew, pj) || !self.rewire_fillets_free(new, j) {
                continue;
            }
            self.tree.reparent(j, new, tan_new);
            for (g, tg) in child_tans {
                self.tree.nodes[g].tan_at_parent = tg;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{MapGenParams, generate_map};

    #[test]
    fn where_the_lattice_from_the_start_exhausts_the_one_from_the_goal_may_find_a_path() {
        // A generated map (found by scanning seeds) on which the heading lattice grown
        // from the start runs out of states for a 16 mm body while the one grown from
        // the goal reaches the start.
        let (s, g) = (v2(20.0, 20.0), v2(480.0, 480.0));
        let made = generate_map(&MapGenParams {
            width: 500,
            height: 500,
            obstacles: Some(12),
            start: Some(s),
            goal: Some(g),
            radius: 10.0,
            seed: 49,
            ..MapGenParams::default()
        })
        .unwrap();
        let (map, checker) = (&made.map, CollisionChecker::new(&made.map));
        let params = PlannerParams {
            radius: 16.0,
            ..PlannerParams::default()
        };
        let distances = Distances::new();
        let field = distances.field(map);
        let lattice = Lattice::new(
            map,
            &field,
            &checker,
            params.turn_test().unwrap(),
            16.0,
            None,
        );
        assert!(matches!(
            lattice.search(s, g, false),
            LatticeOutcome::Exhausted { .. }
        ));
        let checks = Checks {
            field: None,
            radius_proved: true,
            distances: &distances,
        };
        let Fallback::Path(p) = fallback(map, &checker, checks, s, g, &params, None) else {
            panic!("the fallback found no path");
        };
        assert_eq!((p[0], *p.last().unwrap()), (s, g));
        assert!(lattice.valid(&p, None));
        assert!(params.turn_test().unwrap().path_ok(&p, None));
        // Without the search from the goal: no such path, and the reason says so.
        let from_start = PlannerParams {
            lattice_from_goal: false,
            ..params
        };
        let checks = Checks {
            field: None,
            radius_proved: true,
            distances: &distances,
        };
        let Fallback::Fail(reason, TURN_INFEASIBLE) =
            fallback(map, &checker, checks, s, g, &from_start, None)
        else {
            panic!("the search from the start alone found a path");
        };
        assert!(reason.contains("turns of radius"), "{reason}");
        assert!(!reason.contains("from the goal"), "{reason}");
    }
}
