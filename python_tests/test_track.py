"""track(): shapes, kinematic consistency, CLI byte equality, progress, threads."""

from __future__ import annotations

import json
import subprocess
import warnings
from concurrent.futures import ThreadPoolExecutor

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


@pytest.fixture(scope="module")
def tracked(corridor):
    m, sm = corridor
    return crrt.track(m, sm, crrt.Robot(sections=2, body_radius=10.0), include_body=True, **FAST)


def test_shapes_and_dtypes(tracked, corridor):
    _, sm = corridor
    t = len(tracked)
    assert t == int(np.ceil(sm.length / FAST["feed_step"] - 1e-9)) + 1
    for name, shape in [("s", (t,)), ("base", (t, 3)), ("bends", (t, 2)), ("theta", (t, 2)),
                        ("phi", (t, 2)), ("tendon_lengths", (t, 2, 3)), ("tip", (t, 2)),
                        ("e_path", (t,)), ("e_tip", (t,)), ("cost", (t,))]:
        arr = getattr(tracked, name)
        assert arr.shape == shape and arr.dtype == np.float64, name
    assert tracked.collision.dtype == np.bool_ and tracked.collision.shape == (t,)
    robot = tracked.robot
    assert tracked.bodies.shape == (t, len(robot.body_d), 2)
    assert tracked.s[0] == 0.0 and tracked.s[-1] == pytest.approx(sm.length)
    summary = tracked.summary
    assert summary["steps"] == t and summary["robot_length_mm"] == robot.length
    assert summary["max_e_tip_mm"] == pytest.approx(tracked.e_tip.max())
    assert tracked.params["feed_step"] == 40.0
    assert "steps=" in repr(tracked)


def test_steps_are_kinematically_consistent(tracked):
    robot = tracked.robot
    for i in range(len(tracked)):
        base = tuple(tracked.base[i])
        body = robot.body(tracked.bends[i], base=base)
        np.testing.assert_allclose(body, tracked.bodies[i], atol=1e-9)
        np.testing.assert_allclose(body[-1], tracked.tip[i], atol=1e-9)
    np.testing.assert_allclose(robot.tendon_lengths(tracked.bends), tracked.tendon_lengths,
                               atol=1e-12)
    np.testing.assert_allclose(np.abs(tracked.bends), tracked.theta, atol=0)
    assert np.all((tracked.bends >= 0) == (tracked.phi == 0.0))
    np.testing.assert_allclose(tracked.cost, tracked.e_path + tracked.e_tip, rtol=1e-12)


def test_deterministic_and_thread_count_independent(corridor, tracked):
    m, sm = corridor
    robot = crrt.Robot(sections=2, body_radius=10.0)
    serial = crrt.track(m, sm, robot, parallel=False, timings=False, **FAST)
    again = crrt.track(m, sm, robot, timings=False, **FAST)
    doc = [json.loads(r.to_json()) for r in (serial, again)]
    assert doc[0]["params"].pop("parallel") is False and doc[1]["params"].pop("parallel")
    assert doc[0] == doc[1]
    np.testing.assert_array_equal(serial.bends, tracked.bends)


def test_samples_array_and_json_inputs(corridor, tracked):
    m, sm = corridor
    robot = crrt.Robot(sections=2, body_radius=10.0)
    a = crrt.track(m, sm.samples, robot, timings=False, **FAST)
    b = crrt.track(m, crrt.SmoothResult.from_json(sm.to_json()), robot, timings=False, **FAST)
    # A SmoothResult is followed along its exact curve, an array along its 5 mm samples:
    # for a curve within the bending limit the two agree to micro-radians.
    np.testing.assert_allclose(a.bends, tracked.bends, atol=1e-4)
    np.testing.assert_allclose(b.bends, tracked.bends, atol=1e-9)
    with pytest.raises(crrt.InputError, match="`s`.*read from JSON"):
        crrt.SmoothResult.from_json(sm.to_json()).eval(1.0)


def test_robot_and_radius_defaults(corridor):
    m, sm = corridor
    res = crrt.track(m, sm, include_body=False, feed_step=200.0, particles=5, pso_iterations=5)
    assert res.robot == crrt.Robot(body_radius=sm.radius)
    assert res.bodies is None
    res = crrt.track(m, sm, crrt.Robot(sections=2), radius=3.0, feed_step=200.0, particles=5,
                     pso_iterations=5)
    assert res.robot.body_radius == 3.0 and res.robot.sections == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(feed_step=0.0), "`feed_step`"),
        (dict(lambda_=-1.0), "`lambda`"),
        (dict(particles=0), "`pso.particles`"),
        (dict(particles=-1), "`particles`.*non-negative integer"),
        (dict(seed=-1), "`seed`"),
        (dict(radius=-1.0), "`body_radius`"),
    ],
)
def test_bad_parameters(corridor, kwargs, match):
    m, sm = corridor
    with pytest.raises(crrt.InputError, match=match):
        crrt.track(m, sm, **kwargs)


