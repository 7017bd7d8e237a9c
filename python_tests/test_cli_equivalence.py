"""Python results are the CLI's, byte for byte, for the same inputs and seed."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

import crrt


def run_plan(cli, tmp_path, map_path, *args):
    out = tmp_path / "plan.json"
    proc = subprocess.run(
        [str(cli), "plan", "--map", str(map_path), "--no-timings", "--out", str(out), *args],
        capture_output=True,
        text=True,
    )
    assert proc.returncode in (0, 1), proc.stderr
    return out.read_bytes()


def test_plan_json_equals_cli_lab_seed3(cli, tmp_path, maps_dir):
    cli_json = run_plan(cli, tmp_path, maps_dir / "lab.png", "--seed", "3")
    m = crrt.GridMap.from_file(maps_dir / "lab.png")
    py_json = crrt.plan(m, seed=3).to_json(timings=False)
    assert py_json.encode() == cli_json


@pytest.mark.parametrize(
    "name, cli_args, kwargs",
    [
        ("narrow", ["--algorithm", "rrt", "--seed", "7"], dict(algorithm="rrt", seed=7)),
        (
            "paper",
            ["--algorithm", "rrt-star", "--seed", "1", "--step", "40", "--radius", "10"],
            dict(algorithm="rrt-star", seed=1, step=40.0, radius=10.0),
        ),
        (
            "lab",
            ["--seed", "5", "--start", "100,100", "--goal", "900,700", "--tree",
             "--turn-constraint", "curvature", "--fixed-mix", "--max-turn", "1.5"],
            dict(seed=5, start=(100, 100), goal=(900, 700), record_tree=True,
                 turn_constraint="curvature", adaptive_mix=False, max_turn=1.5),
        ),
    ],
)
def test_plan_json_equals_cli_with_options(cli, tmp_path, maps_dir, name, cli_args, kwargs):
    path = maps_dir / f"{name}.png"
    cli_json = run_plan(cli, tmp_path, path, *cli_args)
    py_json = crrt.plan(crrt.GridMap.from_file(path), **kwargs).to_json(timings=False)
    assert py_json.encode() == cli_json


def _close(a, b):
    """Equal JSON documents, floats within an ulp or two (serde_json's default float
    parser is not exactly round-trip; see the report on `float_roundtrip`)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-15, abs_tol=0.0)
    return a == b and type(a) is type(b)


def test_plan_json_round_trips(cli, tmp_path, maps_dir):
    cli_json = run_plan(cli, tmp_path, maps_dir / "lab.png", "--seed", "3", "--tree")
    res = crrt.PlanResult.from_json(cli_json.decode())
    assert _close(json.loads(res.to_json()), json.loads(cli_json))
    assert res.tree().shape[1] == 4 and len(res.tree()) > 0
    assert res.success and res.algorithm == "continuum-rrt-star"


@pytest.mark.parametrize("extra", [[], ["--m", "17", "--ds", "2.5"]])
def test_smooth_json_equals_cli(cli, tmp_path, maps_dir, extra):
    plan_json = run_plan(cli, tmp_path, maps_dir / "lab.png", "--seed", "3")
    plan_file = tmp_path / "plan.json"
    out = tmp_path / "smooth.json"
    proc = subprocess.run(
        [str(cli), "smooth", "--map", str(maps_dir / "lab.png"), "--plan", str(plan_file),
         "--out", str(out), *extra],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    m = crrt.GridMap.from_file(maps_dir / "lab.png")
    kwargs = dict(m=17.0, ds=2.5) if extra else {}
    # The same parsed plan as the CLI's (serde_json reads floats the same way).
    res = crrt.PlanResult.from_json(plan_json.decode())
    assert crrt.smooth(m, res, **kwargs).to_json().encode() == out.read_bytes()
