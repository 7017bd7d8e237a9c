//! The discretised body (Eqs. 13–15): points every `spacing` mm along connectors and
//! arcs, base to tip, each with its arc-length position `d_k` along the body.
//!
//! The layout (how many points, where along each piece, their `d_k`) depends only on
//! the [`Robot`], so it is computed once in a [`BodyLayout`]; only the positions depend
//! on the bends. The planar evaluation is the hot loop of follow-the-leader tracking
//! and needs O(1) trigonometric calls per section: along an arc the chord between
//! consecutive points has constant length and rotates by a constant angle, so each
//! point is one vector addition and one 2×2 rotation away from an earlier one.

use nalgebra::{IsometryMatrix3, Point3, Translation3, Vector3};

use super::planar::{Pose2, rotate};
use super::robot::Robot;
use super::section::{Bend, arc_point, section_transform};
use super::series::sin_cos_sinc;
use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};

/// Relative slack below which a piece length counts as a multiple of the spacing
/// (so `300 / 5` gives exactly 60 steps despite rounding).
const MULTIPLE_SLACK: f64 = 1e-9;

/// Number of body points a straight or curved piece of length `len` contributes after
/// its start: points at `spacing, 2·spacing, …` and always one exactly at `len`
/// (0 for an empty piece).
pub(crate) fn piece_point_count(len: f64, spacing: f64) -> usize {
    if len > 0.0 {
        ((len / spacing - MULTIPLE_SLACK).ceil() as usize).max(1)
    } else {
        0
    }
}

/// Local offsets (arc length from the piece's start) of a piece's points; the last one
/// is exactly `len`.
fn piece_offsets(len: f64, spacing: f64) -> Vec<f64> {
    let n = piece_point_count(len, spacing);
    (1..=n)
        .map(|i| if i == n { len } else { i as f64 * spacing })
        .collect()
}

/// Where the discretised body points of a robot lie along its backbone.
///
/// Point 0 is the base (d = 0). Each section then contributes its connector's points
/// (at `spacing, 2·spacing, …` and exactly at the connector's end) and its arc's
/// points (likewise, ending exactly at the section end). The last point is the tip,
/// at `d = ℓ = n·(c + L)`. For the default robot that is 1 + 4·(3 + 60) = 253 points:
///
/// ```
/// use crrt_core::kinematics::{Pose2, Robot};
/// let robot = Robot::default();
/// let layout = robot.body_layout().unwrap();
/// assert_eq!(layout.len(), 253);
/// assert_eq!(layout.d()[0], 0.0);
/// assert_eq!(layout.d()[252], 1260.0);
/// let mut points = Vec::new();
/// let tip = layout
///     .planar_into(Pose2::new(0.0, 0.0, 0.0), &[0.5, -0.5, 0.0, 1.0], &mut points)
///     .unwrap();
/// assert_eq!(points.len(), 253);
/// assert_eq!(points[252], tip.position());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BodyLayout {
    sections: usize,
    connector_length: f64,
    arc_length: f64,
    spacing: f64,
    connector_s: Vec<f64>,
    arc_s: Vec<f64>,
    d: Vec<f64>,
    section_ends: Vec<usize>,
}

/// Where one section of a planar body pass starts: the index of its first point (its
/// connector's first) and the pose of the previous section's end (the base for the
/// first section). See [`BodyLayout::planar_visit_recording`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionStart {
    /// Index of the section's first body point.
    pub k: usize,
    /// Position the section starts from (mm).
    pub pos: Vec2,
    /// Heading the section starts with (rad).
    pub heading: f64,
}

impl BodyLayout {
    /// The layout of `robot` (validated first).
    pub fn new(robot: &Robot) -> Result<Self> {
        robot.validate()?;
        let (c, l, h) = (robot.connector_length, robot.arc_length, robot.spacing);
        let connector_s = piece_offsets(c, h);
        let arc_s = piece_offsets(l, h);
        let per_section = connector_s.len() + arc_s.len();
        let mut d = Vec::with_capacity(1 + robot.sections * per_section);
        let mut section_ends = Vec::with_capacity(robot.sections);
        d.push(0.0);
        let section = c + l;
        for j in 0..robot.sections {
            let offset = j as f64 * section;
            d.extend(connector_s.iter().map(|s| offset + s));
            d.extend(arc_s[..arc_s.len() - 1].iter().map(|s| offset + c + s));
            d.push((j + 1) as f64 * section);
            section_ends.push(d.len() - 1);
        }
        Ok(BodyLayout {
            sections: robot.sections,
            connector_length: c,
            arc_length: l,
            spacing: h,
            connector_s,
            arc_s,
            d,
            section_ends,
        })
    }

