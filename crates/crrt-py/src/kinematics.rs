//! `crrt.Robot` and the flat-array kinematics kernels behind `crrt.kinematics`.
//!
//! The `_kin_*` functions take equal-length 1-D arrays (the Python module
//! `crrt.kinematics` broadcasts and reshapes around them) and call the core's
//! formulas element by element with the GIL released.

use crrt_core::kinematics::{
    Bend, BodyLayout, Pose2, Robot, arc_point, bend_from_tendons, bend_from_transform,
    planar_section_end, section_transform, tendon_lengths, wrap_angle,
};
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLike1, PyArrayLike2,
    PyArrayLikeDyn, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::convert::{detached, readonly, rows_array};
use crate::error::{param_err, py_err};

type Flat<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

fn vec1(a: &Flat<'_>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// Checks that every flat argument has the same length `n`.
fn same_len(args: &[(&str, usize)]) -> PyResult<usize> {
    let n = args.first().map_or(0, |a| a.1);
    for (name, len) in args {
        if *len != n {
            return Err(param_err(
                name,
                format!("has {len} elements, expected {n} (the arrays must broadcast)"),
            ));
        }
    }
    Ok(n)
}

/// A float64 array of shape `lead + tail` from a flat buffer.
fn shaped<'py>(
    py: Python<'py>,
    lead: &[usize],
    tail: &[usize],
    flat: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
    let arr = ArrayD::from_shape_vec(IxDyn(&shape), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py))
}

/// Reads an array whose last axis has length `last`: (leading shape, row-major values).
fn with_last_axis(
    arr: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    last: usize,
    name: &str,
    what: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let shape = arr.shape();
    match shape.split_last() {
        Some((&l, lead)) if l == last => {
            Ok((lead.to_vec(), arr.as_array().iter().copied().collect()))
        }
        _ => Err(param_err(
            name,
            format!("expected shape (..., {last}) ({what}), got {shape:?}"),
        )),
    }
}

crate::uint_arg!(opt sections_arg, "sections", usize);

fn pose_of(base: (f64, f64, f64)) -> Pose2 {
    Pose2::new(base.0, base.1, base.2)
}

/// Geometry of a multi-section tendon-driven continuum robot (SPEC §2). The defaults:
/// 4 sections of arc length 300 mm, connectors of 15 mm, max bend 2π/3 and body points
/// every 5 mm (the paper's numbers; ℓ = 1260 mm, where the paper's robot is 1333 mm
/// long), tendons 8 mm from the backbone and body radius 15 mm (crrt's choices). Every argument is validated (the error names the bad one).
///
/// Bends are planar signed angles β (rad, positive turning left), as an array of shape
/// ``(..., sections)``; leading axes are vectorised over.
#[pyclass(name = "Robot", module = "crrt", frozen)]
pub struct PyRobot {
    /// The core configuration.
    pub robot: Robot,
    layout: BodyLayout,
}

impl PyRobot {
    /// Validates and wraps a core robot.
    pub fn wrap(robot: Robot) -> PyResult<Self> {
        let layout = robot.body_layout().map_err(py_err)?;
        Ok(PyRobot { robot, layout })
    }

    fn bends(
        &self,
        bends: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    ) -> PyResult<(Vec<usize>, Vec<f64>)> {
        self.bends_named(bends, "bends")
    }

    fn bends_named(
        &self,
        bends: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
        name: &str,
    ) -> PyResult<(Vec<usize>, Vec<f64>)> {
        with_last_axis(bends, self.robot.sections, name, "one value per section")
    }

