"""``<image>`` in an SVG: a raster image drawn with the raster pipeline (:mod:`.raster`).

The image's bytes come from a ``data:`` URI (base64 or percent-encoded; PNG, JPEG or TIFF) or
from a file named relative to the SVG's folder (``folder``, given by the caller that read the
SVG; a path that is absolute, a URL, or leads out of that folder is not read). The image is
placed as SVG 1.1 §5.7 says: its pixel grid (``0 0 iw ih``) mapped into the viewport ``x``,
``y``, ``width``, ``height`` (a missing or ``auto`` size: the image's own size in px, or the
other side scaled by its aspect ratio) by ``preserveAspectRatio`` (every align value, meet
and slice; with slice the viewport clips; CSS ``clip: rect(…)`` insets it), under the element's ``transform``. The raster
pipeline draws it at its size on the paper (the placed width, metres, with the document's
``--width``/``--height`` scale) with ``style``, ``pen_width``, ``colors``, ``seed``,
``max_pixels`` (``--style`` and the other raster options of ``ssk strokes``); its strokes are
mapped back into the SVG's user space and recorded as stroked items, one per pen colour, so
clips, masks, the page cut and ``--occlude`` apply to them. An SVG image (``image/svg+xml``)
and anything unreadable is skipped with a warning.
"""

from __future__ import annotations

import base64
import math
import os
import urllib.parse

import numpy as np

from . import svg_geom as G

XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
#: raster options of an SVG's images (those of ``ssk strokes`` for raster files)
DEFAULTS = {"style": "hatch", "pen_width": None, "colors": None, "max_pixels": None, "seed": 0}


def image_bytes(href: str, folder: str | None) -> tuple[str, bytes | None, str | None]:
    """(name for messages, bytes or None, why not) of an ``<image>``'s ``href``."""
    href = href.strip()
    if href.startswith("data:"):
        head, _, body = href[5:].partition(",")
        mime = head.split(";")[0].strip().lower() or "text/plain"
        if "svg" in mime:
            return "data:" + mime, None, "an SVG image (image/svg+xml) is not drawn"
        try:
            data = base64.b64decode("".join(body.split()), validate=False) if ";base64" in head.lower() \
                else urllib.parse.unquote_to_bytes(body)
        except ValueError as exc:
            return "data:" + mime, None, f"its data URI is damaged ({exc})"
        return "image." + (mime.rpartition("/")[2] or "bin"), data, None
    parsed = urllib.parse.urlparse(href)
    if parsed.scheme and len(parsed.scheme) > 1:
        return href, None, "it names a URL; only files beside the SVG are read"
    if folder is None:
        return href, None, "the SVG was read from stdin, so a file it names has no folder to be found in"
    if os.path.isabs(href):
        return href, None, "it names an absolute path; only files beside the SVG are read"
    base = os.path.realpath(folder)
    path = os.path.realpath(os.path.join(base, urllib.parse.unquote(href)))
    if os.path.commonpath([base, path]) != base:
        return href, None, "it leads out of the SVG's folder; only files beside the SVG are read"
    from ..errors import InputError
    from ..files import read_bytes

    try:
        return href, read_bytes(path), None
    except InputError as exc:
        return href, None, str(exc)


