//! `crrt.GridMap`: an occupancy grid with its collision checker, built once and cached.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use crrt_core::collision::CollisionChecker;
use crrt_core::error::check_non_negative;
use crrt_core::geom::Vec2;
use crrt_core::map::{
    GridMap, MapGenParams, apply_sidecar, generate_map, load_map_bytes, load_map_file,
};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::convert::{detached, opt_point, point, points, readonly};
use crate::error::{param_err, py_err};

/// An occupancy grid map (SPEC §1): W×H cells of `resolution` mm, row 0 at the top of
/// the image, world origin at the lower-left corner, ``True`` = obstacle.
///
/// Build it from a 2D numpy bool array, or load it with :meth:`GridMap.from_file`.
/// The collision index is built on first use and shared by every later query and plan.
#[pyclass(name = "GridMap", module = "crrt", frozen)]
pub struct PyGridMap {
    map: Arc<GridMap>,
    checker: OnceLock<Arc<CollisionChecker>>,
}

impl PyGridMap {
    /// Wraps a core map.
    pub fn wrap(map: GridMap) -> Self {
        PyGridMap {
            map: Arc::new(map),
            checker: OnceLock::new(),
        }
    }

    /// The core map.
    pub fn map(&self) -> &Arc<GridMap> {
        &self.map
    }

    /// The collision checker, built (with the GIL released) on first use.
    pub fn checker(&self, py: Python<'_>) -> Arc<CollisionChecker> {
        if let Some(c) = self.checker.get() {
            return c.clone();
        }
        py.detach(|| {
            self.checker
                .get_or_init(|| Arc::new(CollisionChecker::new(&self.map)))
                .clone()
        })
    }
}

crate::uint_arg!(seed_arg, "seed", u64);
crate::uint_arg!(width_arg, "width", usize);
crate::uint_arg!(height_arg, "height", usize);
crate::uint_arg!(opt obstacles_arg, "obstacles", usize);

fn radius_arg(radius: f64) -> PyResult<f64> {
    check_non_negative("radius", radius).map_err(py_err)
}

fn pair(p: Vec2) -> (f64, f64) {
    (p.x, p.y)
}

/// Reads a 2D bool array into (width, height, row-major cells).
fn occupancy_cells(obj: &Bound<'_, PyAny>) -> PyResult<(usize, usize, Vec<bool>)> {
    let py = obj.py();
    let arr = match obj.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let np = numpy::get_array_module(py)?;
            np.call_method1("asarray", (obj,))
                .ok()
                .and_then(|a| a.cast_into::<PyUntypedArray>().ok())
                .ok_or_else(|| {
                    param_err(
                        "occupancy",
                        "expected a 2D numpy bool array (True = obstacle, row 0 = top)",
                    )
                })?
        }
    };
    if arr.ndim() != 2 {
        return Err(param_err(
            "occupancy",
            format!(
                "expected a 2D array (rows, columns), got {} dimensions with shape {:?}",
                arr.ndim(),
                arr.shape()
            ),
        ));
    }
    let Ok(arr) = arr.cast::<PyArray2<bool>>() else {
        let dtype = arr.dtype().str().map(|s| s.to_string()).unwrap_or_default();
        return Err(param_err(
            "occupancy",
            format!(
                "expected dtype bool (True = obstacle), got {dtype}; convert with \
                 `arr.astype(bool)`, or `arr < 128` for image grey levels"
            ),
        ));
    };
    let ro = arr.readonly();
    let view = ro.as_array();
    let (h, w) = view.dim();
    Ok((w, h, view.iter().copied().collect()))
}

#[pymethods]
impl PyGridMap {
    /// Builds a map from a 2D numpy bool array (``True`` = obstacle, row 0 = top of the
    /// image), a cell size in mm and the world position (mm) of the lower-left corner.
    /// ``start``, ``goal`` and ``radius`` set the map's defaults for :func:`plan`.
    #[new]
    #[pyo3(signature = (occupancy, resolution=1.0, origin=None, *, start=None, goal=None, radius=None))]
    fn new(
        occupancy: &Bound<'_, PyAny>,
        resolution: f64,
        origin: Option<&Bound<'_, PyAny>>,
        start: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        radius: Option<f64>,
    ) -> PyResult<Self> {
        let origin = opt_point(origin, "origin")?.unwrap_or_default();
        let start = opt_point(start, "start")?;
        let goal = opt_point(goal, "goal")?;
        if let Some(r) = radius {
            radius_arg(r)?;
        }
        let (w, h, cells) = occupancy_cells(occupancy)?;
        let mut map =
            GridMap::new(w, h, resolution, [origin.x, origin.y], cells).map_err(py_err)?;
        map.start = start;
        map.goal = goal;
        map.radius = radius;
        Ok(Self::wrap(map))
    }