    /// Number of body points (base and tip included).
    pub fn len(&self) -> usize {
        self.d.len()
    }

    /// Always false: a layout holds at least the base and one section end.
    pub fn is_empty(&self) -> bool {
        self.d.is_empty()
    }

    /// Number of sections.
    pub fn sections(&self) -> usize {
        self.sections
    }

    /// Arc-length position `d_k` of every point along the body (mm), increasing from 0
    /// at the base to ℓ at the tip; consecutive values differ by at most `spacing`.
    pub fn d(&self) -> &[f64] {
        &self.d
    }

    /// Index of the point at the end of each section (the last one is the tip).
    pub fn section_ends(&self) -> &[usize] {
        &self.section_ends
    }

    /// Calls `visit(k, P_k)` for every body point in order (k = 0 is the base) for
    /// planar bends `betas` from the base pose `base`, and returns the tip pose.
    ///
    /// Contract: allocation-free; O(1) trigonometric calls per section. Point k lies at
    /// arc length `d()[k]` along the backbone given by
    /// [`Robot::planar_forward`](super::Robot::planar_forward), within ~1e-12 relative
    /// (interior arc points are accumulated by rotating the constant chord); section
    /// ends are bit-identical to `planar_forward`. Bends are used as given.
    /// Errors: `betas.len() != sections`.
    #[inline]
    pub fn planar_visit<F: FnMut(usize, Vec2)>(
        &self,
        base: Pose2,
        betas: &[f64],
        visit: F,
    ) -> Result<Pose2> {
        self.planar_visit_recording(base, betas, &mut [], visit)
    }

    /// [`BodyLayout::planar_visit`] that also writes where each section starts into
    /// `starts` (as many as it holds, base first), so a later pass with only bends
    /// `j..` changed can resume from `starts[j]` ([`BodyLayout::planar_visit_from`]).
    #[inline]
    pub fn planar_visit_recording<F: FnMut(usize, Vec2)>(
        &self,
        base: Pose2,
        betas: &[f64],
        starts: &mut [SectionStart],
        mut visit: F,
    ) -> Result<Pose2> {
        self.check_count(betas.len())?;
        let pos = base.position();
        visit(0, pos);
        let start = SectionStart {
            k: 1,
            pos,
            heading: base.heading,
        };
        // `go` never stops the pass, so it always ends at the tip.
        let mut go = |k, p| {
            visit(k, p);
            true
        };
        Ok(self
            .sections_from(0, start, betas, starts, &mut go)
            .unwrap_or(base))
    }

    /// The tip pose of [`BodyLayout::planar_visit`] for `betas` from `base`, bit for
    /// bit, without the points between the section ends (the same operations per
    /// section: two trigonometric calls).
    /// Errors: `betas.len() != sections`.
    #[inline]
    pub fn planar_tip(&self, base: Pose2, betas: &[f64]) -> Result<Pose2> {
        self.check_count(betas.len())?;
        let (c, l) = (self.connector_length, self.arc_length);
        let (mut pos, mut psi) = (base.position(), base.heading);
        for &beta in betas {
            let (sp, cp) = psi.sin_cos();
            let dir = v2(cp, sp);
            let start = pos + dir * c;
            let (sb, cb, chord) = sin_cos_sinc(0.5 * beta);
            pos = start + rotate(dir, cb, sb) * (l * chord);
            psi += beta;
        }
        Ok(Pose2::at(pos, psi))
    }

    /// [`BodyLayout::planar_visit`] that stops once `visit` returns false: the points
    /// visited until then are [`BodyLayout::planar_visit`]'s, bit for bit, and the
    /// tip pose is `None` when it stopped (for a cost that can stop once it knows it
    /// is no better than a bound).
    /// Errors: `betas.len() != sections`.
    #[inline]
    pub fn planar_visit_while<F: FnMut(usize, Vec2) -> bool>(
        &self,
        base: Pose2,
        betas: &[f64],
        mut visit: F,
    ) -> Result<Option<Pose2>> {
        self.check_count(betas.len())?;
        let pos = base.position();
        if !visit(0, pos) {
            return Ok(None);
        }
        let start = SectionStart {
            k: 1,
            pos,
            heading: base.heading,
        };
        Ok(self.sections_from(0, start, betas, &mut [], &mut visit))
    }

