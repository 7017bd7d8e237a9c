//! The up-front radius check: a best-first flood over coarse cells whose centres keep
//! the body clear with room to spare, from the start toward the goal, stopping as soon
//! as it connects. It asks the collision checker about the cells it visits only (no
//! distance transform), so on a map where the body fits it costs a few hundred disc
//! queries; only when it does not connect does the planner pay for the full flood fill
//! of [`super::ClearanceField::radius_reach`].

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::collision::CollisionChecker;
use crate::geom::{Vec2, v2};
use crate::map::GridMap;

/// Most coarse cells one check tests before it gives up (the full flood fill answers
/// then).
pub const QUICK_REACH_BUDGET: usize = 20_000;
/// Most coarse cells of one check's grid; larger maps get larger cells.
const MAX_CELLS: usize = 4_000_000;

/// Cell state: not looked at yet.
const UNKNOWN: u8 = 0;
/// Cell state: its centre's disc is blocked.
const BLOCKED: u8 = 1;
/// Cell state: free, waiting in the heap.
const OPEN: u8 = 2;
/// Cell state: free and expanded.
const CLOSED: u8 = 3;

/// The coarse grid of one check: square cells of side `s` over the map's bounds,
/// indexed row by row.
struct Cells {
    lo: Vec2,
    s: f64,
    nx: usize,
    ny: usize,
}

impl Cells {
    /// Cells of side `side`, at least two map cells, and coarser if the map would need
    /// more than `MAX_CELLS` of them.
    fn new(map: &GridMap, side: f64) -> Self {
        let (lo, hi) = map.bounds();
        let size = hi - lo;
        let s = side
            .max(2.0 * map.resolution())
            .max((size.x * size.y / MAX_CELLS as f64).sqrt());
        let nx = ((size.x / s).ceil() as usize).max(1);
        let ny = ((size.y / s).ceil() as usize).max(1);
        Cells { lo, s, nx, ny }
    }

    fn len(&self) -> usize {
        self.nx * self.ny
    }

    fn centre(&self, i: usize) -> Vec2 {
        v2(
            self.lo.x + (i % self.nx) as f64 * self.s + 0.5 * self.s,
            self.lo.y + (i / self.nx) as f64 * self.s + 0.5 * self.s,
        )
    }

    /// Column and row of the cell holding `p` (clamped into the grid).
    fn xy(&self, p: Vec2) -> (usize, usize) {
        let (ix, iy) = (
            ((p.x - self.lo.x) / self.s) as usize,
            ((p.y - self.lo.y) / self.s) as usize,
        );
        (ix.min(self.nx - 1), iy.min(self.ny - 1))
    }

    /// Index of the cell holding `p`.
    fn index(&self, p: Vec2) -> usize {
        let (ix, iy) = self.xy(p);
        iy * self.nx + ix
    }

    /// Cell `i` and its 8 neighbours inside the grid, row by row.
    fn around(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (ix, iy) = (i % self.nx, i / self.nx);
        (iy.saturating_sub(1)..(iy + 2).min(self.ny)).flat_map(move |jy| {
            (ix.saturating_sub(1)..(ix + 2).min(self.nx)).map(move |jx| jy * self.nx + jx)
        })
    }
}

/// Best-first order: the distance to the goal, as ordered bits.
fn key(goal: Vec2, p: Vec2) -> u32 {
    ((goal - p).norm() as f32).to_bits()
}

/// Whether a body of radius `r` can certainly move from `start` to `goal` (both
/// valid body positions). A sufficient test: it walks cells of side `s` whose centre
/// keeps clearance `r + s·√2/2` (so every point within half a diagonal of a centre is a
/// valid body position, and so is every point of the segment between two
/// 8-neighbouring centres), from the cells the start sees along a free segment to a
/// cell that sees the goal. `false` means only that it did not connect within
/// [`QUICK_REACH_BUDGET`] cells.
pub fn radius_connected(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    r: f64,
) -> bool {
    radius_connected_with(map, checker, start, goal, r, 0.5, QUICK_REACH_BUDGET)
}

