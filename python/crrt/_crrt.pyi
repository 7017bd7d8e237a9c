"""Type stubs of the native module ``crrt._crrt`` (built from crates/crrt-py).

Import from :mod:`crrt` instead. Units: mm and rad. Arrays are float64 unless noted;
the arrays that results, maps and robots hold are returned read-only. Checked against
the built module by ``python -m mypy.stubtest crrt`` (python_tests/test_typing.py).
"""

import os
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
CONTACT_TOLERANCE_MM: float
"""Depth (mm, 0.01) up to which a body reaching into its clearance still counts as safe."""

__all__ = [
    "__version__",
    "CONTACT_TOLERANCE_MM",
    "CrrtError",
    "InputError",
    "MapError",
    "NoSolutionError",
    "UnsafeTrackWarning",
    "GridMap",
    "PlanResult",
    "SmoothResult",
    "Robot",
    "_kin_section_transform",
    "_kin_arc_point",
    "_kin_tendon_lengths",
    "_kin_bend_from_tendons",
    "_kin_bend_from_transform",
    "_kin_planar_section_end",
    "_kin_from_planar",
    "_kin_to_planar",
    "_kin_wrap_angle",
    "TrackResult",
    "track",
    "plan",
    "smooth",
    "RunResult",
    "run",
]

# Type aliases of the stubs only (not names of the module).
_Point = Union[Tuple[float, float], Sequence[float], NDArray[np.floating[Any]]]
_Pose = Tuple[float, float, float]
_FloatArray = NDArray[np.float64]
# The parameter sets of ``preset=`` (the CLI's ``--preset``).
_Preset = Literal["defaults", "paper"]

class CrrtError(Exception):
    """Base class of every error raised by crrt."""

class InputError(CrrtError, ValueError):
    """Bad input: a parameter, point, path, array or document is unusable; the message
    names the parameter."""

class MapError(InputError):
    """A map file or buffer cannot be loaded."""

class NoSolutionError(CrrtError):
    """A computation could not produce a valid result."""

class UnsafeTrackWarning(UserWarning):
    """A returned track whose body reaches into its clearance (summary['safe'] is
    False); the message names how many steps touch, where and how deep, and ends with
    ``". Note: ..."`` where the deepest contact lies by a start or goal with little room
    beyond the body radius (the note ``crrt run`` and ``crrt track`` print).
    ``allow_contact=True`` accepts such a track without the warning."""