    /// The pass of [`BodyLayout::planar_visit`] from section `from` on: `start` must be
    /// where a pass with the same bends before `from` started that section (recorded by
    /// [`BodyLayout::planar_visit_recording`]). Visits points `start.k..` only, each
    /// bit-identical to the whole pass's, and returns the tip pose.
    /// Errors: `betas.len() != sections`.
    #[inline]
    pub fn planar_visit_from<F: FnMut(usize, Vec2)>(
        &self,
        from: usize,
        start: SectionStart,
        betas: &[f64],
        mut visit: F,
    ) -> Result<Pose2> {
        self.check_count(betas.len())?;
        // `go` never stops the pass, so it always ends at the tip.
        let mut go = |k, p| {
            visit(k, p);
            true
        };
        let base = Pose2::at(start.pos, start.heading);
        Ok(self
            .sections_from(from, start, betas, &mut [], &mut go)
            .unwrap_or(base))
    }

    /// Sections `from..` of a body pass from `start`, recording the starts of those
    /// `starts` holds; the tip pose, or `None` once `visit` returned false (then no
    /// further point is visited).
    #[inline(always)]
    fn sections_from<F: FnMut(usize, Vec2) -> bool>(
        &self,
        from: usize,
        start: SectionStart,
        betas: &[f64],
        starts: &mut [SectionStart],
        visit: &mut F,
    ) -> Option<Pose2> {
        let (c, l, h) = (self.connector_length, self.arc_length, self.spacing);
        let uniform = self.arc_s.len() - 1;
        let mut pos = start.pos;
        let mut psi = start.heading;
        let mut k = start.k;
        for (j, &beta) in betas.iter().enumerate().skip(from) {
            if let Some(slot) = starts.get_mut(j) {
                *slot = SectionStart {
                    k,
                    pos,
                    heading: psi,
                };
            }
            let (sp, cp) = psi.sin_cos();
            let dir = v2(cp, sp);
            for &s in &self.connector_s {
                if !visit(k, pos + dir * s) {
                    return None;
                }
                k += 1;
            }
            let start = pos + dir * c;
            if uniform > 0 {
                // Chord m (from point m to m + 1) has length h·sinc(δ/2) and direction
                // ψ + (m + ½)·δ. Even and odd chords are advanced by 2δ in two
                // independent chains, which halves the loop's dependency latency.
                // One sin_cos, of δ/2, gives the first chord (the heading turned by
                // δ/2) and, by double angles, the turns by δ and 2δ.
                let delta = beta * (h / l);
                let (sh, ch, chord) = sin_cos_sinc(0.5 * delta);
                let (sd, cd) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
                let (s2, c2) = (2.0 * sd * cd, 1.0 - 2.0 * sd * sd);
                let mut even = rotate(dir, ch, sh) * (h * chord);
                let mut odd = rotate(even, cd, sd);
                let mut p = start;
                for _ in 0..uniform / 2 {
                    p += even;
                    if !visit(k, p) {
                        return None;
                    }
                    p += odd;
                    if !visit(k + 1, p) {
                        return None;
                    }
                    k += 2;
                    even = rotate(even, c2, s2);
                    odd = rotate(odd, c2, s2);
                }
                if uniform % 2 == 1 {
                    p += even;
                    if !visit(k, p) {
                        return None;
                    }
                    k += 1;
                }
            }
            // Same operations as `planar_section_end`, so section ends match it exactly.
            let (sb, cb, chord) = sin_cos_sinc(0.5 * beta);
            pos = start + rotate(dir, cb, sb) * (l * chord);
            psi += beta;
            if !visit(k, pos) {
                return None;
            }
            k += 1;
        }
        debug_assert_eq!(k, self.len());
        Some(Pose2::at(pos, psi))
    }

