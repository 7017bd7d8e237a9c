//! Nearest-neighbour and radius search over tree nodes (kiddo k-d tree).

use kiddo::{KdTree, SquaredEuclidean};

use crate::geom::Vec2;

/// An incremental 2D point index returning node ids.
///
/// Kiddo's fixed-size buckets cannot hold more than 32 copies of one exact point, so
/// the index refuses exact duplicates ([`PointIndex::insert`] returns `false`); the
/// planners never need two nodes at the same position.
pub struct PointIndex {
    tree: KdTree<f64, 2>,
    len: usize,
}

impl Default for PointIndex {
    fn default() -> Self {
        Self::new()
    }
}

impl PointIndex {
    /// An empty index.
    pub fn new() -> Self {
        PointIndex {
            tree: KdTree::new(),
            len: 0,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds point `p` with id `id`; returns false (and adds nothing) if `p` is already present.
    pub fn insert(&mut self, p: Vec2, id: usize) -> bool {
        if let Some((_, d2)) = self.nearest(p)
            && d2 == 0.0
        {
            return false;
        }
        self.tree.add(&[p.x, p.y], id as u64);
        self.len += 1;
        true
    }

    /// The id and squared distance of the point nearest to `p` (deterministic for a
    /// given insertion sequence).
    pub fn nearest(&self, p: Vec2) -> Option<(usize, f64)> {
        if self.len == 0 {
            return None;
        }
        let n = self.tree.nearest_one::<SquaredEuclidean>(&[p.x, p.y]);
        Some((n.item as usize, n.distance))
    }

    /// Ids of all points within distance `radius` of `p` (inclusive), sorted by id so
    /// that callers iterate deterministically.
    pub fn within(&self, p: Vec2, radius: f64) -> Vec<usize> {
        let mut ids: Vec<usize> = self
            .tree
            .within_unsorted::<SquaredEuclidean>(&[p.x, p.y], radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect();
        ids.sort_unstable();
        ids
    }
}

impl PointIndex {
    /// Ids of the `max` points nearest to `p` within distance `radius` (all of them for
    /// `max = 0`), sorted by id.
    ///
    /// A small index answers with a radius query (O(log n + k) for k points in the
    /// radius, at most [`SMALL_INDEX`]); a larger one asks for the `max` nearest
    /// (O(log n + max)) and keeps those within the radius, so the cost does not grow
    /// with the density of points around `p`.
    pub fn within_nearest(&self, p: Vec2, radius: f64, max: usize) -> Vec<usize> {
        if max == 0 {
            return self.within(p, radius);
        }
        let r2 = radius * radius;
        let mut found: Vec<(f64, usize)> = if self.len <= SMALL_INDEX {
            self.tree
                .within_unsorted::<SquaredEuclidean>(&[p.x, p.y], r2)
                .into_iter()
                .map(|n| (n.distance, n.item as usize))
                .collect()
        } else {
            // One more than asked, so that a tie at the cut is seen and broken by id
            // as in the radius query.
            self.tree
                .nearest_n::<SquaredEuclidean>(&[p.x, p.y], max + 1)
                .into_iter()
                .filter(|n| n.distance <= r2)
                .map(|n| (n.distance, n.item as usize))
                .collect()
        };
        if found.len() > max {
            found.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            found.truncate(max);
        }
        let mut ids: Vec<usize> = found.into_iter().map(|(_, id)| id).collect();
        ids.sort_unstable();
        ids
    }
}

/// Index size up to which [`PointIndex::within_nearest`] uses a radius query.
pub const SMALL_INDEX: usize = 4096;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    #[test]
    fn against_brute_force() {
        let mut rng = crate::rng::Rng64::new(99);
        let mut rnd = || rng.range(0.0, 100.0);
        let mut idx = PointIndex::new();
        let mut pts = Vec::new();
        for i in 0..500 {
            let p = v2(rnd(), rnd());
            assert!(idx.insert(p, i));
            pts.push(p);
        }
        assert!(!idx.insert(pts[3], 1000), "duplicates are refused");
        for _ in 0..200 {
            let q = v2(rnd(), rnd());
            let (id, d2) = idx.nearest(q).unwrap();
            let best = pts
                .iter()
                .map(|p| (p - q).norm_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d2, best);
            assert_eq!((pts[id] - q).norm_squared(), best);
            let r = 10.0;
            let mut want: Vec<usize> = (0..pts.len())
                .filter(|&i| (pts[i] - q).norm() <= r)
                .collect();
            want.sort_unstable();
            assert_eq!(idx.within(q, r), want);
        }
    }

    #[test]
    fn nearest_within_keeps_the_closest() {
        // Below and above SMALL_INDEX (the two ways of answering).
        for n in [400usize, 5000] {
            let mut idx = PointIndex::new();
            let pts: Vec<Vec2> = (0..n)
                .map(|i| {
                    v2(
                        (i % 70) as f64 * 3.0,
                        (i / 70) as f64 * 3.0 + 1e-4 * i as f64,
                    )
                })
                .collect();
            for (i, p) in pts.iter().enumerate() {
                idx.insert(*p, i);
            }
            let q = v2(30.2, 8.7);
            let mut by_dist: Vec<usize> = (0..pts.len())
                .filter(|&i| (pts[i] - q).norm() <= 12.0)
                .collect();
            by_dist.sort_by(|&a, &b| (pts[a] - q).norm().total_cmp(&(pts[b] - q).norm()));
            assert!(by_dist.len() > 10);
            let mut want = by_dist[..10].to_vec();
            want.sort_unstable();
            assert_eq!(idx.within_nearest(q, 12.0, 10), want, "{n} points");
            assert_eq!(idx.within_nearest(q, 12.0, 0), idx.within(q, 12.0));
            assert_eq!(idx.within_nearest(q, 12.0, 1000), idx.within(q, 12.0));
        }
    }

    #[test]
    fn many_points_on_one_line() {
        let mut idx = PointIndex::new();
        for i in 0..2000 {
            assert!(idx.insert(v2(20.0, i as f64), i));
        }
        assert_eq!(idx.nearest(v2(21.0, 100.2)).unwrap().0, 100);
    }
}
