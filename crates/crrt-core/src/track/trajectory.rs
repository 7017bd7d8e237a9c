//! [`Trajectory`]: the curve Q(s) that follow-the-leader tracking follows, with the
//! feeder line before its start (SPEC §6).

use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};
use crate::kinematics::{Pose2, sinc, wrap_angle};
use crate::smooth::{SmoothCurve, SmoothResult};

/// Largest distance, as a fraction of the sample spacing, by which a sample may miss the
/// circular arc predicted from the previous sample's position and the two headings.
/// A real curve sampled every few mm misses by ≪ 1 %; swapped columns, headings in
/// degrees or unrelated points miss by far more.
pub const CONSISTENCY_TOLERANCE: f64 = 0.05;

/// Largest heading change between two consecutive samples (rad): beyond it the heading
/// cannot be unwrapped unambiguously (the samples are too sparse for the curvature).
pub const MAX_SAMPLE_TURN: f64 = std::f64::consts::FRAC_PI_2;

/// Spacing (mm) at which [`Trajectory::from_smooth_result`] samples a smoothed curve.
pub const CURVE_SAMPLE_STEP: f64 = 1.0;

/// Number of neighbouring intervals [`Trajectory::eval`] walks from its guess before
/// falling back to a binary search.
const WALK_LIMIT: usize = 4;

/// A planar curve Q(s) parameterised by arc length `s` (mm), given by samples
/// `(s_i, Q(s_i), ψ(s_i))` and defined for every `s`:
///
/// - inside `[start, end]`, between two samples, Q follows the circular arc that leaves
///   the earlier sample with its heading and turns uniformly to the later sample's
///   heading, plus a linear correction (zero for samples on a circle) that makes it pass
///   exactly through the later sample; the heading is interpolated linearly;
/// - before `start` it is the **feeder line**, the straight extension backwards from
///   Q(start) along the initial tangent, the channel the robot is fed through;
/// - after `end` it is the straight extension along the final tangent.
///
/// Headings are unwrapped (continuous along the curve, starting from the first sample's
/// heading), so they may leave (−π, π].
///
/// ```
/// use crrt_core::track::Trajectory;
/// use std::f64::consts::FRAC_PI_2;
/// // A quarter circle of radius 100 (centre (0, 100)) sampled every 5 mm of arc.
/// let samples: Vec<[f64; 5]> = (0..=31)
///     .map(|i| {
///         let s = (i as f64 * 5.0).min(100.0 * FRAC_PI_2);
///         let a = s / 100.0;
///         [s, 100.0 * a.sin(), 100.0 - 100.0 * a.cos(), a, 0.01]
///     })
///     .collect();
/// let q = Trajectory::from_samples(&samples).unwrap();
/// let (p, heading) = q.eval(52.5); // between samples: on the circle
/// assert!((p - crrt_core::geom::v2(100.0 * 0.525f64.sin(), 100.0 - 100.0 * 0.525f64.cos()))
///     .norm() < 1e-9);
/// assert!((heading - 0.525).abs() < 1e-12);
/// let (feeder, h0) = q.eval(-20.0); // the feeder line, along the initial tangent
/// assert!((feeder - crrt_core::geom::v2(-20.0, 0.0)).norm() < 1e-12 && h0 == 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    s: Vec<f64>,
    p: Vec<Vec2>,
    heading: Vec<f64>,
    /// Per interval: the sample minus the end of the uncorrected arc.
    correction: Vec<Vec2>,
    /// (samples − 1) / length, for the O(1) interval guess.
    inv_ds: f64,
    first_dir: Vec2,
    last_dir: Vec2,
}

