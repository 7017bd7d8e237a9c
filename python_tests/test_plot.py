"""crrt.plot draws maps, trees, paths, trajectories and postures (needs matplotlib)."""

from __future__ import annotations

import numpy as np
import pytest

import crrt

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import crrt.plot  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_plan_smooth_and_postures_pictures(lab, tmp_path):
    res = crrt.plan(lab, seed=3, record_tree=True)
    ax = crrt.plot.plan(lab, res)
    assert len(ax.collections) >= 1  # the tree
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert (x0, x1, y0, y1) == (0.0, 1100.0, 0.0, 880.0)
    out = tmp_path / "plan.png"
    ax.figure.savefig(out, dpi=50)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    sm = crrt.smooth(lab, res)
    ax = crrt.plot.smooth(lab, sm, plan_result=res)
    ax.figure.savefig(tmp_path / "smooth.png", dpi=50)

    tr = crrt.track(lab, sm, feed_step=100.0, particles=8, pso_iterations=10)
    ax = crrt.plot.tracking(lab, tr, smooth_result=sm)
    assert ax.get_title() == "track: " + tr.verdict
    ax.figure.savefig(tmp_path / "track.png", dpi=50)
    crrt.plot.errors(tr)

    robot = crrt.Robot()
    bodies = robot.body(np.linspace(0, 0.5, 20)[:, None] * np.ones(4))
    ax = crrt.plot.postures(bodies, every=2)
    assert len(ax.lines) == 2 * 10
    ax.figure.savefig(tmp_path / "postures.png", dpi=50)


def test_helpers_draw_into_given_axes():
    fig, ax = plt.subplots()
    assert crrt.plot.path([[0, 0], [1, 1]], ax) is ax
    assert crrt.plot.trajectory(np.zeros((1, 5)), ax) is ax  # too short: nothing drawn
    m = crrt.GridMap(np.eye(10, dtype=bool), resolution=2.0, origin=(5.0, 5.0))
    assert crrt.plot.map(m, ax).get_xlim() == (5.0, 25.0)


def test_tracking_rings_each_touching_steps_deepest_point():
    # A straight trajectory past a 10 x 10 mm block inside the 15 mm body, unrepaired.
    occ = np.zeros((80, 400), dtype=bool)  # 5 mm cells: 2000 x 400 mm
    occ[80 - 1 - 43 : 80 - 41, 200:202] = True  # x in [1000, 1010), y in [205, 215)
    m = crrt.GridMap(occ, resolution=5.0)
    samples = np.array([[s, 100.0 + s, 200.0, 0.0, 0.0] for s in np.arange(0.0, 1805.0, 5.0)])
    with pytest.warns(crrt.UnsafeTrackWarning):
        tr = crrt.track(m, samples, radius=15.0, repair=False, feed_step=40.0, particles=12,
                        pso_iterations=25)
    ax = crrt.plot.tracking(m, tr)
    assert not tr.safe
    assert ax.get_title() == "track: " + tr.verdict and tr.verdict.startswith("NOT SAFE: ")
    (rings,) = [ln for ln in ax.lines if ln.get_label() == "deepest point of a touching step"]
    want = tr.contact[tr.touching]
    assert len(want) > 0
    assert np.array_equal(np.asarray(rings.get_xdata()), want[:, 0])
    assert np.array_equal(np.asarray(rings.get_ydata()), want[:, 1])
