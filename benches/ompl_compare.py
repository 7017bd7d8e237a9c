#!/usr/bin/env python3
"""crrt against OMPL through OMPL's Python API (the ompl 2.0.1 bindings), same maps, one run.

This is the view through OMPL's Python bindings: OMPL's state validity checks are
Python callbacks, so its times mostly measure Python (step 4 estimates how much). For
OMPL's C++ library with a C++ validity checker on the same maps, run
``benches/ompl_native/compare.py``. crrt's continuum-RRT* here is table2's
``continuum-rrt-star`` row (crrt's defaults).

Usage (from the repository root)::

    python3 benches/ompl_compare.py                 # 20 maps, seed 0, step 30 mm, radius 10 mm
    python3 benches/ompl_compare.py --maps 50 --time-limit 20

What it does:

1. Creates its own virtual environment (default ``target/venv-ompl``) with
   ``ompl==2.0.1`` and numpy from PyPI, and re-runs itself inside it.
2. Builds ``crrt`` (``cargo build --release -p crrt-cli``) unless ``--crrt`` names a
   binary, then runs ``crrt bench table2 --threads 1 --save-maps DIR --out crrt.json
   --ompl-log crrt.log``: crrt's RRT, RRT* and continuum-RRT* on N seeded random
   1000 x 1000 maps, one thread, and every map written as a PGM with its sidecar.
3. Loads the same maps and runs OMPL's RRT, RRTstar, InformedRRTstar, RRTConnect and
   BITstar on each, with the same start, goal, body clearance and step (OMPL's
   ``range``; BITstar has none), each stopped at its first exact solution (path-length
   objective with an infinite cost threshold, or the time limit). State validity is a
   Python callback: the body disc must be inside the map and off an obstacle grid
   dilated by ``radius + sqrt(2) + 0.5`` cells, which with motion checks every 1 mm
   makes OMPL's answers conservative with respect to crrt's exact capsule test (OMPL
   sees corridors up to ~2 mm narrower on each side).
4. Counts the validity-callback calls, measures the cost of one call (C++ -> Python
   round trip plus the lookup; the least disturbed of 5 rounds on every map) against
   OMPL's C++ ``AllValidStateValidityChecker``, and estimates how much of OMPL's time
   the Python callbacks take (calls x cost of one call / time).
5. Prints a Markdown table (times to first solution, path lengths, iterations where
   OMPL exposes them, ratios against crrt's continuum-RRT* in the same run) and writes
   ``ompl_compare.json``, OMPL's own runs as ``ompl.log`` and both logs parsed by
   OMPL's ``readBenchmarkLog`` into ``benchmark.db`` (for Planner Arena).

Everything goes to ``--out-dir`` (default ``target/ompl_compare``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import socket
import statistics
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
OMPL_VERSION = "2.0.1"
PLANNERS = ["RRT", "RRTstar", "InformedRRTstar", "RRTConnect", "BITstar"]
# crrt's planners as named in table2's JSON.
CRRT = ["rrt", "rrt-star", "continuum-rrt-star"]


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--maps", type=int, default=20, help="number of random maps (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first map (default 0)")
    p.add_argument("--step", type=float, default=30.0, help="step / OMPL range in mm (30)")
    p.add_argument("--radius", type=float, default=10.0, help="body radius in mm (10)")
    p.add_argument(
        "--time-limit", type=float, default=10.0, help="OMPL seconds per run (default 10)"
    )
    p.add_argument(
        "--planners", default=",".join(PLANNERS), help="comma-separated OMPL planners"
    )
    p.add_argument("--venv", type=Path, default=REPO / "target" / "venv-ompl")
    p.add_argument("--crrt", type=Path, help="crrt binary (default: build target/release/crrt)")
    p.add_argument("--out-dir", type=Path, default=REPO / "target" / "ompl_compare")
    a = p.parse_args()
    if a.maps < 1:
        p.error("--maps must be at least 1")
    if not (a.step > 0 and math.isfinite(a.step)):
        p.error("--step must be a finite number > 0")
    if not (a.radius >= 0 and math.isfinite(a.radius)):
        p.error("--radius must be a finite number >= 0")
    unknown = set(a.planners.split(",")) - set(PLANNERS)
    if unknown:
        p.error(f"unknown planners {sorted(unknown)} (known: {', '.join(PLANNERS)})")
    return a


# --------------------------------------------------------------------------- venv


def in_venv(venv: Path) -> bool:
    return Path(sys.prefix).resolve() == venv.resolve()


def ensure_venv(venv: Path) -> None:
    """Re-executes this script inside `venv`, creating it and installing OMPL first."""
    if in_venv(venv):
        return
    py = venv / "bin" / "python"
    if not py.exists():
        print(f"creating {venv}", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", str(venv)])
    probe = (
        "import importlib.metadata as m, numpy, ompl.geometric; "
        f"assert m.version('ompl') == '{OMPL_VERSION}'"
    )
    if subprocess.run([str(py), "-c", probe], capture_output=True).returncode != 0:
        print(f"installing ompl=={OMPL_VERSION} and numpy into {venv}", file=sys.stderr)
        subprocess.check_call(
            [str(py), "-m", "pip", "install", "-q", f"ompl=={OMPL_VERSION}", "numpy"]
        )
    os.execv(str(py), [str(py), str(Path(__file__).resolve()), *sys.argv[1:]])


# --------------------------------------------------------------------------- crrt


def crrt_binary(a: argparse.Namespace) -> Path:
    if a.crrt:
        return a.crrt
    subprocess.check_call(
        ["cargo", "build", "--release", "-q", "-p", "crrt-cli", "--bin", "crrt"], cwd=REPO
    )
    return REPO / "target" / "release" / "crrt"


def run_crrt(a: argparse.Namespace, out: Path) -> dict:
    maps = out / "maps"
    maps.mkdir(parents=True, exist_ok=True)
    cmd = [
        str(crrt_binary(a)),
        "bench",
        "table2",
        "--maps",
        str(a.maps),
        "--seed",
        str(a.seed),
        "--step",
        repr(a.step),
        "--radius",
        repr(a.radius),
        "--threads",
        "1",
        "--save-maps",
        str(maps),
        "--out",
        str(out / "crrt.json"),
        "--ompl-log",
        str(out / "crrt.log"),
    ]
    print("$ " + " ".join(cmd), file=sys.stderr)
    subprocess.check_call(cmd, stdout=sys.stderr)
    return json.loads((out / "crrt.json").read_text())


# --------------------------------------------------------------------------- maps


def read_pgm(path: Path):
    """A binary PGM (P5) as an H x W uint8 array (row 0 = top of the map)."""
    import numpy as np

    data = path.read_bytes()
    m = re.match(rb"P5\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    if not m:
        raise ValueError(f"{path}: not a binary PGM")
    w, h = int(m.group(1)), int(m.group(2))
    return np.frombuffer(data, np.uint8, count=w * h, offset=m.end()).reshape(h, w)


def dilate(occ, radius: float):
    """Cells whose centre lies within `radius` cells of an occupied cell's centre."""
    import numpy as np

    h, w = occ.shape
    out = occ.copy()
    k = int(math.floor(radius))
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            if (dx or dy) and dx * dx + dy * dy <= radius * radius:
                ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
                xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
                out[yd, xd] |= occ[ys, xs]
    return np.ascontiguousarray(out)


