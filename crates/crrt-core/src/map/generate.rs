//! Seeded random confined multi-obstacle maps, checked solvable by a flood fill.

use std::collections::VecDeque;

use super::GridMap;
use crate::collision::CollisionChecker;
use crate::error::{CrrtError, Result, check_non_negative, check_positive};
use crate::geom::{Vec2, v2};
use crate::planner::{Distances, Lattice, LatticeOutcome, TurnConstraint, TurnTest};
use crate::rng::Rng64;

/// Most obstacles a generated map may have.
pub const MAX_OBSTACLES: usize = 100_000;

/// Parameters of [`generate_map`].
///
/// ```
/// use crrt_core::map::MapGenParams;
/// let p = MapGenParams::default();
/// assert_eq!((p.width, p.height, p.radius), (1000, 1000, 15.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MapGenParams {
    /// Width in cells.
    pub width: usize,
    /// Height in cells.
    pub height: usize,
    /// mm per cell.
    pub resolution: f64,
    /// Number of obstacles (default: 15 per million mm² of map, at least 3).
    pub obstacles: Option<usize>,
    /// Start in mm (default 30 mm in from the lower-left corner).
    pub start: Option<Vec2>,
    /// Goal in mm (default 30 mm in from the upper-right corner).
    pub goal: Option<Vec2>,
    /// Body radius the map must be solvable for (mm).
    pub radius: f64,
    /// Smallest turning radius (mm) the map must admit a path with, if any: a layout is
    /// kept only where the planner's heading lattice (its curvature fallback: arcs of
    /// this radius over 10 mm × 10° bins, the body radius clear) finds a path from the
    /// start to the goal, so the map admits a path a robot of that bending limit can
    /// follow (for the default robot, L/θmax = 143.2 mm). `None`: the radius alone.
    pub min_turn_radius: Option<f64>,
    /// Random seed.
    pub seed: u64,
}

impl Default for MapGenParams {
    fn default() -> Self {
        MapGenParams {
            width: 1000,
            height: 1000,
            resolution: 1.0,
            obstacles: None,
            start: None,
            goal: None,
            radius: 15.0,
            min_turn_radius: None,
            seed: 0,
        }
    }
}

/// A generated map with its start and goal set, and how many draws it took.
#[derive(Debug, Clone)]
pub struct GeneratedMap {
    /// The map (its `start` and `goal` are set).
    pub map: GridMap,
    /// Layouts drawn until one was solvable.
    pub attempts: usize,
}

enum Shape {
    Rect {
        c: Vec2,
        half: Vec2,
        cos: f64,
        sin: f64,
    },
    Disc {
        c: Vec2,
        r: f64,
    },
}

impl Shape {
    fn contains(&self, p: Vec2) -> bool {
        match *self {
            Shape::Rect { c, half, cos, sin } => {
                let d = p - c;
                let (u, w) = (d.x * cos + d.y * sin, -d.x * sin + d.y * cos);
                u.abs() <= half.x && w.abs() <= half.y
            }
            Shape::Disc { c, r } => (p - c).norm_squared() <= r * r,
        }
    }
    fn reach(&self) -> f64 {
        match *self {
            Shape::Rect { half, .. } => half.norm(),
            Shape::Disc { r, .. } => r,
        }
    }
    fn centre(&self) -> Vec2 {
        match *self {
            Shape::Rect { c, .. } | Shape::Disc { c, .. } => c,
        }
    }
}

