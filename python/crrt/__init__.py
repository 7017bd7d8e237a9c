"""crrt: planner and path-tracking simulator for multi-section tendon-driven continuum robots.

Units are millimetres and radians everywhere. The world frame has x to the right and
y up, with the origin at the lower-left corner of the map; occupancy arrays have row 0
at the *top* of the image (like the PNG files).

>>> import numpy as np, crrt
>>> occ = np.zeros((200, 300), dtype=bool)
>>> occ[50:150, 140:160] = True          # a wall in the middle
>>> m = crrt.GridMap(occ, resolution=1.0)
>>> res = crrt.plan(m, (20, 100), (280, 100), seed=1, radius=5)
>>> res.success, res.path.shape[1]
(True, 2)

The pipeline is :func:`plan` → :func:`smooth` (a :class:`SmoothResult` with curvature
samples) → :func:`track` (a :class:`TrackResult` with bends and tendon-length commands
per feed step, for a :class:`Robot`); :func:`run` does all three as ``crrt run`` does
(a :class:`RunResult`); :mod:`crrt.kinematics` holds the single-section
formulas, vectorised over numpy arrays. Results serialise to the CLI's JSON
(``to_json``), byte for byte.

The heavy work runs in Rust with the GIL released, so plans may run from several
threads at once. Bad input raises :class:`InputError` (a ``ValueError``) whose message
names the bad parameter. A returned track whose body touches an obstacle or leaves the
map (``summary["safe"]`` False, where ``crrt run`` and ``crrt track`` exit 1) comes with
an :class:`UnsafeTrackWarning` naming how many steps touch, where and how deep, unless
``allow_contact=True``. Drawing helpers live in :mod:`crrt.plot` (``pip install
crrt[plot]``).
"""

from __future__ import annotations

from types import ModuleType

from . import _crrt, kinematics
from ._crrt import (
    CONTACT_TOLERANCE_MM,
    CrrtError,
    GridMap,
    InputError,
    MapError,
    NoSolutionError,
    PlanResult,
    Robot,
    RunResult,
    SmoothResult,
    TrackResult,
    UnsafeTrackWarning,
    __version__,
    plan,
    run,
    smooth,
    track,
)

__all__ = [
    "CONTACT_TOLERANCE_MM",
    "CrrtError",
    "GridMap",
    "InputError",
    "MapError",
    "NoSolutionError",
    "PlanResult",
    "Robot",
    "RunResult",
    "SmoothResult",
    "TrackResult",
    "UnsafeTrackWarning",
    "__version__",
    "kinematics",
    "plan",
    "run",
    "smooth",
    "track",
]


def __getattr__(name: str) -> ModuleType:  # PEP 562: import the optional plotting module lazily
    if name == "plot":
        import importlib

        return importlib.import_module(".plot", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


del annotations, ModuleType
