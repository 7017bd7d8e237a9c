//! Clearance bounds from the grid's distance transform, and the body-radius flood fill
//! that proves a goal unreachable before (or instead of) more sampling.

use std::sync::{Arc, OnceLock};

use crate::collision::distance_transform;
use crate::geom::{Vec2, v2};
use crate::map::GridMap;

/// Most samples [`ClearanceField::segment_blocked`] reads along one segment.
pub const BLOCKED_SAMPLES: usize = 16;

/// Lower and upper bounds on the clearance (distance to the nearest obstacle or the map
/// border, the walls [`crate::collision::CollisionChecker`] sees) anywhere on a map.
pub struct ClearanceField<'a> {
    map: &'a GridMap,
    /// Distance (cells) from each cell's centre to the nearest occupied cell's centre.
    field: Arc<Vec<f32>>,
}

/// A map's distance transform for [`ClearanceField`]s, computed on first use and then
/// shared (the planner's checks and lattices on one map, in one run or several, need
/// the same one). It belongs to the map it was first used with.
#[derive(Debug, Default)]
pub struct Distances {
    cell: OnceLock<Arc<Vec<f32>>>,
}

impl Distances {
    /// None computed yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The clearance field of `map` (the map these distances belong to), computing
    /// the distance transform on the first call.
    pub fn field<'a>(&self, map: &'a GridMap) -> ClearanceField<'a> {
        ClearanceField {
            map,
            field: Arc::clone(self.transform(map)),
        }
    }

    /// The distance transform of `map` (cells, from each cell's centre to the nearest
    /// occupied cell's centre, row-major), computed on the first call.
    pub(crate) fn transform(&self, map: &GridMap) -> &Arc<Vec<f32>> {
        self.cell.get_or_init(|| {
            Arc::new(distance_transform(
                map.width(),
                map.height(),
                map.occupancy(),
            ))
        })
    }
}

/// What the body-radius flood fill found.
#[derive(Debug, Clone, PartialEq)]
pub enum RadiusReach {
    /// Start and goal may be joined (the fill is a necessary test only).
    Reachable,
    /// No body of this radius can get from start to goal. `nearest` is the centre of the
    /// cell, among those the body might occupy from the start, that lies nearest the
    /// goal.
    Unreachable {
        /// Where the start's free space comes closest to the goal.
        nearest: Vec2,
        /// Its distance from the goal (mm).
        distance: f64,
    },
}

impl<'a> ClearanceField<'a> {
    /// The distance transform of `map` (about 30 ms for a million cells).
    pub fn new(map: &'a GridMap) -> Self {
        Distances::new().field(map)
    }

    fn border(&self, p: Vec2) -> f64 {
        let (lo, hi) = self.map.bounds();
        (p.x - lo.x).min(hi.x - p.x).min(p.y - lo.y).min(hi.y - p.y)
    }

    fn centre(&self, col: usize, row: usize) -> Vec2 {
        let (min, max) = self.map.cell_rect(col, row);
        (min + max) * 0.5
    }

    /// A lower bound on the clearance at `p` (−∞ outside the map): within `√2·res` of
    /// the truth, since `p` is within half a diagonal of its cell's centre and every
    /// obstacle cell within half a diagonal of its own.
    #[inline]
    pub fn lower(&self, p: Vec2) -> f64 {
        let Some((c, r)) = self.map.cell_of(p) else {
            return f64::NEG_INFINITY;
        };
        let res = self.map.resolution();
        let d = self.field[r * self.map.width() + c] as f64;
        ((d - std::f64::consts::SQRT_2) * res).min(self.border(p))
    }

    /// An upper bound on the clearance of every point in cell (`col`, `row`).
    #[cfg(test)]
    fn cell_upper(&self, col: usize, row: usize) -> f64 {
        let res = self.map.resolution();
        let d = self.field[row * self.map.width() + col] as f64;
        let half_diag = 0.5 * std::f64::consts::SQRT_2;
        ((d + half_diag) * res).min(self.border(self.centre(col, row)) + 0.5 * res)
    }

    /// Whether every point of segment `a`–`b` keeps clearance `r` by the lower bound
    /// (conservative: "free" is never wrong; a segment within about `1.5·res` of the
    /// limit may be called blocked). Uses that clearance is 1-Lipschitz.
    pub fn segment_clear(&self, a: Vec2, b: Vec2, r: f64) -> bool {
        let len = (b - a).norm();
        let m = (a + b) * 0.5;
        let c = self.lower(m);
        if c > r + 0.5 * len {
            return true;
        }
        if c <= r || len <= self.map.resolution() {
            return false;
        }
        self.segment_clear(a, m, r) && self.segment_clear(m, b, r)
    }

