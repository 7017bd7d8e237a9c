//! Constant-curvature kinematics (SPEC §2). In progress.
