//! `method = fillet`: straight lines joined by circular arcs, the shapes
//! constant-curvature sections make (SPEC §5).

use super::curve::CurvePoint;
use crate::collision::CollisionChecker;
use crate::geom::fillet::{Arc, arc_free};
use crate::geom::{Vec2, signed_turn, turn_angle, v2};

/// One piece of a fillet curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilletPiece {
    /// A straight line from `start` along the unit vector `dir`.
    Line {
        /// Start point.
        start: Vec2,
        /// Unit direction.
        dir: Vec2,
        /// Length (mm).
        len: f64,
        /// Index of the path node the line runs towards.
        to: usize,
    },
    /// A circular arc turning by `sign·sweep` from heading `heading0`.
    Arc {
        /// Centre of the circle.
        centre: Vec2,
        /// Radius (mm).
        radius: f64,
        /// Polar angle of the start point about the centre.
        phi0: f64,
        /// +1 turning left (counter-clockwise), −1 turning right.
        sign: f64,
        /// Unsigned turning angle (rad), = length / radius.
        sweep: f64,
        /// Heading at the start of the arc.
        heading0: f64,
        /// Index of the path corner the arc rounds.
        corner: usize,
    },
}

impl FilletPiece {
    /// Arc length of the piece.
    pub fn length(&self) -> f64 {
        match *self {
            FilletPiece::Line { len, .. } => len,
            FilletPiece::Arc { radius, sweep, .. } => radius * sweep,
        }
    }

    /// Position, heading and curvature at arc length `x` into the piece.
    fn at(&self, x: f64) -> (Vec2, f64, f64) {
        let pos = self.pos(x);
        match *self {
            FilletPiece::Line { dir, .. } => (pos, dir.y.atan2(dir.x), 0.0),
            FilletPiece::Arc {
                radius,
                sign,
                heading0,
                ..
            } => (pos, wrap(heading0 + sign * x / radius), sign / radius),
        }
    }

    /// Position at arc length `x` into the piece (that of [`FilletPiece::at`]).
    fn pos(&self, x: f64) -> Vec2 {
        match *self {
            FilletPiece::Line { start, dir, .. } => start + dir * x,
            FilletPiece::Arc {
                centre,
                radius,
                phi0,
                sign,
                ..
            } => {
                let phi = phi0 + sign * x / radius;
                centre + v2(phi.cos(), phi.sin()) * radius
            }
        }
    }
}

/// Wraps an angle into (−π, π].
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut a = a % TAU;
    if a <= -PI {
        a += TAU;
    } else if a > PI {
        a -= TAU;
    }
    a
}

/// Lines and arcs through a path that passes the `curvature` turn test for `radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct FilletCurve {
    pieces: Vec<FilletPiece>,
    starts: Vec<f64>,
    length: f64,
    radius: f64,
    path: Vec<Vec2>,
}

impl FilletCurve {
    /// Rounds every corner of `path` (no reversals; consecutive points distinct) with
    /// an arc of `radius`, tangent to both segments at `radius·tan(α/2)` from the
    /// corner. Arcs of exactly `radius` cut least into the corners (a larger radius
    /// cuts further). The caller checks that the tangents fit (the turn test);
    /// overlaps within rounding are clamped.
    pub fn new(path: &[Vec2], radius: f64) -> Self {
        let n = path.len();
        let mut pieces = Vec::with_capacity(2 * n);
        let mut cur = path[0];
        let push_line = |pieces: &mut Vec<FilletPiece>, a: Vec2, b: Vec2, to: usize| {
            let d = b - a;
            let len = d.norm();
            if len > 1e-12 {
                pieces.push(FilletPiece::Line {
                    start: a,
                    dir: d / len,
                    len,
                    to,
                });
            }
        };
        for k in 1..n.saturating_sub(1) {
            let (ui, uo) = (
                (path[k] - path[k - 1]).normalize(),
                (path[k + 1] - path[k]).normalize(),
            );
            let alpha = turn_angle(ui, uo);
            if alpha <= 1e-12 {
                continue;
            }
            let t = radius * (alpha * 0.5).tan();
            // Never start an arc behind the current point (rounding in the turn test).
            let back = (path[k] - cur).dot(&ui).max(0.0);
            let t_in = path[k] - ui * t.min(back);
            push_line(&mut pieces, cur, t_in, k);
            let sign = signed_turn(ui, uo).signum();
            let normal = v2(-ui.y, ui.x) * sign;
            let centre = t_in + normal * radius;
            let rel = t_in - centre;
            pieces.push(FilletPiece::Arc {
                centre,
                radius,
                phi0: rel.y.atan2(rel.x),
                sign,
                sweep: alpha,
                heading0: ui.y.atan2(ui.x),
                corner: k,
            });
            let phi = rel.y.atan2(rel.x) + sign * alpha;
            cur = centre + v2(phi.cos(), phi.sin()) * radius;
        }
        push_line(&mut pieces, cur, path[n - 1], n - 1);
        let mut starts = Vec::with_capacity(pieces.len());
        let mut s = 0.0;
        for p in &pieces {
            starts.push(s);
            s += p.length();
        }
        FilletCurve {
            pieces,
            starts,
            length: s,
            radius,
            path: path.to_vec(),
        }
    }