def test_bad_trajectories(corridor):
    m, _ = corridor
    with pytest.raises(crrt.InputError, match="`trajectory`.*M x 5"):
        crrt.track(m, np.zeros((4, 3)))
    with pytest.raises(crrt.InputError, match="invalid trajectory: need at least 2 samples"):
        crrt.track(m, np.zeros((1, 5)))
    with pytest.raises(crrt.InputError, match="invalid trajectory.*malformed smooth JSON"):
        crrt.SmoothResult.from_json("[]")


def test_progress_callback_and_stopping(corridor):
    m, sm = corridor
    calls = []
    res = crrt.track(m, sm, progress=lambda d, t: calls.append((d, t)) or True, **FAST)
    # Reports may be batched: (0, T) first, (T, T) last, increasing in between.
    assert calls[0] == (0, len(res)) and calls[-1] == (len(res), len(res))
    done = [d for d, _ in calls]
    assert done == sorted(done) and len(calls) >= 2
    with pytest.raises(KeyboardInterrupt):
        crrt.track(m, sm, progress=lambda d, t: d == 0, **FAST)

    def boom(done, total):
        if done > 0:
            raise RuntimeError("stop here")
        return True

    with pytest.raises(RuntimeError, match="stop here"):
        crrt.track(m, sm, progress=boom, **FAST)


def test_rayon_calls_from_threads_do_not_deadlock(corridor):
    m, sm = corridor
    robot = crrt.Robot(sections=2, body_radius=10.0)

    def run(seed):
        return crrt.track(m, sm, robot, seed=seed, timings=False, **FAST).to_json()

    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(run, [0, 1, 2, 0]))
    assert parallel == [run(s) for s in [0, 1, 2, 0]]
    assert parallel[0] == parallel[3]


def test_track_json_equals_cli(cli, tmp_path, maps_dir):
    lab = maps_dir / "lab.png"
    plan_json, smooth_json, track_json = (tmp_path / f for f in
                                          ("plan.json", "smooth.json", "track.json"))
    for args in (
        ["plan", "--map", lab, "--seed", "3", "--no-timings", "--out", plan_json],
        ["smooth", "--map", lab, "--plan", plan_json, "--out", smooth_json],
        ["track", "--map", lab, "--smooth", smooth_json, "--seed", "2", "--no-timings",
         "--feed-step", "60", "--particles", "10", "--pso-iterations", "20", "--sections", "3",
         # This fast 3-section track touches; the test is about equal bytes, not safety.
         "--allow-contact", "--out", track_json],
    ):
        proc = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    m = crrt.GridMap.from_file(lab)
    sm = crrt.SmoothResult.from_json(smooth_json.read_text())
    res = crrt.track(m, sm, crrt.Robot(sections=3, body_radius=sm.radius), seed=2,
                     timings=False, feed_step=60.0, particles=10, pso_iterations=20,
                     allow_contact=True)
    assert res.to_json().encode() == track_json.read_bytes()


