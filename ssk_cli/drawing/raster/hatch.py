"""hatch: tone → bands of evenly spaced, crossed hatch lines, light tones as blue-noise dashes.

Why this shape (measured, benchmarks/bench_raster.py): seen from afar a pen drawing is its
rendering blurred by what the eye resolves (5.8 mm at 20 m); SSIM then punishes any pattern
that survives the blur far more than a small error of tone. A family of lines p wide every
k·p (k ≤ 3, p the pen width) fuses to a flat tone at that distance, a family every 4p or
sparser, or lines that start and stop at scattered places, does not. So:

1. The darkness d (on cells of half a pen width) is smoothed by a Gaussian of
   :data:`SMOOTH` pen widths (band edges then follow the image's iso-tone lines, not its
   pixel noise).
2. Where d ≥ :data:`LIGHT` it is quantised to the nearest (in sRGB-encoded tone, roughly
   perceptual) step of :data:`LADDER`: families A (45°), B (135°), C (90°) each drawing a
   regular fraction m/k of the lines at pitch p — line j drawn when ⌊(j+1)m/k⌋ > ⌊jm/k⌋,
   so its lines are evenly spaced — crossing to coverage 1 − ∏(1 − m/k). Lines end only at
   the band boundaries, which are iso-tone contours of the smoothed image.
3. Where :data:`~ssk_cli.tolerances.RASTER_MIN_DARKNESS` ≤ d < LIGHT (no family of lines is
   both that light and fine enough to fuse): dashes one pen width long at 45°, at a density
   ρ = d / a (a = p² (1 + π/4), a dash's inked area with its round ends), started by
   Floyd–Steinberg error diffusion of the expected counts on pen-width cells (an even start:
   SSIM 0.82 instead of 0.76 on the portrait) and spread by :data:`LLOYD` Lloyd steps
   (:func:`stipple.relaxed_points`).

Error bound of the tone: a band's coverage is the ladder step nearest to d (steps ≤ 1/6 of
coverage apart above 1/3, and exact for the dashes); runs are sampled every p/2 along a line
and gaps shorter than a pen width closed.
"""

from __future__ import annotations

import numpy as np

from ... import tolerances
from .tone import ToneMap

LIGHT = 1.0 / 3.0     # tones lighter than this are dashes (a family of lines that light is 6+ mm apart)
SMOOTH = 0.5          # Gaussian sigma of the tone before banding, pen widths
DASH = 1.0            # dash length, pen widths
LLOYD = 4             # Lloyd steps spreading the dashes (from an error-diffused start)
ANGLES = (45.0, 135.0, 90.0)   # families A, B, C, degrees from the x axis
# (A, B, C) fractions (m, k) of the pitch-p lines drawn: coverage 1/3, 1/2, 5/8, 7/10, 3/4, 5/6,
# 11/12, 1
LADDER = (((1, 3), (0, 1), (0, 1)), ((1, 2), (0, 1), (0, 1)), ((1, 2), (1, 4), (0, 1)),
          ((1, 2), (2, 5), (0, 1)), ((1, 2), (1, 2), (0, 1)), ((1, 2), (2, 3), (0, 1)),
          ((1, 2), (2, 3), (1, 2)), ((1, 1), (0, 1), (0, 1)))


def ladder_coverage() -> np.ndarray:
    """(len(LADDER),) the crossed coverage 1 − ∏(1 − m/k) of each step, increasing."""
    return np.array([1.0 - np.prod([1.0 - m / k for m, k in step]) for step in LADDER])


def bands(d: np.ndarray) -> np.ndarray:
    """Ladder step (int, −1: no lines) of each cell of darkness ``d`` (any shape): the nearest
    step in encoded tone where d ≥ LIGHT."""
    from .decode import linear_to_srgb

    levels = linear_to_srgb(1.0 - ladder_coverage()).astype(np.float64)   # decreasing
    e = linear_to_srgb(1.0 - d).astype(np.float64)
    mid = 0.5 * (levels[1:] + levels[:-1])
    step = np.searchsorted(-mid, -e)            # levels decrease: compare negated
    return np.where(d >= LIGHT, step, -1)


def hatch(tone: ToneMap, pen_width: float, seed: int = 0) -> list[np.ndarray]:
    """Hatch polylines (2 points each, metres) for ``tone``; see the module docstring."""
    from scipy.ndimage import gaussian_filter

    fine = tone.at_cell(pen_width / 2.0)
    d = gaussian_filter(fine.darkness.astype(np.float64), SMOOTH * pen_width / fine.cell, mode="nearest")
    step = bands(d)
    out = []
    for family, angle in enumerate(ANGLES):
        m = np.array([s[family][0] for s in LADDER] + [0])[step]
        k = np.array([s[family][1] for s in LADDER] + [1])[step]
        if np.any(m > 0):
            out += _family(m, k, tone.width, tone.height, pen_width, angle)
    light = np.where((d < LIGHT) & (d >= tolerances.RASTER_MIN_DARKNESS), d, 0.0)
    return out + dashes(ToneMap(light.astype(np.float32), tone.width, tone.height), pen_width, seed)


