//! `crrt.plan` and `crrt.PlanResult`.

use std::sync::atomic::Ordering;

use crrt_core::kinematics::Robot;
use crrt_core::pipeline::PlanOptions;
use crrt_core::planner::{PlanFile, PlanResult, plan_with_hooks};
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::convert::{
    detached_interruptible, mapping_to_py, opt_point, points_array, preset_arg, preset_robot,
    readonly, rows_array,
};
use crate::error::{no_solution, py_err};
use crate::kinematics::PyRobot;
use crate::map::PyGridMap;

/// The outcome of :func:`plan`: success flag, optimised and raw paths (N×2 float64, mm,
/// read-only), statistics and, when ``record_tree=True`` was given, the search tree.
/// Pickles and copies through its ``plan.json`` text.
#[pyclass(name = "PlanResult", module = "crrt", frozen)]
pub struct PyPlanResult {
    /// The core result, its own `plan.json` document.
    pub result: PlanResult,
}

impl PyPlanResult {
    /// The document the CLI writes as `plan.json`.
    pub fn file(&self, timings: bool, tree: bool) -> PlanFile {
        PlanFile::new(&self.result, timings, tree)
    }
}

#[pymethods]
impl PyPlanResult {
    /// Whether a path from start to goal was found.
    #[getter]
    fn success(&self) -> bool {
        self.result.success
    }

    /// Why planning failed, or ``None`` on success.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.result.reason.clone()
    }

    /// The optimised path, N×2 float64 (mm, read-only), start first and goal last; 0×2
    /// on failure.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(points_array(py, &self.result.path))
    }

    /// The tree path before node optimisation, N×2 float64 (mm, read-only).
    #[getter]
    fn raw_path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(points_array(py, &self.result.raw_path))
    }

    /// Run statistics (a read-only mapping; ``dict(...)`` copies it): ``iterations``, ``tree_nodes``, ``path_length_mm``,
    /// ``raw_path_length_mm``, ``path_nodes``, ``max_turn_rad``, ``time_s``,
    /// ``search_time_s``, ``optimize_time_s``.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mapping_to_py(py, serde_json::to_value(&self.result.stats))
    }

    /// Every planner parameter as used (the ``params`` of ``plan.json``; a read-only
    /// mapping).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mapping_to_py(py, serde_json::to_value(&self.result.params))
    }

    /// The planner's name (``continuum-rrt-star``, ``rrt-star`` or ``rrt``).
    #[getter]
    fn algorithm(&self) -> &'static str {
        self.result.params.algorithm.name()
    }

    /// Start ``(x, y)`` in mm.
    #[getter]
    fn start(&self) -> (f64, f64) {
        (self.result.start.x, self.result.start.y)
    }

    /// Goal ``(x, y)`` in mm.
    #[getter]
    fn goal(&self) -> (f64, f64) {
        (self.result.goal.x, self.result.goal.y)
    }

    /// Body radius (mm) the path keeps clear of obstacles.
    #[getter]
    fn radius(&self) -> f64 {
        self.result.params.radius
    }

    /// The clearance beyond the body radius ``crrt run``/:func:`run` planned and
    /// smoothed with, as a read-only mapping ``{"margin_mm", "max_extra_mm"}`` (the
    /// document's ``planning_clearance``), or ``None`` (:func:`plan` and :func:`smooth`
    /// keep the body radius alone).
    #[getter]
    fn planning_clearance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        crate::convert::planning_clearance_to_py(py, self.result.planning_clearance)
    }

    /// The search tree's edges as an E×4 float64 array of rows ``[x0, y0, x1, y1]``
    /// (parent → child, mm); empty unless planned with ``record_tree=True``.
    fn tree<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat = self
            .result
            .tree_edges
            .iter()
            .flat_map(|(a, b)| [a.x, a.y, b.x, b.y])
            .collect();
        rows_array(py, flat, 4)
    }

    /// The ``plan.json`` text, byte-identical to ``crrt plan`` for the same inputs.
    /// ``timings=False`` writes 0 for every time field (like ``--no-timings``);
    /// ``tree=False`` leaves the recorded tree out.
    #[pyo3(signature = (timings=true, tree=true))]
    fn to_json(&self, timings: bool, tree: bool) -> String {
        self.result.to_json(timings, tree)
    }

    /// Reads ``plan.json`` text (as written by ``crrt plan`` or :meth:`to_json`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(PyPlanResult {
            result: PlanResult::from_json(text).map_err(py_err)?,
        })
    }

    /// Raises :class:`NoSolutionError` (with the reason) if planning failed; returns
    /// the result itself otherwise, for chaining.
    fn raise_if_failed(slf: Bound<'_, Self>) -> PyResult<Bound<'_, Self>> {
        let r = &slf.get().result;
        if r.success {
            Ok(slf)
        } else {
            Err(no_solution(
                r.reason.clone().unwrap_or_else(|| "no path found".into()),
            ))
        }
    }

    fn __len__(&self) -> usize {
        self.result.path.len()
    }

    /// Pickles (and copies) through the ``plan.json`` text: ``from_json(to_json())``.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let ctor = slf.get_type().getattr("from_json")?;
        Ok((ctor, (slf.get().result.to_json(true, true),)))
    }

    fn __repr__(&self) -> String {
        let s = &self.result.stats;
        if self.result.success {
            format!(
                "PlanResult(success=True, algorithm={:?}, solver={:?}, nodes={}, length={:.1} mm, iterations={}, tree_nodes={})",
                self.result.params.algorithm.name(),
                s.solver,
                s.path_nodes,
                s.path_length_mm,
                s.iterations,
                s.tree_nodes
            )
        } else {
            format!(
                "PlanResult(success=False, algorithm={:?}, reason={:?})",
                self.result.params.algorithm.name(),
                self.result.reason.as_deref().unwrap_or("")
            )
        }
    }
}