/// [`radius_connected`] with cells of side `share·r` (at least two map cells) and a
/// budget of `budget` tested cells.
pub fn radius_connected_with(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    r: f64,
    share: f64,
    budget: usize,
) -> bool {
    if checker.segment_free(start, goal, r) {
        return true;
    }
    let cells = Cells::new(map, share * r);
    let (s, nx, ny) = (cells.s, cells.nx, cells.ny);
    let need = r + s * std::f64::consts::FRAC_1_SQRT_2;
    let centre = |i: usize| cells.centre(i);
    let key = |p: Vec2| key(goal, p);
    let mut state = vec![UNKNOWN; cells.len()];
    let mut heap: BinaryHeap<Reverse<(u32, u32)>> = BinaryHeap::new();
    let mut tested = 0usize;
    let test = |i: usize, state: &mut [u8], tested: &mut usize| -> bool {
        *tested += 1;
        let free = checker.point_free(centre(i), need);
        state[i] = if free { OPEN } else { BLOCKED };
        free
    };
    // Start and goal may sit closer to a wall than the cells' centres may: they join
    // cells up to `reach` away along free segments.
    let reach = r + 2.0 * s;
    let k = (reach / s).ceil() as usize;
    let (sx, sy) = cells.xy(start);
    for iy in sy.saturating_sub(k)..(sy + k + 1).min(ny) {
        for ix in sx.saturating_sub(k)..(sx + k + 1).min(nx) {
            let i = iy * nx + ix;
            let c = centre(i);
            if (c - start).norm() > reach {
                continue;
            }
            if test(i, &mut state, &mut tested) && checker.segment_free(start, c, r) {
                heap.push(Reverse((key(c), i as u32)));
            } else {
                state[i] = BLOCKED;
            }
        }
    }
    while let Some(Reverse((_, i))) = heap.pop() {
        let i = i as usize;
        if state[i] == CLOSED {
            continue;
        }
        state[i] = CLOSED;
        let c = centre(i);
        if (goal - c).norm() <= reach && checker.segment_free(c, goal, r) {
            return true;
        }
        for j in cells.around(i) {
            if state[j] == UNKNOWN {
                if tested >= budget {
                    return false;
                }
                if test(j, &mut state, &mut tested) {
                    heap.push(Reverse((key(centre(j)), j as u32)));
                }
            }
        }
    }
    false
}

/// What [`radius_blocked`] found.
#[derive(Debug, Clone, PartialEq)]
pub enum QuickBlock {
    /// The flood reached the goal's cell: the body may fit (not proved).
    Open,
    /// Every cell the body might occupy from the start was expanded without reaching
    /// the goal: no body of the radius gets there. `nearest` is the expanded cell
    /// centre nearest the goal.
    Blocked {
        /// Where the start's free space comes closest to the goal.
        nearest: Vec2,
        /// Its distance from the goal (mm).
        distance: f64,
    },
    /// Gave up after [`QUICK_REACH_BUDGET`] cells (or the cells are too coarse for the
    /// radius to say anything).
    Unknown,
}

