//! The Python exception hierarchy and the one mapping from [`CrrtError`].
//!
//! ```text
//! CrrtError(Exception)
//! ├── InputError(CrrtError, ValueError)   bad parameters, points, paths, documents
//! │   └── MapError(InputError)            a map file that cannot be loaded
//! └── NoSolutionError(CrrtError)          a computation found no valid result
//!
//! UnsafeTrackWarning(UserWarning)          a returned track whose body touches
//! ```
//! `CrrtError::Interrupted` becomes `KeyboardInterrupt`.

use crrt_core::CrrtError;
use crrt_core::track::TrackResult;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The four exception classes and the warning, created once per interpreter.
struct Classes {
    base: Py<PyType>,
    input: Py<PyType>,
    map: Py<PyType>,
    no_solution: Py<PyType>,
    unsafe_track: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// Creates `crrt.<name>` with the given bases (through `type()`, which, unlike
/// `create_exception!`, allows the two bases of `InputError`).
fn new_class(
    py: Python<'_>,
    name: &str,
    doc: &str,
    bases: &[Bound<'_, PyType>],
) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", "crrt")?;
    ns.set_item("__doc__", doc)?;
    let bases = PyTuple::new(py, bases)?;
    let class = py
        .get_type::<PyType>()
        .call1((name, bases, ns))?
        .cast_into::<PyType>()?;
    Ok(class.unbind())
}

fn classes(py: Python<'_>) -> PyResult<&'static Classes> {
    CLASSES.get_or_try_init(py, || {
        let base = new_class(
            py,
            "CrrtError",
            "Base class of every error raised by crrt.",
            &[py.get_type::<PyException>()],
        )?;
        let input = new_class(
            py,
            "InputError",
            "Bad input: a parameter, point, path, array or document is unusable. The \
             message names the parameter. Also a ValueError.",
            &[base.bind(py).clone(), py.get_type::<PyValueError>()],
        )?;
        let map = new_class(
            py,
            "MapError",
            "A map file or buffer cannot be loaded (missing, not an image, too large, \
             malformed YAML or sidecar).",
            &[input.bind(py).clone()],
        )?;
        let no_solution = new_class(
            py,
            "NoSolutionError",
            "A computation could not produce a valid result (for instance no \
             collision-free smoothing, or a failed plan where a path is required).",
            &[base.bind(py).clone()],
        )?;
        let unsafe_track = new_class(
            py,
            "UnsafeTrackWarning",
            "A returned track whose body reaches into its clearance (obstacles, map \
             border) at some step: summary['safe'] is False. The message names how many \
             steps touch, where and how deep (as `crrt run` and `crrt track` print before \
             exiting 1). allow_contact=True accepts such a track without the warning.",
            &[py.get_type::<PyUserWarning>()],
        )?;
        Ok(Classes {
            base,
            input,
            map,
            no_solution,
            unsafe_track,
        })
    })
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    m.add("CrrtError", c.base.bind(py))?;
    m.add("InputError", c.input.bind(py))?;
    m.add("MapError", c.map.bind(py))?;
    m.add("NoSolutionError", c.no_solution.bind(py))?;
    m.add("UnsafeTrackWarning", c.unsafe_track.bind(py))?;
    Ok(())
}

/// Issues an `UnsafeTrackWarning` for an unsafe `track` unless `allow_contact` (the
/// CLI's exit 1, or its note under `--allow-contact`), ending with `note` if given (what
/// the CLI prints as a note before it).
pub fn warn_if_unsafe(
    py: Python<'_>,
    track: &TrackResult,
    allow_contact: bool,
    note: Option<String>,
) -> PyResult<()> {
    let Some(m) = track.safety_message() else {
        return Ok(());
    };
    if allow_contact {
        return Ok(());
    }
    let note = note.map_or(String::new(), |n| format!(". Note: {n}"));
    let text = format!(
        "{m}; the track is returned with summary['safe'] False (allow_contact=True accepts \
         it){note}"
    );
    let text = std::ffi::CString::new(text.replace('\0', " "))
        .unwrap_or_else(|_| c"unsafe track".to_owned());
    let category = classes(py)?.unsafe_track.bind(py).clone();
    PyErr::warn(py, &category, &text, 1)
}

/// The one mapping from the core's error to a Python exception; the message is the
/// core's (which names the bad parameter).
pub fn py_err(err: CrrtError) -> PyErr {
    Python::attach(|py| {
        let message = err.to_string();
        let class = match classes(py) {
            Ok(c) => c,
            Err(e) => return e,
        };
        let class = match &err {
            CrrtError::Interrupted => return PyKeyboardInterrupt::new_err(message),
            CrrtError::MapLoad { .. } | CrrtError::MapTooLarge { .. } => &class.map,
            _ if err.is_input_error() => &class.input,
            _ => &class.no_solution,
        };
        PyErr::from_type(class.bind(py).clone(), message)
    })
}

/// An [`InputError`](py_err) naming parameter `name`.
pub fn param_err(name: &str, reason: impl Into<String>) -> PyErr {
    py_err(CrrtError::param(name, reason))
}

/// A `NoSolutionError` with `message`.
pub fn no_solution(message: impl Into<String>) -> PyErr {
    py_err(CrrtError::Infeasible(message.into()))
}
