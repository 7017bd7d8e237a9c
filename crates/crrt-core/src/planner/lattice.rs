//! A hybrid-A* heading lattice for the `curvature` turn test: states (x, y, heading),
//! motions that go straight or turn along arcs of radius slightly above R_min, one state
//! kept per (x, y, heading) bin. Used when continuum-RRT*'s tree stalls (an (x, y) tree
//! keeps one heading per node, so a region first reached with a bad heading blocks every
//! better arrival), and, when it runs out of states, to certify at its resolution that
//! no curvature-bounded path exists. A bin keeps the first state to reach it, so the
//! search's answer depends on the end it grows from: where the start's heading is free,
//! the planner grows a second search from the goal before it says there is no path.
//!
//! Every motion becomes one polyline corner (the arc's tangent lines meet there), so the
//! lattice path is a polyline whose fillets of radius R_min are (up to the radius slack)
//! the lattice's own arcs. A motion passes the planner's own tests: its polyline legs
//! and the fillet arc of radius R_min keep the body radius clear (judged first by the
//! [`ClearanceField`] bound, with the arc's stand-off from the legs added, else by the
//! exact checker), so the lattice is as strict as the tree and no stricter. The finished
//! polyline is checked again with the exact tests (segments, tangent lengths, fillet
//! arcs).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::clearance::ClearanceField;
use super::turn::TurnTest;
use crate::collision::CollisionChecker;
use crate::geom::fillet::{ARC_CHECK_STEP, arc_free, corner_arc};
use crate::geom::{Vec2, v2};
use crate::map::GridMap;

/// Position bin of the lattice (mm), unless the map needs coarser bins (see
/// [`MAX_BINS`]).
pub const LATTICE_CELL: f64 = 10.0;
/// Heading bins per turn (10°; 5° bins expanded twice the states for the same answers
/// on the hand-made and generated maps, see BENCHMARKS.md).
pub const LATTICE_HEADINGS: usize = 36;
/// Heading bins one turning motion sweeps (10° per motion).
const TURN_BINS: usize = 1;
/// Lattice arcs have radius R_min·(1 + slack), so the polyline's corners fit the
/// tangent lengths of R_min with room for rounding.
const RADIUS_SLACK: f64 = 1e-3;
/// Most (x, y, heading) bins; larger maps get coarser position bins.
pub const MAX_BINS: usize = 8_000_000;
/// Default weight of the distance-to-goal heuristic (1 = A*; above 1 trades length for
/// speed, the node optimisation then shortens the path).
pub const HEURISTIC_WEIGHT: f64 = 1.5;

/// What the lattice search found.
#[derive(Debug, Clone, PartialEq)]
pub enum LatticeOutcome {
    /// A polyline from start to goal that passes the planner's exact tests.
    Path(Vec<Vec2>),
    /// Every reachable bin was expanded without reaching the goal.
    Exhausted {
        /// The expanded position nearest the goal.
        nearest: Vec2,
        /// Its distance from the goal (mm).
        distance: f64,
    },
    /// A path was found that the exact tests refuse (a clearance within the lattice's
    /// margin of the body radius); the caller falls back to the tree.
    Refused,
}

/// The lattice's resolution, for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Position bin (mm).
    pub cell: f64,
    /// Heading bin (degrees).
    pub heading_deg: f64,
}

struct Node {
    p: Vec2,
    k: usize,
    g: f64,
    parent: u32,
    /// The polyline corner the motion into this node made (none for straight motions).
    corner: Option<Vec2>,
}

/// One search (see the module docs).
pub struct Lattice<'a> {
    field: &'a ClearanceField<'a>,
    checker: &'a CollisionChecker,
    turn: TurnTest,
    radius: f64,
    lo: Vec2,
    pub(super) cell: f64,
    pub(super) nx: usize,
    pub(super) ny: usize,
    /// Unit heading vectors, `h0 + k·2π/H`.
    pub(super) dirs: Vec<Vec2>,
    /// Lattice arc radius.
    pub(super) r_lat: f64,
    /// Tangent length of one turning motion.
    tan_step: f64,
    /// Length of a straight motion (= the arc length of a turning one).
    pub(super) len_step: f64,
    /// How far a turning motion's arc stands off its polyline corner (mm).
    bulge: f64,
    /// Heuristic weight.
    weight: f64,
}

