"""numba kernel of :mod:`ssk_cli.drawing.raster.hatch` (imported only from its functions)."""

from __future__ import annotations

import numpy as np

from ._jit import njit_cached


@njit_cached
def diffuse(q):
    """Floyd–Steinberg error diffusion (serpentine) of expected counts ``q`` (ny, nx) float64 in
    [0, 1]: (ny, nx) bool, a point in each True cell; the count in any region is its ∑q within
    the error carried across its border (≤ 1 per boundary cell)."""
    ny, nx = q.shape
    e = q.copy()
    out = np.zeros((ny, nx), dtype=np.bool_)
    for r in range(ny):
        forward = r % 2 == 0
        for i in range(nx):
            c = i if forward else nx - 1 - i
            s = 1 if forward else -1
            v = e[r, c]
            if v >= 0.5:
                out[r, c] = True
                v -= 1.0
            if 0 <= c + s < nx:
                e[r, c + s] += v * 7.0 / 16.0
            if r + 1 < ny:
                if 0 <= c - s < nx:
                    e[r + 1, c - s] += v * 3.0 / 16.0
                e[r + 1, c] += v * 5.0 / 16.0
                if 0 <= c + s < nx:
                    e[r + 1, c + s] += v * 1.0 / 16.0
    return out
