"""Raster images (PNG, JPEG, TIFF) → pen strokes that keep the picture's tones.

``read_raster(name, data, style=..., pen_width=..., width=..., colors=...)`` decodes the image
(:mod:`.decode`), sizes the drawing (the image's DPI, else 96; then ``width``/``height``),
splits it into pens and their tones (:mod:`.tone`; ``colors`` N: k-means in CIELAB), draws
each pen's tone in the chosen style — :mod:`.contours`, :mod:`.hatch`, :mod:`.stipple`
(stipple-tsp), :mod:`.flow` — with a density set by the pen width on the drawing as sized,
orders each layer's strokes (:mod:`.tour`) and returns ordinary :class:`Strokes`, one layer
per pen. :mod:`.fidelity` measures how well the result keeps the picture's tones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import tolerances
from ...artifacts import Strokes
from ...errors import EmptyInputError, UsageError
from .decode import SUFFIXES, is_raster  # noqa: F401  (the loader's dispatch test)

STYLES = ("contours", "hatch", "stipple-tsp", "flow")


@dataclass
class RasterReport:
    """What the raster reader made: style, pixel size, pens, ink and pen-up lengths (metres)."""

    style: str = ""
    pixels: tuple = (0, 0)
    pen_width: float = 0.0
    colors: list = field(default_factory=list)
    ink_length: float = 0.0
    pen_up: float = 0.0

    def summary(self) -> str:
        w, h = self.pixels
        return (f"{self.style} of a {w} x {h} px image, pen {self.pen_width * 1e3:.1f} mm, "
                f"ink {self.ink_length:.1f} m, pen-up {self.pen_up:.1f} m")


def check_raster_options(style: str, pen_width: float, colors: int | None, max_pixels: int) -> None:
    """UsageError naming the option when one is out of range."""
    if style not in STYLES:
        raise UsageError(f"--style must be one of {', '.join(STYLES)}, got {style!r}")
    if not (math.isfinite(pen_width) and 1e-5 <= pen_width <= 0.1):
        raise UsageError(f"--pen-width must be the pen's line width in metres, 1e-5 to 0.1 "
                         f"(e.g. 0.002 for 2 mm), got {pen_width}")
    if colors is not None and not 1 <= colors <= 16:
        raise UsageError(f"--colors must be a number of pens from 1 to 16, got {colors}")
    if max_pixels < 1:
        raise UsageError(f"--max-pixels must be a positive number of pixels, got {max_pixels}")


def draw_tone(style: str, tone, pen_width: float, seed: int = 0) -> list[np.ndarray]:
    """Polylines (n, 2) metres drawing ``tone`` (a :class:`~.tone.ToneMap`) in ``style``."""
    if style == "hatch":
        from .hatch import hatch

        return hatch(tone, pen_width, seed)
    if style == "contours":
        from .contours import contours

        return contours(tone, pen_width)
    if style == "stipple-tsp":
        from .stipple import stipple

        return stipple(tone, pen_width, seed)
    from .flow import flow

    return flow(tone, pen_width, seed)


def _fit(w0: float, h0: float, width: float | None, height: float | None) -> float:
    """The uniform scale of ``drawing.load.rescale_strokes``'s rule (width and/or height, the
    largest that fits both; neither: 1), for an image of w0 x h0 metres (both > 0)."""
    factors = []
    for value, own, option in ((width, w0, "--width"), (height, h0, "--height")):
        if value is not None:
            if not (math.isfinite(value) and value > 0):
                raise UsageError(f"{option} must be a positive length in metres, got {value}")
            factors.append(value / own)
    return min(factors) if factors else 1.0


def read_raster(name: str, data: bytes, *, style: str = "hatch",
                pen_width: float = tolerances.RASTER_PEN_WIDTH, width: float | None = None,
                height: float | None = None, colors: int | None = None,
                max_pixels: int = tolerances.RASTER_MAX_PIXELS, seed: int = 0) -> tuple[Strokes, RasterReport]:
    """(Strokes, RasterReport) of the image ``data``; width/height metres as for SVG drawings
    (default: the image's size at its DPI, else 96 DPI). Same input and seed → same strokes."""
    from ... import progress
    from .decode import decode
    from .paths import ink_length, order_polylines, pen_up_travel, to_strokes
    from .tone import pens, working_picture

    check_raster_options(style, pen_width, colors, max_pixels)
    picture = decode(name, data, max_pixels)
    w0, h0 = picture.size_m()
    scale = _fit(w0, h0, width, height)
    W, H = w0 * scale, h0 * scale
    if min(W, H) < 4 * pen_width:
        raise UsageError(f"{name}: the drawing ({W * 1e3:.1f} x {H * 1e3:.1f} mm) is under four pen widths "
                         f"across: give a larger --width or a finer --pen-width")
    rgb = working_picture(picture, W, H, pen_width)
    pen_list = pens(rgb, W, H, colors, seed)
    if not pen_list or max(float(p.tone.darkness.max()) for p in pen_list) <= tolerances.RASTER_BLANK:
        raise EmptyInputError(f"{name}: the image is blank (white or transparent everywhere): nothing to draw")
    layers = []
    for pen in progress.iterate(pen_list, f"raster {style}", unit="pens"):
        polylines = order_polylines(draw_tone(style, pen.tone, pen_width, seed))
        if polylines:
            layers.append((pen.color, polylines))
    if not layers:
        raise EmptyInputError(f"{name}: --style {style} finds nothing to draw in this image (no tone "
                              "edges or tones too light): try --style hatch, or a finer --pen-width")
    report = RasterReport(style=style, pixels=(picture.shape[1], picture.shape[0]), pen_width=pen_width,
                          colors=[c for c, _ in layers],
                          ink_length=sum(ink_length(p) for _, p in layers),
                          pen_up=sum(pen_up_travel(p) for _, p in layers))
    return to_strokes(layers, W, H), report
