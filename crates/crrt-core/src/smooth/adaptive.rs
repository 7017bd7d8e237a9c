//! The adaptive choice of `m_k` per corner (SPEC §5).
//!
//! A clamped uniform spline's span `j` depends on control points `j..=j+p` only, so a
//! corner's `m_k` (which moves its local nodes `B_k`, `B_k'`) changes a few spans
//! around it; those spans also see the neighbouring corners' local nodes. The search:
//!
//! 1. corner by corner (start to end, with the neighbours' current values), the
//!    smallest candidate `m_k` whose spans are clear, by bisection over the candidates
//!    (a larger `m` pulls the curve towards the collision-free polyline corner);
//! 2. then the whole curve is verified; every corner owning a colliding span is raised
//!    (bisection above its current value), or, already at `m_max`, its neighbours are
//!    raised to `m_max`; repeat until clear or nothing can be raised (failure).
//!
//! Every verdict uses [`span_free`], so "clear" is conservative and the final
//! verification is the same test the result reports.
//!
//! The polygon is kept in place (a new `m_k` moves `B_k`, `B_k'` only) and a span's
//! verdict is remembered until one of its control points moves, so the search does
//! O(log |candidates|) work per corner plus the re-tests its raises cause: linear in
//! the path for a fixed map, where rebuilding the polygon for every test was
//! quadratic.

use super::bspline::{BSpline, power_span_local};
use super::check::span_free;
use super::control::ControlPolygon;
use crate::collision::CollisionChecker;
use crate::geom::Vec2;

/// What the search found.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    /// `m_k` for each corner (path nodes 1..n−1).
    pub m: Vec<f64>,
    /// The control polygon for those values.
    pub polygon: ControlPolygon,
    /// Whether every span passed the clearance test.
    pub free: bool,
    /// A corner (path index) next to a colliding span, if not free.
    pub failing: Option<usize>,
}

struct Search<'a> {
    path: &'a [Vec2],
    checker: &'a CollisionChecker,
    radius: f64,
    step: f64,
    degree: usize,
    cands: &'a [f64],
    knots: Vec<f64>,
    idx: Vec<usize>,
    /// The control polygon for the current `idx`, kept up to date by [`Search::set`].
    poly: ControlPolygon,
    /// Whether `poly` has the plain layout (corners move two points in place).
    plain: bool,
    /// Whether each span is known clear with its current control window.
    clear: Vec<bool>,
    /// Spans whose window changed since they were last found clear (may repeat).
    touched: Vec<usize>,
    /// The work done so far.
    work: Work,
}

/// How much work a search did (counted for the tests of its complexity).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Work {
    /// Span clearance tests run ([`span_free`] calls).
    pub span_tests: usize,
    /// Control points written (the first build, then every move or rebuild).
    pub points_written: usize,
}

impl Search<'_> {
    fn spans(&self) -> usize {
        self.poly.points.len() - self.degree
    }

    fn m(&self) -> Vec<f64> {
        self.idx.iter().map(|&i| self.cands[i]).collect()
    }

    /// Sets corner `k` (path index) to candidate `i`, moving its two local nodes and
    /// forgetting the verdicts of the spans they belong to: O(degree). Polygons too
    /// short for the plain layout (padded, at most a few points) are rebuilt whole.
    fn set(&mut self, k: usize, i: usize) {
        if self.idx[k - 1] == i {
            return;
        }
        self.idx[k - 1] = i;
        if !self.plain {
            self.poly = ControlPolygon::build(self.path, &self.m(), self.degree);
            self.work.points_written += self.poly.points.len();
            self.clear.iter_mut().for_each(|c| *c = false);
            self.touched.extend(0..self.clear.len());
            return;
        }
        let moved = self.poly.set_m(self.path, k, self.cands[i]);
        self.work.points_written += moved.len();
        let last = self.spans() - 1;
        for point in moved {
            for j in point.saturating_sub(self.degree)..=point.min(last) {
                self.clear[j] = false;
                self.touched.push(j);
            }
        }
    }

    /// Whether span `j` keeps the radius clear (remembered while its window is
    /// unchanged).
    fn span_ok(&mut self, j: usize) -> bool {
        if self.clear[j] {
            return true;
        }
        let p = self.degree;
        let win = &self.poly.points[j..=j + p];
        let poly = power_span_local(p, win, &self.knots[j..=j + 2 * p + 1]);
        self.work.span_tests += 1;
        let ok = span_free(self.checker, &poly, self.radius, self.step);
        self.clear[j] = ok;
        ok
    }

    /// The spans corner `k` (path index) takes part in.
    fn corner_spans(&self, k: usize) -> std::ops::RangeInclusive<usize> {
        let c = self.poly.node_index[k];
        c.saturating_sub(self.degree)..=c.min(self.spans() - 1)
    }

    fn corner_ok(&mut self, k: usize) -> bool {
        self.corner_spans(k).all(|j| self.span_ok(j))
    }

    /// Sets corner `k` to the smallest candidate above `idx[k]` (known not clear) that
    /// is clear, assuming clearance is monotone in `m`; `m_max` if none is.
    fn raise(&mut self, k: usize) {
        let last = self.cands.len() - 1;
        let (mut lo, mut hi) = (self.idx[k - 1], last);
        self.set(k, hi);
        if !self.corner_ok(k) {
            return;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            self.set(k, mid);
            if self.corner_ok(k) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.set(k, hi);
    }

    /// Of `spans` (ascending, distinct), those that fail the test.
    fn failing(&mut self, spans: &[usize]) -> Vec<usize> {
        spans
            .iter()
            .copied()
            .filter(|&j| !self.span_ok(j))
            .collect()
    }

    /// The spans whose windows changed since the last call, ascending and distinct.
    fn take_touched(&mut self) -> Vec<usize> {
        let mut t = std::mem::take(&mut self.touched);
        t.sort_unstable();
        t.dedup();
        t
    }
}