    /// Loads a PNG/PGM image (pixel < 128 = obstacle, with its sidecar ``NAME.json``
    /// giving start, goal, resolution and a suggested radius) or a ROS ``map_server``
    /// YAML file. ``resolution`` (mm per pixel) overrides the file's.
    #[staticmethod]
    #[pyo3(signature = (path, resolution=None))]
    fn from_file(py: Python<'_>, path: PathBuf, resolution: Option<f64>) -> PyResult<Self> {
        let loaded = detached(py, move || load_map_file(&path, resolution))?;
        warn_ignored(py, loaded.warning())?;
        Ok(Self::wrap(loaded.map))
    }

    /// Decodes an in-memory PNG/PGM image; ``sidecar`` is optional sidecar JSON text
    /// (start, goal, radius).
    #[staticmethod]
    #[pyo3(signature = (data, resolution=1.0, sidecar=None))]
    fn from_bytes(
        py: Python<'_>,
        data: &Bound<'_, PyBytes>,
        resolution: f64,
        sidecar: Option<String>,
    ) -> PyResult<Self> {
        let bytes = data.as_bytes().to_vec();
        let (map, ignored) = detached(py, move || {
            let mut map = load_map_bytes(&bytes, resolution)?;
            let ignored = match sidecar {
                Some(s) => apply_sidecar(&mut map, &s)?,
                None => Vec::new(),
            };
            Ok((map, ignored))
        })?;
        let warning = (!ignored.is_empty())
            .then(|| format!("ignored unknown sidecar keys: {}", ignored.join(", ")));
        warn_ignored(py, warning)?;
        Ok(Self::wrap(map))
    }

    /// A seeded random confined multi-obstacle map with start and goal set, solvable for
    /// body ``radius`` (the same maps as ``crrt gen-map``); with ``min_turn_radius``
    /// (mm) only layouts where the planner's heading lattice finds a path with turns of
    /// at least that radius (``crrt gen-map --min-turn-radius``).
    #[staticmethod]
    #[pyo3(signature = (seed=0, width=1000, height=1000, *, resolution=1.0, obstacles=None, radius=15.0, start=None, goal=None, min_turn_radius=None))]
    #[allow(clippy::too_many_arguments)]
    fn generate(
        py: Python<'_>,
        #[pyo3(from_py_with = seed_arg)] seed: u64,
        #[pyo3(from_py_with = width_arg)] width: usize,
        #[pyo3(from_py_with = height_arg)] height: usize,
        resolution: f64,
        #[pyo3(from_py_with = obstacles_arg)] obstacles: Option<usize>,
        radius: f64,
        start: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        min_turn_radius: Option<f64>,
    ) -> PyResult<Self> {
        let params = MapGenParams {
            width,
            height,
            resolution,
            obstacles,
            start: opt_point(start, "start")?,
            goal: opt_point(goal, "goal")?,
            radius,
            min_turn_radius,
            seed,
        };
        let generated = detached(py, move || generate_map(&params))?;
        let mut map = generated.map;
        map.radius = Some(radius);
        Ok(Self::wrap(map))
    }

