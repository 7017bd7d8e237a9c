//! Clearance as a quantity along the path: after planning, the interior nodes of the
//! optimised path are pushed away from obstacles into free space wherever the map has
//! room, up to a target clearance, so that the body's deviation from the curve (it cuts
//! the inside of turns by tens of mm) has room. Only moves that keep every segment and
//! fillet valid on the planning map and the turn test are taken, so the pushed path is
//! one the planner could have returned.

use std::sync::Arc;

use crate::collision::{CollisionChecker, distance_transform};
use crate::geom::{Vec2, turn_angle, v2};
use crate::map::GridMap;
use crate::planner::{TurnConstraint, TurnTest};
use crate::smooth::FilletCurve;

/// Spacing (mm) of the clearance samples along the curve in [`widen_path`]'s cost.
pub const SAMPLE_MM: f64 = 4.0;

/// Node moves (mm) [`widen_path`] tries, coarse to fine.
pub const MOVES_MM: [f64; 5] = [16.0, 8.0, 4.0, 2.0, 1.0];

/// Sweeps over the nodes at one move size before the next, finer one.
pub const MAX_SWEEPS: usize = 30;

/// Weight (mm³ per rad²) of the squared turns in [`widen_path`]'s cost in the main job
/// ([`super::plan_smooth_track`]): pushing nodes apart one by one makes the path wavier,
/// and a constant-curvature body tracks every extra turn worse. 10⁶ weighs a turn of
/// 0.1 rad like a 10 mm deficit over 100 mm of curve. Measured (BENCHMARKS.md,
/// "Whole-body safety"): without it the pushed paths tracked with larger path errors
/// and fewer safe runs; penalising only turns beyond the planned ones (so that nodes
/// never straighten the path at the cost of clearance) gave fewer safe runs than this.
pub const TURN_WEIGHT: f64 = 1e6;

/// Weight of the body term in [`widen_path_body`]'s cost against the curve's own
/// deficit: a body point that touches weighs this many times a curve sample short of
/// its target by the same depth.
pub const BODY_WEIGHT: f64 = 100.0;

/// Half-width (mm, in arc length) of the window of measured deviations a curve sample
/// of [`widen_path_body`]'s cost applies.
pub const BODY_WINDOW_MM: f64 = 10.0;

/// Most deviations kept per [`SAMPLE_MM`] of arc length (the closest to obstacles).
const PER_BIN: usize = 3;

/// Measured deviations of the tracked body from its curve: body point `P` tracked
/// toward the curve point at arc length `s` (from the curve's start) sat at `q(s) + δ`.
/// [`widen_path_body`] charges the clearance the pushed curve would leave at
/// `q(s) + δ`, so nodes move away from what the body hit, in the direction it hit it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Deviations {
    /// `(s, δ)`, sorted by `s`.
    at: Vec<(f64, Vec2)>,
}

impl Deviations {
    /// From `(s, δ, clearance)` triples (the clearance the body point had, to keep the
    /// `PER_BIN` (3) closest per [`SAMPLE_MM`] of arc length).
    pub fn new(mut points: Vec<(f64, Vec2, f64)>) -> Self {
        points
            .retain(|(s, d, c)| s.is_finite() && d.x.is_finite() && d.y.is_finite() && !c.is_nan());
        points.sort_by(|a, b| {
            let (ba, bb) = ((a.0 / SAMPLE_MM).floor(), (b.0 / SAMPLE_MM).floor());
            ba.total_cmp(&bb).then(a.2.total_cmp(&b.2))
        });
        let mut at: Vec<(f64, Vec2)> = Vec::new();
        let mut bin = f64::NAN;
        let mut count = 0;
        for (s, d, _) in points {
            let b = (s / SAMPLE_MM).floor();
            if b != bin {
                bin = b;
                count = 0;
            }
            if count < PER_BIN {
                at.push((s, d));
                count += 1;
            }
        }
        at.sort_by(|a, b| a.0.total_cmp(&b.0));
        Deviations { at }
    }

    /// Whether no deviation was kept.
    pub fn is_empty(&self) -> bool {
        self.at.is_empty()
    }

    /// Number of deviations kept.
    pub fn len(&self) -> usize {
        self.at.len()
    }

    /// The deviations within [`BODY_WINDOW_MM`] of arc length `s`.
    fn near(&self, s: f64) -> &[(f64, Vec2)] {
        let lo = self.at.partition_point(|a| a.0 < s - BODY_WINDOW_MM);
        let hi = self.at.partition_point(|a| a.0 <= s + BODY_WINDOW_MM);
        &self.at[lo..hi]
    }
}

