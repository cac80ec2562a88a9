"""Read a drawing of either kind (SVG or pen recording) and bring it to a physical size."""

from __future__ import annotations

import math

import numpy as np

from ..artifacts import Strokes
from ..errors import EmptyInputError, InputError, UsageError

FILLS = ("outline", "skip", "hatch")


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


def load_drawing(name: str, data: bytes, *, fills: str = "outline", width: float | None = None,
                 height: float | None = None) -> Strokes:
    """Strokes of the drawing ``data`` (SVG or pen-recording JSON), optionally rescaled.

    name : file name or ``"stdin"`` (its suffix picks the format, else the content does);
    fills : ``"outline"`` | ``"skip"`` for fill-only SVG shapes; width, height : metres,
    see :func:`rescale_strokes`.
    """
    if fills not in FILLS:
        raise UsageError(f"--fills must be one of {', '.join(FILLS)}, got '{fills}'")
    _check_size(width, "--width")
    _check_size(height, "--height")
    if not data.strip():
        raise EmptyInputError(f"{name} is empty: give an SVG drawing or a pen recording")
    kind = drawing_format(name, data)
    try:
        if kind == "json":
            from .pen import recording_to_strokes

            strokes = recording_to_strokes(data)
        else:
            from .svg import svg_to_strokes

            strokes = svg_to_strokes(data, fills=fills)
    except InputError as exc:  # the parsers see bytes only: say which file
        message = str(exc)
        if not message.startswith(f"{name}:"):
            raise type(exc)(f"{name}: {message}") from exc
        raise
    return rescale_strokes(strokes, width=width, height=height)


def _check_size(value: float | None, option: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} must be a positive length in metres, got {value}")


def rescale_strokes(strokes: Strokes, width: float | None = None, height: float | None = None) -> Strokes:
    """Scale ``strokes`` uniformly (about the paper origin) to a physical size, metres.

    Only ``width`` or only ``height``: that side gets the value, the other follows the aspect
    ratio. Both: the largest drawing that fits inside width × height (aspect kept; the other
    side comes out smaller). Neither: unchanged.
    """
    _check_size(width, "--width")
    _check_size(height, "--height")
    if width is None and height is None:
        return strokes
    if (width is not None and not strokes.width > 0) or (height is not None and not strokes.height > 0):
        raise InputError("the drawing has zero width or height, so it cannot be scaled to a size; "
                         "drop --width/--height")
    factors = []
    if width is not None:
        factors.append(width / strokes.width)
    if height is not None:
        factors.append(height / strokes.height)
    scale = min(factors)
    return strokes.replace(segments=np.asarray(strokes.segments) * scale,
                           width=float(strokes.width * scale),
                           height=float(strokes.height * scale))
