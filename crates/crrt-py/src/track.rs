//! `crrt.track` and `crrt.TrackResult`.

use std::sync::Mutex;
use std::sync::atomic::Ordering;

use crrt_core::kinematics::Robot;
use crrt_core::pipeline::TrackOptions;
use crrt_core::track::{TrackResult, TrackStep, Trajectory, track as core_track};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLike2};
use numpy::{PyUntypedArrayMethods, ndarray::ArrayD, ndarray::IxDyn};
use pyo3::prelude::*;

use crate::convert::{
    detached_interruptible, mapping_to_py, preset_arg, preset_robot, readonly, rows_array,
};
use crate::error::{param_err, py_err, warn_if_unsafe};
use crate::kinematics::PyRobot;
use crate::map::PyGridMap;
use crate::smooth::PySmoothResult;
use crrt_core::safety::endpoint_note;
use pyo3::marker::Ungil;

/// The outcome of :func:`track`: per feed step the tip position ``s``, the base pose,
/// the section bends (β, and the equivalent θ, φ), the tendon-length commands, the
/// errors, the collision flag and (with ``include_body=True``) the body points, as
/// read-only numpy arrays with one row per step; plus the summary of SPEC §6. Pickles
/// and copies through its ``track.json`` text.
#[pyclass(name = "TrackResult", module = "crrt", frozen)]
pub struct PyTrackResult {
    /// The `track.json` document.
    pub result: TrackResult,
}

impl PyTrackResult {
    fn column<'py, T: numpy::Element>(
        &self,
        py: Python<'py>,
        f: impl Fn(&TrackStep) -> T,
    ) -> PyResult<Bound<'py, PyArray1<T>>> {
        readonly(
            self.result
                .steps
                .iter()
                .map(f)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )
    }

    fn per_section<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&crrt_core::track::TrackStep) -> &Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = self
            .result
            .steps
            .iter()
            .flat_map(|s| f(s).iter().copied())
            .collect();
        readonly(rows_array(py, flat, self.result.robot.sections))
    }
}

#[pymethods]
impl PyTrackResult {
    /// Number of steps T.
    fn __len__(&self) -> usize {
        self.result.steps.len()
    }

