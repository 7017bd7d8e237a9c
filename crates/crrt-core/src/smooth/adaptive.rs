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
    poly: ControlPolygon,
    /// Control window of each span last found clear (to skip re-checks).
    clear: Vec<Option<Vec<Vec2>>>,
}

impl Search<'_> {
    fn spans(&self) -> usize {
        self.poly.points.len() - self.degree
    }

    fn m(&self) -> Vec<f64> {
        self.idx.iter().map(|&i| self.cands[i]).collect()
    }

    fn rebuild(&mut self) {
        self.poly = ControlPolygon::build(self.path, &self.m(), self.degree);
    }

    /// Whether span `j` keeps the radius clear (cached by its control window).
    fn span_ok(&mut self, j: usize) -> bool {
        let p = self.degree;
        let win = &self.poly.points[j..=j + p];
        if self.clear[j].as_deref() == Some(win) {
            return true;
        }
        let poly = power_span_local(p, win, &self.knots[j..=j + 2 * p + 1]);
        let ok = span_free(self.checker, &poly, self.radius, self.step);
        if ok {
            self.clear[j] = Some(win.to_vec());
        }
        ok
    }

    /// The spans corner `k` (path index) takes part in.
    fn corner_spans(&self, k: usize) -> std::ops::RangeInclusive<usize> {
        let c = self.poly.node_index[k];
        c.saturating_sub(self.degree)..=c.min(self.spans() - 1)
    }

    fn corner_ok(&mut self, k: usize) -> bool {
        self.rebuild();
        self.corner_spans(k).all(|j| self.span_ok(j))
    }

    /// Sets corner `k` to the smallest candidate above `idx[k]` (known not clear) that
    /// is clear, assuming clearance is monotone in `m`; `m_max` if none is.
    fn raise(&mut self, k: usize) {
        let last = self.cands.len() - 1;
        let (mut lo, mut hi) = (self.idx[k - 1], last);
        self.idx[k - 1] = hi;
        if !self.corner_ok(k) {
            return;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            self.idx[k - 1] = mid;
            if self.corner_ok(k) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.idx[k - 1] = hi;
        self.rebuild();
    }

    /// Spans that fail the test, in order.
    fn failing_spans(&mut self) -> Vec<usize> {
        self.rebuild();
        (0..self.spans()).filter(|&j| !self.span_ok(j)).collect()
    }
}

/// Runs the search for `path` (validated: ≥ 2 distinct consecutive points, segments
/// clear) with candidate values `cands` (sorted; one value = fixed `m`).
pub(crate) fn search(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    step: f64,
    degree: usize,
    cands: &[f64],
) -> Outcome {
    let n = path.len();
    let corners = n.saturating_sub(2);
    let idx = vec![0; corners];
    let poly = ControlPolygon::build(path, &vec![cands[0]; corners], degree);
    let knots = BSpline::clamped_uniform(poly.points.clone(), degree)
        .knots()
        .to_vec();
    let spans = poly.points.len() - degree;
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
        clear: vec![None; spans],
    };
    let last = cands.len() - 1;
    // Phase 1: corner by corner.
    for k in 1..=corners {
        if !s.corner_ok(k) {
            s.raise(k);
        }
    }
    // Phase 2: verify the whole curve, raise around colliding spans.
    loop {
        let bad = s.failing_spans();
        if bad.is_empty() {
            return Outcome {
                m: s.m(),
                polygon: s.poly,
                free: true,
                failing: None,
            };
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
                        s.idx[nb - 1] = last;
                        progress = true;
                    }
                }
            }
        }
        if !progress {
            s.rebuild();
            let failing = owners.first().copied().or_else(|| {
                // A colliding span without a corner (cannot happen for validated
                // paths): report the nearest node.
                bad.first()
                    .and_then(|&j| s.poly.node[j..].iter().flatten().next().copied())
            });
            return Outcome {
                m: s.m(),
                polygon: s.poly,
                free: false,
                failing,
            };
        }
    }
}
