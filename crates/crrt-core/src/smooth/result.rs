//! [`SmoothResult`]: the `smooth.json` document (SPEC §7).

use serde::{Deserialize, Serialize};

use super::SmoothMethod;
use super::curve::CurvePoint;
use super::sample::SmoothCurve;

/// Relative tolerance on the curvature limit (so an arc of exactly `R_min` does not
/// "exceed" `1/R_min` by rounding).
const LIMIT_TOL: f64 = 1e-9;

/// The outcome of smoothing, serialised as `smooth.json` (stable keys of SPEC §7 plus
/// the extra keys documented here).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SmoothResult {
    /// `bspline` or `fillet`.
    pub method: SmoothMethod,
    /// `[s, x, y, heading, curvature]` every `ds` mm of arc length, the last sample
    /// exactly at the end (mm, rad, 1/mm; heading in (−π, π], curvature signed,
    /// positive turning left).
    pub samples: Vec<[f64; 5]>,
    /// Control points `[x, y]`: the spline's control polygon (`A_0, B_1, A_1, B_1', …`),
    /// or the path nodes for `fillet`.
    pub control_points: Vec<[f64; 2]>,
    /// Largest |κ| over the samples (exactly the max of the sampled curvature column).
    pub max_curvature: f64,
    /// Largest |κ| found densely (table nodes and mid-points, or exact for fillets);
    /// at least `max_curvature`.
    pub peak_curvature: f64,
    /// The robot's curvature limit κmax = θmax / L (1/mm).
    pub curvature_limit: f64,
    /// Whether the curve keeps `radius` clear of obstacles (conservative exact test
    /// along the dense curve).
    pub collision_free: bool,
    /// Arc-length intervals `[s0, s1]` where the sampled |κ| exceeds the limit; the ends
    /// are interpolated between the samples around each run of exceeding samples.
    pub exceeds_limit: Vec<[f64; 2]>,
    /// Body radius kept clear (mm).
    pub radius: f64,
    /// `m_k` used at each interior path node (empty for `fillet`).
    pub m: Vec<f64>,
    /// Arc radius at each rounded corner (mm; empty for `bspline`).
    pub arc_radii: Vec<f64>,
    /// Spline degree (0 for `fillet`).
    pub degree: usize,
    /// Sample spacing (mm).
    pub ds: f64,
    /// Arc length of the curve (mm).
    pub length: f64,
}

/// Intervals where `|κ| > limit` over the samples.
impl SmoothResult {
    /// The `smooth.json` text (pretty JSON with a final newline).
    pub fn to_json(&self) -> String {
        crate::json::to_text(self)
    }

    /// Reads `smooth.json` text, naming what is wrong (as the input `trajectory`).
    pub fn from_json(text: &str) -> crate::Result<Self> {
        crate::json::from_text(text, "trajectory", "smooth")
    }
}

pub(crate) fn exceed_intervals(samples: &[CurvePoint], limit: f64) -> Vec<[f64; 2]> {
    let over = |p: &CurvePoint| p.curvature.abs() > limit * (1.0 + LIMIT_TOL);
    // Arc length where |κ| crosses the limit between samples a and b (linear).
    let cross = |a: &CurvePoint, b: &CurvePoint| {
        let (ka, kb) = (a.curvature.abs(), b.curvature.abs());
        if (kb - ka).abs() > 0.0 {
            let x = ((limit - ka) / (kb - ka)).clamp(0.0, 1.0);
            a.s + x * (b.s - a.s)
        } else {
            0.5 * (a.s + b.s)
        }
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if !over(&samples[i]) {
            i += 1;
            continue;
        }
        let first = i;
        while i + 1 < samples.len() && over(&samples[i + 1]) {
            i += 1;
        }
        let s0 = if first == 0 {
            samples[0].s
        } else {
            cross(&samples[first - 1], &samples[first])
        };
        let s1 = if i + 1 == samples.len() {
            samples[i].s
        } else {
            cross(&samples[i], &samples[i + 1])
        };
        out.push([s0, s1]);
        i += 1;
    }
    out
}

/// Fills a [`SmoothResult`] from a finished curve.
pub(crate) struct ResultParts<'a> {
    pub curve: &'a SmoothCurve,
    pub control_points: Vec<[f64; 2]>,
    pub collision_free: bool,
    pub radius: f64,
    pub m: Vec<f64>,
    pub arc_radii: Vec<f64>,
    pub degree: usize,
    pub ds: f64,
    pub curvature_limit: f64,
}

impl ResultParts<'_> {
    pub(crate) fn finish(self) -> SmoothResult {
        let pts = self.curve.sample(self.ds);
        let max_curvature = pts.iter().map(|p| p.curvature.abs()).fold(0.0, f64::max);
        SmoothResult {
            method: self.curve.method(),
            exceeds_limit: exceed_intervals(&pts, self.curvature_limit),
            samples: pts
                .iter()
                .map(|p| [p.s, p.pos.x, p.pos.y, p.heading, p.curvature])
                .collect(),
            control_points: self.control_points,
            max_curvature,
            peak_curvature: self.curve.peak_curvature().max(max_curvature),
            curvature_limit: self.curvature_limit,
            collision_free: self.collision_free,
            radius: self.radius,
            m: self.m,
            arc_radii: self.arc_radii,
            degree: self.degree,
            ds: self.ds,
            length: self.curve.length(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    fn pt(s: f64, k: f64) -> CurvePoint {
        CurvePoint {
            s,
            pos: v2(s, 0.0),
            heading: 0.0,
            curvature: k,
        }
    }

    #[test]
    fn intervals_bracket_runs_of_exceeding_samples() {
        let pts = [
            pt(0.0, 0.0),
            pt(1.0, 2.0),
            pt(2.0, -3.0),
            pt(3.0, 0.0),
            pt(4.0, 1.0),
            pt(5.0, 5.0),
        ];
        let iv = exceed_intervals(&pts, 1.0);
        assert_eq!(iv, vec![[0.5, 8.0 / 3.0], [4.0, 5.0]]);
        assert!(exceed_intervals(&pts, 10.0).is_empty());
    }
}
