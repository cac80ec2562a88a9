"""contours: the outlines of the image's tone regions, drawn with the pen.

The tone (linear darkness) is resampled to cells of one pen width (no finer detail can be
drawn), smoothed by a Gaussian of half a cell (a sharp edge's levels then lie within 0.6
pen widths of it), and cut at ``levels`` iso-darkness values
((k + ½)/levels, k = 0..levels−1) by marching squares (``skimage.measure.find_contours``, which
interpolates each crossing: on a smooth edge the contour lies within a fraction of a cell of
the true iso-line). Contours are simplified by Ramer–Douglas–Peucker to half a pen width and
those shorter than two pen widths dropped.
"""

from __future__ import annotations

import numpy as np

from .paths import simplify_polyline
from .tone import ToneMap

LEVELS = 4


def contours(tone: ToneMap, pen_width: float, levels: int = LEVELS) -> list[np.ndarray]:
    """Contour polylines (n, 2) metres of ``tone``; see the module docstring."""
    from scipy.ndimage import gaussian_filter
    from skimage.measure import find_contours

    grid = tone.at_cell(pen_width)
    d = gaussian_filter(grid.darkness.astype(np.float64), 0.5, mode="nearest")
    d = np.pad(d, 1, mode="edge")  # contours reaching the border end there
    ny, nx = grid.darkness.shape
    sx, sy = tone.width / nx, tone.height / ny
    out = []
    for k in range(levels):
        level = (k + 0.5) / levels
        if not (d.min() < level < d.max()):
            continue
        for c in find_contours(d, level):
            xy = np.column_stack([(c[:, 1] - 1 + 0.5) * sx, tone.height - (c[:, 0] - 1 + 0.5) * sy])
            xy = np.clip(xy, 0.0, [tone.width, tone.height])
            xy = simplify_polyline(xy, pen_width / 2.0)
            if np.linalg.norm(np.diff(xy, axis=0), axis=1).sum() >= 2 * pen_width:
                out.append(xy)
    return out