    /// The pieces, start to end.
    pub fn pieces(&self) -> &[FilletPiece] {
        &self.pieces
    }

    /// The arc radius (mm).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The path the curve rounds.
    pub fn path(&self) -> &[Vec2] {
        &self.path
    }

    /// Total arc length (mm).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Largest |κ| (1/radius if any corner is rounded, else 0).
    pub fn peak_curvature(&self) -> f64 {
        if self
            .pieces
            .iter()
            .any(|p| matches!(p, FilletPiece::Arc { .. }))
        {
            1.0 / self.radius
        } else {
            0.0
        }
    }

    /// The arc-length intervals `[s0, s1]` where `|κ| > threshold`: the arcs, if
    /// `1/radius` exceeds it (exact; touching arcs merged), else none.
    pub fn exceeding(&self, threshold: f64) -> Vec<[f64; 2]> {
        let mut out: Vec<[f64; 2]> = Vec::new();
        if 1.0 / self.radius <= threshold {
            return out;
        }
        for (p, &s0) in self.pieces.iter().zip(&self.starts) {
            if let FilletPiece::Arc { .. } = p {
                let s1 = (s0 + p.length()).min(self.length);
                match out.last_mut() {
                    Some(last) if last[1] >= s0 => last[1] = s1,
                    _ => out.push([s0, s1]),
                }
            }
        }
        out
    }

    /// Position, heading and curvature at arc length `s` (clamped; exact, O(log n)).
    pub fn eval(&self, s: f64) -> CurvePoint {
        let s = if s.is_nan() {
            0.0
        } else {
            s.clamp(0.0, self.length)
        };
        let i = self.starts.partition_point(|&a| a <= s).saturating_sub(1);
        let (pos, heading, curvature) = match self.pieces.get(i) {
            Some(p) => p.at((s - self.starts[i]).min(p.length())),
            None => (self.path[0], 0.0, 0.0),
        };
        CurvePoint {
            s,
            pos,
            heading,
            curvature,
        }
    }

    /// Positions at increasing arc lengths, each exactly [`FilletCurve::eval`]'s, found
    /// by walking the pieces forward instead of searching them.
    pub fn walker(&self) -> FilletWalker<'_> {
        FilletWalker { curve: self, i: 0 }
    }

    /// The first corner (path index) whose arc, or the path segment (reported by its
    /// end corner, or the last node) whose line, does not keep radius `r` clear;
    /// `None` if the whole curve is clear. Conservative: arcs are judged by capsules
    /// around chords inflated by their sagitta, refined down to `step` mm.
    pub fn first_collision(&self, checker: &CollisionChecker, r: f64, step: f64) -> Option<usize> {
        for p in &self.pieces {
            match *p {
                FilletPiece::Line {
                    start,
                    dir,
                    len,
                    to,
                } => {
                    if !checker.segment_free(start, start + dir * len, r) {
                        return Some(to);
                    }
                }
                FilletPiece::Arc {
                    centre,
                    radius,
                    phi0,
                    sign,
                    sweep,
                    corner,
                    ..
                } => {
                    let arc = Arc {
                        centre,
                        radius,
                        phi0,
                        sweep: sign * sweep,
                    };
                    if !arc_free(checker, &arc, r, step) {
                        return Some(corner);
                    }
                }
            }
        }
        None
    }
}

