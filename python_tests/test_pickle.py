"""Results, maps and robots survive pickle and copy (multiprocessing, joblib), and their
array properties are read-only, so an edit raises instead of silently vanishing."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import crrt

FAST = dict(feed_step=40.0, particles=12, pso_iterations=25)


@pytest.fixture(scope="module")
def results():
    occ = np.zeros((60, 160), dtype=bool)
    occ[0:45, 70:90] = True  # a block hanging from the top edge down to y = 75 mm
    m = crrt.GridMap(occ, resolution=5.0, start=(40.0, 100.0), goal=(760.0, 100.0),
                     radius=10.0)
    plan = crrt.plan(m, seed=2, record_tree=True)
    sm = crrt.smooth(m, plan)
    tr = crrt.track(m, sm, crrt.Robot(sections=2, body_radius=10.0), include_body=True, **FAST)
    run = crrt.run(m, seed=2, margin=0.0, **FAST)
    failed = crrt.run(m, seed=2, margin=0.0, max_iterations=1, **FAST)
    assert plan.success and run.success and not failed.success
    return dict(map=m, plan=plan, smooth=sm, track=tr, run=run, failed=failed,
                robot=crrt.Robot(sections=3, arc_length=250.0, body_radius=12.0))


COPIES = {
    "pickle": lambda x: pickle.loads(pickle.dumps(x)),
    "pickle-0": lambda x: pickle.loads(pickle.dumps(x, protocol=0)),
    "deepcopy": copy.deepcopy,
    "copy": copy.copy,
}


def _same_run(a, b):
    assert type(a) is type(b) is crrt.RunResult
    assert a.plan.to_json() == b.plan.to_json()
    for part in ("smooth", "track"):
        x, y = getattr(a, part), getattr(b, part)
        assert (x is None and y is None) or x.to_json() == y.to_json()
    assert a.notes == b.notes and a.failure == b.failure and a.success == b.success
    assert a.pushed_mm == b.pushed_mm


@pytest.mark.parametrize("how", COPIES)
def test_results_round_trip(results, how):
    clone = COPIES[how]
    for name in ("plan", "smooth", "track"):
        orig = results[name]
        new = clone(orig)
        assert type(new) is type(orig)
        assert new.to_json() == orig.to_json(), name
    plan = clone(results["plan"])
    np.testing.assert_array_equal(plan.tree(), results["plan"].tree())
    assert plan.stats == results["plan"].stats
    for name in ("run", "failed"):
        _same_run(clone(results[name]), results[name])
    m = clone(results["map"])
    assert m == results["map"] and (m.start, m.goal, m.radius) == (
        results["map"].start, results["map"].goal, results["map"].radius)
    assert clone(results["robot"]) == results["robot"]


def test_a_copied_smooth_result_keeps_its_curve(results):
    sm = results["smooth"]
    s = np.linspace(0.0, sm.length, 397)
    for new in (pickle.loads(pickle.dumps(sm)), copy.deepcopy(sm)):
        np.testing.assert_array_equal(new.eval(s), sm.eval(s))
    # One read from JSON holds samples only, and so does its copy.
    from_json = pickle.loads(pickle.dumps(crrt.SmoothResult.from_json(sm.to_json())))
    assert from_json.to_json() == sm.to_json()
    with pytest.raises(crrt.InputError, match="read from JSON"):
        from_json.eval(1.0)


def test_copies_work_across_processes(results):
    """What multiprocessing does: pickle in one interpreter, unpickle in another."""
    import subprocess
    import sys

    data = pickle.dumps([results["track"], results["run"], results["map"]])
    script = ("import pickle, sys; t, r, m = pickle.loads(sys.stdin.buffer.read()); "
              "sys.stdout.write(t.to_json() + r.smooth.to_json() + repr(m.shape))")
    out = subprocess.run([sys.executable, "-c", script], input=data, capture_output=True,
                         check=True).stdout.decode()
    assert out == (results["track"].to_json() + results["run"].smooth.to_json()
                   + repr(results["map"].shape))


ARRAYS = {
    "map": ["occupancy"],
    "plan": ["path", "raw_path"],
    "smooth": ["samples", "control_points", "exceeds_limit", "m", "arc_radii"],
    "track": ["s", "base", "bend", "bends", "theta", "phi", "tendon_lengths", "tip",
              "e_path", "e_tip", "cost", "collision", "penetration", "contact", "contact_along",
              "touching", "bodies"],
    "robot": ["body_d", "section_ends"],
}


@pytest.mark.parametrize("owner, name", [(o, n) for o, ns in ARRAYS.items() for n in ns])
def test_array_properties_are_read_only(results, owner, name):
    arr = getattr(results[owner], name)
    assert isinstance(arr, np.ndarray)
    assert not arr.flags.writeable
    if arr.size:
        with pytest.raises(ValueError, match="read-only"):
            arr.flat[0] = arr.flat[0]
    # A copy is an ordinary, writable array.
    assert arr.copy().flags.writeable


def test_every_array_property_is_listed():
    """ARRAYS above covers every property that returns an array (a new one would be
    missed otherwise)."""
    from crrt import _crrt

    owners = {"map": _crrt.GridMap, "plan": _crrt.PlanResult, "smooth": _crrt.SmoothResult,
              "track": _crrt.TrackResult, "robot": _crrt.Robot}
    stub = (__import__("pathlib").Path(crrt.__file__).parent / "_crrt.pyi").read_text()
    import ast

    tree = ast.parse(stub)
    for node in tree.body:
        if not isinstance(node, ast.ClassDef):
            continue
        owner = next((k for k, v in owners.items() if v.__name__ == node.name), None)
        if owner is None:
            continue
        for f in node.body:
            if (isinstance(f, ast.FunctionDef)
                    and any(isinstance(d, ast.Name) and d.id == "property"
                            for d in f.decorator_list)
                    and "Array" in ast.unparse(f.returns)):
                assert f.name in ARRAYS[owner], f"{node.name}.{f.name}"