/// The necessary side of [`radius_connected`]: a best-first flood from the start's
/// cell toward the goal's over cells of side `r/4` that may hold a valid body position
/// (the centre keeps clearance `r − s·√2/2`: clearance is 1-Lipschitz, so a cell whose
/// centre keeps less has no point keeping `r`). A body moving from start to goal passes
/// through an 8-connected chain of such cells, so if the flood runs out first, the goal
/// is unreachable; on maps where it is not, the flood usually reaches the goal after a
/// few hundred cells.
pub fn radius_blocked(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    r: f64,
) -> QuickBlock {
    let cells = Cells::new(map, 0.25 * r);
    let need = r - cells.s * std::f64::consts::FRAC_1_SQRT_2;
    if need <= 0.0 {
        return QuickBlock::Unknown;
    }
    let centre = |i: usize| cells.centre(i);
    let key = |p: Vec2| key(goal, p);
    let (first, last) = (cells.index(start), cells.index(goal));
    let mut state = vec![UNKNOWN; cells.len()];
    let mut heap: BinaryHeap<Reverse<(u32, u32)>> = BinaryHeap::new();
    // The start's cell holds the start, a valid position.
    state[first] = OPEN;
    heap.push(Reverse((key(centre(first)), first as u32)));
    let mut tested = 0usize;
    let mut nearest = (f64::INFINITY, start);
    while let Some(Reverse((_, i))) = heap.pop() {
        let i = i as usize;
        if i == last {
            return QuickBlock::Open;
        }
        let c = centre(i);
        let d = (goal - c).norm();
        if d < nearest.0 {
            nearest = (d, c);
        }
        state[i] = CLOSED;
        for j in cells.around(i) {
            if state[j] != UNKNOWN {
                continue;
            }
            if tested >= QUICK_REACH_BUDGET {
                return QuickBlock::Unknown;
            }
            tested += 1;
            // The goal's cell holds the goal, a valid position.
            if j == last || checker.point_free(centre(j), need) {
                state[j] = OPEN;
                heap.push(Reverse((key(centre(j)), j as u32)));
            } else {
                state[j] = BLOCKED;
            }
        }
    }
    QuickBlock::Blocked {
        nearest: nearest.1,
        distance: nearest.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 300 × 200 mm with a wall at x ∈ [140, 160) and one gap of `gap` mm.
    fn wall(gap: usize) -> GridMap {
        let (w, h) = (300usize, 200usize);
        let mut occ = vec![false; w * h];
        for row in 0..h {
            let y = h - 1 - row;
            if (90..90 + gap).contains(&y) {
                continue;
            }
            for x in 140..160 {
                occ[row * w + x] = true;
            }
        }
        GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
    }

    #[test]
    fn a_wide_gap_connects_and_a_closed_wall_does_not() {
        let (s, g) = (v2(40.0, 100.0), v2(260.0, 100.0));
        let open = wall(40);
        assert!(radius_connected(
            &open,
            &CollisionChecker::new(&open),
            s,
            g,
            10.0
        ));
        // 18 mm is too narrow for a 10 mm body: the (sufficient) check must not pass.
        let shut = wall(18);
        assert!(!radius_connected(
            &shut,
            &CollisionChecker::new(&shut),
            s,
            g,
            10.0
        ));
    }

    #[test]
    fn the_necessary_flood_proves_a_narrow_gap_closed_and_leaves_a_wide_one_open() {
        let (s, g) = (v2(40.0, 100.0), v2(260.0, 100.0));
        let open = wall(40);
        let c = CollisionChecker::new(&open);
        assert_eq!(radius_blocked(&open, &c, s, g, 10.0), QuickBlock::Open);
        // 15 mm: a 10 mm body cannot pass; the flood stays left of the wall.
        let shut = wall(15);
        let c = CollisionChecker::new(&shut);
        match radius_blocked(&shut, &c, s, g, 10.0) {
            QuickBlock::Blocked { nearest, .. } => assert!(nearest.x < 140.0, "{nearest:?}"),
            other => panic!("{other:?}"),
        }
        // A 7.4 mm body passes, so the flood must not call it blocked.
        assert_eq!(radius_blocked(&shut, &c, s, g, 7.4), QuickBlock::Open);
        // 18 mm is too narrow for 10 mm too, but within the flood's slack: only the
        // full fill after a stall proves it.
        let near = wall(18);
        let c = CollisionChecker::new(&near);
        assert_eq!(radius_blocked(&near, &c, s, g, 10.0), QuickBlock::Open);
    }

    #[test]
    fn the_budget_only_makes_it_give_up() {
        let m = wall(40);
        let c = CollisionChecker::new(&m);
        let (s, g) = (v2(40.0, 20.0), v2(260.0, 180.0));
        assert!(radius_connected_with(&m, &c, s, g, 10.0, 0.5, 100_000));
        assert!(!radius_connected_with(&m, &c, s, g, 10.0, 0.5, 10));
    }
}
