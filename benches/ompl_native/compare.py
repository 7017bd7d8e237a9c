#!/usr/bin/env python3
"""crrt against OMPL's C++ library (native, no Python in the loop), same maps, same run.

Usage (from the repository root; Python 3.9+ standard library only)::

    python3 benches/ompl_native/compare.py                  # 50 maps, 5 repeats, 1 s anytime
    python3 benches/ompl_native/compare.py --maps 10 --repeats 3 --anytime 0

What it does:

1. Builds the harness (``benches/ompl_native/build.sh``: g++ and pkg-config against the
   system's OMPL, e.g. Debian's ``libompl-dev``, OMPL 1.5.x). Without OMPL it prints why
   and exits 0: nothing else in the repository needs OMPL, and CI never runs this.
2. Builds ``crrt`` (``cargo build --release -p crrt-cli``) unless ``--crrt`` names a
   binary. Map by map (so that both sides of a per-map ratio run back to back, under
   the same load), runs ``crrt bench timing --maps 1``: continuum-RRT* on N seeded random
   1000 x 1000 maps (table2's maps), one thread, ``--repeats`` plans per map for each
   variant (``defaults``: crrt's defaults, the curvature test; ``angle``: defaults with
   the paper's angle test; ``paper``: the paper preset; ``refine-5ms``: defaults with
   5 ms of refinement), writing every map as a PGM.
3. Runs the harness on that map: OMPL's RRT, RRTstar, InformedRRTstar, BITstar and
   RRTConnect, ``--repeats`` runs each to the first exact solution (path-length
   objective with an infinite cost threshold; 10 s limit), then RRTstar,
   InformedRRTstar and BITstar for ``--anytime`` seconds of the planner thread's CPU
   time each (threshold 0) for their best path (CPU time, so that a loaded machine does
   not shorten OMPL's budget; crrt's refinement budget is wall-clock, which favours
   OMPL when the machine is loaded). Same start (20, 20), goal (990, 990), body radius (the disc against the
   grid, map border a wall; see harness.cpp), ``range`` = step (BITstar has none),
   motion checks every 1 mm, OMPL's defaults otherwise (goal bias 0.05).
4. Per map: median time over the repeats and mean length, for every planner and
   variant; ratios per map (OMPL / crrt), summarised by their median over maps. Writes
   ``compare.json`` (every run, every per-map ratio, the race goals) and
   ``compare.log`` (all runs in OMPL's benchmark log format, for
   ``ompl_benchmark_statistics.py`` and Planner Arena), and prints Markdown tables.

Both sides time the planner only: crrt's ``PlanStats::time_s`` (search and node
optimisation, map generation and indexing excluded); OMPL from ``planner->setup()`` to
the return of ``solve()`` (map loading, the distance transform and the
SpaceInformation set-up excluded). The load average is recorded before and after each
phase: on a shared machine every time is an upper bound.

Everything goes to ``--out-dir`` (default ``target/ompl_native``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
PLANNERS = ["RRT", "RRTstar", "InformedRRTstar", "BITstar", "RRTConnect"]
ANYTIME = ["RRTstar", "InformedRRTstar", "BITstar"]
START, GOAL = (20.0, 20.0), (990.0, 990.0)
SKIP = 3  # build.sh's exit status when OMPL or a compiler is missing


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--maps", type=int, default=50, help="number of random maps (50)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first map (0)")
    p.add_argument("--repeats", type=int, default=5, help="runs per map and planner (5)")
    p.add_argument("--step", type=float, default=30.0, help="step / OMPL range in mm (30)")
    p.add_argument("--radius", type=float, default=10.0, help="body radius in mm (10)")
    p.add_argument("--refine-ms", type=float, default=5.0, help="crrt refinement budget (5)")
    p.add_argument(
        "--anytime", type=float, default=1.0, help="OMPL anytime seconds per run (1; 0: skip)"
    )
    p.add_argument("--crrt", type=Path, help="crrt binary (default: build target/release/crrt)")
    p.add_argument("--out-dir", type=Path, default=REPO / "target" / "ompl_native")
    p.add_argument(
        "--summarise-only", action="store_true",
        help="run nothing: summarise the per-map files of an earlier run in --out-dir/runs",
    )
    a = p.parse_args()
    if a.maps < 1 or a.repeats < 1:
        p.error("--maps and --repeats must be at least 1")
    if not (a.step > 0 and a.radius >= 0 and a.refine_ms > 0 and a.anytime >= 0):
        p.error("--step and --refine-ms must be > 0, --radius and --anytime >= 0")
    return a


def load() -> float:
    return os.getloadavg()[0]


def build_harness(out_dir: Path) -> Path | None:
    exe = out_dir / "harness"
    r = subprocess.run(["bash", str(HERE / "build.sh"), str(exe)])
    if r.returncode == SKIP:
        return None
    if r.returncode != 0:
        sys.exit(f"compare.py: building the harness failed (exit {r.returncode})")
    return exe


def crrt_binary(a: argparse.Namespace) -> Path:
    if a.crrt:
        return a.crrt
    subprocess.check_call(["cargo", "build", "--release", "-q", "-p", "crrt-cli"], cwd=REPO)
    return REPO / "target" / "release" / "crrt"


def med(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.median(xs) if xs else None


def avg(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.fmean(xs) if xs else None


def ratio(a, b):
    return a / b if a is not None and b not in (None, 0) else None


def fmt(x, spec=".2f", none="–"):
    return none if x is None else format(x, spec)


# --------------------------------------------------------------------------- runs


def run_crrt(a, crrt: Path, maps_dir: Path, out: Path, seed: int, maps: int) -> dict:
    cmd = [
        str(crrt), "bench", "timing", "--maps", str(maps), "--seed", str(seed),
        "--repeats", str(a.repeats), "--step", str(a.step), "--radius", str(a.radius),
        "--refine-ms", f"{a.refine_ms:g}", "--save-maps", str(maps_dir), "--out", str(out),
    ]
    subprocess.check_call(cmd, stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())


def run_harness(a, exe: Path, pgm: Path, seed: int, out: Path, first: bool) -> dict:
    cmd = [
        str(exe), "--map", str(pgm), "--start", "%g,%g" % START, "--goal", "%g,%g" % GOAL,
        "--radius", str(a.radius), "--range", str(a.step), "--motion-res", "1",
        "--repeats", str(a.repeats), "--seed", str(seed), "--out", str(out),
    ]
    if first:
        cmd += ["--planners", ",".join(PLANNERS), "--anytime", "0"]
    else:
        cmd += ["--planners", "", "--anytime-planners", ",".join(ANYTIME),
                "--anytime", str(a.anytime)]
    subprocess.check_call(cmd)
    return json.loads(out.read_text())


# --------------------------------------------------------------------------- summary


def summarise(a, crrt: dict, native: dict[int, list]) -> dict:
    variants = [name for name, _ in crrt["variants"]]
    refine = f"refine-{a.refine_ms:g}ms"
    per_map = []
    for i in range(a.maps):
        m = {"map": i, "map_seed": a.seed + i, "crrt": {}, "ompl_first": {}, "ompl_anytime": {}}
        for v in variants:
            rs = [r for r in crrt["runs"] if r["map"] == i and r["variant"] == v]
            ok = [r for r in rs if r["success"]]
            m["crrt"][v] = {
                "success": len(ok) / len(rs),
                "median_time_s": med(r["time_s"] for r in rs),
                "mean_length_mm": avg(r["path_length_mm"] for r in ok),
            }
        for p in PLANNERS:
            rs = [r for r in native[i] if r["planner"] == p and r["mode"] == "first"]
            ok = [r for r in rs if r["exact"]]
            m["ompl_first"][p] = {
                "success": len(ok) / len(rs) if rs else 0.0,
                "median_time_s": med(r["time_s"] for r in rs),
                "median_cpu_time_s": med(r["cpu_time_s"] for r in rs),
                "mean_length_mm": avg(r["length"] for r in ok),
                "mean_simplified_length_mm": avg(r["simplified_length"] for r in ok),
                "mean_graph_states": avg(r["graph_states"] for r in rs),
            }
        for p in ANYTIME:
            rs = [r for r in native[i] if r["planner"] == p and r["mode"] == "anytime"]
            ok = [r for r in rs if r["exact"]]
            m["ompl_anytime"][p] = {"mean_length_mm": avg(r["length"] for r in ok)}
        per_map.append(m)

    def crrt_t(m, v):
        return m["crrt"][v]["median_time_s"]

    def crrt_l(m, v):
        return m["crrt"][v]["mean_length_mm"]

    rows = []
    for p in PLANNERS:
        firsts = [r for i in range(a.maps) for r in native[i] if r["planner"] == p and r["mode"] == "first"]
        row = {
            "planner": p,
            "success": sum(r["exact"] for r in firsts) / max(1, len(firsts)),
            "median_time_s": med(r["time_s"] for r in firsts),
            "median_cpu_time_s": med(r["cpu_time_s"] for r in firsts),
            "mean_length_mm": avg(r["length"] for r in firsts if r["exact"]),
            "mean_simplified_length_mm": avg(r["simplified_length"] for r in firsts if r["exact"]),
        }
        for v in ("defaults", "angle", "paper"):
            # OMPL's thread CPU time against crrt's wall-clock time: on a loaded machine
            # the scheduler stretches OMPL's longer runs' wall-clock time far more than
            # crrt's sub-millisecond ones, and crrt's wall-clock time is at least its CPU
            # time, so this ratio is the one that does not favour crrt.
            tc = [ratio(m["ompl_first"][p]["median_cpu_time_s"], crrt_t(m, v)) for m in per_map]
            row[f"cpu_time_ratio_vs_{v}"] = med(tc)
            tr = [ratio(m["ompl_first"][p]["median_time_s"], crrt_t(m, v)) for m in per_map]
            lr = [ratio(m["ompl_first"][p]["mean_length_mm"], crrt_l(m, v)) for m in per_map]
            row[f"time_ratio_vs_{v}"] = med(tr)
            row[f"length_ratio_vs_{v}"] = med(lr)
        rows.append(row)
    crrt_rows = []
    for v in variants:
        rs = [r for r in crrt["runs"] if r["variant"] == v]
        crrt_rows.append({
            "variant": v,
            "success": sum(r["success"] for r in rs) / len(rs),
            "median_time_s": med(r["time_s"] for r in rs),
            "mean_length_mm": avg(r["path_length_mm"] for r in rs if r["success"]),
            "mean_iterations": avg(r["iterations"] for r in rs),
        })
    anytime_rows = []
    for p in ANYTIME:
        best = [m["ompl_anytime"][p]["mean_length_mm"] for m in per_map]
        anytime_rows.append({
            "planner": p,
            "seconds": a.anytime,
            "mean_best_length_mm": avg(best),
            # crrt with refinement against OMPL's best: < 1 means crrt is shorter.
            f"crrt_{refine}_ratio_median": med(ratio(crrt_l(m, refine), b) for m, b in zip(per_map, best)),
            f"crrt_{refine}_ratio_max": max((x for x in (ratio(crrt_l(m, refine), b) for m, b in zip(per_map, best)) if x), default=None),
            "crrt_defaults_ratio_median": med(ratio(crrt_l(m, "defaults"), b) for m, b in zip(per_map, best)),
        })
    bit = next(r for r in rows if r["planner"] == "BITstar")
    rrtstar = next(r for r in rows if r["planner"] == "RRTstar")
    defaults_len = next(r for r in crrt_rows if r["variant"] == "defaults")["mean_length_mm"]
    goals = {
        "faster_than_bitstar": {
            "measured": {"cpu": bit["cpu_time_ratio_vs_defaults"], "wall": bit["time_ratio_vs_defaults"]},
            "target": ">= 1 (per-map median of BITstar's CPU time / continuum-RRT* defaults' wall-clock time)",
            "met": bit["cpu_time_ratio_vs_defaults"] is not None and bit["cpu_time_ratio_vs_defaults"] >= 1,
        },
        "paths_no_longer_than_bitstar": {
            "measured": {"crrt_mean_mm": defaults_len, "bitstar_mean_mm": bit["mean_length_mm"],
                         "per_map_median_ratio": bit["length_ratio_vs_defaults"]},
            "target": "continuum-RRT* (defaults) mean length <= BITstar's first-solution mean length",
            "met": defaults_len is not None and bit["mean_length_mm"] is not None
            and defaults_len <= bit["mean_length_mm"],
        },
        "10x_faster_than_rrtstar": {
            "measured": {"cpu": rrtstar["cpu_time_ratio_vs_defaults"], "wall": rrtstar["time_ratio_vs_defaults"]},
            "target": ">= 10 (per-map median of RRTstar's CPU time / continuum-RRT* defaults' wall-clock time)",
            "met": rrtstar["cpu_time_ratio_vs_defaults"] is not None and rrtstar["cpu_time_ratio_vs_defaults"] >= 10,
        },
    }
    if a.anytime > 0:
        any_rrt = next(r for r in anytime_rows if r["planner"] == "RRTstar")
        x = any_rrt[f"crrt_{refine}_ratio_median"]
        goals["anytime_within_2pct_of_rrtstar_1s"] = {
            "measured": {"per_map_median": x, "per_map_max": any_rrt[f"crrt_{refine}_ratio_max"]},
            "target": f"<= 1.02 (per-map median of crrt {refine} length / RRTstar best after {a.anytime:g} s)",
            "met": x is not None and x <= 1.02,
        }
    return {"per_map": per_map, "ompl_first": rows, "crrt": crrt_rows,
            "ompl_anytime": anytime_rows, "goals": goals}


def print_tables(a, s: dict, loads: dict) -> None:
    print(f"\n{a.maps} maps (seeds {a.seed}..{a.seed + a.maps - 1}), {a.repeats} repeats, "
          f"step {a.step:g} mm, body radius {a.radius:g} mm; load average {loads}\n")
    print("| crrt continuum-RRT* | success | median time | mean length (mm) | mean iterations |")
    print("|---|---|---|---|---|")
    for r in s["crrt"]:
        print(f"| {r['variant']} | {r['success']:.0%} | {fmt(r['median_time_s'] and r['median_time_s'] * 1e3, '.3f')} ms "
              f"| {fmt(r['mean_length_mm'], '.1f')} | {fmt(r['mean_iterations'], '.0f')} |")
    print("\n| OMPL (native) | success | median time (CPU) | ÷ defaults, CPU (wall) | ÷ angle, CPU (wall) "
          "| mean length (mm) | length ÷ defaults | ÷ angle | simplified length (mm) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in s["ompl_first"]:
        print(f"| {r['planner']} | {r['success']:.0%} | {fmt(r['median_time_s'] and r['median_time_s'] * 1e3, '.3f')} ms "
              f"({fmt(r['median_cpu_time_s'] and r['median_cpu_time_s'] * 1e3, '.3f')}) "
              f"| {fmt(r['cpu_time_ratio_vs_defaults'])} ({fmt(r['time_ratio_vs_defaults'])}) "
              f"| {fmt(r['cpu_time_ratio_vs_angle'])} ({fmt(r['time_ratio_vs_angle'])}) "
              f"| {fmt(r['mean_length_mm'], '.1f')} | {fmt(r['length_ratio_vs_defaults'], '.3f')} "
              f"| {fmt(r['length_ratio_vs_angle'], '.3f')} | {fmt(r['mean_simplified_length_mm'], '.1f')} |")
    if s["ompl_anytime"] and a.anytime > 0:
        refine = f"refine-{a.refine_ms:g}ms"
        print(f"\n| OMPL best after {a.anytime:g} s | mean length (mm) | crrt {refine} ÷ it (median, max) "
              "| crrt defaults ÷ it (median) |")
        print("|---|---|---|---|")
        for r in s["ompl_anytime"]:
            print(f"| {r['planner']} | {fmt(r['mean_best_length_mm'], '.1f')} "
                  f"| {fmt(r[f'crrt_{refine}_ratio_median'], '.3f')}, {fmt(r[f'crrt_{refine}_ratio_max'], '.3f')} "
                  f"| {fmt(r['crrt_defaults_ratio_median'], '.3f')} |")
    print("\nrace goals:")
    for k, g in s["goals"].items():
        print(f"  {k}: {'MET' if g['met'] else 'NOT MET'}  measured {g['measured']}  target {g['target']}")


# --------------------------------------------------------------------------- OMPL log


def ompl_log(a, crrt: dict, native: dict[int, list], started: str, total: float, version: str) -> str:
    """All runs in OMPL's benchmark log format (doc/markdown/benchmark.md)."""

    def real(x):
        if x is None or (isinstance(x, float) and math.isnan(x)):
            return ""
        return "inf" if x == math.inf else repr(float(x))

    props = [("time", "REAL"), ("solved", "BOOLEAN"), ("approximate solution", "BOOLEAN"),
             ("solution length", "REAL"), ("simplified solution length", "REAL"),
             ("graph states", "INTEGER"), ("map seed", "INTEGER"), ("repeat", "INTEGER")]
    blocks = []
    for v, _ in crrt["variants"]:
        runs = [[real(r["time_s"]), str(int(r["success"])), "0", real(r["raw_path_length_mm"]),
                 real(r["path_length_mm"]) if r["success"] else "", str(r["tree_nodes"]),
                 str(r["map_seed"]), str(r["rep"])] for r in crrt["runs"] if r["variant"] == v]
        blocks.append((f"crrt_continuum_RRTstar_{v.replace('-', '_')}", runs))
    for mode in ("first", "anytime"):
        for p in PLANNERS if mode == "first" else ANYTIME:
            runs = []
            for i in range(a.maps):
                for r in native[i]:
                    if r["planner"] == p and r["mode"] == mode:
                        runs.append([real(r["time_s"]), str(int(r["solved"])), str(int(r["solved"] and not r["exact"])),
                                     real(r["length"]), real(r["simplified_length"]), str(r["graph_states"]),
                                     str(a.seed + i), str(r["rep"])])
            if runs:
                blocks.append((f"geometric_{p}" + ("" if mode == "first" else f"_best_{a.anytime:g}s"), runs))
    out = [f"OMPL version {version}", "Experiment crrt_vs_native_OMPL", f"Running on {socket.gethostname() or 'UNKNOWN'}",
           f"Starting at {started}", "<<<|",
           f"{a.maps} crrt paper-like maps (seeds {a.seed}+i), start {START}, goal {GOAL}, body radius {a.radius:g} mm",
           f"range {a.step:g} mm, motion checks every 1 mm; first exact solution unless named _best_Ns",
           "crrt_* blocks: crrt bench timing (one thread); geometric_* blocks: OMPL C++ (benches/ompl_native)",
           "|>>>", "<<<|", platform.processor() or platform.machine(), "|>>>",
           f"{a.seed} is the random seed", "inf seconds per run", "inf MB per run",
           f"{a.repeats} runs per planner", f"{total!r} seconds spent to collect the data",
           f"{len(blocks)} planners"]
    for name, runs in blocks:
        out += [name, "0 common properties", f"{len(props)} properties for each run"]
        out += [f"{n} {t}" for n, t in props]
        out.append(f"{len(runs)} runs")
        out += ["".join(f"{x}; " for x in run) for run in runs]
        out.append(".")
    return "\n".join(out) + "\n"


