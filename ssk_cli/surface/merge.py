"""Several registered scans of one wall as one cloud: what one station saw that another one
saw through.

A point p from station A is a *ghost* — a passer-by, a car, a ladder moved between setups, a
mis-registered sliver — when another station B looked in p's direction and its nearest return
there lies beyond p by more than ``margin``: B's beam passed through the place p claims to be
solid. Each station B's returns are binned by direction (azimuth, elevation) in cells of about
six of its own median angular point spacings (about 8 returns a cell for a
random scatter, 36 for a grid); a cell keeps its nearest return, so a cell straddling
a depth edge keeps the near side and never condemns a real point behind it (the test only
drops, conservatively). Points B could not have seen (no return of B in that direction) are
untouched. Cost: O(N x S) for S stations, a sort per station.

Overlaps are thinned afterwards by the cloud pipeline's own voxel grid (``--voxel``, or the
automatic thinning of big clouds), which evens the doubled density where stations overlap.
"""

from __future__ import annotations

import numpy as np

from .. import tolerances


def _direction_cells(offsets: np.ndarray, step: float):
    """(N,) int64 cell keys and (N,) ranges of the vectors ``offsets`` (N, 3) from a station,
    cells of ``step`` radians in azimuth (scaled by the elevation's cosine, so cells keep about
    the same solid angle) and elevation."""
    r = np.linalg.norm(offsets, axis=1)
    elevation = np.arcsin(np.clip(offsets[:, 2] / np.maximum(r, 1e-300), -1.0, 1.0))
    azimuth = np.arctan2(offsets[:, 1], offsets[:, 0])
    row = np.floor((elevation + np.pi / 2) / step).astype(np.int64)
    per_row = np.maximum(np.ceil(2 * np.pi * np.cos((row + 0.5) * step - np.pi / 2) / step), 1).astype(np.int64)
    column = np.floor((azimuth + np.pi) / (2 * np.pi) * per_row).astype(np.int64) % per_row
    return row * (int(2 * np.pi / step) + 2) + column, r


def angular_step(offsets: np.ndarray, *, sample: int = 20_000, seed: int = 0) -> float:
    """Six times the median angular spacing (radians) between a station's returns (N, 3)
    offsets: the nearest-neighbour distance over the range, from a random sample scaled to the
    whole count (a sheet's spacing shrinks as the square root of the density)."""
    from scipy.spatial import cKDTree

    n = len(offsets)
    pick = offsets if n <= sample else offsets[np.random.default_rng(seed).choice(n, sample, replace=False)]
    unit = pick / np.maximum(np.linalg.norm(pick, axis=1, keepdims=True), 1e-300)
    dist, _ = cKDTree(unit).query(unit, k=2)
    spacing = float(np.median(dist[:, 1])) * np.sqrt(len(pick) / n)
    return max(6.0 * spacing, 1e-5)


def seen_through(points: np.ndarray, station_of: np.ndarray, stations: np.ndarray,
                 margin: float | None = None) -> np.ndarray:
    """(N,) True at the points (N, 3), metres, that another station saw through: some station
    B != the point's own (``station_of`` (N,), -1 = unknown, never dropped) has its nearest
    return in the point's direction more than ``margin`` metres (default
    :data:`~ssk_cli.tolerances.GHOST_MARGIN`) beyond it."""
    margin = tolerances.GHOST_MARGIN if margin is None else float(margin)
    stations = np.asarray(stations, dtype=float)
    ghost = np.zeros(len(points), dtype=bool)
    if len(stations) < 2:
        return ghost
    for b, station in enumerate(stations):
        mine = station_of == b
        others = (station_of >= 0) & ~mine
        if mine.sum() < 10 or not others.any():
            continue
        offsets = points[mine] - station
        step = angular_step(offsets)
        key, r = _direction_cells(offsets, step)
        order = np.lexsort((r, key))
        key, r = key[order], r[order]
        first = np.concatenate([[True], key[1:] != key[:-1]])
        cell_key, cell_near = key[first], r[first]            # the nearest return per direction
        which = np.flatnonzero(others)
        their_key, their_r = _direction_cells(points[which] - station, step)
        slot = np.clip(np.searchsorted(cell_key, their_key), 0, len(cell_key) - 1)
        looked = cell_key[slot] == their_key
        ghost[which[looked & (cell_near[slot] > their_r + margin)]] = True
    return ghost
