//! Which obstacles are islands: rectangles whose connected obstacle (rectangles that
//! touch or overlap, corners included, as 8-connected cells do) does not reach the
//! map's border. The body on the feeder line (the insertion channel behind the
//! trajectory's start, see [`crate::track`]) may pass through walls that reach the
//! border — the robot is fed in from outside, through a port in the wall — but not
//! through an island: no robot fed in from outside can lie across one.

use super::*;

impl CollisionChecker {
    /// For each obstacle rectangle, whether it is part of an island, and whether any
    /// is (computed on the first call and kept).
    fn island_flags(&self) -> &(Vec<bool>, bool) {
        self.islands.get_or_init(|| {
            let n = self.obstacles.len();
            let mut parent: Vec<usize> = (0..n).collect();
            fn root(parent: &mut [usize], mut i: usize) -> usize {
                while parent[i] != i {
                    parent[i] = parent[parent[i]];
                    i = parent[i];
                }
                i
            }
            let eps = 1e-6 * self.cells.2;
            let slack = v2(eps, eps);
            for i in 0..n {
                let (lo, hi) = self.bounds(i);
                let (min, max) = (lo - slack, hi + slack);
                let query = Aabb::new(Vector::new(min.x, min.y), Vector::new(max.x, max.y));
                for j in self.bvh.intersect_aabb(&query) {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j as usize));
                    parent[a.max(b)] = a.min(b);
                }
            }
            let mut outer = vec![false; n];
            for i in 0..n {
                let (lo, hi) = self.bounds(i);
                let at_border = lo.x <= self.lo.x + eps
                    || lo.y <= self.lo.y + eps
                    || hi.x >= self.hi.x - eps
                    || hi.y >= self.hi.y - eps;
                if at_border {
                    let r = root(&mut parent, i);
                    outer[r] = true;
                }
            }
            let flags: Vec<bool> = (0..n).map(|i| !outer[root(&mut parent, i)]).collect();
            let any = flags.contains(&true);
            (flags, any)
        })
    }

    /// Exact distance from segment `ab` to the nearest island rectangle (see the module
    /// docs; 0 if it meets one), searching up to `max` (returns `max` if nothing is
    /// closer). Ignores the map border and the obstacles that reach it.
    ///
    /// ```
    /// use crrt_core::collision::CollisionChecker;
    /// use crrt_core::geom::v2;
    /// use crrt_core::map::GridMap;
    /// // A 10 x 10 map: a wall along the left border (x in [0, 1)) and an island cell
    /// // x in [5, 6), y in [4, 5).
    /// let cells: Vec<bool> = (0..100).map(|i| i % 10 == 0 || i == 5 * 10 + 5).collect();
    /// let c = CollisionChecker::new(&GridMap::new(10, 10, 1.0, [0.0, 0.0], cells).unwrap());
    /// assert_eq!(c.island_clearance(v2(3.0, 2.0), v2(3.0, 7.0), 9.0), 2.0);
    /// assert_eq!(c.island_clearance(v2(-5.0, 4.5), v2(8.0, 4.5), 9.0), 0.0);
    /// // Through the wall and out of the map: nothing but the island counts.
    /// assert_eq!(c.island_clearance(v2(-5.0, 8.0), v2(2.0, 8.0), 9.0), 18f64.sqrt());
    /// ```
    pub fn island_clearance(&self, a: Vec2, b: Vec2, max: f64) -> f64 {
        if !(a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite()) {
            return f64::NEG_INFINITY;
        }
        let (flags, any) = self.island_flags();
        let min = v2(a.x.min(b.x) - max, a.y.min(b.y) - max);
        let top = v2(a.x.max(b.x) + max, a.y.max(b.y) + max);
        // Islands lie inside the map.
        if !*any || !meets(self.lo, self.hi, min, top) {
            return max;
        }
        let mut best2 = max * max;
        self.near_index(min, top, |i| {
            if flags[i] {
                let (lo, hi) = self.bounds(i);
                if meets(lo, hi, min, top) {
                    best2 = best2.min(segment_box_dist2(a, b, lo, hi));
                }
            }
            true
        });
        best2.sqrt()
    }
}
