"""Tone maps: how much ink each pen must put down where, on the drawing as sized.

The tone model is physical: a pen of linear luminance Y_pen covering a fraction f of white
paper leaves a reflectance 1 − f (1 − Y_pen) seen from afar, so the coverage that matches a
pixel of linear luminance Y is f = (1 − Y) / (1 − Y_pen) (black pen: f = 1 − Y, the
"darkness"). Luminance is linear light (sRGB decoded), not the encoded pixel value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import tolerances
from ...errors import UsageError
from .decode import Picture, linear_to_srgb, luminance, srgb_to_linear


@dataclass
class ToneMap:
    """Coverage ``darkness`` (ny, nx) float32 in [0, 1] a pen must make (row 0 at the top of the
    drawing) over a ``width`` x ``height`` metres drawing; cells are square-ish, width/nx by
    height/ny metres."""

    darkness: np.ndarray
    width: float
    height: float

    @property
    def cell(self) -> float:
        """Mean cell side, metres."""
        ny, nx = self.darkness.shape
        return 0.5 * (self.width / nx + self.height / ny)

    def at_cell(self, cell: float, max_cells: int = tolerances.RASTER_MAX_GRID) -> "ToneMap":
        """The map resampled to cells of about ``cell`` metres (area-averaged when coarser;
        never more than ``max_cells`` cells, never finer than it is)."""
        from skimage.transform import resize

        ny, nx = self.darkness.shape
        nx2 = max(1, int(round(self.width / cell)))
        ny2 = max(1, int(round(self.height / cell)))
        if nx2 * ny2 > max_cells:
            shrink = np.sqrt(max_cells / (nx2 * ny2))
            nx2, ny2 = max(1, int(nx2 * shrink)), max(1, int(ny2 * shrink))
        if (ny2, nx2) == (ny, nx):
            return self
        out = resize(self.darkness, (ny2, nx2), order=1, anti_aliasing=nx2 < nx or ny2 < ny,
                     preserve_range=True).astype(np.float32)
        return ToneMap(np.clip(out, 0.0, 1.0), self.width, self.height)

    def sample(self, xy: np.ndarray) -> np.ndarray:
        """Darkness at paper points ``xy`` (n, 2) metres (x right, y up), bilinear, (n,)."""
        from scipy.ndimage import map_coordinates

        ny, nx = self.darkness.shape
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        col = xy[:, 0] / self.width * nx - 0.5
        row = (self.height - xy[:, 1]) / self.height * ny - 0.5
        return map_coordinates(self.darkness, [row, col], order=1, mode="nearest").astype(np.float32)

    def cell_centres(self) -> np.ndarray:
        """Paper coordinates (ny·nx, 2) of the cells' centres, row-major from the top row."""
        ny, nx = self.darkness.shape
        x = (np.arange(nx) + 0.5) * (self.width / nx)
        y = self.height - (np.arange(ny) + 0.5) * (self.height / ny)
        xx, yy = np.meshgrid(x, y)
        return np.column_stack([xx.ravel(), yy.ravel()])


@dataclass
class Pen:
    """One pen: ``color`` #rrggbb, ``luminance`` its linear Y, ``tone`` the coverage it draws."""

    color: str
    luminance: float
    tone: ToneMap


def working_picture(picture: Picture, width: float, height: float, pen_width: float) -> np.ndarray:
    """The picture's RGB (h, w, 3) shrunk (area-averaged) to cells of half a pen width on the
    drawing as sized, at most :data:`~ssk_cli.tolerances.RASTER_MAX_GRID` cells; a picture
    already coarser than that is kept (styles interpolate it)."""
    h, w = picture.shape
    cell = pen_width / 2.0
    nx, ny = max(1, int(round(width / cell))), max(1, int(round(height / cell)))
    if nx * ny > tolerances.RASTER_MAX_GRID:
        shrink = np.sqrt(tolerances.RASTER_MAX_GRID / (nx * ny))
        nx, ny = max(1, int(nx * shrink)), max(1, int(ny * shrink))
    if nx >= w or ny >= h:
        return picture.rgb
    # averaging in linear light keeps a fine pattern's tone (encoded averaging darkens it);
    # PIL's box filter on float channels is the exact area average, and fast
    from PIL import Image

    lin = srgb_to_linear(picture.rgb)
    out = np.stack([np.asarray(Image.fromarray(np.ascontiguousarray(lin[..., c]), mode="F")
                               .resize((nx, ny), Image.Resampling.BOX)) for c in range(3)], axis=-1)
    return linear_to_srgb(out)


def pens(rgb: np.ndarray, width: float, height: float, colors: int | None, seed: int = 0) -> list[Pen]:
    """The pens that draw ``rgb`` (h, w, 3 encoded sRGB) and each one's tone.

    colors None: one black pen, coverage 1 − Y. colors N: k-means (k-means++ start, seeded)
    of the pixels' CIELAB colours into N clusters; each pixel goes to its nearest cluster's pen
    with coverage (1 − Y) / (1 − Y_pen) clipped to [0, 1]; clusters as light as paper
    (Y_pen > 0.9) are no pen. Pens are returned darkest first.
    """
    lum = luminance(rgb)
    if colors is None:
        return [Pen("#000000", 0.0, ToneMap(1.0 - lum, width, height))]
    if not 1 <= colors <= 16:
        raise UsageError(f"--colors must be a number of pens from 1 to 16, got {colors}")
    from scipy.cluster.vq import kmeans2
    from scipy.spatial import cKDTree
    from skimage.color import lab2rgb, rgb2lab

    lab = rgb2lab(rgb).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    sample = lab[rng.choice(len(lab), size=min(len(lab), 100_000), replace=False)]
    k = min(colors, len(np.unique(np.round(sample, 1), axis=0)))
    with np.errstate(all="ignore"):
        centres, _ = kmeans2(sample, k, minit="++", seed=rng, iter=20)
    _, label = cKDTree(centres).query(lab, workers=-1)
    label = label.reshape(lum.shape)
    out = []
    for j, centre in enumerate(centres):
        pen_rgb = np.clip(lab2rgb(centre[None, None, :])[0, 0], 0.0, 1.0)
        pen_lum = float(luminance(pen_rgb[None, None, :])[0, 0])
        if pen_lum > 0.9 or not np.any(label == j):
            continue
        coverage = np.where(label == j, np.clip((1.0 - lum) / (1.0 - pen_lum), 0.0, 1.0), 0.0)
        color = "#" + "".join(f"{int(round(c * 255)):02x}" for c in pen_rgb)
        out.append(Pen(color, pen_lum, ToneMap(coverage.astype(np.float32), width, height)))
    return sorted(out, key=lambda p: p.luminance)
