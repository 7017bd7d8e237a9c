//! The two turn tests of SPEC §4: the paper's `angle` bound and the exact `curvature`
//! (fillet) test with R_min = L/θmax.

use serde::{Deserialize, Serialize};

use crate::geom::{Vec2, turn_angle};

/// Which test a corner of the path must pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TurnConstraint {
    /// The paper's test: the polyline's turn at every node is at most `max_turn`.
    Angle,
    /// Every corner admits a circular fillet of radius `R_min`: on each segment the
    /// tangent lengths `R_min·tan(α/2)` of its two corners fit within the segment.
    /// The default: it tracked best in `crrt bench tracking` (BENCHMARKS.md).
    #[default]
    Curvature,
}

impl TurnConstraint {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            TurnConstraint::Angle => "angle",
            TurnConstraint::Curvature => "curvature",
        }
    }
}

impl std::str::FromStr for TurnConstraint {
    type Err = crate::CrrtError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "angle" => Ok(TurnConstraint::Angle),
            "curvature" => Ok(TurnConstraint::Curvature),
            _ => Err(crate::CrrtError::param(
                "turn_constraint",
                format!("unknown `{s}` (expected angle or curvature)"),
            )),
        }
    }
}

/// A configured turn test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnTest {
    /// Which test.
    pub kind: TurnConstraint,
    /// Largest turn at one node (rad), used by `Angle`.
    pub max_turn: f64,
    /// Smallest fillet radius (mm), used by `Curvature`.
    pub min_radius: f64,
}

impl TurnTest {
    /// The "cost" a corner takes from its two segments: 0 for `Angle` (or `None` if the
    /// turn exceeds `max_turn`); for `Curvature` the fillet tangent length
    /// `R_min·tan(α/2)` (`None` for a reversal). `incoming = None` means no constraint
    /// (the start without a heading).
    pub fn corner(&self, incoming: Option<Vec2>, outgoing: Vec2) -> Option<f64> {
        let Some(inc) = incoming else {
            return Some(0.0);
        };
        let a = turn_angle(inc, outgoing);
        match self.kind {
            TurnConstraint::Angle => (a <= self.max_turn).then_some(0.0),
            TurnConstraint::Curvature => fillet_tangent(a, self.min_radius),
        }
    }

    /// Whether a whole polyline passes the test (optionally with a start heading
    /// direction). The independent reference used by the tests and by validation.
    pub fn path_ok(&self, path: &[Vec2], start_dir: Option<Vec2>) -> bool {
        let n = path.len();
        if n < 2 {
            return true;
        }
        let mut tan = vec![0.0; n];
        for i in 0..n - 1 {
            let inc = if i == 0 {
                start_dir
            } else {
                Some(path[i] - path[i - 1])
            };
            match self.corner(inc, path[i + 1] - path[i]) {
                Some(t) => tan[i] = t,
                None => return false,
            }
        }
        match self.kind {
            TurnConstraint::Angle => true,
            TurnConstraint::Curvature => (0..n - 1)
                .all(|i| tan[i] + tan[i + 1] <= (path[i + 1] - path[i]).norm() * (1.0 + 1e-12)),
        }
    }
}

/// Tangent length of a circular fillet of radius `r` at a corner turning by `alpha`
/// (`None` for a turn of π or more).
pub fn fillet_tangent(alpha: f64, r: f64) -> Option<f64> {
    if alpha >= std::f64::consts::PI - 1e-9 {
        None
    } else {
        Some(r * (alpha * 0.5).tan())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::v2;

    #[test]
    fn angle_and_fillet() {
        let t = TurnTest {
            kind: TurnConstraint::Angle,
            max_turn: 1.0,
            min_radius: 100.0,
        };
        assert!(t.path_ok(&[v2(0.0, 0.0), v2(10.0, 0.0), v2(20.0, 5.0)], None));
        assert!(!t.path_ok(&[v2(0.0, 0.0), v2(10.0, 0.0), v2(10.0, 10.0)], None));
        let c = TurnTest {
            kind: TurnConstraint::Curvature,
            ..t
        };
        // 90° corner needs 100 mm tangents on both sides.
        assert!(c.path_ok(&[v2(0.0, 0.0), v2(100.0, 0.0), v2(100.0, 100.0)], None));
        assert!(!c.path_ok(&[v2(0.0, 0.0), v2(99.0, 0.0), v2(99.0, 100.0)], None));
        // Two 90° corners share a 150 mm segment: 200 mm needed.
        assert!(!c.path_ok(
            &[
                v2(0.0, 0.0),
                v2(100.0, 0.0),
                v2(100.0, 150.0),
                v2(0.0, 150.0)
            ],
            None
        ));
        // A start heading turns the start into a corner.
        assert!(!c.path_ok(&[v2(0.0, 0.0), v2(50.0, 0.0)], Some(v2(0.0, 1.0))));
    }
}