/// A cursor over a [`FilletCurve`] for arc lengths that never decrease
/// ([`FilletCurve::walker`]).
#[derive(Debug, Clone)]
pub struct FilletWalker<'a> {
    curve: &'a FilletCurve,
    /// The piece the last arc length fell in.
    i: usize,
}

impl FilletWalker<'_> {
    /// The position at arc length `s` (clamped), equal to `eval(s).pos`; `s` must not
    /// be below the previous call's (else the answer is that of a later piece).
    pub fn pos(&mut self, s: f64) -> Vec2 {
        let c = self.curve;
        let s = if s.is_nan() {
            0.0
        } else {
            s.clamp(0.0, c.length)
        };
        // The last piece starting at or before `s`, as `eval`'s search finds it.
        while self.i + 1 < c.starts.len() && c.starts[self.i + 1] <= s {
            self.i += 1;
        }
        match c.pieces.get(self.i) {
            Some(p) => p.pos((s - c.starts[self.i]).min(p.length())),
            None => c.path[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_are_continuous_and_arcs_have_the_radius() {
        let path = [
            v2(0.0, 0.0),
            v2(300.0, 0.0),
            v2(400.0, 300.0),
            v2(100.0, 500.0),
            v2(600.0, 600.0),
        ];
        let r = 60.0;
        let c = FilletCurve::new(&path, r);
        let mut s = 0.0;
        for w in c.pieces().windows(2) {
            s += w[0].length();
            let end = w[0].at(w[0].length());
            let start = w[1].at(0.0);
            assert!((end.0 - start.0).norm() < 1e-9, "position jump at s={s}");
            assert!(wrap(end.1 - start.1).abs() < 1e-12, "heading jump at s={s}");
        }
        for p in c.pieces() {
            if let FilletPiece::Arc { radius, .. } = p {
                assert_eq!(*radius, r);
            }
        }
        assert_eq!(c.eval(0.0).pos, path[0]);
        assert!((c.eval(c.length()).pos - path[4]).norm() < 1e-9);
        // Shorter than the polyline, and curvature is 0 or ±1/r.
        assert!(c.length() < crate::geom::polyline_length(&path));
        for k in 0..=200 {
            let q = c.eval(c.length() * k as f64 / 200.0);
            assert!(q.curvature == 0.0 || (q.curvature.abs() - 1.0 / r).abs() < 1e-15);
        }
    }

    #[test]
    fn the_walker_gives_evals_positions_bit_for_bit() {
        // Lines and arcs, a corner of zero turn (no arc) and the ends, at a spacing that
        // puts samples on piece boundaries and repeats some.
        let path = [
            v2(0.0, 0.0),
            v2(300.0, 0.0),
            v2(400.0, 300.0),
            v2(500.0, 600.0),
            v2(100.0, 800.0),
            v2(600.0, 900.0),
        ];
        let c = FilletCurve::new(&path, 60.0);
        let mut at: Vec<f64> = (0..=700).map(|k| c.length() * k as f64 / 697.0).collect();
        at.extend(c.starts.iter().copied());
        at.extend([c.length(), c.length() + 5.0]);
        at.sort_by(f64::total_cmp);
        let mut walk = c.walker();
        for s in [-1.0, 0.0].into_iter().chain(at) {
            assert_eq!(walk.pos(s), c.eval(s).pos, "at s = {s}");
        }
        // A path of one repeated point has no pieces: its point, as eval gives.
        let dot = FilletCurve::new(&[v2(1.0, 2.0), v2(1.0, 2.0)], 60.0);
        assert_eq!(dot.walker().pos(3.0), dot.eval(3.0).pos);
    }

    #[test]
    fn wrap_range() {
        assert_eq!(wrap(std::f64::consts::PI), std::f64::consts::PI);
        assert!((wrap(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-15);
        assert!((wrap(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-15);
    }
}
