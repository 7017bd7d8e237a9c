"""Every bad input raises the right exception with a message naming the problem."""

from __future__ import annotations

import math

import numpy as np
import pytest

import crrt

FREE = np.zeros((100, 100), dtype=bool)


@pytest.fixture(scope="module")
def box():
    occ = np.zeros((100, 100), dtype=bool)
    occ[40:60, 40:60] = True  # rows 40..59 from the top: y in [40, 60)
    return crrt.GridMap(occ, start=(10.0, 10.0), goal=(90.0, 90.0), radius=2.0)


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((np.zeros((3, 3), dtype=np.uint8),), {}, r"`occupancy`.*dtype bool.*uint8"),
        ((np.zeros((3, 3), dtype=float),), {}, r"`occupancy`.*dtype bool"),
        ((np.zeros(9, dtype=bool),), {}, r"`occupancy`.*2D.*1 dimensions"),
        ((np.zeros((2, 2, 2), dtype=bool),), {}, r"`occupancy`.*2D.*3 dimensions"),
        ((np.zeros((0, 5), dtype=bool),), {}, r"`occupancy`.*empty"),
        ((np.zeros((0, 0), dtype=bool),), {}, r"`occupancy`.*empty"),
        (("not an array",), {}, r"`occupancy`"),
        ((FREE,), dict(resolution=math.nan), r"`resolution`"),
        ((FREE,), dict(resolution=0.0), r"`resolution`"),
        ((FREE,), dict(resolution=-1.0), r"`resolution`"),
        ((FREE,), dict(origin=(0.0, math.inf)), r"`origin`"),
        ((FREE,), dict(origin=(1.0, 2.0, 3.0)), r"`origin`.*pair"),
        ((FREE,), dict(origin="ab"), r"`origin`"),
        ((FREE,), dict(radius=-1.0), r"`radius`"),
        ((FREE,), dict(start=(1.0,)), r"`start`"),
    ],
)
def test_bad_gridmap_construction(args, kwargs, match):
    with pytest.raises(crrt.InputError, match=match) as e:
        crrt.GridMap(*args, **kwargs)
    assert isinstance(e.value, ValueError)


def test_missing_file_is_a_map_error(tmp_path):
    with pytest.raises(crrt.MapError, match="nope.png") as e:
        crrt.GridMap.from_file(tmp_path / "nope.png")
    assert isinstance(e.value, ValueError)


def test_non_image_file_is_a_map_error(tmp_path):
    bad = tmp_path / "notes.png"
    bad.write_text("this is not an image\n")
    with pytest.raises(crrt.MapError, match="not a PNG or PGM"):
        crrt.GridMap.from_file(bad)
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    with pytest.raises(crrt.MapError, match="empty"):
        crrt.GridMap.from_file(empty)
    with pytest.raises(crrt.MapError):
        crrt.GridMap.from_bytes(b"\x89PNG garbage")


def test_bad_file_resolution(maps_dir):
    with pytest.raises(crrt.InputError, match="`resolution`"):
        crrt.GridMap.from_file(maps_dir / "lab.png", resolution=math.nan)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(start=(-5.0, 10.0)), r"invalid start \(-5, 10\): outside the map"),
        (dict(start=(500.0, 10.0)), r"start.*outside the map"),
        (dict(start=(50.0, 50.0)), r"start.*inside an obstacle"),
        (dict(goal=(50.0, 50.0)), r"goal.*inside an obstacle"),
        (dict(start=(39.0, 50.0), radius=3.0), r"start.*within the body radius"),
        (dict(start=(math.nan, 10.0)), r"start.*finite"),
        (dict(goal=(90.0, math.inf)), r"goal.*finite"),
        (dict(goal=(10.0, 10.0)), r"goal.*coincides with the start"),
        (dict(start="10,10"), r"`start`.*pair"),
        (dict(start=(1, 2, 3)), r"`start`.*pair"),
        (dict(step=-1.0), r"`step`"),
        (dict(step=0.0), r"`step`"),
        (dict(step=math.nan), r"`step`"),
        (dict(radius=-2.0), r"`radius`"),
        (dict(max_turn=0.0), r"`max_turn`.*\(0, π\]"),
        (dict(max_turn=-1.0), r"`max_turn`"),
        (dict(max_turn=3.2), r"`max_turn`"),
        (dict(max_turn=math.nan), r"`max_turn`"),
        (dict(algorithm="dijkstra"), r"`algorithm`.*unknown `dijkstra`"),
        (dict(turn_constraint="sharp"), r"`turn_constraint`.*unknown `sharp`"),
        (dict(max_iterations=0), r"`max_iterations`"),
        (dict(max_iterations=-3), r"`max_iterations`.*non-negative integer"),
        (dict(seed=-1), r"`seed`.*non-negative integer"),
        (dict(seed=2**64), r"`seed`"),
        (dict(refine_iterations=-1), r"`refine_iterations`"),
        (dict(goal_bias=1.5), r"`goal_bias`"),
        (dict(uniform_mix=-0.1), r"`uniform_mix`"),
        (dict(goal_tolerance=0.0), r"`goal_tolerance`"),
        (dict(rewire_radius=-1.0), r"`rewire_radius`"),
        (dict(rewire_gamma=0.0), r"`rewire_gamma`"),
        (dict(bias_sigma=math.inf), r"`bias_sigma`"),
        (dict(min_turn_radius=0.0), r"`min_turn_radius`"),
        (dict(start_heading=math.nan), r"`start_heading`"),
        (dict(refine_time_s=-1.0), r"`refine_time_s`"),
        (dict(optimize_margin=-1.0), r"`optimize_margin`"),
    ],
)
def test_bad_plan_inputs(box, kwargs, match):
    with pytest.raises(crrt.InputError, match=match) as e:
        crrt.plan(box, **kwargs)
    assert isinstance(e.value, ValueError)


