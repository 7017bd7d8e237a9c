//! [`DistanceGrid`]: a sampled, signed clearance over the map's cells, for objectives
//! that need many approximate clearances fast (the tracker's obstacle-aware swarm);
//! the exact queries stay with [`CollisionChecker`](super::CollisionChecker).

use super::edt::distance_transform;
use crate::geom::{Vec2, v2};

/// Signed clearance sampled at the cell centres of a map: at a free cell, the distance
/// from its centre to the nearest obstacle cell's centre less half a cell; at an
/// obstacle cell, minus the distance to the nearest free cell's centre less half a
/// cell (so the sampled value changes sign on cell boundaries). A point takes its
/// cell's value, capped by the signed distance to the map border. It approximates the
/// exact clearance to within about one cell; use it to guide a search, not to decide
/// collisions.
#[derive(Debug, Clone)]
pub struct DistanceGrid {
    width: usize,
    height: usize,
    resolution: f64,
    inv_resolution: f64,
    lo: Vec2,
    hi: Vec2,
    /// Row-major, row 0 at the bottom (y up), in mm.
    values: Vec<f32>,
}

impl DistanceGrid {
    /// The grid of `width × height` cells of `resolution` mm from `lo` (the map's
    /// lower-left corner) whose obstacle cells are `occupied` (row-major, row 0 at the
    /// bottom). Two distance transforms: O(cells).
    pub(crate) fn new(
        width: usize,
        height: usize,
        resolution: f64,
        lo: Vec2,
        occupied: &[bool],
    ) -> Self {
        let (outside, inside) = rayon::join(
            || distance_transform(width, height, occupied),
            || inside_transform(width, height, occupied),
        );
        Self::from_transforms(width, height, resolution, lo, occupied, &outside, &inside)
    }

    /// [`DistanceGrid::new`] from the two distance transforms it takes: `outside` of
    /// `occupied`, `inside` of its complement ([`inside_transform`]), both bottom row
    /// first as `occupied`.
    pub(crate) fn from_transforms(
        width: usize,
        height: usize,
        resolution: f64,
        lo: Vec2,
        occupied: &[bool],
        outside: &[f32],
        inside: &[f32],
    ) -> Self {
        let cap = (width as f64 * resolution).hypot(height as f64 * resolution);
        let values = occupied
            .iter()
            .zip(outside.iter().zip(inside))
            .map(|(&o, (&out, &inn))| {
                // A map without obstacles (or without free cells) gives infinities:
                // capped at the map's diagonal (the border caps them further).
                let cells = if o { -(inn - 0.5) } else { out - 0.5 };
                (cells as f64 * resolution).clamp(-cap, cap) as f32
            })
            .collect();
        DistanceGrid {
            width,
            height,
            resolution,
            inv_resolution: 1.0 / resolution,
            lo,
            hi: lo + v2(width as f64 * resolution, height as f64 * resolution),
            values,
        }
    }

    /// A lower bound (mm) on the exact clearance of `p` (the distance to the nearest
    /// obstacle and to the map border, as [`super::CollisionChecker::clearance`]
    /// measures it): a free cell's value is its centre's distance to the nearest
    /// obstacle cell's centre less half a cell, and `p` and every point of that
    /// obstacle cell lie within half a diagonal of their centres, so the truth is at
    /// least the value less (√2 − ½) cells (and a little for the stored `f32`s).
    #[inline]
    pub fn lower_bound(&self, p: Vec2) -> f64 {
        let slack = (std::f64::consts::SQRT_2 - 0.5 + 1e-3) * self.resolution + 1e-3;
        self.clearance(p) - slack
    }

    /// Side of a cell (mm).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Approximate signed clearance of `p` (mm): the value of the cell containing it
    /// (of the nearest cell outside the map), capped by the signed distance to the map
    /// border: positive in free space, negative inside obstacles or outside the map.
    /// Within about one cell of the exact clearance.
    #[inline]
    pub fn clearance(&self, p: Vec2) -> f64 {
        let border = (p.x - self.lo.x)
            .min(self.hi.x - p.x)
            .min(p.y - self.lo.y)
            .min(self.hi.y - p.y);
        if !border.is_finite() {
            return f64::NEG_INFINITY;
        }
        // Truncation is the floor here: negative offsets saturate to 0.
        let col = (((p.x - self.lo.x) * self.inv_resolution) as usize).min(self.width - 1);
        let row = (((p.y - self.lo.y) * self.inv_resolution) as usize).min(self.height - 1);
        (self.values[row * self.width + col] as f64).min(border)
    }
}

/// The distance transform of the free cells of `occupied` (how deep each obstacle cell
/// lies), for [`DistanceGrid::from_transforms`].
pub(crate) fn inside_transform(width: usize, height: usize, occupied: &[bool]) -> Vec<f32> {
    let free: Vec<bool> = occupied.iter().map(|&o| !o).collect();
    distance_transform(width, height, &free)
}

#[cfg(test)]
mod tests {
    use crate::collision::CollisionChecker;
    use crate::geom::v2;
    use crate::map::GridMap;

