//! Exact collision queries against an occupancy grid (SPEC §3).
//!
//! Occupied cells are merged into rectangles held as parry2d [`Cuboid`]s in a parry
//! [`Bvh`]; small queries (a body point's clearance, a short capsule) find their
//! candidate rectangles in a uniform grid of buckets instead, which gives the same
//! rectangles for less work. Point, segment and capsule (segment + body radius) queries are exact with
//! respect to the grid geometry: a shape collides when its closed region touches a closed
//! obstacle cell or leaves the map rectangle. The narrow phase (segment vs. box) is a
//! closed-form test written here, exact up to floating-point rounding.
//!
//! A distance-field fast path was measured and dropped: on the shipped maps the BVH
//! query alone was faster (see BENCHMARKS.md). The distance transform remains for the map
//! generator's solvability check.

mod buckets;
mod distance_grid;
mod edt;
mod islands;
mod rects;

pub use distance_grid::DistanceGrid;
pub use edt::distance_transform;
pub use rects::{CellRect, merge_cells};

use std::sync::OnceLock;

use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Vector;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry2d_f64::shape::Cuboid;

use crate::geom::{Vec2, point_segment_dist2, v2};
use crate::map::GridMap;
use buckets::Buckets;

/// One obstacle rectangle: a parry cuboid and its centre.
#[derive(Debug, Clone)]
struct Obstacle {
    centre: Vec2,
    shape: Cuboid,
}

/// Collision checker for one map; cheap to share between threads (`Sync`).
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    lo: Vec2,
    hi: Vec2,
    obstacles: Vec<Obstacle>,
    bvh: Bvh,
    /// The broad phase of small queries (the BVH's of the rest).
    buckets: Buckets,
    /// The map's cells: width, height, resolution (mm).
    cells: (usize, usize, f64),
    /// The sampled clearance, built on first use.
    grid: OnceLock<DistanceGrid>,
    /// For each obstacle, whether it is part of an island, and whether any is
    /// (`islands.rs`), on first use.
    islands: OnceLock<(Vec<bool>, bool)>,
}

/// `cells` (rows of `width`) with the order of its rows reversed: a map's cells (top row
/// first) in a grid's order (bottom row first), or back.
pub(crate) fn rows_turned<T: Copy>(cells: &[T], width: usize) -> Vec<T> {
    cells
        .chunks(width.max(1))
        .rev()
        .flatten()
        .copied()
        .collect()
}

