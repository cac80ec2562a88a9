"""Read a drawing of either kind (SVG or pen recording) and bring it to a physical size."""

from __future__ import annotations

import math
import os

import numpy as np

from ..artifacts import Strokes
from ..errors import EmptyInputError, InputError, UsageError
from .options import DrawingOptions



def drawing_format(name: str, data: bytes) -> str:
    """``"svg"`` or ``"json"``: by the file suffix, else by the content (for stdin)."""
    lower = str(name).lower()
    if lower.endswith((".svg", ".svgz")):
        return "svg"
    if lower.endswith(".json"):
        return "json"
    head = data[:4096].lstrip(b"\xef\xbb\xbf \t\r\n")
    if head.startswith(b"{"):
        return "json"
    if head.startswith(b"<") or b"<svg" in head:
        return "svg"
    raise InputError(f"{name}: cannot tell the drawing's format; give an SVG (.svg) or a pen "
                     "recording (.json)")


def load_drawing(name: str, data: bytes, options: DrawingOptions | None = None, *, width: float | None = None,
                 height: float | None = None, seed: int = 0, **overrides) -> Strokes:
    """Strokes of the drawing ``data`` (SVG or pen-recording JSON), optionally rescaled; see
    :func:`read_drawing` for the arguments."""
    return read_drawing(name, data, options, width=width, height=height, seed=seed, **overrides)[0]


def read_drawing(name: str, data: bytes, options: DrawingOptions | None = None, *, width: float | None = None,
                 height: float | None = None, seed: int = 0, **overrides):
    """Strokes of the drawing ``data`` (SVG or pen recording) and a
    :class:`~ssk_cli.drawing.compose.ComposeReport` of what was cut.

    name : file name or ``"stdin"`` (its suffix picks the format, else the content does);
    options : :class:`~ssk_cli.drawing.options.DrawingOptions` (default: its defaults; every
    option's meaning, unit and default declared there), ``overrides`` replace single fields
    (``read_drawing(name, data, fills="hatch")``): fills ``"outline"`` | ``"skip"`` | ``"hatch"``
    for filled SVG shapes; clip ``"page"`` | ``"none"``; occlude: hidden-line removal;
    hatch_spacing: metres on the drawing as placed (after width/height); hatch_angle: degrees CCW
    from +x; layers: ``--layer`` specs, chosen after occlusion; text ``"hershey"`` (SVG
    ``<text>`` in the single-stroke font ``font``) | ``"skip"``. width, height : metres, see
    :func:`rescale_strokes`. Raster images (PNG, JPEG, TIFF, by suffix or magic bytes) go to
    :func:`ssk_cli.drawing.raster.read_raster` with style, pen_width (metres), colors,
    max_pixels and ``seed`` (the report is then a ``RasterReport``); the SVG options do not
    apply to them, and they draw an SVG's ``<image>``s (files named relative to ``name``'s
    folder, :mod:`.svg_image`). language: the tag SVG's ``systemLanguage`` is matched against.
    """
    o = DrawingOptions.of(options, **overrides)
    fills, clip, hatch_spacing, hatch_angle, layers = o.fills, o.clip, o.hatch_spacing, o.hatch_angle, o.layers
    from .raster import is_raster

    if is_raster(name, data):
        return _read_raster(name, data, width=width, height=height, layers=layers, style=o.style,
                            pen_width=o.pen_width, colors=o.colors, max_pixels=o.max_pixels, seed=seed)
    from .compose import ComposeReport, check_options

    check_options(fills, clip, hatch_spacing, hatch_angle)
    _check_size(width, "`width`")
    _check_size(height, "`height`")
    if not data.strip():
        raise EmptyInputError(f"{name} is empty: give an SVG drawing or a pen recording")
    kind = drawing_format(name, data)
    report = ComposeReport()
    try:
        if kind == "json":
            from .pen import recording_to_strokes

            strokes = recording_to_strokes(data)
        else:
            images = {"style": o.style, "pen_width": o.pen_width, "colors": o.colors, "max_pixels": o.max_pixels,
                      "seed": seed, "folder": None if name in ("stdin", "-") else os.path.dirname(os.path.abspath(name))}
            strokes, report = _read_svg(data, fills=fills, width=width, height=height, clip=clip,
                                        occlude=o.occlude, hatch_spacing=hatch_spacing,
                                        hatch_angle=hatch_angle, crosshatch=o.crosshatch, text=o.text, font=o.font,
                                        images=images, language=o.language)
    except InputError as exc:  # the parsers see bytes only: say which file
        message = str(exc)
        if not message.startswith(f"{name}:"):
            raise type(exc)(f"{name}: {message}") from exc
        raise
    from .layers import select_layers

    strokes = select_layers(strokes, list(layers) if layers else None)
    return rescale_strokes(strokes, width=width, height=height), report