impl<'a> Lattice<'a> {
    /// A lattice on `map` for body radius `radius` and turn test `turn` (its
    /// `min_radius`); headings are offset so that `start_heading` (if any) is a bin.
    pub fn new(
        map: &GridMap,
        field: &'a ClearanceField<'a>,
        checker: &'a CollisionChecker,
        turn: TurnTest,
        radius: f64,
        start_heading: Option<f64>,
    ) -> Self {
        let (lo, hi) = map.bounds();
        let size = hi - lo;
        let per_bin_area = size.x * size.y * LATTICE_HEADINGS as f64 / MAX_BINS as f64;
        let cell = LATTICE_CELL.max(per_bin_area.sqrt());
        let nx = ((size.x / cell).ceil() as usize).max(1);
        let ny = ((size.y / cell).ceil() as usize).max(1);
        let h0 = start_heading.unwrap_or(0.0);
        let dh = std::f64::consts::TAU / LATTICE_HEADINGS as f64;
        let dirs = (0..LATTICE_HEADINGS)
            .map(|k| {
                let a = h0 + k as f64 * dh;
                v2(a.cos(), a.sin())
            })
            .collect();
        let r_lat = turn.min_radius * (1.0 + RADIUS_SLACK);
        let sweep = TURN_BINS as f64 * dh;
        Lattice {
            field,
            checker,
            turn,
            radius,
            lo,
            cell,
            nx,
            ny,
            dirs,
            r_lat,
            tan_step: r_lat * (0.5 * sweep).tan(),
            len_step: r_lat * sweep,
            bulge: r_lat * (1.0 / (0.5 * sweep).cos() - 1.0),
            weight: HEURISTIC_WEIGHT,
        }
    }

    /// The same lattice with heuristic weight `w` (≥ 1; 1 gives the shortest lattice path
    /// up to the goal connection, at more expansions).
    pub fn with_weight(mut self, w: f64) -> Self {
        self.weight = w.max(1.0);
        self
    }

    /// The resolution in effect.
    pub fn resolution(&self) -> Resolution {
        Resolution {
            cell: self.cell,
            heading_deg: 360.0 / LATTICE_HEADINGS as f64,
        }
    }

    pub(super) fn bin(&self, p: Vec2, k: usize) -> Option<usize> {
        let (fx, fy) = ((p.x - self.lo.x) / self.cell, (p.y - self.lo.y) / self.cell);
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then(|| (iy * self.nx + ix) * LATTICE_HEADINGS + k)
    }

    /// Whether a straight motion keeps the body radius clear: the distance-transform
    /// bound first (cheap, conservative by up to 2.1 cells), the exact test where it is
    /// not conclusive.
    pub(super) fn straight_clear(&self, a: Vec2, b: Vec2) -> bool {
        self.field.segment_clear(a, b, self.radius) || self.checker.segment_free(a, b, self.radius)
    }

    /// The exact test of a (long) segment for the body radius, skipped where the
    /// distance transform already shows it blocked ([`ClearanceField::segment_blocked`],
    /// never wrong): the exact test's answer. For the goal connections, which mostly
    /// cross obstacles from far away (short motions beside walls gain nothing).
    fn segment_free(&self, a: Vec2, b: Vec2) -> bool {
        !self.field.segment_blocked(a, b, self.radius)
            && self.checker.segment_free(a, b, self.radius)
    }

    /// Whether a turning motion (legs `p`–`c`–`q`) passes: the bound with the arc's
    /// stand-off added (every arc point lies within it of a leg, and clearance is
    /// 1-Lipschitz), else the exact legs and the exact fillet arc of radius R_min.
    pub(super) fn turn_clear(&self, p: Vec2, c: Vec2, q: Vec2) -> bool {
        let r = self.radius;
        if self.field.segment_clear(p, c, r + self.bulge)
            && self.field.segment_clear(c, q, r + self.bulge)
        {
            return true;
        }
        self.checker.segment_free(p, c, r)
            && self.checker.segment_free(c, q, r)
            && corner_arc(c, c - p, q - c, self.turn.min_radius)
                .is_none_or(|a| arc_free(self.checker, &a, r, ARC_CHECK_STEP))
    }

