//! [`SmoothResult`]: the `smooth.json` document (SPEC §7).

use serde::{Deserialize, Serialize};

use super::SmoothMethod;
use super::sample::SmoothCurve;

/// Relative tolerance on the curvature limit (so an arc of exactly `R_min` does not
/// "exceed" `1/R_min` by rounding): |κ| exceeds the limit where it is above
/// `limit · (1 + CURVATURE_LIMIT_TOL)` ([`exceeds_curvature_limit`]).
pub const CURVATURE_LIMIT_TOL: f64 = 1e-9;

/// Whether |`kappa`| exceeds `limit` by more than the relative [`CURVATURE_LIMIT_TOL`],
/// the test of [`SmoothResult::exceeds_limit`] (a fillet arc of exactly `R_min` has
/// |κ| one rounding step above `θmax / L`: it does not exceed it).
///
/// ```
/// use crrt_core::smooth::exceeds_curvature_limit;
/// let limit = (2.0 * std::f64::consts::PI / 3.0) / 300.0;
/// let r_min = 1.0 / limit;
/// assert!(!exceeds_curvature_limit(1.0 / r_min, limit));
/// assert!(exceeds_curvature_limit(1.001 * limit, limit));
/// ```
pub fn exceeds_curvature_limit(kappa: f64, limit: f64) -> bool {
    kappa.abs() > limit * (1.0 + CURVATURE_LIMIT_TOL)
}

/// The outcome of smoothing, serialised as `smooth.json` (stable keys of SPEC §7 plus
/// the extra keys documented here).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SmoothResult {
    /// Where the map came from (set by the caller that knows the map: the pipeline, the
    /// CLI, Python); the document's first key `map` when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::map::MapSource>,
    /// `bspline` or `fillet`.
    pub method: SmoothMethod,
    /// `[s, x, y, heading, curvature]` every `ds` mm of arc length, the last sample
    /// exactly at the end (mm, rad, 1/mm; heading in (−π, π], curvature signed,
    /// positive turning left): the sampled output. Every other curvature field below
    /// comes from the exact curve, so a coarse `ds` can miss a bend in the samples but
    /// never in `max_curvature` or `exceeds_limit`.
    pub samples: Vec<[f64; 5]>,
    /// Control points `[x, y]`: the spline's control polygon (`A_0, B_1, A_1, B_1', …`),
    /// or the path nodes for `fillet`.
    pub control_points: Vec<[f64; 2]>,
    /// Largest |κ| over the whole curve (1/mm), exact up to rounding: for `fillet`
    /// 1/radius (0 without arcs); for `bspline` the maximum over every polynomial span,
    /// taken at its ends and at the roots of κ's derivative (isolated exactly, located
    /// to 1e-15 in the span parameter). At least the max of the sampled column.
    pub max_curvature: f64,
    /// The same value as `max_curvature` (once a dense estimate; kept for readers of
    /// the key).
    pub peak_curvature: f64,
    /// The robot's curvature limit κmax = θmax / L (1/mm).
    pub curvature_limit: f64,
    /// Whether the curve keeps `radius` clear of obstacles (conservative exact test
    /// along the dense curve).
    pub collision_free: bool,
    /// Arc-length intervals `[s0, s1]` (mm) where the exact curve's |κ| exceeds
    /// `curvature_limit` (by more than a relative 1e-9, so an arc of exactly `R_min`
    /// does not count): `fillet` arcs whole, `bspline` from the exact crossings
    /// (located to 1e-15 in the span parameter); ascending and disjoint.
    pub exceeds_limit: Vec<[f64; 2]>,
    /// Body radius kept clear (mm).
    pub radius: f64,
    /// The clearance beyond `radius` the curve was smoothed with, when `crrt run` made
    /// it (absent otherwise; `radius` stays the bare body radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning_clearance: Option<crate::pipeline::PlanningClearance>,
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
        let max_curvature = self.curve.peak_curvature();
        SmoothResult {
            map: None,
            method: self.curve.method(),
            exceeds_limit: self
                .curve
                .exceeding(self.curvature_limit * (1.0 + CURVATURE_LIMIT_TOL)),
            samples: pts
                .iter()
                .map(|p| [p.s, p.pos.x, p.pos.y, p.heading, p.curvature])
                .collect(),
            control_points: self.control_points,
            max_curvature,
            peak_curvature: max_curvature,
            curvature_limit: self.curvature_limit,
            collision_free: self.collision_free,
            radius: self.radius,
            planning_clearance: None,
            m: self.m,
            arc_radii: self.arc_radii,
            degree: self.degree,
            ds: self.ds,
            length: self.curve.length(),
        }
    }
}