    /// Whether some point of segment `a`–`b` surely comes within `r` of an obstacle or
    /// the border (then [`crate::collision::CollisionChecker::segment_free`] on this
    /// map is false): a sample whose cell's upper bound on the clearance is below `r`,
    /// sampling from `a` in steps the lower bound allows (at least two cells, at most
    /// `BLOCKED_SAMPLES` samples). False says nothing (the segment may still be
    /// blocked); true is never wrong, so checking it before the exact test gives the
    /// exact test's answer.
    pub fn segment_blocked(&self, a: Vec2, b: Vec2, r: f64) -> bool {
        let len = (b - a).norm();
        if !len.is_finite() {
            return false;
        }
        let res = self.map.resolution();
        let w = self.map.width();
        // The f32 distances are within 1e-3 cells of the exact ones.
        let up = (0.5 * std::f64::consts::SQRT_2 + 1e-3) * res;
        let down = (std::f64::consts::SQRT_2 + 1e-3) * res;
        let mut t = 0.0;
        for _ in 0..BLOCKED_SAMPLES {
            let p = if len > 0.0 {
                a + (b - a) * (t / len)
            } else {
                a
            };
            let Some((c, row)) = self.map.cell_of(p) else {
                return false;
            };
            let d = self.field[row * w + c] as f64 * res;
            let border = self.border(p);
            if (d + up).min(border) < r - 1e-6 {
                return true;
            }
            if t >= len {
                return false;
            }
            // Within `lower − r` of `p` the clearance stays at least `r`.
            t = (t + ((d - down).min(border) - r).max(2.0 * res)).min(len);
        }
        false
    }

