//! The robot's geometry (SPEC §2) and its multi-section forward kinematics (Eq. 6).

use nalgebra::{IsometryMatrix3, Translation3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::body::{BodyLayout, piece_point_count};
use super::planar::{Pose2, planar_section_end};
use super::section::{Bend, section_transform};
use super::tendons::{bend_from_tendons, tendon_lengths};
use crate::error::{CrrtError, Result, check_non_negative, check_positive};

/// Upper bound on the number of discretised body points a robot may have
/// (guards against a tiny `spacing` asking for an absurd allocation).
pub const MAX_BODY_POINTS: usize = 1_000_000;
/// Largest number of sections [`Robot::validate`] accepts (every posture and swarm
/// particle holds one bend per section).
pub const MAX_SECTIONS: usize = 100;
/// Largest length (mm) of a section's arc or connector, of the tendon and body radii
/// and of the point spacing (1 km: keeps every derived length finite).
pub const MAX_ROBOT_LENGTH_MM: f64 = 1e6;

/// Geometry of a multi-section tendon-driven continuum robot. Units: mm and rad.
///
/// Each section is a straight rigid connector of length `connector_length` followed by a
/// constant-curvature arc of length `arc_length`, driven by three tendons at
/// `tendon_radius` from the backbone. The defaults take the paper's four sections,
/// L = 300 mm, θmax = 2π/3, body points every 5 mm and Eq. 14's 15 mm of straight points
/// before each arc, so ℓ = 1260 mm (the paper's physical robot is 1333 mm long; the
/// paper preset, [`crate::preset::Preset::Paper`], matches that length); the tendon
/// radius and the body radius are crrt's choices (the paper gives neither):
///
/// ```
/// use crrt_core::kinematics::Robot;
/// let r = Robot::default();
/// assert_eq!(r.sections, 4);
/// assert_eq!(r.arc_length, 300.0);
/// assert_eq!(r.connector_length, 15.0);
/// // θmax = 2π/3, the same value the planner and the smoother use:
/// assert_eq!(r.max_bend, crrt_core::planner::DEFAULT_MAX_TURN);
/// assert!((r.max_bend - 2.0 * std::f64::consts::PI / 3.0).abs() < 1e-15);
/// assert_eq!(r.tendon_radius, 8.0);
/// assert_eq!(r.body_radius, 15.0);
/// assert_eq!(r.spacing, 5.0);
/// assert_eq!(r.length(), 1260.0);
/// assert!((r.curvature_limit() - 0.006981317).abs() < 1e-9);
/// assert!((r.min_turn_radius() - 143.2394488).abs() < 1e-6);
/// assert!(r.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Robot {
    /// Number of sections n (≥ 1). Default 4.
    pub sections: usize,
    /// Arc length L of each bending section (mm, > 0). Default 300.
    pub arc_length: f64,
    /// Length c of the straight rigid connector before each arc (mm, ≥ 0). Default 15.
    pub connector_length: f64,
    /// Largest bending angle θmax of a section (rad, in (0, π]). Default 2π/3.
    pub max_bend: f64,
    /// Distance r of the tendons from the backbone (mm, > 0). Default 8.
    pub tendon_radius: f64,
    /// Radius of the body for clearance checks (mm, ≥ 0; 0 = point robot). Default 15.
    pub body_radius: f64,
    /// Distance between discretised body points (mm, > 0). Default 5.
    pub spacing: f64,
}

impl Default for Robot {
    fn default() -> Self {
        Robot {
            sections: 4,
            arc_length: 300.0,
            connector_length: 15.0,
            // The one value of θmax = 2π/3 that the planner and the smoother use too.
            max_bend: crate::geom::fillet::DEFAULT_MAX_TURN,
            tendon_radius: 8.0,
            body_radius: 15.0,
            spacing: 5.0,
        }
    }
}

