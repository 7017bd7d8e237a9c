"""smooth(): samples, curvature check, evaluation, JSON and errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import crrt


@pytest.fixture(scope="module")
def planned(lab):
    return crrt.plan(lab, seed=3)


@pytest.fixture(scope="module")
def smoothed(lab, planned):
    return crrt.smooth(lab, planned)


def test_samples_shape_and_contract(smoothed, planned):
    s = smoothed.samples
    assert s.dtype == np.float64 and s.ndim == 2 and s.shape[1] == 5
    assert s[0, 0] == 0.0 and s[-1, 0] == smoothed.length
    assert np.all(np.diff(s[:, 0]) > 0) and np.all(np.diff(s[:, 0]) <= smoothed.ds + 1e-9)
    np.testing.assert_allclose(s[0, 1:3], planned.path[0], atol=1e-9)
    np.testing.assert_allclose(s[-1, 1:3], planned.path[-1], atol=1e-9)
    # max_curvature comes from the exact curve, so it is at least the samples' maximum.
    assert smoothed.max_curvature >= np.abs(s[:, 4]).max() * (1 - 1e-12)
    assert smoothed.peak_curvature == smoothed.max_curvature
    assert smoothed.curvature_limit == pytest.approx((2 * np.pi / 3) / 300)
    assert smoothed.collision_free and smoothed.radius == planned.radius
    assert smoothed.method == "bspline" and smoothed.degree == 3
    assert smoothed.control_points.shape[1] == 2
    assert smoothed.m.shape == (len(planned.path) - 2,)
    assert smoothed.exceeds_limit.shape[1] == 2
    assert smoothed.within_limit == (len(smoothed.exceeds_limit) == 0)


def test_samples_stay_clear(lab, smoothed):
    assert lab.points_free(smoothed.samples[:, 1:3], radius=smoothed.radius).all()


def test_eval_matches_samples(smoothed):
    s = smoothed.samples
    np.testing.assert_allclose(smoothed.eval(s[:, 0]), s, rtol=0, atol=1e-9)
    assert smoothed.eval(12.5).shape == (5,)
    assert smoothed.eval(np.zeros((2, 3))).shape == (2, 3, 5)
    np.testing.assert_allclose(smoothed.eval(0.0), s[0], atol=1e-9)
    np.testing.assert_allclose(smoothed.eval(smoothed.length), s[-1], atol=1e-9)
    # Outside [0, length] is an error, not a silent clamp (test_errors.py).
    with pytest.raises(crrt.InputError, match="`s`"):
        smoothed.eval(np.nan)


def test_json_has_the_stable_keys(smoothed):
    doc = json.loads(smoothed.to_json())
    assert {"samples", "control_points", "max_curvature", "curvature_limit",
            "collision_free"} <= set(doc)
    np.testing.assert_array_equal(np.array(doc["samples"]), smoothed.samples)
    assert smoothed.to_json().endswith("}\n")


def test_path_array_equals_plan_input(lab, planned, smoothed):
    again = crrt.smooth(lab, planned.path, radius=planned.radius)
    assert again.to_json() == smoothed.to_json()


def test_fixed_m_and_fillet(lab):
    res = crrt.plan(lab, seed=3, turn_constraint="curvature")
    fixed = crrt.smooth(lab, res, m=17.0)
    assert np.all(fixed.m == 17.0)
    fil = crrt.smooth(lab, res, method="fillet", require_collision_free=False)
    assert fil.method == "fillet" and fil.degree == 0
    assert len(fil.arc_radii) == len(res.path) - 2
    assert fil.max_curvature <= fil.curvature_limit * (1 + 1e-9)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(method="spline"), r"`method`.*unknown `spline`"),
        (dict(degree=1), r"`degree`"),
        (dict(ds=0.0), r"`ds`"),
        (dict(m_min=1.0), r"`m_min`"),
        (dict(m_min=10.0, m_max=5.0), r"`m_max`"),
        (dict(m=float("nan")), r"`m`"),
        (dict(radius=-1.0), r"`radius`"),
        (dict(curvature_limit=0.0), r"`curvature_limit`"),
        (dict(check_step=0.0), r"`check_step`"),
        (dict(degree=-2), r"`degree`.*non-negative integer"),
    ],
)
def test_bad_parameters(lab, planned, kwargs, match):
    with pytest.raises(crrt.InputError, match=match):
        crrt.smooth(lab, planned, **kwargs)


@pytest.mark.parametrize(
    "path, match",
    [
        ([[70.0, 70.0]], r"invalid path: needs at least 2 points"),
        ([[70.0, 70.0], [70.0, 70.0]], r"invalid path: points 0 and 1 coincide"),
        ([[70.0, 70.0], [np.nan, 80.0]], r"invalid path: point 1 .* not finite"),
        ([[70.0, 70.0], [-5.0, 80.0]], r"invalid path: point 1 .* outside the map"),
        (np.zeros((3, 3)), r"`path`.*N x 2"),
        ("abc", r"`path`"),
    ],
)
def test_bad_paths(lab, path, match):
    with pytest.raises(crrt.InputError, match=match):
        crrt.smooth(lab, path)


def test_infeasible_smoothing_is_no_solution_error():
    # A corridor exactly as wide as the body: any rounding of the corner collides.
    occ = np.ones((100, 100), dtype=bool)
    occ[10:90, 45:55] = False  # vertical corridor, x in [45, 55)
    occ[80:90, 45:95] = False  # horizontal corridor at the bottom, y in [10, 20)
    m = crrt.GridMap(occ)
    path = [[50.0, 85.0], [50.0, 15.0], [90.0, 15.0]]
    with pytest.raises(crrt.NoSolutionError, match="no collision-free"):
        crrt.smooth(m, path, radius=4.99, m_max=2.0)
    loose = crrt.smooth(m, path, radius=4.99, m_max=2.0, require_collision_free=False)
    assert not loose.collision_free
