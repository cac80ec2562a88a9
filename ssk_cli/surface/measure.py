"""Measures of how faithfully a placed drawing keeps its lengths on the wall."""

from __future__ import annotations

import numpy as np

from ..artifacts import Poses


def straight_stroke_stretch(poses: Poses, *, window: float = 0.03, straightness: float = 0.999,
                            paper_scale: float = 1.0) -> float:
    """Worst relative length error of straight drawn lines, over windows along them.

    For every stroke whose paper-space polyline is straight (chord ≥ ``straightness`` × length),
    each run of consecutive poses spanning ``window`` metres on paper is compared with its
    length on the wall (3-D polyline). Returns max |wall / (paper · paper_scale) − 1| (0 = exact).

    poses : placed poses (``xy`` paper space, ``position`` world, metres)
    window : paper length of the compared pieces, metres (a grid cell side or a few)
    """
    stroke = poses.stroke
    cuts = np.flatnonzero(np.diff(stroke)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [len(stroke)]])
    worst = 0.0
    for a, b in zip(starts, ends):
        if b - a < 2:
            continue
        xy, xyz = poses.xy[a:b], poses.position[a:b]
        paper_steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        paper_len = paper_steps.sum()
        if paper_len <= 0 or np.linalg.norm(xy[-1] - xy[0]) < straightness * paper_len:
            continue
        wall_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        paper_cum = np.concatenate([[0.0], np.cumsum(paper_steps)])
        span = min(window, paper_len)
        j = np.searchsorted(paper_cum, paper_cum + span - 1e-12)
        ok = j < len(paper_cum)
        i, j = np.flatnonzero(ok), j[ok]
        if i.size == 0:
            continue
        ratio = (wall_cum[j] - wall_cum[i]) / ((paper_cum[j] - paper_cum[i]) * paper_scale)
        worst = max(worst, float(np.max(np.abs(ratio - 1.0))))
    return worst


def stroke_length_error(poses: Poses, truth) -> float:
    """Worst relative length error of whole strokes measured on a reference wall.

    Each pose is moved onto ``truth`` (a Surface: the exact wall the placed one approximates,
    e.g. before noise was added) along the normal of its nearest vertex; each stroke's 3-D
    polyline length there is compared with its paper length. Returns max |wall / paper − 1|.
    """
    from scipy.spatial import cKDTree

    _, near = cKDTree(truth.vertices).query(poses.position)
    n = truth.vertex_normals[near]
    snapped = poses.position - np.einsum("ij,ij->i", poses.position - truth.vertices[near], n)[:, None] * n
    worst = 0.0
    for s in np.unique(poses.stroke):
        rows = poses.stroke == s
        paper = np.linalg.norm(np.diff(poses.xy[rows], axis=0), axis=1).sum()
        wall = np.linalg.norm(np.diff(snapped[rows], axis=0), axis=1).sum()
        if paper > 0:
            worst = max(worst, abs(wall / paper - 1.0))
    return worst