def dashes(tone: ToneMap, pen_width: float, seed: int = 0) -> list[np.ndarray]:
    """Dashes (2, 2) metres, :data:`DASH` pen widths long at 45°, covering ``tone``'s darkness
    (blue noise: started by error diffusion of the expected counts on pen-width cells, then
    :data:`LLOYD` Lloyd steps)."""
    import warnings

    from ...errors import SskWarning
    from .stipple import LLOYD_CELLS, relaxed_points

    grid = tone.at_cell(pen_width, max_cells=LLOYD_CELLS)
    area = pen_width ** 2 * (DASH + np.pi / 4.0)
    rho = grid.darkness.astype(np.float64).ravel() / area
    ny, nx = grid.darkness.shape
    n = int(round(rho.sum() * (grid.width / nx) * (grid.height / ny)))
    if n > tolerances.RASTER_MAX_STIPPLES:
        warnings.warn(f"hatch: {n:,} dashes would match the light tones at this pen width and size; drawing "
                      f"{tolerances.RASTER_MAX_STIPPLES:,} (lighter); a broader --pen-width needs fewer", SskWarning)
        n = tolerances.RASTER_MAX_STIPPLES
    if n > tolerances.RASTER_MAX_STIPPLES or n == 0:
        points = relaxed_points(grid, rho, seed, LLOYD, n)
    else:   # an even start (error diffusion of the expected counts): fewer Lloyd steps reach blue noise
        from . import _dash_kernels as K

        cell_area = (grid.width / nx) * (grid.height / ny)
        on = K.diffuse((rho * cell_area).reshape(ny, nx)).ravel()
        points = relaxed_points(grid, rho, seed, LLOYD, start=grid.cell_centres()[on])
    half = 0.5 * DASH * pen_width * np.array([np.cos(np.radians(45.0)), np.sin(np.radians(45.0))])
    ends = np.stack([points - half, points + half], axis=1)
    return list(np.clip(ends, 0.0, [tone.width, tone.height]))


def _family(m: np.ndarray, k: np.ndarray, width: float, height: float, pen_width: float,
            angle_deg: float) -> list[np.ndarray]:
    """Segments of one family: lines at ``angle_deg`` every pen width, line j drawn where the
    band's fraction m/k (grids (ny, nx) of int, m = 0: none) draws it."""
    from scipy.ndimage import binary_closing, map_coordinates

    ny, nx = m.shape
    theta = np.radians(angle_deg)
    u = np.array([np.cos(theta), np.sin(theta)])
    v = np.array([-u[1], u[0]])
    centre = np.array([width, height]) / 2.0
    half = 0.5 * np.hypot(width, height)
    offsets = np.arange(-half, half + pen_width, pen_width)
    h = pen_width / 2.0
    t = np.arange(-half, half + h, h)
    code = (m * 64 + k).astype(np.float64)
    out = []
    for chunk in np.array_split(np.arange(len(offsets)), max(1, len(offsets) * len(t) // 2_000_000)):
        pts = (centre + offsets[chunk, None, None] * v + t[None, :, None] * u)   # (c, T, 2)
        inside = ((pts[..., 0] >= 0) & (pts[..., 0] <= width) & (pts[..., 1] >= 0) & (pts[..., 1] <= height))
        col = pts[..., 0] / width * nx - 0.5
        row = (height - pts[..., 1]) / height * ny - 0.5
        c = map_coordinates(code, [row.ravel(), col.ravel()], order=0, mode="nearest").astype(np.int64)
        mm, kk = (c // 64).reshape(inside.shape), (c % 64).reshape(inside.shape)
        j = chunk[:, None]
        on = inside & (mm > 0) & (((j + 1) * mm) // np.maximum(kk, 1) > (j * mm) // np.maximum(kk, 1))
        on = binary_closing(on, structure=np.ones((1, 3), bool)) & inside
        out += _runs(on, pts, h, width, height)
    return out
def _runs(on: np.ndarray, pts: np.ndarray, h: float, width: float, height: float) -> list[np.ndarray]:
    """Segments (2, 2) of the runs of True along each row of ``on`` (c, T), extended by half a
    sample at each end, from the sample points ``pts`` (c, T, 2), cut to the page."""
    padded = np.pad(on, ((0, 0), (1, 1)))
    change = np.diff(padded.astype(np.int8), axis=1)
    rows, starts = np.nonzero(change == 1)
    _, stops = np.nonzero(change == -1)
    stops = stops - 1
    if not len(rows):
        return []
    step = pts[:, 1] - pts[:, 0]                         # (c, 2), h along u
    p0 = pts[rows, starts] - 0.5 * step[rows]
    p1 = pts[rows, stops] + 0.5 * step[rows]
    # Liang-Barsky: the part of p0 + t (p1 - p0), t in [0, 1], on the page
    delta = p1 - p0
    lo, hi = np.zeros(len(p0)), np.ones(len(p0))
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis, size in ((0, width), (1, height)):
            t0, t1 = (0.0 - p0[:, axis]) / delta[:, axis], (size - p0[:, axis]) / delta[:, axis]
            moving = delta[:, axis] != 0
            lo = np.where(moving, np.maximum(lo, np.minimum(t0, t1)), lo)
            hi = np.where(moving, np.minimum(hi, np.maximum(t0, t1)), hi)
    keep = hi > lo
    a = p0 + lo[:, None] * delta
    b = p0 + hi[:, None] * delta
    return list(np.stack([a[keep], b[keep]], axis=1))