    /// Tip position along the trajectory at each step, (T,) mm.
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.s)
    }

    /// Base pose ``[x, y, heading]`` at each step, (T, 3).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = self.result.steps.iter().flat_map(|s| s.base).collect();
        readonly(rows_array(py, flat, 3))
    }

    /// Signed planar bend β of each section, (T, n) rad (the name of SPEC §7).
    #[getter]
    fn bend<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.per_section(py, |s| &s.bend)
    }

    /// Alias of `bend`.
    #[getter]
    fn bends<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.bend(py)
    }

    /// Bending angle θ of each section, (T, n) rad.
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.per_section(py, |s| &s.theta)
    }

    /// Bending-plane angle φ of each section (0 or π), (T, n) rad.
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.per_section(py, |s| &s.phi)
    }

    /// Tendon-length commands L_ji (Eq. 8), (T, n, 3) mm.
    #[getter]
    fn tendon_lengths<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.result.robot.sections;
        let flat: Vec<f64> = self
            .result
            .steps
            .iter()
            .flat_map(|s| s.tendon_lengths.iter().flatten().copied())
            .collect();
        let t = self.result.steps.len();
        readonly(
            ArrayD::from_shape_vec(IxDyn(&[t, n, 3]), flat)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
                .into_pyarray(py),
        )
    }

    /// Tip position ``[x, y]`` at each step, (T, 2) mm.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = self.result.steps.iter().flat_map(|s| s.tip).collect();
        readonly(rows_array(py, flat, 2))
    }

    /// Path error E_path (RMS over body points, Eq. 16) at each step, (T,) mm.
    #[getter]
    fn e_path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.e_path)
    }

    /// Tip error E_tip (Eq. 17) at each step, (T,) mm.
    #[getter]
    fn e_tip<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.e_tip)
    }

    /// Cost F = E_path + λ·E_tip (Eq. 18) at each step, (T,).
    #[getter]
    fn cost<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.cost)
    }

    /// Whether the body (with its radius) collides at each step, (T,) bool.
    #[getter]
    fn collision<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        self.column(py, |s| s.collision)
    }

    /// How deep (mm) the body reaches into its radius's clearance at each step (0 where
    /// clear), (T,).
    #[getter]
    fn penetration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.penetration_mm)
    }

    /// Where the body reaches deepest at each step: the body point ``[x, y]`` (mm) next
    /// to the deepest-reaching capsule, nearer the obstacle; NaN where the step is
    /// clear, (T, 2). ``contact_along`` is its distance along the body from the base.
    #[getter]
    fn contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = self
            .result
            .steps
            .iter()
            .flat_map(|s| s.contact.map_or([f64::NAN; 2], |c| c.point))
            .collect();
        readonly(rows_array(py, flat, 2))
    }

    /// Arc length (mm) from the base along the body of each step's ``contact`` point;
    /// NaN where the step is clear, (T,).
    #[getter]
    fn contact_along<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.column(py, |s| s.contact.map_or(f64::NAN, |c| c.along_mm))
    }

    /// Whether the body touches beyond ``CONTACT_TOLERANCE_MM`` at each step (the steps
    /// that make a track unsafe; ``collision`` also flags those touching only within
    /// it), (T,) bool.
    #[getter]
    fn touching<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        self.column(py, TrackStep::touches)
    }

    /// The body points of every step, (T, K, 2) mm, or ``None`` unless tracked with
    /// ``include_body=True`` (left out by default, as by ``crrt track``; ``Robot.body``
    /// recomputes one from its step's ``base`` and ``bends``).
    #[getter]
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        let steps = &self.result.steps;
        let Some(k) = steps.first().and_then(|s| s.body.as_ref()).map(Vec::len) else {
            return Ok(None);
        };
        let mut flat = Vec::with_capacity(steps.len() * k * 2);
        for s in steps {
            match &s.body {
                Some(b) if b.len() == k => flat.extend(b.iter().flatten()),
                _ => return Ok(None),
            }
        }
        Ok(Some(readonly(
            ArrayD::from_shape_vec(IxDyn(&[steps.len(), k, 2]), flat)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
                .into_pyarray(py),
        )?))
    }

    /// ``max_e_path_mm``, ``max_e_tip_mm``, ``mean_e_path_mm``, ``mean_e_tip_mm``,
    /// ``max_e_path_pct``, ``max_e_tip_pct`` (% of the robot length), ``colliding_steps``,
    /// ``safe`` (whole-body safety), ``max_penetration_mm``, ``steps``,
    /// ``robot_length_mm``, ``trajectory_length_mm``, ``evaluations``, ``time_s`` (a
    /// read-only mapping; ``dict(...)`` copies it).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mapping_to_py(py, serde_json::to_value(&self.result.summary))
    }

    /// Whole-body safety (``summary['safe']``): no checked body point of any step comes
    /// within the body radius of an obstacle or the map border.
    #[getter]
    fn safe(&self) -> bool {
        self.result.summary.safe
    }

    /// The verdict of an unsafe track in one line (how many steps touch, where, how
    /// deep), as ``crrt track`` prints it; ``None`` for a safe track.
    #[getter]
    fn safety_message(&self) -> Option<String> {
        self.result.safety_message()
    }

    /// The safety verdict in a few words, as ``crrt track``'s summary line shows it:
    /// ``safe``, ``safe (N steps touching within the 0.01 mm contact tolerance)`` or
    /// ``NOT SAFE: n of N steps touch (deepest d mm)``.
    #[getter]
    fn verdict(&self) -> String {
        self.result.verdict()
    }

    /// Every tracking parameter as used (a read-only mapping; ``dict(...)`` copies it).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        mapping_to_py(py, serde_json::to_value(&self.result.params))
    }

    /// The robot that was tracked.
    #[getter]
    fn robot(&self) -> PyResult<PyRobot> {
        PyRobot::wrap(self.result.robot.clone())
    }

    /// The ``track.json`` text, byte-identical to ``crrt track`` for the same inputs
    /// (track with ``timings=False`` for ``--no-timings``).
    fn to_json(&self) -> String {
        self.result.to_json()
    }

    /// Reads ``track.json`` text (as written by ``crrt track`` or :meth:`to_json`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(PyTrackResult {
            result: TrackResult::from_json(text).map_err(py_err)?,
        })
    }

    /// Pickles (and copies) through the ``track.json`` text: ``from_json(to_json())``.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let ctor = slf.get_type().getattr("from_json")?;
        Ok((ctor, (slf.get().result.to_json(),)))
    }

    fn __repr__(&self) -> String {
        let s = &self.result.summary;
        format!(
            "TrackResult(steps={}, max_e_path={:.3} mm ({:.2} %), max_e_tip={:.3} mm ({:.2} %), colliding_steps={}, {})",
            s.steps,
            s.max_e_path_mm,
            s.max_e_path_pct,
            s.max_e_tip_mm,
            s.max_e_tip_pct,
            s.colliding_steps,
            self.result.verdict()
        )
    }
}

