//! Constant-curvature kinematics of multi-section tendon-driven continuum robots
//! (SPEC §2, the paper's Eqs. 1–9 and 13–15).
//!
//! - [`section`]: one section's transform `T = Rz(φ)·Ry(θ)·Rz(−φ)` (the paper's Eq. 1
//!   with its sign errors corrected) and its inverse (Eq. 7, with atan2).
//! - [`tendons`]: tendon lengths (Eq. 8) and the inverse from tendon lengths (Eq. 9).
//! - [`planar`]: the planar case with signed bends β, for 2D maps.
//! - [`robot`]: the [`Robot`] configuration and multi-section forward kinematics (Eq. 6).
//! - [`body`]: the discretised body (Eqs. 13–15) in a reusable [`BodyLayout`].
//! - [`series`]: `sinc`/`versinc`, which keep every formula finite at θ = 0.
//!
//! Units are millimetres and radians. No formula divides by θ near 0.

pub mod body;
pub mod planar;
pub mod robot;
pub mod section;
pub mod series;
pub mod tendons;

pub use body::{BodyLayout, SectionStart, planar_from_local};
pub use planar::{Pose2, planar_arc_end, planar_arc_point, planar_section_end};
pub use robot::{MAX_BODY_POINTS, Robot};
pub use section::{
    Bend, PLANAR_TOLERANCE, arc_point, arc_tangent, bend_from_transform, section_rotation,
    section_transform, wrap_angle,
};
pub use series::{sin_cos_sinc, sinc, versinc, versine};
pub use tendons::{
    TENDON_SPACING, TENDONS_PER_SECTION, bend_from_tendons, tendon_deltas, tendon_lengths,
};