def test_missing_start_and_goal():
    m = crrt.GridMap(FREE)
    with pytest.raises(crrt.InputError, match="`start`.*no start"):
        crrt.plan(m)
    with pytest.raises(crrt.InputError, match="`goal`.*no goal"):
        crrt.plan(m, (10, 10))


def test_wrong_types_are_type_errors(box):
    with pytest.raises(TypeError):
        crrt.plan(box, step="far")
    with pytest.raises(TypeError):
        crrt.plan(box, no_such_option=1)
    with pytest.raises(TypeError):
        crrt.plan("maps/lab.png")


def test_bad_queries(box):
    with pytest.raises(crrt.InputError, match="`radius`"):
        box.is_free(10.0, 10.0, radius=-1.0)
    with pytest.raises(crrt.InputError, match="`a`"):
        box.segment_free((1.0,), (2.0, 2.0))
    with pytest.raises(crrt.InputError, match="`points`"):
        box.points_free(np.zeros((3, 3)))
    assert not box.is_free(math.nan, 10.0)


def test_failed_plan_is_not_an_exception_until_asked():
    occ = np.zeros((100, 100), dtype=bool)
    occ[30:70, 30] = occ[30:70, 70] = occ[30, 30:71] = occ[70, 30:71] = True  # a closed box
    m = crrt.GridMap(occ)
    # Without the map checks (fallback_after=0) the tree spends every iteration.
    res = crrt.plan(m, (50.0, 50.0), (90.0, 90.0), radius=1.0, max_iterations=300,
                    fallback_after=0)
    assert not res.success
    assert "no path found within 300 iterations" in res.reason
    assert res.path.shape == (0, 2) and res.raw_path.shape == (0, 2)
    assert len(res) == 0
    with pytest.raises(crrt.NoSolutionError, match="no path found") as e:
        res.raise_if_failed()
    assert not isinstance(e.value, ValueError)
    assert '"success": false' in res.to_json()
    with pytest.raises(crrt.InputError, match="invalid plan: the plan failed"):
        crrt.smooth(m, res)


def test_no_solution_errors_name_the_radius_or_the_turn_limit():
    # The closed box: the radius check before sampling proves it.
    occ = np.zeros((100, 100), dtype=bool)
    occ[30:70, 30] = occ[30:70, 70] = occ[30, 30:71] = occ[70, 30:71] = True
    res = crrt.plan(crrt.GridMap(occ), (50.0, 50.0), (90.0, 90.0), radius=1.0)
    assert not res.success
    with pytest.raises(crrt.NoSolutionError, match="unreachable for body radius 1 mm"):
        res.raise_if_failed()
    # A room above a 40 mm corridor with a 90° corner: a 10 mm body fits, but the
    # corner needs a turn far tighter than R_min = 300 mm / (2π/3) = 143.24 mm.
    occ = np.ones((800, 800), dtype=bool)  # row 0 is the top (y = 799.5 mm)
    occ[0:400, :] = False  # y in [400, 800)
    occ[400:700, 380:420] = False  # x in [380, 420), y in [100, 400)
    occ[660:700, 380:700] = False  # x in [380, 700), y in [100, 140)
    res = crrt.plan(crrt.GridMap(occ), (100.0, 700.0), (650.0, 120.0), radius=10.0)
    assert not res.success
    with pytest.raises(crrt.NoSolutionError,
                       match="reachable for body radius 10 mm, but no path with turns "
                             "of radius >= 143.24 mm"):
        res.raise_if_failed()


def test_bad_plan_json():
    with pytest.raises(crrt.InputError, match="plan.*malformed plan JSON"):
        crrt.PlanResult.from_json("{not json")


