//! Conversions between Python/numpy values and crrt-core types, and the one helper that
//! releases the GIL around heavy work.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crrt_core::geom::{Vec2, v2};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray2, PyArrayLike2, PyUntypedArrayMethods};
use pyo3::marker::Ungil;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::error::{param_err, py_err};

/// Runs `f` with the GIL released (so other Python threads run meanwhile, and rayon
/// workers inside `f` never wait on the GIL), mapping the core's error. Every heavy call
/// of the bindings goes through here.
pub fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: Ungil + FnOnce() -> crrt_core::Result<T>,
    T: Send,
{
    py.detach(f).map_err(py_err)
}

/// Like [`detached`] for long computations that can stop early: `f` runs on a scoped
/// thread and receives a stop flag, while the calling thread waits with the GIL released
/// and wakes every 50 ms to run Python's signal handlers (so Ctrl-C in the main thread
/// raises `KeyboardInterrupt`: the flag is set and `f` is expected to return soon after).
/// A pending Python exception from the signal check is returned instead of `f`'s result.
pub fn detached_interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: Ungil + Send + FnOnce(&AtomicBool) -> crrt_core::Result<T>,
    T: Send,
{
    let stop = AtomicBool::new(false);
    let mut signal: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let waiter = std::thread::current();
            let (stop, signal) = (&stop, &mut signal);
            let worker = scope.spawn(move || {
                let out = f(stop);
                waiter.unpark();
                out
            });
            while !worker.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if signal.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    *signal = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    });
    match signal {
        Some(e) => Err(e),
        None => outcome.map_err(py_err),
    }
}

/// The name of `obj`'s type (`tuple`, `complex`, ...).
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// Extracts a point `(x, y)` from any pair of real numbers (tuple, list, numpy array).
/// A value that is not a pair, or holds something other than a real number, is refused
/// naming the offending value and its type.
pub fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    let bad = || {
        param_err(
            name,
            format!(
                "expected a pair (x, y) of numbers in mm, got {}",
                type_name(obj)
            ),
        )
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad());
    }
    let mut xy: Vec<f64> = Vec::with_capacity(2);
    for (i, v) in obj.try_iter().map_err(|_| bad())?.enumerate() {
        let v = v.map_err(|_| bad())?;
        let Ok(x) = v.extract::<f64>() else {
            let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
            return Err(param_err(
                name,
                format!(
                    "expected a pair (x, y) of real numbers in mm, but {} is {shown} (a {})",
                    if i == 0 {
                        "x"
                    } else if i == 1 {
                        "y"
                    } else {
                        "an extra value"
                    },
                    type_name(&v)
                ),
            ));
        };
        xy.push(x);
    }
    match xy[..] {
        [x, y] => Ok(v2(x, y)),
        _ => Err(param_err(
            name,
            format!("expected a pair (x, y), got {} values", xy.len()),
        )),
    }
}

/// Extracts an optional point.
pub fn opt_point(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vec2>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => point(o, name).map(Some),
    }
}

/// Extracts an N×2 array of points (any array-like castable to float64).
pub fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec2>> {
    let arr = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| {
            param_err(
                name,
                format!("expected an N x 2 array of (x, y) points in mm ({e})"),
            )
        })?;
    let shape = arr.shape();
    if shape[1] != 2 {
        return Err(param_err(
            name,
            format!("expected an N x 2 array, got shape {shape:?}"),
        ));
    }
    Ok(arr
        .as_array()
        .rows()
        .into_iter()
        .map(|r| v2(r[0], r[1]))
        .collect())
}

/// Marks a freshly built array read-only (numpy's ``setflags(write=False)``), so that
/// an edit of a result's array raises instead of silently changing a throwaway copy.
pub fn readonly<T>(arr: Bound<'_, T>) -> PyResult<Bound<'_, T>> {
    arr.as_any().call_method1("setflags", (false,))?;
    Ok(arr)
}

/// An N×2 float64 array from points (moves the buffer, no copy).
pub fn points_array<'py>(py: Python<'py>, pts: &[Vec2]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y]).collect();
    rows_array(py, flat, 2)
}

