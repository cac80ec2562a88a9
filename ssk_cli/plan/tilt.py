"""Pen tilt: poses drawn with the pen tilted from −normal, within a cone, where only a tilted pen
holds the pose's model-error margin (cover's margin search, :func:`.margin.best_margins`).

The tilts tried are a small fixed set, the same for every base, so a pose has one pen axis
whatever base draws it: ``TILT_STEPS`` angles evenly up to the cone's half-angle, and at each
angle four directions in the wall's tangent plane — up (world z projected onto the tangent plane:
the pen's back end lower, the wrist lower, for poses above the arm's reach), down, and the two
horizontal ones. A fixed set (rather than the IK solving for the axis within the cone) keeps the
search deterministic and each pose's axis the same for the pose, its ±margin tips along the normal
and its hop, which the IK verifies with one axis; the smallest angle that wins is kept.

Shapes: normals and axes (N, 3) unit, world frame; the pen axis points into the wall (−normal
untilted); quaternions (N, 4) (x, y, z, w) with the frame's z the pen axis.
"""

from __future__ import annotations

import numpy as np

from .. import tolerances as T

#: tilt angles tried: this many, evenly spaced up to the cone (5, 10, 15 deg for the 15 deg cone)
TILT_STEPS = T.TILT_STEPS


def tangent_directions(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(up, side) (N, 3) unit tangents of surfaces with unit ``normals`` (N, 3): world z
    projected onto the tangent plane (world x where the normal is vertical), and normal × up."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    up = np.array([0.0, 0.0, 1.0]) - n[:, 2:3] * n
    flat = np.linalg.norm(up, axis=1) < 1e-6
    if flat.any():
        up[flat] = np.array([1.0, 0.0, 0.0]) - n[flat, 0:1] * n[flat]
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    side = np.cross(n, up)
    return up, side / np.linalg.norm(side, axis=1, keepdims=True)


def candidate_axes(normals: np.ndarray, max_tilt_deg: float, steps: int = TILT_STEPS) -> list[tuple[float, np.ndarray]]:
    """The pen axes tried, smallest tilt first: [(angle deg, axes (N, 3))] — (0, −normal), then
    for each of ``steps`` angles up to ``max_tilt_deg`` the axes tilted up, down, and to either
    side (:func:`tangent_directions`). ``max_tilt_deg`` 0: −normal alone."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    out = [(0.0, -n)]
    if max_tilt_deg <= 0 or steps < 1:
        return out
    up, side = tangent_directions(n)
    for k in range(1, int(steps) + 1):
        deg = float(max_tilt_deg) * k / int(steps)
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        for d in (up, -up, side, -side):
            out.append((deg, -c * n + s * d))
    return out


def tilt_degrees(normals: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """(N,) deg: the angle between each pen axis and −normal."""
    n, a = np.asarray(normals, dtype=float).reshape(-1, 3), np.asarray(axes, dtype=float).reshape(-1, 3)
    cos = -np.einsum("ij,ij->i", n, a) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(n, axis=1), 1e-12)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def tilted_quaternions(quaternions: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Pen frames (N, 4) whose z is ``axes`` (N, 3): each frame of ``quaternions`` (N, 4) turned by
    the smallest rotation taking its z onto the axis (the roll about the pen kept as near as that
    allows). Rows whose z already is the axis (within 1e-12 rad) are returned as they are, bit for bit."""
    from ..geometry import axis_angle_quat, quat_multiply, quat_to_matrix

    q = np.array(quaternions, dtype=float).reshape(-1, 4)
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    z = quat_to_matrix(q)[:, :, 2]
    turn = np.cross(z, a)
    sin = np.linalg.norm(turn, axis=1)
    angle = np.arctan2(sin, np.einsum("ij,ij->i", z, a))
    move = angle > 1e-12
    if move.any():
        k = turn[move] / np.maximum(sin[move, None], 1e-300)
        q[move] = quat_multiply(axis_angle_quat(k, angle[move]), q[move])
    return q


def plan_frames(plan) -> np.ndarray:
    """(N, 4) the pen frames a plan's poses are drawn with: the poses' quaternions, tilted onto
    the plan's ``pose_axis`` where it has one (:func:`tilted_quaternions`)."""
    if getattr(plan, "pose_axis", None) is None:
        return plan.poses.quaternion
    return tilted_quaternions(plan.poses.quaternion, plan.pose_axis)


def tilt_summary(normals: np.ndarray, axes: np.ndarray | None) -> dict:
    """{"tilted": count of poses tilted more than 0.01 deg, "max": deg, "p95": deg of the tilted
    poses' 95th percentile (0 when none)} of pen ``axes`` (N, 3) (None: none tilted)."""
    if axes is None:
        return {"tilted": 0, "max": 0.0, "p95": 0.0}
    deg = tilt_degrees(normals, axes)
    tilted = deg[deg > 0.01]
    if not tilted.size:
        return {"tilted": 0, "max": 0.0, "p95": 0.0}
    return {"tilted": int(tilted.size), "max": float(tilted.max()), "p95": float(np.percentile(tilted, 95))}


def ramped_axes(positions: np.ndarray, normals: np.ndarray, stroke: np.ndarray, axes: np.ndarray,
                rate_deg_per_m: float) -> np.ndarray:
    """(N, 3) pen axes whose tilt changes along each stroke by at most ``rate_deg_per_m`` deg per
    metre of path: each pose's tilt raised to the largest of its own and every other pose's of
    its stroke less ``rate`` × the path between them (a running maximum forward and backward, the
    direction — the tangent component of the axis — taken from the pose it comes from, put into
    this pose's tangent plane). Poses whose tilt is not raised keep their axis bit for bit; a
    stroke without a tilted pose is left alone. positions, normals, axes (N, 3); stroke (N,)
    non-decreasing."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    a = np.asarray(axes, dtype=float).reshape(-1, 3)
    out = a.copy()
    theta = tilt_degrees(n, a)
    flat = a + np.einsum("ij,ij->i", a, n)[:, None] * n            # the tilt's tangent component
    size = np.linalg.norm(flat, axis=1)
    d = np.where(size[:, None] > 1e-12, flat / np.maximum(size, 1e-12)[:, None], 0.0)
    stroke = np.asarray(stroke)
    for s in np.unique(stroke[theta > 0.01]):
        idx = np.flatnonzero(stroke == s)
        step = np.r_[0.0, np.linalg.norm(np.diff(positions[idx], axis=0), axis=1)]
        best, src = theta[idx].copy(), idx.copy()
        for order in (range(1, len(idx)), range(len(idx) - 2, -1, -1)):
            for k in order:
                prev = k - 1 if order.step > 0 else k + 1
                ds = step[k] if order.step > 0 else step[k + 1]
                carry = best[prev] - rate_deg_per_m * ds
                if carry > best[k] + 1e-9:
                    best[k], src[k] = carry, src[prev]
        for k, i in enumerate(idx):
            if src[k] == i or best[k] <= theta[i] + 1e-9:
                continue
            t = d[src[k]] - (d[src[k]] @ n[i]) * n[i]
            if np.linalg.norm(t) < 1e-9:
                continue
            t /= np.linalg.norm(t)
            c, s_ = np.cos(np.radians(best[k])), np.sin(np.radians(best[k]))
            out[i] = -c * n[i] + s_ * t
    return out
