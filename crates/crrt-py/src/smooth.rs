//! `crrt.smooth` and `crrt.SmoothResult`.

use crrt_core::geom::Vec2;
use crrt_core::kinematics::Robot;
use crrt_core::pipeline::SmoothOptions;
use crrt_core::planner::PlannerParams;
use crrt_core::smooth::{SmoothCurve, SmoothResult, smooth_path};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLikeDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::convert::{detached, points, preset_arg, preset_robot, readonly, rows_array};
use crate::error::{param_err, py_err};
use crate::kinematics::PyRobot;
use crate::map::PyGridMap;
use crate::plan::PyPlanResult;

/// A smoothed trajectory (SPEC §5): samples by arc length with heading and signed
/// curvature, the curvature check against the robot's limit, and the collision flag
/// (arrays are read-only). :meth:`eval` evaluates the curve itself at any arc length in
/// ``[0, length]``. Pickles and copies through its ``smooth.json`` text, with the curve.
#[pyclass(name = "SmoothResult", module = "crrt", frozen)]
pub struct PySmoothResult {
    /// The curve (for `eval`); `None` for a result read from JSON.
    pub curve: Option<SmoothCurve>,
    /// The `smooth.json` document.
    pub result: SmoothResult,
}

fn pairs<'py>(py: Python<'py>, v: &[[f64; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    readonly(rows_array(py, v.iter().flatten().copied().collect(), 2))
}

#[pymethods]
impl PySmoothResult {
    /// Samples every ``ds`` mm of arc length, M×5 float64 rows ``[s, x, y, heading,
    /// curvature]`` (mm, rad, 1/mm; curvature positive turning left; read-only); the
    /// last row is exactly at the end.
    #[getter]
    fn samples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        readonly(rows_array(
            py,
            self.result.samples.iter().flatten().copied().collect(),
            5,
        ))
    }

    /// The control points (K×2, read-only): the spline's control polygon, or the path
    /// nodes for ``fillet``.
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pairs(py, &self.result.control_points)
    }

    /// Largest |κ| over the exact curve (1/mm), not just the samples.
    #[getter]
    fn max_curvature(&self) -> f64 {
        self.result.max_curvature
    }

    /// The same value as ``max_curvature`` (1/mm).
    #[getter]
    fn peak_curvature(&self) -> f64 {
        self.result.peak_curvature
    }

    /// The robot's curvature limit κmax = θmax / L (1/mm).
    #[getter]
    fn curvature_limit(&self) -> f64 {
        self.result.curvature_limit
    }

    /// Whether the curve keeps ``radius`` clear of obstacles.
    #[getter]
    fn collision_free(&self) -> bool {
        self.result.collision_free
    }

    /// Whether the sampled curvature stays within the limit everywhere.
    #[getter]
    fn within_limit(&self) -> bool {
        self.result.exceeds_limit.is_empty()
    }

    /// Arc-length intervals ``[s0, s1]`` (J×2, mm, read-only) where |κ| exceeds the
    /// limit.
    #[getter]
    fn exceeds_limit<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pairs(py, &self.result.exceeds_limit)
    }

    /// Body radius kept clear (mm).
    #[getter]
    fn radius(&self) -> f64 {
        self.result.radius
    }

    /// The clearance beyond the body radius ``crrt run``/:func:`run` planned and
    /// smoothed with, as a read-only mapping ``{"margin_mm", "max_extra_mm"}`` (the
    /// document's ``planning_clearance``), or ``None`` (:func:`plan` and :func:`smooth`
    /// keep the body radius alone).
    #[getter]
    fn planning_clearance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        crate::convert::planning_clearance_to_py(py, self.result.planning_clearance)
    }

    /// ``m_k`` used at each interior path node (read-only; empty for ``fillet``).
    #[getter]
    fn m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        readonly(self.result.m.clone().into_pyarray(py))
    }

    /// Arc radius at each rounded corner (mm, read-only; empty for ``bspline``).
    #[getter]
    fn arc_radii<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        readonly(self.result.arc_radii.clone().into_pyarray(py))
    }

    /// Spline degree (0 for ``fillet``).
    #[getter]
    fn degree(&self) -> usize {
        self.result.degree
    }

    /// Sample spacing (mm).
    #[getter]
    fn ds(&self) -> f64 {
        self.result.ds
    }

    /// Arc length of the curve (mm).
    #[getter]
    fn length(&self) -> f64 {
        self.result.length
    }

    /// ``bspline`` or ``fillet``.
    #[getter]
    fn method(&self) -> &'static str {
        self.result.method.name()
    }

    /// Evaluates the curve at arc length(s) ``s`` (mm, each in ``[0, length]``; a value
    /// outside raises :class:`InputError` naming it and the range): an array of shape
    /// ``s.shape + (5,)`` with rows ``[s, x, y, heading, curvature]`` like
    /// :attr:`samples` (a float gives shape ``(5,)``).
    fn eval<'py>(
        &self,
        py: Python<'py>,
        s: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let mut shape = s.shape().to_vec();
        let values: Vec<f64> = s.as_array().iter().copied().collect();
        if let Some(bad) = values.iter().find(|v| v.is_nan()) {
            return Err(param_err(
                "s",
                format!("arc lengths must be numbers, got {bad}"),
            ));
        }
        let length = self.result.length;
        if let Some(bad) = values.iter().find(|v| !(0.0..=length).contains(*v)) {
            return Err(param_err(
                "s",
                format!(
                    "arc length {bad} mm is outside the curve, whose arc lengths run over \
                     [0, {length}] mm"
                ),
            ));
        }
        let Some(curve) = &self.curve else {
            return Err(param_err(
                "s",
                "this result was read from JSON and holds samples only; eval needs the curve \
                 (smooth the path again, or interpolate `samples`)",
            ));
        };
        let flat = py.detach(|| {
            values
                .iter()
                .flat_map(|&v| {
                    let p = curve.eval(v);
                    [p.s, p.pos.x, p.pos.y, p.heading, p.curvature]
                })
                .collect::<Vec<f64>>()
        });
        shape.push(5);
        Ok(ArrayD::from_shape_vec(IxDyn(&shape), flat)
            .map_err(|e| param_err("s", e.to_string()))?
            .into_pyarray(py))
    }

    /// The ``smooth.json`` text (stable keys of SPEC §7), byte-identical to
    /// ``crrt smooth`` for the same inputs.
    fn to_json(&self) -> String {
        self.result.to_json()
    }

    /// Reads ``smooth.json`` text (as written by ``crrt smooth`` or :meth:`to_json`).
    /// The result holds the samples and checks but not the curve: :meth:`eval` is not
    /// available; :func:`track` works.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let result = SmoothResult::from_json(text).map_err(py_err)?;
        Ok(PySmoothResult {
            curve: None,
            result,
        })
    }

    /// Pickles (and copies) through the ``smooth.json`` text; a result that holds its
    /// curve gets the curve rebuilt (``SmoothCurve::from_result``), so :meth:`eval`
    /// keeps working.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, bool))> {
        let me = slf.get();
        let ctor = slf.get_type().getattr("_restore")?;
        Ok((ctor, (me.result.to_json(), me.curve.is_some())))
    }

    /// The inverse of :meth:`__reduce__`.
    #[staticmethod]
    fn _restore(text: &str, with_curve: bool) -> PyResult<Self> {
        let result = SmoothResult::from_json(text).map_err(py_err)?;
        let curve = if with_curve {
            Some(SmoothCurve::from_result(&result).map_err(py_err)?)
        } else {
            None
        };
        Ok(PySmoothResult { curve, result })
    }

    fn __repr__(&self) -> String {
        let r = &self.result;
        format!(
            "SmoothResult(method={:?}, length={:.1} mm, samples={}, max_curvature={:.5}/mm, curvature_limit={:.5}/mm, collision_free={})",
            r.method.name(),
            r.length,
            r.samples.len(),
            r.max_curvature,
            r.curvature_limit,
            if r.collision_free { "True" } else { "False" }
        )
    }
}