    #[test]
    fn within_one_cell_of_the_exact_clearance_and_signed() {
        // 100 × 60 cells of 5 mm, blocks at cells x 20..30, y 10..25 and x 60..62, y 40..60.
        let (w, h) = (100, 60);
        let mut map = GridMap::new(w, h, 5.0, [-50.0, 20.0], vec![false; w * h]).unwrap();
        for (c0, c1, y0, y1) in [(20, 30, 10, 25), (60, 62, 40, 60)] {
            for c in c0..c1 {
                for y in y0..y1 {
                    map.set_occupied(c, h - 1 - y, true);
                }
            }
        }
        let checker = CollisionChecker::new(&map);
        let grid = checker.distance_grid();
        let (lo, _) = map.bounds();
        let mut inside = 0;
        for i in 0..=230 {
            for j in 0..=140 {
                let p = lo + v2(i as f64 * 2.17 - 1.0, j as f64 * 2.13 - 1.0);
                let got = grid.clearance(p);
                let exact = checker.clearance(p, 1e4);
                if map.contains(p) && exact > 0.0 {
                    assert!((got - exact).abs() <= 5.0, "{p:?}: {got} vs {exact}");
                } else if map.contains(p)
                    && map.cell_of(p).is_some_and(|(c, r)| map.is_occupied(c, r))
                {
                    inside += 1;
                    assert!(got <= 2.5, "{p:?}: {got}");
                } else if !map.contains(p) {
                    assert!(got < 0.0, "{p:?}: {got}");
                }
            }
        }
        assert!(inside > 100);
        // Inside a block it is minus the way out: 22.5 mm to the block's side at x = 100.
        assert_eq!(grid.clearance(lo + v2(127.5, 87.5)), -22.5);
    }

    #[test]
    fn the_grid_built_with_the_maps_transform_is_the_grid_built_alone() {
        // Random blocks on maps of odd sizes and cells: `transform_with_grid` gives the
        // map's own distance transform, and the grid it builds beside it has the values
        // of the grid built alone, bit for bit; a grid already built is kept.
        let mut rng = crate::rng::Rng64::new(11);
        for (w, h, res) in [(57usize, 31usize, 2.0), (40, 73, 5.0), (64, 64, 1.0)] {
            let mut map = GridMap::new(w, h, res, [3.0, -7.0], vec![false; w * h]).unwrap();
            for _ in 0..6 {
                let (c0, r0) = (
                    (rng.next_u64() % w as u64) as usize,
                    (rng.next_u64() % h as u64) as usize,
                );
                for c in c0..(c0 + 1 + (rng.next_u64() % 15) as usize).min(w) {
                    for r in r0..(r0 + 1 + (rng.next_u64() % 15) as usize).min(h) {
                        map.set_occupied(c, r, true);
                    }
                }
            }
            let shared = CollisionChecker::new(&map);
            let edt = shared.transform_with_grid(&map);
            assert_eq!(edt, super::distance_transform(w, h, map.occupancy()));
            let alone = CollisionChecker::new(&map);
            let (a, b) = (shared.built_distance_grid().unwrap(), alone.distance_grid());
            assert_eq!(a.values, b.values);
            assert_eq!(
                (a.lo, a.hi, a.width, a.height),
                (b.lo, b.hi, b.width, b.height)
            );
            // An obstacle cell's value is minus its depth: the inside transform counts.
            assert!(a.values.iter().any(|&v| v < 0.0));
            assert_eq!(alone.transform_with_grid(&map), edt);
        }
    }

    #[test]
    fn the_lower_bound_never_exceeds_the_exact_clearance() {
        // Random blocks on 3 mm cells and points everywhere (some outside the map):
        // where the bound clears a demand c, the exact query capped at c gives c itself,
        // so the repair's penetration there is exactly 0 either way.
        let mut rng = crate::rng::Rng64::new(5);
        let (w, h, res) = (120usize, 90usize, 3.0);
        let mut cleared = 0;
        for _ in 0..10 {
            let mut map = GridMap::new(w, h, res, [10.0, -20.0], vec![false; w * h]).unwrap();
            for _ in 0..8 {
                let c0 = (rng.next_u64() % w as u64) as usize;
                let r0 = (rng.next_u64() % h as u64) as usize;
                for c in c0..(c0 + 1 + (rng.next_u64() % 20) as usize).min(w) {
                    for r in r0..(r0 + 1 + (rng.next_u64() % 20) as usize).min(h) {
                        map.set_occupied(c, r, true);
                    }
                }
            }
            let checker = CollisionChecker::new(&map);
            assert!(checker.built_distance_grid().is_none());
            let grid = checker.distance_grid();
            assert!(checker.built_distance_grid().is_some());
            let (lo, hi) = map.bounds();
            for _ in 0..2000 {
                let p = v2(
                    rng.range(lo.x - 5.0, hi.x + 5.0),
                    rng.range(lo.y - 5.0, hi.y + 5.0),
                );
                let c = rng.range(0.5, 40.0);
                let bound = grid.lower_bound(p);
                assert!(bound <= checker.clearance(p, 1e4) + 1e-9, "{p:?}: {bound}");
                if bound > c {
                    assert_eq!(checker.clearance(p, c), c, "{p:?}, c {c}");
                    cleared += 1;
                }
            }
        }
        assert!(cleared > 1000, "{cleared}");
    }
}
