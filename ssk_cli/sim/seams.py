"""Seams: where one stroke is split between two base poses, how well its two inked halves meet.

A seam is a pair of pen-down runs of ``sequence`` that draw consecutive poses of one stroke
from different base visits. Its misalignment is measured on the ink (on the true wall): each
half's ink within SEAM_WINDOW of path from the split is compared with the planned path; the
*step* is the difference of the two halves' mean offsets across the path (in the wall's tangent
plane), the *gap change* is how much farther apart (or overlapping) the two halves' inked ends
are along the path than planned. The seam error is their length together.
"""

from __future__ import annotations

import numpy as np

from .. import artifacts as A
from .. import tolerances as T


def seams(plan: A.Plan) -> list[tuple[int, int]]:
    """(run a, run b) row pairs of ``plan.sequence`` where run a ends at pose i and run b starts
    at pose i + 1 of the same stroke, drawn from different base visits."""
    seq = plan.sequence
    order = np.argsort(seq[:, 1], kind="stable")
    stroke = plan.poses.stroke
    out = []
    for a, b in zip(order[:-1], order[1:]):
        last, first = int(seq[a, 2]), int(seq[b, 1])
        if first == last + 1 and stroke[last] == stroke[first] and seq[a, 0] != seq[b, 0]:
            out.append((int(a), int(b)))
    return out


def _closest_on_path(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (n, 3) on polyline ``path`` (k, 3) to ``points`` (n, 3) and their arc length (n,) m."""
    a, b = path[:-1], path[1:]
    d = b - a
    L = np.einsum("kd,kd->k", d, d)
    t = np.clip(np.einsum("nkd,kd->nk", points[:, None, :] - a, d) / np.where(L > 0, L, 1.0), 0.0, 1.0)
    foot = a + t[..., None] * d
    best = np.argmin(np.linalg.norm(points[:, None, :] - foot, axis=2), axis=1)
    rows = np.arange(len(points))
    cum = np.concatenate([[0.0], np.cumsum(np.sqrt(L))])
    return foot[rows, best], cum[best] + t[rows, best] * np.sqrt(L[best])


def seam_misalignment(plan: A.Plan, ink: np.ndarray, ink_point: np.ndarray, a: int, b: int,
                      window: float = T.SEAM_WINDOW) -> tuple[float, float]:
    """(step across the path m, change of the along-path gap m) at the seam of runs a → b.

    ink (M, 3) and ink_point (M,) as in a Run. NaN when either half has fewer than 3 ink
    samples within ``window`` m of path from the split."""
    seq, poses = plan.sequence, plan.poses
    last, first = int(seq[a, 2]), int(seq[b, 1])
    idx = np.flatnonzero(poses.stroke == poses.stroke[last])
    path = poses.position[idx]
    k = int(np.searchsorted(idx, last))                    # path[k] = last pose of a, path[k+1] = first of b
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    s_a, s_b = cum[k], cum[k + 1]
    t = path[k + 1] - path[k]
    t = t / (np.linalg.norm(t) or 1.0)
    n = poses.normal[last]
    across = np.cross(n, t)
    # only the path and ink near the split (bounded memory on long strokes)
    # (a base error moves a half by centimetres: keep the path as far as a correction may reach)
    reach = 3 * window + T.LOCALIZE_MAX_CORRECTION[0]
    j0 = int(np.searchsorted(cum, s_a - reach, side="left"))
    j1 = int(np.searchsorted(cum, s_b + reach, side="right"))
    j0, j1 = max(0, min(j0, k) - 1), min(len(path), max(j1, k + 2) + 1)
    sub = path[j0:j1]
    offsets, extent = [], []
    for lo, hi, is_a in ((max(int(seq[a, 1]), idx[j0]), last, True), (first, min(int(seq[b, 2]), idx[j1 - 1]), False)):
        sel = (ink_point >= lo) & (ink_point <= hi)
        foot, s = _closest_on_path(ink[sel], sub)
        s = s + cum[j0]
        if len(s) < 3:
            return float("nan"), float("nan")
        # the half's own inked end (wherever the base error put it), ``window`` m of it
        near = s >= s.max() - window if is_a else s <= s.min() + window
        if near.sum() < 3:
            return float("nan"), float("nan")
        offsets.append(float(np.mean((ink[sel][near] - foot[near]) @ across)))
        extent.append(float(s[near].max() if is_a else s[near].min()))
    return offsets[1] - offsets[0], (extent[1] - extent[0]) - (s_b - s_a)


def seam_errors(plan: A.Plan, ink: np.ndarray, ink_point: np.ndarray) -> np.ndarray:
    """Misalignment (S,) m of each seam of :func:`seams`: the length of (step, gap change)."""
    out = [np.hypot(*seam_misalignment(plan, ink, ink_point, a, b)) for a, b in seams(plan)]
    return np.asarray(out, float)