@pytest.fixture(scope="module")
def corridor_track():
    """A free 800 x 300 mm map and a smoothed trajectory through it."""
    m = crrt.GridMap(np.zeros((60, 160), dtype=bool), resolution=5.0)
    sm = crrt.smooth(m, [[40.0, 150.0], [400.0, 100.0], [760.0, 150.0]], radius=10.0)
    return m, sm


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(particles=2**32), r"`pso\.particles`"),
        (dict(particles=100_000_000), r"`pso\.particles`"),
        (dict(pso_iterations=2**40), r"`pso\.iterations`"),
    ],
)
def test_sizes_from_input_are_bounded(corridor_track, kwargs, match):
    """A swarm sized by input is refused up front, not an allocation abort."""
    m, sm = corridor_track
    with pytest.raises(crrt.InputError, match=match):
        crrt.track(m, sm, feed_step=200.0, **kwargs)


def test_robot_sections_are_bounded():
    with pytest.raises(crrt.InputError, match=r"`sections`"):
        crrt.Robot(sections=2**32)


def test_unknown_sidecar_keys_warn_and_wrong_types_raise(tmp_path, maps_dir):
    """SPEC §1: keys beyond start/goal/resolution/radius are ignored with a warning
    naming them; a known key of the wrong type is an error."""
    import json
    import shutil

    shutil.copy(maps_dir / "lab.png", tmp_path / "lab.png")
    side = json.loads((maps_dir / "lab.json").read_text())
    (tmp_path / "lab.json").write_text(json.dumps({**side, "generator": {"seed": 1}}))
    with pytest.warns(UserWarning, match="generator"):
        m = crrt.GridMap.from_file(tmp_path / "lab.png")
    assert m.start == pytest.approx(tuple(side["start"]))
    png = (maps_dir / "lab.png").read_bytes()
    with pytest.warns(UserWarning, match="speed"):
        crrt.GridMap.from_bytes(png, sidecar=json.dumps({**side, "speed": 3}))
    (tmp_path / "lab.json").write_text(json.dumps({**side, "start": [30, 30, 0]}))
    with pytest.raises(crrt.MapError, match=r"`start` must be \[x, y\]"):
        crrt.GridMap.from_file(tmp_path / "lab.png")


@pytest.mark.parametrize(
    "point, match",
    [
        ((1 + 2j, 10.0), r"`start`.*real numbers.*x is \(1\+2j\) \(a complex\)"),
        ((10.0, 3j), r"`start`.*real numbers.*y is 3j \(a complex\)"),
        ([10.0, "20"], r"`start`.*y is '20' \(a str\)"),
        (np.array([10.0 + 1j, 20.0]), r"`start`.*x is .*complex"),
        (10.0, r"`start`.*pair.*got float"),
    ],
)
def test_points_that_are_not_real_pairs_name_the_value(box, point, match):
    with pytest.raises(crrt.InputError, match=match):
        crrt.plan(box, start=point)
    with pytest.raises(crrt.InputError, match=match):
        crrt.GridMap(FREE, start=point)


@pytest.mark.parametrize("method", ["body", "planar_forward", "tendon_lengths", "check_bends"])
def test_bends_beyond_max_bend_are_refused(method):
    r = crrt.Robot()
    call = getattr(r, method)
    call([r.max_bend, -r.max_bend, 0.0, 0.0])  # the limit itself is allowed
    for bends, section in [([4.0, 0.0, 0.0, 0.0], 1), ([0.0, 0.0, -2.5, 0.0], 3),
                           ([0.0, math.nan, 0.0, 0.0], 2), ([0.0, 0.0, 0.0, math.inf], 4)]:
        with pytest.raises(crrt.InputError, match=rf"invalid bends: section {section}: β"):
            call(bends)
    # Every row of a vectorised call is checked.
    rows = np.zeros((5, 4))
    rows[3, 1] = 2.2
    with pytest.raises(crrt.InputError, match="section 2"):
        call(rows)


def test_3d_bends_beyond_max_bend_are_refused():
    r = crrt.Robot()
    r.forward(np.full(4, r.max_bend), np.zeros(4))
    with pytest.raises(crrt.InputError, match=r"invalid bends: section 1: θ = 4"):
        r.forward([4.0, 0.0, 0.0, 0.0], np.zeros(4))
    with pytest.raises(crrt.InputError, match=r"invalid bends: section 2"):
        r.forward(np.zeros(4), [0.0, math.nan, 0.0, 0.0])


def test_eval_outside_the_curve_is_refused(corridor_track):
    _, sm = corridor_track
    sm.eval([0.0, sm.length])  # both ends are on the curve
    for s in (-10.0, -1e-9, sm.length + 1e-6, 1e9, math.inf, -math.inf):
        with pytest.raises(crrt.InputError, match=r"`s`.*outside the curve.*\[0, "):
            sm.eval(s)
    with pytest.raises(crrt.InputError, match=rf"`s`.*{sm.length}"):
        sm.eval(np.array([1.0, 2.0, sm.length * 2]))