crate::uint_arg!(seed_arg, "seed", u64);
crate::uint_arg!(opt max_iterations_arg, "max_iterations", usize);
crate::uint_arg!(opt refine_iterations_arg, "refine_iterations", usize);
crate::uint_arg!(opt fallback_after_arg, "fallback_after", usize);
crate::uint_arg!(opt max_neighbours_arg, "max_neighbours", usize);

/// Plans a collision-free path on ``map`` from ``start`` to ``goal`` (mm; default the
/// map's sidecar start and goal). Every ``PlannerParams`` field is a keyword; ``None``
/// means the core's default (SPEC §4): ``algorithm`` ``"continuum-rrt-star"``,
/// ``turn_constraint`` ``"curvature"``, ``refine_iterations`` 0, ``step`` 30 mm, ``radius`` the map's suggestion
/// or 15 mm, ``max_iterations`` 20000, ``goal_bias`` 0.05, ``uniform_mix`` 0.1,
/// ``max_turn`` the robot's ``max_bend`` (2π/3), ``min_turn_radius`` the robot's
/// ``arc_length / max_bend`` (300/(2π/3) mm; ``robot`` is a :class:`Robot`, default
/// ``Robot()``), ``node_scan`` ``"farthest"`` (``"forward"`` is the paper's scan),
/// ``fallback_after`` 1000 (the radius check before sampling; the heading lattice once
/// the tree stalls after that many iterations; 0 turns both off),
/// ``max_neighbours`` 64, ``optimize_margin`` 2 mm (extra
/// clearance node optimisation keeps for the smoother), ``refine_time_s`` none (a time
/// budget for improving the first solution; results then depend on the machine). The
/// ``preset`` (``"defaults"`` or ``"paper"``, the CLI's ``--preset``) is the parameter
/// set the ``None`` keywords (and, without ``robot``, the robot) come from; keywords
/// given explicitly override it (except ``adaptive_mix=True``, which, like the CLI's
/// ``--fixed-mix``, can only turn the adaptive share off); another name raises
/// :class:`InputError`. The
/// GIL is released while planning; Ctrl-C stops it with ``KeyboardInterrupt``. Returns
/// a :class:`PlanResult`; an unreachable goal gives ``success=False``, not an exception.
#[pyfunction]
#[pyo3(signature = (
    map, start=None, goal=None, *, algorithm=None, seed=0, step=None,
    radius=None, max_iterations=None, goal_tolerance=None, rewire_radius=None,
    rewire_gamma=None, goal_bias=None, bias_sigma=None, uniform_mix=None,
    adaptive_mix=true, max_turn=None, turn_constraint=None, min_turn_radius=None,
    start_heading=None, optimize=None, optimize_margin=None, refine_iterations=None,
    refine_time_s=None, record_tree=false, robot=None, node_scan=None, fallback_after=None,
    max_neighbours=None, preset=None
))]
#[allow(clippy::too_many_arguments, clippy::needless_update)]
pub fn plan(
    py: Python<'_>,
    map: &Bound<'_, PyGridMap>,
    start: Option<&Bound<'_, PyAny>>,
    goal: Option<&Bound<'_, PyAny>>,
    algorithm: Option<&str>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    step: Option<f64>,
    radius: Option<f64>,
    #[pyo3(from_py_with = max_iterations_arg)] max_iterations: Option<usize>,
    goal_tolerance: Option<f64>,
    rewire_radius: Option<f64>,
    rewire_gamma: Option<f64>,
    goal_bias: Option<f64>,
    bias_sigma: Option<f64>,
    uniform_mix: Option<f64>,
    adaptive_mix: bool,
    max_turn: Option<f64>,
    turn_constraint: Option<&str>,
    min_turn_radius: Option<f64>,
    start_heading: Option<f64>,
    optimize: Option<bool>,
    optimize_margin: Option<f64>,
    #[pyo3(from_py_with = refine_iterations_arg)] refine_iterations: Option<usize>,
    refine_time_s: Option<f64>,
    record_tree: bool,
    robot: Option<&Bound<'_, PyRobot>>,
    node_scan: Option<&str>,
    #[pyo3(from_py_with = fallback_after_arg)] fallback_after: Option<usize>,
    #[pyo3(from_py_with = max_neighbours_arg)] max_neighbours: Option<usize>,
    preset: Option<&str>,
) -> PyResult<PyPlanResult> {
    let preset = preset_arg(preset)?;
    let grid = map.get();
    let m = grid.map();
    let options = PlanOptions {
        start: opt_point(start, "start")?.map(|p| [p.x, p.y]),
        goal: opt_point(goal, "goal")?.map(|p| [p.x, p.y]),
        algorithm: algorithm.map(str::parse).transpose().map_err(py_err)?,
        seed: Some(seed),
        step,
        radius,
        max_iterations,
        goal_tolerance,
        rewire_radius,
        rewire_gamma,
        goal_bias,
        bias_sigma,
        uniform_mix,
        // As the CLI's `--fixed-mix`: `adaptive_mix=False` turns the adaptive share off;
        // True keeps the preset's (crrt's: on; the paper's: off).
        fixed_mix: !adaptive_mix,
        max_turn,
        turn_constraint: turn_constraint
            .map(str::parse)
            .transpose()
            .map_err(py_err)?,
        min_turn_radius,
        start_heading,
        optimize,
        optimize_margin,
        refine_iterations,
        refine_time_s,
        node_scan: node_scan.map(str::parse).transpose().map_err(py_err)?,
        fallback_after,
        max_neighbours,
        preset,
    };
    let robot = match robot {
        Some(r) => r.get().robot.clone(),
        None => preset_robot(preset, Robot::default().body_radius)?,
    };
    let mut setup = options.resolve(m, &robot).map_err(py_err)?;
    setup.params.record_tree = record_tree;
    let checker = grid.checker(py);
    let core_map = m.clone();
    let result = detached_interruptible(py, move |stop| {
        let cancel = || stop.load(Ordering::Relaxed);
        plan_with_hooks(
            &core_map,
            &checker,
            setup.start,
            setup.goal,
            &setup.params,
            &cancel,
        )
    })?;
    Ok(PyPlanResult { result })
}
