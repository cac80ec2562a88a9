"""stipple-tsp: weighted Voronoi stippling joined by one short tour, drawn pen-down.

How many dots where: the tour through dots of local density ρ (per m²) is about
:data:`HEX`/√ρ long per dot (1.075 for a hexagonal arrangement, 0.97 measured on ours), so a
pen of width p drawing it puts down ink p·HEX·√ρ per area, and covers a little less where
lines touch (measured: c (1 − 0.1 c)); matching darkness d takes ρ = (c / (HEX p))² with
c = d / (1 − 0.1 d), and the dot
count is ∑ ρ·cell area (capped at :data:`~ssk_cli.tolerances.RASTER_MAX_STIPPLES`). Dots
start at cells drawn with probability ∝ ρ (seeded), then ``iterations`` Lloyd steps move each
dot to the centroid of its Voronoi cell (cells assigned by a scipy KD-tree) weighted by ρ²:
a centroidal Voronoi tessellation of weight w has dot density ∝ w^½ in 2-D (Gersho), so
weighting by ρ² keeps the density ∝ ρ while spacing the dots evenly (blue noise).
The tour (:func:`tour.order_items`, greedy + 2-opt + Or-opt) is cut where a hop is longer than
:data:`JUMP` pen widths (the pen lifts over paper rather than drawing a line across it).
"""

from __future__ import annotations

import warnings

import numpy as np

from ... import tolerances
from ...errors import SskWarning
from .tone import ToneMap

HEX = 0.97                 # tour length per dot x sqrt(density), measured on Lloyd-relaxed dots (hexagonal: 1.075)
OVERLAP = 0.1              # a tour of ink coverage c covers about c (1 - OVERLAP c): its lines touch in dark tones
JUMP = 12.0                # hops longer than this many pen widths lift the pen
ITERATIONS = 5             # Lloyd steps (the start is already drawn ∝ ρ: few are needed)
LLOYD_CELLS = 2_000_000    # cells of the grid the Voronoi centroids are taken on (at most)
LLOYD_CELL = 0.7          # their side, pen widths (the darkest dots are ~1 pen width apart)


def stipple_points(tone: ToneMap, pen_width: float, seed: int = 0,
                   iterations: int = ITERATIONS) -> np.ndarray:
    """Dot positions (n, 2) metres for ``tone``; see the module docstring."""
    grid = tone.at_cell(LLOYD_CELL * pen_width, max_cells=LLOYD_CELLS)
    d = np.where(grid.darkness < tolerances.RASTER_MIN_DARKNESS, 0.0, grid.darkness).ravel()
    ny, nx = grid.darkness.shape
    cell_area = (tone.width / nx) * (tone.height / ny)
    ink = d / (1.0 - OVERLAP * d)             # the ink coverage that covers d after overlaps
    rho = (ink / (HEX * pen_width)) ** 2
    n = int(round(rho.sum() * cell_area))
    if n > tolerances.RASTER_MAX_STIPPLES:
        warnings.warn(f"stipple-tsp: {n:,} dots would match the tones at this pen width and size; drawing "
                      f"{tolerances.RASTER_MAX_STIPPLES:,} (lighter tones); a broader --pen-width needs fewer",
                      SskWarning)
        n = tolerances.RASTER_MAX_STIPPLES
    return relaxed_points(grid, rho, seed, iterations, n)


def relaxed_points(grid: ToneMap, rho: np.ndarray, seed: int = 0, iterations: int = ITERATIONS,
                   n: int | None = None, start: np.ndarray | None = None) -> np.ndarray:
    """n points (default ∑ ρ·cell area) (n, 2) metres at density ∝ ``rho`` (per m², one value a
    cell of ``grid``, row-major), blue noise: drawn ∝ ρ (seeded), then ``iterations`` Lloyd steps
    to the centroids of their Voronoi cells weighted by ρ² (see the module docstring); ``start``
    (m, 2) metres: begin from these points instead (n is then m)."""
    from scipy.spatial import cKDTree

    ny, nx = grid.darkness.shape
    if start is not None:
        n = len(start)
    elif n is None:
        n = int(round(rho.sum() * (grid.width / nx) * (grid.height / ny)))
    if n == 0:
        return np.zeros((0, 2))
    centres = grid.cell_centres()
    if start is not None:
        points = np.array(start, dtype=np.float64)
    else:
        rng = np.random.default_rng(seed)
        pick = rng.choice(len(rho), size=n, p=rho / rho.sum())
        size = np.array([grid.width / nx, grid.height / ny])
        points = centres[pick] + (rng.random((n, 2)) - 0.5) * size
    live = rho > 0
    xy, w = centres[live], rho[live] ** 2
    for _ in range(iterations):
        _, owner = cKDTree(points).query(xy, workers=-1)
        total = np.bincount(owner, w, minlength=n)
        has = total > 0
        cx = np.bincount(owner, w * xy[:, 0], minlength=n)
        cy = np.bincount(owner, w * xy[:, 1], minlength=n)
        points[has] = np.column_stack([cx[has] / total[has], cy[has] / total[has]])
    return points


def stipple_tour(points: np.ndarray, pen_width: float) -> list[np.ndarray]:
    """The dots joined by one short tour, cut at hops over :data:`JUMP` pen widths: polylines
    (m, 2) metres in drawing order (a lone dot is a one-point polyline)."""
    from .tour import order_items

    if len(points) == 0:
        return []
    order, _ = order_items(np.stack([points, points], axis=1), points=True)
    path = points[order]
    hop = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cuts = np.flatnonzero(hop > JUMP * pen_width) + 1
    return np.split(path, cuts)


def stipple(tone: ToneMap, pen_width: float, seed: int = 0) -> list[np.ndarray]:
    """stipple-tsp polylines for ``tone``."""
    return stipple_tour(stipple_points(tone, pen_width, seed), pen_width)