crate::uint_arg!(opt degree_arg, "degree", usize);

/// The path to smooth: a :class:`PlanResult` (its optimised path; a failed plan is an
/// input error) or any N×2 array of points.
fn path_of(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Vec2>, Option<PlannerParams>)> {
    if let Ok(plan) = obj.cast::<PyPlanResult>() {
        let p = &plan.get().result;
        let path = p.usable_path().map_err(py_err)?;
        return Ok((path, Some(p.params.clone())));
    }
    Ok((points(obj, "path")?, None))
}

/// Smooths a planned path: ``method="auto"`` (the default, as in ``crrt smooth`` and
/// ``crrt run``) takes the B-spline when it keeps within ``curvature_limit``, else the
/// fillet when that is collision-free; ``"bspline"`` is the paper's clamped B-spline with
/// adaptive local nodes; ``"fillet"`` lines and arcs of radius ``min_turn_radius`` (for
/// paths planned with ``turn_constraint="curvature"``).
///
/// ``plan_or_path`` is a :class:`PlanResult` or an N×2 array. ``radius`` defaults to
/// the plan's body radius, else the map's suggestion, else 15 mm. ``None`` for the
/// other keywords means the core's default (SPEC §5): ``degree`` 3, ``ds`` 5 mm,
/// ``m_min`` 2, ``m_max`` 64, adaptive ``m``, ``min_turn_radius`` the plan's (else the
/// robot's ``arc_length / max_bend``, 300/(2π/3) mm), ``curvature_limit`` its inverse
/// ((2π/3)/300 1/mm), ``check_step`` 1 mm; ``robot`` a :class:`Robot` (default ``Robot()``). With
/// ``require_collision_free=True`` a curve that cannot be proven clear raises
/// :class:`NoSolutionError`; with ``False`` it is returned with ``collision_free=False``.
/// ``preset`` (``"defaults"`` or ``"paper"``, the CLI's ``--preset``) is the parameter
/// set the ``None`` keywords (and, without ``robot``, the robot) come from: the paper's
/// is the B-spline with m = 17; keywords given explicitly override it; another name
/// raises :class:`InputError`.
#[pyfunction]
#[pyo3(signature = (
    map, plan_or_path, radius=None, method=None, *, degree=None, ds=None, m_min=None,
    m_max=None, m=None, curvature_limit=None, min_turn_radius=None, check_step=None,
    require_collision_free=true, robot=None, preset=None
))]
#[allow(clippy::too_many_arguments, clippy::needless_update)]
pub fn smooth(
    py: Python<'_>,
    map: &Bound<'_, PyGridMap>,
    plan_or_path: &Bound<'_, PyAny>,
    radius: Option<f64>,
    method: Option<&str>,
    #[pyo3(from_py_with = degree_arg)] degree: Option<usize>,
    ds: Option<f64>,
    m_min: Option<f64>,
    m_max: Option<f64>,
    m: Option<f64>,
    curvature_limit: Option<f64>,
    min_turn_radius: Option<f64>,
    check_step: Option<f64>,
    require_collision_free: bool,
    robot: Option<&Bound<'_, PyRobot>>,
    preset: Option<&str>,
) -> PyResult<PySmoothResult> {
    let preset = preset_arg(preset)?;
    let grid = map.get();
    let (path, plan) = path_of(plan_or_path)?;
    let options = SmoothOptions {
        method: method.map(str::parse).transpose().map_err(py_err)?,
        degree,
        ds,
        m_min,
        m_max,
        m,
        radius,
        curvature_limit,
        min_turn_radius,
        check_step,
        allow_unproven: !require_collision_free,
        preset,
    };
    let robot = match robot {
        Some(r) => r.get().robot.clone(),
        None => preset_robot(preset, Robot::default().body_radius)?,
    };
    let params = options
        .resolve(&robot, plan.as_ref(), grid.map().radius)
        .map_err(py_err)?;
    let checker = grid.checker(py);
    let (curve, mut result) = detached(py, move || smooth_path(&path, &checker, &params))?;
    result.map = grid.map().source.clone();
    Ok(PySmoothResult {
        curve: Some(curve),
        result,
    })
}