    /// Like [`PyRobot::bends`], refusing a row with a bend that is not finite or beyond
    /// ``max_bend`` (an `InputError` naming the section).
    fn checked_bends(
        &self,
        bends: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    ) -> PyResult<(Vec<usize>, Vec<f64>)> {
        let (lead, flat) = self.bends(bends)?;
        for row in flat.chunks(self.robot.sections) {
            self.robot.check_planar_bends(row).map_err(py_err)?;
        }
        Ok((lead, flat))
    }
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (sections=None, arc_length=None, connector_length=None, max_bend=None, tendon_radius=None, body_radius=None, spacing=None))]
    fn new(
        #[pyo3(from_py_with = sections_arg)] sections: Option<usize>,
        arc_length: Option<f64>,
        connector_length: Option<f64>,
        max_bend: Option<f64>,
        tendon_radius: Option<f64>,
        body_radius: Option<f64>,
        spacing: Option<f64>,
    ) -> PyResult<Self> {
        let d = Robot::default();
        Self::wrap(Robot {
            sections: sections.unwrap_or(d.sections),
            arc_length: arc_length.unwrap_or(d.arc_length),
            connector_length: connector_length.unwrap_or(d.connector_length),
            max_bend: max_bend.unwrap_or(d.max_bend),
            tendon_radius: tendon_radius.unwrap_or(d.tendon_radius),
            body_radius: body_radius.unwrap_or(d.body_radius),
            spacing: spacing.unwrap_or(d.spacing),
        })
    }

    /// Number of sections n.
    #[getter]
    fn sections(&self) -> usize {
        self.robot.sections
    }

    /// Arc length L of each bending section (mm).
    #[getter]
    fn arc_length(&self) -> f64 {
        self.robot.arc_length
    }

    /// Length c of the straight connector before each arc (mm).
    #[getter]
    fn connector_length(&self) -> f64 {
        self.robot.connector_length
    }

    /// Largest bending angle θmax of a section (rad).
    #[getter]
    fn max_bend(&self) -> f64 {
        self.robot.max_bend
    }

    /// Distance r of the tendons from the backbone (mm).
    #[getter]
    fn tendon_radius(&self) -> f64 {
        self.robot.tendon_radius
    }

    /// Body radius for clearance checks (mm).
    #[getter]
    fn body_radius(&self) -> f64 {
        self.robot.body_radius
    }

    /// Distance between discretised body points (mm).
    #[getter]
    fn spacing(&self) -> f64 {
        self.robot.spacing
    }

    /// Robot length ℓ = n·(c + L) (mm).
    #[getter]
    fn length(&self) -> f64 {
        self.robot.length()
    }

    /// Length of one section, c + L (mm).
    #[getter]
    fn section_length(&self) -> f64 {
        self.robot.section_length()
    }

    /// Largest backbone curvature κmax = θmax / L (1/mm).
    #[getter]
    fn curvature_limit(&self) -> f64 {
        self.robot.curvature_limit()
    }

    /// Smallest turning radius R_min = L / θmax (mm).
    #[getter]
    fn min_turn_radius(&self) -> f64 {
        self.robot.min_turn_radius()
    }

    /// Arc-length position d_k of every discretised body point, base (0) to tip (ℓ)
    /// (read-only).
    #[getter]
    fn body_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        readonly(self.layout.d().to_vec().into_pyarray(py))
    }

    /// Index of the body point at the end of each section, the last one is the tip
    /// (read-only).
    #[getter]
    fn section_ends<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<usize>>> {
        readonly(self.layout.section_ends().to_vec().into_pyarray(py))
    }

    /// The configuration as a dict (the ``robot`` object of ``track.json``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::value_to_py(py, serde_json::to_value(&self.robot))
    }

    /// Raises :class:`InputError` unless ``bends`` has one finite β per section with
    /// |β| ≤ ``max_bend`` (every row of a ``(..., sections)`` array is checked).
    fn check_bends(&self, bends: PyArrayLikeDyn<'_, f64, AllowTypeChange>) -> PyResult<()> {
        self.checked_bends(&bends).map(|_| ())
    }

    /// Planar forward kinematics: the pose ``[x, y, heading]`` at the end of each
    /// section for bends β of shape ``(..., sections)`` (each finite, |β| ≤
    /// ``max_bend``, else :class:`InputError`) from the ``base`` pose
    /// ``(x, y, heading)``; shape ``(..., sections, 3)``, the last pose is the tip.
    #[pyo3(
        signature = (bends, base=(0.0, 0.0, 0.0)),
        text_signature = "($self, /, bends, base=(0.0, 0.0, 0.0))"
    )]
    fn planar_forward<'py>(
        &self,
        py: Python<'py>,
        bends: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        base: (f64, f64, f64),
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (lead, flat) = self.checked_bends(&bends)?;
        let (robot, base, n) = (&self.robot, pose_of(base), self.robot.sections);
        let out = detached(py, || {
            let mut out = Vec::with_capacity(flat.len() * 3);
            for row in flat.chunks(n) {
                for p in robot.planar_forward(base, row)? {
                    out.extend([p.x, p.y, p.heading]);
                }
            }
            Ok(out)
        })?;
        shaped(py, &lead, &[n, 3], out)
    }

    /// The discretised body (Eqs. 13–15): points every ``spacing`` mm from base to tip
    /// for bends of shape ``(..., sections)`` (each finite, |β| ≤ ``max_bend``, else
    /// :class:`InputError`); shape ``(..., K, 2)`` with K = ``len(body_d)``.
    #[pyo3(
        signature = (bends, base=(0.0, 0.0, 0.0)),
        text_signature = "($self, /, bends, base=(0.0, 0.0, 0.0))"
    )]
    fn body<'py>(
        &self,
        py: Python<'py>,
        bends: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        base: (f64, f64, f64),
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (lead, flat) = self.checked_bends(&bends)?;
        let (layout, base, n) = (&self.layout, pose_of(base), self.robot.sections);
        let k = layout.len();
        let out = detached(py, || {
            let mut out = Vec::with_capacity(flat.len() / n.max(1) * k * 2);
            for row in flat.chunks(n) {
                layout.planar_visit(base, row, |_, p| out.extend([p.x, p.y]))?;
            }
            Ok(out)
        })?;
        shaped(py, &lead, &[k, 2], out)
    }

    /// Tendon lengths L_ji (Eq. 8) for planar bends of shape ``(..., sections)`` (each
    /// finite, |β| ≤ ``max_bend``, else :class:`InputError`): shape
    /// ``(..., sections, 3)`` (mm).
    fn tendon_lengths<'py>(
        &self,
        py: Python<'py>,
        bends: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (lead, flat) = self.checked_bends(&bends)?;
        let (robot, n) = (&self.robot, self.robot.sections);
        let out = detached(py, || {
            Ok(flat
                .chunks(n)
                .flat_map(|row| robot.planar_tendon_lengths(row))
                .flatten()
                .collect::<Vec<f64>>())
        })?;
        shaped(py, &lead, &[n, 3], out)
    }

    /// Planar bends β from tendon lengths of shape ``(..., sections, 3)`` (the inverse
    /// of :meth:`tendon_lengths`, Eq. 9); shape ``(..., sections)``. Raises
    /// :class:`InputError` if a section's bend does not lie in the map plane.
    fn bends_from_tendons<'py>(
        &self,
        py: Python<'py>,
        lengths: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.robot.sections;
        let (mut lead, flat) = with_last_axis(&lengths, 3, "lengths", "three tendons")?;
        if lead.last() != Some(&n) {
            return Err(param_err(
                "lengths",
                format!("expected shape (..., {n}, 3), got {:?}", lengths.shape()),
            ));
        }
        lead.pop();
        let robot = &self.robot;
        let out = detached(py, || {
            let mut out = Vec::with_capacity(flat.len() / 3);
            for row in flat.chunks(3 * n) {
                let triples: Vec<[f64; 3]> = row.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
                for (j, b) in robot.bends_from_tendons(&triples)?.iter().enumerate() {
                    out.push(b.as_planar().ok_or_else(|| {
                        crrt_core::CrrtError::input(
                            "lengths",
                            format!(
                                "section {}: θ = {}, φ = {} is not a planar bend",
                                j + 1,
                                b.theta,
                                b.phi
                            ),
                        )
                    })?);
                }
            }
            Ok(out)
        })?;
        shaped(py, &lead, &[n], out)
    }

    /// Multi-section forward kinematics (Eq. 6) in 3D: the homogeneous frame at the end
    /// of each section relative to the base frame (whose z axis is the base heading),
    /// for bends θ (in ``[0, max_bend]``) and φ (finite) of equal shape
    /// ``(..., sections)``, else :class:`InputError`; shape ``(..., sections, 4, 4)``,
    /// the last frame is the tip.
    fn forward<'py>(
        &self,
        py: Python<'py>,
        theta: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        phi: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (lead, t) = self.bends_named(&theta, "theta")?;
        let (_, p) = self.bends_named(&phi, "phi")?;
        if theta.shape() != phi.shape() {
            return Err(param_err(
                "phi",
                format!(
                    "must have the shape of theta {:?}, got {:?}",
                    theta.shape(),
                    phi.shape()
                ),
            ));
        }
        let (robot, n) = (&self.robot, self.robot.sections);
        let out = detached(py, || {
            let mut out = Vec::with_capacity(t.len() * 16);
            for (tr, pr) in t.chunks(n).zip(p.chunks(n)) {
                let bends: Vec<Bend> = tr.iter().zip(pr).map(|(&a, &b)| Bend::new(a, b)).collect();
                robot.check_bends(&bends)?;
                for f in robot.forward(&bends)? {
                    let m = f.to_homogeneous();
                    for r in 0..4 {
                        for c in 0..4 {
                            out.push(m[(r, c)]);
                        }
                    }
                }
            }
            Ok(out)
        })?;
        shaped(py, &lead, &[n, 4, 4], out)
    }

    /// Pickles by value.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let r = &slf.get().robot;
        let args = (
            r.sections,
            r.arc_length,
            r.connector_length,
            r.max_bend,
            r.tendon_radius,
            r.body_radius,
            r.spacing,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args.into_any()))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyRobot>()
            .is_ok_and(|o| o.get().robot == self.robot)
    }

    /// Robots are unhashable (they compare by value).
    #[classattr]
    const __hash__: Option<Py<PyAny>> = None;

    fn __repr__(&self) -> String {
        let r = &self.robot;
        format!(
            "Robot(sections={}, arc_length={}, connector_length={}, max_bend={}, tendon_radius={}, body_radius={}, spacing={})",
            r.sections,
            r.arc_length,
            r.connector_length,
            r.max_bend,
            r.tendon_radius,
            r.body_radius,
            r.spacing
        )
    }
}

