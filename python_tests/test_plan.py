"""plan(): shapes, dtypes, contracts and determinism."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import crrt


def test_result_shapes_and_dtypes(lab):
    res = crrt.plan(lab, seed=3, record_tree=True)
    assert res.success and res.reason is None
    for arr in (res.path, res.raw_path):
        assert arr.dtype == np.float64 and arr.ndim == 2 and arr.shape[1] == 2
        assert arr.flags.c_contiguous and not arr.flags.writeable
    np.testing.assert_array_equal(res.path[0], lab.start)
    np.testing.assert_array_equal(res.path[-1], lab.goal)
    np.testing.assert_array_equal(res.raw_path[0], lab.start)
    tree = res.tree()
    assert tree.dtype == np.float64 and tree.shape == (res.stats["tree_nodes"] - 1, 4)
    stats = res.stats
    assert set(stats) >= {"iterations", "tree_nodes", "path_length_mm", "raw_path_length_mm",
                          "max_turn_rad", "time_s", "path_nodes"}
    assert isinstance(stats["iterations"], int) and stats["path_nodes"] == len(res.path)
    seg = np.linalg.norm(np.diff(res.path, axis=0), axis=1).sum()
    assert math.isclose(stats["path_length_mm"], seg, rel_tol=1e-12)
    assert stats["max_turn_rad"] <= 2 * math.pi / 3 + 1e-12
    assert res.params["seed"] == 3 and res.params["radius"] == 15.0
    assert res.algorithm == "continuum-rrt-star" and res.radius == 15.0
    assert res.start == lab.start and res.goal == lab.goal
    assert "success=True" in repr(res)
    assert f"solver={stats['solver']!r}".replace("'", '"') in repr(res), repr(res)


def test_path_is_collision_free(lab):
    res = crrt.plan(lab, seed=4)
    for a, b in zip(res.path[:-1], res.path[1:]):
        assert lab.segment_free(a, b, radius=res.radius)


def test_same_seed_same_result_other_seed_other_result(lab):
    a = crrt.plan(lab, seed=11).to_json(timings=False)
    b = crrt.plan(lab, seed=11).to_json(timings=False)
    c = crrt.plan(lab, seed=12).to_json(timings=False)
    assert a == b and a != c


def test_timings_flag_zeroes_time_fields(lab):
    res = crrt.plan(lab, seed=1)
    stats = json.loads(res.to_json(timings=False))["stats"]
    assert stats["time_s"] == stats["search_time_s"] == stats["optimize_time_s"] == 0.0
    assert json.loads(res.to_json())["stats"]["time_s"] == res.stats["time_s"]


def test_tree_only_on_request(lab):
    res = crrt.plan(lab, seed=1)
    assert res.tree().shape == (0, 4)
    assert "tree" not in json.loads(res.to_json())
    with_tree = crrt.plan(lab, seed=1, record_tree=True)
    assert "tree" in json.loads(with_tree.to_json())
    assert "tree" not in json.loads(with_tree.to_json(tree=False))
    np.testing.assert_array_equal(res.path, with_tree.path)


@pytest.mark.parametrize("algorithm", ["continuum-rrt-star", "rrt-star", "rrt"])
def test_algorithms(lab, algorithm):
    res = crrt.plan(lab, algorithm=algorithm, seed=2)
    assert res.success and res.algorithm == algorithm


def test_points_accept_numpy_and_lists(lab):
    a = crrt.plan(lab, np.array([70.0, 70.0]), [1020, 800], seed=0)
    b = crrt.plan(lab, (70, 70), (1020.0, 800.0), seed=0)
    assert a.to_json(timings=False) == b.to_json(timings=False)


def test_radius_defaults_to_the_map_suggestion_then_15():
    occ = np.zeros((200, 200), dtype=bool)
    assert crrt.plan(crrt.GridMap(occ, radius=3.0), (20, 20), (180, 180)).radius == 3.0
    assert crrt.plan(crrt.GridMap(occ), (20, 20), (180, 180)).radius == 15.0
    assert crrt.plan(crrt.GridMap(occ), (20, 20), (180, 180), radius=0.0).radius == 0.0


def test_free_map_gives_the_straight_segment():
    m = crrt.GridMap(np.zeros((200, 200), dtype=bool))
    res = crrt.plan(m, (20, 20), (180, 180))
    np.testing.assert_array_equal(res.path, [[20.0, 20.0], [180.0, 180.0]])


def test_every_planner_parameter_is_a_keyword(lab):
    import inspect

    keywords = set(inspect.signature(crrt.plan).parameters)
    params = set(crrt.plan(lab, seed=0).params)
    assert params <= keywords, f"PlannerParams fields missing from crrt.plan: {params - keywords}"