impl Trajectory {
    /// The trajectory of a smoothing result: its exact curve (rebuilt with
    /// [`SmoothCurve::from_result`]) sampled every [`CURVE_SAMPLE_STEP`] mm (and at its
    /// end), so that curves bending much tighter than their `ds` spacing (B-splines far
    /// over the bending limit) are followed as drawn. A result whose curve cannot be
    /// rebuilt (e.g. a `smooth.json` written by another tool with `samples` only) is
    /// read from its `samples`, as [`Trajectory::from_samples`]. Errors: fewer than 2
    /// samples, or a sample off the rebuilt curve (the document is inconsistent).
    ///
    /// ```
    /// use crrt_core::collision::CollisionChecker;
    /// use crrt_core::geom::v2;
    /// use crrt_core::map::GridMap;
    /// use crrt_core::smooth::{smooth_path, SmoothParams};
    /// use crrt_core::track::Trajectory;
    /// let map = GridMap::new(100, 60, 5.0, [0.0, 0.0], vec![false; 6000]).unwrap();
    /// let path = [v2(50.0, 50.0), v2(250.0, 50.0), v2(450.0, 250.0)];
    /// let params = SmoothParams { radius: 10.0, ..SmoothParams::default() };
    /// let (curve, res) = smooth_path(&path, &CollisionChecker::new(&map), &params).unwrap();
    /// let q = Trajectory::from_smooth_result(&res).unwrap();
    /// assert!((q.length() - curve.length()).abs() < 1e-9);
    /// let exact = curve.eval(123.4);
    /// assert!((q.eval(123.4).0 - exact.pos).norm() < 1e-6);
    /// ```
    pub fn from_smooth_result(res: &SmoothResult) -> Result<Self> {
        let Ok(curve) = SmoothCurve::from_result(res) else {
            return Trajectory::from_samples(&res.samples);
        };
        if res.samples.len() < 2 {
            return Trajectory::from_samples(&res.samples);
        }
        let len = curve.length();
        // The samples must lie on the curve they were drawn from.
        for (i, smp) in res.samples.iter().enumerate() {
            let off = (curve.eval(smp[0]).pos - v2(smp[1], smp[2])).norm();
            if off.is_nan() || off > 1e-6 * (1.0 + len) {
                return Err(CrrtError::input(
                    "trajectory",
                    format!(
                        "sample {i} (s = {:.3}) lies {off:.3} mm off the curve of the \
                         result's control points (an edited or mixed-up smooth.json?)",
                        smp[0]
                    ),
                ));
            }
        }
        // The last full step stays at least a micrometre before the end.
        let n = (len / CURVE_SAMPLE_STEP - 1e-6).ceil().max(1.0) as usize;
        let samples: Vec<[f64; 5]> = (0..=n)
            .map(|i| {
                let s = if i == n {
                    len
                } else {
                    i as f64 * CURVE_SAMPLE_STEP
                };
                let p = curve.eval(s);
                [s, p.pos.x, p.pos.y, p.heading, p.curvature]
            })
            .collect();
        Trajectory::from_samples(&samples)
    }

    /// A trajectory from smoother samples `[s, x, y, heading, curvature]` (the `samples`
    /// of `smooth.json`; mm, rad, 1/mm). The curvature column is not used (it must be
    /// finite).
    ///
    /// Errors ([`CrrtError::InvalidInput`] for `trajectory`): fewer than two samples, a
    /// non-finite value, `s` not strictly increasing, a heading change above
    /// [`MAX_SAMPLE_TURN`] between neighbours, or neighbours whose positions disagree with
    /// their `s` and headings by more than [`CONSISTENCY_TOLERANCE`] of their spacing.
    pub fn from_samples(samples: &[[f64; 5]]) -> Result<Self> {
        if samples.len() < 2 {
            return Err(CrrtError::input(
                "trajectory",
                format!("need at least 2 samples, got {}", samples.len()),
            ));
        }
        if let Some(i) = samples
            .iter()
            .position(|r| r.iter().any(|v| !v.is_finite()))
        {
            return Err(CrrtError::input(
                "trajectory",
                format!("sample {i} has a non-finite value: {:?}", samples[i]),
            ));
        }
        let s = samples.iter().map(|r| r[0]).collect();
        let p = samples.iter().map(|r| v2(r[1], r[2])).collect();
        let heading = samples.iter().map(|r| r[3]).collect();
        Self::build(s, p, heading)
    }