impl Robot {
    /// Checks every field; the error names the first bad one.
    ///
    /// ```
    /// use crrt_core::kinematics::Robot;
    /// let bad = Robot { max_bend: 4.0, ..Robot::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("max_bend"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_SECTIONS).contains(&self.sections) {
            return Err(CrrtError::param(
                "sections",
                format!("must be in 1..={MAX_SECTIONS}, got {}", self.sections),
            ));
        }
        check_positive("arc_length", self.arc_length)?;
        check_non_negative("connector_length", self.connector_length)?;
        if !(self.max_bend > 0.0 && self.max_bend <= PI) {
            return Err(CrrtError::param(
                "max_bend",
                format!("must be in (0, π] rad, got {}", self.max_bend),
            ));
        }
        check_positive("tendon_radius", self.tendon_radius)?;
        check_non_negative("body_radius", self.body_radius)?;
        check_positive("spacing", self.spacing)?;
        for (name, v) in [
            ("arc_length", self.arc_length),
            ("connector_length", self.connector_length),
            ("tendon_radius", self.tendon_radius),
            ("body_radius", self.body_radius),
            ("spacing", self.spacing),
        ] {
            crate::error::check_at_most(name, v, MAX_ROBOT_LENGTH_MM)?;
        }
        let per_section = piece_point_count(self.connector_length, self.spacing) as f64
            + piece_point_count(self.arc_length, self.spacing) as f64;
        let points = 1.0 + self.sections as f64 * per_section;
        if points > MAX_BODY_POINTS as f64 {
            return Err(CrrtError::param(
                "spacing",
                format!(
                    "gives {points:.0} body points for a {} mm robot, above the limit of \
                     {MAX_BODY_POINTS}",
                    self.length()
                ),
            ));
        }
        Ok(())
    }

    /// Length of one section, connector plus arc: `c + L` (mm).
    pub fn section_length(&self) -> f64 {
        self.connector_length + self.arc_length
    }

    /// Robot length ℓ = n·(c + L) (mm).
    pub fn length(&self) -> f64 {
        self.sections as f64 * self.section_length()
    }

    /// Largest backbone curvature κmax = θmax / L (1/mm).
    pub fn curvature_limit(&self) -> f64 {
        self.max_bend / self.arc_length
    }

    /// Smallest turning radius R_min = L / θmax (mm).
    pub fn min_turn_radius(&self) -> f64 {
        self.arc_length / self.max_bend
    }

    /// The discretised body layout (Eqs. 13–15) of this robot, after [`Robot::validate`].
    pub fn body_layout(&self) -> Result<BodyLayout> {
        BodyLayout::new(self)
    }

    /// Transform of one whole section (connector then arc) from its base frame.
    pub fn section_frame(&self, bend: Bend) -> IsometryMatrix3<f64> {
        Translation3::new(0.0, 0.0, self.connector_length)
            * section_transform(bend, self.arc_length)
    }

    /// Multi-section forward kinematics (Eq. 6): the frame at the end of each section,
    /// relative to the robot's base frame (whose z axis is the base heading). The last
    /// frame is the tip.
    ///
    /// Contract: `result[j] = Π_{i ≤ j} Tc·T(bend_i)` with `Tc` the connector
    /// translation `(0, 0, c)`. Bends are used as given (see [`Robot::check_bends`]).
    /// Errors: `bends.len() != sections`.
    pub fn forward(&self, bends: &[Bend]) -> Result<Vec<IsometryMatrix3<f64>>> {
        self.check_count(bends.len())?;
        let mut frame = IsometryMatrix3::identity();
        Ok(bends
            .iter()
            .map(|&b| {
                frame *= self.section_frame(b);
                frame
            })
            .collect())
    }

    /// Planar forward kinematics: the pose at the end of each section for signed bends
    /// `betas` (SPEC §2 "Planar case") from the base pose `base`. The last pose is the
    /// tip. It equals [`Robot::forward`] with [`Bend::from_planar`] mapped into the map
    /// plane (local z = heading, local x = left normal).
    ///
    /// ```
    /// use crrt_core::kinematics::{Pose2, Robot};
    /// let robot = Robot::default();
    /// let ends = robot.planar_forward(Pose2::new(0.0, 0.0, 0.0), &[0.0; 4]).unwrap();
    /// assert!((ends[3].x - robot.length()).abs() < 1e-9 && ends[3].y == 0.0);
    /// ```
    ///
    /// Errors: `betas.len() != sections`.
    pub fn planar_forward(&self, base: Pose2, betas: &[f64]) -> Result<Vec<Pose2>> {
        self.check_count(betas.len())?;
        let mut pose = base;
        Ok(betas
            .iter()
            .map(|&beta| {
                pose = planar_section_end(pose, self.connector_length, self.arc_length, beta);
                pose
            })
            .collect())
    }

    /// Tendon lengths `L_ji` (Eq. 8) of every section: `result[j][i]`.
    pub fn tendon_lengths(&self, bends: &[Bend]) -> Vec<[f64; 3]> {
        bends
            .iter()
            .map(|&b| tendon_lengths(b, self.arc_length, self.tendon_radius))
            .collect()
    }

    /// Tendon lengths of every section for planar bends β (via [`Bend::from_planar`]).
    pub fn planar_tendon_lengths(&self, betas: &[f64]) -> Vec<[f64; 3]> {
        betas
            .iter()
            .map(|&b| tendon_lengths(Bend::from_planar(b), self.arc_length, self.tendon_radius))
            .collect()
    }

    /// Section bends from tendon lengths (Eq. 9), one `[L_j1, L_j2, L_j3]` per section.
    /// The backbone length implied by each triple is not checked against `arc_length`.
    ///
    /// Errors: a count other than `sections`, a non-finite length, a bad `tendon_radius`.
    pub fn bends_from_tendons(&self, lengths: &[[f64; 3]]) -> Result<Vec<Bend>> {
        self.check_count(lengths.len())?;
        lengths
            .iter()
            .map(|&l| bend_from_tendons(l, self.tendon_radius).map(|(b, _)| b))
            .collect()
    }

    /// Checks that there is one bend per section, each with a finite θ ∈ [0, max_bend]
    /// and a finite φ.
    pub fn check_bends(&self, bends: &[Bend]) -> Result<()> {
        self.check_count(bends.len())?;
        for (j, b) in bends.iter().enumerate() {
            if !(b.theta >= 0.0 && b.theta <= self.max_bend && b.phi.is_finite()) {
                return Err(CrrtError::input(
                    "bends",
                    format!(
                        "section {}: θ = {}, φ = {} (θ must be in [0, {}])",
                        j + 1,
                        b.theta,
                        b.phi,
                        self.max_bend
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that there is one planar bend per section, each finite with
    /// |β| ≤ max_bend.
    pub fn check_planar_bends(&self, betas: &[f64]) -> Result<()> {
        self.check_count(betas.len())?;
        for (j, &b) in betas.iter().enumerate() {
            if b.is_nan() || b.abs() > self.max_bend {
                return Err(CrrtError::input(
                    "bends",
                    format!(
                        "section {}: β = {b} (must be in [−{m}, {m}])",
                        j + 1,
                        m = self.max_bend
                    ),
                ));
            }
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::super::body::planar_from_local as to_map;
    use super::*;
    use nalgebra::Vector3;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0x0b07_0001),
            failure_persistence: None,
            ..Config::default()
        }
    }

    fn planar_vs_3d(robot: &Robot, base: Pose2, betas: &[f64]) -> std::result::Result<(), String> {
        let planar = robot.planar_forward(base, betas).unwrap();
        let bends: Vec<Bend> = betas.iter().map(|&b| Bend::from_planar(b)).collect();
        let frames = robot.forward(&bends).unwrap();
        for (j, (p, f)) in planar.iter().zip(&frames).enumerate() {
            let v = f.translation.vector;
            if v.y.abs() > 1e-9 {
                return Err(format!("section {j} leaves the plane: y = {}", v.y));
            }
            let q = to_map(base, &v);
            if (q - p.position()).norm() > 1e-9 {
                return Err(format!(
                    "section {j}: 3D {q:?} vs planar {:?}",
                    p.position()
                ));
            }
            let z = f.rotation.matrix().column(2).into_owned();
            let heading = to_map(Pose2::new(0.0, 0.0, base.heading), &z);
            if (heading - p.direction()).norm() > 1e-12 {
                return Err(format!("section {j}: heading mismatch"));
            }
        }
        Ok(())
    }

    #[test]
    fn validate_names_the_bad_field() {
        let d = Robot::default();
        let cases: Vec<(Robot, &str)> = vec![
            (
                Robot {
                    sections: 0,
                    ..d.clone()
                },
                "sections",
            ),
            (
                Robot {
                    arc_length: 0.0,
                    ..d.clone()
                },
                "arc_length",
            ),
            (
                Robot {
                    arc_length: f64::NAN,
                    ..d.clone()
                },
                "arc_length",
            ),
            (
                Robot {
                    connector_length: -1.0,
                    ..d.clone()
                },
                "connector_length",
            ),
            (
                Robot {
                    max_bend: 0.0,
                    ..d.clone()
                },
                "max_bend",
            ),
            (
                Robot {
                    max_bend: PI + 1e-9,
                    ..d.clone()
                },
                "max_bend",
            ),
            (
                Robot {
                    max_bend: f64::NAN,
                    ..d.clone()
                },
                "max_bend",
            ),
            (
                Robot {
                    tendon_radius: -8.0,
                    ..d.clone()
                },
                "tendon_radius",
            ),
            (
                Robot {
                    body_radius: -1.0,
                    ..d.clone()
                },
                "body_radius",
            ),
            (
                Robot {
                    spacing: 0.0,
                    ..d.clone()
                },
                "spacing",
            ),
            (
                Robot {
                    spacing: -5.0,
                    ..d.clone()
                },
                "spacing",
            ),
            (
                Robot {
                    spacing: f64::INFINITY,
                    ..d.clone()
                },
                "spacing",
            ),
            (
                Robot {
                    spacing: 1e-6,
                    ..d.clone()
                },
                "spacing",
            ),
        ];
        for (robot, name) in cases {
            let err = robot.validate().unwrap_err();
            assert!(
                matches!(&err, CrrtError::InvalidParameter { name: n, .. } if n == name),
                "{name}: {err}"
            );
        }
        assert!(
            Robot {
                max_bend: PI,
                connector_length: 0.0,
                body_radius: 0.0,
                ..d
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    fn serde_round_trip_and_defaults_for_missing_keys() {
        let r = Robot::default();
        let json = serde_json::to_string(&r).unwrap();
        for key in [
            "sections",
            "arc_length",
            "connector_length",
            "max_bend",
            "tendon_radius",
            "body_radius",
            "spacing",
        ] {
            assert!(json.contains(&format!("\"{key}\"")), "{key}");
        }
        assert_eq!(serde_json::from_str::<Robot>(&json).unwrap(), r);
        let partial: Robot = serde_json::from_str(r#"{"sections": 2}"#).unwrap();
        assert_eq!(
            partial,
            Robot {
                sections: 2,
                ..Robot::default()
            }
        );
    }

    #[test]
    fn straight_robot_reaches_its_length() {
        let robot = Robot::default();
        let frames = robot.forward(&[Bend::STRAIGHT; 4]).unwrap();
        let tip = frames[3].translation.vector;
        assert!((tip - Vector3::new(0.0, 0.0, robot.length())).norm() < 1e-12);
    }

    #[test]
    fn forward_is_the_product_of_section_transforms() {
        let robot = Robot::default();
        let bends = [
            Bend::new(0.3, 0.1),
            Bend::new(1.0, -2.0),
            Bend::new(2.0, 3.0),
            Bend::new(0.0, 0.0),
        ];
        let frames = robot.forward(&bends).unwrap();
        let c = Translation3::new(0.0, 0.0, 15.0);
        let mut want = IsometryMatrix3::identity();
        for (b, f) in bends.iter().zip(&frames) {
            want = want * c * section_transform(*b, 300.0);
            assert!((want.to_homogeneous() - f.to_homogeneous()).abs().max() < 1e-9);
        }
    }

    #[test]
    fn wrong_section_count_is_an_error() {
        let robot = Robot::default();
        assert!(robot.forward(&[Bend::STRAIGHT; 3]).is_err());
        assert!(robot.planar_forward(Pose2::default(), &[0.0; 5]).is_err());
        assert!(robot.bends_from_tendons(&[[300.0; 3]; 2]).is_err());
    }

    #[test]
    fn bend_checks() {
        let robot = Robot::default();
        assert!(robot.check_planar_bends(&[0.0, 2.0, -2.0, 1.0]).is_ok());
        assert!(robot.check_planar_bends(&[0.0, 2.1, -2.0, 1.0]).is_err());
        assert!(
            robot
                .check_planar_bends(&[0.0, f64::NAN, -2.0, 1.0])
                .is_err()
        );
        assert!(robot.check_bends(&[Bend::new(2.0, 3.0); 4]).is_ok());
        assert!(robot.check_bends(&[Bend::new(-0.1, 0.0); 4]).is_err());
    }

    #[test]
    fn planar_tendons_and_inverse() {
        let robot = Robot::default();
        let betas = [0.5, -1.0, 0.0, 2.0];
        let lengths = robot.planar_tendon_lengths(&betas);
        let bends = robot.bends_from_tendons(&lengths).unwrap();
        for (b, &beta) in bends.iter().zip(&betas) {
            let back = b.as_planar().unwrap();
            assert!((back - beta).abs() < 1e-12);
        }
    }

    #[test]
    fn planar_equals_3d_on_examples() {
        let robot = Robot::default();
        let base = Pose2::new(100.0, -40.0, 0.7);
        for betas in [
            [0.0; 4],
            [2.0, -2.0, 1.0, -0.5],
            [1e-300, -1e-9, 0.0, 2.0 * PI / 3.0],
        ] {
            planar_vs_3d(&robot, base, &betas).unwrap();
        }
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn planar_fk_equals_3d_fk_in_the_plane(
            betas in proptest::collection::vec(-2.0 * PI / 3.0..=2.0 * PI / 3.0, 1..6),
            x in -1000.0f64..1000.0,
            y in -1000.0f64..1000.0,
            heading in -PI..PI,
            connector in 0.0f64..50.0,
        ) {
            let robot = Robot {
                sections: betas.len(),
                connector_length: connector,
                ..Robot::default()
            };
            let r = planar_vs_3d(&robot, Pose2::new(x, y, heading), &betas);
            prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        }
    }
}
