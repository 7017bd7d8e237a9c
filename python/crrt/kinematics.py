"""Constant-curvature kinematics of one section (SPEC §2), vectorised over numpy arrays.

Every function broadcasts its array arguments against each other (numpy rules) and
returns arrays with the broadcast shape in front. Units are mm and rad. The formulas are
crrt-core's (``crates/crrt-core/src/kinematics``), called element by element in Rust
with the GIL released; no formula divides by θ near 0, so θ = 0 is exact and finite.

A section has bending angle θ, bending-plane angle φ and arc length L; its end frame is
``T = Rz(φ)·Ry(θ)·Rz(−φ)`` at ``p = (L/θ)(cos φ (1−cos θ), sin φ (1−cos θ), sin θ)``
(the paper's Eq. 2, with Eq. 1's sign errors corrected). In the map plane a signed bend
β gives θ = |β| and φ = 0 (β ≥ 0, turning left) or π (β < 0).

For a whole robot (several sections, connectors, the discretised body) use
:class:`crrt.Robot`.
"""

from __future__ import annotations

from typing import Any, List, Tuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _crrt

__all__ = [
    "DEFAULT_TENDON_RADIUS",
    "arc_point",
    "bend_from_tendons",
    "bend_from_transform",
    "from_planar",
    "planar_arc_end",
    "planar_section_end",
    "section_transform",
    "tendon_deltas",
    "tendon_lengths",
    "to_planar",
    "wrap_angle",
]

#: Default distance of the tendons from the backbone (mm).
DEFAULT_TENDON_RADIUS: float = 8.0

#: The float64 arrays every function returns.
FloatArray = NDArray[np.float64]