impl CollisionChecker {
    /// Indexes `map`: merges cells into rectangles, builds the BVH.
    pub fn new(map: &GridMap) -> Self {
        let rects = merge_cells(map);
        let (lo, hi) = map.bounds();
        let obstacles: Vec<Obstacle> = rects
            .iter()
            .map(|q| {
                let (min, _) = map.cell_rect(q.c0, q.r1 - 1);
                let (_, max) = map.cell_rect(q.c1 - 1, q.r0);
                let half = (max - min) * 0.5;
                Obstacle {
                    centre: min + half,
                    shape: Cuboid::new(Vector::new(half.x, half.y)),
                }
            })
            .collect();
        let aabbs: Vec<Aabb> = obstacles
            .iter()
            .map(|o| {
                let h = o.shape.half_extents;
                Aabb::new(
                    Vector::new(o.centre.x - h.x, o.centre.y - h.y),
                    Vector::new(o.centre.x + h.x, o.centre.y + h.y),
                )
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &aabbs);
        let boxes: Vec<(Vec2, Vec2)> = aabbs
            .iter()
            .map(|b| (v2(b.mins.x, b.mins.y), v2(b.maxs.x, b.maxs.y)))
            .collect();
        let buckets = Buckets::new(lo, hi, map.resolution(), &boxes);
        CollisionChecker {
            lo,
            hi,
            obstacles,
            bvh,
            buckets,
            cells: (map.width(), map.height(), map.resolution()),
            grid: OnceLock::new(),
            islands: OnceLock::new(),
        }
    }

    /// The map's sampled signed clearance ([`DistanceGrid`]), built from the obstacle
    /// rectangles on the first call (two distance transforms over the map's cells) and
    /// kept for later calls (a clone made afterwards carries a copy).
    pub fn distance_grid(&self) -> &DistanceGrid {
        self.grid.get_or_init(|| self.build_distance_grid())
    }

    /// The [`DistanceGrid`] if an earlier call of [`CollisionChecker::distance_grid`]
    /// built it (never builds it).
    pub fn built_distance_grid(&self) -> Option<&DistanceGrid> {
        self.grid.get()
    }

    /// The distance transform of `map` ([`distance_transform`] of its occupancy, top
    /// row first) and, if not built yet, the checker's [`DistanceGrid`], built at the
    /// same time: where the checker's obstacles are `map`'s cells, the grid's outside
    /// transform is that one with its rows in the grid's order (the transform of a
    /// grid upside down is the transform upside down, exactly: integer distances), so
    /// two transforms run instead of three, with the same values.
    pub(crate) fn transform_with_grid(&self, map: &GridMap) -> Vec<f32> {
        let (w, h) = (map.width(), map.height());
        let fits = self.grid.get().is_none()
            && (w, h, map.resolution()) == self.cells
            && map.bounds().0 == self.lo;
        let occupied = fits.then(|| self.grid_occupancy());
        let Some(occupied) = occupied.filter(|o| rows_turned(map.occupancy(), w) == *o) else {
            let (edt, _) = rayon::join(
                || distance_transform(w, h, map.occupancy()),
                || self.distance_grid(),
            );
            return edt;
        };
        let (edt, inside) = rayon::join(
            || distance_transform(w, h, map.occupancy()),
            || distance_grid::inside_transform(w, h, &occupied),
        );
        let outside = rows_turned(&edt, w);
        let (res, lo) = (self.cells.2, self.lo);
        let grid = DistanceGrid::from_transforms(w, h, res, lo, &occupied, &outside, &inside);
        // Another thread may have built it meanwhile: the same values either way.
        let _ = self.grid.set(grid);
        edt
    }

    /// The obstacle cells of the checker's rectangles, bottom row first (the grid's
    /// order; a map's cells are top row first).
    fn grid_occupancy(&self) -> Vec<bool> {
        let (w, h, res) = self.cells;
        let mut occupied = vec![false; w * h];
        let cell = |v: f64, lo: f64, n: usize| (((v - lo) / res).round().max(0.0) as usize).min(n);
        for (min, max) in self.rectangles() {
            let (c0, c1) = (cell(min.x, self.lo.x, w), cell(max.x, self.lo.x, w));
            let (r0, r1) = (cell(min.y, self.lo.y, h), cell(max.y, self.lo.y, h));
            for r in r0..r1 {
                occupied[r * w + c0..r * w + c1].fill(true);
            }
        }
        occupied
    }

    fn build_distance_grid(&self) -> DistanceGrid {
        let (w, h, res) = self.cells;
        DistanceGrid::new(w, h, res, self.lo, &self.grid_occupancy())
    }

    /// Number of obstacle rectangles.
    pub fn obstacle_count(&self) -> usize {
        self.obstacles.len()
    }

    /// The obstacle rectangles as `(min, max)` world corners.
    pub fn rectangles(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        (0..self.obstacles.len()).map(|i| self.bounds(i))
    }

    /// Whether the capsule of radius `r` around `p` (a disc) is free and inside the map.
    pub fn point_free(&self, p: Vec2, r: f64) -> bool {
        self.segment_free(p, p, r)
    }

    /// Whether the capsule around segment `ab` with radius `r` touches no obstacle and
    /// stays inside the map. `r = 0` checks the bare segment.
    pub fn segment_free(&self, a: Vec2, b: Vec2, r: f64) -> bool {
        if !(a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite() && r >= 0.0) {
            return false;
        }
        // The map is convex: the capsule is inside iff both end discs are.
        if !self.disc_inside(a, r) || !self.disc_inside(b, r) {
            return false;
        }
        self.bvh_clear(a, b, r)
    }

    fn bvh_clear(&self, a: Vec2, b: Vec2, r: f64) -> bool {
        let min = v2(a.x.min(b.x) - r, a.y.min(b.y) - r);
        let max = v2(a.x.max(b.x) + r, a.y.max(b.y) + r);
        let r2 = r * r;
        self.near(min, max, |lo, hi| segment_box_dist2(a, b, lo, hi) > r2)
    }

    /// Obstacle `i`'s corners.
    #[inline]
    fn bounds(&self, i: usize) -> (Vec2, Vec2) {
        let o = &self.obstacles[i];
        let h = v2(o.shape.half_extents.x, o.shape.half_extents.y);
        (o.centre - h, o.centre + h)
    }

    /// The broad phase of every query: calls `f(lo, hi)` with the corners of each
    /// obstacle that meets the closed box `[min, max]` (the buckets' candidates for a
    /// small box, else the BVH's; the same obstacles either way) until it returns
    /// false; returns false if it did.
    #[inline]
    fn near(&self, min: Vec2, max: Vec2, mut f: impl FnMut(Vec2, Vec2) -> bool) -> bool {
        self.near_index(min, max, |i| {
            let (lo, hi) = self.bounds(i);
            !meets(lo, hi, min, max) || f(lo, hi)
        })
    }

    /// [`CollisionChecker::near`]'s candidates by index: calls `f(i)` for each obstacle
    /// the buckets (or the BVH) list for the box `[min, max]`, which includes every
    /// obstacle meeting it, until `f` returns false; returns false if it did.
    #[inline]
    fn near_index(&self, min: Vec2, max: Vec2, mut each: impl FnMut(usize) -> bool) -> bool {
        if let Some(all) = self.buckets.visit(min, max, &mut each) {
            return all;
        }
        let query = Aabb::new(Vector::new(min.x, min.y), Vector::new(max.x, max.y));
        self.bvh
            .intersect_aabb(&query)
            .all(|leaf| each(leaf as usize))
    }

    /// The smallest `dist2` over the obstacles that meet the closed box `[min, max]`,
    /// and `start`.
    #[inline]
    fn least(&self, min: Vec2, max: Vec2, start: f64, dist2: impl Fn(Vec2, Vec2) -> f64) -> f64 {
        let mut best2 = start;
        self.near(min, max, |lo, hi| {
            best2 = best2.min(dist2(lo, hi));
            true
        });
        best2
    }

    /// Exact distance from `p` to the nearest obstacle rectangle, searching up to `max`
    /// (returns `max` if nothing is closer). Ignores the map border.
    pub fn obstacle_distance(&self, p: Vec2, max: f64) -> f64 {
        let (min, max2) = (v2(p.x - max, p.y - max), v2(p.x + max, p.y + max));
        self.least(min, max2, max * max, |lo, hi| point_box_dist2(p, lo, hi))
            .sqrt()
    }

    /// Signed clearance of segment `ab`: the exact distance from the segment to the
    /// nearest obstacle rectangle (0 if it meets one), or its distance to the map border
    /// if that is smaller (negative where the segment leaves the map), searching up to
    /// `max` (returns `max` if nothing is closer). A capsule of radius `r` around `ab`
    /// penetrates obstacles or the border by `r − segment_clearance(a, b, r)` when that
    /// is positive.
    ///
    /// ```
    /// use crrt_core::collision::CollisionChecker;
    /// use crrt_core::geom::v2;
    /// use crrt_core::map::GridMap;
    /// let mut cells = vec![false; 100];
    /// cells[5 * 10 + 5] = true; // the cell x ∈ [5, 6), y ∈ [4, 5)
    /// let c = CollisionChecker::new(&GridMap::new(10, 10, 1.0, [0.0, 0.0], cells).unwrap());
    /// assert_eq!(c.segment_clearance(v2(3.0, 2.0), v2(3.0, 7.0), 9.0), 2.0);
    /// assert_eq!(c.segment_clearance(v2(3.0, 4.5), v2(8.0, 4.5), 9.0), 0.0);
    /// assert_eq!(c.segment_clearance(v2(-1.0, 8.0), v2(3.0, 8.0), 9.0), -1.0);
    /// assert_eq!(c.segment_clearance(v2(2.0, 8.0), v2(3.0, 8.0), 0.5), 0.5);
    /// ```
    pub fn segment_clearance(&self, a: Vec2, b: Vec2, max: f64) -> f64 {
        // The distance to each side of the map is linear along the segment: its
        // smallest value is at an endpoint.
        let border = |p: Vec2| {
            (p.x - self.lo.x)
                .min(self.hi.x - p.x)
                .min(p.y - self.lo.y)
                .min(self.hi.y - p.y)
        };
        let max = max.min(border(a)).min(border(b));
        if max <= 0.0 || max.is_nan() {
            return if max.is_nan() { f64::NEG_INFINITY } else { max };
        }
        let min = v2(a.x.min(b.x) - max, a.y.min(b.y) - max);
        let top = v2(a.x.max(b.x) + max, a.y.max(b.y) + max);
        self.least(min, top, max * max, |lo, hi| {
            segment_box_dist2(a, b, lo, hi)
        })
        .sqrt()
    }

    /// Exact distance from `p` to the nearest obstacle rectangle or the map border,
    /// searching up to `max` (returns `max` if nothing is closer; 0 outside the map).
    ///
    /// ```
    /// use crrt_core::collision::CollisionChecker;
    /// use crrt_core::geom::v2;
    /// use crrt_core::map::GridMap;
    /// let mut cells = vec![false; 100];
    /// cells[5 * 10 + 5] = true; // the cell x ∈ [5, 6), y ∈ [4, 5)
    /// let c = CollisionChecker::new(&GridMap::new(10, 10, 1.0, [0.0, 0.0], cells).unwrap());
    /// assert_eq!(c.clearance(v2(2.0, 4.5), 9.0), 2.0); // the border at x = 0
    /// assert_eq!(c.clearance(v2(4.0, 4.5), 9.0), 1.0); // the cell's left side
    /// assert_eq!(c.clearance(v2(5.5, 4.5), 9.0), 0.0);
    /// assert_eq!(c.clearance(v2(5.5, 4.5 + 2.0), 0.5), 0.5);
    /// ```
    pub fn clearance(&self, p: Vec2, max: f64) -> f64 {
        let border = (p.x - self.lo.x)
            .min(self.hi.x - p.x)
            .min(p.y - self.lo.y)
            .min(self.hi.y - p.y)
            .max(0.0);
        let max = max.min(border);
        if max <= 0.0 {
            return 0.0;
        }
        self.obstacle_distance(p, max)
    }

    /// [`CollisionChecker::clearance`] (the same value, bit for bit) and its gradient
    /// in `p`: the unit vector from the nearest obstacle point, or the inward normal of
    /// the nearest side of the map, to `p`; zero where the clearance is 0 (inside an
    /// obstacle or outside the map) or `max` (nothing closer). Where two are nearest
    /// the gradient is one of theirs (a one-sided derivative).
    ///
    /// ```
    /// use crrt_core::collision::CollisionChecker;
    /// use crrt_core::geom::v2;
    /// use crrt_core::map::GridMap;
    /// let mut cells = vec![false; 100];
    /// cells[5 * 10 + 5] = true; // the cell x ∈ [5, 6), y ∈ [4, 5)
    /// let c = CollisionChecker::new(&GridMap::new(10, 10, 1.0, [0.0, 0.0], cells).unwrap());
    /// assert_eq!(c.clearance_gradient(v2(2.0, 4.5), 9.0), (2.0, v2(1.0, 0.0)));
    /// assert_eq!(c.clearance_gradient(v2(4.0, 4.5), 9.0), (1.0, v2(-1.0, 0.0)));
    /// assert_eq!(c.clearance_gradient(v2(5.5, 4.5), 9.0), (0.0, v2(0.0, 0.0)));
    /// assert_eq!(c.clearance_gradient(v2(5.5, 7.5), 0.5), (0.5, v2(0.0, 0.0)));
    /// ```
    pub fn clearance_gradient(&self, p: Vec2, max: f64) -> (f64, Vec2) {
        let sides = [
            (p.x - self.lo.x, v2(1.0, 0.0)),
            (self.hi.x - p.x, v2(-1.0, 0.0)),
            (p.y - self.lo.y, v2(0.0, 1.0)),
            (self.hi.y - p.y, v2(0.0, -1.0)),
        ];
        // The nearest side; the fold's minimum is `clearance`'s border distance.
        let (border, normal) = sides[1..]
            .iter()
            .fold(sides[0], |a, &b| if b.0 < a.0 { b } else { a });
        let border = border.max(0.0);
        let limit = max.min(border);
        if limit <= 0.0 {
            return (0.0, Vec2::zeros());
        }
        let (min, top) = (v2(p.x - limit, p.y - limit), v2(p.x + limit, p.y + limit));
        let mut best2 = limit * limit;
        let mut nearest = None;
        self.near(min, top, |lo, hi| {
            let d2 = point_box_dist2(p, lo, hi);
            if d2 < best2 {
                best2 = d2;
                nearest = Some((lo, hi));
            }
            true
        });
        let d = best2.sqrt();
        let dir = match nearest {
            Some(_) if d == 0.0 => Vec2::zeros(),
            Some((lo, hi)) => (p - v2(p.x.clamp(lo.x, hi.x), p.y.clamp(lo.y, hi.y))) / d,
            None if border < max => normal,
            None => Vec2::zeros(),
        };
        (d, dir)
    }

    fn disc_inside(&self, p: Vec2, r: f64) -> bool {
        p.x - r >= self.lo.x && p.x + r <= self.hi.x && p.y - r >= self.lo.y && p.y + r <= self.hi.y
    }
}

/// Exact squared distance between segment `ab` and the closed box `[lo, hi]`
/// (0 if they intersect).
pub fn segment_box_dist2(a: Vec2, b: Vec2, lo: Vec2, hi: Vec2) -> f64 {
    if segment_hits_box(a, b, lo, hi) {
        return 0.0;
    }
    // Disjoint: the closest pair involves an endpoint of the segment or a box corner.
    let mut best = point_box_dist2(a, lo, hi).min(point_box_dist2(b, lo, hi));
    for c in [lo, v2(hi.x, lo.y), hi, v2(lo.x, hi.y)] {
        best = best.min(point_segment_dist2(c, a, b));
    }
    best
}

/// Whether the closed boxes `[lo, hi]` and `[min, max]` meet: the BVH's own test of a
/// leaf, so the buckets' candidates it passes are the BVH's.
#[inline(always)]
fn meets(lo: Vec2, hi: Vec2, min: Vec2, max: Vec2) -> bool {
    lo.x <= max.x && min.x <= hi.x && lo.y <= max.y && min.y <= hi.y
}

/// Exact squared distance between point `p` and the closed box `[lo, hi]` (0 inside):
/// [`segment_box_dist2`] of the segment from `p` to `p`, bit for bit.
#[inline]
pub fn point_box_dist2(p: Vec2, lo: Vec2, hi: Vec2) -> f64 {
    let dx = (lo.x - p.x).max(0.0).max(p.x - hi.x);
    let dy = (lo.y - p.y).max(0.0).max(p.y - hi.y);
    dx * dx + dy * dy
}

/// Liang–Barsky clip: whether segment `ab` meets the closed box.
fn segment_hits_box(a: Vec2, b: Vec2, lo: Vec2, hi: Vec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall_map() -> GridMap {
        // 20x20, a one-cell vertical wall at column 10.
        let mut occ = vec![false; 400];
        for r in 0..20 {
            occ[r * 20 + 10] = true;
        }
        GridMap::new(20, 20, 1.0, [0.0, 0.0], occ).unwrap()
    }

    #[test]
    fn one_cell_wall_blocks_segments() {
        let c = CollisionChecker::new(&wall_map());
        assert_eq!(c.obstacle_count(), 1);
        assert!(!c.segment_free(v2(2.0, 2.0), v2(18.0, 17.0), 0.0));
        assert!(c.segment_free(v2(2.0, 2.0), v2(9.0, 17.0), 0.0));
        // radius reaches the wall at x = 10
        assert!(!c.segment_free(v2(5.0, 2.0), v2(5.0, 17.0), 5.0));
        assert!(c.segment_free(v2(5.0, 5.0), v2(5.0, 15.0), 4.9));
    }

    #[test]
    fn leaving_the_map_collides() {
        let c = CollisionChecker::new(
            &GridMap::new(10, 10, 1.0, [0.0, 0.0], vec![false; 100]).unwrap(),
        );
        assert!(!c.segment_free(v2(1.0, 1.0), v2(11.0, 1.0), 0.0));
        assert!(!c.point_free(v2(0.5, 5.0), 1.0));
        assert!(c.point_free(v2(5.0, 5.0), 4.0));
        assert!(!c.point_free(v2(f64::NAN, 5.0), 0.0));
    }

    #[test]
    fn segment_box_distance_cases() {
        let (lo, hi) = (v2(0.0, 0.0), v2(1.0, 1.0));
        assert_eq!(segment_box_dist2(v2(-1.0, 0.5), v2(2.0, 0.5), lo, hi), 0.0);
        assert_eq!(segment_box_dist2(v2(-1.0, 2.0), v2(2.0, 2.0), lo, hi), 1.0);
        assert!((segment_box_dist2(v2(2.0, 1.0), v2(1.0, 2.0), lo, hi) - 0.5).abs() < 1e-12);
        assert_eq!(segment_box_dist2(v2(0.5, 0.5), v2(0.5, 0.5), lo, hi), 0.0);
    }

    #[test]
    fn the_point_box_distance_is_the_degenerate_segments_bit_for_bit() {
        let (lo, hi) = (v2(10.3, -4.1), v2(37.9, 20.6));
        let mut outside = 0;
        for i in 0..=120 {
            for j in 0..=110 {
                let p = v2(-5.0 + i as f64 * 0.4331, -20.0 + j as f64 * 0.5173);
                let want = segment_box_dist2(p, p, lo, hi);
                assert_eq!(
                    point_box_dist2(p, lo, hi).to_bits(),
                    want.to_bits(),
                    "{p:?}"
                );
                outside += usize::from(want > 0.0);
            }
        }
        // Corners' and edges' regions and the inside all sampled.
        assert!(outside > 5000 && outside < 121 * 111 - 1000, "{outside}");
        assert_eq!(point_box_dist2(v2(0.3, 20.6 + 2.0), lo, hi), 100.0 + 4.0);
    }

    /// A 400 × 300 mm map of 1 mm cells: discs, a diagonal staircase and blocks, many
    /// rectangles of every size once merged.
    fn cluttered() -> GridMap {
        let (w, h) = (400, 300);
        let mut map = GridMap::new(w, h, 1.0, [-20.0, 35.0], vec![false; w * h]).unwrap();
        for r in 0..h {
            for c in 0..w {
                let (x, y) = (c as f64 + 0.5, (h - 1 - r) as f64 + 0.5);
                let disc = |cx: f64, cy: f64, rad: f64| (x - cx).hypot(y - cy) < rad;
                let stair = (x - y - 40.0).abs() < 6.0 && x > 150.0 && x < 260.0;
                let block = (300.0..340.0).contains(&x) && (20.0..230.0).contains(&y);
                if disc(80.0, 90.0, 37.0) || disc(220.0, 240.0, 21.5) || stair || block {
                    map.set_occupied(c, r, true);
                }
            }
        }
        map
    }

    #[test]
    fn small_and_wide_queries_find_what_every_rectangle_gives() {
        let checker = CollisionChecker::new(&cluttered());
        let rects: Vec<(Vec2, Vec2)> = checker.rectangles().collect();
        assert!(rects.len() > 100, "{} rectangles", rects.len());
        // Brute force over every rectangle meeting the query box (the BVH's own test).
        let brute = |a: Vec2, b: Vec2, max: f64| -> f64 {
            let (min, top) = (
                v2(a.x.min(b.x) - max, a.y.min(b.y) - max),
                v2(a.x.max(b.x) + max, a.y.max(b.y) + max),
            );
            rects
                .iter()
                .filter(|(lo, hi)| meets(*lo, *hi, min, top))
                .map(|(lo, hi)| segment_box_dist2(a, b, *lo, *hi))
                .fold(max * max, f64::min)
                .sqrt()
        };
        let (mut near, mut wide) = (0, 0);
        for i in 0..70 {
            for j in 0..50 {
                let p = v2(-25.0 + i as f64 * 5.93, 30.0 + j as f64 * 6.17);
                let q = p + v2((i as f64).sin() * 9.0, (j as f64).cos() * 7.0);
                for max in [0.7, 11.0, 60.0] {
                    let want = brute(p, p, max);
                    assert_eq!(
                        checker.obstacle_distance(p, max).to_bits(),
                        want.to_bits(),
                        "{p:?}, {max}"
                    );
                    // The border (x from -20 to 380, y from 35 to 335) caps the search.
                    let border = |u: Vec2| {
                        (u.x + 20.0)
                            .min(380.0 - u.x)
                            .min(u.y - 35.0)
                            .min(335.0 - u.y)
                    };
                    let capped = max.min(border(p)).min(border(q));
                    if capped > 0.0 {
                        let seg = checker.segment_clearance(p, q, max);
                        let want = brute(p, q, capped);
                        assert_eq!(seg.to_bits(), want.to_bits(), "{p:?}-{q:?}, {max}");
                    }
                    near += usize::from(want < max);
                    wide += usize::from(max == 60.0);
                }
                for r in [0.0, 3.0, 10.0, 45.0] {
                    let free = checker.segment_free(p, q, r);
                    let inside = checker.disc_inside(p, r) && checker.disc_inside(q, r);
                    assert_eq!(free, inside && brute(p, q, r + 1.0) > r, "{p:?}-{q:?}, {r}");
                }
            }
        }
        assert!(near > 1000 && wide > 0, "{near} near");
    }

    #[test]
    fn the_clearance_gradient_is_the_clearances_derivative_and_its_value_bit_for_bit() {
        let checker = CollisionChecker::new(&cluttered());
        let (mut smooth, mut border) = (0, 0);
        for i in 0..90 {
            for j in 0..70 {
                let p = v2(-24.0 + i as f64 * 4.51, 31.0 + j as f64 * 4.49);
                for max in [3.0, 25.0, 80.0] {
                    let (d, dir) = checker.clearance_gradient(p, max);
                    assert_eq!(d.to_bits(), checker.clearance(p, max).to_bits(), "{p:?}");
                    if d == 0.0 || d == max {
                        assert_eq!(dir, Vec2::zeros(), "{p:?}, {max}");
                        continue;
                    }
                    assert!((dir.norm() - 1.0).abs() < 1e-12, "{p:?}: {dir:?}");
                    // Central differences where the clearance is smooth (the same nearest
                    // thing on both sides: the two one-sided slopes agree).
                    let e = 1e-5;
                    let at = |u: Vec2| checker.clearance(u, max);
                    for axis in [v2(e, 0.0), v2(0.0, e)] {
                        let (up, mid, down) = (at(p + axis), d, at(p - axis));
                        if ((up - mid) - (mid - down)).abs() > 1e-9 {
                            continue;
                        }
                        let fd = (up - down) / (2.0 * e);
                        assert!((dir.dot(&axis) / e - fd).abs() < 1e-6, "{p:?}, {max}");
                        smooth += 1;
                    }
                    let b = (p.x + 20.0)
                        .min(380.0 - p.x)
                        .min(p.y - 35.0)
                        .min(335.0 - p.y);
                    border += usize::from(d == b);
                }
            }
        }
        assert!(
            smooth > 10_000 && border > 500,
            "{smooth} smooth, {border} by the border"
        );
    }
}