/// An R×`cols` float64 array from a row-major buffer.
pub fn rows_array<'py>(py: Python<'py>, flat: Vec<f64>, cols: usize) -> Bound<'py, PyArray2<f64>> {
    let rows = flat.len().checked_div(cols).unwrap_or(0);
    // The shape matches the buffer by construction.
    Array2::from_shape_vec((rows, cols), flat)
        .unwrap_or_else(|_| Array2::zeros((0, cols)))
        .into_pyarray(py)
}

/// Converts a JSON value into the equivalent Python object (dict, list, int, float...).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// Converts the JSON form of a serialisable value (`serde_json::to_value`) to Python,
/// for the stats and parameter dicts.
pub fn value_to_py<'py>(
    py: Python<'py>,
    value: serde_json::Result<serde_json::Value>,
) -> PyResult<Bound<'py, PyAny>> {
    let v = value.map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// Like [`value_to_py`], read-only all the way down: objects become
/// `types.MappingProxyType` views (of dicts no one else holds) and arrays tuples, so an
/// edit of a result's `stats`, `params` or `summary` raises `TypeError` instead of being
/// silently lost. `dict(view)` is an editable copy.
pub fn mapping_to_py<'py>(
    py: Python<'py>,
    value: serde_json::Result<serde_json::Value>,
) -> PyResult<Bound<'py, PyAny>> {
    let v = value.map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let proxy = py.import("types")?.getattr("MappingProxyType")?;
    frozen(py, &v, &proxy)
}

fn frozen<'py>(
    py: Python<'py>,
    v: &serde_json::Value,
    proxy: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    match v {
        Value::Array(items) => {
            let items = items
                .iter()
                .map(|x| frozen(py, x, proxy))
                .collect::<PyResult<Vec<_>>>()?;
            Ok(PyTuple::new(py, items)?.into_any())
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, frozen(py, item, proxy)?)?;
            }
            proxy.call1((dict,))
        }
        other => json_to_py(py, other),
    }
}

/// The preset named by a `preset=` keyword (`"defaults"` or `"paper"`, as the CLI's
/// `--preset`), or `None`; an unknown name raises `InputError` naming it.
pub fn preset_arg(name: Option<&str>) -> PyResult<Option<crrt_core::preset::Preset>> {
    name.map(str::parse).transpose().map_err(py_err)
}

/// The robot a stage uses when no `robot=` is given: the preset's (crrt's default
/// without one) with body radius `body_radius`.
pub fn preset_robot(
    preset: Option<crrt_core::preset::Preset>,
    body_radius: f64,
) -> PyResult<crrt_core::kinematics::Robot> {
    crrt_core::pipeline::RobotOptions {
        preset,
        ..Default::default()
    }
    .resolve(body_radius)
    .map_err(py_err)
}

/// Extracts a non-negative integer argument, naming it when it is out of range.
pub fn uint<'py, T: pyo3::conversion::FromPyObjectOwned<'py>>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<T> {
    obj.extract::<T>().map_err(|_| {
        let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
        param_err(
            name,
            format!("must be a non-negative integer in range, got {shown}"),
        )
    })
}

/// Defines `fn $fn(&Bound<PyAny>) -> PyResult<$t>` (or `Option<$t>` with `opt`) for
/// `#[pyo3(from_py_with = ...)]`, so a negative or oversized integer argument raises an
/// `InputError` naming the argument instead of a bare `OverflowError`.
#[macro_export]
macro_rules! uint_arg {
    ($fn:ident, $name:literal, $t:ty) => {
        fn $fn(obj: &pyo3::Bound<'_, pyo3::PyAny>) -> pyo3::PyResult<$t> {
            $crate::convert::uint(obj, $name)
        }
    };
    (opt $fn:ident, $name:literal, $t:ty) => {
        fn $fn(obj: &pyo3::Bound<'_, pyo3::PyAny>) -> pyo3::PyResult<Option<$t>> {
            use pyo3::types::PyAnyMethods;
            if obj.is_none() {
                Ok(None)
            } else {
                $crate::convert::uint(obj, $name).map(Some)
            }
        }
    };
}

/// A document's `planning_clearance` as a read-only mapping, or `None`.
pub fn planning_clearance_to_py<'py>(
    py: Python<'py>,
    clearance: Option<crrt_core::pipeline::PlanningClearance>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    clearance
        .map(|c| mapping_to_py(py, serde_json::to_value(c)))
        .transpose()
}
