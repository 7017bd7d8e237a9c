#!/usr/bin/env python3
"""Could any posture clear the body where a track touches? (A diagnostic, not a test.)

For each touching step of a `crrt run` (or `crrt track`) output, this searches the
section bends for the least penetration of the body into its radius that a posture of
that step can reach while its path error E_path and tip error E_tip stay within the
track's repair bound (`repair_bound_pct` of the robot length), the base held where
follow-the-leader puts it (SPEC §6). A step whose best is still more than 0.5 mm inside
the radius (beyond this model's accuracy) cannot be cleared by any tracker on that
curve: only another curve helps.

The steps are tried deepest first and the search stops at the first step it cannot
clear (the map's verdict is then decided). The search is local (Nelder–Mead from the
track's bends and from five perturbed copies, scipy), so "cannot" means "this search
found none": a bound from below on what is possible, not a proof. Distances are from a
signed Euclidean distance transform of the map's cells (within about half a cell of the
exact box distances the tracker uses); the body is this script's own planar model,
checked against the track by printing both penetrations of the first step tried.

Usage (numpy and scipy needed; matches the bench maps' 1 mm cells)::

    crrt bench safety --maps 20 --seed 1101 --save-maps maps
    crrt run --map maps/map-1104.pgm --radius 10 --seed 1104 --out-dir out
    python3 benches/posture_frontier.py --map maps/map-1104.pgm --run-dir out
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from scipy.ndimage import distance_transform_edt, map_coordinates
from scipy.optimize import minimize

import crrt


def body_points(robot: dict, base: list, bends: np.ndarray) -> np.ndarray:
    """The planar body points, base to tip: each section's connector, then its arc, at
    the robot's spacing (the tracker's layout)."""
    c, arc, h = robot["connector_length"], robot["arc_length"], robot["spacing"]
    x, y, psi = base
    pts = [(x, y)]
    for b in bends:
        d = np.array([np.cos(psi), np.sin(psi)])
        for s in np.append(np.arange(h, c - 1e-9, h), c) if c > 0 else []:
            pts.append((x + d[0] * s, y + d[1] * s))
        x, y = x + d[0] * c, y + d[1] * c
        k = b / arc
        offsets = np.append(np.arange(h, arc - 1e-9, h), arc)
        if abs(k) < 1e-12:
            local = np.stack([offsets, np.zeros_like(offsets)], 1)
        else:
            local = np.stack([np.sin(k * offsets) / k, (1 - np.cos(k * offsets)) / k], 1)
        rot = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
        world = local @ rot.T + [x, y]
        pts.extend(map(tuple, world))
        x, y = world[-1]
        psi += b
    return np.array(pts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", required=True, help="the map file the run used")
    ap.add_argument("--run-dir", required=True, help="folder with smooth.json and track.json")
    ap.add_argument("--starts", type=int, default=6, help="local searches per step")
    a = ap.parse_args()
    grid = crrt.GridMap.from_file(a.map)
    occ = np.asarray(grid.occupancy)[::-1]  # row 0 = the bottom row of cells
    res, (ox, oy) = grid.resolution, grid.origin
    (lx, ly), (hx, hy) = grid.bounds
    signed = (distance_transform_edt(~occ) - distance_transform_edt(occ)) * res
    track = json.load(open(f"{a.run_dir}/track.json"))
    smooth = json.load(open(f"{a.run_dir}/smooth.json"))
    robot, params = track["robot"], track["params"]
    length = robot["sections"] * (robot["connector_length"] + robot["arc_length"])
    bound = params["repair_bound_pct"] / 100.0 * length
    r = robot["body_radius"]
    samples = np.array(smooth["samples"])
    s_arr, xy, heading = samples[:, 0], samples[:, 1:3], samples[:, 3]

    def curve(s: np.ndarray) -> np.ndarray:
        x, y = np.interp(s, s_arr, xy[:, 0]), np.interp(s, s_arr, xy[:, 1])
        back = s < 0  # the feeder line, along the initial tangent
        x[back] = xy[0, 0] + np.cos(heading[0]) * s[back]
        y[back] = xy[0, 1] + np.sin(heading[0]) * s[back]
        return np.stack([x, y], 1)

    def clearance(p: np.ndarray) -> np.ndarray:
        cells = [(p[:, 1] - oy) / res - 0.5, (p[:, 0] - ox) / res - 0.5]
        obstacle = map_coordinates(signed, cells, order=1, mode="nearest") - 0.5 * res
        border = np.minimum.reduce([p[:, 0] - lx, hx - p[:, 0], p[:, 1] - ly, hy - p[:, 1]])
        return np.minimum(obstacle, border)

    d0 = body_points(robot, [0.0, 0.0, 0.0], np.zeros(robot["sections"]))
    dk = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(d0, axis=0), axis=1))])
    touching = sorted((s for s in track["steps"] if s["collision"]),
                      key=lambda s: -s["penetration_mm"])
    print(f"{len(touching)} of {len(track['steps'])} steps touch; bound {bound:.2f} mm")
    for n, step in enumerate(touching):
        targets_s = step["s"] - length + dk
        # The tracker checks capsule k (points k, k + 1) once point k + 1 is off the
        # feeder line, so one point before the first on the curve proper.
        first = max(int(np.argmax(targets_s >= 0)) - 1, 0)
        targets, checked = curve(targets_s), np.arange(targets_s.size) >= first
        depth = lambda p: np.max(np.where(checked, r - clearance(p), -np.inf))
        e_path = lambda p: np.sqrt(np.mean(np.sum((p - targets) ** 2, 1)))
        e_tip = lambda p: np.linalg.norm(p[-1] - targets[-1])

        def cost(b: np.ndarray) -> float:
            p = body_points(robot, step["base"], b)
            over = max(0.0, e_path(p) - bound + 0.5) + max(0.0, e_tip(p) - bound + 0.5)
            return 10 * max(depth(p), -0.5) + 0.01 * e_path(p) + 100 * over

        bends = np.array(step["bend"])
        if n == 0:
            mine = depth(body_points(robot, step["base"], bends))
            print(f"model check at s = {step['s']:.0f}: track {step['penetration_mm']:.2f} mm,"
                  f" this model {mine:.2f} mm (the track's figure is capped at the radius)")
        rng = np.random.default_rng(0)
        starts = [bends] + [bends + rng.normal(0, 0.2, bends.size) for _ in range(a.starts - 1)]
        best = min((minimize(cost, x0, method="Nelder-Mead",
                             options=dict(maxiter=1200, xatol=1e-6, fatol=1e-6))
                    for x0 in starts), key=lambda o: o.fun)
        p = body_points(robot, step["base"], best.x)
        print(f"s = {step['s']:.0f}: track {step['penetration_mm']:.2f} mm -> best {depth(p):.2f}"
              f" mm (E_path {e_path(p):.1f}, E_tip {e_tip(p):.1f} mm)")
        if depth(p) > 0.5:
            print("no posture found within the bound clears this step: the curve must change")
            return 1
    print("every touching step has a clear posture within the bound")
    return 0


if __name__ == "__main__":
    sys.exit(main())
