#!/usr/bin/env python3
"""Plan → smooth → (track) → plot from Python, saving a PNG.

    pip install '.[plot]'           # from the repository root
    python examples/plan_smooth_track.py [--map maps/lab.png] [--seed 3] [--out out.png]

Panels: the plan (tree, raw and optimised paths), the B-spline trajectory coloured by
curvature (with its profile against the robot's limit), and the tracked postures.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import crrt

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=ROOT / "maps" / "lab.png")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("plan_smooth_track.png"))
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import crrt.plot

    grid = crrt.GridMap.from_file(args.map)
    robot = crrt.Robot()
    res = crrt.plan(grid, seed=args.seed, record_tree=True).raise_if_failed()
    s = res.stats
    print(f"plan: {s['path_nodes']} nodes, {s['path_length_mm']:.1f} mm, "
          f"{s['iterations']} iterations, {s['tree_nodes']} tree nodes")

    sm = crrt.smooth(grid, res, curvature_limit=robot.curvature_limit,
                     min_turn_radius=robot.min_turn_radius)
    print(f"smooth: {sm.length:.1f} mm, max curvature {sm.max_curvature:.5f}/mm "
          f"(limit {sm.curvature_limit:.5f}), collision-free {sm.collision_free}")

    fig, axes = plt.subplots(1, 3, figsize=(18, 5.5), constrained_layout=True)
    crrt.plot.plan(grid, res, axes[0])
    axes[0].set_title(f"{res.algorithm}, seed {args.seed}")
    crrt.plot.smooth(grid, sm, axes[1], plan_result=res)
    axes[1].set_title("B-spline trajectory, coloured by |curvature|")
    tr = crrt.track(grid, sm, robot, seed=args.seed)
    summ = tr.summary
    print(f"track: {summ['steps']} steps, max path error {summ['max_e_path_mm']:.2f} mm "
          f"({summ['max_e_path_pct']:.2f} %), max tip error {summ['max_e_tip_mm']:.2f} mm, "
          f"{tr.verdict}")
    print(f"tendon-length commands: {tr.tendon_lengths.shape} (steps x sections x tendons)")
    crrt.plot.tracking(grid, tr, axes[2], smooth_result=sm)
    axes[2].set_title(f"follow-the-leader, {robot.sections} sections, {robot.length:.0f} mm")

    inset = axes[1].inset_axes([0.55, 0.05, 0.42, 0.25])
    samples = sm.samples
    inset.plot(samples[:, 0], np.abs(samples[:, 4]), lw=1)
    inset.axhline(sm.curvature_limit, color="tab:red", lw=1, ls="--")
    inset.set_xlabel("s (mm)", fontsize=7)
    inset.set_ylabel("|κ| (1/mm)", fontsize=7)
    inset.tick_params(labelsize=6)

    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
