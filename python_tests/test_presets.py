"""``preset=`` on crrt.plan, crrt.smooth, crrt.track and crrt.run means what the CLI's
``--preset`` means (explicit keywords override it; a bad name is an InputError); the
results' ``stats``/``params``/``summary`` are read-only mappings; the tracking body
default is the core's, one for the CLI and Python."""

from __future__ import annotations

import json
import subprocess
from types import MappingProxyType

import pytest

import crrt

FAST = dict(feed_step=40.0, particles=8, pso_iterations=10)


def cli_doc(cli, tmp_path, *args):
    out = tmp_path / "cli.json"
    proc = subprocess.run([str(cli), *args, "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode in (0, 1), proc.stderr
    return out.read_text()


def test_plan_preset_is_the_clis(cli, tmp_path, maps_dir, lab):
    text = cli_doc(cli, tmp_path, "plan", "--map", str(maps_dir / "lab.png"), "--no-timings",
                   "--preset", "paper")
    paper = crrt.plan(lab, preset="paper")
    assert paper.to_json(timings=False) == text
    p = paper.params
    assert (p["turn_constraint"], p["node_scan"], p["goal_bias"], p["uniform_mix"]) == (
        "angle", "forward", 0.0, 0.0)
    # An explicit keyword overrides the preset, as a flag does.
    text = cli_doc(cli, tmp_path, "plan", "--map", str(maps_dir / "lab.png"), "--no-timings",
                   "--preset", "paper", "--turn-constraint", "curvature")
    mixed = crrt.plan(lab, preset="paper", turn_constraint="curvature")
    assert mixed.to_json(timings=False) == text
    assert (mixed.params["turn_constraint"], mixed.params["node_scan"]) == ("curvature", "forward")
    # "defaults" and no preset are crrt's defaults.
    assert crrt.plan(lab, preset="defaults").to_json(timings=False) == crrt.plan(lab).to_json(
        timings=False)


def test_smooth_and_track_presets_are_the_clis(cli, tmp_path, maps_dir, lab):
    lab_png = str(maps_dir / "lab.png")
    plan = crrt.plan(lab, preset="paper")
    plan_path = tmp_path / "plan.json"
    plan_path.write_text(plan.to_json(timings=False))
    text = cli_doc(cli, tmp_path, "smooth", "--map", lab_png, "--plan", str(plan_path),
                   "--preset", "paper")
    smoothed = crrt.smooth(lab, plan, preset="paper")
    assert smoothed.to_json() == text
    assert smoothed.method == "bspline" and set(json.loads(text)["m"]) == {17.0}
    assert crrt.smooth(lab, plan, preset="paper", method="auto").to_json() != text
    smooth_path = tmp_path / "smooth.json"
    smooth_path.write_text(text)
    args = ["--feed-step", "40", "--particles", "8", "--pso-iterations", "10"]
    text = cli_doc(cli, tmp_path, "track", "--map", lab_png, "--smooth", str(smooth_path),
                   "--no-timings", "--allow-contact", "--preset", "paper", *args)
    tracked = crrt.track(lab, smoothed, preset="paper", timings=False, allow_contact=True,
                         **FAST)
    assert tracked.to_json() == text
    p = tracked.params
    assert not (p["warm_start"] or p["refine"] or p["repair"]) and p["pso"]["patience"] is None
    assert tracked.summary["robot_length_mm"] == 1333.0
    # Explicit keywords win over the preset.
    warm = crrt.track(lab, smoothed, preset="paper", warm_start=True, timings=False,
                      allow_contact=True, **FAST)
    assert warm.params["warm_start"] and not warm.params["refine"]


def test_run_preset_is_the_clis(cli, tmp_path, maps_dir, lab):
    out = tmp_path / "out"
    proc = subprocess.run(
        [str(cli), "run", "--map", str(maps_dir / "lab.png"), "--out-dir", str(out),
         "--no-timings", "--preset", "paper", "--feed-step", "40", "--particles", "8",
         "--pso-iterations", "10"], capture_output=True, text=True)
    # The paper's settings touch here: the CLI exits 1, Python warns with its verdict.
    assert proc.returncode == 1, proc.stderr
    with pytest.warns(crrt.UnsafeTrackWarning) as caught:
        res = crrt.run(lab, preset="paper", timings=False, **FAST)
    verdict = str(caught[0].message).split("; the track is returned")[0]
    assert verdict.startswith("unsafe: ") and verdict in proc.stderr
    assert res.track is not None and res.track.safety_message == verdict
    assert res.success and not res.safe and not res.track.safe
    assert res.plan.to_json(timings=False, tree=False) == (out / "plan.json").read_text()
    assert res.smooth is not None and res.track is not None
    assert res.smooth.to_json() == (out / "smooth.json").read_text()
    assert res.track.to_json() == (out / "track.json").read_text()
    assert res.plan.params["turn_constraint"] == "angle"
    assert json.loads(res.plan.to_json())["planning_clearance"]["margin_mm"] == 0.0
    # With robot= the robot is that one; the preset still sets the other stages.
    mine = crrt.run(lab, robot=crrt.Robot(), preset="paper", timings=False,
                    allow_contact=True, **FAST)
    assert mine.plan.params["turn_constraint"] == "angle"
    assert mine.track is not None and mine.track.summary["robot_length_mm"] == 1260.0


@pytest.mark.parametrize("stage", ["plan", "smooth", "track", "run"])
def test_a_bad_preset_name_is_an_input_error(lab, stage):
    plan = crrt.plan(lab)
    calls = {
        "plan": lambda: crrt.plan(lab, preset="papers"),
        "smooth": lambda: crrt.smooth(lab, plan, preset="papers"),
        "track": lambda: crrt.track(lab, crrt.smooth(lab, plan), preset="papers", **FAST),
        "run": lambda: crrt.run(lab, preset="papers", **FAST),
    }
    with pytest.raises(crrt.InputError, match=r"preset.*papers.*defaults or paper"):
        calls[stage]()
    if stage == "run":
        with pytest.raises(crrt.InputError, match="preset"):
            crrt.run(lab, preset=1)


def test_result_dicts_are_read_only_mappings(lab):
    plan = crrt.plan(lab)
    tracked = crrt.track(lab, crrt.smooth(lab, plan), timings=False, allow_contact=True,
                         **FAST)
    views = [plan.stats, plan.params, tracked.summary, tracked.params, tracked.params["pso"]]
    for view in views:
        assert isinstance(view, MappingProxyType)
        key = next(iter(view))
        with pytest.raises(TypeError):
            view[key] = 0  # type: ignore[index]
        with pytest.raises(TypeError):
            del view[key]  # type: ignore[attr-defined]
    # The values are the documents', and dict() is an editable copy.
    assert dict(plan.stats) == json.loads(plan.to_json())["stats"]
    copy = dict(tracked.summary)
    copy["safe"] = "edited"
    assert tracked.summary["safe"] != "edited"


def test_the_body_default_is_the_cores_in_track_and_run(lab):
    smoothed = crrt.smooth(lab, crrt.plan(lab))
    fast = dict(FAST, allow_contact=True)  # these fast tracks touch; the test is the default
    assert crrt.track(lab, smoothed, **fast).bodies is None
    assert crrt.track(lab, smoothed, include_body=True, **fast).bodies is not None
    assert crrt.track(lab, smoothed, include_body=None, **fast).params["include_body"] is False
    run = crrt.run(lab, **FAST)
    assert run.track is not None and run.track.bodies is None
    run = crrt.run(lab, include_body=True, **FAST)
    assert run.track is not None and run.track.bodies is not None


def test_run_records_the_planning_clearance_beside_the_body_radius(lab):
    res = crrt.run(lab, timings=False, **FAST)
    assert res.smooth is not None
    for doc in (res.plan, res.smooth):
        assert doc.radius == 15.0
        c = doc.planning_clearance
        assert isinstance(c, MappingProxyType)
        assert c["margin_mm"] == 10.0 and c["max_extra_mm"] >= 10.0
        assert dict(c) == json.loads(doc.to_json() if doc is res.smooth else
                                     res.plan.to_json())["planning_clearance"]
    plan = crrt.plan(lab)
    assert plan.planning_clearance is None
    assert crrt.smooth(lab, plan).planning_clearance is None
    # It survives the JSON round trip (and so pickling).
    again = crrt.PlanResult.from_json(res.plan.to_json())
    assert again.planning_clearance == res.plan.planning_clearance