@final
class GridMap:
    """An occupancy grid (True = obstacle, row 0 = top of the image, world origin at the
    lower-left corner). The collision index is built once, on first use."""

    def __new__(
        cls,
        occupancy: ArrayLike,
        resolution: float = 1.0,
        origin: Optional[_Point] = None,
        *,
        start: Optional[_Point] = None,
        goal: Optional[_Point] = None,
        radius: Optional[float] = None,
    ) -> GridMap: ...
    @staticmethod
    def from_file(
        path: Union[str, os.PathLike[str]], resolution: Optional[float] = None
    ) -> GridMap:
        """Loads a PNG/PGM image (with its sidecar JSON) or a ROS map_server YAML file."""
    @staticmethod
    def from_bytes(
        data: bytes, resolution: float = 1.0, sidecar: Optional[str] = None
    ) -> GridMap:
        """Decodes an in-memory PNG/PGM image, with optional sidecar JSON text."""
    @staticmethod
    def generate(
        seed: int = 0,
        width: int = 1000,
        height: int = 1000,
        *,
        resolution: float = 1.0,
        obstacles: Optional[int] = None,
        radius: float = 15.0,
        start: Optional[_Point] = None,
        goal: Optional[_Point] = None,
        min_turn_radius: Optional[float] = None,
    ) -> GridMap:
        """A seeded random confined multi-obstacle map, solvable for ``radius`` (and,
        with ``min_turn_radius``, with turns of at least that radius)."""
    @property
    def shape(self) -> Tuple[int, int]:
        """(height, width) in cells."""
    @property
    def width(self) -> int:
        """Width in cells."""
    @property
    def height(self) -> int:
        """Height in cells."""
    @property
    def resolution(self) -> float:
        """Cell size in mm."""
    @property
    def origin(self) -> Tuple[float, float]:
        """World position (mm) of the lower-left corner."""
    @property
    def bounds(self) -> Tuple[Tuple[float, float], Tuple[float, float]]:
        """((x_min, y_min), (x_max, y_max)) in mm."""
    @property
    def start(self) -> Optional[Tuple[float, float]]:
        """Default start (mm) or None."""
    @property
    def goal(self) -> Optional[Tuple[float, float]]:
        """Default goal (mm) or None."""
    @property
    def radius(self) -> Optional[float]:
        """Suggested body radius (mm) or None."""
    @property
    def occupancy(self) -> NDArray[np.bool_]:
        """A read-only (height, width) bool copy, row 0 = top."""
    @property
    def occupied_count(self) -> int:
        """Number of obstacle cells."""
    @property
    def obstacle_count(self) -> int:
        """Number of merged obstacle rectangles in the collision index."""
    def cell_of(self, x: float, y: float) -> Optional[Tuple[int, int]]:
        """(column, row) of the cell holding (x, y), or None outside the map."""
    def is_free(self, x: float, y: float, radius: float = 0.0) -> bool:
        """Whether a disc of ``radius`` at (x, y) is clear and inside the map."""
    def segment_free(self, a: _Point, b: _Point, radius: float = 0.0) -> bool:
        """Whether the capsule of ``radius`` around segment a-b is clear and inside."""
    def points_free(self, points: ArrayLike, radius: float = 0.0) -> NDArray[np.bool_]:
        """Vectorised is_free over an N x 2 array."""
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class PlanResult:
    """The outcome of :func:`plan`; pickles and copies through its plan.json text."""

    @property
    def success(self) -> bool:
        """Whether a path was found."""
    @property
    def reason(self) -> Optional[str]:
        """Why planning failed, or None."""
    @property
    def path(self) -> _FloatArray:
        """Optimised path, N x 2 (mm)."""
    @property
    def raw_path(self) -> _FloatArray:
        """Tree path before optimisation, N x 2 (mm)."""
    @property
    def stats(self) -> Mapping[str, Any]:
        """iterations, tree_nodes, path_length_mm, raw_path_length_mm, path_nodes,
        max_turn_rad, time_s, search_time_s, optimize_time_s (read-only; dict() copies)."""
    @property
    def params(self) -> Mapping[str, Any]:
        """Every planner parameter as used (read-only; dict() copies)."""
    @property
    def algorithm(self) -> str:
        """continuum-rrt-star, rrt-star or rrt."""
    @property
    def start(self) -> Tuple[float, float]:
        """Start (mm)."""
    @property
    def goal(self) -> Tuple[float, float]:
        """Goal (mm)."""
    @property
    def radius(self) -> float:
        """Body radius (mm)."""
    @property
    def planning_clearance(self) -> Optional[Mapping[str, float]]:
        """margin_mm, max_extra_mm: the clearance beyond the body radius of crrt run, or None."""
    def tree(self) -> _FloatArray:
        """Tree edges, E x 4 rows [x0, y0, x1, y1]; empty unless record_tree=True."""
    def to_json(self, timings: bool = True, tree: bool = True) -> str:
        """The plan.json text, byte-identical to ``crrt plan``."""
    @staticmethod
    def from_json(text: str) -> PlanResult:
        """Reads plan.json text."""
    def raise_if_failed(self) -> PlanResult:
        """Raises NoSolutionError if planning failed; returns self otherwise."""
    def __len__(self) -> int: ...

@final
class SmoothResult:
    """A smoothed trajectory with its curvature profile; pickles and copies (with its
    curve) through its smooth.json text."""

    @property
    def samples(self) -> _FloatArray:
        """M x 5 rows [s, x, y, heading, curvature]."""
    @property
    def control_points(self) -> _FloatArray:
        """K x 2 control points."""
    @property
    def max_curvature(self) -> float:
        """Largest |curvature| of the exact curve, not just the samples (1/mm)."""
    @property
    def peak_curvature(self) -> float:
        """The same value as max_curvature (1/mm)."""
    @property
    def curvature_limit(self) -> float:
        """The robot's curvature limit (1/mm)."""
    @property
    def collision_free(self) -> bool:
        """Whether the curve keeps ``radius`` clear of obstacles."""
    @property
    def within_limit(self) -> bool:
        """Whether the sampled curvature stays within the limit."""
    @property
    def exceeds_limit(self) -> _FloatArray:
        """J x 2 arc-length intervals where |curvature| exceeds the limit."""
    @property
    def radius(self) -> float:
        """Body radius kept clear (mm)."""
    @property
    def planning_clearance(self) -> Optional[Mapping[str, float]]:
        """margin_mm, max_extra_mm: the clearance beyond the body radius of crrt run, or None."""
    @property
    def m(self) -> _FloatArray:
        """m_k per interior path node (bspline)."""
    @property
    def arc_radii(self) -> _FloatArray:
        """Arc radius per corner (fillet)."""
    @property
    def degree(self) -> int:
        """Spline degree (0 for fillet)."""
    @property
    def ds(self) -> float:
        """Sample spacing (mm)."""
    @property
    def length(self) -> float:
        """Arc length (mm)."""
    @property
    def method(self) -> str:
        """bspline or fillet."""
    def eval(self, s: ArrayLike) -> _FloatArray:
        """Rows [s, x, y, heading, curvature] at arc lengths s in [0, length] (else
        InputError), shape s.shape + (5,)."""
    def to_json(self) -> str:
        """The smooth.json text."""
    @staticmethod
    def from_json(text: str) -> SmoothResult:
        """Reads smooth.json text (samples only: no eval)."""