    /// The derivatives `jac[j][k] = ∂P_k/∂β_j` of the planar body points of a pass with
    /// `betas` (whose points are `point(k)` and whose section starts it recorded in
    /// `starts`, see [`BodyLayout::planar_visit_recording`]), in closed form, for
    /// `k ≥ starts[j].k`; the entries before (points section j does not move) are left
    /// as they are. `jac` holds a column of [`BodyLayout::len`] entries per section
    /// (fewer panic).
    ///
    /// A bend moves the points of its own arc (at arc length σ into an arc of length L
    /// and bend β, tangent u(σ), from the arc's start A: `(σ·u(σ) − (P − A))/β`, or its
    /// series in θ = βσ/L, `(σ²/L)·(n·(1/2 − θ²/8) − t·(θ/3 − θ³/30))` with t, n the
    /// start's tangent and normal, where |β| < 1e-3) and turns everything after the arc
    /// about its end E: `∂E/∂β + perp(P − E)`. Trigonometric calls: at most three per
    /// section.
    pub fn planar_jacobian(
        &self,
        betas: &[f64],
        starts: &[SectionStart],
        point: impl Fn(usize) -> Vec2,
        jac: &mut [Vec<Vec2>],
    ) {
        let (c, l, h) = (self.connector_length, self.arc_length, self.spacing);
        let perp = |v: Vec2| v2(-v.y, v.x);
        let n_points = self.len();
        for (j, (&beta, start)) in betas.iter().zip(starts).enumerate() {
            let col = &mut jac[j];
            let (sp, cp) = start.heading.sin_cos();
            let t = v2(cp, sp);
            let normal = perp(t);
            let first_arc = start.k + self.connector_s.len();
            col[start.k..first_arc].fill(Vec2::zeros());
            let end = self.section_ends[j];
            if beta.abs() < 1e-3 {
                for (k, &sigma) in (first_arc..=end).zip(&self.arc_s) {
                    let theta = beta * sigma / l;
                    let along = theta / 3.0 - theta * theta * theta / 30.0;
                    let across = 0.5 - theta * theta / 8.0;
                    col[k] = (normal * across - t * along) * (sigma * sigma / l);
                }
            } else {
                let a = start.pos + t * c;
                let (sd, cd) = (beta * (h / l)).sin_cos();
                let mut u = t;
                for (k, &sigma) in (first_arc..end).zip(&self.arc_s) {
                    u = rotate(u, cd, sd);
                    col[k] = (u * sigma - (point(k) - a)) / beta;
                }
                let (sb, cb) = beta.sin_cos();
                col[end] = (rotate(t, cb, sb) * l - (point(end) - a)) / beta;
            }
            let turn = col[end] - perp(point(end));
            for (k, d) in col.iter_mut().enumerate().take(n_points).skip(end + 1) {
                *d = perp(point(k)) + turn;
            }
        }
    }

    /// Fills `out` with the planar body points (see [`BodyLayout::planar_visit`]) and
    /// returns the tip pose. `out` is cleared first; once its capacity is `len()` no
    /// allocation happens.
    pub fn planar_into(&self, base: Pose2, betas: &[f64], out: &mut Vec<Vec2>) -> Result<Pose2> {
        out.clear();
        out.reserve(self.len());
        self.planar_visit(base, betas, |_, p| out.push(p))
    }

    /// The planar body points in a new vector (see [`BodyLayout::planar_visit`]).
    pub fn planar(&self, base: Pose2, betas: &[f64]) -> Result<Vec<Vec2>> {
        let mut out = Vec::with_capacity(self.len());
        self.planar_into(base, betas, &mut out)?;
        Ok(out)
    }

    /// The 3D body points (Eqs. 14–15) for `bends`, in the frame `base` (identity for
    /// the robot's base frame), evaluated in closed form point by point.
    ///
    /// Errors: `bends.len() != sections`.
    pub fn points_3d(
        &self,
        base: &IsometryMatrix3<f64>,
        bends: &[Bend],
    ) -> Result<Vec<Point3<f64>>> {
        self.check_count(bends.len())?;
        let mut out = Vec::with_capacity(self.len());
        let mut frame = *base;
        out.push(frame * Point3::origin());
        let connector = Translation3::new(0.0, 0.0, self.connector_length);
        for &bend in bends {
            for &s in &self.connector_s {
                out.push(frame * Point3::new(0.0, 0.0, s));
            }
            let arc_base = frame * connector;
            for &s in &self.arc_s[..self.arc_s.len() - 1] {
                out.push(arc_base * Point3::from(arc_point(bend, self.arc_length, s)));
            }
            frame = arc_base * section_transform(bend, self.arc_length);
            out.push(Point3::from(frame.translation.vector));
        }
        Ok(out)
    }

