"""flow: streamlines along the image's edges, evenly spaced at a separation set by the tone.

Direction: the edge tangent flow, the minor eigenvector of the structure tensor of the
luminance (``skimage.feature.structure_tensor``, integration scale :data:`SCALE` pen widths),
so lines run along edges and iso-tone lines; where the image is flat the tensor is regularised
toward a 45° tangent (a fraction :data:`REGULARISE` of the median tensor trace), so lines
there are straight hatches rather than noise. Spacing: a line of width p at separation s
covers p/s, so s = p / d (d the darkness, s ≤ p / :data:`MIN_DARKNESS`; lighter is paper).
Lines are traced by :func:`_flow_kernels.streamlines` (Jobard & Lefer's evenly-spaced
streamlines: seeds one separation beside earlier lines, a line stops nearer than
:data:`TEST` separations to another or where the field turns more than 60° in a step).
"""

from __future__ import annotations

import numpy as np

from .tone import ToneMap

SCALE = 3.0          # structure-tensor integration sigma, pen widths
REGULARISE = 0.05    # isotropic-region bias toward the default direction, of the median trace
MIN_DARKNESS = 1.0 / 16.0
TEST = 0.6           # a line stops this many local separations from another
KEEP = 4             # samples (p/2 apart) per vertex kept: 2 mm chords deviate < 0.1 mm at 5 mm radius
SPACING_GAIN = 0.97  # separations this much wider than p/d: measured coverage = d on flat tones (0.1-0.9)


def tangent_field(tone: ToneMap, pen_width: float, angle_deg: float = 45.0):
    """(tx, ty) unit tangents (ny, nx) in paper axes on ``tone``'s grid."""
    from skimage.feature import structure_tensor

    ny, nx = tone.darkness.shape
    sigma = max(SCALE * pen_width / tone.cell, 1.0)
    arr, arc, acc = structure_tensor(tone.darkness.astype(np.float64), sigma=sigma, order="rc", mode="nearest")
    txx, tyy, txy = acc, arr, -arc                      # x = column, y = −row
    trace = txx + tyy
    eps = REGULARISE * float(np.median(trace)) + 1e-12
    phi0 = np.radians(angle_deg + 90.0)                  # the gradient direction of the default tangent
    txx = txx + eps * np.cos(phi0) ** 2
    tyy = tyy + eps * np.sin(phi0) ** 2
    txy = txy + eps * np.cos(phi0) * np.sin(phi0)
    phi = 0.5 * np.arctan2(2.0 * txy, txx - tyy)          # major axis: the gradient
    return -np.sin(phi), np.cos(phi)


def flow(tone: ToneMap, pen_width: float, seed: int = 0) -> list[np.ndarray]:
    """Flow-style polylines (n, 2) metres for ``tone``; see the module docstring."""
    from . import _flow_kernels as K

    grid = tone.at_cell(pen_width)
    tx, ty = tangent_field(grid, pen_width)
    d = grid.darkness.astype(np.float64)
    dsep = np.where(d >= MIN_DARKNESS, SPACING_GAIN * pen_width / np.maximum(d, MIN_DARKNESS), 0.0)
    if not np.any(dsep > 0):
        return []
    # fallback seeds: cell centres, darkest first (seeded shuffle breaks ties evenly)
    rng = np.random.default_rng(seed)
    centres = grid.cell_centres()
    flat = d.ravel()
    stride = max(1, int(round(2.0 * pen_width / grid.cell)))
    ny, nx = d.shape
    pick = (np.arange(ny)[:, None] % stride == 0) & (np.arange(nx)[None, :] % stride == 0)
    idx = np.flatnonzero(pick.ravel() & (flat >= MIN_DARKNESS))
    idx = idx[rng.permutation(len(idx))]
    idx = idx[np.argsort(-flat[idx], kind="stable")]
    seeds = centres[idx]
    step = pen_width / 2.0
    budget = int(4 * (flat.sum() * grid.cell ** 2) / pen_width / step) + 10_000
    xs, ys, line, arc = K.streamlines(tx, ty, dsep, tone.width, tone.height, step, TEST,
                                      2.0 * pen_width, seeds, budget, 0.5)
    order = np.lexsort((arc, line))
    xy = np.column_stack([xs, ys])[order]
    cuts = np.flatnonzero(np.diff(line[order])) + 1
    out = []
    for piece in np.split(xy, cuts):
        if len(piece) >= 3:  # every KEEP-th sample: chords of 2 pen widths on a field smoothed over 3
            out.append(np.vstack([piece[:-1:KEEP], piece[-1:]]))
    return out
