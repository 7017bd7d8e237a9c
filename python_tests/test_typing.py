"""The package type-checks: ``mypy --strict`` passes on the README's Python example and on
calls of every ``crrt.kinematics`` and ``crrt.plot`` function (and catches a wrong use),
and ``stubtest`` finds the stubs of the native module consistent with it."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("mypy", reason="mypy is not installed (pip install mypy)")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def mypy(tmp_path_factory):
    """Runs ``mypy --strict`` on a snippet; returns (exit code, output)."""
    work = tmp_path_factory.mktemp("mypy")

    def check(source: str, name: str = "snippet.py") -> tuple[int, str]:
        path = work / name
        path.write_text(textwrap.dedent(source))
        proc = subprocess.run(
            [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(work / "cache"),
             "--no-error-summary", str(path)],
            cwd=work, capture_output=True, text=True)
        return proc.returncode, proc.stdout + proc.stderr

    return check


def test_readme_python_example_passes_mypy_strict(mypy):
    readme = ROOT / "README.md"
    if not readme.exists():
        pytest.skip("README.md is not available (an installed wheel without the sources)")
    blocks = re.findall(r"```python\n(.*?)```", readme.read_text(), flags=re.S)
    assert blocks, "README.md has no ```python example"
    code, out = mypy("\n\n".join(blocks), "readme_example.py")
    assert code == 0, out


def test_kinematics_and_plot_calls_pass_mypy_strict(mypy):
    code, out = mypy("""
        import numpy as np
        from numpy.typing import NDArray

        import crrt
        import crrt.plot
        from crrt import kinematics as kin

        theta = np.linspace(0.0, 1.0, 5)
        t: NDArray[np.float64] = kin.section_transform(theta, 0.0, 300.0)
        p: NDArray[np.float64] = kin.arc_point(theta, [0.0], 300.0, 150.0)
        lengths = kin.tendon_lengths(theta, 0.0, 300.0)
        deltas = kin.tendon_deltas(0.5, 1.0, tendon_radius=8.0)
        th, ph, arc = kin.bend_from_tendons(lengths)
        th2, ph2 = kin.bend_from_transform(t)
        end = kin.planar_section_end([0.0, 0.0, 0.0], 15.0, 300.0, 0.5)
        arc_end = kin.planar_arc_end((0.0, 0.0, 0.0), 300.0, theta)
        tp = kin.from_planar([-1.0, 1.0])
        beta: NDArray[np.float64] = kin.to_planar(*tp)
        wrapped: NDArray[np.float64] = kin.wrap_angle(7.0)
        radius: float = kin.DEFAULT_TENDON_RADIUS

        grid = crrt.GridMap(np.zeros((50, 50), dtype=bool), start=(5, 5), goal=(45, 45))
        plan = crrt.plan(grid, radius=2.0)
        smooth = crrt.smooth(grid, plan)
        track = crrt.track(grid, smooth, crrt.Robot(sections=1, arc_length=20.0))
        robot = crrt.Robot()
        ax = crrt.plot.plan(grid, plan, show_tree=False)
        ax = crrt.plot.smooth(grid, smooth, ax, plan_result=plan)
        ax = crrt.plot.tracking(grid, track, smooth_result=smooth, every=2)
        ax = crrt.plot.postures(robot.body(np.zeros((3, 4))), ax)
        ax = crrt.plot.errors(track)
        ax = crrt.plot.path(plan.path, ax, markers=False)
        ax = crrt.plot.trajectory(smooth.samples, ax, curvature_limit=0.01)
        ax = crrt.plot.tree(plan, ax)
        ax = crrt.plot.map(grid, ax)
        ax.set_title("typed")
        paper = crrt.plan(grid, radius=2.0, preset="paper")
        n: int = paper.stats["iterations"]
        copy = dict(paper.params)
        copy["seed"] = 1
        smooth = crrt.smooth(grid, paper, preset="defaults")
        track = crrt.track(grid, smooth, preset="paper", include_body=None)
        crrt.run(grid, preset="paper")
    """)
    assert code == 0, out


def test_mypy_strict_catches_wrong_uses(mypy):
    """The annotations are real types, not Any: wrong uses are errors."""
    code, out = mypy("""
        import crrt
        from crrt import kinematics as kin

        angle: str = kin.wrap_angle(1.0)
        robot = crrt.Robot(sections="four")
        th, ph = kin.bend_from_tendons([[300.0, 300.0, 300.0]])

        class MyMap(crrt.GridMap):
            pass

        grid = crrt.GridMap.from_file("maps/lab.png")
        plan = crrt.plan(grid, preset="papers")
        plan.stats["iterations"] = 0
    """)
    assert code == 1, out
    assert 'Argument "preset" to "plan" has incompatible type' in out, out
    assert 'Unsupported target for indexed assignment ("Mapping[str, Any]")' in out, out
    assert 'Incompatible types in assignment (expression has type "ndarray' in out, out
    assert 'Argument "sections" to "Robot" has incompatible type "str"' in out, out
    assert "Too many values to unpack" in out, out
    assert 'Cannot inherit from final class "GridMap"' in out, out


def test_stubtest_finds_the_stubs_consistent(tmp_path):
    """``python -m mypy.stubtest crrt``: every name, signature, default, ``@final`` and
    positional-only parameter of ``crrt/_crrt.pyi`` matches the built module."""
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "crrt", "--mypy-config-file", "/dev/null"],
        cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_final_classes_refuse_subclassing():
    """What ``@final`` in the stubs says: the native classes cannot be subclassed."""
    import crrt

    for cls in (crrt.GridMap, crrt.PlanResult, crrt.SmoothResult, crrt.TrackResult,
                crrt.RunResult, crrt.Robot):
        with pytest.raises(TypeError):
            type("Sub", (cls,), {})
