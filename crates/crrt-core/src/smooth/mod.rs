//! Clamped B-spline and fillet smoothing (SPEC §5). In progress.