/// What a body term of the cost asks: the measured deviations and the clearance (mm)
/// the deviated body points must keep.
#[derive(Debug, Clone, Copy)]
struct Body<'a> {
    dev: &'a Deviations,
    target: f64,
}

/// Approximate clearance to the obstacles and the border of a map, read from its
/// distance transform in O(1): the cost [`widen_path`] lowers. (Moves are accepted by
/// the exact [`CollisionChecker`]; this only says where there is more room.)
#[derive(Debug, Clone)]
pub struct RoomMap {
    width: usize,
    height: usize,
    res: f64,
    origin: Vec2,
    lo: Vec2,
    hi: Vec2,
    /// Distance (cells) from each cell's centre to the nearest obstacle cell's centre.
    edt: Arc<Vec<f32>>,
    /// Per cell, bottom row first: `(edt − 0.5) · res` (mm), or infinity (no obstacle).
    mm: Vec<f64>,
}

impl RoomMap {
    /// The distance transform of `map` (about 10 ms for 1000 × 1000 cells).
    pub fn new(map: &GridMap) -> Self {
        Self::from_transform(
            map,
            distance_transform(map.width(), map.height(), map.occupancy()),
        )
    }

    /// [`RoomMap::new`] from `map`'s distance transform `edt` ([`distance_transform`] of
    /// its occupancy).
    pub(crate) fn from_transform(map: &GridMap, edt: Vec<f32>) -> Self {
        let (lo, hi) = map.bounds();
        let (w, res) = (map.width(), map.resolution());
        let mm = edt
            .chunks(w.max(1))
            .rev()
            .flatten()
            .map(|&d| {
                if d.is_finite() {
                    (d as f64 - 0.5) * res
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        RoomMap {
            width: w,
            height: map.height(),
            res,
            origin: map.origin(),
            lo,
            hi,
            edt: Arc::new(edt),
            mm,
        }
    }

    /// The distance transform (cells, from each cell's centre to the nearest obstacle
    /// cell's centre, row-major as the map's cells).
    pub(crate) fn distances(&self) -> &Arc<Vec<f32>> {
        &self.edt
    }

    /// Clearance (mm) of `p`: the smaller of its distance to the map border (negative
    /// outside) and its distance to the nearest obstacle cell's edge, interpolated
    /// bilinearly between cell centres from the distance transform (from half a cell
    /// below to about a third of a cell above the exact value; negative inside
    /// obstacles).
    pub fn clearance(&self, p: Vec2) -> f64 {
        let border = (p.x - self.lo.x)
            .min(self.hi.x - p.x)
            .min(p.y - self.lo.y)
            .min(self.hi.y - p.y);
        let (w, h) = (self.width, self.height);
        let fx = ((p.x - self.origin.x) / self.res - 0.5).clamp(0.0, (w - 1) as f64);
        let fy = ((p.y - self.origin.y) / self.res - 0.5).clamp(0.0, (h - 1) as f64);
        // Both are at least 0 (or NaN, which casts to 0 as its floor does): the cast is
        // the floor.
        let (c0, y0) = (fx as usize, fy as usize);
        let (c1, y1) = ((c0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (tx, ty) = (fx - c0 as f64, fy - y0 as f64);
        let (row0, row1) = (&self.mm[y0 * w..][..w], &self.mm[y1 * w..][..w]);
        let bottom = row0[c0] * (1.0 - tx) + row0[c1] * tx;
        let top = row1[c0] * (1.0 - tx) + row1[c1] * tx;
        let obstacle = bottom * (1.0 - ty) + top * ty;
        if obstacle.is_nan() {
            // Infinite corners (a map without obstacles) interpolate to NaN.
            return border;
        }
        obstacle.min(border)
    }
}

/// What [`widen_path`] keeps while it moves nodes.
#[derive(Debug, Clone, Copy)]
pub struct Keep<'a> {
    /// The planning map's checker: every segment (and, for the `curvature` test, every
    /// fillet arc) must keep `radius` clear on it.
    pub checker: &'a CollisionChecker,
    /// The body radius (mm).
    pub radius: f64,
    /// The planner's turn test, if any (the path must keep passing it).
    pub turn: Option<TurnTest>,
    /// The start heading the first segment must respect, if any.
    pub start_dir: Option<Vec2>,
}

/// The outcome of [`widen_path`].
#[derive(Debug, Clone, PartialEq)]
pub struct Widened {
    /// The path (same node count, same endpoints).
    pub path: Vec<Vec2>,
    /// Largest distance (mm) a node moved.
    pub max_move_mm: f64,
    /// The cost before and after (mm³): the integral along the curve of the squared
    /// clearance deficit below the target plus the weighted squared turns.
    pub cost: [f64; 2],
}

/// Pushes the interior nodes of `path` away from obstacles so that the curve the
/// smoother draws through them (the fillet curve for the `curvature` test, else the
/// polyline) keeps `target` mm of clearance (by `room`) where the map has room.
///
/// Minimises the integral along the curve of `max(0, target − clearance)²` plus
/// `turn_weight` (mm³ per rad²; the main job's is [`TURN_WEIGHT`]) times the sum of the
/// squared turns at the nodes, by a pattern search: each interior node in turn tries
/// the eight compass moves of each size in [`MOVES_MM`] (coarse to fine, up to
/// [`MAX_SWEEPS`] sweeps per size) and takes the first that lowers the cost while both
/// of its segments stay clear for `keep.radius` on `keep.checker`, the fillet arcs at
/// it and at its neighbours stay clear (the `curvature` test) and the whole path passes
/// the turn test. A curve that keeps the target everywhere is returned unchanged;
/// where the map forces less (a gap, an endpoint at a wall) the nodes settle where the
/// cost is least. With a turn weight the cost also straightens the path: a node may
/// move toward an obstacle where that lowers its turns more than it raises the deficit
/// (never below `keep.radius` on the planning map). Deterministic; the endpoints never
/// move.
pub fn widen_path(
    path: &[Vec2],
    room: &RoomMap,
    target: f64,
    turn_weight: f64,
    keep: &Keep<'_>,
) -> Widened {
    push(path, room, target, turn_weight, keep, None)
}

/// [`widen_path`] with a cost that predicts the body: besides the curve's deficit below
/// `target` and the turns, each curve sample `q(s)` is charged [`BODY_WEIGHT`] times
/// the largest squared deficit `max(0, body_target − clearance(q(s) + δ))²` over the
/// measured deviations `δ` within [`BODY_WINDOW_MM`] of `s` (`dev`, from a track of the
/// curve through `path`). Only for the fillet curve (`keep.turn` of the `curvature`
/// test); otherwise it is [`widen_path`]. The same moves and validity rules.
pub fn widen_path_body(
    path: &[Vec2],
    room: &RoomMap,
    target: f64,
    turn_weight: f64,
    keep: &Keep<'_>,
    dev: &Deviations,
    body_target: f64,
) -> Widened {
    let body = (!dev.is_empty()).then_some(Body {
        dev,
        target: body_target,
    });
    push(path, room, target, turn_weight, keep, body)
}

fn push(
    path: &[Vec2],
    room: &RoomMap,
    target: f64,
    turn_weight: f64,
    keep: &Keep<'_>,
    body: Option<Body<'_>>,
) -> Widened {
    let mut p = path.to_vec();
    let n = p.len();
    let rmin = keep
        .turn
        .filter(|t| t.kind == TurnConstraint::Curvature)
        .map(|t| t.min_radius);
    let body = body.filter(|_| rmin.is_some());
    let start_cost = cost(&p, room, target, turn_weight, rmin, body);
    let mut best = start_cost;
    if n < 3 || target <= 0.0 || deficit_cost(&p, room, target, rmin, body) <= 0.0 {
        return Widened {
            path: p,
            max_move_mm: 0.0,
            cost: [start_cost, start_cost],
        };
    }
    let dirs: Vec<Vec2> = (0..8)
        .map(|i| {
            let a = i as f64 * std::f64::consts::FRAC_PI_4;
            v2(a.cos(), a.sin())
        })
        .collect();
    for &step in &MOVES_MM {
        for _ in 0..MAX_SWEEPS {
            let mut moved = false;
            for k in 1..n - 1 {
                let home = p[k];
                let mut took = false;
                for d in &dirs {
                    p[k] = home + d * step;
                    if !valid_at(&p, k, rmin, keep) {
                        continue;
                    }
                    let c = cost(&p, room, target, turn_weight, rmin, body);
                    if c < best * (1.0 - 1e-9) {
                        best = c;
                        took = true;
                        break;
                    }
                }
                if !took {
                    p[k] = home;
                }
                moved |= took;
            }
            if !moved {
                break;
            }
        }
    }
    let max_move_mm = p
        .iter()
        .zip(path)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    Widened {
        path: p,
        max_move_mm,
        cost: [start_cost, best],
    }
}

/// Whether the path with node `k` just moved keeps the planning map's clearance and
/// the turn test.
fn valid_at(p: &[Vec2], k: usize, rmin: Option<f64>, keep: &Keep<'_>) -> bool {
    let r = keep.radius;
    if !keep.checker.segment_free(p[k - 1], p[k], r)
        || !keep.checker.segment_free(p[k], p[k + 1], r)
    {
        return false;
    }
    if let Some(t) = keep.turn
        && !t.path_ok(p, keep.start_dir)
    {
        return false;
    }
    if let (Some(_), Some(t)) = (rmin, keep.turn) {
        let n = p.len();
        for j in k.saturating_sub(1).max(1)..=(k + 1).min(n - 2) {
            if !t.fillet_free(keep.checker, r, p[j], p[j] - p[j - 1], p[j + 1] - p[j]) {
                return false;
            }
        }
    }
    true
}

/// The integral along the curve through `p` (fillets of `rmin`, else the polyline) of
/// the squared clearance deficit below `target`, by the midpoint rule at about
/// [`SAMPLE_MM`] spacing, plus `turn_weight` times the sum of the squared turns.
fn cost(
    p: &[Vec2],
    room: &RoomMap,
    target: f64,
    turn_weight: f64,
    rmin: Option<f64>,
    body: Option<Body<'_>>,
) -> f64 {
    let turning: f64 = p
        .windows(3)
        .map(|w| turn_angle(w[1] - w[0], w[2] - w[1]).powi(2))
        .sum::<f64>()
        * turn_weight;
    turning + deficit_cost(p, room, target, rmin, body)
}

/// The deficit part of [`cost`] (with the body term, for the fillet curve).
fn deficit_cost(
    p: &[Vec2],
    room: &RoomMap,
    target: f64,
    rmin: Option<f64>,
    body: Option<Body<'_>>,
) -> f64 {
    let deficit = |q: Vec2| {
        let d = (target - room.clearance(q)).max(0.0);
        d * d
    };
    let body_deficit = |s: f64, q: Vec2| match body {
        Some(b) => {
            let worst = b
                .dev
                .near(s)
                .iter()
                .map(|&(_, d)| b.target - room.clearance(q + d))
                .fold(0.0, f64::max);
            BODY_WEIGHT * worst * worst
        }
        None => 0.0,
    };
    match rmin {
        Some(rmin) => {
            let fc = FilletCurve::new(p, rmin);
            let len = fc.length();
            let m = (len / SAMPLE_MM).ceil().max(1.0);
            let h = len / m;
            let mut walk = fc.walker();
            (0..m as usize)
                .map(|i| {
                    let s = (i as f64 + 0.5) * h;
                    let q = walk.pos(s);
                    deficit(q) + body_deficit(s, q)
                })
                .sum::<f64>()
                * h
        }
        None => p
            .windows(2)
            .map(|w| {
                let len = (w[1] - w[0]).norm();
                let m = (len / SAMPLE_MM).ceil().max(1.0);
                let h = len / m;
                (0..m as usize)
                    .map(|i| deficit(w[0] + (w[1] - w[0]) * ((i as f64 + 0.5) / m)))
                    .sum::<f64>()
                    * h
            })
            .sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn room_is_the_exact_clearance_within_a_fraction_of_a_cell() {
        // 200 × 100 cells of 2 mm: a block of cells x ∈ [100, 140) mm, y ∈ [60, 100) mm.
        let (w, h, res) = (200usize, 100usize, 2.0);
        let mut cells = vec![false; w * h];
        for yb in 30..50 {
            for col in 50..70 {
                cells[(h - 1 - yb) * w + col] = true;
            }
        }
        let map = GridMap::new(w, h, res, [0.0, 0.0], cells).unwrap();
        let checker = CollisionChecker::new(&map);
        let room = RoomMap::new(&map);
        for i in 0..40 {
            for j in 0..20 {
                let p = v2(3.0 + i as f64 * 9.7, 2.5 + j as f64 * 9.7);
                let exact = checker.clearance(p, 1e3);
                let approx = room.clearance(p);
                if exact > 0.0 {
                    // Distances to cell centres overstate a corner's by up to (√2 − 1)/2
                    // cell, and interpolating a convex distance by up to 1/8 cell more.
                    assert!(
                        approx >= exact - 1e-9 - 0.5 * res && approx <= exact + 0.35 * res,
                        "{p:?}: {approx} vs {exact}"
                    );
                }
            }
        }
        // No obstacles: the border alone.
        let empty = GridMap::new(10, 10, 1.0, [0.0, 0.0], vec![false; 100]).unwrap();
        assert_eq!(RoomMap::new(&empty).clearance(v2(3.0, 6.5)), 3.0);
    }
}