    fn check_count(&self, n: usize) -> Result<()> {
        if n == self.sections {
            Ok(())
        } else {
            Err(CrrtError::input(
                "bends",
                format!("expected {} sections, got {n}", self.sections),
            ))
        }
    }
}

/// Maps a vector of a planar robot's 3D base frame into the map plane of `base`
/// (local z = heading, local x = left normal; local y must be 0 for planar bends).
pub fn planar_from_local(base: Pose2, v: &Vector3<f64>) -> Vec2 {
    let h = base.direction();
    base.position() + h * v.z + v2(-h.y, h.x) * v.x
}

#[cfg(test)]
mod tests {
    use super::super::planar::planar_arc_point;
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};
    use std::f64::consts::PI;

    const TMAX: f64 = 2.0 * PI / 3.0;

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0xb0d7_0003),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// Independent oracle: each point from its d_k in closed form.
    fn oracle(robot: &Robot, layout: &BodyLayout, base: Pose2, betas: &[f64]) -> Vec<Vec2> {
        let ends = robot.planar_forward(base, betas).unwrap();
        let sec = robot.section_length();
        layout
            .d()
            .iter()
            .map(|&d| {
                let j = ((d / sec).floor() as usize).min(robot.sections - 1);
                let mut local = d - j as f64 * sec;
                if local < 0.0 {
                    local = 0.0;
                }
                let start = if j == 0 { base } else { ends[j - 1] };
                if local <= robot.connector_length {
                    start.advanced(local).position()
                } else {
                    let arc_start = start.advanced(robot.connector_length);
                    let s = local - robot.connector_length;
                    planar_arc_point(arc_start, robot.arc_length, betas[j], s)
                }
            })
            .collect()
    }

    #[test]
    fn default_layout() {
        let layout = Robot::default().body_layout().unwrap();
        assert_eq!(layout.len(), 253);
        assert_eq!(layout.section_ends(), &[63, 126, 189, 252]);
        for (j, &e) in layout.section_ends().iter().enumerate() {
            assert_eq!(layout.d()[e], 315.0 * (j + 1) as f64);
        }
        // Connector points of section 2 at 5, 10, 15 mm after the section start.
        assert_eq!(&layout.d()[64..67], &[320.0, 325.0, 330.0]);
        for w in layout.d().windows(2) {
            assert!((w[1] - w[0] - 5.0).abs() < 1e-9);
        }
    }

    #[test]
    fn lengths_not_multiple_of_spacing_end_exactly() {
        let robot = Robot {
            sections: 2,
            connector_length: 17.0,
            arc_length: 301.0,
            ..Robot::default()
        };
        let layout = robot.body_layout().unwrap();
        let d = layout.d();
        assert_eq!(&d[..5], &[0.0, 5.0, 10.0, 15.0, 17.0]);
        let end = layout.section_ends()[0];
        assert_eq!(d[end], 318.0);
        assert!((d[end - 1] - 317.0).abs() < 1e-12); // 17 + 300
        assert_eq!(*d.last().unwrap(), robot.length());
        for w in d.windows(2) {
            assert!(w[1] > w[0] && w[1] - w[0] <= 5.0 + 1e-9);
        }
    }

    #[test]
    fn zero_connector_contributes_no_points() {
        let robot = Robot {
            connector_length: 0.0,
            ..Robot::default()
        };
        let layout = robot.body_layout().unwrap();
        assert_eq!(layout.len(), 1 + 4 * 60);
    }

    #[test]
    fn straight_robot_points_are_at_their_arc_length() {
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        let base = Pose2::new(10.0, 20.0, 0.3);
        let pts = layout.planar(base, &[0.0; 4]).unwrap();
        for (p, &d) in pts.iter().zip(layout.d()) {
            assert!(((p - base.position()).norm() - d).abs() < 1e-9);
        }
        let chords: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        assert!((chords - robot.length()).abs() < 1e-9);
    }

    #[test]
    fn bent_robot_chords_are_at_most_the_spacing() {
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        let pts = layout
            .planar(Pose2::default(), &[TMAX, -TMAX, 1.0, -0.2])
            .unwrap();
        let mut total = 0.0;
        for (w, dd) in pts.windows(2).zip(layout.d().windows(2)) {
            let chord = (w[1] - w[0]).norm();
            assert!(chord <= dd[1] - dd[0] + 1e-9 && chord <= robot.spacing + 1e-9);
            total += chord;
        }
        assert!(total < robot.length() && total > robot.length() - 1.0);
    }

    #[test]
    fn the_closed_form_jacobian_matches_central_differences() {
        // The default robot and one with a longer connector and finer spacing, bends
        // from straight (and below the series threshold) to the limit, either sign.
        let robots = [
            Robot::default(),
            Robot {
                connector_length: 12.0,
                spacing: 4.0,
                ..Robot::default()
            },
        ];
        let bends: [[f64; 4]; 5] = [
            [0.0, 0.0, 0.0, 0.0],
            [1e-4, -5e-4, 9e-4, -1e-9],
            [0.3, -0.7, 1.1, -2.0],
            [2.094, -2.094, 0.002, -0.0011],
            [-0.05, 0.6, -1.5, 0.25],
        ];
        let base = Pose2::new(40.0, -25.0, 0.7);
        for robot in &robots {
            let layout = robot.body_layout().unwrap();
            let n = layout.len();
            for betas in &bends {
                let mut starts = vec![SectionStart::default(); 4];
                let mut pts = Vec::new();
                layout
                    .planar_visit_recording(base, betas, &mut starts, |_, p| pts.push(p))
                    .unwrap();
                let mut jac = vec![vec![Vec2::zeros(); n]; 4];
                layout.planar_jacobian(betas, &starts, |k| pts[k], &mut jac);
                for j in 0..4 {
                    let at = |e: f64| {
                        let mut b = *betas;
                        b[j] += e;
                        layout.planar(base, &b).unwrap()
                    };
                    let e = 1e-6;
                    let (up, down) = (at(e), at(-e));
                    for k in 0..n {
                        let fd = (up[k] - down[k]) / (2.0 * e);
                        let err = (jac[j][k] - fd).norm();
                        assert!(
                            err <= 1e-5 * (1.0 + fd.norm()),
                            "bends {betas:?}, section {j}, point {k}: {:?} vs {fd:?}",
                            jac[j][k]
                        );
                        if k < starts[j].k {
                            assert_eq!(fd, Vec2::zeros());
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn section_ends_equal_planar_forward_exactly() {
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        let base = Pose2::new(-3.0, 4.0, 2.0);
        let betas = [0.4, -1.9, 2.0, 1e-9];
        let pts = layout.planar(base, &betas).unwrap();
        let ends = robot.planar_forward(base, &betas).unwrap();
        for (&e, pose) in layout.section_ends().iter().zip(&ends) {
            assert_eq!(pts[e], pose.position());
        }
    }

    #[test]
    fn planar_into_reuses_the_buffer() {
        let layout = Robot::default().body_layout().unwrap();
        let mut buf = Vec::new();
        layout
            .planar_into(Pose2::default(), &[0.1; 4], &mut buf)
            .unwrap();
        let (ptr, cap) = (buf.as_ptr(), buf.capacity());
        layout
            .planar_into(Pose2::default(), &[-0.1; 4], &mut buf)
            .unwrap();
        assert_eq!((buf.as_ptr(), buf.capacity(), buf.len()), (ptr, cap, 253));
        assert!(
            layout
                .planar_into(Pose2::default(), &[0.1; 3], &mut buf)
                .is_err()
        );
    }

    #[test]
    fn near_straight_bodies_have_no_nan() {
        let robot = Robot::default();
        let layout = robot.body_layout().unwrap();
        for &b in &[0.0, 1e-300, -1e-300, 1e-9, 5e-324] {
            let pts = layout.planar(Pose2::default(), &[b; 4]).unwrap();
            assert!(pts.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
            let p3 = layout
                .points_3d(&IsometryMatrix3::identity(), &[Bend::new(b.abs(), 1.0); 4])
                .unwrap();
            assert!(p3.iter().all(|p| p.coords.iter().all(|v| v.is_finite())));
        }
    }

    #[test]
    fn points_3d_of_a_straight_robot_lie_on_z() {
        let layout = Robot::default().body_layout().unwrap();
        let pts = layout
            .points_3d(&IsometryMatrix3::identity(), &[Bend::STRAIGHT; 4])
            .unwrap();
        for (p, &d) in pts.iter().zip(layout.d()) {
            assert!((p.coords - Vector3::new(0.0, 0.0, d)).norm() < 1e-9);
        }
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn planar_body_matches_closed_form_oracle(
            betas in proptest::collection::vec(-TMAX..=TMAX, 1..5),
            heading in -PI..PI,
            connector in 0.0f64..30.0,
            arc in 20.0f64..400.0,
            spacing in 1.0f64..20.0,
        ) {
            let robot = Robot {
                sections: betas.len(),
                connector_length: connector,
                arc_length: arc,
                spacing,
                ..Robot::default()
            };
            let layout = robot.body_layout().unwrap();
            let base = Pose2::new(50.0, -20.0, heading);
            let pts = layout.planar(base, &betas).unwrap();
            let want = oracle(&robot, &layout, base, &betas);
            prop_assert_eq!(pts.len(), want.len());
            for (k, (p, q)) in pts.iter().zip(&want).enumerate() {
                prop_assert!((p - q).norm() < 1e-9, "point {}: {:?} vs {:?}", k, p, q);
            }
            for (w, dd) in pts.windows(2).zip(layout.d().windows(2)) {
                let chord = (w[1] - w[0]).norm();
                prop_assert!(dd[1] > dd[0] && dd[1] - dd[0] <= spacing * (1.0 + 1e-9));
                prop_assert!(chord <= dd[1] - dd[0] + 1e-9);
            }
            prop_assert!((layout.d().last().unwrap() - robot.length()).abs() < 1e-9);
        }

        #[test]
        fn a_pass_resumed_at_any_section_equals_the_whole_pass_bit_for_bit(
            betas in proptest::collection::vec(-TMAX..=TMAX, 1..6),
            changed in proptest::collection::vec(-TMAX..=TMAX, 6),
            heading in -PI..PI,
            connector in 0.0f64..30.0,
            spacing in 1.0f64..20.0,
        ) {
            let n = betas.len();
            let robot = Robot { sections: n, connector_length: connector, spacing, ..Robot::default() };
            let layout = robot.body_layout().unwrap();
            let base = Pose2::new(50.0, -20.0, heading);
            let mut starts = vec![SectionStart::default(); n];
            let mut whole = Vec::new();
            layout.planar_visit_recording(base, &betas, &mut starts, |_, p| whole.push(p)).unwrap();
            prop_assert_eq!(&whole, &layout.planar(base, &betas).unwrap());
            let per_section = (layout.len() - 1) / n;
            for j in 0..n {
                prop_assert_eq!(starts[j].k, 1 + j * per_section);
                // Bends j.. changed: the resumed pass must equal the new whole pass.
                let mut other = betas.clone();
                other[j..].copy_from_slice(&changed[..n - j]);
                let want = layout.planar(base, &other).unwrap();
                let mut got = vec![None; layout.len()];
                let tip = layout
                    .planar_visit_from(j, starts[j], &other, |k, p| got[k] = Some(p))
                    .unwrap();
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    prop_assert_eq!(*g, (k >= starts[j].k).then_some(*w), "section {}, point {}", j, k);
                }
                prop_assert_eq!(tip.position(), want[want.len() - 1]);
            }
        }

        #[test]
        fn planar_body_equals_3d_body_in_the_plane(
            betas in proptest::collection::vec(-TMAX..=TMAX, 1..5),
            heading in -PI..PI,
        ) {
            let robot = Robot { sections: betas.len(), ..Robot::default() };
            let layout = robot.body_layout().unwrap();
            let base = Pose2::new(-5.0, 7.0, heading);
            let pts = layout.planar(base, &betas).unwrap();
            let bends: Vec<Bend> = betas.iter().map(|&b| Bend::from_planar(b)).collect();
            let p3 = layout.points_3d(&IsometryMatrix3::identity(), &bends).unwrap();
            for (p, q) in pts.iter().zip(&p3) {
                prop_assert!(q.y.abs() < 1e-9);
                prop_assert!((planar_from_local(base, &q.coords) - p).norm() < 1e-9);
            }
        }
    }
}