def summarise_only(a: argparse.Namespace) -> None:
    """Re-summarises the per-map files an earlier run left in ``--out-dir/runs``."""
    runs = a.out_dir / "runs"
    crrt_data = None
    native: dict[int, list] = {}
    for i in range(a.maps):
        seed = a.seed + i
        one = json.loads((runs / f"crrt-{seed}.json").read_text())
        for r in one["runs"]:
            r["map"] = i
        if crrt_data is None:
            crrt_data = {**one, "maps": a.maps, "seed": a.seed, "runs": []}
        crrt_data["runs"] += one["runs"]
        native[i] = json.loads((runs / f"first-{seed}.json").read_text())["runs"]
        anytime = runs / f"anytime-{seed}.json"
        if a.anytime > 0 and anytime.exists():
            native[i] += json.loads(anytime.read_text())["runs"]
    old = json.loads((a.out_dir / "compare.json").read_text()) if (a.out_dir / "compare.json").exists() else {}
    loads = old.get("setup", {}).get("load_average_1min", {})
    s = summarise(a, crrt_data, native)
    report = {**old, **s}
    (a.out_dir / "compare.json").write_text(json.dumps(report, indent=1) + "\n")
    print_tables(a, s, loads)
    print(f"\n-> {a.out_dir / 'compare.json'} (re-summarised)")