class Checker:
    """The body disc validity test as an O(1) Python callback (`fn`), counting its
    calls in `calls[0]`."""

    def __init__(self, pgm: Path, radius: float, motion_step: float = 1.0):
        pixels = read_pgm(pgm)
        self.h, self.w = pixels.shape
        blocked = dilate(pixels < 128, radius + math.sqrt(2.0) + 0.5 * motion_step)
        self.flat = blocked.tobytes()
        self.r = radius
        self.calls = [0]
        self.fn = self.make(self.flat)

    def make(self, flat: bytes):
        """A plain function (faster to call than a method) bound to `flat`."""
        w, h, r, calls = self.w, self.h, self.r, self.calls
        hi_x, hi_y = w - r, h - r

        def valid(state) -> bool:
            calls[0] += 1
            x = state[0]
            y = state[1]
            if x < r or y < r or x > hi_x or y > hi_y:
                return False
            return not flat[(h - 1 - int(y)) * w + int(x)]

        return valid


# --------------------------------------------------------------------------- OMPL


def space(w: int, h: int):
    from ompl import base as ob

    sp = ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2)
    b.setLow(0, 0.0)
    b.setHigh(0, float(w))
    b.setLow(1, 0.0)
    b.setHigh(1, float(h))
    sp.setBounds(b)
    return sp