/// The trajectory to track and the body radius it was smoothed for.
fn trajectory_of(obj: &Bound<'_, PyAny>) -> PyResult<(Trajectory, Option<f64>)> {
    if let Ok(sm) = obj.cast::<PySmoothResult>() {
        let r = &sm.get().result;
        let traj = Trajectory::from_smooth_result(r).map_err(py_err)?;
        return Ok((traj, Some(r.radius)));
    }
    let arr = obj
        .extract::<PyArrayLike2<'_, f64, AllowTypeChange>>()
        .map_err(|e| {
            param_err(
                "trajectory",
                format!("expected a SmoothResult or an M x 5 array of samples [s, x, y, heading, curvature] ({e})"),
            )
        })?;
    if arr.shape()[1] != 5 {
        return Err(param_err(
            "trajectory",
            format!(
                "expected an M x 5 array [s, x, y, heading, curvature], got shape {:?}",
                arr.shape()
            ),
        ));
    }
    let rows: Vec<[f64; 5]> = arr
        .as_array()
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4]])
        .collect();
    Ok((Trajectory::from_samples(&rows).map_err(py_err)?, None))
}

crate::uint_arg!(seed_arg, "seed", u64);
crate::uint_arg!(opt particles_arg, "particles", usize);
crate::uint_arg!(opt pso_iterations_arg, "pso_iterations", usize);
crate::uint_arg!(opt patience_arg, "patience", usize);

