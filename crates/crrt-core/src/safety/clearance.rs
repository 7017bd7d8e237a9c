//! Required clearance as a field over the map: obstacles (and the map border) grown by
//! an extra clearance that may vary from place to place, so that a planner and smoother
//! that keep the bare body radius on the grown map keep `radius + extra` on the real
//! one.

use std::sync::Arc;

use crate::collision::distance_transform;
use crate::error::Result;
use crate::geom::Vec2;
use crate::map::GridMap;

/// Extra clearance (mm) required around each cell, beyond the body radius.
#[derive(Debug, Clone)]
pub struct ClearanceField {
    width: usize,
    height: usize,
    extra: Vec<f32>,
    /// Distance (cells) from each cell to the nearest obstacle cell of the map.
    field: Arc<Vec<f32>>,
    ends: [Vec2; 2],
    hold: f64,
    ramp: f64,
}

impl ClearanceField {
    /// A field that asks `margin` everywhere except near `start` and `goal`: within
    /// `hold` mm of either it asks nothing, and from there it ramps up linearly to
    /// `margin` over `ramp` mm, so a path can leave an endpoint that sits close to a
    /// wall or an obstacle.
    pub fn ramped(
        map: &GridMap,
        start: Vec2,
        goal: Vec2,
        margin: f64,
        hold: f64,
        ramp: f64,
    ) -> Self {
        let distances = distance_transform(map.width(), map.height(), map.occupancy());
        Self::ramped_with(map, Arc::new(distances), start, goal, margin, hold, ramp)
    }

    /// [`ClearanceField::ramped`] with `map`'s distance transform computed already
    /// (`distance_transform(width, height, occupancy)`, as [`RoomMap`](super::RoomMap) holds it).
    pub(crate) fn ramped_with(
        map: &GridMap,
        distances: Arc<Vec<f32>>,
        start: Vec2,
        goal: Vec2,
        margin: f64,
        hold: f64,
        ramp: f64,
    ) -> Self {
        let (width, height) = (map.width(), map.height());
        debug_assert_eq!(distances.len(), width * height);
        let mut extra = vec![0f32; width * height];
        for row in 0..height {
            for col in 0..width {
                let c = centre(map, col, row);
                extra[row * width + col] =
                    (margin * ramp_factor(c, start, goal, hold, ramp)) as f32;
            }
        }
        ClearanceField {
            width,
            height,
            extra,
            field: distances,
            ends: [start, goal],
            hold,
            ramp,
        }
    }

    /// The field [`ClearanceField::ramped`] gives on `map` (the map this one was made
    /// for) for the same endpoints, hold and ramp but `margin`, sharing this one's
    /// distance transform.
    pub fn with_margin(&self, map: &GridMap, margin: f64) -> Self {
        let [start, goal] = self.ends;
        Self::ramped_with(
            map,
            Arc::clone(&self.field),
            start,
            goal,
            margin,
            self.hold,
            self.ramp,
        )
    }

    /// Raises the extra clearance to at least `extra` times the endpoints' ramp factor
    /// on the cells within `reach` mm of `p` (the ramp keeps the endpoints reachable).
    pub fn raise_near(&mut self, map: &GridMap, p: Vec2, reach: f64, extra: f64) {
        let ([start, goal], hold, ramp) = (self.ends, self.hold, self.ramp);
        let res = map.resolution();
        let o = map.origin();
        let col0 = (((p.x - reach - o.x) / res).floor().max(0.0)) as usize;
        let col1 = ((((p.x + reach - o.x) / res).ceil()).max(0.0) as usize).min(self.width);
        let yb0 = (((p.y - reach - o.y) / res).floor().max(0.0)) as usize;
        let yb1 = ((((p.y + reach - o.y) / res).ceil()).max(0.0) as usize).min(self.height);
        // A cell already asking `extra` (the most the ramp can ask) stays as it is:
        // overlapping raises near one contact skip the distance and ramp arithmetic.
        let full = extra as f32;
        for yb in yb0..yb1 {
            let row = self.height - 1 - yb;
            for col in col0..col1 {
                if self.extra[row * self.width + col] >= full {
                    continue;
                }
                let c = centre(map, col, row);
                if (c - p).norm() <= reach {
                    let want = (extra * ramp_factor(c, start, goal, hold, ramp)) as f32;
                    let e = &mut self.extra[row * self.width + col];
                    *e = e.max(want);
                }
            }
        }
    }

