//! `crrt.run` and `crrt.RunResult`: the core's pipeline (plan → smooth → track), as
//! `crrt run` runs it.

use crrt_core::pipeline::{
    Hooks, Pipeline, PlanOptions, RobotOptions, RunOptions, SmoothOptions, Stage, TrackOptions,
};
use crrt_core::safety::Effort;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::convert::{opt_point, preset_arg};
use crate::error::{no_solution, param_err, py_err, warn_if_unsafe};
use crate::kinematics::PyRobot;
use crate::map::PyGridMap;
use crate::plan::PyPlanResult;
use crate::smooth::PySmoothResult;
use crate::track::{PyTrackResult, with_progress};

/// The outcome of :func:`run`: the plan, and the trajectory and track as far as the run
/// got, with the notes of what the run decided (e.g. dropping the margin). Pickles and
/// copies by its parts.
#[pyclass(name = "RunResult", module = "crrt", frozen)]
pub struct PyRunResult {
    plan: Py<PyPlanResult>,
    smooth: Option<Py<PySmoothResult>>,
    track: Option<Py<PyTrackResult>>,
    notes: Vec<String>,
    failure: Option<String>,
    pushed_mm: f64,
}

#[pymethods]
impl PyRunResult {
    /// The :class:`PlanResult` (``plan.json``).
    #[getter]
    fn plan(&self, py: Python<'_>) -> Py<PyPlanResult> {
        self.plan.clone_ref(py)
    }

    /// The :class:`SmoothResult` (``smooth.json``), or ``None`` if the run stopped before.
    #[getter]
    fn smooth(&self, py: Python<'_>) -> Option<Py<PySmoothResult>> {
        self.smooth.as_ref().map(|s| s.clone_ref(py))
    }

    /// The :class:`TrackResult` (``track.json``), or ``None`` if the run stopped before.
    #[getter]
    fn track(&self, py: Python<'_>) -> Option<Py<PyTrackResult>> {
        self.track.as_ref().map(|t| t.clone_ref(py))
    }

    /// What the run decided on the user's behalf, one sentence each.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// Largest distance (mm) the kept round pushed a planned path node into free space
    /// (``plan.path`` is then the pushed path, ``plan.raw_path`` the tree's); 0 if none.
    #[getter]
    fn pushed_mm(&self) -> f64 {
        self.pushed_mm
    }

    /// Why the run stopped before tracking (no path, no clear curve), or ``None``.
    #[getter]
    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }

    /// Whether the run planned, smoothed and tracked.
    #[getter]
    fn success(&self) -> bool {
        self.track.is_some()
    }

    /// Whether the run tracked and its track is safe (``track.safe``): what ``crrt run``
    /// exits 0 for.
    #[getter]
    fn safe(&self, py: Python<'_>) -> bool {
        self.track
            .as_ref()
            .is_some_and(|t| t.bind(py).get().result.summary.safe)
    }

    /// Raises :class:`NoSolutionError` (with the reason) if the run stopped before
    /// tracking; returns the result itself otherwise.
    fn raise_if_failed(slf: Bound<'_, Self>) -> PyResult<Bound<'_, Self>> {
        match &slf.get().failure {
            Some(f) => Err(no_solution(f.clone())),
            None => Ok(slf),
        }
    }

    /// Pickles (and copies) by its parts, each through its JSON document.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            Py<PyPlanResult>,
            Option<Py<PySmoothResult>>,
            Option<Py<PyTrackResult>>,
            Vec<String>,
            Option<String>,
            f64,
        ),
    )> {
        let me = slf.get();
        let ctor = slf.get_type().getattr("_restore")?;
        Ok((
            ctor,
            (
                me.plan(py),
                me.smooth(py),
                me.track(py),
                me.notes.clone(),
                me.failure.clone(),
                me.pushed_mm,
            ),
        ))
    }

    /// The inverse of :meth:`__reduce__`.
    #[staticmethod]
    fn _restore(
        plan: Py<PyPlanResult>,
        smooth: Option<Py<PySmoothResult>>,
        track: Option<Py<PyTrackResult>>,
        notes: Vec<String>,
        failure: Option<String>,
        pushed_mm: f64,
    ) -> Self {
        PyRunResult {
            plan,
            smooth,
            track,
            notes,
            failure,
            pushed_mm,
        }
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        match &self.failure {
            None => {
                let safe = if self.safe(py) { "True" } else { "False" };
                format!("RunResult(success=True, safe={safe})")
            }
            Some(f) => format!("RunResult(success=False, failure={f:?})"),
        }
    }
}

crate::uint_arg!(seed_arg, "seed", u64);

/// Python-friendly keyword names for the options whose CLI form is a negated flag, or
/// whose name is a Python keyword: (keyword, option field, negated).
const ALIASES: [(&str, &str, bool); 4] = [
    ("lambda_", "lambda", false),
    ("include_body", "body", false),
    ("repair", "no_repair", true),
    ("adaptive_mix", "fixed_mix", true),
];

