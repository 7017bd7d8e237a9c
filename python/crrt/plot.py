"""Drawing helpers (optional extra: ``pip install crrt[plot]``, which brings matplotlib).

matplotlib is imported only when a function is called, so ``import crrt.plot`` works
without it. Every function draws into ``ax`` (a new figure and axes when ``None``) in
world millimetres with equal aspect, and returns the axes.

>>> import crrt, crrt.plot                                  # doctest: +SKIP
>>> m = crrt.GridMap.from_file("maps/lab.png")              # doctest: +SKIP
>>> res = crrt.plan(m, record_tree=True)                    # doctest: +SKIP
>>> ax = crrt.plot.plan(m, res)                             # doctest: +SKIP
>>> ax.figure.savefig("plan.png")                           # doctest: +SKIP
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # matplotlib is optional at run time
    from matplotlib.axes import Axes

    from ._crrt import GridMap, PlanResult, SmoothResult, TrackResult

__all__ = ["errors", "map", "path", "plan", "postures", "smooth", "tracking", "tree", "trajectory"]


def _plt() -> ModuleType:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "crrt.plot needs matplotlib: pip install 'crrt[plot]' (or pip install matplotlib)"
        ) from e
    return plt


def _new_axes(figsize: Tuple[float, float]) -> Axes:
    """The axes of a new figure of ``figsize`` inches."""
    axes: Axes = _plt().figure(figsize=figsize).add_subplot()
    return axes


def _axes(ax: Optional[Axes]) -> Axes:
    if ax is None:
        ax = _new_axes((7.0, 6.0))
    ax.set_aspect("equal")
    return ax


def map(  # noqa: A001
    grid: GridMap, ax: Optional[Axes] = None, *, cmap: str = "Greys", alpha: float = 1.0
) -> Axes:
    """Draws the occupancy of a :class:`crrt.GridMap` (obstacles dark) at its world
    position, with x to the right and y up."""
    ax = _axes(ax)
    (x0, y0), (x1, y1) = grid.bounds
    ax.imshow(
        grid.occupancy,
        cmap=cmap,
        vmin=0,
        vmax=1,
        origin="upper",
        extent=(x0, x1, y0, y1),
        interpolation="nearest",
        alpha=alpha,
    )
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return ax


def tree(
    result: PlanResult,
    ax: Optional[Axes] = None,
    *,
    color: str = "tab:cyan",
    linewidth: float = 0.5,
    **kw: Any,
) -> Axes:
    """Draws the search tree of a :class:`crrt.PlanResult` planned with
    ``record_tree=True`` (nothing otherwise)."""
    ax = _axes(ax)
    edges = result.tree()
    if len(edges):
        from matplotlib.collections import LineCollection

        segs = edges.reshape(-1, 2, 2)
        ax.add_collection(LineCollection(list(segs), colors=color, linewidths=linewidth, **kw))
    return ax


def path(
    points: ArrayLike,
    ax: Optional[Axes] = None,
    *,
    color: str = "tab:red",
    linewidth: float = 2.0,
    markers: bool = True,
    **kw: Any,
) -> Axes:
    """Draws an N×2 polyline (mm), with its nodes marked."""
    ax = _axes(ax)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts):
        ax.plot(pts[:, 0], pts[:, 1], color=color, linewidth=linewidth,
                marker="o" if markers else None, markersize=3, **kw)
    return ax


def plan(
    grid: GridMap,
    result: PlanResult,
    ax: Optional[Axes] = None,
    *,
    show_tree: bool = True,
    show_raw: bool = True,
) -> Axes:
    """Map, tree, raw path, optimised path, start and goal of a plan."""
    ax = map(grid, ax)
    if show_tree:
        tree(result, ax)
    if show_raw and len(result.raw_path):
        path(result.raw_path, ax, color="tab:orange", linewidth=1.0, markers=False,
             label="raw path")
    if len(result.path):
        path(result.path, ax, label="path")
    (sx, sy), (gx, gy) = result.start, result.goal
    ax.plot([sx], [sy], "o", color="tab:green", markersize=8, label="start")
    ax.plot([gx], [gy], "*", color="tab:purple", markersize=12, label="goal")
    ax.legend(loc="best", fontsize="small")
    return ax


def trajectory(
    samples: ArrayLike,
    ax: Optional[Axes] = None,
    *,
    curvature_limit: Optional[float] = None,
    cmap: str = "viridis",
    linewidth: float = 3.0,
    colorbar: bool = True,
) -> Axes:
    """Draws M×5 trajectory samples ``[s, x, y, heading, curvature]`` coloured by
    |curvature| (1/mm); with ``curvature_limit`` the colour scale ends at the limit."""
    from matplotlib.collections import LineCollection

    ax = _axes(ax)
    s = np.asarray(samples, dtype=float).reshape(-1, 5)
    if len(s) < 2:
        return ax
    pts = s[:, 1:3]
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    k = np.abs(0.5 * (s[:-1, 4] + s[1:, 4]))
    vmax = curvature_limit if curvature_limit else max(float(k.max()), 1e-12)
    lc = LineCollection(list(segs), cmap=cmap, linewidths=linewidth)
    lc.set_array(k)
    lc.set_clim(0.0, vmax)
    ax.add_collection(lc)
    if colorbar:
        ax.figure.colorbar(lc, ax=ax, label="|curvature| (1/mm)")
    return ax


def smooth(
    grid: GridMap,
    result: SmoothResult,
    ax: Optional[Axes] = None,
    *,
    plan_result: Optional[PlanResult] = None,
) -> Axes:
    """Map, (optionally) the planned path and the smoothed trajectory of a
    :class:`crrt.SmoothResult` coloured by curvature against its limit."""
    ax = map(grid, ax)
    if plan_result is not None and len(plan_result.path):
        path(plan_result.path, ax, color="tab:red", linewidth=1.0, label="path")
    cp = result.control_points
    if len(cp):
        ax.plot(cp[:, 0], cp[:, 1], ".", color="tab:gray", markersize=3,
                label="control points")
    trajectory(result.samples, ax, curvature_limit=result.curvature_limit)
    return ax


def postures(
    bodies: ArrayLike,
    ax: Optional[Axes] = None,
    *,
    every: int = 1,
    cmap: str = "plasma",
    linewidth: float = 1.5,
    tips: bool = True,
) -> Axes:
    """Draws robot postures: an array of shape ``(T, K, 2)`` (or ``(K, 2)``) of body
    points, e.g. from :meth:`crrt.Robot.body`, coloured from first to last."""
    plt = _plt()
    ax = _axes(ax)
    b = np.asarray(bodies, dtype=float)
    if b.ndim == 2:
        b = b[None]
    b = b[::max(1, int(every))]
    colours = plt.get_cmap(cmap)(np.linspace(0.0, 1.0, max(len(b), 1)))
    for body, c in zip(b, colours):
        ax.plot(body[:, 0], body[:, 1], color=c, linewidth=linewidth)
        if tips:
            ax.plot(body[-1, 0], body[-1, 1], "o", color=c, markersize=2)
    return ax


def tracking(
    grid: GridMap,
    result: TrackResult,
    ax: Optional[Axes] = None,
    *,
    smooth_result: Optional[SmoothResult] = None,
    every: Optional[int] = None,
) -> Axes:
    """Map, (optionally) the trajectory, and the robot postures of a
    :class:`crrt.TrackResult` with their tips (bodies recomputed from each step's base
    and bends when the result holds none); steps touching beyond the contact tolerance
    (``result.touching``) are drawn in red, and each one's deepest point
    (``result.contact``) is ringed in dark red. The title gives the verdict
    (``"track: " + result.verdict``, red when not safe), as ``crrt track``'s picture
    does. ``every`` thins the postures (default: about 20)."""
    ax = map(grid, ax)
    if smooth_result is not None:
        trajectory(smooth_result.samples, ax, curvature_limit=smooth_result.curvature_limit,
                   colorbar=False, linewidth=1.5)
    bodies = result.bodies
    if bodies is None:
        robot = result.robot
        bodies = np.stack([robot.body(result.bends[i], base=tuple(result.base[i]))
                           for i in range(len(result))])
    step = every or max(1, len(bodies) // 20)
    postures(bodies, ax, every=step)
    hit = np.flatnonzero(result.touching)[::step]
    for i in hit:
        ax.plot(bodies[i, :, 0], bodies[i, :, 1], color="tab:red", linewidth=1.0, alpha=0.5)
    touching = np.asarray(result.touching, dtype=bool)
    if touching.any():
        c = result.contact[touching]
        ax.plot(c[:, 0], c[:, 1], "o", markerfacecolor="none", markeredgecolor="darkred",
                markersize=6, label="deepest point of a touching step")
    ax.plot(result.tip[:, 0], result.tip[:, 1], ".", color="k", markersize=2)
    ax.set_title("track: " + result.verdict, color="black" if result.safe else "tab:red",
                 fontsize="medium")
    return ax


def errors(result: TrackResult, ax: Optional[Axes] = None) -> Axes:
    """Path and tip errors (mm) of a :class:`crrt.TrackResult` against the tip position."""
    if ax is None:
        ax = _new_axes((7.0, 3.0))
    ax.plot(result.s, result.e_path, label="E_path (RMS)")
    ax.plot(result.s, result.e_tip, label="E_tip")
    ax.set_xlabel("tip position s (mm)")
    ax.set_ylabel("error (mm)")
    ax.legend(loc="best", fontsize="small")
    return ax