def _read_raster(name, data, *, width, height, layers, style, pen_width, colors, max_pixels, seed):
    """A raster image → (strokes at the requested size, RasterReport)."""
    from .. import tolerances
    from .layers import select_layers
    from .raster import read_raster

    strokes, report = read_raster(
        name, data, style=style, width=width, height=height, colors=colors, seed=seed,
        pen_width=tolerances.RASTER_PEN_WIDTH if pen_width is None else pen_width,
        max_pixels=tolerances.RASTER_MAX_PIXELS if max_pixels is None else max_pixels)
    return select_layers(strokes, layers), report


def _read_svg(data: bytes, *, fills, width, height, clip, occlude, hatch_spacing, hatch_angle, crosshatch,
              text="hershey", font="futural", images=None, language="en"):
    """SVG → (strokes at the document's size, report); hatch spacing and the cutting
    tolerance are taken on the drawing as it will be scaled. images : the raster options of
    its ``<image>``s and ``folder``, where the files they name are (None: stdin, none read)."""
    from .. import tolerances
    from .compose import compose
    from .svg import svg_scene

    images = dict(images or {})
    folder = images.pop("folder", None)
    scene = svg_scene(data, viewports=clip != "none", text=text, font=font, folder=folder, images=images,
                      size_to=(width, height), language=language)
    scale = scale_factor(scene.width, scene.height, width, height)
    return compose(scene, fills=fills, clip=clip, occlude=occlude, hatch_spacing=hatch_spacing / scale,
                   hatch_angle=hatch_angle, crosshatch=crosshatch,
                   tolerance=tolerances.CLIP_TOLERANCE / scale)


def _check_size(value: float | None, option: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} must be a positive length in metres, got {value}")


def scale_factor(drawing_width: float, drawing_height: float, width: float | None = None,
                 height: float | None = None) -> float:
    """The uniform scale that brings a drawing_width × drawing_height drawing (metres) to
    ``width`` and/or ``height`` (see :func:`rescale_strokes`); 1 when neither is given."""
    _check_size(width, "`width`")
    _check_size(height, "`height`")
    if width is None and height is None:
        return 1.0
    if (width is not None and not drawing_width > 0) or (height is not None and not drawing_height > 0):
        raise InputError("the drawing has zero width or height, so it cannot be scaled to a size; "
                         "drop `width`/`height`")
    factors = []
    if width is not None:
        factors.append(width / drawing_width)
    if height is not None:
        factors.append(height / drawing_height)
    return min(factors)


def rescale_strokes(strokes: Strokes, width: float | None = None, height: float | None = None) -> Strokes:
    """Scale ``strokes`` uniformly (about the paper origin) to a physical size, metres.

    Only ``width`` or only ``height``: that side gets the value, the other follows the aspect
    ratio. Both: the largest drawing that fits inside width × height (aspect kept; the other
    side comes out smaller). Neither: unchanged.
    """
    if width is None and height is None:
        return strokes
    scale = scale_factor(strokes.width, strokes.height, width, height)
    return strokes.replace(segments=np.asarray(strokes.segments) * scale,
                           width=float(strokes.width * scale),
                           height=float(strokes.height * scale))