/// Runs the search for `path` (validated: ≥ 2 distinct consecutive points, segments
/// clear) with candidate values `cands` (sorted; one value = fixed `m`).
///
/// Work is near-linear in the path's length: changing a corner's `m` moves two control
/// points and re-tests only the spans they belong to, and each verification round
/// re-tests only the spans that changed or failed.
pub(crate) fn search(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    step: f64,
    degree: usize,
    cands: &[f64],
) -> Outcome {
    search_counted(path, checker, radius, step, degree, cands).0
}

/// [`search`], also returning the work it did.
pub(crate) fn search_counted(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    step: f64,
    degree: usize,
    cands: &[f64],
) -> (Outcome, Work) {
    let n = path.len();
    let corners = n.saturating_sub(2);
    let idx = vec![0; corners];
    let poly = ControlPolygon::build(path, &vec![cands[0]; corners], degree);
    let knots = BSpline::clamped_uniform(poly.points.clone(), degree)
        .knots()
        .to_vec();
    let spans = poly.points.len() - degree;
    let plain = poly.is_plain(n);
    let mut s = Search {
        path,
        checker,
        radius,
        step,
        degree,
        cands,
        knots,
        idx,
        poly,
        plain,
        clear: vec![false; spans],
        touched: Vec::new(),
        work: Work::default(),
    };
    s.work.points_written = s.poly.points.len();
    let last = cands.len() - 1;
    // Phase 1: corner by corner.
    for k in 1..=corners {
        if !s.corner_ok(k) {
            s.raise(k);
        }
    }
    // Phase 2: verify the whole curve, raise around colliding spans. Spans known
    // clear with unchanged windows pass without a test; every other span is in
    // `pending` (all of them at first, then those failing or touched by a raise).
    s.touched.clear();
    let mut pending: Vec<usize> = (0..spans).filter(|&j| !s.clear[j]).collect();
    loop {
        let bad = s.failing(&pending);
        if bad.is_empty() {
            debug_assert_eq!(
                s.poly,
                ControlPolygon::build(path, &s.m(), degree),
                "the polygon kept in place differs from a rebuilt one"
            );
            let work = s.work;
            return (
                Outcome {
                    m: s.m(),
                    polygon: s.poly,
                    free: true,
                    failing: None,
                },
                work,
            );
        }
        let mut owners: Vec<usize> = Vec::new();
        for &j in &bad {
            owners.extend(s.poly.corners_in(j, j + degree, n));
        }
        owners.sort_unstable();
        owners.dedup();
        let mut progress = false;
        for &k in &owners {
            if s.idx[k - 1] < last {
                s.raise(k);
                progress = true;
            } else {
                for nb in [k - 1, k + 1] {
                    if nb >= 1 && nb <= corners && s.idx[nb - 1] < last {
                        s.set(nb, last);
                        progress = true;
                    }
                }
            }
        }
        if !progress {
            let failing = owners.first().copied().or_else(|| {
                // A colliding span without a corner (cannot happen for validated
                // paths): report the nearest node.
                bad.first()
                    .and_then(|&j| s.poly.node[j..].iter().flatten().next().copied())
            });
            let work = s.work;
            return (
                Outcome {
                    m: s.m(),
                    polygon: s.poly,
                    free: false,
                    failing,
                },
                work,
            );
        }
        let mut next = s.take_touched();
        next.extend(bad);
        next.sort_unstable();
        next.dedup();
        pending = next;
    }
}
