//! [`SmoothParams`] and [`SmoothMethod`].

use serde::{Deserialize, Serialize};

use super::bspline::MAX_DEGREE;
use crate::error::{CrrtError, Result, check_non_negative, check_positive};
use crate::geom::fillet::{DEFAULT_MAX_TURN, DEFAULT_MIN_TURN_RADIUS};

/// Which smoother to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SmoothMethod {
    /// Clamped B-spline with adaptive local nodes (the paper's method).
    #[default]
    Bspline,
    /// Lines and circular arcs of radius `R_min` (for `curvature`-feasible paths).
    Fillet,
    /// The B-spline if it is collision-free and keeps within `curvature_limit`
    /// everywhere; otherwise the fillet if that is collision-free (arcs of exactly
    /// `R_min`, so within the robot's bending limit); otherwise the B-spline's outcome.
    /// Beyond the paper: what `crrt run` uses, so the main job's curve is one the robot
    /// can bend along whenever the path allows it. The result names the method used.
    Auto,
}

impl SmoothMethod {
    /// The CLI/JSON name.
    pub fn name(self) -> &'static str {
        match self {
            SmoothMethod::Bspline => "bspline",
            SmoothMethod::Fillet => "fillet",
            SmoothMethod::Auto => "auto",
        }
    }
}

impl std::str::FromStr for SmoothMethod {
    type Err = CrrtError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "bspline" | "b-spline" => Ok(SmoothMethod::Bspline),
            "fillet" => Ok(SmoothMethod::Fillet),
            "auto" => Ok(SmoothMethod::Auto),
            _ => Err(CrrtError::param(
                "method",
                format!("unknown `{s}` (expected bspline, fillet or auto)"),
            )),
        }
    }
}

/// Smoothing parameters. Defaults follow SPEC §5:
///
/// ```
/// use crrt_core::smooth::{SmoothMethod, SmoothParams};
/// let p = SmoothParams::default();
/// assert_eq!(p.method, SmoothMethod::Bspline);
/// assert_eq!((p.degree, p.ds, p.radius), (3, 5.0, 15.0));
/// assert_eq!((p.m_min, p.m_max, p.m), (2.0, 64.0, None));
/// assert!((p.curvature_limit - 0.006_981_317).abs() < 1e-9); // θmax / L = (2π/3) / 300
/// assert!((p.min_turn_radius - 143.239_448_8).abs() < 1e-6); // L / θmax
/// assert_eq!((p.check_step, p.require_collision_free), (1.0, true));
/// p.validate().unwrap();
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmoothParams {
    /// Which smoother.
    pub method: SmoothMethod,
    /// B-spline degree, 2..=7 (C¹ or better, so heading is continuous).
    pub degree: usize,
    /// Sample spacing by arc length (mm).
    pub ds: f64,
    /// Smallest adaptive `m_k` (≥ 2: local nodes of neighbouring corners never cross).
    pub m_min: f64,
    /// Largest adaptive `m_k`.
    pub m_max: f64,
    /// A fixed `m` for every corner instead of the adaptive search (the paper: 17).
    pub m: Option<f64>,
    /// Body radius kept clear of obstacles (mm).
    pub radius: f64,
    /// Curvature limit κmax = θmax / L (1/mm), reported against.
    pub curvature_limit: f64,
    /// Arc radius of `fillet` and the radius of its turn test, R_min = L / θmax (mm).
    pub min_turn_radius: f64,
    /// Length (mm) below which the collision check stops halving a curve piece whose
    /// inflated capsule touches an obstacle and calls it a collision. The check is
    /// conservative at any value; smaller is tighter and slower near obstacles.
    pub check_step: f64,
    /// Return an `Infeasible` error rather than a curve that is not proven clear.
    pub require_collision_free: bool,
}

impl Default for SmoothParams {
    fn default() -> Self {
        SmoothParams {
            method: SmoothMethod::Bspline,
            degree: 3,
            ds: 5.0,
            m_min: 2.0,
            m_max: 64.0,
            m: None,
            radius: 15.0,
            curvature_limit: DEFAULT_MAX_TURN / 300.0,
            min_turn_radius: DEFAULT_MIN_TURN_RADIUS,
            check_step: 1.0,
            require_collision_free: true,
        }
    }
}

