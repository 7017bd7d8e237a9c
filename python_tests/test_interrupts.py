"""Stopping long calls: progress callbacks stop only on an explicit False and re-raise
the callback's own exception, for track() and run()."""

from __future__ import annotations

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