    /// A trajectory through the vertices of a densely sampled smooth polyline (e.g. the
    /// points of a curve every few mm, or just two points for a straight line), with
    /// `s = 0` at the first point.
    ///
    /// Headings are estimated from the vertices: at an interior vertex the direction of
    /// the chord between its neighbours, at the ends the chord direction reflected about
    /// the neighbouring heading (both exact on lines and circles); each interval's arc
    /// length is its chord length divided by `sinc(δ/2)` for its heading change δ (exact
    /// on circles).
    ///
    /// Errors ([`CrrtError::InvalidInput`] for `trajectory`): fewer than two points, a
    /// non-finite point, two equal consecutive points, or a corner too sharp for the
    /// sampling (see [`Trajectory::from_samples`]).
    ///
    /// ```
    /// use crrt_core::geom::v2;
    /// use crrt_core::track::Trajectory;
    /// let line = Trajectory::from_polyline(&[v2(0.0, 0.0), v2(300.0, 400.0)]).unwrap();
    /// assert_eq!(line.length(), 500.0);
    /// let (p, _) = line.eval(250.0);
    /// assert!((p - v2(150.0, 200.0)).norm() < 1e-12);
    /// // A sharp corner in densely spaced points is refused.
    /// let corner = [v2(0.0, 0.0), v2(5.0, 0.0), v2(10.0, 0.0), v2(10.0, 5.0), v2(10.0, 10.0)];
    /// assert!(Trajectory::from_polyline(&corner).is_err());
    /// ```
    pub fn from_polyline(points: &[Vec2]) -> Result<Self> {
        let n = points.len();
        if n < 2 {
            return Err(CrrtError::input(
                "trajectory",
                format!("need at least 2 points, got {n}"),
            ));
        }
        if let Some(i) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(CrrtError::input(
                "trajectory",
                format!(
                    "point {i} is not finite: ({}, {})",
                    points[i].x, points[i].y
                ),
            ));
        }
        if let Some(i) = points.windows(2).position(|w| w[0] == w[1]) {
            return Err(CrrtError::input(
                "trajectory",
                format!("points {i} and {} coincide", i + 1),
            ));
        }
        let dir = |a: Vec2, b: Vec2| (b.y - a.y).atan2(b.x - a.x);
        let mut heading = vec![0.0; n];
        if n == 2 {
            heading.fill(dir(points[0], points[1]));
        } else {
            for i in 1..n - 1 {
                heading[i] = dir(points[i - 1], points[i + 1]);
            }
            // On a circle the chord direction is the mean of the end headings.
            let first = dir(points[0], points[1]);
            heading[0] = first + wrap_angle(first - heading[1]);
            let last = dir(points[n - 2], points[n - 1]);
            heading[n - 1] = last + wrap_angle(last - heading[n - 2]);
        }
        let mut s = Vec::with_capacity(n);
        s.push(0.0);
        for i in 0..n - 1 {
            let delta = wrap_angle(heading[i + 1] - heading[i]);
            let chord = (points[i + 1] - points[i]).norm();
            s.push(s[i] + chord / sinc(0.5 * delta.clamp(-MAX_SAMPLE_TURN, MAX_SAMPLE_TURN)));
        }
        Self::build(s, points.to_vec(), heading)
    }

    /// Unwraps the headings, validates, precomputes the per-interval corrections.
    fn build(s: Vec<f64>, p: Vec<Vec2>, raw_heading: Vec<f64>) -> Result<Self> {
        let n = s.len();
        if let Some(i) = s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(CrrtError::input(
                "trajectory",
                format!(
                    "s must be strictly increasing, but sample {} has s = {} after s = {}",
                    i + 1,
                    s[i + 1],
                    s[i]
                ),
            ));
        }
        let mut heading = Vec::with_capacity(n);
        heading.push(raw_heading[0]);
        let mut correction = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let delta = wrap_angle(raw_heading[i + 1] - raw_heading[i]);
            if delta.abs() > MAX_SAMPLE_TURN {
                return Err(CrrtError::input(
                    "trajectory",
                    format!(
                        "the heading turns by {delta:.3} rad between samples {i} and {} \
                         (s = {} and {}), more than π/2: the samples are too sparse",
                        i + 1,
                        s[i],
                        s[i + 1]
                    ),
                ));
            }
            heading.push(heading[i] + delta);
            let ds = s[i + 1] - s[i];
            let arc_end = p[i] + direction(heading[i] + 0.5 * delta) * (ds * sinc(0.5 * delta));
            let miss = p[i + 1] - arc_end;
            if miss.norm() > CONSISTENCY_TOLERANCE * ds + 1e-9 {
                return Err(CrrtError::input(
                    "trajectory",
                    format!(
                        "samples {i} and {} (s = {} and {}) are inconsistent: the point is \
                         {:.3} mm away from where its s and the headings put it (more than \
                         {} % of the {:.3} mm spacing); expected columns \
                         [s, x, y, heading, curvature] in mm and radians",
                        i + 1,
                        s[i],
                        s[i + 1],
                        miss.norm(),
                        CONSISTENCY_TOLERANCE * 100.0,
                        ds
                    ),
                ));
            }
            correction.push(miss);
        }
        let inv_ds = (n - 1) as f64 / (s[n - 1] - s[0]);
        let first_dir = direction(heading[0]);
        let last_dir = direction(heading[n - 1]);
        Ok(Trajectory {
            s,
            p,
            heading,
            correction,
            inv_ds,
            first_dir,
            last_dir,
        })
    }

    /// Arc length of the first sample (mm); tracking starts here (0 for smoother output).
    pub fn start(&self) -> f64 {
        self.s[0]
    }

    /// Arc length of the last sample (mm); tracking ends here.
    pub fn end(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// Length `end − start` (mm).
    pub fn length(&self) -> f64 {
        self.end() - self.start()
    }

    /// Number of samples (≥ 2).
    pub fn sample_count(&self) -> usize {
        self.s.len()
    }

    /// Position Q(s) (mm) and unwrapped heading ψ(s) (rad) at arc length `s`, for any
    /// finite `s` (see [`Trajectory`] for the three regimes). Continuous in `s`, exact at
    /// the samples; O(1) for evenly spaced samples (one sine and cosine).
    #[inline]
    pub fn eval(&self, s: f64) -> (Vec2, f64) {
        let n = self.s.len();
        if s <= self.s[0] {
            return (
                self.p[0] + self.first_dir * (s - self.s[0]),
                self.heading[0],
            );
        }
        if s >= self.s[n - 1] {
            return (
                self.p[n - 1] + self.last_dir * (s - self.s[n - 1]),
                self.heading[n - 1],
            );
        }
        let i = self.interval(s);
        let (s0, s1) = (self.s[i], self.s[i + 1]);
        let h0 = self.heading[i];
        let u = s - s0;
        let t = u / (s1 - s0);
        let a = (self.heading[i + 1] - h0) * t;
        let arc = self.p[i] + direction(h0 + 0.5 * a) * (u * sinc(0.5 * a));
        (arc + self.correction[i] * t, h0 + a)
    }

    /// The pose (position and unwrapped heading) at arc length `s`.
    pub fn pose(&self, s: f64) -> Pose2 {
        let (p, h) = self.eval(s);
        Pose2::at(p, h)
    }

    /// Index `i` with `s_i ≤ s < s_{i+1}`, for `s` strictly inside `(start, end)`.
    #[inline]
    fn interval(&self, s: f64) -> usize {
        let last = self.s.len() - 2;
        // Saturating cast: a guess past the end is clamped.
        let mut i = (((s - self.s[0]) * self.inv_ds) as usize).min(last);
        for _ in 0..WALK_LIMIT {
            if self.s[i] > s {
                i -= 1;
            } else if self.s[i + 1] <= s {
                i += 1;
            } else {
                return i;
            }
        }
        self.s
            .partition_point(|&x| x <= s)
            .saturating_sub(1)
            .min(last)
    }
}