/// Tracks a smoothed trajectory follow-the-leader (SPEC §6): the tip advances by
/// ``feed_step`` mm from the start to the end; at each step a particle swarm (evaluated
/// in parallel, with the GIL released) picks the section bends that keep the body on the
/// trajectory, and the body is checked for collisions.
///
/// ``trajectory`` is a :class:`SmoothResult` or an M×5 array of samples. ``robot``
/// defaults to :class:`Robot` ``()`` with the trajectory's body radius; ``radius``
/// overrides the body radius of either. ``None`` keywords take the core's defaults:
/// ``feed_step`` 10 mm, ``lambda_`` (λ) 1, ``particles`` 40, ``pso_iterations`` 100,
/// ``patience`` 20 (a step's swarm stops after that many iterations without
/// improvement; 0 runs every iteration, as the paper's standard PSO does) and the standard swarm
/// constants. ``repair`` (default on) re-solves a step whose body touches an obstacle
/// with a penalty on the penetration and keeps the result when it is collision-free.
/// ``include_body=True`` stores every step's body points (the core's default, as in
/// ``crrt track`` and ``crrt.run``, leaves them out). ``timings=False`` writes 0 for the time (byte-stable
/// JSON). ``progress(done, total)`` is called as steps complete (``(0, total)`` first,
/// ``(total, total)`` last, possibly in batches between); returning ``False`` stops
/// the run with ``KeyboardInterrupt``, as does Ctrl-C (``None`` or any other value goes
/// on; an exception raised by the callback is re-raised). Results are identical for
/// any thread count. ``preset`` (``"defaults"`` or ``"paper"``, the CLI's ``--preset``)
/// is the parameter set the ``None`` keywords (and, without ``robot``, the robot) come
/// from: the paper's is the plain swarm (no warm start, descent, patience or repair);
/// keywords given explicitly override it (except ``repair=True``, which, like the
/// CLI's ``--no-repair``, can only turn repair off); another name raises
/// :class:`InputError`. An unsafe track (``safe`` False, where ``crrt track`` exits 1)
/// is returned with an :class:`UnsafeTrackWarning` naming how many steps touch, where
/// and how deep (ending with the note ``crrt track`` prints where the deepest contact
/// lies by a start or goal with little room beyond the radius); ``allow_contact=True``
/// (the CLI's ``--allow-contact``) accepts it without the warning.
#[pyfunction]
#[pyo3(signature = (
    map, trajectory, robot=None, *, radius=None, seed=0, feed_step=None, lambda_=None,
    particles=None, pso_iterations=None, inertia=None, cognitive=None, social=None,
    max_velocity=None, patience=None, include_body=None, warm_start=None, parallel=None,
    refine=None, repair=None, check_feeder=None, timings=true, progress=None, preset=None,
    allow_contact=false
))]
#[allow(clippy::too_many_arguments, clippy::needless_update)]
pub fn track(
    py: Python<'_>,
    map: &Bound<'_, PyGridMap>,
    trajectory: &Bound<'_, PyAny>,
    robot: Option<&Bound<'_, PyRobot>>,
    radius: Option<f64>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    feed_step: Option<f64>,
    lambda_: Option<f64>,
    #[pyo3(from_py_with = particles_arg)] particles: Option<usize>,
    #[pyo3(from_py_with = pso_iterations_arg)] pso_iterations: Option<usize>,
    inertia: Option<f64>,
    cognitive: Option<f64>,
    social: Option<f64>,
    max_velocity: Option<f64>,
    #[pyo3(from_py_with = patience_arg)] patience: Option<usize>,
    include_body: Option<bool>,
    warm_start: Option<bool>,
    parallel: Option<bool>,
    refine: Option<bool>,
    repair: Option<bool>,
    check_feeder: Option<bool>,
    timings: bool,
    progress: Option<Py<PyAny>>,
    preset: Option<&str>,
    allow_contact: bool,
) -> PyResult<PyTrackResult> {
    let preset = preset_arg(preset)?;
    let (traj, smooth_radius) = trajectory_of(trajectory)?;
    let mut robot: Robot = match robot {
        Some(r) => r.get().robot.clone(),
        None => preset_robot(
            preset,
            smooth_radius.unwrap_or(Robot::default().body_radius),
        )?,
    };
    if let Some(r) = radius {
        robot.body_radius = r;
    }
    robot.validate().map_err(py_err)?;
    let params = TrackOptions {
        feed_step,
        lambda: lambda_,
        particles,
        pso_iterations,
        patience,
        // `None`: the core's default (bodies left out, as by `crrt track`).
        body: include_body.unwrap_or(TrackOptions::default().body),
        no_repair: repair == Some(false),
        seed: Some(seed),
        inertia,
        cognitive,
        social,
        max_velocity,
        warm_start,
        parallel,
        refine,
        check_feeder,
        no_timings: !timings,
        preset,
    }
    .resolve()
    .map_err(py_err)?;
    let checker = map.get().checker(py);
    let outcome = with_progress(py, progress, |on_step, _| {
        core_track(&traj, &checker, &robot, &params, on_step)
    });
    let source = map.get().map().source.clone();
    let mut result = outcome?;
    result.map = source;
    let note = endpoint_note(&checker, &traj, &result);
    warn_if_unsafe(py, &result, allow_contact, note)?;
    Ok(PyTrackResult { result })
}

/// Runs `f` with the GIL released (see [`detached_interruptible`]), handing it a
/// progress hook that calls the Python callback `progress(done, total)` (with the GIL,
/// from a worker thread) and a cancel hook for work without progress reports (true once
/// the run should stop). The run stops when the callback returns exactly ``False``,
/// when it raises (its exception is re-raised here, unchanged) or on Ctrl-C
/// (`KeyboardInterrupt`).
pub fn with_progress<T, F>(py: Python<'_>, progress: Option<Py<PyAny>>, f: F) -> PyResult<T>
where
    F: Ungil
        + Send
        + FnOnce(&dyn Fn(usize, usize) -> bool, &dyn Fn() -> bool) -> crrt_core::Result<T>,
    T: Send,
{
    // An error raised by the progress callback, re-raised after the run.
    let failure: Mutex<Option<PyErr>> = Mutex::new(None);
    let outcome = detached_interruptible(py, |stop| {
        let on_step = |done: usize, total: usize| -> bool {
            if stop.load(Ordering::Relaxed) {
                return false;
            }
            let Some(cb) = &progress else {
                return true;
            };
            Python::attach(|py| match cb.call1(py, (done, total)) {
                Ok(v) => !v.bind(py).is(pyo3::types::PyBool::new(py, false)),
                Err(e) => {
                    if let Ok(mut f) = failure.lock() {
                        *f = Some(e);
                    }
                    false
                }
            })
        };
        let cancel = || stop.load(Ordering::Relaxed);
        f(&on_step, &cancel)
    });
    if let Some(e) = failure.lock().ok().and_then(|mut f| f.take()) {
        return Err(e);
    }
    outcome
}