    /// ``(height, width)`` in cells, like the occupancy array.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.map.height(), self.map.width())
    }

    /// Width in cells.
    #[getter]
    fn width(&self) -> usize {
        self.map.width()
    }

    /// Height in cells.
    #[getter]
    fn height(&self) -> usize {
        self.map.height()
    }

    /// Cell size in mm.
    #[getter]
    fn resolution(&self) -> f64 {
        self.map.resolution()
    }

    /// World position (mm) of the lower-left corner.
    #[getter]
    fn origin(&self) -> (f64, f64) {
        pair(self.map.origin())
    }

    /// ``((x_min, y_min), (x_max, y_max))``: the map rectangle in world mm.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let (lo, hi) = self.map.bounds();
        (pair(lo), pair(hi))
    }

    /// Default start ``(x, y)`` in mm from the sidecar, or ``None``.
    #[getter]
    fn start(&self) -> Option<(f64, f64)> {
        self.map.start.map(pair)
    }

    /// Default goal ``(x, y)`` in mm from the sidecar, or ``None``.
    #[getter]
    fn goal(&self) -> Option<(f64, f64)> {
        self.map.goal.map(pair)
    }

    /// Suggested body radius (mm) from the sidecar, or ``None``.
    #[getter]
    fn radius(&self) -> Option<f64> {
        self.map.radius
    }

    /// The occupancy as a (height, width) numpy bool array, row 0 = top: a read-only
    /// copy (maps are immutable; edit ``occupancy.copy()`` and build a new map).
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let (w, h) = (self.map.width(), self.map.height());
        readonly(
            Array2::from_shape_vec((h, w), self.map.occupancy().to_vec())
                .unwrap_or_else(|_| Array2::from_elem((0, 0), false))
                .into_pyarray(py),
        )
    }

    /// Number of obstacle cells.
    #[getter]
    fn occupied_count(&self) -> usize {
        self.map.occupied_count()
    }

    /// ``(column, row)`` of the cell holding world point (x, y), or ``None`` outside.
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.map.cell_of(Vec2::new(x, y))
    }

    /// Whether a disc of ``radius`` mm at (x, y) is clear of obstacles and inside the map.
    #[pyo3(signature = (x, y, radius=0.0))]
    fn is_free(&self, py: Python<'_>, x: f64, y: f64, radius: f64) -> PyResult<bool> {
        let r = radius_arg(radius)?;
        Ok(self.checker(py).point_free(Vec2::new(x, y), r))
    }

    /// Whether the capsule of ``radius`` mm around segment a→b is clear and inside the map.
    #[pyo3(signature = (a, b, radius=0.0))]
    fn segment_free(
        &self,
        py: Python<'_>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<bool> {
        let (a, b) = (point(a, "a")?, point(b, "b")?);
        let r = radius_arg(radius)?;
        Ok(self.checker(py).segment_free(a, b, r))
    }

    /// Vectorised :meth:`is_free`: an N×2 array of points gives N booleans.
    #[pyo3(signature = (points, radius=0.0))]
    fn points_free<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        radius: f64,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let pts = self::points(points, "points")?;
        let r = radius_arg(radius)?;
        let checker = self.checker(py);
        let free = detached(py, move || {
            Ok(pts
                .iter()
                .map(|p| checker.point_free(*p, r))
                .collect::<Vec<_>>())
        })?;
        Ok(free.into_pyarray(py))
    }

    /// Number of merged obstacle rectangles in the collision index.
    #[getter]
    fn obstacle_count(&self, py: Python<'_>) -> usize {
        self.checker(py).obstacle_count()
    }

    /// Maps are unhashable (they compare by content).
    #[classattr]
    const __hash__: Option<Py<PyAny>> = None;

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyGridMap>()
            .is_ok_and(|o| *o.get().map == *self.map)
    }

    /// Pickles as ``functools.partial(GridMap, start=…, goal=…, radius=…)`` applied to
    /// (occupancy, resolution, origin).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let me = slf.get();
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("start", me.start())?;
        kwargs.set_item("goal", me.goal())?;
        kwargs.set_item("radius", me.radius())?;
        let ctor = py
            .import("functools")?
            .getattr("partial")?
            .call((slf.get_type(),), Some(&kwargs))?;
        let args = (me.occupancy(py)?, me.resolution(), me.origin()).into_pyobject(py)?;
        Ok((ctor, args.into_any()))
    }

    fn __repr__(&self) -> String {
        let m = &self.map;
        let o = m.origin();
        format!(
            "GridMap({}x{} cells, resolution {} mm, origin ({}, {}), {} obstacle cells)",
            m.width(),
            m.height(),
            m.resolution(),
            o.x,
            o.y,
            m.occupied_count()
        )
    }
}

/// Issues a Python `UserWarning` with `message`, if any (unknown map keys, SPEC §1).
fn warn_ignored(py: Python<'_>, message: Option<String>) -> PyResult<()> {
    match message {
        Some(m) => {
            let text = std::ffi::CString::new(m.replace('\0', " "))
                .unwrap_or_else(|_| c"ignored unknown map keys".to_owned());
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            PyErr::warn(py, &category, &text, 1)
        }
        None => Ok(()),
    }
}
