"""Stopping long calls: progress callbacks (stop only on an explicit False, re-raise the
callback's own exception), for track() and run(); Ctrl-C during plan()."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import crrt

FAST = dict(feed_step=40.0, particles=12, pso_iterations=25)


@pytest.fixture(scope="module")
def corridor():
    """A free 800 x 300 mm map and a gentle S-shaped trajectory through it."""
    m = crrt.GridMap(np.zeros((60, 160), dtype=bool), resolution=5.0)
    sm = crrt.smooth(m, [[40.0, 150.0], [400.0, 100.0], [760.0, 150.0]], radius=10.0)
    return m, sm


def _run(m, **kwargs):
    return crrt.run(m, (40.0, 150.0), (760.0, 150.0), radius=10.0, margin=0.0, **FAST,
                    **kwargs)


def test_track_progress_returning_none_goes_on(corridor):
    m, sm = corridor
    calls = []
    res = crrt.track(m, sm, progress=lambda d, t: calls.append((d, t)), **FAST)
    assert calls[-1] == (len(res), len(res))
    expected = crrt.track(m, sm, **FAST)
    np.testing.assert_array_equal(res.bends, expected.bends)


def test_track_progress_stops_only_on_false(corridor):
    m, sm = corridor
    for value in (0, "", [], np.bool_(True), 1):
        crrt.track(m, sm, progress=lambda d, t, v=value: v, **FAST)
    with pytest.raises(KeyboardInterrupt):
        crrt.track(m, sm, progress=lambda d, t: False, **FAST)


def test_track_reraises_the_callbacks_own_exception(corridor):
    m, sm = corridor
    raised = RuntimeError("stop here")

    def boom(done, total):
        if done > 0:
            raise raised
        return True

    with pytest.raises(RuntimeError) as e:
        crrt.track(m, sm, progress=boom, **FAST)
    assert e.value is raised
    # An Exception, so `except Exception` catches it (KeyboardInterrupt is not one).
    assert isinstance(e.value, Exception)


def test_run_progress_none_false_and_exceptions(corridor):
    m, _ = corridor
    calls = []
    res = _run(m, progress=lambda d, t: calls.append((d, t)))
    assert res.success and calls[-1] == (len(res.track), len(res.track))
    with pytest.raises(KeyboardInterrupt):
        _run(m, progress=lambda d, t: d == 0)
    raised = ValueError("the caller's own error")

    def boom(done, total):
        raise raised

    with pytest.raises(ValueError) as e:
        _run(m, progress=boom)
    assert e.value is raised and not isinstance(e.value, crrt.CrrtError)


def _sigint_during(call: str, maps_dir) -> subprocess.CompletedProcess:
    """Runs `call` (Python source using `m`, the lab map) in a subprocess, sends SIGINT
    once it has started, and returns the outcome."""
    script = textwrap.dedent(f"""
        import signal, sys, crrt
        # A shell may start background jobs with SIGINT ignored: restore Python's handler.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        m = crrt.GridMap.from_file({str(maps_dir / "lab.png")!r})
        try:
            print("started", flush=True)
            {call}
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        print("finished", flush=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


# 100 million refinement iterations take hours: only an interrupt ends these calls
# within the guard timeout.
LONG = "refine_iterations=100_000_000"


def test_ctrl_c_stops_a_long_plan(maps_dir):
    proc = _sigint_during(f"crrt.plan(m, seed=3, {LONG})", maps_dir)
    assert proc.returncode == 3, (proc.stdout, proc.stderr)
    assert proc.stdout.strip() == "interrupted"


def test_ctrl_c_stops_run_while_it_plans(maps_dir):
    """crrt.run's planning stage polls the same cancel hook as crrt.plan."""
    proc = _sigint_during(f"crrt.run(m, seed=3, {LONG})", maps_dir)
    assert proc.returncode == 3, (proc.stdout, proc.stderr)
    assert proc.stdout.strip() == "interrupted"


def test_run_names_its_stages_and_reraises_the_stage_callbacks_error(corridor):
    m, _ = corridor
    names = []
    res = _run(m, stage=names.append)
    # A free corridor: safe on the first round, so no reshaping.
    assert res.success and res.safe
    assert names[0] == "plan" and names[-1] == "track" and "smooth" in names
    assert set(names) <= {"plan", "smooth", "track"}, names
    assert names.index("plan") < names.index("smooth") < names.index("track")
    raised = RuntimeError("the stage callback's own error")

    def boom(name):
        if name == "smooth":
            raise raised

    seen = []
    with pytest.raises(RuntimeError) as e:
        _run(m, stage=boom, progress=lambda d, t: seen.append(d))
    # Raised as smoothing began: the run stopped before tracking reported a step.
    assert e.value is raised and seen == []