/// Section transforms T = Rz(φ)·Ry(θ)·Rz(−φ) with the arc's end position, (N, 4, 4).
#[pyfunction]
pub fn _kin_section_transform<'py>(
    py: Python<'py>,
    theta: Flat<'py>,
    phi: Flat<'py>,
    arc_length: Flat<'py>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let n = same_len(&[
        ("theta", theta.len()),
        ("phi", phi.len()),
        ("arc_length", arc_length.len()),
    ])?;
    let (t, p, l) = (vec1(&theta), vec1(&phi), vec1(&arc_length));
    let out = detached(py, || {
        let mut out = Vec::with_capacity(n * 16);
        for i in 0..n {
            let m = section_transform(Bend::new(t[i], p[i]), l[i]).to_homogeneous();
            for r in 0..4 {
                for c in 0..4 {
                    out.push(m[(r, c)]);
                }
            }
        }
        Ok(out)
    })?;
    shaped(py, &[n], &[4, 4], out)
}

/// Points at arc length `s` along sections (θ, φ, L) in their base frames, (N, 3).
#[pyfunction]
pub fn _kin_arc_point<'py>(
    py: Python<'py>,
    theta: Flat<'py>,
    phi: Flat<'py>,
    arc_length: Flat<'py>,
    s: Flat<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = same_len(&[
        ("theta", theta.len()),
        ("phi", phi.len()),
        ("arc_length", arc_length.len()),
        ("s", s.len()),
    ])?;
    let (t, p, l, s) = (vec1(&theta), vec1(&phi), vec1(&arc_length), vec1(&s));
    let out = detached(py, || {
        Ok((0..n)
            .flat_map(|i| {
                let v = arc_point(Bend::new(t[i], p[i]), l[i], s[i]);
                [v.x, v.y, v.z]
            })
            .collect())
    })?;
    Ok(rows_array(py, out, 3))
}

