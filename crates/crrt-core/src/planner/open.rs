//! A heading lattice that plans for the body, not only for the centreline: the same
//! states, motions tests and goal connection as [`Lattice`] (the planner's fallback),
//! but the edge cost is the motion's length plus
//!
//! - a clearance cost: the squared deficit of the clearance below `r + room` at the
//!   motion's samples, read from a clearance function the caller gives (the real map's
//!   distance transform in the main job), so that the path keeps to open space where
//!   it can;
//! - a curvature-change cost: a constant-curvature body deviates from its curve where
//!   the curvature changes within one section length, so a change by `Δκ` costs
//!   `curvature_weight · |Δκ| / κ_max` (arc → straight once, arc → opposite arc twice),
//!   and an arc against the sign of an arc that ended less than `reversal_mm` before
//!   costs `reversal_weight` more, falling linearly to 0 at `reversal_mm`;
//!
//! with turning motions at several radii (multiples of R_min, each sweeping one heading
//! bin), so long gentle arcs are available. States are (x, y, heading, curvature)
//! bins; the distance since the last arc rides on the node (as hybrid A* carries its
//! continuous state). The result is a polyline whose corners (one per turning motion)
//! pass the `curvature` turn test, with fillet arcs of R_min and segments clear on the
//! planning map (checked again exactly at the end), returned as a [`PlanResult`] like
//! the fallback's (`solver` and `ended_by` are `open-lattice`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use super::clearance::Distances;
use super::lattice::{LATTICE_HEADINGS, Lattice};
use super::search::{check_endpoints, failed, pathless};
use super::turn::TurnConstraint;
use super::{PlanResult, PlanStats, PlannerParams};
use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result, check_non_negative};
use crate::geom::{Vec2, max_turn, polyline_length};
use crate::map::GridMap;

/// Largest [`OpenCosts::max_expansions`].
pub const MAX_OPEN_EXPANSIONS: usize = 50_000_000;

/// The costs and motions of [`open_lattice`]. The defaults (room 50 mm, clearance
/// weight 4, 60 mm per κ_max of curvature change, 150 mm for a reversal within 315 mm,
/// radii 1, 2 and 4 R_min, heuristic weight 2, 50 000 expansions) were chosen on the
/// three whole-body safety bench sets (BENCHMARKS.md, "Whole-body safety"): room 70
/// and no reversal cost made fewer runs safe, heuristic weight 1.5 as many at about
/// twice the lattice's time, 3 fewer.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenCosts {
    /// Clearance (mm) beyond the body radius below which a motion is charged.
    pub room: f64,
    /// Weight of the clearance cost: a motion whose samples keep only the body radius
    /// costs `(1 + clearance_weight)` times its length (the deficit is squared and
    /// divided by `room²`).
    pub clearance_weight: f64,
    /// Cost (mm) of a change of curvature by κ_max = 1/R_min.
    pub curvature_weight: f64,
    /// Extra cost (mm) of an arc turning against an arc that ended right before it.
    pub reversal_weight: f64,
    /// Length (mm) of curve after an arc within which an opposite arc pays part of
    /// `reversal_weight` (one body section: 315 mm for the default robot).
    pub reversal_mm: f64,
    /// Turning radii of the motions as multiples of R_min (each at least 1), besides
    /// straight motions.
    pub radii: Vec<f64>,
    /// Heuristic weight (≥ 1) of the distance to the goal.
    pub heuristic_weight: f64,
    /// Most states expanded before the search gives up (at most [`MAX_OPEN_EXPANSIONS`]).
    pub max_expansions: usize,
}

impl Default for OpenCosts {
    fn default() -> Self {
        OpenCosts {
            room: 50.0,
            clearance_weight: 4.0,
            curvature_weight: 60.0,
            reversal_weight: 150.0,
            reversal_mm: 315.0,
            radii: vec![1.0, 2.0, 4.0],
            heuristic_weight: 2.0,
            max_expansions: 50_000,
        }
    }
}

