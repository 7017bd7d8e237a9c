//! # crrt-core
//!
//! Planning, smoothing and path tracking for multi-section tendon-driven continuum
//! robots in confined 2D spaces (see `SPEC.md`): occupancy maps and exact collision
//! checking, RRT / RRT* / continuum-RRT* planners, clamped B-spline smoothing,
//! constant-curvature kinematics and follow-the-leader tracking by particle swarm.
//!
//! Units are millimetres and radians everywhere.

pub mod collision;
pub mod error;
pub mod geom;
mod json;
pub mod kinematics;
pub mod map;
pub mod nn;
pub mod pipeline;
pub mod planner;
pub mod preset;
pub mod pso;
pub mod rng;
pub mod safety;
pub mod sampling;
pub mod smooth;
pub mod track;

pub use error::{CrrtError, Result};
