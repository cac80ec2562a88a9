"""Ordering: pen-down runs of one base (shorter pen-up travel), and base poses along the wall.

A run is a pen-down polyline given by its first and last point; it may be drawn reversed.
The pen-up travel of an order is the sum of straight distances from each run's exit point to
the next run's entry point. :func:`order_runs` is nearest neighbour followed by 2-opt moves on
oriented runs (a reversed block of runs is also flipped run by run) — the idea of vpype's
``linesort``, written here for numpy.
"""

from __future__ import annotations

import time

import numpy as np


def pen_up_length(starts: np.ndarray, ends: np.ndarray, order=None, reversed_=None) -> float:
    """Pen-up travel (same units as the points) of drawing the runs in ``order``.

    starts, ends : (R, d) first and last point of each run (as stored, not reversed)
    order : (R,) int permutation (default: input order); reversed_ : (R,) bool (default: none)
    """
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    n = len(starts)
    if n < 2:
        return 0.0
    order = np.arange(n) if order is None else np.asarray(order)
    rev = np.zeros(n, dtype=bool) if reversed_ is None else np.asarray(reversed_, dtype=bool)
    entry = np.where(rev[:, None], ends, starts)[order]
    exit_ = np.where(rev[:, None], starts, ends)[order]
    return float(np.linalg.norm(entry[1:] - exit_[:-1], axis=1).sum())


def nearest_neighbor(starts: np.ndarray, ends: np.ndarray, first: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Greedy tour: from the exit of the last run, the nearest unvisited run end (either end).

    Returns (order (R,) int, reversed (R,) bool, indexed by run).
    """
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    n = len(starts)
    order = np.empty(n, dtype=np.int64)
    rev = np.zeros(n, dtype=bool)
    if n == 0:
        return order, rev
    visited = np.zeros(n, dtype=bool)
    current = first
    order[0] = current
    visited[current] = True
    here = ends[current]
    for k in range(1, n):
        d_start = np.linalg.norm(starts - here, axis=1)
        d_end = np.linalg.norm(ends - here, axis=1)
        d_start[visited] = np.inf
        d_end[visited] = np.inf
        i_s, i_e = int(np.argmin(d_start)), int(np.argmin(d_end))
        if d_end[i_e] < d_start[i_s]:
            current, rev[i_e] = i_e, True
            here = starts[i_e]
        else:
            current = i_s
            here = ends[i_s]
        order[k] = current
        visited[current] = True
    return order, rev


def two_opt(starts: np.ndarray, ends: np.ndarray, order: np.ndarray, rev: np.ndarray, *,
            max_passes: int = 20, time_budget: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Improve an oriented tour by reversing blocks of runs (each run in the block flips).

    Reversing positions i..j replaces the links exit[i-1]→entry[i] and exit[j]→entry[j+1] by
    exit[i-1]→exit[j] and entry[i]→entry[j+1]. The tour is open (no link before the first run
    or after the last). Each pass tries every i with all j at once (numpy); stops when a pass
    finds no gain, after ``max_passes`` or after ``time_budget`` seconds.
    """
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    order = np.array(order, dtype=np.int64)
    rev = np.array(rev, dtype=bool)
    n = len(order)
    if n < 2:
        return order, rev
    deadline = time.perf_counter() + time_budget
    for _ in range(max_passes):
        improved = False
        for i in range(n):
            r = rev[order]
            entry = np.where(r[:, None], ends[order], starts[order])
            exit_ = np.where(r[:, None], starts[order], ends[order])
            j = np.arange(i, n)
            if i > 0:
                old_in = np.linalg.norm(exit_[i - 1] - entry[i])
                new_in = np.linalg.norm(exit_[i - 1] - exit_[j], axis=1)
            else:
                old_in, new_in = 0.0, np.zeros(len(j))
            has_next = j + 1 < n
            nxt = np.minimum(j + 1, n - 1)
            old_out = np.where(has_next, np.linalg.norm(exit_[j] - entry[nxt], axis=1), 0.0)
            new_out = np.where(has_next, np.linalg.norm(entry[i] - entry[nxt], axis=1), 0.0)
            gain = (old_in + old_out) - (new_in + new_out)
            best = int(np.argmax(gain))
            if gain[best] > 1e-12:
                k = i + best
                block = order[i:k + 1][::-1].copy()
                order[i:k + 1] = block
                rev[block] = ~rev[block]
                improved = True
            if time.perf_counter() > deadline:
                return order, rev
        if not improved:
            break
    return order, rev


def order_runs(starts: np.ndarray, ends: np.ndarray, *, time_budget: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """A short pen-up order of runs: nearest neighbour from each of a few first runs, then 2-opt.

    starts, ends : (R, 3) world positions of each run's first and last point, metres
    Returns (order (R,) int, reversed (R,) bool indexed by run); never longer than input order.
    """
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    n = len(starts)
    identity = (np.arange(n), np.zeros(n, dtype=bool))
    if n < 2:
        return identity
    order, rev = nearest_neighbor(starts, ends, first=0)
    order, rev = two_opt(starts, ends, order, rev, time_budget=time_budget)
    if pen_up_length(starts, ends, order, rev) > pen_up_length(starts, ends):
        return identity
    return order, rev


def wall_direction(points_xy: np.ndarray) -> np.ndarray:
    """Unit principal direction (2,) of points in the floor plane, with a fixed sign
    (positive x component; positive y when x is ~0)."""
    pts = np.asarray(points_xy, dtype=float)
    if len(pts) < 2:
        return np.array([1.0, 0.0])
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    d = vt[0]
    if d[0] < -1e-9 or (abs(d[0]) <= 1e-9 and d[1] < 0):
        d = -d
    return d / np.linalg.norm(d)


def order_bases(centres_xy: np.ndarray, wall_xy: np.ndarray) -> np.ndarray:
    """Execution order of base poses: sorted along the wall's principal direction.

    centres_xy : (J, 2) a point per base (its coverage circle centre), metres
    wall_xy : (n, 2) the wall's points in the floor plane
    """
    d = wall_direction(wall_xy)
    key = np.asarray(centres_xy, dtype=float) @ d
    return np.argsort(key, kind="stable")
