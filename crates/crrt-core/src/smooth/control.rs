//! The control polygon of Section 3.3: the path's nodes `A_k` plus local nodes
//! `B_k`, `B_k'` around every interior node (Eq. 12, applied along the segment).

use crate::geom::Vec2;

/// The control polygon of a path for given per-corner coefficients `m_k`, with the
/// bookkeeping the adaptive search needs.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlPolygon {
    /// Control points: `A_0, B_1, A_1, B_1', B_2, A_2, …, A_n` (plus collinear padding
    /// points on very short polygons, see [`ControlPolygon::build`]).
    pub points: Vec<Vec2>,
    /// For each control point, the path node `k` it is (`Some(k)` for `A_k`).
    pub node: Vec<Option<usize>>,
    /// Index in `points` of each path node `A_k`.
    pub node_index: Vec<usize>,
}

impl ControlPolygon {
    /// Builds the polygon for `path` (≥ 2 points) and `m[k − 1]` for each interior node
    /// `A_k` (so `m.len() == path.len() − 2`; every `m ≥ 2`, which keeps the local nodes
    /// of neighbouring corners from crossing). `B_k = A_k + (A_{k−1} − A_k)/m_k` and
    /// `B_k' = A_k + (A_{k+1} − A_k)/m_k`. If there are fewer than `degree + 1` points,
    /// midpoints of the longest control segments are inserted (they lie on the path, so
    /// a straight path stays straight).
    ///
    /// ```
    /// use crrt_core::geom::v2;
    /// use crrt_core::smooth::ControlPolygon;
    /// let path = [v2(0.0, 0.0), v2(100.0, 0.0), v2(100.0, 50.0)];
    /// let c = ControlPolygon::build(&path, &[4.0], 3);
    /// assert_eq!(c.points, vec![v2(0.0, 0.0), v2(75.0, 0.0), v2(100.0, 0.0),
    ///                           v2(100.0, 12.5), v2(100.0, 50.0)]);
    /// ```
    pub fn build(path: &[Vec2], m: &[f64], degree: usize) -> Self {
        let n = path.len();
        assert!(n >= 2, "a path needs two points");
        assert_eq!(m.len(), n - 2, "one m per interior node");
        let mut c = ControlPolygon {
            points: Vec::with_capacity(3 * n),
            node: Vec::with_capacity(3 * n),
            node_index: Vec::with_capacity(n),
        };
        c.push(path[0], Some(0));
        for k in 1..n {
            let (a, b) = (path[k - 1], path[k]);
            if k >= 2 {
                c.push(local_node(a, b, m[k - 2]), None);
            }
            if k + 1 < n {
                c.push(local_node(b, a, m[k - 1]), None);
            }
            c.push(b, Some(k));
        }
        // Pad (collinear midpoints) until there are degree + 1 points.
        while c.points.len() <= degree {
            let i = (0..c.points.len() - 1)
                .max_by(|&i, &j| {
                    let li = (c.points[i + 1] - c.points[i]).norm_squared();
                    let lj = (c.points[j + 1] - c.points[j]).norm_squared();
                    li.total_cmp(&lj).then(j.cmp(&i))
                })
                .expect("at least two points");
            let mid = (c.points[i] + c.points[i + 1]) * 0.5;
            c.points.insert(i + 1, mid);
            c.node.insert(i + 1, None);
        }
        c.node_index = (0..c.points.len())
            .filter(|&i| c.node[i].is_some())
            .collect();
        c
    }

    /// Whether the polygon has its plain layout `A_0, B_1, A_1, B_1', …, A_n` (no
    /// padding): then `B_k` and `B_k'` sit just before and after `A_k`, and
    /// [`Self::set_m`] can move them in place.
    pub fn is_plain(&self, path_len: usize) -> bool {
        path_len >= 3 && self.points.len() == 3 * path_len - 4
    }

    /// Moves corner `k`'s local nodes to `m` in place (a plain polygon of `path`, see
    /// [`Self::is_plain`]), exactly as [`Self::build`] would place them; returns the
    /// indices of the two points moved.
    pub fn set_m(&mut self, path: &[Vec2], k: usize, m: f64) -> [usize; 2] {
        let c = self.node_index[k];
        self.points[c - 1] = local_node(path[k], path[k - 1], m);
        self.points[c + 1] = local_node(path[k], path[k + 1], m);
        [c - 1, c + 1]
    }

    fn push(&mut self, p: Vec2, node: Option<usize>) {
        self.points.push(p);
        self.node.push(node);
    }

    /// The interior path nodes (corners `k`, 1 ≤ k ≤ n − 2) among control points
    /// `lo..=hi`: the corners whose `m_k` moves the span built on those points.
    pub fn corners_in(
        &self,
        lo: usize,
        hi: usize,
        path_len: usize,
    ) -> impl Iterator<Item = usize> + '_ {
        self.node[lo..=hi]
            .iter()
            .flatten()
            .copied()
            .filter(move |&k| k >= 1 && k + 1 < path_len)
    }
}

/// The local node `node + (toward − node)/m` on the segment from `node` to `toward`.
#[inline]
fn local_node(node: Vec2, toward: Vec2, m: f64) -> Vec2 {
    node + (toward - node) / m
}

/// The sorted candidate values of `m` for the adaptive search: `m_min`, every integer
/// strictly between, and `m_max`.
pub fn m_candidates(m_min: f64, m_max: f64) -> Vec<f64> {
    let mut v = vec![m_min];
    let mut k = m_min.floor() + 1.0;
    while k < m_max {
        v.push(k);
        k += 1.0;
    }
    if m_max > m_min {
        v.push(m_max);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    #[test]
    fn local_nodes_sit_on_the_segments() {
        let path = [
            v2(0.0, 0.0),
            v2(100.0, 0.0),
            v2(100.0, 100.0),
            v2(0.0, 100.0),
        ];
        let c = ControlPolygon::build(&path, &[2.0, 10.0], 3);
        assert_eq!(
            c.points,
            vec![
                v2(0.0, 0.0),
                v2(50.0, 0.0),
                v2(100.0, 0.0),
                v2(100.0, 50.0),
                v2(100.0, 90.0),
                v2(100.0, 100.0),
                v2(90.0, 100.0),
                v2(0.0, 100.0)
            ]
        );
        assert_eq!(c.node_index, vec![0, 2, 5, 7]);
        assert_eq!(c.corners_in(1, 4, 4).collect::<Vec<_>>(), vec![1]);
        assert_eq!(c.corners_in(2, 5, 4).collect::<Vec<_>>(), vec![1, 2]);
    }

    #[test]
    fn short_polygons_are_padded_on_the_path() {
        let c = ControlPolygon::build(&[v2(0.0, 0.0), v2(30.0, 0.0)], &[], 3);
        assert_eq!(c.points.len(), 4);
        assert!(c.points.iter().all(|p| p.y == 0.0));
        let c = ControlPolygon::build(&[v2(0.0, 0.0), v2(30.0, 0.0), v2(30.0, 30.0)], &[2.0], 5);
        assert_eq!(c.points.len(), 6);
    }

    #[test]
    fn candidates_cover_the_range() {
        assert_eq!(m_candidates(2.0, 5.0), vec![2.0, 3.0, 4.0, 5.0]);
        assert_eq!(m_candidates(2.5, 4.0), vec![2.5, 3.0, 4.0]);
        assert_eq!(m_candidates(17.0, 17.0), vec![17.0]);
    }
}
