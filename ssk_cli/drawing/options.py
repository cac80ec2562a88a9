"""The options of reading a drawing (``ssk strokes``, passed on by ``ssk map``), declared once.

:class:`DrawingOptions` holds each option's default (from :mod:`ssk_cli.tolerances`), unit, help
text and check (see :mod:`ssk_cli.options`); :func:`ssk_cli.drawing.load.read_drawing` takes it,
the CLI's options are generated from it and the strokes' provenance records it. The size
(``width``/``height``) is not here: ``strokes`` and ``map`` each say what sizes the drawing.
The choices (``fills``, ``clip``, ``style``, ``text``) are checked where they are used (compose,
the raster reader, the SVG reader), which name the option the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import tolerances as T
from ..options import Options, option


@dataclass(frozen=True)
class DrawingOptions(Options):
    """How a drawing is read: SVG fills, clipping, hidden lines, hatching, layers, text; raster styles."""

    fills: str = option(
        "outline", "filled SVG shapes: the outline of fill-only shapes, nothing, or hatch lines inside every fill, "
        "in the fill's colour [default: outline]", flag="--fills", metavar="outline|skip|hatch")
    clip: str = option(
        "page", "page: cut what lies outside the page (the viewport as the viewBox maps it) and outside nested "
        "viewports; clip-path is always honoured [default: page]", flag="--clip", metavar="page|none")
    occlude: bool = option(
        False, "hidden lines: a filled shape hides what was painted beneath it (white fills too, drawn or not)",
        flag="--occlude")
    hatch_spacing: float = option(
        T.HATCH_SPACING, "--fills hatch: distance between hatch lines, metres, on the drawing as sized by "
        f"--width/--height [default: {T.HATCH_SPACING:g}]", flag="--hatch-spacing", metavar="M")
    hatch_angle: float = option(
        T.HATCH_ANGLE, "--fills hatch: line direction, degrees counter-clockwise from paper +x [default: "
        f"{T.HATCH_ANGLE:g}]", flag="--hatch-angle", metavar="DEG")
    crosshatch: bool = option(False, "--fills hatch: a second set of lines at right angles", flag="--crosshatch")
    layers: tuple[str, ...] | None = option(
        None, "keep only this layer: its colour #rrggbb, 0-based index or Inkscape layer label; repeat for several "
        "[default: all]", flag="--layer", metavar="SPEC", multiple=True)
    style: str = option(
        "hatch", "raster images (.png .jpg .jpeg .tif .tiff): tone outlines, crossed hatches whose ink matches the "
        "darkness, weighted-Voronoi dots joined by one tour, or streamlines along the edges [default: hatch]",
        flag="--style", metavar="contours|hatch|stipple-tsp|flow")
    pen_width: float = option(
        T.RASTER_PEN_WIDTH, "raster images: the line the pen draws on the wall, metres; sets the density on the "
        f"drawing as sized by --width/--height [default: {T.RASTER_PEN_WIDTH:g} = a 2 mm paint marker]",
        flag="--pen-width", metavar="M")
    colors: int | None = option(
        None, "raster images: quantise to N pens (k-means in CIELAB, seeded), one layer per pen in its colour "
        "[default: one black pen]", flag="--colors", metavar="N")
    max_pixels: int = option(
        T.RASTER_MAX_PIXELS, "raster images: refuse images of more pixels than this, before decoding [default: "
        f"{T.RASTER_MAX_PIXELS}]", flag="--max-pixels", metavar="N")
    text: str = option(
        "hershey", "SVG <text>: drawn in a single-stroke Hershey font (see --font), or skipped with a warning "
        "[default: hershey]", flag="--text", metavar="hershey|skip")
    font: str = option(
        "futural", "--text hershey: the Hershey font (futural, futuram, timesr, timesi, scripts, scriptc, "
        "gothiceng, rowmans, ...) [default: futural]", flag="--font", metavar="NAME")
    language: str = option(
        "en", "SVG systemLanguage: the language tag <switch> and conditional elements are matched against "
        "(en matches en-GB) [default: en]", flag="--language", metavar="NAME")