    /// The motions from (`p`, `k`): (end point, heading, corner, cost).
    fn motions(
        &self,
        p: Vec2,
        k: usize,
    ) -> impl Iterator<Item = (Vec2, usize, Option<Vec2>, f64)> + '_ {
        let h = LATTICE_HEADINGS;
        [0usize, TURN_BINS, h - TURN_BINS]
            .into_iter()
            .filter_map(move |dk| {
                let u = self.dirs[k];
                if dk == 0 {
                    let q = p + u * self.len_step;
                    return self
                        .straight_clear(p, q)
                        .then_some((q, k, None, self.len_step));
                }
                let k2 = (k + dk) % h;
                let c = p + u * self.tan_step;
                let q = c + self.dirs[k2] * self.tan_step;
                self.turn_clear(p, c, q)
                    .then_some((q, k2, Some(c), self.len_step))
            })
    }

    /// A final turn along the lattice radius and a straight line from (`p`, `k`) to the
    /// goal, checked exactly: the corner it makes (if any) and the length it adds.
    pub(super) fn connect(&self, p: Vec2, k: usize, goal: Vec2) -> Option<(Option<Vec2>, f64)> {
        let u = self.dirs[k];
        let d0 = goal - p;
        let dist = d0.norm();
        if dist == 0.0 {
            return None;
        }
        let mut best: Option<(Option<Vec2>, f64)> = None;
        // Straight ahead.
        let cross = u.x * d0.y - u.y * d0.x;
        if cross.abs() <= 1e-9 * dist && u.dot(&d0) > 0.0 && self.segment_free(p, goal) {
            return Some((None, dist));
        }
        for s in [1.0f64, -1.0] {
            let n = v2(-u.y, u.x) * s;
            let o = p + n * self.r_lat;
            let d = goal - o;
            let dn = d.norm();
            if dn <= self.r_lat * (1.0 + 1e-9) {
                continue;
            }
            let psi = d.y.atan2(d.x);
            let phi = psi + (s * self.r_lat / dn).asin();
            let h = u.y.atan2(u.x);
            let beta = (s * (phi - h)).rem_euclid(std::f64::consts::TAU);
            if beta >= std::f64::consts::PI - 1e-3 || beta <= 1e-12 {
                continue;
            }
            let c = p + u * (self.r_lat * (0.5 * beta).tan());
            let out = goal - c;
            let cost = (c - p).norm() + out.norm();
            if best.as_ref().is_some_and(|b| b.1 <= cost) {
                continue;
            }
            // The long leg to the goal first: it is the one that mostly crosses an
            // obstacle (the order changes no answer, only how soon a refusal comes).
            let ok = self.segment_free(c, goal)
                && self.segment_free(p, c)
                && corner_arc(c, u, out, self.turn.min_radius)
                    .is_none_or(|a| arc_free(self.checker, &a, self.radius, ARC_CHECK_STEP));
            if ok {
                best = Some((Some(c), cost));
            }
        }
        best
    }

    /// Searches from `start` to `goal` (`start_heading`: whether the start's heading is
    /// fixed to bin 0; otherwise the start may leave at any heading bin).
    pub fn search(&self, start: Vec2, goal: Vec2, start_heading: bool) -> LatticeOutcome {
        let total = self.nx * self.ny * LATTICE_HEADINGS;
        let mut closed = vec![false; total];
        let mut best_g = vec![f32::INFINITY; total];
        let mut nodes: Vec<Node> = Vec::new();
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        let key = |g: f64, p: Vec2| (g + self.weight * (goal - p).norm()).to_bits();
        let heads = if start_heading { 1 } else { LATTICE_HEADINGS };
        for k in 0..heads {
            nodes.push(Node {
                p: start,
                k,
                g: 0.0,
                parent: u32::MAX,
                corner: None,
            });
            heap.push(Reverse((key(0.0, start), (nodes.len() - 1) as u32)));
        }
        let connect_range = 4.0 * self.r_lat;
        let mut nearest = (f64::INFINITY, start);
        while let Some(Reverse((_, id))) = heap.pop() {
            let (p, k, g) = {
                let n = &nodes[id as usize];
                (n.p, n.k, n.g)
            };
            let Some(b) = self.bin(p, k) else { continue };
            if closed[b] {
                continue;
            }
            closed[b] = true;
            let dg = (goal - p).norm();
            if dg < nearest.0 {
                nearest = (dg, p);
            }
            if dg <= connect_range
                && let Some((corner, _)) = self.connect(p, k, goal)
            {
                let path = self.polyline(&nodes, id, corner, goal);
                return if self.valid(&path, start_heading.then_some(self.dirs[0])) {
                    LatticeOutcome::Path(path)
                } else {
                    LatticeOutcome::Refused
                };
            }
            for (q, k2, corner, cost) in self.motions(p, k) {
                let Some(b2) = self.bin(q, k2) else { continue };
                let g2 = g + cost;
                if closed[b2] || g2 as f32 >= best_g[b2] {
                    continue;
                }
                best_g[b2] = g2 as f32;
                nodes.push(Node {
                    p: q,
                    k: k2,
                    g: g2,
                    parent: id,
                    corner,
                });
                heap.push(Reverse((key(g2, q), (nodes.len() - 1) as u32)));
            }
        }
        LatticeOutcome::Exhausted {
            nearest: nearest.1,
            distance: nearest.0,
        }
    }

    fn polyline(&self, nodes: &[Node], last: u32, corner: Option<Vec2>, goal: Vec2) -> Vec<Vec2> {
        let mut rev = vec![goal];
        rev.extend(corner);
        let mut id = last;
        while id != u32::MAX {
            let n = &nodes[id as usize];
            if n.parent == u32::MAX {
                rev.push(n.p);
            } else if let Some(c) = n.corner {
                rev.push(c);
            }
            id = n.parent;
        }
        rev.reverse();
        rev
    }

    /// The planner's exact tests: segments clear, tangent lengths fit, fillet arcs clear.
    pub(super) fn valid(&self, path: &[Vec2], start_dir: Option<Vec2>) -> bool {
        path.windows(2)
            .all(|w| self.checker.segment_free(w[0], w[1], self.radius))
            && self.turn.path_ok(path, start_dir)
            && path.windows(3).all(|w| {
                self.turn
                    .fillet_free(self.checker, self.radius, w[1], w[1] - w[0], w[2] - w[1])
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::fillet::DEFAULT_MIN_TURN_RADIUS;
    use crate::planner::TurnConstraint;

    fn turn() -> TurnTest {
        TurnTest {
            kind: TurnConstraint::Curvature,
            max_turn: std::f64::consts::PI,
            min_radius: DEFAULT_MIN_TURN_RADIUS,
        }
    }

    #[test]
    fn a_goal_behind_a_fixed_start_heading_takes_a_u_turn() {
        let map = GridMap::new(700, 500, 1.0, [0.0, 0.0], vec![false; 700 * 500]).unwrap();
        let (checker, field) = (CollisionChecker::new(&map), ClearanceField::new(&map));
        let (s, g) = (v2(350.0, 100.0), v2(150.0, 100.0));
        let lat = Lattice::new(&map, &field, &checker, turn(), 10.0, Some(0.0));
        let LatticeOutcome::Path(p) = lat.search(s, g, true) else {
            panic!("no path");
        };
        assert_eq!((p[0], *p.last().unwrap()), (s, g));
        assert!(turn().path_ok(&p, Some(v2(1.0, 0.0))));
        // It must swing out to the right of the start (east) before coming back.
        assert!(
            p.iter()
                .any(|q| q.x > 350.0 + DEFAULT_MIN_TURN_RADIUS * 0.9)
        );
    }

    #[test]
    fn a_closed_corridor_corner_exhausts_the_lattice() {
        // A 300 × 300 mm room above a 40 mm corridor that turns by 90° into a pocket.
        let (w, h) = (600usize, 600usize);
        let mut occ = vec![true; w * h];
        for row in 0..h {
            for col in 0..w {
                let (x, y) = (col as f64 + 0.5, (h - 1 - row) as f64 + 0.5);
                let room = y >= 300.0;
                let down = (280.0..320.0).contains(&x) && (100.0..300.0).contains(&y);
                let side = (280.0..500.0).contains(&x) && (100.0..140.0).contains(&y);
                if room || down || side {
                    occ[row * w + col] = false;
                }
            }
        }
        let map = GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap();
        let (checker, field) = (CollisionChecker::new(&map), ClearanceField::new(&map));
        let lat = Lattice::new(&map, &field, &checker, turn(), 10.0, None);
        let (s, g) = (v2(100.0, 500.0), v2(470.0, 120.0));
        assert_eq!(
            field.radius_reach(s, g, 10.0),
            super::super::RadiusReach::Reachable
        );
        match lat.search(s, g, false) {
            LatticeOutcome::Exhausted { nearest, .. } => {
                assert!((270.0..330.0).contains(&nearest.x), "{nearest:?}");
            }
            other => panic!("{other:?}"),
        }
    }
}