impl OpenCosts {
    /// Checks every field (finite, non-negative; radii at least 1; a turning radius
    /// and an expansion allowed).
    pub fn validate(&self) -> Result<()> {
        check_non_negative("room", self.room)?;
        check_non_negative("clearance_weight", self.clearance_weight)?;
        check_non_negative("curvature_weight", self.curvature_weight)?;
        check_non_negative("reversal_weight", self.reversal_weight)?;
        check_non_negative("reversal_mm", self.reversal_mm)?;
        if self.radii.is_empty() || self.radii.len() > 8 {
            return Err(CrrtError::param(
                "radii",
                format!("{} turning radii (expected 1 to 8)", self.radii.len()),
            ));
        }
        if let Some(m) = self.radii.iter().find(|m| !(m.is_finite() && **m >= 1.0)) {
            return Err(CrrtError::param(
                "radii",
                format!("{m} is not a multiple of R_min of at least 1"),
            ));
        }
        if !(self.heuristic_weight.is_finite() && self.heuristic_weight >= 1.0) {
            return Err(CrrtError::param(
                "heuristic_weight",
                format!("{} (expected a finite number >= 1)", self.heuristic_weight),
            ));
        }
        if !(1..=MAX_OPEN_EXPANSIONS).contains(&self.max_expansions) {
            return Err(CrrtError::param(
                "max_expansions",
                format!(
                    "{} (expected 1 to {MAX_OPEN_EXPANSIONS})",
                    self.max_expansions
                ),
            ));
        }
        Ok(())
    }
}

/// One motion from a state: its heading change (bins, signed), tangent length,
/// length and signed curvature (in units of κ_max).
#[derive(Debug, Clone, Copy)]
struct Motion {
    turn: i8,
    tan: f64,
    len: f64,
    kappa: f64,
}

struct Node {
    p: Vec2,
    k: u16,
    /// Index of the motion into this node (its curvature class).
    m: u8,
    g: f64,
    parent: u32,
    /// Sign of the last arc (0: none yet) and the curve length since it ended (mm).
    last_sign: i8,
    since: f32,
}

/// Plans from `start` to `goal` on `map` (the planning map, whose `checker` judges the
/// motions) with the `curvature` turn test of `params` (its `radius`, `min_turn_radius`
/// and `start_heading`), charging clearance by `clearance` (mm; the distance from a
/// point to the nearest obstacle or the border, e.g. the real map's distance transform)
/// and curvature changes as `costs` say. Deterministic.
///
/// Errors: invalid `params` or `costs`, the `angle` turn test (the lattice builds
/// curvature-bounded paths only), or a start or goal that is not finite, off the map or
/// without room for the body. A search that runs out of states or of
/// `costs.max_expansions` is `Ok` with `success = false` and the reason.
pub fn open_lattice(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    costs: &OpenCosts,
    clearance: &dyn Fn(Vec2) -> f64,
) -> Result<PlanResult> {
    let distances = Distances::new();
    open_lattice_with(
        map, checker, start, goal, params, costs, clearance, &distances,
    )
}

/// Like [`open_lattice`], taking the map's distance transform from `distances`, which
/// must belong to `map` (see [`super::plan_with_distances`]): the same result.
#[allow(clippy::too_many_arguments)]
pub fn open_lattice_with(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: &PlannerParams,
    costs: &OpenCosts,
    clearance: &dyn Fn(Vec2) -> f64,
    distances: &Distances,
) -> Result<PlanResult> {
    params.validate()?;
    costs.validate()?;
    let Some(turn) = params
        .turn_test()
        .filter(|t| t.kind == TurnConstraint::Curvature)
    else {
        return Err(CrrtError::param(
            "turn_constraint",
            "the open lattice plans curvature-bounded paths only (use `curvature`)",
        ));
    };
    check_endpoints(map, checker, start, goal, params.radius)?;
    let t0 = Instant::now();
    let field = distances.field(map);
    let heading = params.start_heading;
    let lattice = Lattice::new(map, &field, checker, turn, params.radius, heading);
    let search = OpenSearch::new(&lattice, costs, params.radius, clearance);
    let (found, expansions) = search.run(start, goal, heading.is_some());
    let time = t0.elapsed().as_secs_f64();
    let mut stats = PlanStats {
        iterations: expansions,
        search_time_s: time,
        time_s: time,
        ended_by: "open-lattice".into(),
        ..Default::default()
    };
    let fail = |reason: String, stats: PlanStats| {
        failed(map, start, goal, params, reason, stats, Vec::new())
    };
    let res = lattice.resolution();
    let path = match found {
        Found::Path(p) => p,
        Found::Exhausted => {
            return Ok(fail(
                format!(
                    "the open lattice ({:.0} mm x {:.0}° bins, arcs of R_min = {:.2} mm and \
                     more) expanded every reachable state ({expansions}) without reaching the \
                     goal",
                    res.cell, res.heading_deg, turn.min_radius
                ),
                stats,
            ));
        }
        Found::Budget => {
            return Ok(fail(
                format!(
                    "the open lattice gave up after {expansions} expansions (max_expansions) \
                     without reaching the goal"
                ),
                stats,
            ));
        }
        Found::Refused => {
            return Ok(fail(
                "the open lattice's path failed the exact segment, tangent or fillet tests \
                 (a clearance within the lattice's rounding of the body radius)"
                    .into(),
                stats,
            ));
        }
    };
    stats.solver = "open-lattice".into();
    stats.path_length_mm = polyline_length(&path);
    stats.raw_path_length_mm = stats.path_length_mm;
    stats.path_nodes = path.len();
    stats.max_turn_rad = max_turn(&path);
    Ok(PlanResult {
        success: true,
        raw_path: path.clone(),
        path,
        ..pathless(map, start, goal, params, stats, Vec::new())
    })
}

