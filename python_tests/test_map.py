"""GridMap: numpy maps equal PNG maps, conventions, shapes and dtypes, queries."""

from __future__ import annotations

import json

import numpy as np
import pytest

import crrt
from conftest import MAP_NAMES, read_png_gray


@pytest.mark.parametrize("name", MAP_NAMES)
def test_numpy_map_equals_png_map(maps_dir, name):
    png = crrt.GridMap.from_file(maps_dir / f"{name}.png")
    grey = read_png_gray(maps_dir / f"{name}.png")
    occ = grey < 128
    assert png.shape == occ.shape
    assert np.array_equal(png.occupancy, occ)
    arr = crrt.GridMap(occ, png.resolution, png.origin, start=png.start, goal=png.goal,
                       radius=png.radius)
    assert arr == png
    assert crrt.GridMap(occ) != png or (png.start is None and png.goal is None)


def test_numpy_map_plans_like_png_map(maps_dir, lab):
    occ = read_png_gray(maps_dir / "lab.png") < 128
    arr = crrt.GridMap(occ)
    a = crrt.plan(arr, lab.start, lab.goal, seed=2, radius=lab.radius)
    b = crrt.plan(lab, seed=2)
    # The same plan; only the file-loaded map records its source ("map").
    doc_a, doc_b = (json.loads(r.to_json(timings=False)) for r in (a, b))
    assert "map" not in doc_a and doc_b.pop("map")["file"].endswith("lab.png")
    assert doc_a == doc_b


def test_from_bytes_with_sidecar_equals_from_file(maps_dir, lab):
    data = (maps_dir / "lab.png").read_bytes()
    side = (maps_dir / "lab.json").read_text()
    assert crrt.GridMap.from_bytes(data, 1.0, side) == lab


def test_properties_shapes_and_dtypes(lab):
    assert lab.shape == (880, 1100)
    assert (lab.height, lab.width) == lab.shape
    assert lab.resolution == 1.0 and lab.origin == (0.0, 0.0)
    assert lab.bounds == ((0.0, 0.0), (1100.0, 880.0))
    assert lab.start == (70.0, 70.0) and lab.goal == (1020.0, 800.0)
    assert lab.radius == 15.0
    occ = lab.occupancy
    assert occ.dtype == np.bool_ and occ.shape == lab.shape
    assert lab.occupied_count == int(occ.sum())
    assert lab.obstacle_count > 0
    # A read-only copy: an edit raises instead of silently missing the map.
    with pytest.raises(ValueError, match="read-only"):
        occ[:] = True
    edited = occ.copy()
    edited[:] = True
    assert lab.occupied_count < edited.size
    with pytest.raises(TypeError):
        hash(lab)
    assert "1100x880" in repr(lab)


def test_row_zero_is_the_top_and_origin_shifts():
    occ = np.zeros((4, 6), dtype=bool)
    occ[0, 0] = True  # top-left image pixel
    m = crrt.GridMap(occ, resolution=10.0, origin=(100.0, -50.0))
    assert m.bounds == ((100.0, -50.0), (160.0, -10.0))
    # Top-left cell covers x in [100, 110), y in [-20, -10).
    assert m.cell_of(105.0, -15.0) == (0, 0)
    assert m.cell_of(105.0, -45.0) == (0, 3)
    assert m.cell_of(99.0, -15.0) is None
    assert not m.is_free(105.0, -15.0)
    assert m.is_free(105.0, -45.0)
    assert m.is_free(135.0, -30.0, radius=9.0)
    assert not m.is_free(135.0, -30.0, radius=25.0)  # leaves the map
    assert not m.segment_free((105.0, -45.0), (105.0, -12.0))
    assert m.segment_free((115.0, -45.0), (155.0, -15.0), radius=1.0)


def test_points_free_is_vectorised_is_free(lab):
    rng = np.random.default_rng(0)
    pts = rng.uniform((-10, -10), (1110, 890), size=(500, 2))
    got = lab.points_free(pts, radius=5.0)
    assert got.dtype == np.bool_ and got.shape == (500,)
    want = [lab.is_free(x, y, 5.0) for x, y in pts]
    assert got.tolist() == want


def test_occupancy_accepts_nested_lists_and_non_contiguous_arrays():
    m = crrt.GridMap([[False, True], [False, False]])
    assert m.shape == (2, 2) and m.occupied_count == 1
    big = np.zeros((10, 20), dtype=bool)
    big[::2, ::3] = True
    view = big[::2, ::3]  # non-contiguous view
    assert np.array_equal(crrt.GridMap(view).occupancy, view)
    assert np.array_equal(crrt.GridMap(big.T).occupancy, big.T)


def test_generate_is_seeded():
    a = crrt.GridMap.generate(4, 300, 200, radius=5.0)
    b = crrt.GridMap.generate(4, 300, 200, radius=5.0)
    assert a == b and a.shape == (200, 300)
    assert a.start is not None and a.goal is not None and a.radius == 5.0
    assert crrt.plan(a, seed=0).success


def test_generate_with_a_turning_radius_draws_a_map_with_such_a_path():
    # Seed 5's 300 x 300 map of 15 obstacles admits no path with turns of R_min for a
    # 10 mm body; with min_turn_radius it is redrawn until one exists (crrt gen-map
    # --min-turn-radius gives the same map).
    plain = crrt.GridMap.generate(5, 300, 300, obstacles=15, radius=10.0)
    assert not crrt.plan(plain, seed=0).success
    turning = crrt.GridMap.generate(
        5, 300, 300, obstacles=15, radius=10.0, min_turn_radius=143.24
    )
    assert turning != plain and turning.start == plain.start
    assert crrt.plan(turning, seed=0).success
    with pytest.raises(crrt.InputError, match="`min_turn_radius`"):
        crrt.GridMap.generate(5, 300, 300, min_turn_radius=float("nan"))


def test_gridmap_pickles_with_its_defaults(lab):
    import pickle

    assert pickle.loads(pickle.dumps(lab)) == lab
    m = crrt.GridMap(np.eye(5, dtype=bool), 2.0, (1.0, 2.0))
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.start is None and back.origin == (1.0, 2.0)


def test_generate_rejects_negative_sizes():
    with pytest.raises(crrt.InputError, match="`width`"):
        crrt.GridMap.generate(0, -5, 100)
    with pytest.raises(crrt.InputError, match="`seed`"):
        crrt.GridMap.generate(-1)