/// The unit vector at angle `a`.
#[inline]
fn direction(a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    v2(c, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Samples of a circle of radius `r` turning left from the origin along +x, every
    /// `ds` mm over `length` mm (last sample exactly at the end).
    fn circle(r: f64, ds: f64, length: f64) -> Vec<[f64; 5]> {
        let n = (length / ds).ceil() as usize;
        (0..=n)
            .map(|i| {
                let s = (i as f64 * ds).min(length);
                let a = s / r;
                [s, r * a.sin(), r - r * a.cos(), wrap_angle(a), 1.0 / r]
            })
            .collect()
    }

    fn on_circle(r: f64, s: f64) -> Vec2 {
        v2(r * (s / r).sin(), r - r * (s / r).cos())
    }

    #[test]
    fn circle_interpolation_is_exact_between_samples() {
        // More than a full turn: headings wrap at π and are unwrapped.
        let (r, len) = (143.0, 1200.0);
        let q = Trajectory::from_samples(&circle(r, 5.0, len)).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..=12_000 {
            let s = len * k as f64 / 12_000.0;
            let (p, h) = q.eval(s);
            worst = worst.max((p - on_circle(r, s)).norm());
            assert!((h - s / r).abs() < 1e-9, "heading at s = {s}: {h}");
        }
        assert!(worst < 1e-9, "max error {worst} mm");
    }

    #[test]
    fn polyline_of_circle_points_recovers_arc_length_and_tangent() {
        let (r, len) = (200.0, 600.0);
        let pts: Vec<Vec2> = circle(r, 5.0, 600.0)
            .iter()
            .map(|x| v2(x[1], x[2]))
            .collect();
        let q = Trajectory::from_polyline(&pts).unwrap();
        assert!((q.length() - len).abs() < 1e-9, "{}", q.length());
        for k in 0..=600 {
            let s = k as f64;
            let (p, h) = q.eval(s);
            assert!((p - on_circle(r, s)).norm() < 1e-9);
            assert!((h - s / r).abs() < 1e-9);
        }
    }

    /// A clothoid-like curve (κ = a + b·s, not a circle) integrated finely as the truth:
    /// 5 mm samples interpolate it to 0.1 µm (measured 2e-5 mm).
    #[test]
    fn varying_curvature_is_interpolated_to_micrometres() {
        let (a, b) = (-0.004, 2e-5); // κ from −0.004 to +0.008 1/mm over 600 mm
        let heading = |s: f64| a * s + 0.5 * b * s * s;
        let fine = 0.01;
        let mut truth = vec![v2(0.0, 0.0)];
        for i in 0..60_000 {
            // Simpson on [s, s + fine].
            let s = i as f64 * fine;
            let d = |u: f64| direction(heading(u));
            let step = (d(s) + d(s + 0.5 * fine) * 4.0 + d(s + fine)) * (fine / 6.0);
            truth.push(truth[i] + step);
        }
        let samples: Vec<[f64; 5]> = (0..=120)
            .map(|i| {
                let s = i as f64 * 5.0;
                let p = truth[i * 500];
                [s, p.x, p.y, heading(s), a + b * s]
            })
            .collect();
        let q = Trajectory::from_samples(&samples).unwrap();
        let worst = truth
            .iter()
            .enumerate()
            .step_by(7)
            .map(|(i, t)| (q.eval(i as f64 * fine).0 - t).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "max error {worst} mm");
    }

    #[test]
    fn feeder_line_and_forward_extension_follow_the_end_tangents() {
        let q = Trajectory::from_samples(&circle(100.0, 5.0, 100.0)).unwrap();
        for &d in &[1e-9, 1.0, 500.0, 1e4] {
            let (p, h) = q.eval(-d);
            assert!((p - v2(-d, 0.0)).norm() < 1e-9 && h == 0.0);
            let (p, h) = q.eval(100.0 + d);
            let (end, hn) = q.eval(100.0);
            assert_eq!(hn, 1.0);
            assert!((p - (end + direction(1.0) * d)).norm() < 1e-9 && h == 1.0);
        }
        assert_eq!(q.eval(0.0).0, v2(0.0, 0.0));
    }

    #[test]
    fn position_and_heading_are_continuous() {
        // A curve with uneven spacing and a short last interval.
        let samples = circle(150.0, 5.0, 302.0);
        let q = Trajectory::from_samples(&samples).unwrap();
        let mut prev = q.eval(-10.0);
        let h = 1e-3;
        let mut s = -10.0 + h;
        while s < 312.0 {
            let cur = q.eval(s);
            assert!(
                (cur.0 - prev.0).norm() <= h * (1.0 + 1e-6),
                "jump at s = {s}"
            );
            assert!((cur.1 - prev.1).abs() <= h / 150.0 * (1.0 + 1e-6) + 1e-12);
            prev = cur;
            s += h;
        }
    }

    #[test]
    fn lookup_works_for_uneven_spacing() {
        // Dense at the start, sparse at the end: the guess is far off, the binary search
        // fallback must find the interval.
        let mut pts = vec![];
        let mut x: f64 = 0.0;
        while x < 1000.0 {
            pts.push(v2(x, 0.0));
            x += if x < 100.0 { 0.5 } else { 100.0 };
        }
        let q = Trajectory::from_polyline(&pts).unwrap();
        for k in 0..1000 {
            let s = k as f64 * 0.9973;
            assert!((q.eval(s).0 - v2(s, 0.0)).norm() < 1e-9);
        }
    }

    fn message(samples: &[[f64; 5]]) -> String {
        let err = Trajectory::from_samples(samples).unwrap_err();
        assert!(matches!(err, CrrtError::InvalidInput { .. }), "{err}");
        err.to_string()
    }

    #[test]
    fn bad_samples_are_refused_with_a_reason() {
        let good = circle(100.0, 5.0, 50.0);
        assert!(message(&good[..1]).contains("at least 2 samples"));
        assert!(message(&[]).contains("at least 2 samples"));
        let mut nan = good.clone();
        nan[3][2] = f64::NAN;
        assert!(message(&nan).contains("sample 3 has a non-finite"));
        let mut back = good.clone();
        back[4][0] = back[3][0];
        assert!(message(&back).contains("strictly increasing"));
        let mut degrees = good.clone();
        for r in &mut degrees {
            r[3] = r[3].to_degrees();
        }
        assert!(message(&degrees).contains("π/2"));
        let mut swapped = good.clone();
        for r in &mut swapped {
            r.swap(1, 2);
        }
        assert!(message(&swapped).contains("inconsistent"));
        let mut jump = good.clone();
        jump[6][1] += 1.0;
        assert!(message(&jump).contains("samples 5 and 6"));
        assert!(message(&[[0.0, 0.0, 0.0, 0.0, 0.0], [5.0, 5.0, 0.0, PI, 0.0]]).contains("π/2"));
    }

    #[test]
    fn bad_polylines_are_refused() {
        let err = |p: &[Vec2]| Trajectory::from_polyline(p).unwrap_err().to_string();
        assert!(err(&[v2(0.0, 0.0)]).contains("at least 2 points"));
        assert!(err(&[v2(0.0, 0.0), v2(0.0, 0.0)]).contains("coincide"));
        assert!(err(&[v2(0.0, 0.0), v2(f64::INFINITY, 0.0)]).contains("not finite"));
        // A right-angle corner between densely sampled legs.
        let corner: Vec<Vec2> = (0..=4)
            .map(|i| v2(5.0 * i as f64, 0.0))
            .chain((1..=4).map(|i| v2(20.0, 5.0 * i as f64)))
            .collect();
        assert!(err(&corner).contains("inconsistent"));
    }
}
