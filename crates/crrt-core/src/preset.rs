//! Presets: whole-pipeline parameter sets. [`Preset::Defaults`] is crrt's defaults;
//! [`Preset::Paper`] is the paper's pipeline (Gao et al., *Robotica* 2024) as the paper
//! describes it, for reproducing its experiments side by side with crrt's defaults.
//!
//! What [`Preset::Paper`] sets, and where it comes from:
//!
//! | stage | setting | source |
//! |---|---|---|
//! | plan | continuum-RRT\*, the `angle` turn test, `max_turn` θmax = 2π/3 | §3.1.2 (φ_j < θmax), §2.2 |
//! | plan | pure truncated Gaussian: no uniform share, no adaptive share, no goal samples | Eqs. 10–11 |
//! | plan | node optimisation by forward scan ([`NodeScan::Forward`]), no extra margin | Fig. 11, steps (1)–(5) |
//! | smooth | clamped B-spline with a fixed m = 17 at every corner | §3.3 ("m1 = m2 = 17") |
//! | track | plain swarm: no warm start, no local descent, no patience, no repair | §3.4.2 ("standard PSO") |
//! | robot | 4 sections, L = 300 mm, θmax = 2π/3, body points every 5 mm, ℓ = 1333 mm | §2.2, §3.4.1, §4.2 |
//!
//! Where the paper gives no number, the preset keeps crrt's default and says so:
//! the bias coefficient ε (a quarter of the start–goal distance, chosen by
//! `crrt bench bias`), the step (30 mm; the paper uses "the same step" for all three
//! planners without a value), the neighbour radius (3·step) and goal tolerance (= step),
//! the swarm (40 particles × 100 iterations, constriction coefficients), the feed step
//! (10 mm), λ = 1 (Eq. 18 names the weight, not its value), the B-spline degree (3), the
//! tendon radius (8 mm) and the body radius (15 mm; the body radius is the scenario's,
//! which benches and maps set).
//!
//! What stays beyond the paper even in the preset, because SPEC requires it: rewiring
//! also checks the turns at the rewired node towards its children (the paper checks
//! only the turn at x_new), and node-optimisation shortcuts keep the turn test (the
//! paper's Fig. 11 checks obstacles only), so the returned path always passes the turn
//! test; the smoother still proves its curve collision-free (the paper does not check).
//!
//! The robot's length: the paper gives L = 300 mm per arc, four straight points at 5 mm
//! steps before each arc (Eq. 14, a 15 mm connector) and a total length of 1333 mm
//! (§4.2, the length its Table III percentages divide by). These disagree (4 × (15 +
//! 300) = 1260 mm); the preset keeps L and the total length and puts the remaining
//! 73 mm into the connectors, 33.25 mm each, so that errors in % of ℓ compare with
//! Table III's. crrt's default robot keeps the 15 mm connectors (ℓ = 1260 mm).
//!
//! ```
//! use crrt_core::preset::Preset;
//! use crrt_core::planner::{NodeScan, TurnConstraint};
//! let p = Preset::Paper;
//! let plan = p.planner();
//! assert_eq!(plan.turn_constraint, TurnConstraint::Angle);
//! assert_eq!((plan.goal_bias, plan.uniform_mix, plan.adaptive_mix), (0.0, 0.0, false));
//! assert_eq!((plan.node_scan, plan.optimize_margin), (NodeScan::Forward, 0.0));
//! assert_eq!(p.smooth().m, Some(17.0));
//! let track = p.track();
//! assert!(!track.warm_start && !track.refine && !track.repair);
//! assert_eq!(track.pso.patience, None);
//! assert_eq!(p.robot().length(), 1333.0);
//! // The defaults preset is crrt's defaults.
//! assert_eq!(Preset::Defaults.planner(), crrt_core::planner::PlannerParams::default());
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{CrrtError, Result};
use crate::kinematics::Robot;
use crate::planner::{Algorithm, DEFAULT_MAX_TURN, NodeScan, PlannerParams, TurnConstraint};
use crate::pso::PsoConfig;
use crate::smooth::{SmoothMethod, SmoothParams};
use crate::track::TrackParams;

/// The paper's fixed local-node coefficient m (§3.3: "m1 = m2 = 17").
pub const PAPER_M: f64 = 17.0;
/// The paper's arc length L of one section (§2.2: "L = 300 mm").
pub const PAPER_ARC_LENGTH: f64 = 300.0;
/// The paper's number of sections (a four-section robot).
pub const PAPER_SECTIONS: usize = 4;
/// The paper's distance between discretised body points (§3.4.1: 5 mm).
pub const PAPER_SPACING: f64 = 5.0;
/// The paper's total robot length (§4.2: "the total length of the robot, which is
/// 1333 mm").
pub const PAPER_ROBOT_LENGTH: f64 = 1333.0;