/// Plans, smooths and tracks on ``map`` in one go, exactly as ``crrt run`` does (the
/// same defaults and policy, the same documents byte for byte): the planner and the
/// smoother keep the body radius plus ``margin`` (default 10 mm) clear, falling back to
/// the radius alone with a note; the smoother is ``auto``; tracking checks the body with
/// its radius.
///
/// ``start``/``goal`` default to the map's sidecar. ``robot`` (a :class:`Robot`) gives
/// the dimensions (its body radius is used unless ``radius=`` is given; without a robot
/// the radius is the map's suggestion, else 15 mm; or give the dimensions as keywords,
/// ``sections``, ``arc_length``, …). ``seed`` seeds the planner and the swarm. Every
/// other option of :func:`plan`, :func:`smooth` and :func:`track` is a keyword with the
/// same name (``radius``, ``step``, ``turn_constraint``, ``method``,
/// ``ds``, ``particles``, ``patience``, ``repair``, ``include_body``, ``lambda_``, …);
/// an unknown keyword raises :class:`InputError`. ``preset="paper"`` (or
/// ``"defaults"``, the CLI's ``--preset``) is the parameter set of every stage whose
/// keywords are not given (with the paper's robot unless ``robot`` is given; the margin
/// is then 0 unless ``margin`` is given); another name raises :class:`InputError`. ``progress(done, total)`` reports
/// tracking steps; returning ``False`` stops the run (``KeyboardInterrupt``), as does
/// Ctrl-C (while tracking); an exception raised by the callback is re-raised.
/// ``stage(name)`` is called as each stage starts: ``"plan"``, ``"smooth"``,
/// ``"track"``, and ``"shape"`` while the safety policy's last step reshapes the curve
/// (a search of up to several seconds that reports no steps; the track of its curve
/// follows as ``"track"`` again); an exception it raises stops the run and is re-raised. ``timings=False`` writes 0 for every time field.
/// An unsafe track (``RunResult.safe`` False, where ``crrt run`` exits 1) is returned
/// with an :class:`UnsafeTrackWarning` naming how many steps touch, where and how deep;
/// ``allow_contact=True`` (the CLI's ``--allow-contact``) accepts it without the warning.
/// ``effort`` (the CLI's ``--effort``) is ``"full"`` (the default: every default pass of
/// the safety policy, unless the best track of the rounds at the turning radii touches at
/// more than 40 % of its steps, where none made a track safe on the bench's maps),
/// ``"quick"`` (the rounds at the turning radii only: up to about 2 s rather than up to
/// about 6 s on the bench's hard maps on 2 cores, most under 1 s, fewer maps made safe,
/// with a note when the full effort might help) or ``"exhaustive"`` (``"full"`` without
/// giving up); another name raises
/// :class:`InputError`.
#[pyfunction]
#[pyo3(signature = (
    map, start=None, goal=None, *, robot=None, seed=0, margin=None, effort=None,
    timings=true, progress=None, stage=None, allow_contact=false, **options
))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    map: &Bound<'_, PyGridMap>,
    start: Option<&Bound<'_, PyAny>>,
    goal: Option<&Bound<'_, PyAny>>,
    robot: Option<&Bound<'_, PyRobot>>,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    margin: Option<f64>,
    effort: Option<&str>,
    timings: bool,
    progress: Option<Py<PyAny>>,
    stage: Option<Py<PyAny>>,
    allow_contact: bool,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyRunResult> {
    let effort = effort
        .map(str::parse::<Effort>)
        .transpose()
        .map_err(py_err)?;
    let mut given = Map::new();
    if let Some(d) = options {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let (field, negate) = ALIASES
                .iter()
                .find(|a| a.0 == key)
                .map_or((key.clone(), false), |a| (a.1.to_string(), a.2));
            let mut value = to_json(&v, &key)?;
            if negate {
                value = match value {
                    Value::Bool(b) => Value::Bool(!b),
                    _ => return Err(param_err(&key, "must be True or False")),
                };
            }
            given.insert(field, value);
        }
    }
    // `preset="paper"` as the CLI's `--preset`: parsed here for the same message.
    let preset = match given.remove("preset") {
        None | Some(Value::Null) => None,
        Some(Value::String(name)) => preset_arg(Some(&name))?,
        Some(_) => return Err(param_err("preset", "must be \"defaults\" or \"paper\"")),
    };
    let mut plan: PlanOptions = take(&mut given)?;
    let smooth: SmoothOptions = take(&mut given)?;
    let mut track: TrackOptions = take(&mut given)?;
    let dimensions: RobotOptions = take(&mut given)?;
    if let Some(key) = given.keys().next() {
        return Err(param_err(
            key,
            "is not an option of plan, smooth, track or the robot (see help(crrt.run))",
        ));
    }
    plan.start = opt_point(start, "start")?.map(|p| [p.x, p.y]);
    plan.goal = opt_point(goal, "goal")?.map(|p| [p.x, p.y]);
    plan.seed = Some(seed);
    track.no_timings = !timings;
    let robot_options = match robot {
        Some(_) if dimensions != RobotOptions::default() => {
            return Err(param_err(
                "robot",
                "give either robot= or the robot's dimensions as keywords, not both",
            ));
        }
        Some(r) => {
            let r = &r.get().robot;
            plan.radius = plan.radius.or(Some(r.body_radius));
            RobotOptions {
                sections: Some(r.sections),
                arc_length: Some(r.arc_length),
                connector_length: Some(r.connector_length),
                max_bend: Some(r.max_bend),
                tendon_radius: Some(r.tendon_radius),
                spacing: Some(r.spacing),
                preset,
            }
        }
        None => RobotOptions {
            preset,
            ..dimensions
        },
    };
    let run_options = RunOptions {
        plan,
        smooth,
        robot: robot_options,
        track,
        margin,
        effort,
        record_tree: false,
    };
    let grid = map.get();
    let checker = grid.checker(py);
    let core_map = grid.map().clone();
    // An error raised by the stage callback: stops the run, re-raised after it.
    let stage_failure: Mutex<Option<PyErr>> = Mutex::new(None);
    let stage_failed = AtomicBool::new(false);
    let outcome = with_progress(py, progress, |on_step, cancel| {
        let pipeline = Pipeline::with_checker(&core_map, &checker, &run_options)?;
        let on_stage = |s: Stage| {
            let Some(cb) = &stage else { return };
            if stage_failed.load(Ordering::Relaxed) {
                return;
            }
            if let Err(e) = Python::attach(|py| cb.call1(py, (s.name(),)).map(drop)) {
                if let Ok(mut f) = stage_failure.lock() {
                    *f = Some(e);
                }
                stage_failed.store(true, Ordering::Relaxed);
            }
        };
        let stopped = || stage_failed.load(Ordering::Relaxed);
        pipeline.run(&Hooks {
            on_stage: &on_stage,
            track_progress: &|d, t| !stopped() && on_step(d, t),
            cancel: &|| stopped() || cancel(),
        })
    });
    if let Some(e) = stage_failure.lock().ok().and_then(|mut f| f.take()) {
        return Err(e);
    }
    let outcome = outcome?;
    if let Some(t) = &outcome.track {
        // The warning ends with the endpoint note, as track()'s does (it is among the
        // run's notes too).
        warn_if_unsafe(py, t, allow_contact, outcome.endpoint_note.clone())?;
    }
    Ok(PyRunResult {
        plan: Py::new(
            py,
            PyPlanResult {
                result: outcome.plan,
            },
        )?,
        smooth: outcome
            .smooth
            .map(|result| {
                Py::new(
                    py,
                    PySmoothResult {
                        curve: None,
                        result,
                    },
                )
            })
            .transpose()?,
        track: outcome
            .track
            .map(|result| Py::new(py, PyTrackResult { result }))
            .transpose()?,
        notes: outcome.notes,
        failure: outcome.failure,
        pushed_mm: outcome.pushed_mm,
    })
}