/// Draws random rectangles, rotated rectangles and discs, keeps a free disc around
/// start and goal, and retries until the goal is reachable from the start for the body
/// radius (flood fill over cells whose clearance provably exceeds it).
pub fn generate_map(p: &MapGenParams) -> Result<GeneratedMap> {
    check_positive("resolution", p.resolution)?;
    check_non_negative("radius", p.radius)?;
    if let Some(r) = p.min_turn_radius {
        check_positive("min_turn_radius", r)?;
    }
    if p.width < 10 || p.height < 10 {
        return Err(CrrtError::param(
            "width",
            "maps must be at least 10x10 cells",
        ));
    }
    super::check_size(p.width as u64, p.height as u64, "<generated>")?;
    let res = p.resolution;
    let (wmm, hmm) = (p.width as f64 * res, p.height as f64 * res);
    let inset = 30.0f64.max(p.radius + 2.0 * res);
    let start = p.start.unwrap_or(v2(inset, inset));
    let goal = p.goal.unwrap_or(v2(wmm - inset, hmm - inset));
    for (which, q) in [("start", start), ("goal", goal)] {
        let inside = q.x - p.radius >= 0.0
            && q.y - p.radius >= 0.0
            && q.x + p.radius <= wmm
            && q.y + p.radius <= hmm;
        if !(q.x.is_finite() && q.y.is_finite() && inside) {
            return Err(CrrtError::InvalidPoint {
                which: which.into(),
                x: q.x,
                y: q.y,
                reason: format!(
                    "must lie inside the {wmm}x{hmm} mm map with the body radius {} mm",
                    p.radius
                ),
            });
        }
    }
    if goal == start {
        return Err(CrrtError::InvalidPoint {
            which: "goal".into(),
            x: goal.x,
            y: goal.y,
            reason: "coincides with the start (the planner would refuse the map)".into(),
        });
    }
    let area = wmm * hmm;
    let count = p
        .obstacles
        .unwrap_or(((area / 1e6) * 15.0).round().max(3.0) as usize);
    let max_count = (p.width * p.height / 4).clamp(1, MAX_OBSTACLES);
    if count > max_count {
        return Err(CrrtError::param(
            "obstacles",
            format!(
                "{count} is too many for a {}x{} map (at most {max_count})",
                p.width, p.height
            ),
        ));
    }
    // Obstacle sizes scale with the area each obstacle has (1000 mm for the default
    // density of 15 per m²), not with the map, so large maps get many small obstacles.
    let side = (15.0 * area / count.max(1) as f64).sqrt().min(wmm.min(hmm));
    let keep_free = (3.0 * p.radius).max(40.0).max(2.0 * res);
    let mut rng = Rng64::new(p.seed);
    for attempt in 1..=200 {
        let mut shapes = Vec::with_capacity(count);
        let mut draws = 0usize;
        while shapes.len() < count {
            draws += 1;
            if draws > 1000 * count + 1000 {
                return Err(CrrtError::Infeasible(format!(
                    "only {} of {count} obstacles fit outside the free discs around start and goal; \
                     use a larger map, fewer obstacles or a smaller radius",
                    shapes.len()
                )));
            }
            let c = v2(rng.range(0.0, wmm), rng.range(0.0, hmm));
            let kind = rng.uniform();
            let s = if kind < 0.35 {
                Shape::Rect {
                    c,
                    half: v2(rng.range(0.02, 0.1) * side, rng.range(0.02, 0.1) * side),
                    cos: 1.0,
                    sin: 0.0,
                }
            } else if kind < 0.7 {
                let a = rng.range(0.0, std::f64::consts::PI);
                Shape::Rect {
                    c,
                    half: v2(rng.range(0.015, 0.09) * side, rng.range(0.01, 0.04) * side),
                    cos: a.cos(),
                    sin: a.sin(),
                }
            } else {
                Shape::Disc {
                    c,
                    r: rng.range(0.02, 0.07) * side,
                }
            };
            // Leave the free discs around start and goal untouched.
            let clear = |q: Vec2| (s.centre() - q).norm() > s.reach() + keep_free;
            if clear(start) && clear(goal) {
                shapes.push(s);
            }
        }
        let mut occ = vec![false; p.width * p.height];
        for s in &shapes {
            let c = s.centre();
            let r = s.reach();
            let c0 = (((c.x - r) / res).floor().max(0.0)) as usize;
            let c1 = ((((c.x + r) / res).ceil()) as usize).min(p.width);
            let b0 = (((c.y - r) / res).floor().max(0.0)) as usize;
            let b1 = ((((c.y + r) / res).ceil()) as usize).min(p.height);
            for yb in b0..b1 {
                let row = p.height - 1 - yb;
                for col in c0..c1 {
                    if s.contains(v2((col as f64 + 0.5) * res, (yb as f64 + 0.5) * res)) {
                        occ[row * p.width + col] = true;
                    }
                }
            }
        }
        let mut map = GridMap::new(p.width, p.height, res, [0.0, 0.0], occ)?;
        // One checker and one distance transform for both tests.
        let checker = CollisionChecker::new(&map);
        let distances = Distances::new();
        let field = distances.transform(&map);
        let ok = solvable_on(&map, &checker, field, start, goal, p.radius)
            && p.min_turn_radius
                .is_none_or(|r| turnable(&map, &checker, &distances, start, goal, p.radius, r));
        if ok {
            map.start = Some(start);
            map.radius = Some(p.radius);
            map.goal = Some(goal);
            return Ok(GeneratedMap {
                map,
                attempts: attempt,
            });
        }
    }
    Err(CrrtError::Infeasible(match p.min_turn_radius {
        None => "could not draw a solvable map in 200 attempts; use fewer obstacles or a \
                 smaller radius"
            .into(),
        Some(r) => format!(
            "could not draw a map solvable with turns of radius >= {r} mm in 200 attempts; \
             use fewer obstacles, a smaller radius or a smaller turning radius"
        ),
    }))
}