    /// [`raise_near`](Self::raise_near) at every `(p, extra)` of `raises`, each reaching
    /// `beyond` mm further than its `extra`: largest first, skipping each raise an
    /// applied one covers — asking `e2` within `e1 - e2` of one asking `e1 >= e2`, or
    /// at its very point, it reaches only cells that one reached and asks less of
    /// each, so it changes nothing (a spare of 1e-9 mm keeps rounding out of it). The
    /// field is the one raising at all of them in any order gives; a touching track's
    /// body points share targets, so most are skipped.
    pub fn raise_all(&mut self, map: &GridMap, mut raises: Vec<(Vec2, f64)>, beyond: f64) {
        raises.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut applied: Vec<(Vec2, f64)> = Vec::new();
        for (p, extra) in raises {
            let covered = applied
                .iter()
                .any(|&(q, e)| p == q || (p - q).norm() <= e - extra - 1e-9);
            if !covered {
                self.raise_near(map, p, extra + beyond, extra);
                applied.push((p, extra));
            }
        }
    }

    /// Largest extra clearance asked anywhere (mm).
    pub fn max_extra(&self) -> f64 {
        self.extra.iter().copied().fold(0.0, f32::max) as f64
    }

    /// The map (the one the field was made for) with every free cell whose centre lies
    /// closer than its extra clearance to an obstacle cell or to the map border marked
    /// occupied. A body of radius r kept clear on the grown map keeps about
    /// `r + extra` on `map` (up to half a cell).
    pub fn grow(&self, map: &GridMap) -> Result<GridMap> {
        let (w, h) = (self.width, self.height);
        let res = map.resolution();
        let field = &self.field;
        let (lo, hi) = map.bounds();
        let mut occ = map.occupancy().to_vec();
        for row in 0..h {
            for col in 0..w {
                let i = row * w + col;
                let e = self.extra[i] as f64;
                if occ[i] || e <= 0.0 {
                    continue;
                }
                let c = centre(map, col, row);
                // Distance from the centre to the nearest obstacle cell's edge.
                let obstacle = field[i] as f64 * res - 0.5 * res;
                let border = (c.x - lo.x).min(hi.x - c.x).min(c.y - lo.y).min(hi.y - c.y);
                if obstacle < e || border < e {
                    occ[i] = true;
                }
            }
        }
        let mut grown = GridMap::new(w, h, res, [map.origin().x, map.origin().y], occ)?;
        grown.start = map.start;
        grown.goal = map.goal;
        grown.radius = map.radius;
        Ok(grown)
    }
}

/// 0 within `hold` of `start` or `goal`, rising linearly to 1 over `ramp` mm beyond.
pub fn ramp_factor(p: Vec2, start: Vec2, goal: Vec2, hold: f64, ramp: f64) -> f64 {
    let d = (p - start).norm().min((p - goal).norm()) - hold;
    if ramp <= 0.0 {
        return if d > 0.0 { 1.0 } else { 0.0 };
    }
    (d / ramp).clamp(0.0, 1.0)
}

