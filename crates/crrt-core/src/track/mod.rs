//! Follow-the-leader path tracking (SPEC §6, the paper's Section 3.4).
//!
//! The tip of the robot advances along a smooth trajectory Q(s) ([`Trajectory`], built
//! from the smoother's samples) by a feed step; the base follows at `s − ℓ`, on the
//! feeder line (the trajectory extended backwards from its start) until the robot is
//! fully inserted. At each step a particle swarm ([`crate::pso`]) chooses the section
//! bends that keep the discretised body on the trajectory (Eqs. 16–18), and the body is
//! checked for collisions with its radius. The result ([`TrackResult`], `track.json`)
//! holds, per step, the bends, the equivalent (θ, φ), the tendon-length commands
//! (Eq. 8), the errors and the body.
//!
//! - [`trajectory`] holds [`Trajectory`]: interpolation and the feeder line;
//! - [`params`] holds [`TrackParams`];
//! - [`result`] holds [`TrackResult`], [`TrackStep`] and [`TrackSummary`];
//! - [`track`] is the tracking loop.
//!
//! Beyond the paper: each swarm is warm-started from the trajectory's heading changes,
//! a local Gauss–Newton descent polishes the starts and the swarm's best, the previous
//! step's posture is carried forward when it is better, a touching posture is
//! repaired (a local descent with a penetration penalty, then an obstacle-aware swarm
//! on the same penalty), and the results are bit-identical for any thread
//! count (the steps' swarms run concurrently).
//!
//! Scope: the planar case only (bends β_j in the map plane, φ ∈ {0, π}); 3D tracking
//! with (θ_j, φ_j) decision variables is not implemented.

mod aware;
mod cost;
mod fit;
mod lm;
pub mod params;
mod repair;
pub mod result;
mod tracker;
pub mod trajectory;

#[cfg(test)]
mod tests;

pub use params::{DEFAULT_PATIENCE, DEFAULT_REPAIR_BOUND_PCT, MAX_STEPS, TrackParams};
pub use result::{CONTACT_TOLERANCE_MM, Contact, TrackResult, TrackStep, TrackSummary};
pub(crate) use tracker::{Budget, screen_with};
pub use tracker::{
    SCREEN_AWARE_MAX_STEPS, SCREEN_REPAIR_MAX_STEPS, checked_part, feeder_part, screen, track,
};
pub use trajectory::{CONSISTENCY_TOLERANCE, CURVE_SAMPLE_STEP, MAX_SAMPLE_TURN, Trajectory};