/// Whether the planner's heading lattice finds a path from `start` to `goal` on `map`
/// for body radius `radius` with turns of radius at least `min_turn_radius` (the
/// lattice's path is such a path, so `true` proves one exists).
fn turnable(
    map: &GridMap,
    checker: &CollisionChecker,
    distances: &Distances,
    start: Vec2,
    goal: Vec2,
    radius: f64,
    min_turn_radius: f64,
) -> bool {
    let field = distances.field(map);
    let turn = TurnTest {
        kind: TurnConstraint::Curvature,
        max_turn: std::f64::consts::PI,
        min_radius: min_turn_radius,
    };
    let lattice = Lattice::new(map, &field, checker, turn, radius, None);
    matches!(lattice.search(start, goal, false), LatticeOutcome::Path(_))
}

/// Whether a 4-connected chain of cells with clearance provably above `radius` joins the
/// cells of `start` and `goal` (a sufficient test for solvability), with `map`'s
/// checker and distance transform (cells) given.
fn solvable_on(
    map: &GridMap,
    checker: &CollisionChecker,
    field: &[f32],
    start: Vec2,
    goal: Vec2,
    radius: f64,
) -> bool {
    let (w, h) = (map.width(), map.height());
    let res = map.resolution();
    let (lo, hi) = map.bounds();
    let ok = |col: usize, row: usize| {
        let (min, max) = map.cell_rect(col, row);
        let c = (min + max) * 0.5;
        let border = (c.x - lo.x).min(hi.x - c.x).min(c.y - lo.y).min(hi.y - c.y) - res;
        let clear = (field[row * w + col] as f64 - 2.0 * std::f64::consts::SQRT_2) * res;
        clear.min(border) > radius
    };
    // The endpoints themselves may sit closer to the border than the conservative cell
    // test allows: join them to nearby cells by exact capsule checks instead.
    let reach = (4.0 * res).max(radius + 2.0 * res);
    let centre = |col: usize, row: usize| {
        let (min, max) = map.cell_rect(col, row);
        (min + max) * 0.5
    };
    let near = |p: Vec2, col: usize, row: usize| {
        let c = centre(col, row);
        (c - p).norm() <= reach && checker.segment_free(c, p, radius)
    };
    let (Some(s), Some(_)) = (map.cell_of(start), map.cell_of(goal)) else {
        return false;
    };
    if checker.segment_free(start, goal, radius) {
        return true;
    }
    let span = (reach / res).ceil() as usize + 1;
    let mut seen = vec![false; w * h];
    let mut queue = VecDeque::new();
    for row in s.1.saturating_sub(span)..(s.1 + span + 1).min(h) {
        for col in s.0.saturating_sub(span)..(s.0 + span + 1).min(w) {
            if ok(col, row) && near(start, col, row) {
                seen[row * w + col] = true;
                queue.push_back((col, row));
            }
        }
    }
    while let Some((c, r)) = queue.pop_front() {
        if (centre(c, r) - goal).norm() <= reach && near(goal, c, r) {
            return true;
        }
        let nbrs = [
            (c.wrapping_sub(1), r),
            (c + 1, r),
            (c, r.wrapping_sub(1)),
            (c, r + 1),
        ];
        for (nc, nr) in nbrs {
            if nc < w && nr < h && !seen[nr * w + nc] && ok(nc, nr) {
                seen[nr * w + nc] = true;
                queue.push_back((nc, nr));
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::collision::distance_transform;

    /// [`solvable_on`] with the map's own checker and distance transform.
    fn solvable(map: &GridMap, start: Vec2, goal: Vec2, radius: f64) -> bool {
        let field = distance_transform(map.width(), map.height(), map.occupancy());
        solvable_on(
            map,
            &CollisionChecker::new(map),
            &field,
            start,
            goal,
            radius,
        )
    }

    #[test]
    fn generated_maps_are_seeded_and_solvable() {
        let p = MapGenParams {
            width: 300,
            height: 200,
            seed: 4,
            ..Default::default()
        };
        let a = generate_map(&p).unwrap();
        let b = generate_map(&p).unwrap();
        assert_eq!(a.map, b.map);
        assert!(a.map.occupied_count() > 0);
        assert!(solvable(
            &a.map,
            a.map.start.unwrap(),
            a.map.goal.unwrap(),
            p.radius
        ));
        let c = generate_map(&MapGenParams { seed: 5, ..p }).unwrap();
        assert_ne!(a.map, c.map);
    }

    #[test]
    fn flood_fill_sees_walls() {
        let mut occ = vec![false; 100 * 100];
        for r in 0..100 {
            occ[r * 100 + 50] = true;
        }
        let m = GridMap::new(100, 100, 1.0, [0.0, 0.0], occ).unwrap();
        assert!(!solvable(&m, v2(10.0, 50.0), v2(90.0, 50.0), 2.0));
        assert!(solvable(&m, v2(10.0, 50.0), v2(10.0, 80.0), 2.0));
    }
}