/// Moves the keys that `T` knows out of `given` and deserialises them into `T`.
fn take<T: DeserializeOwned + serde::Serialize + Default>(
    given: &mut Map<String, Value>,
) -> PyResult<T> {
    let known = match serde_json::to_value(T::default()) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    };
    let mut mine = Map::new();
    for k in known.keys() {
        if let Some(v) = given.remove(k) {
            // Each value alone first, so a wrong type names its keyword.
            let one: Map<String, Value> = [(k.clone(), v.clone())].into_iter().collect();
            serde_json::from_value::<T>(Value::Object(one))
                .map_err(|e| param_err(k, strip_location(&e.to_string())))?;
            mine.insert(k.clone(), v);
        }
    }
    serde_json::from_value(Value::Object(mine)).map_err(|e| param_err("options", e.to_string()))
}

fn strip_location(msg: &str) -> String {
    msg.split(" at line ").next().unwrap_or(msg).to_string()
}

/// A keyword's value as JSON: None, bools, integers, finite floats, strings and
/// sequences of these.
fn to_json(v: &Bound<'_, PyAny>, key: &str) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = v.extract::<u64>() {
        return Ok(Value::from(i));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(Value::String(s));
    }
    if let Ok(f) = v.extract::<f64>() {
        if !f.is_finite() {
            return Err(param_err(key, format!("must be a finite number, got {f}")));
        }
        return Ok(Value::from(f));
    }
    if let Ok(list) = v.cast::<PyList>() {
        return list.iter().map(|x| to_json(&x, key)).collect();
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        return items.iter().map(|x| to_json(x, key)).collect();
    }
    let ty = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    Err(param_err(key, format!("unsupported value of type {ty}")))
}