    /// The necessary test: an 8-connected flood fill from the start's cell over the
    /// cells some point of which may keep clearance `r`. If it does not reach the goal's
    /// cell, no disc of radius `r` can move from `start` to `goal`. Start and goal must
    /// lie on the map.
    pub fn radius_reach(&self, start: Vec2, goal: Vec2, r: f64) -> RadiusReach {
        let (w, h) = (self.map.width(), self.map.height());
        let (Some(s), Some(g)) = (self.map.cell_of(start), self.map.cell_of(goal)) else {
            return RadiusReach::Unreachable {
                nearest: start,
                distance: (goal - start).norm(),
            };
        };
        // A cell may hold a point with clearance r only if its distance-transform value
        // reaches r/res − √2/2 and its centre is at least r − res/2 from the border:
        // (k + 1/2)·res ≥ r − res/2 from each side, i.e. k ≥ ⌈r/res⌉ − 1 cells in.
        let res = self.map.resolution();
        let need = (r / res - 0.5 * std::f64::consts::SQRT_2 - 1e-4) as f32;
        let k = ((r / res).ceil() as i64 - 1).max(0) as usize;
        // Occupied cells (distance 0) hold no body position, whatever `need` is (it is
        // negative below a body radius of √2/2 cells).
        let ok = |c: usize, rw: usize| {
            let d = self.field[rw * w + c];
            c >= k && rw >= k && c + k < w && rw + k < h && d > 0.0 && d >= need
        };
        let mut seen = vec![false; w * h];
        let mut stack = vec![(s.0 as u32, s.1 as u32)];
        seen[s.1 * w + s.0] = true;
        let goal_cell = (g.0 as u32, g.1 as u32);
        let mut best = (f64::INFINITY, start);
        while let Some((c, rw)) = stack.pop() {
            if (c, rw) == goal_cell {
                return RadiusReach::Reachable;
            }
            let (c, rw) = (c as usize, rw as usize);
            let p = self.centre(c, rw);
            let d = (p - goal).norm_squared();
            if d < best.0 {
                best = (d, p);
            }
            for nr in rw.saturating_sub(1)..(rw + 2).min(h) {
                for nc in c.saturating_sub(1)..(c + 2).min(w) {
                    let i = nr * w + nc;
                    if !seen[i] && ok(nc, nr) {
                        seen[i] = true;
                        stack.push((nc as u32, nr as u32));
                    }
                }
            }
        }
        RadiusReach::Unreachable {
            nearest: v2(best.1.x, best.1.y),
            distance: best.0.sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::CollisionChecker;
    use crate::rng::Rng64;

    fn wall_map(gap: usize) -> GridMap {
        // 200 × 200 mm, a wall at x ∈ [100, 110) with a gap of `gap` cells at y ∈ [90, 90+gap).
        let mut occ = vec![false; 200 * 200];
        for y in 0..200 {
            if (90..90 + gap).contains(&y) {
                continue;
            }
            for x in 100..110 {
                occ[(199 - y) * 200 + x] = true;
            }
        }
        GridMap::new(200, 200, 1.0, [0.0, 0.0], occ).unwrap()
    }

    #[test]
    fn the_fill_separates_by_gap_width() {
        let (s, g) = (v2(40.0, 100.0), v2(160.0, 100.0));
        // A 20 mm gap passes a 9 mm body, not an 11 mm one.
        let m = wall_map(20);
        let f = ClearanceField::new(&m);
        assert_eq!(f.radius_reach(s, g, 9.0), RadiusReach::Reachable);
        match f.radius_reach(s, g, 11.0) {
            RadiusReach::Unreachable { nearest, .. } => assert!(nearest.x < 100.0),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_wall_one_cell_thick_stops_a_body_thinner_than_a_cell() {
        // 20 mm cells, a wall across the map in column 5; a 5 mm body.
        let mut occ = vec![false; 10 * 10];
        for row in 0..10 {
            occ[row * 10 + 5] = true;
        }
        let m = GridMap::new(10, 10, 20.0, [0.0, 0.0], occ).unwrap();
        let f = ClearanceField::new(&m);
        let (s, g) = (v2(30.0, 100.0), v2(170.0, 100.0));
        assert!(matches!(
            f.radius_reach(s, g, 5.0),
            RadiusReach::Unreachable { .. }
        ));
        assert_eq!(
            f.radius_reach(s, v2(90.0, 150.0), 5.0),
            RadiusReach::Reachable
        );
    }

    #[test]
    fn bounds_bracket_the_exact_clearance() {
        let m = wall_map(20);
        let f = ClearanceField::new(&m);
        let checker = CollisionChecker::new(&m);
        let mut rng = Rng64::new(3);
        for _ in 0..500 {
            let p = v2(rng.range(0.0, 200.0), rng.range(0.0, 200.0));
            let exact = checker.clearance(p, 1e9);
            let lo = f.lower(p);
            assert!(lo <= exact + 1e-9, "{p:?}: lower {lo} > exact {exact}");
            assert!(lo >= exact - 1.5, "{p:?}: lower {lo} ≪ exact {exact}");
            let (c, r) = m.cell_of(p).unwrap();
            assert!(f.cell_upper(c, r) >= exact - 1e-9);
        }
    }

    #[test]
    fn a_segment_shown_blocked_is_never_free() {
        // Random blocks on 2 mm cells; segments of every length, radii 0 to 30 mm, some
        // ending outside the map. `segment_blocked` must never call a free segment
        // blocked, and should see most of the blocked long ones.
        let mut rng = Rng64::new(11);
        let below = |rng: &mut Rng64, n: usize| (rng.next_u64() % n as u64) as usize;
        let (w, h, res) = (150usize, 120usize, 2.0);
        let (mut shown, mut blocked_long) = (0, 0);
        for _ in 0..20 {
            let mut occ = vec![false; w * h];
            for _ in 0..6 {
                let (c0, r0) = (below(&mut rng, w), below(&mut rng, h));
                let (cw, rh) = (1 + below(&mut rng, 30), 1 + below(&mut rng, 30));
                for r in r0..(r0 + rh).min(h) {
                    occ[r * w + c0..r * w + (c0 + cw).min(w)].fill(true);
                }
            }
            let m = GridMap::new(w, h, res, [0.0, 0.0], occ).unwrap();
            let (f, checker) = (ClearanceField::new(&m), CollisionChecker::new(&m));
            for _ in 0..500 {
                let a = v2(rng.range(-5.0, 305.0), rng.range(-5.0, 245.0));
                let b = if below(&mut rng, 4) == 0 {
                    a + v2(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0))
                } else {
                    v2(rng.range(-5.0, 305.0), rng.range(-5.0, 245.0))
                };
                let r = rng.range(0.0, 30.0);
                let free = checker.segment_free(a, b, r);
                if f.segment_blocked(a, b, r) {
                    assert!(!free, "{a:?}-{b:?} r {r}: shown blocked but free");
                    shown += 1;
                }
                if !free && (b - a).norm() > 100.0 {
                    blocked_long += 1;
                }
            }
        }
        assert!(
            shown * 2 > blocked_long,
            "{shown} shown of {blocked_long} long blocked"
        );
    }
}