/// Heap ids from here on are goal connections.
const GOAL_ID: u32 = 1 << 31;

/// Spacing (mm) of the clearance samples along a goal connection.
const CONNECT_SAMPLE_MM: f64 = 10.0;

enum Found {
    Path(Vec<Vec2>),
    Exhausted,
    Budget,
    Refused,
}

struct OpenSearch<'a> {
    lat: &'a Lattice<'a>,
    costs: &'a OpenCosts,
    clearance: &'a dyn Fn(Vec2) -> f64,
    /// Clearance (mm) below which a sample is charged: radius + room.
    want: f64,
    motions: Vec<Motion>,
}

impl<'a> OpenSearch<'a> {
    fn new(
        lat: &'a Lattice<'a>,
        costs: &'a OpenCosts,
        radius: f64,
        clearance: &'a dyn Fn(Vec2) -> f64,
    ) -> Self {
        let dh = std::f64::consts::TAU / LATTICE_HEADINGS as f64;
        let mut motions = vec![Motion {
            turn: 0,
            tan: 0.0,
            len: lat.len_step,
            kappa: 0.0,
        }];
        for &m in &costs.radii {
            let r = m * lat.r_lat;
            for s in [1i8, -1] {
                motions.push(Motion {
                    turn: s,
                    tan: r * (0.5 * dh).tan(),
                    len: r * dh,
                    kappa: s as f64 / m,
                });
            }
        }
        OpenSearch {
            lat,
            costs,
            clearance,
            want: radius + costs.room,
            motions,
        }
    }

    /// The clearance cost per mm at `p`.
    fn deficit(&self, p: Vec2) -> f64 {
        if self.costs.room <= 0.0 {
            return 0.0;
        }
        let d = (self.want - (self.clearance)(p)).max(0.0) / self.costs.room;
        self.costs.clearance_weight * d * d
    }

    fn bin(&self, p: Vec2, k: usize, m: usize) -> Option<usize> {
        self.lat.bin(p, k).map(|b| b * self.motions.len() + m)
    }

    /// Motion `mi` from (`p`, `k`): end point, heading and the corner it makes (none
    /// for straight motions), if it passes the lattice's tests.
    fn step(&self, p: Vec2, k: usize, mi: usize) -> Option<(Vec2, usize, Option<Vec2>)> {
        let mo = self.motions[mi];
        let u = self.lat.dirs[k];
        if mo.turn == 0 {
            let q = p + u * mo.len;
            return self.lat.straight_clear(p, q).then_some((q, k, None));
        }
        let h = LATTICE_HEADINGS as i64;
        let k2 = (k as i64 + mo.turn as i64).rem_euclid(h) as usize;
        let c = p + u * mo.tan;
        let q = c + self.lat.dirs[k2] * mo.tan;
        self.lat.turn_clear(p, c, q).then_some((q, k2, Some(c)))
    }

