"""Which triangles of a wall mesh the simulation needs: those that touch a box around the drawing.

A vertex test ("keep faces with a vertex near the drawing") drops the large triangles of a
CAD-style mesh whose vertices all lie far away although the triangle passes right through the
drawing (a column meshed with vertices only at its foot and its top); the exact triangle–box
overlap test below keeps them.
"""

from __future__ import annotations

import numpy as np


def triangles_box_overlap(triangles: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether each triangle (F, 3, 3) (metres) meets the axis-aligned box [lo, hi] (3,), as a
    boolean (F,).

    Separating-axis test: a triangle and a box are disjoint exactly when their projections are
    disjoint on one of the 13 candidate axes (the box's 3 face normals, the triangle's normal and
    the 9 cross products of the box's and the triangle's edge directions). Touching counts as
    overlap. Degenerate (zero-area) triangles are tested by their edges and bounding box.
    """
    tri = np.asarray(triangles, float)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    v = tri - centre                                       # (F, 3, 3), box centred at the origin
    keep = np.all(v.min(axis=1) <= half, axis=1) & np.all(v.max(axis=1) >= -half, axis=1)
    edges = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)  # (F, 3, 3)
    normal = np.cross(edges[:, 0], edges[:, 1])
    axes = [normal] + [np.cross(np.eye(3)[a], edges[:, e]) for a in range(3) for e in range(3)]
    for axis in axes:                                      # axis (F, 3); a zero axis separates nothing
        p = np.einsum("fkj,fj->fk", v, axis)               # the three vertices projected (F, 3)
        r = np.abs(axis) @ half                            # the box's projected half-width (F,)
        keep &= (p.min(axis=1) <= r) & (p.max(axis=1) >= -r)
    return keep