def plan_ompl(name: str, checker: Checker, start, goal, a: argparse.Namespace) -> dict:
    from ompl import base as ob, geometric as og

    sp = space(checker.w, checker.h)
    ss = og.SimpleSetup(sp)
    ss.setStateValidityChecker(checker.fn)
    si = ss.getSpaceInformation()
    # Motion checks every 1 mm (the resolution is a fraction of the space's extent).
    si.setStateValidityCheckingResolution(1.0 / sp.getMaximumExtent())
    s, g = sp.allocState(), sp.allocState()
    s[0], s[1] = start
    g[0], g[1] = goal
    ss.setStartAndGoalStates(s, g, 1e-3)
    obj = ob.PathLengthOptimizationObjective(si)
    obj.setCostThreshold(ob.Cost(math.inf))  # any solution satisfies: stop at the first
    ss.setOptimizationObjective(obj)
    planner = getattr(og, name)(si)
    if hasattr(planner, "setRange"):
        planner.setRange(a.step)
    ss.setPlanner(planner)
    ss.setup()
    checker.calls[0] = 0
    ptc = ob.plannerOrTerminationCondition(
        ob.timedPlannerTerminationCondition(a.time_limit),
        ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition()),
    )
    wall = time.perf_counter()
    ss.solve(ptc)
    wall = time.perf_counter() - wall
    calls = checker.calls[0]
    ok = bool(ss.haveExactSolutionPath())
    pd = ob.PlannerData(si)
    ss.getPlannerData(pd)
    path = ss.getSolutionPath() if ok else None
    return {
        "planner": name,
        "success": ok,
        "time_s": ss.getLastPlanComputationTime(),
        "wall_s": wall,
        "path_length_mm": path.length() if ok else None,
        "path_states": path.getStateCount() if ok else None,
        "graph_states": pd.numVertices(),
        "iterations": planner.numIterations() if hasattr(planner, "numIterations") else None,
        "validity_calls": calls,
        "motion_checks": si.getCheckedMotionCount(),
    }


def callback_cost(checker: Checker) -> dict:
    """Cost of one validity call made by OMPL: checkMotion over a long free motion
    with the Python checker, against OMPL's C++ all-valid checker on the same motion."""
    from ompl import base as ob, geometric as og

    def per_call(make_checker) -> tuple[float, int]:
        sp = space(checker.w, checker.h)
        ss = og.SimpleSetup(sp)
        si = ss.getSpaceInformation()
        ss.setStateValidityChecker(make_checker(si))
        si.setStateValidityCheckingResolution(1.0 / sp.getMaximumExtent())
        si.setup()
        a, b = sp.allocState(), sp.allocState()
        a[0], a[1] = checker.r + 1.0, checker.r + 1.0
        b[0], b[1] = checker.w - checker.r - 1.0, checker.h - checker.r - 1.0
        reps, n = 10, si.getStateSpace().validSegmentCount(a, b)
        best = math.inf
        for _ in range(5):  # the least disturbed of 5 rounds (other load only adds time)
            t = time.perf_counter()
            for _ in range(reps):
                si.checkMotion(a, b)
            best = min(best, (time.perf_counter() - t) / (reps * n))
        return best, reps * n

    def always_free(state) -> bool:
        return True

    free = per_call(lambda si: always_free)
    cxx = per_call(lambda si: ob.AllValidStateValidityChecker(si))
    # The real lookup on an all-free copy of the grid, so that every state of the
    # motion is looked up (a real motion stops at its first invalid state).
    real = per_call(lambda si: checker.make(bytes(len(checker.flat))))
    return {
        "python_trivial_us": free[0] * 1e6,
        "python_map_lookup_us": real[0] * 1e6,
        "cxx_all_valid_us": cxx[0] * 1e6,
        "calls_per_probe": real[1],  # per map; the minimum over maps is reported
    }


# --------------------------------------------------------------------------- output


def med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def mean(xs):
    xs = [x for x in xs if x is not None]
    return statistics.fmean(xs) if xs else None


def ratio(a, b):
    return a / b if a is not None and b else None


