"""run(): the core pipeline as `crrt run` runs it, byte for byte; defaults shared with smooth()."""

import pickle
import subprocess
import warnings

import pytest

import crrt

FAST = dict(feed_step=40.0, particles=12, pso_iterations=25)
FAST_ARGS = ["--feed-step", "40", "--particles", "12", "--pso-iterations", "25"]


def test_run_equals_cli_run_byte_for_byte(cli, tmp_path, maps_dir):
    lab = maps_dir / "lab.png"
    out = tmp_path / "out"
    proc = subprocess.run(
        [str(cli), "run", "--map", str(lab), "--seed", "3", "--no-timings",
         "--out-dir", str(out), "--arc-length", "280", *FAST_ARGS],
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    m = crrt.GridMap.from_file(lab)
    res = crrt.run(m, seed=3, timings=False, robot=None, arc_length=280.0, **FAST)
    assert res.success and res.failure is None
    # plan.json in a run's folder leaves the tree out, as the CLI does.
    assert res.plan.to_json(timings=False, tree=False).encode() == (out / "plan.json").read_bytes()
    assert res.smooth.to_json().encode() == (out / "smooth.json").read_bytes()
    assert res.track.to_json().encode() == (out / "track.json").read_bytes()
    assert crrt.TrackResult.from_json(res.track.to_json()).to_json() == res.track.to_json()
    # Exit 0 in the CLI is a safe track in Python: no warning (pytest makes warnings
    # errors), safe everywhere.
    assert res.safe and res.track.safe and res.track.safety_message is None
    assert repr(res) == "RunResult(success=True, safe=True)"


def test_run_says_how_far_it_pushed_the_path(lab):
    # The built-in lab map's run pushes its tree path into free space: the note and
    # pushed_mm agree.
    res = crrt.run(lab, seed=3, **FAST)
    assert res.success
    assert res.pushed_mm > 0.0
    note = f"path nodes pushed up to {res.pushed_mm:.1f} mm into free space"
    assert any(note in n for n in res.notes), res.notes
    # A straight run through an empty map has room everywhere: nothing is pushed.
    empty = crrt.GridMap(__import__("numpy").zeros((400, 900), dtype=bool), resolution=1.0)
    straight = crrt.run(empty, (40, 200), (860, 200), **FAST)
    assert straight.success and straight.pushed_mm == 0.0
    assert not any("pushed up to" in n for n in straight.notes), straight.notes


def test_run_limits_follow_the_robot():
    occ = __import__("numpy").zeros((400, 900), dtype=bool)
    m = crrt.GridMap(occ, resolution=1.0)
    robot = crrt.Robot(arc_length=250.0, body_radius=10.0)
    res = crrt.run(m, (40, 200), (860, 200), robot=robot, **FAST)
    assert res.plan.params["min_turn_radius"] == pytest.approx(250.0 / robot.max_bend)
    assert res.smooth.curvature_limit == pytest.approx(robot.max_bend / 250.0)
    assert res.track.robot.arc_length == 250.0 and res.track.robot.body_radius == 10.0


def test_run_refuses_unknown_and_mistyped_options(lab):
    with pytest.raises(crrt.InputError, match="stepp"):
        crrt.run(lab, stepp=30.0)
    with pytest.raises(crrt.InputError, match="step"):
        crrt.run(lab, step="long")
    with pytest.raises(crrt.InputError, match="radius"):
        crrt.run(lab, radius=float("nan"))
    with pytest.raises(crrt.InputError, match="effort.*fast"):
        crrt.run(lab, effort="fast")


def test_the_quick_effort_is_the_clis_and_the_full_efforts_where_a_first_round_is_safe(
        cli, tmp_path, maps_dir):
    # lab.png with seed 3 is safe in its first rounds (see above), so --effort quick
    # changes nothing; Python's effort="quick" is the CLI's byte for byte.
    lab = maps_dir / "lab.png"
    out = tmp_path / "quick"
    proc = subprocess.run(
        [str(cli), "run", "--map", str(lab), "--seed", "3", "--no-timings", "--effort", "quick",
         "--out-dir", str(out), *FAST_ARGS],
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    m = crrt.GridMap.from_file(lab)
    quick = crrt.run(m, seed=3, timings=False, effort="quick", **FAST)
    full = crrt.run(m, seed=3, timings=False, **FAST)
    exhaustive = crrt.run(m, seed=3, timings=False, effort="exhaustive", **FAST)
    assert quick.safe and quick.track.to_json().encode() == (out / "track.json").read_bytes()
    assert quick.track.to_json() == full.track.to_json() == exhaustive.track.to_json()
    assert quick.notes == full.notes == exhaustive.notes
    bad = subprocess.run([str(cli), "run", "--effort", "fast", "--out-dir", str(tmp_path / "bad")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "effort" in bad.stderr and "fast" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_run_reports_a_failed_plan(lab):
    res = crrt.run(lab, max_iterations=30, margin=0.0, **FAST)
    assert not res.success and res.track is None and res.smooth is None
    assert not res.plan.success and res.failure
    with pytest.raises(crrt.NoSolutionError):
        res.raise_if_failed()


def test_smooth_defaults_to_auto(lab):
    plan = crrt.plan(lab, seed=3)
    default = crrt.smooth(lab, plan)
    auto = crrt.smooth(lab, plan, method="auto")
    assert default.to_json() == auto.to_json()
    assert default.method in ("bspline", "fillet")


def test_an_unsafe_run_warns_with_the_verdict_unless_contact_is_allowed(lab):
    # The paper's settings (no margin, the paper's robot) touch on the lab map: the CLI
    # exits 1; Python returns the track with a warning naming steps, place and depth.
    pattern = (r"^unsafe: the body reaches into its clearance \(obstacles, map border\) at "
               r"\d+ of \d+ steps.*deepest .*allow_contact=True accepts it\)$")
    with pytest.warns(crrt.UnsafeTrackWarning, match=pattern) as caught:
        res = crrt.run(lab, preset="paper", timings=False, **FAST)
    assert len(caught) == 1 and issubclass(crrt.UnsafeTrackWarning, UserWarning)
    assert res.success and res.failure is None and not res.safe
    assert res.track is not None and not res.track.safe
    assert str(caught[0].message).startswith(res.track.safety_message + "; ")
    assert repr(res) == "RunResult(success=True, safe=False)"
    assert not pickle.loads(pickle.dumps(res)).safe
    # allow_contact=True accepts it quietly, with the same track.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet = crrt.run(lab, preset="paper", timings=False, allow_contact=True, **FAST)
        again = crrt.track(lab, quiet.smooth, preset="paper", timings=False,
                           allow_contact=True, **FAST)
    assert quiet.track.to_json() == res.track.to_json()
    assert not again.safe
    with pytest.warns(crrt.UnsafeTrackWarning):
        crrt.track(lab, quiet.smooth, preset="paper", timings=False, **FAST)


def test_a_tight_start_is_named_by_run_and_by_track(cli, tmp_path):
    # The user-style sweep's case of tests/safety.rs: the start 2 mm beyond the 3 mm
    # body's radius from two walls, where the body touches. run() notes it and ends its
    # warning with it; track() of the run's curve ends its warning with the same note
    # (the CLI prints it).
    path = tmp_path / "map.png"
    proc = subprocess.run(
        [str(cli), "gen-map", "--seed", "3041", "--width", "800", "--height", "600",
         "--resolution", "0.5", "--radius", "3", "--start", "5,5", "--goal", "395,295",
         "--obstacles", "30", "--out", str(path)],
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    m = crrt.GridMap.from_file(path)
    robot = crrt.Robot(sections=5, arc_length=200.0, body_radius=3.0)
    with pytest.warns(crrt.UnsafeTrackWarning) as ran:
        res = crrt.run(m, robot=robot, seed=41, radius=3.0, timings=False)
    notes = [n for n in res.notes if "the deepest contact is" in n]
    assert len(notes) == 1 and "from the start" in notes[0], res.notes
    assert str(ran[0].message).endswith(". Note: " + notes[0])
    with pytest.warns(crrt.UnsafeTrackWarning) as caught:
        again = crrt.track(m, res.smooth, robot, seed=41, timings=False)
    assert again.to_json() == res.track.to_json()
    assert str(caught[0].message).endswith(". Note: " + notes[0])
