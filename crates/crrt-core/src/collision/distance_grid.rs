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
        let outside = distance_transform(width, height, occupied);
        let free: Vec<bool> = occupied.iter().map(|&o| !o).collect();
        let inside = distance_transform(width, height, &free);
        let cap = (width as f64 * resolution).hypot(height as f64 * resolution);
        let values = occupied
            .iter()
            .zip(outside.iter().zip(&inside))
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
}