    fn run(&self, start: Vec2, goal: Vec2, fixed_heading: bool) -> (Found, usize) {
        let nm = self.motions.len();
        let total = self.lat.nx * self.lat.ny * LATTICE_HEADINGS * nm;
        let mut closed = vec![false; total];
        let mut best_g = vec![f32::INFINITY; total];
        let mut nodes: Vec<Node> = Vec::new();
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        let w = self.costs.heuristic_weight;
        let key = |g: f64, p: Vec2| (g + w * (goal - p).norm()).to_bits();
        let heads = if fixed_heading { 1 } else { LATTICE_HEADINGS };
        for k in 0..heads {
            nodes.push(Node {
                p: start,
                k: k as u16,
                m: 0,
                g: 0.0,
                parent: u32::MAX,
                last_sign: 0,
                since: f32::INFINITY,
            });
            heap.push(Reverse((key(0.0, start), (nodes.len() - 1) as u32)));
        }
        let connect_range = 4.0 * self.lat.r_lat;
        let mut expansions = 0;
        // Connections to the goal (from node, corner), charged like motions and queued
        // at their cost: the first one popped ends the search. Heap ids at or above
        // GOAL_ID index this list.
        let mut ends: Vec<(u32, Option<Vec2>)> = Vec::new();
        while let Some(Reverse((_, id))) = heap.pop() {
            if id >= GOAL_ID {
                let (from, corner) = ends[(id - GOAL_ID) as usize];
                let path = self.polyline(&nodes, from, corner, goal);
                let start_dir = fixed_heading.then_some(self.lat.dirs[0]);
                return if self.lat.valid(&path, start_dir) {
                    (Found::Path(path), expansions)
                } else {
                    (Found::Refused, expansions)
                };
            }
            let n = &nodes[id as usize];
            let (p, k, m, g, last_sign, since) =
                (n.p, n.k as usize, n.m as usize, n.g, n.last_sign, n.since);
            let Some(b) = self.bin(p, k, m) else { continue };
            if closed[b] {
                continue;
            }
            closed[b] = true;
            expansions += 1;
            if expansions > self.costs.max_expansions {
                return (Found::Budget, expansions - 1);
            }
            let kappa = self.motions[m].kappa;
            if (goal - p).norm() <= connect_range
                && let Some((corner, _)) = self.lat.connect(p, k, goal)
            {
                let cost = self.connection_cost(p, corner, goal, kappa);
                ends.push((id, corner));
                let end = GOAL_ID + (ends.len() - 1) as u32;
                heap.push(Reverse(((g + cost).to_bits(), end)));
            }
            for mi in 0..nm {
                let Some((q, k2, corner)) = self.step(p, k, mi) else {
                    continue;
                };
                let Some(b2) = self.bin(q, k2, mi) else {
                    continue;
                };
                if closed[b2] {
                    continue;
                }
                let mo = self.motions[mi];
                let mid = corner.unwrap_or((p + q) * 0.5);
                let mut cost = mo.len * (1.0 + 0.5 * (self.deficit(mid) + self.deficit(q)));
                cost += self.costs.curvature_weight * (mo.kappa - kappa).abs();
                let sign = mo.turn.signum();
                let (mut s2, mut l2) = (last_sign, since);
                if sign != 0 {
                    if sign == -last_sign && self.costs.reversal_mm > 0.0 {
                        let f = (1.0 - since as f64 / self.costs.reversal_mm).max(0.0);
                        cost += self.costs.reversal_weight * f;
                    }
                    (s2, l2) = (sign, 0.0);
                } else {
                    l2 += mo.len as f32;
                }
                let g2 = g + cost;
                if g2 as f32 >= best_g[b2] {
                    continue;
                }
                best_g[b2] = g2 as f32;
                nodes.push(Node {
                    p: q,
                    k: k2 as u16,
                    m: mi as u8,
                    g: g2,
                    parent: id,
                    last_sign: s2,
                    since: l2,
                });
                heap.push(Reverse((key(g2, q), (nodes.len() - 1) as u32)));
            }
        }
        (Found::Exhausted, expansions)
    }

    /// The cost of the connection from `p` (reached along curvature `kappa`) over
    /// `corner` (an arc of R_min there, if any) to the goal: its length with the
    /// clearance cost sampled every [`CONNECT_SAMPLE_MM`], and its curvature changes.
    fn connection_cost(&self, p: Vec2, corner: Option<Vec2>, goal: Vec2, kappa: f64) -> f64 {
        let mut cost = 0.0;
        let mut legs = vec![p];
        legs.extend(corner);
        legs.push(goal);
        for w in legs.windows(2) {
            let len = (w[1] - w[0]).norm();
            let n = (len / CONNECT_SAMPLE_MM).ceil().max(1.0);
            let mean = (1..=n as usize)
                .map(|i| self.deficit(w[0] + (w[1] - w[0]) * ((i as f64 - 0.5) / n)))
                .sum::<f64>()
                / n;
            cost += len * (1.0 + mean);
        }
        // The arc of R_min at the corner turns toward the goal's side.
        let changes = match corner {
            Some(c) => {
                let (a, b) = (c - p, goal - c);
                let side = (a.x * b.y - a.y * b.x).signum();
                (side - kappa).abs() + 1.0
            }
            None => kappa.abs(),
        };
        cost + self.costs.curvature_weight * changes
    }

    /// The polyline: the start, every turning motion's corner, the connection's corner
    /// and the goal.
    fn polyline(&self, nodes: &[Node], last: u32, corner: Option<Vec2>, goal: Vec2) -> Vec<Vec2> {
        let mut rev = vec![goal];
        rev.extend(corner);
        let mut id = last;
        while id != u32::MAX {
            let n = &nodes[id as usize];
            if n.parent == u32::MAX {
                rev.push(n.p);
            } else {
                let mo = self.motions[n.m as usize];
                if mo.turn != 0 {
                    let from = &nodes[n.parent as usize];
                    rev.push(from.p + self.lat.dirs[from.k as usize] * mo.tan);
                }
            }
            id = n.parent;
        }
        rev.reverse();
        rev
    }
}