@final
class TrackResult:
    """The outcome of :func:`track`, one row per feed step; pickles and copies through
    its track.json text."""

    def __len__(self) -> int: ...
    @property
    def s(self) -> _FloatArray:
        """Tip position along the trajectory, (T,) mm."""
    @property
    def base(self) -> _FloatArray:
        """Base pose [x, y, heading], (T, 3)."""
    @property
    def bend(self) -> _FloatArray:
        """Signed bends, (T, n) rad."""
    @property
    def bends(self) -> _FloatArray:
        """Alias of ``bend``."""
    @property
    def theta(self) -> _FloatArray:
        """Bending angles, (T, n) rad."""
    @property
    def phi(self) -> _FloatArray:
        """Bending-plane angles, (T, n) rad."""
    @property
    def tendon_lengths(self) -> _FloatArray:
        """Tendon-length commands, (T, n, 3) mm."""
    @property
    def tip(self) -> _FloatArray:
        """Tip position, (T, 2) mm."""
    @property
    def e_path(self) -> _FloatArray:
        """Path error, (T,) mm."""
    @property
    def e_tip(self) -> _FloatArray:
        """Tip error, (T,) mm."""
    @property
    def cost(self) -> _FloatArray:
        """Cost E_path + lambda * E_tip, (T,)."""
    @property
    def collision(self) -> NDArray[np.bool_]:
        """Body collision flag, (T,)."""
    @property
    def penetration(self) -> _FloatArray:
        """Depth (mm) into the body radius's clearance at each step, (T,)."""
    @property
    def contact(self) -> _FloatArray:
        """Deepest-reaching body point at each step, (T, 2) mm; NaN where clear."""
    @property
    def contact_along(self) -> _FloatArray:
        """Its distance along the body from the base, (T,) mm; NaN where clear."""
    @property
    def touching(self) -> NDArray[np.bool_]:
        """Touching beyond CONTACT_TOLERANCE_MM at each step, (T,) bool."""
    @property
    def bodies(self) -> Optional[_FloatArray]:
        """Body points, (T, K, 2) mm, or None without include_body."""
    @property
    def summary(self) -> Mapping[str, Any]:
        """Error and collision summary (SPEC 6; read-only, dict() copies)."""
    @property
    def safe(self) -> bool:
        """Whole-body safety (summary['safe'])."""
    @property
    def safety_message(self) -> Optional[str]:
        """How many steps touch, where and how deep; None for a safe track."""
    @property
    def verdict(self) -> str:
        """'safe', 'safe (N steps touching within ...)' or 'NOT SAFE: n of N steps touch ...'."""
    @property
    def params(self) -> Mapping[str, Any]:
        """Every tracking parameter as used (read-only; dict() copies)."""
    @property
    def robot(self) -> Robot:
        """The robot that was tracked."""
    def to_json(self) -> str:
        """The track.json text, byte-identical to ``crrt track``."""
    @staticmethod
    def from_json(text: str) -> TrackResult:
        """Reads track.json text."""