/// Tendon lengths L + r·θ·cos(φ + π/2 − (i−1)·2π/3) (Eq. 8), (N, 3).
#[pyfunction]
pub fn _kin_tendon_lengths<'py>(
    py: Python<'py>,
    theta: Flat<'py>,
    phi: Flat<'py>,
    arc_length: Flat<'py>,
    tendon_radius: Flat<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = same_len(&[
        ("theta", theta.len()),
        ("phi", phi.len()),
        ("arc_length", arc_length.len()),
        ("tendon_radius", tendon_radius.len()),
    ])?;
    let (t, p, l, r) = (
        vec1(&theta),
        vec1(&phi),
        vec1(&arc_length),
        vec1(&tendon_radius),
    );
    let out = detached(py, || {
        Ok((0..n)
            .flat_map(|i| tendon_lengths(Bend::new(t[i], p[i]), l[i], r[i]))
            .collect())
    })?;
    Ok(rows_array(py, out, 3))
}

/// (θ, φ, backbone length) from tendon-length triples (Eq. 9), (N, 3).
#[pyfunction]
pub fn _kin_bend_from_tendons<'py>(
    py: Python<'py>,
    lengths: PyArrayLike2<'py, f64, AllowTypeChange>,
    tendon_radius: Flat<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = lengths.shape().to_vec();
    if shape[1] != 3 {
        return Err(param_err(
            "lengths",
            format!("expected shape (..., 3) (three tendons), got {shape:?}"),
        ));
    }
    let n = same_len(&[
        ("lengths", shape[0]),
        ("tendon_radius", tendon_radius.len()),
    ])?;
    let flat: Vec<f64> = lengths.as_array().iter().copied().collect();
    let r = vec1(&tendon_radius);
    let out = detached(py, || {
        let mut out = Vec::with_capacity(n * 3);
        for i in 0..n {
            let l = [flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]];
            let (b, len) = bend_from_tendons(l, r[i])?;
            out.extend([b.theta, b.phi, len]);
        }
        Ok(out)
    })?;
    Ok(rows_array(py, out, 3))
}

