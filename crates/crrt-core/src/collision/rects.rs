//! Merging occupied cells into axis-aligned rectangles.

use std::collections::HashMap;

use crate::map::GridMap;

/// A rectangle of cells: columns `c0..c1`, image rows `r0..r1` (half-open).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellRect {
    /// First column.
    pub c0: usize,
    /// One past the last column.
    pub c1: usize,
    /// First image row (top).
    pub r0: usize,
    /// One past the last image row.
    pub r1: usize,
}

/// Covers exactly the occupied cells of `map` with disjoint rectangles: horizontal runs,
/// extended downwards while the row below has the identical run.
pub fn merge_cells(map: &GridMap) -> Vec<CellRect> {
    let (w, h) = (map.width(), map.height());
    let occ = map.occupancy();
    let mut done = Vec::new();
    // open runs keyed by (c0, c1) -> start row
    let mut open: HashMap<(usize, usize), usize> = HashMap::new();
    let mut next: HashMap<(usize, usize), usize> = HashMap::new();
    for r in 0..=h {
        next.clear();
        if r < h {
            let row = &occ[r * w..(r + 1) * w];
            let mut c = 0;
            while c < w {
                if row[c] {
                    let c0 = c;
                    while c < w && row[c] {
                        c += 1;
                    }
                    let start = open.remove(&(c0, c)).unwrap_or(r);
                    next.insert((c0, c), start);
                } else {
                    c += 1;
                }
            }
        }
        for ((c0, c1), r0) in open.drain() {
            done.push(CellRect { c0, c1, r0, r1: r });
        }
        std::mem::swap(&mut open, &mut next);
    }
    // Deterministic order regardless of hash iteration.
    done.sort_unstable_by_key(|q| (q.r0, q.c0));
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangles_cover_exactly_the_obstacles() {
        let mut state = 12345u64;
        for _ in 0..20 {
            let (w, h) = (17, 13);
            let occ: Vec<bool> = (0..w * h)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 33).is_multiple_of(3)
                })
                .collect();
            let m = GridMap::new(w, h, 1.0, [0.0, 0.0], occ.clone()).unwrap();
            let mut count = vec![0u8; w * h];
            for q in merge_cells(&m) {
                for r in q.r0..q.r1 {
                    for c in q.c0..q.c1 {
                        count[r * w + c] += 1;
                    }
                }
            }
            for i in 0..w * h {
                assert_eq!(count[i], occ[i] as u8, "cell {i}");
            }
        }
    }
}