/// A whole-pipeline parameter set (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// crrt's defaults (every `Default` impl).
    #[default]
    Defaults,
    /// The paper's pipeline as the paper describes it.
    Paper,
}

impl Preset {
    /// Both presets, defaults first.
    pub const ALL: [Preset; 2] = [Preset::Defaults, Preset::Paper];

    /// The CLI/JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Defaults => "defaults",
            Preset::Paper => "paper",
        }
    }

    /// Planner parameters (continuum-RRT\*).
    pub fn planner(self) -> PlannerParams {
        match self {
            Preset::Defaults => PlannerParams::default(),
            Preset::Paper => PlannerParams {
                algorithm: Algorithm::ContinuumRrtStar,
                turn_constraint: TurnConstraint::Angle,
                max_turn: DEFAULT_MAX_TURN,
                goal_bias: 0.0,
                uniform_mix: 0.0,
                adaptive_mix: false,
                node_scan: NodeScan::Forward,
                optimize_margin: 0.0,
                // crrt's stall checks (flood fill, heading lattice) and neighbour cap are
                // not the paper's: off.
                fallback_after: 0,
                max_neighbours: 0,
                ..PlannerParams::default()
            },
        }
    }

    /// Smoothing parameters.
    pub fn smooth(self) -> SmoothParams {
        match self {
            Preset::Defaults => SmoothParams::default(),
            Preset::Paper => {
                let robot = self.robot();
                SmoothParams {
                    method: SmoothMethod::Bspline,
                    m: Some(PAPER_M),
                    curvature_limit: robot.curvature_limit(),
                    min_turn_radius: robot.min_turn_radius(),
                    ..SmoothParams::default()
                }
            }
        }
    }

    /// Tracking parameters.
    pub fn track(self) -> TrackParams {
        match self {
            Preset::Defaults => TrackParams::default(),
            Preset::Paper => TrackParams {
                pso: PsoConfig {
                    patience: None,
                    ..PsoConfig::default()
                },
                warm_start: false,
                refine: false,
                repair: false,
                ..TrackParams::default()
            },
        }
    }

    /// The robot.
    pub fn robot(self) -> Robot {
        match self {
            Preset::Defaults => Robot::default(),
            Preset::Paper => Robot {
                sections: PAPER_SECTIONS,
                arc_length: PAPER_ARC_LENGTH,
                connector_length: PAPER_ROBOT_LENGTH / PAPER_SECTIONS as f64 - PAPER_ARC_LENGTH,
                spacing: PAPER_SPACING,
                ..Robot::default()
            },
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Preset {
    type Err = CrrtError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "defaults" | "default" => Ok(Preset::Defaults),
            "paper" => Ok(Preset::Paper),
            _ => Err(CrrtError::param(
                "preset",
                format!("unknown `{s}` (expected defaults or paper)"),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Every number the paper gives, pinned to its text.
    #[test]
    fn paper_preset_matches_the_papers_numbers() {
        let p = Preset::Paper;
        let robot = p.robot();
        // §2.2: "L is assigned as L = 300 mm herein"; θmax "is assigned as 2π/3".
        assert_eq!(robot.arc_length, 300.0);
        assert!((robot.max_bend - 2.0 * PI / 3.0).abs() < 1e-15);
        // "a tendon-driven four-section continuum robot".
        assert_eq!(robot.sections, 4);
        // §3.4.1: "the distance between each discrete point is 5 mm".
        assert_eq!(robot.spacing, 5.0);
        // §4.2: "the total length of the robot, which is 1333 mm".
        assert_eq!(robot.length(), 1333.0);
        assert_eq!(robot.connector_length, 33.25);
        robot.validate().unwrap();
        // §3.3: "m1 = m2 = 17 according to simulation comparisons".
        let s = p.smooth();
        assert_eq!((s.method, s.m), (SmoothMethod::Bspline, Some(17.0)));
        assert_eq!(s.curvature_limit, robot.curvature_limit());
        s.validate().unwrap();
        // §3.1.2: a neighbour qualifies only if φ_j < θmax (the polyline's turn).
        let plan = p.planner();
        assert_eq!(plan.algorithm, Algorithm::ContinuumRrtStar);
        assert_eq!(plan.turn_constraint, TurnConstraint::Angle);
        assert!((plan.max_turn - 2.0 * PI / 3.0).abs() < 1e-15);
        // Eqs. 10–11: the sampling density is the truncated Gaussian alone.
        assert_eq!((plan.goal_bias, plan.uniform_mix), (0.0, 0.0));
        assert!(!plan.adaptive_mix);
        // Fig. 11: forward scan, obstacles checked with the body as planned.
        assert_eq!(plan.node_scan, NodeScan::Forward);
        assert_eq!(plan.optimize_margin, 0.0);
        assert!(plan.optimize());
        plan.validate().unwrap();
        // §3.4.2: "the standard particle swarm algorithm (PSO)".
        let t = p.track();
        assert!(!t.warm_start && !t.refine && !t.repair);
        assert_eq!(t.pso.patience, None);
        t.validate().unwrap();
    }

    /// Where the paper is silent the preset keeps crrt's defaults (as documented).
    #[test]
    fn paper_preset_keeps_defaults_where_the_paper_is_silent() {
        let (p, d) = (Preset::Paper.planner(), PlannerParams::default());
        assert_eq!(
            (
                p.step,
                p.bias_sigma,
                p.rewire_radius,
                p.goal_tolerance,
                p.radius
            ),
            (
                d.step,
                d.bias_sigma,
                d.rewire_radius,
                d.goal_tolerance,
                d.radius
            )
        );
        let (t, dt) = (Preset::Paper.track(), TrackParams::default());
        assert_eq!((t.feed_step, t.lambda), (dt.feed_step, dt.lambda));
        assert_eq!(
            (t.pso.particles, t.pso.iterations),
            (dt.pso.particles, dt.pso.iterations)
        );
        let (r, dr) = (Preset::Paper.robot(), Robot::default());
        assert_eq!(
            (r.tendon_radius, r.body_radius),
            (dr.tendon_radius, dr.body_radius)
        );
        assert_eq!(
            Preset::Paper.smooth().degree,
            SmoothParams::default().degree
        );
    }

    /// The pipeline's options resolve unset fields from the preset; explicit ones win.
    #[test]
    fn pipeline_options_resolve_from_the_preset() {
        use crate::map::GridMap;
        use crate::pipeline::{PlanOptions, RobotOptions, SmoothOptions, TrackOptions};
        let map = GridMap::new(100, 100, 1.0, [0.0, 0.0], vec![false; 100 * 100]).unwrap();
        let paper = Some(Preset::Paper);
        let robot = RobotOptions {
            preset: paper,
            ..RobotOptions::default()
        }
        .resolve(15.0)
        .unwrap();
        assert_eq!(robot, Preset::Paper.robot());
        let plan = PlanOptions {
            start: Some([10.0, 10.0]),
            goal: Some([90.0, 90.0]),
            ..PlanOptions::default()
        };
        let p = plan
            .clone()
            .or_preset(paper)
            .resolve(&map, &robot)
            .unwrap()
            .params;
        assert_eq!(
            (
                p.turn_constraint,
                p.node_scan,
                p.goal_bias,
                p.uniform_mix,
                p.adaptive_mix
            ),
            (TurnConstraint::Angle, NodeScan::Forward, 0.0, 0.0, false)
        );
        assert_eq!(p.optimize_margin, 0.0);
        // An explicit option overrides the preset.
        let p = PlanOptions {
            turn_constraint: Some(TurnConstraint::Curvature),
            ..plan.or_preset(paper)
        }
        .resolve(&map, &robot)
        .unwrap()
        .params;
        assert_eq!(
            (p.turn_constraint, p.node_scan),
            (TurnConstraint::Curvature, NodeScan::Forward)
        );
        let s = SmoothOptions::default()
            .or_preset(paper)
            .resolve(&robot, None, None)
            .unwrap();
        assert_eq!((s.method, s.m), (SmoothMethod::Bspline, Some(17.0)));
        let t = TrackOptions::default().or_preset(paper).resolve().unwrap();
        assert!(!t.warm_start && !t.refine && !t.repair && t.pso.patience.is_none());
        // Without a preset: crrt's defaults (the pipeline's smoother is `auto`).
        let s = SmoothOptions::default()
            .resolve(&robot, None, None)
            .unwrap();
        assert_eq!((s.method, s.m), (SmoothMethod::Auto, None));
        // The options leave the bodies out of track.json by default (the CLI's, `crrt
        // run`'s and Python's one default); `TrackParams::default()` keeps them for
        // Rust callers of `track`. Every other field is the same.
        let resolved = TrackOptions::default().resolve().unwrap();
        assert!(!resolved.include_body && TrackParams::default().include_body);
        assert_eq!(
            resolved,
            TrackParams {
                include_body: false,
                ..TrackParams::default()
            }
        );
        let with_body = TrackOptions {
            body: true,
            ..TrackOptions::default()
        };
        assert_eq!(with_body.resolve().unwrap(), TrackParams::default());
    }

    #[test]
    fn defaults_preset_is_the_defaults_and_names_parse() {
        let d = Preset::Defaults;
        assert_eq!(d.smooth(), SmoothParams::default());
        assert_eq!(d.track(), TrackParams::default());
        assert_eq!(d.robot(), Robot::default());
        for p in Preset::ALL {
            assert_eq!(p.name().parse::<Preset>().unwrap(), p);
        }
        let e = "papers".parse::<Preset>().unwrap_err().to_string();
        assert!(e.contains("preset") && e.contains("papers"), "{e}");
    }
}