/// (θ, φ) of section transforms given as (N, 4, 4) homogeneous matrices (Eq. 7), (N, 2).
#[pyfunction]
pub fn _kin_bend_from_transform<'py>(
    py: Python<'py>,
    transform: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = transform.shape().to_vec();
    if shape.len() != 3 || shape[1] != 4 || shape[2] != 4 {
        return Err(param_err(
            "transform",
            format!("expected shape (..., 4, 4), got {shape:?}"),
        ));
    }
    let flat: Vec<f64> = transform.as_array().iter().copied().collect();
    let out = detached(py, || {
        Ok(flat
            .chunks(16)
            .flat_map(|m| {
                let rot = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
                let t = IsometryMatrix3::from_parts(
                    Translation3::new(m[3], m[7], m[11]),
                    Rotation3::from_matrix_unchecked(rot),
                );
                let b = bend_from_transform(&t);
                [b.theta, b.phi]
            })
            .collect())
    })?;
    Ok(rows_array(py, out, 2))
}

/// End poses of planar sections (connector c, arc L, bend β) from poses, (N, 3).
#[pyfunction]
pub fn _kin_planar_section_end<'py>(
    py: Python<'py>,
    pose: PyArrayLike2<'py, f64, AllowTypeChange>,
    connector_length: Flat<'py>,
    arc_length: Flat<'py>,
    beta: Flat<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shape = pose.shape().to_vec();
    if shape[1] != 3 {
        return Err(param_err(
            "pose",
            format!("expected shape (..., 3) (x, y, heading), got {shape:?}"),
        ));
    }
    let n = same_len(&[
        ("pose", shape[0]),
        ("connector_length", connector_length.len()),
        ("arc_length", arc_length.len()),
        ("beta", beta.len()),
    ])?;
    let flat: Vec<f64> = pose.as_array().iter().copied().collect();
    let (c, l, b) = (vec1(&connector_length), vec1(&arc_length), vec1(&beta));
    let out = detached(py, || {
        Ok((0..n)
            .flat_map(|i| {
                let p = Pose2::new(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
                let e = planar_section_end(p, c[i], l[i], b[i]);
                [e.x, e.y, e.heading]
            })
            .collect())
    })?;
    Ok(rows_array(py, out, 3))
}

/// (θ, φ) of planar bends β: θ = |β|, φ = 0 for β ≥ 0 and π for β < 0, (N, 2).
#[pyfunction]
pub fn _kin_from_planar<'py>(py: Python<'py>, beta: Flat<'py>) -> Bound<'py, PyArray2<f64>> {
    let out = beta
        .as_array()
        .iter()
        .flat_map(|&b| {
            let bend = Bend::from_planar(b);
            [bend.theta, bend.phi]
        })
        .collect();
    rows_array(py, out, 2)
}

/// Signed planar bends β of (θ, φ), NaN where the bend is not in the map plane, (N,).
#[pyfunction]
pub fn _kin_to_planar<'py>(
    py: Python<'py>,
    theta: Flat<'py>,
    phi: Flat<'py>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n = same_len(&[("theta", theta.len()), ("phi", phi.len())])?;
    let (t, p) = (vec1(&theta), vec1(&phi));
    Ok((0..n)
        .map(|i| Bend::new(t[i], p[i]).as_planar().unwrap_or(f64::NAN))
        .collect::<Vec<f64>>()
        .into_pyarray(py))
}

/// Angles wrapped into (−π, π], (N,).
#[pyfunction]
pub fn _kin_wrap_angle<'py>(py: Python<'py>, angle: Flat<'py>) -> Bound<'py, PyArray1<f64>> {
    angle
        .as_array()
        .iter()
        .map(|&a| wrap_angle(a))
        .collect::<Vec<f64>>()
        .into_pyarray(py)
}

/// Adds the robot class and the kernels to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_function(wrap_pyfunction!(_kin_section_transform, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_arc_point, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_tendon_lengths, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_bend_from_tendons, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_bend_from_transform, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_planar_section_end, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_from_planar, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_to_planar, m)?)?;
    m.add_function(wrap_pyfunction!(_kin_wrap_angle, m)?)?;
    Ok(())
}