def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def ompl_log(runs: list[dict], a: argparse.Namespace, total: float, planners: list[str]) -> str:
    """OMPL's runs in OMPL's benchmark log format (one block per planner)."""
    from ompl import util as ou  # noqa: F401  (the version is OMPL's)

    props = [
        ("time", "REAL"),
        ("solved", "BOOLEAN"),
        ("approximate solution", "BOOLEAN"),
        ("solution length", "REAL"),
        ("solution segments", "INTEGER"),
        ("graph states", "INTEGER"),
        ("iterations", "INTEGER"),
        ("valid state calls", "INTEGER"),
        ("map seed", "INTEGER"),
    ]
    lines = [
        f"OMPL version {OMPL_VERSION}",
        "Experiment ompl_table2",
        f"Running on {socket.gethostname().split()[0] or 'UNKNOWN'}",
        f"Starting at {datetime.now(timezone.utc).strftime('%Y-%m-%dT%H:%M:%S')}",
        "<<<|",
        f"benches/ompl_compare.py: {a.maps} crrt table2 maps from seed {a.seed}, start (20, 20), goal (990, 990)",
        f"range {a.step} mm, body radius {a.radius} mm (Python disc validity, motion checks every 1 mm), stop at the first exact solution",
        "|>>>",
        f"{a.seed} is the random seed",
        f"{a.time_limit} seconds per run",
        "inf MB per run",
        f"{a.maps} runs per planner",
        f"{total} seconds spent to collect the data",
        f"{len(planners)} planners",
    ]
    for name in planners:
        mine = [r for r in runs if r["planner"] == name]
        lines += [f"geometric_{name}", f"1 common properties", f"range = {a.step}"]
        lines.append(f"{len(props)} properties for each run")
        lines += [f"{n} {t}" for n, t in props]
        lines.append(f"{len(mine)} runs")
        for r in mine:
            vals = [
                r["time_s"],
                int(r["success"]),
                0,
                r["path_length_mm"],
                None if r["path_states"] is None else r["path_states"] - 1,
                r["graph_states"],
                r["iterations"],
                r["validity_calls"],
                r["map_seed"],
            ]
            lines.append("".join(("" if v is None else str(v)) + "; " for v in vals))
        lines.append(".")
    return "\n".join(lines) + "\n"


