//! Python bindings of crrt (the `crrt._crrt` extension module, built by maturin).
//!
//! A thin adapter over crrt-core: conversions between numpy arrays and core types
//! ([`convert`]), one mapping from the core's error to a small exception hierarchy
//! ([`error`]), and the GIL released around every heavy call
//! ([`convert::detached`]). No algorithm lives here.

pub mod convert;
pub mod error;
pub mod kinematics;
pub mod map;
pub mod plan;
pub mod run;
pub mod smooth;
pub mod track;

use pyo3::prelude::*;

/// The crrt version, single-sourced from Cargo.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Native part of the `crrt` package; import `crrt` instead.
#[pymodule]
fn _crrt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", VERSION)?;
    error::register(m)?;
    m.add_class::<map::PyGridMap>()?;
    m.add_class::<plan::PyPlanResult>()?;
    m.add_class::<smooth::PySmoothResult>()?;
    kinematics::register(m)?;
    m.add_class::<track::PyTrackResult>()?;
    // Depth (mm) up to which a body reaching into its clearance still counts as safe.
    m.add(
        "CONTACT_TOLERANCE_MM",
        crrt_core::track::CONTACT_TOLERANCE_MM,
    )?;
    m.add_function(wrap_pyfunction!(track::track, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(smooth::smooth, m)?)?;
    m.add_class::<run::PyRunResult>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    Ok(())
}