def _flat(*args: ArrayLike) -> Tuple[Tuple[int, ...], List[NDArray[Any]]]:
    """Broadcasts the arguments to float64 arrays; returns (shape, raveled arrays)."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
    shape: Tuple[int, ...] = arrays[0].shape
    return shape, [np.ascontiguousarray(a).ravel() for a in arrays]


def section_transform(theta: ArrayLike, phi: ArrayLike, arc_length: ArrayLike) -> FloatArray:
    """Homogeneous end transform of a section, shape ``(..., 4, 4)``.

    The rotation is ``Rz(φ)·Ry(θ)·Rz(−φ)``; its third column is the arc's end tangent.
    """
    shape, (t, p, l) = _flat(theta, phi, arc_length)
    return _crrt._kin_section_transform(t, p, l).reshape(shape + (4, 4))


def arc_point(
    theta: ArrayLike, phi: ArrayLike, arc_length: ArrayLike, s: ArrayLike
) -> FloatArray:
    """Point at arc length ``s`` along a section, in its base frame, shape ``(..., 3)``."""
    shape, (t, p, l, ss) = _flat(theta, phi, arc_length, s)
    return _crrt._kin_arc_point(t, p, l, ss).reshape(shape + (3,))


def tendon_lengths(
    theta: ArrayLike,
    phi: ArrayLike,
    arc_length: ArrayLike,
    tendon_radius: ArrayLike = DEFAULT_TENDON_RADIUS,
) -> FloatArray:
    """Lengths of the three tendons (Eq. 8), shape ``(..., 3)``:
    ``L_i = L + r·θ·cos(φ + π/2 − (i−1)·2π/3)``."""
    shape, (t, p, l, r) = _flat(theta, phi, arc_length, tendon_radius)
    return _crrt._kin_tendon_lengths(t, p, l, r).reshape(shape + (3,))


def tendon_deltas(
    theta: ArrayLike, phi: ArrayLike, tendon_radius: ArrayLike = DEFAULT_TENDON_RADIUS
) -> FloatArray:
    """Length changes of the three tendons (Eqs. 4–5), shape ``(..., 3)``; they sum to 0."""
    return tendon_lengths(theta, phi, 0.0, tendon_radius)


def bend_from_tendons(
    lengths: ArrayLike, tendon_radius: ArrayLike = DEFAULT_TENDON_RADIUS
) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """Inverse of :func:`tendon_lengths` (Eq. 9): ``(theta, phi, arc_length)`` arrays of
    shape ``(...)`` from tendon lengths of shape ``(..., 3)``. ``phi`` is in (−π, π]
    and 0 where ``theta`` is 0."""
    triples = np.asarray(lengths, dtype=np.float64)
    if triples.ndim == 0 or triples.shape[-1] != 3:
        raise _crrt.InputError(
            f"invalid parameter `lengths`: expected shape (..., 3) (three tendons), "
            f"got {triples.shape}"
        )
    lead = triples.shape[:-1]
    r = np.broadcast_to(np.asarray(tendon_radius, dtype=np.float64), lead)
    out = _crrt._kin_bend_from_tendons(
        triples.reshape(-1, 3), np.ascontiguousarray(r).ravel()
    )
    out = out.reshape(lead + (3,))
    return out[..., 0], out[..., 1], out[..., 2]


def bend_from_transform(transform: ArrayLike) -> Tuple[FloatArray, FloatArray]:
    """Pose parameters ``(theta, phi)`` of section transforms of shape ``(..., 4, 4)``
    (Eq. 7, with atan2); the inverse of :func:`section_transform`."""
    frames = np.asarray(transform, dtype=np.float64)
    if frames.ndim < 2 or frames.shape[-2:] != (4, 4):
        raise _crrt.InputError(
            f"invalid parameter `transform`: expected shape (..., 4, 4), got {frames.shape}"
        )
    lead = frames.shape[:-2]
    out = _crrt._kin_bend_from_transform(frames.reshape(-1, 4, 4)).reshape(lead + (2,))
    return out[..., 0], out[..., 1]


def planar_section_end(
    pose: ArrayLike, connector_length: ArrayLike, arc_length: ArrayLike, beta: ArrayLike
) -> FloatArray:
    """End pose ``[x, y, heading]`` of a planar section (a straight connector, then an arc
    of length ``arc_length`` bent by ``beta``) from ``pose`` of shape ``(..., 3)``."""
    start = np.asarray(pose, dtype=np.float64)
    if start.ndim == 0 or start.shape[-1] != 3:
        raise _crrt.InputError(
            f"invalid parameter `pose`: expected shape (..., 3) (x, y, heading), got {start.shape}"
        )
    shape = np.broadcast_shapes(
        start.shape[:-1], np.shape(connector_length), np.shape(arc_length), np.shape(beta)
    )
    poses = np.broadcast_to(start, shape + (3,)).reshape(-1, 3)
    _, (c, l, b) = _flat(
        np.broadcast_to(connector_length, shape),
        np.broadcast_to(arc_length, shape),
        np.broadcast_to(beta, shape),
    )
    return _crrt._kin_planar_section_end(np.ascontiguousarray(poses), c, l, b).reshape(
        shape + (3,)
    )


def planar_arc_end(pose: ArrayLike, arc_length: ArrayLike, beta: ArrayLike) -> FloatArray:
    """End pose of a planar arc from ``pose`` (``(..., 3)``): position
    ``(x, y) + (L/β)(sin(ψ+β) − sin ψ, cos ψ − cos(ψ+β))`` and heading ψ + β."""
    return planar_section_end(pose, 0.0, arc_length, beta)


def from_planar(beta: ArrayLike) -> Tuple[FloatArray, FloatArray]:
    """``(theta, phi)`` of signed planar bends β: θ = |β|, φ = 0 (β ≥ 0) or π (β < 0)."""
    shape, (b,) = _flat(beta)
    out = _crrt._kin_from_planar(b).reshape(shape + (2,))
    return out[..., 0], out[..., 1]


def to_planar(theta: ArrayLike, phi: ArrayLike) -> FloatArray:
    """Signed planar bend β of ``(theta, phi)``, NaN where the bend leaves the map plane
    (φ not within 1e-9 of 0 or ±π and θ ≠ 0). Inverse of :func:`from_planar`."""
    shape, (t, p) = _flat(theta, phi)
    return _crrt._kin_to_planar(t, p).reshape(shape)


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Angles wrapped into (−π, π] (non-finite values unchanged)."""
    shape, (a,) = _flat(angle)
    return _crrt._kin_wrap_angle(a).reshape(shape)