fn centre(map: &GridMap, col: usize, row: usize) -> Vec2 {
    let (min, max) = map.cell_rect(col, row);
    (min + max) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    /// 100 × 100 cells of 1 mm with the cell x ∈ [50, 51), y ∈ [50, 51) occupied.
    fn one_cell() -> GridMap {
        let mut cells = vec![false; 100 * 100];
        cells[(99 - 50) * 100 + 50] = true;
        GridMap::new(100, 100, 1.0, [0.0, 0.0], cells).unwrap()
    }

    #[test]
    fn ramp_is_zero_near_the_endpoints_and_one_beyond() {
        let (s, g) = (v2(0.0, 0.0), v2(100.0, 0.0));
        assert_eq!(ramp_factor(v2(5.0, 0.0), s, g, 10.0, 20.0), 0.0);
        assert_eq!(ramp_factor(v2(20.0, 0.0), s, g, 10.0, 20.0), 0.5);
        assert_eq!(ramp_factor(v2(50.0, 0.0), s, g, 10.0, 20.0), 1.0);
        assert_eq!(ramp_factor(v2(95.0, 0.0), s, g, 10.0, 0.0), 0.0);
        assert_eq!(ramp_factor(v2(50.0, 0.0), s, g, 10.0, 0.0), 1.0);
    }

    #[test]
    fn growing_blocks_cells_within_the_margin_of_obstacles_and_border() {
        let map = one_cell();
        let (s, g) = (v2(5.0, 5.0), v2(95.0, 95.0));
        let field = ClearanceField::ramped(&map, s, g, 5.0, 10.0, 0.0);
        assert_eq!(field.max_extra(), 5.0);
        let grown = field.grow(&map).unwrap();
        let occupied = |x: usize, y: usize| grown.is_occupied(x, 99 - y);
        // Around the obstacle: centres closer than 5 mm to the cell's edge.
        assert!(occupied(50, 50) && occupied(54, 50) && occupied(50, 46));
        assert!(!occupied(56, 50) && !occupied(50, 44));
        // Along the border, but not within `hold` of the endpoints.
        assert!(occupied(50, 2) && occupied(97, 50));
        assert!(!occupied(5, 2) && !occupied(97, 95));
        assert!(!occupied(50, 20));
        // Raising near a point grows more there only.
        let mut raised = field.clone();
        raised.raise_near(&map, v2(50.5, 50.5), 30.0, 10.0);
        let grown = raised.grow(&map).unwrap();
        assert!(grown.is_occupied(58, 99 - 50) && !grown.is_occupied(62, 99 - 50));
        assert_eq!(raised.max_extra(), 10.0);
    }

    #[test]
    fn raising_at_all_contacts_skips_the_covered_ones_and_gives_the_same_field() {
        // 120 x 120 cells of 1 mm, a wall across the middle, endpoints in two corners.
        let (w, h) = (120, 120);
        let occ: Vec<bool> = (0..w * h).map(|i| i / w == 60 && i % w < 80).collect();
        let map = GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap();
        let (s, g) = (v2(5.0, 5.0), v2(115.0, 115.0));
        let field = ClearanceField::ramped(&map, s, g, 5.0, 10.0, 20.0);
        // Body points of many steps: a few shared targets below the wall, jittered
        // copies, extras of 2-30 mm; above it, a contact along a line whose extra
        // falls by 0.5 mm per 2 mm (no raise of it covers the next), each twice.
        let mut rng = crate::rng::Rng64::new(7);
        let targets: Vec<Vec2> = (0..6)
            .map(|_| v2(rng.range(10.0, 110.0), rng.range(10.0, 50.0)))
            .collect();
        let mut raises = Vec::new();
        for k in 0..400 {
            let t = targets[k % targets.len()];
            let q = if k % 3 == 0 {
                t
            } else {
                t + v2(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0))
            };
            raises.push((q, rng.range(2.0, 30.0)));
        }
        for k in 0..30 {
            let q = v2(30.0 + 2.0 * k as f64, 95.0);
            raises.extend([(q, 20.0 - 0.5 * k as f64); 2]);
        }
        let beyond = 30.0;
        let mut each = field.clone();
        for &(q, e) in raises.iter().rev() {
            each.raise_near(&map, q, e + beyond, e);
        }
        let mut all = field.clone();
        all.raise_all(&map, raises, beyond);
        assert_eq!(each.extra, all.extra);
        assert!(all.max_extra() > 25.0);
    }
}