def test_ctrl_c_stops_a_long_track(maps_dir):
    """SIGINT during a long track raises KeyboardInterrupt promptly in the main thread."""
    import signal
    import sys
    import textwrap

    script = textwrap.dedent(f"""
        import signal, sys, crrt
        # A shell may start background jobs with SIGINT ignored: restore Python's handler.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        m = crrt.GridMap.from_file({str(maps_dir / "lab.png")!r})
        sm = crrt.smooth(m, crrt.plan(m, seed=3))
        started = []
        def progress(done, total):
            if done > 0 and not started:
                started.append(1)
                print("started", flush=True)
            return True
        try:
            crrt.track(m, sm, feed_step=0.5, progress=progress)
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
    assert proc.returncode == 3, (out, err)
    assert out.strip() == "interrupted"


def test_patience_default_and_off(corridor):
    m, sm = corridor
    robot = crrt.Robot(sections=2, body_radius=10.0)
    params = lambda r: json.loads(r.to_json())["params"]["pso"]  # noqa: E731
    default = crrt.track(m, sm, robot, feed_step=80.0)
    full = crrt.track(m, sm, robot, feed_step=80.0, patience=0)
    assert params(default)["patience"] == 20 and params(full)["patience"] is None
    steps = len(full)
    # Without patience every step's swarm makes its 40 x 101 evaluations.
    assert full.summary["evaluations"] >= steps * 40 * 101
    assert default.summary["evaluations"] < full.summary["evaluations"]


def test_repair_clears_a_body_that_touches_an_obstacle():
    # A straight trajectory with a 10 x 10 mm block 5 mm above it, inside the 15 mm body.
    occ = np.zeros((80, 400), dtype=bool)  # 5 mm cells: 2000 x 400 mm
    occ[80 - 1 - 43 : 80 - 41, 200:202] = True  # x in [1000, 1010), y in [205, 215)
    m = crrt.GridMap(occ, resolution=5.0)
    samples = np.array([[s, 100.0 + s, 200.0, 0.0, 0.0] for s in np.arange(0.0, 1805.0, 5.0)])
    with pytest.warns(crrt.UnsafeTrackWarning, match=r"^unsafe: .* at \d+ of \d+ steps"):
        plain = crrt.track(m, samples, radius=15.0, repair=False, **FAST)
    fixed = crrt.track(m, samples, radius=15.0, **FAST)
    assert not plain.safe and plain.safety_message is not None
    assert fixed.safe and fixed.safety_message is None
    assert plain.summary["colliding_steps"] > 0
    assert fixed.summary["colliding_steps"] == 0
    assert not fixed.collision.any()
    assert fixed.summary["max_e_path_mm"] > plain.summary["max_e_path_mm"]
    # The verdict and the per-step depth agree with the summary.
    touching = int(plain.touching.sum())
    assert touching == int((plain.collision & (plain.penetration > crrt.CONTACT_TOLERANCE_MM)).sum())
    assert plain.verdict.startswith(f"NOT SAFE: {touching} of {len(plain)} steps touch (deepest ")
    assert plain.penetration.max() == pytest.approx(plain.summary["max_penetration_mm"])
    assert "NOT SAFE" in repr(plain) and repr(fixed).endswith(", safe)")
    assert fixed.verdict == "safe" and not fixed.touching.any()
    # Where each colliding step reaches deepest: a body point by the block (within the
    # radius plus half a 5 mm spacing of it), NaN on the clear steps.
    hit, where, along = plain.collision, plain.contact, plain.contact_along
    assert where.shape == (len(plain), 2) and along.shape == (len(plain),)
    assert np.isnan(where[~hit]).all() and np.isnan(along[~hit]).all()
    assert np.isfinite(where[hit]).all() and np.isfinite(along[hit]).all()
    x, y = where[hit, 0], where[hit, 1]
    assert ((x > 1000.0 - 17.5) & (x < 1010.0 + 17.5) & (abs(y - 200.0) < 1.0)).all(), where[hit]
    assert ((along[hit] >= 0.0) & (along[hit] <= 4 * (300.0 + 15.0))).all()  # the default robot
    assert "mm from the base" in plain.safety_message
    assert np.isnan(fixed.contact).all()


def test_a_body_exactly_one_radius_from_a_wall_is_safe_and_says_so():
    # A straight trajectory 15 mm below a wall along the whole map: the 15 mm body
    # touches it exactly (depth 0) once off the feeder line.
    occ = np.zeros((80, 400), dtype=bool)  # 5 mm cells: 2000 x 400 mm
    occ[80 - 1 - 43 : 80 - 43, :] = True  # y in [215, 220)
    m = crrt.GridMap(occ, resolution=5.0)
    samples = np.array([[s, 100.0 + s, 200.0, 0.0, 0.0] for s in np.arange(0.0, 1805.0, 5.0)])
    with warnings.catch_warnings():
        warnings.simplefilter("error", crrt.UnsafeTrackWarning)
        t = crrt.track(m, samples, radius=15.0, **FAST)
    flagged = int(t.collision.sum())
    assert t.safe and flagged > 0 and not t.touching.any()
    assert t.summary["colliding_steps"] == flagged
    assert float(t.penetration.max()) <= crrt.CONTACT_TOLERANCE_MM
    assert t.verdict == f"safe ({flagged} steps touching within the 0.01 mm contact tolerance)"


def test_smooth_auto_stays_within_the_bending_limit(corridor):
    m, _ = corridor
    # Two 15-degree turns 60 mm apart: the B-spline's corners are too tight, the
    # fillets (tangents of 143 tan 7.5 = 18.8 mm each) fit.
    path = [[40.0, 100.0], [300.0, 100.0], [358.0, 115.5], [658.0, 288.7]]
    spline = crrt.smooth(m, path, radius=10.0, method="bspline")
    assert len(spline.exceeds_limit) > 0 and spline.method == "bspline"
    auto = crrt.smooth(m, path, radius=10.0, method="auto")
    assert auto.method == "fillet" and len(auto.exceeds_limit) == 0
    assert auto.max_curvature <= auto.curvature_limit * (1 + 1e-9)
    # A gentle path keeps the B-spline.
    gentle = crrt.smooth(m, [[40.0, 100.0], [400.0, 100.0], [760.0, 150.0]], radius=10.0,
                         method="auto")
    assert gentle.method == "bspline" and len(gentle.exceeds_limit) == 0