def pixel_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) px of an image from its header (Pillow, nothing decoded), or None."""
    import io

    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as im:
            return int(im.width), int(im.height)
    except Exception:       # noqa: BLE001 - any unreadable header: the caller skips the image
        return None


def placement(reader, elem, viewport, size: tuple[int, int]):
    """(viewbox matrix (3, 3) image px → user units, viewport rect (x, y, w, h), slice) of an
    ``<image>`` of ``size`` px, or None when its width or height is zero."""
    vw, vh = viewport
    iw, ih = size
    x, y = reader._length(elem, "x", vw), reader._length(elem, "y", vh)
    auto_w = (elem.get("width") or "auto").strip() == "auto"
    auto_h = (elem.get("height") or "auto").strip() == "auto"
    w = iw if auto_w else reader._length(elem, "width", vw)
    h = ih if auto_h else reader._length(elem, "height", vh)
    if auto_w and not auto_h:
        w = h * iw / ih
    elif auto_h and not auto_w:
        h = w * ih / iw
    if not (w > 0 and h > 0):
        return None
    par = elem.get("preserveAspectRatio")
    matrix = reader._viewbox_matrix(elem, (0.0, 0.0, float(iw), float(ih)), (x, y, w, h))
    return matrix, (x, y, w, h), bool(par and "slice" in par)


def draw_image(reader, elem, ctx) -> None:
    """Record the strokes of the ``<image>`` ``elem`` into ``reader`` (see the module doc)."""
    from .svg_path import polyline_subpaths

    href = (elem.get(XLINK_HREF) or elem.get("href") or "").strip()
    where = reader._where(elem)
    if not href:
        return
    name, data, why = image_bytes(href, reader.folder)
    size = pixel_size(data) if data is not None else None
    if data is not None and size is None:
        why = "its image data cannot be read (PNG, JPEG or TIFF)"
    if why is not None:
        reader.problems.append(f"{where} '{_short(name)}' not drawn: {why}")
        return
    placed = placement(reader, elem, ctx.viewport, size)
    if placed is None:
        return
    vb, rect, slice_ = placed
    inset = _clip_rect(reader, elem)
    if inset is not None:               # CSS clip: rect(top, right, bottom, left) insets of the viewport
        top, right, bottom, left = inset
        rect, slice_ = (rect[0] + left, rect[1] + top, rect[2] - left - right, rect[3] - top - bottom), True
        if rect[2] <= 0 or rect[3] <= 0:
            return
    if slice_ and reader.viewport_clip:
        reader.clip_nodes.append(("rect", rect, ctx.matrix, ctx.clip))
        ctx.clip = len(reader.clip_nodes) - 1
    to_paper = ctx.matrix @ vb                      # image px → metres (y down)
    px_metres = math.sqrt(abs(float(np.linalg.det(to_paper[:2, :2]))))
    layers = _raster_layers(reader, name, data, size, px_metres)
    if layers is None:
        return
    for color, polylines in layers:
        subpaths = [sp for line in polylines for sp in polyline_subpaths(line @ vb[:2, :2].T + vb[:2, 2], False)]
        if subpaths:
            reader._record(elem, subpaths, color, None, ctx)


def _raster_layers(reader, name: str, data: bytes, size, px_metres: float):
    """[(#rrggbb, polylines (n, 2) in image px, y down)] the raster pipeline draws of the image
    at its size on the paper, or None (skipped with a warning)."""
    from .. import tolerances
    from ..errors import SskError
    from .raster import read_raster

    opts = {**DEFAULTS, **(reader.image_options or {})}
    scale = reader.image_scale
    pen = tolerances.RASTER_PEN_WIDTH if opts["pen_width"] is None else opts["pen_width"]
    width = size[0] * px_metres
    try:
        strokes, _ = read_raster(name, data, style=opts["style"], pen_width=pen / scale, width=width,
                                 colors=opts["colors"], seed=opts["seed"],
                                 max_pixels=tolerances.RASTER_MAX_PIXELS if opts["max_pixels"] is None
                                 else opts["max_pixels"])
    except SskError as exc:
        reader.problems.append(f"<image> '{_short(name)}' not drawn: {exc}")
        return None
    reader.counts["image_drawn"] = reader.counts.get("image_drawn", 0) + 1
    seg, stroke = np.asarray(strokes.segments), np.asarray(strokes.segment_stroke)
    to_px = np.array([size[0] / strokes.width, size[1] / strokes.height])
    layers: dict[int, list] = {}
    cuts = np.flatnonzero(np.diff(stroke)) + 1
    for k, piece in zip(np.unique(stroke).tolist(), np.split(seg, cuts)):
        pts = np.vstack([piece[:, 0], piece[-1:, 3]])
        pts = np.column_stack([pts[:, 0], strokes.height - pts[:, 1]]) * to_px
        layers.setdefault(int(strokes.stroke_layer[k]), []).append(pts)
    return [(strokes.layer_color[i], lines) for i, lines in sorted(layers.items())]


def _clip_rect(reader, elem) -> tuple | None:
    """The CSS ``clip: rect(top, right, bottom, left)`` of an ``<image>`` as insets of its
    viewport in user units (``auto`` = 0), or None (``auto``, absent or unreadable)."""
    from .svg_clip import own_property

    text = (own_property(reader, elem, "clip") or "").strip()
    if not text.startswith("rect(") or not text.endswith(")"):
        return None
    parts = text[5:-1].replace(",", " ").split()
    if len(parts) != 4:
        return None
    try:
        return tuple(0.0 if p == "auto" else G.parse_length(p, 0.0, reader.em) for p in parts)
    except G.ValueSyntaxError:
        return None


def _short(name: str) -> str:
    return name if len(name) <= 60 else name[:57] + "..."

