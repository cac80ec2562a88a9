"""hatch: tone → parallel and crossed hatch lines whose ink coverage matches the darkness.

Two families of lines at the pen-width pitch p (lines touching: full coverage), at ``angle``
and ``angle`` + 90°. Family A carries coverage a = min(d, ½), family B b = (d − ½)/(1 − ½)
where d > ½, so the crossed coverage 1 − (1 − a)(1 − b) equals the darkness d. Within a
family, line j is drawn where the family's coverage exceeds its threshold τ_j, the
bit-reversed j (mod 2^5) + ½ over 2^5: a 1-D ordered dither of lines, so the drawn fraction of
lines (= coverage, each line p wide at pitch p) follows the tone in 32 steps, and the lines
of one tone are evenly spaced at p, 2p, 4p, ... Runs are sampled every p/2 along the line;
gaps shorter than a pen width are closed.
"""

from __future__ import annotations

import numpy as np

from ... import tolerances
from .tone import ToneMap

LEVEL_BITS = 5
SPLIT = 0.5


def _bit_reverse(j: np.ndarray, bits: int) -> np.ndarray:
    out = np.zeros_like(j)
    for b in range(bits):
        out |= ((j >> b) & 1) << (bits - 1 - b)
    return out


def family_coverage(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b): the coverage of families A and B that cross to darkness ``d`` (same shape)."""
    a = np.minimum(d, SPLIT)
    b = np.clip((d - SPLIT) / (1.0 - SPLIT), 0.0, 1.0)
    return a, b


def hatch(tone: ToneMap, pen_width: float, angle_deg: float = 45.0) -> list[np.ndarray]:
    """Hatch polylines (2 points each, metres) for ``tone``; see the module docstring."""
    from scipy.ndimage import binary_closing

    fine = tone.at_cell(pen_width / 2.0)
    d = np.where(fine.darkness < tolerances.RASTER_MIN_DARKNESS, 0.0, fine.darkness)
    a, b = family_coverage(d)
    out = []
    for k, cover in enumerate((a, b)):
        if not np.any(cover > 0):
            continue
        theta = np.radians(angle_deg + 90.0 * k)
        u = np.array([np.cos(theta), np.sin(theta)])
        v = np.array([-u[1], u[0]])
        centre = np.array([tone.width, tone.height]) / 2.0
        half = 0.5 * np.hypot(tone.width, tone.height)
        offsets = np.arange(-half, half + pen_width, pen_width)
        j = np.arange(len(offsets))
        tau = (_bit_reverse(j % (1 << LEVEL_BITS), LEVEL_BITS) + 0.5) / (1 << LEVEL_BITS)
        h = pen_width / 2.0
        t = np.arange(-half, half + h, h)
        family = ToneMap(cover.astype(np.float32), tone.width, tone.height)
        for chunk in np.array_split(np.arange(len(offsets)), max(1, len(offsets) * len(t) // 2_000_000)):
            pts = (centre + offsets[chunk, None, None] * v + t[None, :, None] * u)   # (c, T, 2)
            inside = ((pts[..., 0] >= 0) & (pts[..., 0] <= tone.width)
                      & (pts[..., 1] >= 0) & (pts[..., 1] <= tone.height))
            value = family.sample(pts.reshape(-1, 2)).reshape(inside.shape)
            on = inside & (value > tau[chunk, None])
            on = binary_closing(on, structure=np.ones((1, 3), bool)) & inside
            out += _runs(on, pts, h, tone.width, tone.height)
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
