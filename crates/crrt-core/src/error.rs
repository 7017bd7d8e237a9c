//! The one error type of crrt-core.

use std::path::PathBuf;

/// Everything that can go wrong in crrt-core. Input problems (bad parameters,
/// bad files, bad start/goal) are distinguished from "no solution" outcomes,
/// which are not errors but `success = false` results.
#[derive(Debug, thiserror::Error)]
pub enum CrrtError {
    /// A numeric or enumerated parameter is out of range (names the parameter).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Name of the parameter as the user spells it.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A map file or buffer could not be decoded.
    #[error("cannot load map {path}: {reason}")]
    MapLoad {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A map is larger than [`crate::map::MAX_CELLS`] or [`crate::map::MAX_SIDE`].
    #[error("map {path} is {width}x{height} cells, above the limit of {limit}")]
    MapTooLarge {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// Declared width in cells.
        width: u64,
        /// Declared height in cells.
        height: u64,
        /// Human-readable limit.
        limit: String,
    },
    /// A start or goal point is unusable (outside the map, in an obstacle...).
    #[error("invalid {which} ({x}, {y}): {reason}")]
    InvalidPoint {
        /// `start` or `goal`.
        which: String,
        /// x in mm.
        x: f64,
        /// y in mm.
        y: f64,
        /// What is wrong with it.
        reason: String,
    },
    /// An input path, trajectory or JSON document is unusable.
    #[error("invalid {what}: {reason}")]
    InvalidInput {
        /// What input (e.g. `plan`, `trajectory`).
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A computation could not produce a valid result (e.g. no collision-free smoothing).
    #[error("{0}")]
    Infeasible(String),
    /// The operation was cancelled (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

impl CrrtError {
    /// Shorthand for [`CrrtError::InvalidParameter`].
    pub fn param(name: &str, reason: impl Into<String>) -> Self {
        CrrtError::InvalidParameter {
            name: name.to_string(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`CrrtError::InvalidInput`].
    pub fn input(what: &str, reason: impl Into<String>) -> Self {
        CrrtError::InvalidInput {
            what: what.to_string(),
            reason: reason.into(),
        }
    }

    /// True for errors caused by the caller's input (exit code 2 / `ValueError`).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, CrrtError::Infeasible(_) | CrrtError::Interrupted)
    }
}

/// Result alias used throughout crrt-core.
pub type Result<T, E = CrrtError> = std::result::Result<T, E>;

/// `v` for a message, compactly: in exponent form (`1e308`, `2.5e-9`) when plain
/// digits would be long, as Rust's `{}` otherwise.
///
/// ```
/// use crrt_core::error::fmt_num;
/// assert_eq!(fmt_num(1e308), "1e308");
/// assert_eq!(fmt_num(15.5), "15.5");
/// assert_eq!(fmt_num(-3e-12), "-3e-12");
/// ```
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a.is_finite() && (a >= 1e9 || (a > 0.0 && a < 1e-6)) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn check_positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CrrtError::param(
            name,
            format!("must be a finite number > 0, got {}", fmt_num(value)),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn check_non_negative(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CrrtError::param(
            name,
            format!("must be a finite number >= 0, got {}", fmt_num(value)),
        ))
    }
}

/// Checks that `value` is at most `max` (a length in mm), after the checks above.
pub fn check_at_most(name: &str, value: f64, max: f64) -> Result<f64> {
    if value <= max {
        Ok(value)
    } else {
        Err(CrrtError::param(
            name,
            format!(
                "must be at most {} mm, got {}",
                fmt_num(max),
                fmt_num(value)
            ),
        ))
    }
}