@final
class Robot:
    """Geometry of a multi-section tendon-driven continuum robot (paper defaults)."""

    def __new__(
        cls,
        sections: Optional[int] = None,
        arc_length: Optional[float] = None,
        connector_length: Optional[float] = None,
        max_bend: Optional[float] = None,
        tendon_radius: Optional[float] = None,
        body_radius: Optional[float] = None,
        spacing: Optional[float] = None,
    ) -> Robot: ...
    @property
    def sections(self) -> int:
        """Number of sections (default 4)."""
    @property
    def arc_length(self) -> float:
        """Arc length of a section (mm, default 300)."""
    @property
    def connector_length(self) -> float:
        """Connector length (mm, default 15)."""
    @property
    def max_bend(self) -> float:
        """Largest bend of a section (rad, default 2*pi/3)."""
    @property
    def tendon_radius(self) -> float:
        """Tendon distance from the backbone (mm, default 8)."""
    @property
    def body_radius(self) -> float:
        """Body radius (mm, default 15)."""
    @property
    def spacing(self) -> float:
        """Body point spacing (mm, default 5)."""
    @property
    def length(self) -> float:
        """Robot length n*(c + L) (mm)."""
    @property
    def section_length(self) -> float:
        """c + L (mm)."""
    @property
    def curvature_limit(self) -> float:
        """max_bend / arc_length (1/mm)."""
    @property
    def min_turn_radius(self) -> float:
        """arc_length / max_bend (mm)."""
    @property
    def body_d(self) -> _FloatArray:
        """Arc-length position of each body point (mm)."""
    @property
    def section_ends(self) -> NDArray[np.uintp]:
        """Index of the body point at the end of each section."""
    def to_dict(self) -> dict[str, Any]:
        """The configuration as a dict."""
    def check_bends(self, bends: ArrayLike) -> None:
        """Raises InputError unless every bend is finite and within max_bend (as do
        planar_forward, body and tendon_lengths)."""
    def planar_forward(self, bends: ArrayLike, base: _Pose = (0.0, 0.0, 0.0)) -> _FloatArray:
        """Section end poses [x, y, heading], shape (..., sections, 3)."""
    def body(self, bends: ArrayLike, base: _Pose = (0.0, 0.0, 0.0)) -> _FloatArray:
        """Body points, shape (..., K, 2)."""
    def tendon_lengths(self, bends: ArrayLike) -> _FloatArray:
        """Tendon lengths, shape (..., sections, 3)."""
    def bends_from_tendons(self, lengths: ArrayLike) -> _FloatArray:
        """Planar bends from tendon lengths (..., sections, 3) -> (..., sections)."""
    def forward(self, theta: ArrayLike, phi: ArrayLike) -> _FloatArray:
        """3D section end frames, shape (..., sections, 4, 4)."""
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

def plan(
    map: GridMap,
    start: Optional[_Point] = None,
    goal: Optional[_Point] = None,
    *,
    algorithm: Optional[str] = None,
    seed: int = 0,
    step: Optional[float] = None,
    radius: Optional[float] = None,
    max_iterations: Optional[int] = None,
    goal_tolerance: Optional[float] = None,
    rewire_radius: Optional[float] = None,
    rewire_gamma: Optional[float] = None,
    goal_bias: Optional[float] = None,
    bias_sigma: Optional[float] = None,
    uniform_mix: Optional[float] = None,
    adaptive_mix: bool = True,
    max_turn: Optional[float] = None,
    turn_constraint: Optional[str] = None,
    min_turn_radius: Optional[float] = None,
    start_heading: Optional[float] = None,
    optimize: Optional[bool] = None,
    optimize_margin: Optional[float] = None,
    refine_iterations: Optional[int] = None,
    refine_time_s: Optional[float] = None,
    record_tree: bool = False,
    robot: Optional[Robot] = None,
    node_scan: Optional[str] = None,
    fallback_after: Optional[int] = None,
    max_neighbours: Optional[int] = None,
    preset: Optional[_Preset] = None,
) -> PlanResult:
    """Plans a collision-free path (None = the core's default for each keyword)."""

def smooth(
    map: GridMap,
    plan_or_path: Union[PlanResult, ArrayLike],
    radius: Optional[float] = None,
    method: Optional[str] = None,
    *,
    degree: Optional[int] = None,
    ds: Optional[float] = None,
    m_min: Optional[float] = None,
    m_max: Optional[float] = None,
    m: Optional[float] = None,
    curvature_limit: Optional[float] = None,
    min_turn_radius: Optional[float] = None,
    check_step: Optional[float] = None,
    require_collision_free: bool = True,
    robot: Optional[Robot] = None,
    preset: Optional[_Preset] = None,
) -> SmoothResult:
    """Smooths a planned path into a B-spline or a line-and-arc curve."""

