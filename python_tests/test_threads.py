"""Calls from several Python threads at once work and equal serial calls (the GIL is
released during the heavy work, and nothing deadlocks)."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import crrt


def test_parallel_plans_equal_serial_plans(maps_dir):
    # A fresh map: the first calls race to build the shared collision index.
    m = crrt.GridMap.from_file(maps_dir / "paper.png")
    jobs = [(seed, alg) for seed in range(4) for alg in ("continuum-rrt-star", "rrt")]

    def run(job):
        seed, alg = job
        return crrt.plan(m, seed=seed, algorithm=alg).to_json(timings=False)

    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(run, jobs))
    serial = [run(j) for j in jobs]
    assert parallel == serial


def test_parallel_smooth_and_kinematics(lab):
    plans = [crrt.plan(lab, seed=s) for s in range(3)]
    robot = crrt.Robot()
    bends = np.random.default_rng(0).uniform(-1, 1, size=(200, 4))

    def run(i):
        sm = crrt.smooth(lab, plans[i % 3])
        return sm.to_json(), robot.body(bends).tobytes()

    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(run, range(8)))
    assert parallel == [run(i) for i in range(8)]


def test_the_gil_is_released_while_planning():
    """Another Python thread runs while a long plan (an unreachable goal with the map
    checks off: every one of its iterations runs) is in progress: if the GIL were held,
    the main thread could not get past `started.wait()` before the plan had finished."""
    occ = np.zeros((1000, 1000), dtype=bool)
    occ[400:600, 400] = occ[400:600, 600] = occ[400, 400:601] = occ[600, 400:601] = True
    m = crrt.GridMap(occ)
    m.is_free(1.0, 1.0)  # build the collision index first
    started, done = threading.Event(), threading.Event()
    out = []

    def plan():
        started.set()
        out.append(crrt.plan(m, (100.0, 100.0), (500.0, 500.0), radius=1.0,
                             algorithm="rrt-star", max_iterations=20000,
                             fallback_after=0))
        done.set()

    t = threading.Thread(target=plan)
    t.start()
    started.wait()
    total = sum(i * i for i in range(2000))  # a little pure-Python work, needs the GIL
    still_planning = not done.is_set()
    t.join()
    assert total > 0 and still_planning
    assert not out[0].success