def main() -> None:
    a = parse_args()
    ensure_venv(a.venv)
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(a.seed + 1)  # OMPL seeds every planner's RNG from this
    out = a.out_dir
    out.mkdir(parents=True, exist_ok=True)
    planners = a.planners.split(",")
    clock = time.perf_counter()
    crrt = run_crrt(a, out)
    crrt_time = time.perf_counter() - clock
    start, goal = tuple(crrt["setup"]["start"]), tuple(crrt["setup"]["goal"])
    runs = []
    clock = time.perf_counter()
    probe = None
    for i in range(a.maps):
        seed = a.seed + i
        checker = Checker(out / "maps" / f"map-{seed}.pgm", a.radius)
        # Probed on every map, keeping the least disturbed figure of each kind.
        p = callback_cost(checker)
        probe = p if probe is None else {k: min(v, p[k]) for k, v in probe.items()}
        for name in planners:
            r = plan_ompl(name, checker, start, goal, a)
            r.update(map=i, map_seed=seed)
            runs.append(r)
            print(
                f"map {i} {name}: {'ok' if r['success'] else 'FAIL'} {r['time_s'] * 1e3:.2f} ms, "
                f"{r['validity_calls']} validity calls",
                file=sys.stderr,
            )
    ompl_time = time.perf_counter() - clock

    per_call = probe["python_map_lookup_us"] * 1e-6
    crrt_runs = {(r["algorithm"], r["map"]): r for r in crrt["runs"]}
    ref = "continuum-rrt-star"
    ref_times = [crrt_runs[(ref, i)]["stats"]["time_s"] for i in range(a.maps)]
    rows = []
    for alg in CRRT:
        mine = [crrt_runs[(alg, i)] for i in range(a.maps)]
        ok = [r for r in mine if r["success"]]
        rows.append(
            {
                "name": f"crrt {alg}",
                "success_rate": len(ok) / len(mine),
                "median_time_s": med(r["stats"]["time_s"] for r in mine),
                "mean_time_s": mean(r["stats"]["time_s"] for r in mine),
                "mean_path_length_mm": mean(r["stats"]["path_length_mm"] for r in ok),
                "mean_iterations": mean(r["stats"]["iterations"] for r in mine),
                "mean_graph_states": mean(r["stats"]["tree_nodes"] for r in mine),
                "mean_validity_calls": None,
                "callback_share": None,
                "times": [r["stats"]["time_s"] for r in mine],
            }
        )
    for name in planners:
        mine = [r for r in runs if r["planner"] == name]
        ok = [r for r in mine if r["success"]]
        share = [r["validity_calls"] * per_call / r["time_s"] for r in mine if r["time_s"] > 0]
        rows.append(
            {
                "name": f"OMPL {name}",
                "success_rate": len(ok) / len(mine),
                "median_time_s": med(r["time_s"] for r in mine),
                "mean_time_s": mean(r["time_s"] for r in mine),
                "mean_path_length_mm": mean(r["path_length_mm"] for r in ok),
                "mean_iterations": mean(r["iterations"] for r in mine),
                "mean_graph_states": mean(r["graph_states"] for r in mine),
                "mean_validity_calls": mean(r["validity_calls"] for r in mine),
                "callback_share": med(share),
                "times": [r["time_s"] for r in mine],
            }
        )
    ref_row = next(r for r in rows if r["name"] == f"crrt {ref}")
    for r in rows:
        # Paired per map: this planner's time over continuum-RRT*'s on the same map.
        r["median_time_ratio_vs_continuum"] = med(
            t / c for t, c in zip(r.pop("times"), ref_times) if c > 0
        )
        r["length_ratio_vs_continuum"] = ratio(
            r["mean_path_length_mm"], ref_row["mean_path_length_mm"]
        )
        r["iterations_ratio_vs_continuum"] = ratio(
            r["mean_iterations"], ref_row["mean_iterations"]
        )
    report = {
        "setup": {
            "maps": a.maps,
            "seed": a.seed,
            "step_mm": a.step,
            "radius_mm": a.radius,
            "time_limit_s": a.time_limit,
            "ompl_version": OMPL_VERSION,
            "python": platform.python_version(),
            "machine": platform.platform(),
            "date": datetime.now(timezone.utc).strftime("%Y-%m-%d"),
            "crrt_command_wall_s": crrt_time,
            "ompl_wall_s": ompl_time,
        },
        "callback_cost": probe,
        "rows": rows,
        "ompl_runs": runs,
    }
    (out / "ompl_compare.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "ompl.log").write_text(ompl_log(runs, a, ompl_time, planners))
    try:
        from ompl.tools import readBenchmarkLog

        db = out / "benchmark.db"
        db.unlink(missing_ok=True)
        readBenchmarkLog(str(db), [str(out / "crrt.log"), str(out / "ompl.log")], False)
        report["setup"]["benchmark_db"] = str(db)
    except Exception as e:  # the comparison stands without the database
        print(f"warning: OMPL's readBenchmarkLog failed: {e}", file=sys.stderr)

    print(
        f"\n{a.maps} maps (seeds {a.seed}..{a.seed + a.maps - 1}), step {a.step} mm, "
        f"radius {a.radius} mm, OMPL {OMPL_VERSION}, one thread each, time to first solution\n"
    )
    print(
        "| planner | success | median time (ms) | mean time (ms) | time / continuum-RRT* "
        "(median per map) | mean length (mm) | length / continuum | mean iterations | "
        "mean graph states | mean validity calls | Python callback share |"
    )
    print("|" + "---|" * 11)
    for r in rows:
        print(
            f"| {r['name']} | {r['success_rate'] * 100:.0f} % | {fmt(r['median_time_s'] and r['median_time_s'] * 1e3)} "
            f"| {fmt(r['mean_time_s'] and r['mean_time_s'] * 1e3)} | {fmt(r['median_time_ratio_vs_continuum'], '.1f')} "
            f"| {fmt(r['mean_path_length_mm'], '.1f')} | {fmt(r['length_ratio_vs_continuum'])} "
            f"| {fmt(r['mean_iterations'], '.0f')} | {fmt(r['mean_graph_states'], '.0f')} "
            f"| {fmt(r['mean_validity_calls'], '.0f')} | {fmt(r['callback_share'] and r['callback_share'] * 100, '.0f')}{'' if r['callback_share'] is None else ' %'} |"
        )
    print(
        f"\nOne validity call made by OMPL: {probe['python_map_lookup_us']:.3f} us with the map "
        f"lookup, {probe['python_trivial_us']:.3f} us for a Python `return True`, "
        f"{probe['cxx_all_valid_us']:.4f} us for OMPL's C++ AllValidStateValidityChecker "
        f"(checkMotion over {probe['calls_per_probe']} states)."
    )
    print(f"-> {out / 'ompl_compare.json'}, {out / 'ompl.log'}, {out / 'crrt.log'}, {out / 'benchmark.db'}")


if __name__ == "__main__":
    main()