def track(
    map: GridMap,
    trajectory: Union[SmoothResult, ArrayLike],
    robot: Optional[Robot] = None,
    *,
    radius: Optional[float] = None,
    seed: int = 0,
    feed_step: Optional[float] = None,
    lambda_: Optional[float] = None,
    particles: Optional[int] = None,
    pso_iterations: Optional[int] = None,
    inertia: Optional[float] = None,
    cognitive: Optional[float] = None,
    social: Optional[float] = None,
    max_velocity: Optional[float] = None,
    patience: Optional[int] = None,
    include_body: Optional[bool] = None,
    warm_start: Optional[bool] = None,
    parallel: Optional[bool] = None,
    refine: Optional[bool] = None,
    repair: Optional[bool] = None,
    check_feeder: Optional[bool] = None,
    timings: bool = True,
    progress: Optional[Callable[[int, int], Any]] = None,
    preset: Optional[_Preset] = None,
    allow_contact: bool = False,
) -> TrackResult:
    """Tracks a smoothed trajectory follow-the-leader with a particle swarm."""

@final
class RunResult:
    """The outcome of :func:`run`: plan, trajectory and track as far as the run got;
    pickles and copies by its parts."""

    @property
    def plan(self) -> PlanResult:
        """The plan (plan.json)."""
    @property
    def smooth(self) -> Optional[SmoothResult]:
        """The trajectory (smooth.json), or None if the run stopped before."""
    @property
    def track(self) -> Optional[TrackResult]:
        """The track (track.json), or None if the run stopped before."""
    @property
    def notes(self) -> list[str]:
        """What the run decided on the user's behalf."""
    @property
    def pushed_mm(self) -> float:
        """Largest distance (mm) the kept round pushed a planned path node into free
        space (plan.path is then the pushed path, plan.raw_path the tree's); 0 if none."""
    @property
    def failure(self) -> Optional[str]:
        """Why the run stopped before tracking, or None."""
    @property
    def success(self) -> bool:
        """Whether the run planned, smoothed and tracked."""
    @property
    def safe(self) -> bool:
        """Whether the run tracked and its track is safe (what crrt run exits 0 for)."""
    def raise_if_failed(self) -> RunResult:
        """Raises NoSolutionError if the run stopped before tracking."""

def run(
    map: GridMap,
    start: Optional[_Point] = None,
    goal: Optional[_Point] = None,
    *,
    robot: Optional[Robot] = None,
    seed: int = 0,
    margin: Optional[float] = None,
    effort: Optional[str] = None,
    timings: bool = True,
    progress: Optional[Callable[[int, int], Any]] = None,
    stage: Optional[Callable[[str], Any]] = None,
    allow_contact: bool = False,
    **options: Any,
) -> RunResult:
    """Plans, smooths and tracks in one go, exactly as ``crrt run`` does (every option of
    plan, smooth, track and the robot, and ``preset``, as keywords); ``effort`` is
    ``"full"`` (default), ``"quick"`` or ``"exhaustive"``; ``stage(name)`` is called as each stage starts
    (``"plan"``, ``"smooth"``, ``"track"``, ``"shape"``)."""

# Flat kernels behind crrt.kinematics (equal-length 1-D arrays in, rows out).
def _kin_section_transform(theta: ArrayLike, phi: ArrayLike, arc_length: ArrayLike) -> _FloatArray: ...
def _kin_arc_point(theta: ArrayLike, phi: ArrayLike, arc_length: ArrayLike, s: ArrayLike) -> _FloatArray: ...
def _kin_tendon_lengths(theta: ArrayLike, phi: ArrayLike, arc_length: ArrayLike, tendon_radius: ArrayLike) -> _FloatArray: ...
def _kin_bend_from_tendons(lengths: ArrayLike, tendon_radius: ArrayLike) -> _FloatArray: ...
def _kin_bend_from_transform(transform: ArrayLike) -> _FloatArray: ...
def _kin_planar_section_end(pose: ArrayLike, connector_length: ArrayLike, arc_length: ArrayLike, beta: ArrayLike) -> _FloatArray: ...
def _kin_from_planar(beta: ArrayLike) -> _FloatArray: ...
def _kin_to_planar(theta: ArrayLike, phi: ArrayLike) -> _FloatArray: ...
def _kin_wrap_angle(angle: ArrayLike) -> _FloatArray: ...
