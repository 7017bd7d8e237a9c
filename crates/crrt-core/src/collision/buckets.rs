//! A uniform grid of buckets over the map, each listing the obstacle rectangles that
//! meet it: the broad phase of small queries (a body point's clearance, a short capsule),
//! where walking the BVH costs more than the few boxes it finds.
//!
//! Written by hand: parry's BVH is the index for long queries (a planner edge, a wide
//! clearance search), and no crate in the dependency set offers a fixed grid of boxes.

use crate::geom::Vec2;

/// Buckets along each side for the smallest bucket (mm); a bucket is at least this
/// wide and at least two map cells.
const MIN_BUCKET_MM: f64 = 16.0;

/// Most buckets in all (a huge map gets larger buckets).
const MAX_BUCKETS: f64 = 1_048_576.0;

/// Most buckets a query may span; a wider one walks the BVH.
pub(super) const MAX_SPAN: usize = 16;

/// The obstacle rectangles listed per bucket.
#[derive(Debug, Clone)]
pub(super) struct Buckets {
    lo: Vec2,
    inv_size: f64,
    cols: usize,
    rows: usize,
    /// Bucket b's rectangles are `items[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    /// Buckets over the map `[lo, hi]` (cells of `resolution` mm) for rectangles
    /// `(min, max)`.
    pub(super) fn new(lo: Vec2, hi: Vec2, resolution: f64, rects: &[(Vec2, Vec2)]) -> Self {
        let (w, h) = ((hi.x - lo.x).max(0.0), (hi.y - lo.y).max(0.0));
        let size = MIN_BUCKET_MM
            .max(2.0 * resolution)
            .max((w * h / MAX_BUCKETS).sqrt());
        let cols = ((w / size).ceil() as usize).max(1);
        let rows = ((h / size).ceil() as usize).max(1);
        let mut buckets = Buckets {
            lo,
            inv_size: 1.0 / size,
            cols,
            rows,
            start: vec![0; cols * rows + 1],
            items: Vec::new(),
        };
        // Count, then fill (one flat list, no vector per bucket).
        let mut count = vec![0u32; cols * rows];
        for &(min, max) in rects {
            buckets.each(min, max, |b| count[b] += 1);
        }
        let mut total = 0;
        for (b, c) in count.iter().enumerate() {
            buckets.start[b] = total;
            total += c;
        }
        buckets.start[cols * rows] = total;
        buckets.items = vec![0; total as usize];
        let mut next = buckets.start[..cols * rows].to_vec();
        for (i, &(min, max)) in rects.iter().enumerate() {
            let (c0, c1, r0, r1) = buckets.range(min, max);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let b = r * cols + c;
                    buckets.items[next[b] as usize] = i as u32;
                    next[b] += 1;
                }
            }
        }
        buckets
    }

    /// The bucket columns and rows `(c0, c1, r0, r1)` (inclusive) the closed box
    /// `[min, max]` meets, clamped to the grid.
    fn range(&self, min: Vec2, max: Vec2) -> (usize, usize, usize, usize) {
        // Saturating casts: below the map gives 0, NaN gives 0.
        let cell = |v: f64, lo: f64, n: usize| (((v - lo) * self.inv_size) as usize).min(n - 1);
        (
            cell(min.x, self.lo.x, self.cols),
            cell(max.x, self.lo.x, self.cols),
            cell(min.y, self.lo.y, self.rows),
            cell(max.y, self.lo.y, self.rows),
        )
    }

    fn each(&self, min: Vec2, max: Vec2, mut f: impl FnMut(usize)) {
        let (c0, c1, r0, r1) = self.range(min, max);
        for r in r0..=r1 {
            for c in c0..=c1 {
                f(r * self.cols + c);
            }
        }
    }

    /// Calls `f` with the index of every rectangle listed in a bucket the closed box
    /// `[min, max]` meets (a rectangle meeting the box is among them; one in several
    /// such buckets comes several times) until `f` returns false; returns false if it
    /// did. `None` (nothing visited) where the box spans more than [`MAX_SPAN`] buckets
    /// or is not finite.
    #[inline]
    pub(super) fn visit(
        &self,
        min: Vec2,
        max: Vec2,
        mut f: impl FnMut(usize) -> bool,
    ) -> Option<bool> {
        if !(min.x.is_finite() && min.y.is_finite() && max.x.is_finite() && max.y.is_finite()) {
            return None;
        }
        let (c0, c1, r0, r1) = self.range(min, max);
        if c1 < c0 || r1 < r0 || (c1 - c0 + 1) * (r1 - r0 + 1) > MAX_SPAN {
            return None;
        }
        for r in r0..=r1 {
            let row = r * self.cols;
            let (s, e) = (
                self.start[row + c0] as usize,
                self.start[row + c1 + 1] as usize,
            );
            for &i in &self.items[s..e] {
                if !f(i as usize) {
                    return Some(false);
                }
            }
        }
        Some(true)
    }
}