impl SmoothParams {
    /// Checks every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !(2..=MAX_DEGREE).contains(&self.degree) {
            return Err(CrrtError::param(
                "degree",
                format!("must be in 2..={MAX_DEGREE}, got {}", self.degree),
            ));
        }
        check_positive("ds", self.ds)?;
        crate::error::check_at_most("ds", self.ds, crate::map::MAX_EXTENT_MM)?;
        check_m("m_min", self.m_min)?;
        check_m("m_max", self.m_max)?;
        if self.m_max < self.m_min {
            return Err(CrrtError::param(
                "m_max",
                format!("must be >= m_min = {}, got {}", self.m_min, self.m_max),
            ));
        }
        if let Some(m) = self.m {
            check_m("m", m)?;
        }
        check_non_negative("radius", self.radius)?;
        check_positive("curvature_limit", self.curvature_limit)?;
        check_positive("min_turn_radius", self.min_turn_radius)?;
        check_positive("check_step", self.check_step)?;
        if self.check_step < 0.01 {
            return Err(CrrtError::param(
                "check_step",
                format!("must be >= 0.01 mm, got {}", self.check_step),
            ));
        }
        Ok(())
    }
}

/// `m` values must be finite, ≥ 2 and at most 1e6.
fn check_m(name: &str, m: f64) -> Result<()> {
    if m.is_finite() && (2.0..=1e6).contains(&m) {
        Ok(())
    } else {
        Err(CrrtError::param(
            name,
            format!("must be a number in [2, 1e6], got {m}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_parameter() {
        let name = |p: SmoothParams| match p.validate() {
            Err(CrrtError::InvalidParameter { name, .. }) => name,
            other => panic!("expected a parameter error, got {other:?}"),
        };
        let d = SmoothParams::default();
        assert_eq!(
            name(SmoothParams {
                degree: 1,
                ..d.clone()
            }),
            "degree"
        );
        assert_eq!(
            name(SmoothParams {
                degree: 8,
                ..d.clone()
            }),
            "degree"
        );
        assert_eq!(
            name(SmoothParams {
                ds: 0.0,
                ..d.clone()
            }),
            "ds"
        );
        assert_eq!(
            name(SmoothParams {
                m_min: 1.5,
                ..d.clone()
            }),
            "m_min"
        );
        assert_eq!(
            name(SmoothParams {
                m_max: 1.9,
                ..d.clone()
            }),
            "m_max"
        );
        assert_eq!(
            name(SmoothParams {
                m_min: 10.0,
                m_max: 5.0,
                ..d.clone()
            }),
            "m_max"
        );
        assert_eq!(
            name(SmoothParams {
                m: Some(f64::NAN),
                ..d.clone()
            }),
            "m"
        );
        assert_eq!(
            name(SmoothParams {
                radius: -1.0,
                ..d.clone()
            }),
            "radius"
        );
        assert_eq!(
            name(SmoothParams {
                curvature_limit: 0.0,
                ..d.clone()
            }),
            "curvature_limit"
        );
        assert_eq!(
            name(SmoothParams {
                min_turn_radius: f64::INFINITY,
                ..d.clone()
            }),
            "min_turn_radius"
        );
        assert_eq!(
            name(SmoothParams {
                check_step: 0.001,
                ..d.clone()
            }),
            "check_step"
        );
    }

    #[test]
    fn methods_parse_and_serialise() {
        assert_eq!(
            "fillet".parse::<SmoothMethod>().unwrap(),
            SmoothMethod::Fillet
        );
        assert!("spline".parse::<SmoothMethod>().is_err());
        assert_eq!(
            serde_json::to_string(&SmoothMethod::Bspline).unwrap(),
            "\"bspline\""
        );
        let p: SmoothParams = serde_json::from_str(r#"{"m": 17, "method": "fillet"}"#).unwrap();
        assert_eq!(
            (p.m, p.method, p.degree),
            (Some(17.0), SmoothMethod::Fillet, 3)
        );
    }
}
