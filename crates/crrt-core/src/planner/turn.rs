//! The two turn tests of SPEC §4: the paper's `angle` bound and the exact `curvature`
//! (fillet) test with R_min = L/θmax.

use serde::{Deserialize, Serialize};

use crate::collision::CollisionChecker;
use crate::geom::fillet::{ARC_CHECK_STEP, arc_free, corner_arc, fillets_fit, tangent_length};
use crate::geom::{Vec2, turn_angle};

/// Which test a corner of the path must pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TurnConstraint {
    /// The paper's test: the polyline's turn at every node is at most `max_turn`.
    Angle,
    /// Every corner admits a circular fillet of radius `R_min`: on each segment the
    /// tangent lengths `R_min·tan(α/2)` of its two corners fit within the segment, and
    /// (beyond the paper) the fillet arc keeps the body radius clear of obstacles
    /// ([`TurnTest::fillet_free`]), so the path the robot bends along is collision-free.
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
        match self.kind {
            TurnConstraint::Angle => (turn_angle(inc, outgoing) <= self.max_turn).then_some(0.0),
            // Without trigonometry: this test runs for every candidate edge.
            TurnConstraint::Curvature => tangent_length(inc, outgoing, self.min_radius),
        }
    }

    /// Whether the fillet of radius `min_radius` at corner `p` (reached along
    /// `incoming`, left along `outgoing`; the arc tangent to both at `R·tan(α/2)` from
    /// `p`, exactly the arc the fillet smoother draws) keeps `clearance` from obstacles
    /// and the map border. Conservative: the arc is judged by capsules around chords
    /// inflated by their sagitta, refined down to [`ARC_CHECK_STEP`] near obstacles, so
    /// "free" is never wrong. True for the `Angle` test and for a straight corner; the
    /// tangent lengths are not checked here (see [`TurnTest::corner`]).
    pub fn fillet_free(
        &self,
        checker: &CollisionChecker,
        clearance: f64,
        p: Vec2,
        incoming: Vec2,
        outgoing: Vec2,
    ) -> bool {
        if self.kind != TurnConstraint::Curvature {
            return true;
        }
        match corner_arc(p, incoming, outgoing, self.min_radius) {
            Some(arc) => arc_free(checker, &arc, clearance, ARC_CHECK_STEP),
            // No arc: a straight corner is free, a reversal or a degenerate direction not.
            None => {
                let alpha = turn_angle(incoming.normalize(), outgoing.normalize());
                alpha <= 1e-12
            }
        }
    }

    /// Whether a whole polyline passes the test (optionally with a start heading
    /// direction). The independent reference used by the tests and by validation.
    pub fn path_ok(&self, path: &[Vec2], start_dir: Option<Vec2>) -> bool {
        match self.kind {
            TurnConstraint::Angle => {
                let n = path.len();
                (0..n.saturating_sub(1)).all(|i| {
                    let inc = if i == 0 {
                        start_dir
                    } else {
                        Some(path[i] - path[i - 1])
                    };
                    self.corner(inc, path[i + 1] - path[i]).is_some()
                })
            }
            TurnConstraint::Curvature => fillets_fit(path, self.min_radius, start_dir),
        }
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

    #[test]
    fn fillet_arcs_are_checked_against_obstacles_on_the_inside() {
        use crate::collision::CollisionChecker;
        use crate::map::GridMap;
        // A 400 × 400 mm map of 1 mm cells with a block at x ∈ [150, 165], y ∈ [140, 155].
        let mut cells = vec![false; 400 * 400];
        for y in 140..155 {
            for x in 150..165 {
                cells[(399 - y) * 400 + x] = true;
            }
        }
        let map = GridMap::new(400, 400, 1.0, [0.0, 0.0], cells).unwrap();
        let checker = CollisionChecker::new(&map);
        let t = TurnTest {
            kind: TurnConstraint::Curvature,
            max_turn: 1.0,
            min_radius: 100.0,
        };
        // Along y = 200 to the corner (200, 200), then down x = 200: the polyline keeps
        // 45 and 35 mm from the block.
        let (p, inc, out) = (v2(200.0, 200.0), v2(1.0, 0.0), v2(0.0, -1.0));
        assert!(checker.segment_free(v2(100.0, 200.0), p, 20.0));
        assert!(checker.segment_free(p, v2(200.0, 100.0), 20.0));
        // Its fillet runs from (100, 200) to (200, 100) about the centre (100, 100) and cuts
        // inside the corner: it passes 100 − |(165, 155) − (100, 100)| = 14.9 mm from the
        // block's nearest corner.
        assert!(t.fillet_free(&checker, 14.0, p, inc, out));
        assert!(!t.fillet_free(&checker, 20.0, p, inc, out));
        // Turning left instead, the arc bends away from the block.
        assert!(t.fillet_free(&checker, 20.0, p, inc, v2(0.0, 1.0)));
        // The angle test ignores the arc.
        let a = TurnTest {
            kind: TurnConstraint::Angle,
            ..t
        };
        assert!(a.fillet_free(&checker, 20.0, p, inc, out));
        // No turn, no arc.
        assert!(t.fillet_free(&checker, 20.0, p, inc, inc));
    }
}
