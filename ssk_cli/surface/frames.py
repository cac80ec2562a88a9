"""Pen frames on a surface: orthonormal frames whose z axis points into the wall.

Convention (SPEC): the pen frame's z axis is ``-normal`` (into the surface), its x axis is
the surface's horizontal tangent, oriented to the right as seen from the drawing side
(``x = normalise(world_up x normal)``), and ``y = z x x`` completes a right-handed frame.
Quaternions are (x, y, z, w), as pybullet uses them; the rotation algebra is in ``ssk_cli.geometry``.
"""

from __future__ import annotations

import numpy as np

from ..geometry import axis_angle_quat, matrix_to_quat, quat_multiply, quat_to_matrix

WORLD_UP = np.array([0.0, 0.0, 1.0])
#: below this |world_up x n| (sine of the angle to vertical) the horizontal tangent is undefined
VERTICAL_SINE = 1e-3


def _unit_rows(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-normalised copy of ``vectors`` (N,3) and the row norms (N,); zero rows stay zero."""
    norms = np.linalg.norm(vectors, axis=1)
    safe = np.where(norms > 0.0, norms, 1.0)
    return vectors / safe[:, None], norms


def tangent_x_axes(normals: np.ndarray, tangent_hint: np.ndarray | None = None) -> np.ndarray:
    """Pen-frame x axes (N,3), unit, perpendicular to ``normals`` (N,3, unit).

    The horizontal tangent ``world_up x n`` (to the right, seen from the side ``n`` points
    to). Where ``n`` is (nearly) vertical that is undefined, and the hint (N,3) or (3,) —
    e.g. the 3-D direction of the drawing's +u — projected onto the tangent plane is used;
    then world +x, then world +y.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    x, norms = _unit_rows(np.cross(WORLD_UP, n))
    todo = norms < VERTICAL_SINE
    fallbacks = []
    if tangent_hint is not None:
        fallbacks.append(np.broadcast_to(np.asarray(tangent_hint, dtype=float), n.shape))
    fallbacks += [np.broadcast_to(np.array([1.0, 0.0, 0.0]), n.shape),
                  np.broadcast_to(np.array([0.0, 1.0, 0.0]), n.shape)]
    for hint in fallbacks:
        if not todo.any():
            break
        h = hint[todo]
        nt = n[todo]
        projected = h - np.sum(h * nt, axis=1)[:, None] * nt
        unit, pn = _unit_rows(projected)
        ok = pn > VERTICAL_SINE
        rows = np.flatnonzero(todo)[ok]
        x[rows] = unit[ok]
        todo[rows] = False
    return x


def frame_matrices(normals: np.ndarray, tangent_hint: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrices (N,3,3) whose columns are the pen frame's x, y, z axes (z = -n)."""
    n, _ = _unit_rows(np.asarray(normals, dtype=float).reshape(-1, 3))
    x = tangent_x_axes(n, tangent_hint)
    z = -n
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=2)


def pen_frames(normals: np.ndarray, tangent_hint: np.ndarray | None = None) -> np.ndarray:
    """Pen-frame quaternions (N,4) as (x, y, z, w) for unit surface ``normals`` (N,3).

    ``tangent_hint`` (N,3) or (3,): the x direction to use where the normal is vertical.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    if len(n) == 0:
        return np.zeros((0, 4))
    return sign_continuous(matrix_to_quat(frame_matrices(n, tangent_hint)))


def sign_continuous(quaternions: np.ndarray) -> np.ndarray:
    """Quaternions (N,4) with signs flipped so that consecutive ones have q_i · q_(i-1) ≥ 0
    (q and −q are the same rotation; this keeps interpolation between neighbours short)."""
    q = np.array(quaternions, dtype=float).reshape(-1, 4)
    if len(q) < 2:
        return q
    flips = np.sum(q[1:] * q[:-1], axis=1) < 0
    parity = np.r_[1.0, np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)]
    return q * parity[:, None]


def pen_axes(quaternions: np.ndarray) -> np.ndarray:
    """The pen-frame z axes (N,3) (pointing into the surface) of quaternions (N,4) (x,y,z,w)."""
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    if len(q) == 0:
        return np.zeros((0, 3))
    return quat_to_matrix(q)[:, :, 2]


def rotate_about_pen_axis(quaternions: np.ndarray, angle: float | np.ndarray) -> np.ndarray:
    """Quaternions (N,4) turned by ``angle`` (radians, scalar or (N,)) about their own z axis.

    The pen axis stays fixed; useful to pick the wrist angle of an axisymmetric pen.
    """
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    if len(q) == 0:
        return q.copy()
    angles = np.broadcast_to(np.asarray(angle, dtype=float), (len(q),))
    spin = axis_angle_quat(np.array([0.0, 0.0, 1.0]), angles)
    return quat_multiply(_unit(q), spin)


def tilt_pen(quaternions: np.ndarray, tilt: float, azimuth: float = 0.0) -> np.ndarray:
    """Quaternions (N,4) whose pen axis is tilted by ``tilt`` (radians) away from the normal.

    The tilt axis lies in the frame's xy-plane at ``azimuth`` (radians from x).
    """
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    if len(q) == 0:
        return q.copy()
    axis = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    return quat_multiply(_unit(q), axis_angle_quat(axis, tilt))


def _unit(q: np.ndarray) -> np.ndarray:
    """Quaternions (N,4) scaled to unit length."""
    return q / np.linalg.norm(q, axis=1, keepdims=True)
