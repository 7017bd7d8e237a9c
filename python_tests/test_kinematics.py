"""Robot and crrt.kinematics: defaults, validation, vectorised shapes, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crrt
from crrt import kinematics as kin

THETA_MAX = 2 * math.pi / 3


def test_robot_defaults_follow_the_spec():
    r = crrt.Robot()
    assert (r.sections, r.arc_length, r.connector_length) == (4, 300.0, 15.0)
    assert (r.max_bend, r.tendon_radius, r.body_radius, r.spacing) == (THETA_MAX, 8.0, 15.0, 5.0)
    assert r.length == 1260.0 and r.section_length == 315.0
    assert r.curvature_limit == pytest.approx(0.00698131700)
    assert r.min_turn_radius == pytest.approx(143.2394488)
    d = r.body_d
    assert d[0] == 0.0 and d[-1] == r.length and np.all(np.diff(d) <= r.spacing + 1e-12)
    assert r.section_ends.tolist()[-1] == len(d) - 1
    assert r.to_dict() == dict(sections=4, arc_length=300.0, connector_length=15.0,
                               max_bend=THETA_MAX, tendon_radius=8.0, body_radius=15.0,
                               spacing=5.0)
    assert r == crrt.Robot(sections=4) and r != crrt.Robot(sections=3)
    assert "sections=4" in repr(r)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(sections=0), "sections"),
        (dict(arc_length=0.0), "arc_length"),
        (dict(arc_length=math.nan), "arc_length"),
        (dict(connector_length=-1.0), "connector_length"),
        (dict(max_bend=4.0), "max_bend"),
        (dict(max_bend=0.0), "max_bend"),
        (dict(tendon_radius=0.0), "tendon_radius"),
        (dict(body_radius=-1.0), "body_radius"),
        (dict(spacing=0.0), "spacing"),
        (dict(spacing=1e-6), "spacing"),
    ],
)
def test_robot_validation_names_the_field(kwargs, name):
    with pytest.raises(crrt.InputError, match=f"`{name}`"):
        crrt.Robot(**kwargs)


def test_planar_forward_body_and_tendons_are_vectorised():
    r = crrt.Robot()
    rng = np.random.default_rng(1)
    bends = rng.uniform(-THETA_MAX, THETA_MAX, size=(6, 5, 4))
    ends = r.planar_forward(bends, base=(10.0, 20.0, 0.3))
    assert ends.shape == (6, 5, 4, 3)
    body = r.body(bends, base=(10.0, 20.0, 0.3))
    assert body.shape == (6, 5, len(r.body_d), 2)
    np.testing.assert_allclose(body[..., -1, :], ends[..., -1, :2], atol=1e-9)
    np.testing.assert_allclose(body[..., 0, :], np.broadcast_to([10.0, 20.0], (6, 5, 2)))
    np.testing.assert_array_equal(r.body(bends[2, 3], (10.0, 20.0, 0.3)), body[2, 3])
    lengths = r.tendon_lengths(bends)
    assert lengths.shape == (6, 5, 4, 3)
    np.testing.assert_allclose(lengths.sum(axis=-1), 3 * r.arc_length, atol=1e-9)
    np.testing.assert_allclose(r.bends_from_tendons(lengths), bends, atol=1e-12)
    # Body points are spaced along the backbone by at most `spacing`.
    gaps = np.linalg.norm(np.diff(body, axis=-2), axis=-1)
    assert gaps.max() <= r.spacing + 1e-9


def test_straight_robot_reaches_its_length():
    r = crrt.Robot()
    tip = r.planar_forward(np.zeros(4))[-1]
    np.testing.assert_allclose(tip, [r.length, 0.0, 0.0], atol=1e-12)


def test_bad_bends():
    r = crrt.Robot()
    with pytest.raises(crrt.InputError, match="`bends`.*\\(\\.\\.\\., 4\\)"):
        r.planar_forward(np.zeros(3))
    with pytest.raises(crrt.InputError, match="bends.*section 2"):
        r.check_bends([0.0, 3.0, 0.0, 0.0])
    r.check_bends(np.zeros((7, 4)))
    with pytest.raises(crrt.InputError, match="`lengths`"):
        r.bends_from_tendons(np.zeros((4, 2)))


def test_section_transform_third_column_is_the_arc_tangent():
    theta = np.array([0.0, 1e-9, 0.3, 1.0, THETA_MAX])[:, None]
    phi = np.array([0.0, 0.4, -1.2, math.pi])[None, :]
    T = kin.section_transform(theta, phi, 300.0)
    assert T.shape == (5, 4, 4, 4)
    np.testing.assert_allclose(T[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], (5, 4, 4)))
    h = 1e-4
    d = (kin.arc_point(theta, phi, 300.0, 300.0) - kin.arc_point(theta, phi, 300.0, 300.0 - h)) / h
    np.testing.assert_allclose(T[..., :3, 2], d / np.linalg.norm(d, axis=-1, keepdims=True),
                               atol=1e-5)
    np.testing.assert_allclose(T[..., :3, 3], kin.arc_point(theta, phi, 300.0, 300.0), atol=1e-9)
    assert np.all(np.isfinite(T))
    back_t, back_p = kin.bend_from_transform(T[2:])
    np.testing.assert_allclose(back_t, np.broadcast_to(theta[2:], (3, 4)), atol=1e-12)
    np.testing.assert_allclose(np.cos(back_p), np.cos(np.broadcast_to(phi, (3, 4))), atol=1e-9)


def test_tendons_round_trip_and_sum_to_zero():
    rng = np.random.default_rng(2)
    theta = rng.uniform(0, THETA_MAX, 50)
    phi = rng.uniform(-math.pi, math.pi, 50)
    lengths = kin.tendon_lengths(theta, phi, 300.0, 8.0)
    assert lengths.shape == (50, 3)
    np.testing.assert_allclose(kin.tendon_deltas(theta, phi, 8.0).sum(axis=-1), 0.0, atol=1e-12)
    t, p, l = kin.bend_from_tendons(lengths, 8.0)
    np.testing.assert_allclose(t, theta, atol=1e-12)
    np.testing.assert_allclose(p, phi, atol=1e-9)
    np.testing.assert_allclose(l, 300.0)
    with pytest.raises(crrt.InputError, match="tendon 2 has non-finite length"):
        kin.bend_from_tendons([300.0, np.nan, 300.0])
    with pytest.raises(crrt.InputError, match="`lengths`"):
        kin.bend_from_tendons(np.zeros((2, 2)))


def test_planar_helpers():
    end = kin.planar_arc_end([0.0, 0.0, 0.0], 100 * math.pi / 2, math.pi / 2)
    np.testing.assert_allclose(end, [100.0, 100.0, math.pi / 2], atol=1e-12)
    ends = kin.planar_section_end(np.zeros((3, 3)), 15.0, 300.0, [0.0, 0.5, -0.5])
    assert ends.shape == (3, 3)
    np.testing.assert_allclose(ends[0], [315.0, 0.0, 0.0])
    assert ends[1, 1] > 0 > ends[2, 1]
    t, p = kin.from_planar([-1.0, 0.0, 2.0])
    np.testing.assert_array_equal(t, [1.0, 0.0, 2.0])
    np.testing.assert_array_equal(p, [math.pi, 0.0, 0.0])
    beta = kin.to_planar([1.0, 0.0, 2.0, 1.0], [math.pi, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(beta[:3], [-1.0, 0.0, 2.0])
    assert math.isnan(beta[3])
    np.testing.assert_allclose(kin.wrap_angle([-math.pi, 3 * math.pi / 2]), [math.pi, -math.pi / 2])
    assert kin.wrap_angle(0.5).shape == ()


def test_3d_forward_matches_planar_forward_in_the_plane():
    r = crrt.Robot()
    rng = np.random.default_rng(3)
    beta = rng.uniform(-THETA_MAX, THETA_MAX, size=(7, 4))
    theta, phi = kin.from_planar(beta)
    frames = r.forward(theta, phi)
    assert frames.shape == (7, 4, 4, 4)
    planar = r.planar_forward(beta)
    # Base frame: local z = heading (+x of the map), local x = left normal (+y).
    np.testing.assert_allclose(frames[..., 2, 3], planar[..., 0], atol=1e-9)
    np.testing.assert_allclose(frames[..., 0, 3], planar[..., 1], atol=1e-9)
    np.testing.assert_allclose(frames[..., 1, 3], 0.0, atol=1e-9)
    with pytest.raises(crrt.InputError, match="`phi`"):
        r.forward(np.zeros(4), np.zeros((2, 4)))
    with pytest.raises(crrt.InputError, match="`theta`"):
        r.forward(np.zeros(3), np.zeros(3))


def test_robot_pickles_by_value():
    import pickle

    r = crrt.Robot(sections=3, arc_length=250.0, body_radius=10.0)
    assert pickle.loads(pickle.dumps(r)) == r


def test_negative_sections_names_the_argument():
    with pytest.raises(crrt.InputError, match="`sections`.*non-negative integer"):
        crrt.Robot(sections=-1)