def main() -> None:
    a = parse_args()
    a.out_dir.mkdir(parents=True, exist_ok=True)
    if a.summarise_only:
        summarise_only(a)
        return
    exe = build_harness(a.out_dir)
    if exe is None:
        print("compare.py: skipped: the native OMPL harness cannot be built here "
              "(see the message above; install libompl-dev to run it)", file=sys.stderr)
        return
    crrt = crrt_binary(a)
    version = subprocess.run(["pkg-config", "--modversion", "ompl"], capture_output=True, text=True).stdout.strip()
    maps_dir = a.out_dir / "maps"
    (a.out_dir / "runs").mkdir(exist_ok=True)
    started = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    t0 = time.time()
    loads = {"before": load()}
    # Map by map, crrt then OMPL back to back, so that both sides of every per-map ratio
    # see the same load.
    crrt_data = None
    native: dict[int, list] = {}
    for i in range(a.maps):
        seed = a.seed + i
        one = run_crrt(a, crrt, maps_dir, a.out_dir / "runs" / f"crrt-{seed}.json", seed, 1)
        for r in one["runs"]:
            r["map"] = i
        if crrt_data is None:
            crrt_data = {**one, "maps": a.maps, "seed": a.seed, "runs": []}
        crrt_data["runs"] += one["runs"]
        r = run_harness(a, exe, maps_dir / f"map-{seed}.pgm", seed + 1, a.out_dir / "runs" / f"first-{seed}.json", True)
        native[i] = r["runs"]
        print(f"\rcrrt and OMPL first solutions: map {i + 1}/{a.maps}", end="", file=sys.stderr)
    print(file=sys.stderr)
    (a.out_dir / "crrt_timing.json").write_text(json.dumps(crrt_data, indent=1) + "\n")
    loads["after_first_solutions"] = load()
    if a.anytime > 0:
        for i in range(a.maps):
            seed = a.seed + i
            r = run_harness(a, exe, maps_dir / f"map-{seed}.pgm", 1_000_000 + seed, a.out_dir / "runs" / f"anytime-{seed}.json", False)
            native[i] += r["runs"]
            print(f"\rOMPL anytime: map {i + 1}/{a.maps}", end="", file=sys.stderr)
        print(file=sys.stderr)
        loads["after_ompl_anytime"] = load()
    total = time.time() - t0
    s = summarise(a, crrt_data, native)
    report = {
        "setup": {"maps": a.maps, "seed": a.seed, "repeats": a.repeats, "step_mm": a.step,
                  "radius_mm": a.radius, "refine_ms": a.refine_ms, "anytime_s": a.anytime,
                  "start": START, "goal": GOAL, "ompl_version": version,
                  "host": socket.gethostname(), "cpus": os.cpu_count(), "started": started,
                  "load_average_1min": loads, "total_time_s": total},
        **s,
        "crrt_runs": crrt_data["runs"],
        "ompl_runs": {str(a.seed + i): native[i] for i in range(a.maps)},
    }
    (a.out_dir / "compare.json").write_text(json.dumps(report, indent=1) + "\n")
    (a.out_dir / "compare.log").write_text(ompl_log(a, crrt_data, native, started, total, version))
    print_tables(a, s, loads)
    print(f"\n-> {a.out_dir / 'compare.json'}\n-> {a.out_dir / 'compare.log'} (OMPL benchmark log)")


if __name__ == "__main__":
    main()
