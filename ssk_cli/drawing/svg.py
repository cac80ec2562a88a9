"""SVG drawing → cubic Bézier strokes in paper space (``ssk.strokes/1``).

What is read, and how:

* Geometry: ``<path>`` (every command M L H V C S Q T A Z, relative and implicit forms,
  compact numbers and arc flags), ``<rect>`` (x/y/width/height defaults; rx/ry: one given
  means both, clamped to half the width/height), ``<circle>``, ``<ellipse>``, ``<line>``,
  ``<polyline>``, ``<polygon>``. Lines become cubics with control points at 1/3 and 2/3,
  quadratics are elevated exactly, arcs become cubics within ``arc_tolerance`` metres
  *after* all transforms (SVG F.6.5 centre conversion, F.6.6 radius scaling).
* Structure: ``<g>``, ``<a>``, ``<switch>`` (its first child whose conditions hold:
  ``systemLanguage`` matching the reader's language, ``language`` of :func:`svg_scene`,
  default "en", and no ``requiredExtensions``; an element elsewhere whose conditions fail is not
  drawn), nested ``<svg>`` (x/y/width/height/viewBox/preserveAspectRatio,
  every align value, meet/slice), ``<use>`` (href or xlink:href to ``#id``, x/y, ``<symbol>``
  and ``<svg>`` targets with their viewBox). ``<defs>``, ``<symbol>``, ``<clipPath>``,
  ``<mask>``, ``<marker>``, ``<pattern>``, gradients and metadata are drawn only through a
  ``<use>``. Clipping: ``clip-path`` and nested viewports (``overflow`` other than
  ``visible``/``auto``) give each shape a clip region (:mod:`.svg_clip`); the page clip,
  fills, hatching and hidden lines are applied by :mod:`.compose`. A ``<clipPath>`` takes
  shapes, text and ``<use>`` of them only (``<g>``, ``<switch>``, ``<use>`` of a ``<g>`` or
  ``<symbol>`` are ignored, as browsers do); its ``clip-rule`` is inherited from where it stands;
  ``clip-path`` on the root ``<svg>`` applies. ``mask``: a pen cannot draw alpha, so a mask is
  a clip by what it paints (:func:`~.svg_clip.mask_items_region`): its children's fill and
  stroke areas, in paint order, let the shape through where their colour's luminance is above
  0 and hide it where it is 0 (black; ``mask-type: alpha``: wherever anything is painted),
  inside the mask's rectangle (x/y/width/height, maskUnits, maskContentUnits); a partial
  opacity or a gradient paint counts as visible, with one warning. Markers and stroke widths
  are not drawn (a pen draws one line).
* Transforms: matrix, translate, scale, rotate(a [cx cy]), skewX, skewY and lists of them,
  on elements, groups, nested ``<svg>`` and ``<use>``.
* Units: px (1/96 in), in, cm, mm, Q, pt, pc, em and ex (of the inherited ``font-size``,
  16 px at the root) and % (of the nearest viewport's width, height or normalised diagonal).
* Document size (the ``width``/``height`` of the result): the root's width/height when they
  carry an absolute length. A missing or percentage width/height with a viewBox: derived
  from the other one and the viewBox aspect ratio when that one is absolute, otherwise
  percent of the viewBox size (so 100 % = the viewBox in px). Without a viewBox, a missing
  or percentage width or height is the extent of the drawing from the origin along that
  axis (percentages inside then refer to the CSS default 300×150 px).
* Paper space: metres, x right, y up: ``y_paper = height - y``, the drawing's top edge at
  y = height.
* Style: presentation attributes, ``style="…"`` (which wins), CSS inheritance through
  ancestors and ``<use>``, ``inherit``, ``currentColor``; colours #rgb, #rrggbb, (#rgba and
  #rrggbbaa without alpha), rgb()/rgba(), hsl()/hsla(), the CSS named colours; ``url(#…)``
  paints use their fallback colour, else black; an invalid colour is ignored (inherited)
  with a warning. ``<style>`` sheets: rules with simple selectors (``tag``,
  ``.class``, ``#id``, ``*`` and compounds like ``path.a``), by specificity then order,
  between presentation attributes and ``style``; other selectors and @-rules are ignored.
  ``display:none`` hides a subtree; ``visibility:hidden`` hides an element but a child may
  set ``visible``; a stroke with ``stroke-width`` 0 or ``stroke-opacity`` 0 does not count.
* Shapes: every painted shape is recorded with its subpaths (one per pen-down run; a
  closed subpath ends on its start point), its stroke and fill colours, ``fill-rule`` and clip.
  Segments whose four control points coincide are dropped. A fill-only shape's open
  subpaths are closed as the fill's boundary (``<line>`` has no fill). What is drawn of them
  (outline, hatch, nothing) and the layers are decided by :func:`~.compose.compose`.
* Images: ``<image>`` (PNG, JPEG, TIFF; a data URI or a file beside the SVG) drawn by the
  raster pipeline, placed by x/y/width/height/preserveAspectRatio and transform (:mod:`.svg_image`).
* Text: ``<text>``/``<tspan>`` drawn in a single-stroke Hershey font (:mod:`.text`,
  ``text="hershey"``, the default) or skipped with a warning (``text="skip"``).
  Dashes: ``stroke-dasharray``/``stroke-dashoffset`` are recorded per item in metres and cut
  by :mod:`.compose` (:mod:`.dashes`).
* A value a browser ignores is ignored with an :class:`~ssk_cli.errors.SskWarning` naming the
  element and attribute, and the rest is drawn: unknown units (vw, vmin, rem, ch, ...) and
  unreadable lengths (the attribute's default is used), unreadable ``transform``, ``viewBox``
  or ``preserveAspectRatio``, a ``<use>`` in a cycle (that ``<use>`` is not drawn), a
  ``clip-path`` naming nothing or something that is not a ``<clipPath>``, or leading back into
  the clip path being read (that reference is dropped), path data after a syntax error (drawn
  up to it, SVG F.2), ``points`` after their first error (drawn up to it), an ``<image>`` that
  cannot be read (:mod:`.svg_image`), ``<use>`` of external files. ``transform-origin`` (lengths, %, keywords of the viewport) and
  a CSS ``transform`` in ``style`` apply; ``em``/``ex`` follow the inherited ``font-size``.
  Refused with an InputError only what cannot be drawn at all: malformed XML, a root that is
  not ``<svg>``, a negative or non-finite root size, non-finite numbers. A broken leading
  declaration such as ``<?xm version='1.0'?>`` is an ordinary
  processing instruction to the XML parser and is ignored; internal DTD entities are
  expanded; gzip-compressed data (.svgz) is inflated first.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np

from .. import tolerances
from ..artifacts import Strokes
from ..errors import EmptyInputError, InputError, SskWarning, UsageError
from . import svg_clip
from . import svg_geom as G
from .svg_path import (PathBuilder, Subpath, apply_affine, arcs_to_cubics, ellipse_subpaths, parse_path_data,
                       polyline_subpaths, rect_subpaths)

SVG_NS = "http://www.w3.org/2000/svg"
XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
INKSCAPE_NS = "http://www.inkscape.org/namespaces/inkscape"

_SHAPES = {"path", "rect", "circle", "ellipse", "line", "polyline", "polygon"}
_CONTAINERS = {"g", "a", "switch"}
_TEXT = {"text", "textPath", "tspan", "tref", "flowRoot", "textArea"}
_PROPERTIES = ("stroke", "fill", "color", "visibility", "stroke-width", "stroke-opacity",
               "fill-opacity", "display", "fill-rule", "clip-rule", "font-size", "font-family",
               "text-anchor", "stroke-dasharray", "stroke-dashoffset")
_INHERITED = ("stroke", "fill", "color", "visibility", "stroke-width", "stroke-opacity",
              "fill-opacity", "font-size", "font-family", "text-anchor", "stroke-dasharray",
              "stroke-dashoffset")
_ROOT_PROPS = {"fill": "black", "stroke": "none", "color": "black", "visibility": "visible",
               "fill-rule": "nonzero", "clip-rule": "nonzero", "font-size": "16"}
_MAX_DEPTH = 200
_MAX_SEGMENTS = tolerances.MAX_SVG_SEGMENTS
_MAX_ELEMENTS = tolerances.MAX_USE_ELEMENTS   # element instances drawn, counting each <use> copy
_MAX_SVGZ_BYTES = 512 << 20
_CSS_DEFAULT_VIEWPORT = (300.0, 150.0)
TEXT_MODES = ("hershey", "skip")
#: the reader's language for ``systemLanguage`` (``<switch>``, conditional processing)
DEFAULT_LANGUAGE = "en"


def svg_to_strokes(data: bytes, *, fills: str = "outline",
                   arc_tolerance: float = tolerances.ARC_TOLERANCE, **compose_options) -> Strokes:
    """Read an SVG document into strokes in paper space (metres, y up; see the module doc).

    data : the file's bytes. fills : "outline" (fill-only shapes give their outline), "skip"
    or "hatch". arc_tolerance : metres, largest deviation of the cubics from an arc.
    compose_options : ``clip``, ``occlude``, ``hatch_spacing``, ... of
    :func:`~ssk_cli.drawing.compose.compose` (``clip="none"`` also leaves nested viewports
    unclipped).
    Raises InputError (malformed XML, not an SVG, bad attribute values), EmptyInputError
    (nothing drawable), UsageError (bad ``fills`` or tolerance)."""
    if not (isinstance(arc_tolerance, (int, float)) and math.isfinite(arc_tolerance) and arc_tolerance > 0):
        raise UsageError(f"arc tolerance must be a positive number of metres, got {arc_tolerance}")
    from .compose import check_options, compose

    check_options(fills, compose_options.get("clip", "page"), compose_options.get("hatch_spacing", 0.003),
                  compose_options.get("hatch_angle", 45.0))
    text, font = compose_options.pop("text", "hershey"), compose_options.pop("font", "futural")
    scene = svg_scene(data, arc_tolerance=arc_tolerance, viewports=compose_options.get("clip", "page") != "none",
                      text=text, font=font)
    return compose(scene, fills=fills, **compose_options)[0]


def svg_scene(data: bytes, *, arc_tolerance: float = tolerances.ARC_TOLERANCE, viewports: bool = True,
              text: str = "hershey", font: str = "futural", language: str = DEFAULT_LANGUAGE,
              folder: str | None = None, images: dict | None = None, size_to: tuple | None = None):
    """Read an SVG document into a :class:`~ssk_cli.drawing.compose.Scene`: every painted
    shape's geometry in paper space (metres, y up), its paints, fill rule and clip region
    (``clip-path``, ``mask`` and, when ``viewports``, nested viewports, as shapely geometry),
    and the page. language : the language tag ``systemLanguage`` is matched against. folder :
    where files an ``<image>`` names are looked for (None: none are read); images : the raster
    options of ``<image>``s (:data:`.svg_image.DEFAULTS`); size_to : (width, height) metres or
    None the drawing will be scaled to (the images' pen width is taken on the drawing so scaled).
    Raises like :func:`svg_to_strokes`."""
    if not (isinstance(arc_tolerance, (int, float)) and math.isfinite(arc_tolerance) and arc_tolerance > 0):
        raise UsageError(f"arc tolerance must be a positive number of metres, got {arc_tolerance}")
    root = _parse_xml(data)
    if text not in TEXT_MODES:
        raise UsageError(f"`text` must be one of {', '.join(TEXT_MODES)}, got '{text}'")
    reader = _Reader(root, "outline", float(arc_tolerance))
    reader.viewport_clip = bool(viewports)
    reader.text_mode, reader.font = text, font      # the font is loaded (and checked) at the first <text>
    reader.language = str(language)
    reader.folder, reader.image_options, reader.size_to = folder, images, size_to
    return reader.read()


# ----------------------------------------------------------------------------------------
def _parse_xml(data: bytes):
    import xml.etree.ElementTree as ET

    if isinstance(data, str):
        data = data.encode("utf-8")
    if data[:2] == b"\x1f\x8b":       # .svgz
        data = _gunzip(data)
    body = data.lstrip(b"\xef\xbb\xbf").lstrip()
    if not body:
        raise EmptyInputError("the SVG file is empty; give an SVG drawing")
    if body.startswith(b"<?xml"):      # a declaration after leading blanks is still fine
        data = body
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        line, column = exc.position
        reason = str(exc).split(":")[0]
        raise InputError(f"malformed SVG: {reason} at line {line}, column {column + 1}; "
                         f"fix the XML there or re-export the drawing") from None
    except (LookupError, ValueError) as exc:     # unknown encoding in the XML declaration
        raise InputError(f"malformed SVG: {exc}; save the file as UTF-8") from None
    tag = root.tag if isinstance(root.tag, str) else ""
    ns, local = _split_tag(tag)
    if local != "svg" or ns not in ("", SVG_NS):
        raise InputError(f"not an SVG: the root element is <{local or tag}>, expected <svg>; "
                         f"give an SVG drawing or a pen recording (.json)")
    return root


def _gunzip(data: bytes) -> bytes:
    import zlib

    inflater = zlib.decompressobj(16 + zlib.MAX_WBITS)
    try:
        out = inflater.decompress(data, _MAX_SVGZ_BYTES)
    except zlib.error as exc:
        raise InputError(f"the compressed SVG (.svgz) is damaged ({exc}); re-export it") from None
    if inflater.unconsumed_tail:
        raise InputError(f"the compressed SVG expands to more than {_MAX_SVGZ_BYTES >> 20} MB; "
                         f"simplify the drawing")
    return out


def _split_tag(tag: str) -> tuple[str, str]:
    if tag.startswith("{"):
        ns, _, local = tag[1:].partition("}")
        return ns, local
    return "", tag


@lru_cache(maxsize=4096)
def _paint(text: str, current_color: str | None) -> str | None:
    return G.parse_paint(text, current_color)


class _Context:
    """What an element inherits: the map user units → metres (y down), the viewport size
    in user units (for %), CSS properties, the Inkscape layer, the <use> chain."""

    __slots__ = ("matrix", "matrix_index", "viewport", "props", "layer", "chain", "depth", "clip")

    def __init__(self, matrix, matrix_index, viewport, props, layer, chain, depth, clip=-1):
        self.matrix, self.matrix_index = matrix, matrix_index
        self.viewport, self.props, self.layer = viewport, props, layer
        self.chain, self.depth = chain, depth
        self.clip = clip          # innermost clip node (svg_clip), -1 for none


class _Reader:
    def __init__(self, root, fills: str, tolerance: float, parent: "_Reader | None" = None):
        self.root = root
        self.fills = fills
        self.tolerance = tolerance
        self.clip_mode = parent is not None       # reading a <clipPath>'s children
        self.mask_mode = False                    # reading a <mask>'s children (spawn(mask=True))
        self.item_width: list[float] = []         # mask mode: each item's stroke width, metres
        self.item_partial: list[bool] = []        # mask mode: painted with partial opacity or a gradient
        self.viewport_clip = parent.viewport_clip if parent else True
        self.ids = parent.ids if parent else {e.get("id"): e for e in root.iter()
                                                if isinstance(e.tag, str) and e.get("id")}
        self.matrices: list[np.ndarray] = []
        # every stroke's geometry in its local user units: cubic control points (8 floats
        # each) and arcs in endpoint form, converted together at the end
        self.flat: list[float] = []
        self.stroke_cubics: list[int] = []        # cubics of each stroke in ``flat``
        self.arc_params: list[tuple] = []
        self.arc_position: list[int] = []         # the arc precedes this cubic of its stroke
        self.arc_stroke: list[int] = []
        self.stroke_matrix: list[int] = []
        self.stroke_item: list[int] = []
        # painted shapes, in paint order: see compose.Scene
        self.item_stroke: list[str | None] = []
        self.item_fill: list[str | None] = []
        self.item_rule: list[str] = []
        self.item_clip: list[int] = []
        self.item_name: list[str] = []
        self.item_fill_name: list[str] = []
        self.item_dash: list = []                  # (pattern, offset) in metres, or None
        self.clip_nodes: list[tuple] = []          # see svg_clip.add_node
        self.clip_chain: tuple = parent.clip_chain if parent else ()
        self.n_segments = 0
        self.n_elements = 0
        self.counts = {"text": 0, "image": 0, "fill_skipped": 0, "hidden": 0, "unpainted": 0,
                       "shapes": 0}
        self.problems: list[str] = parent.problems if parent else []
        self.sheet = parent.sheet if parent else self._stylesheet(root)
        self.em = 16.0                  # px: the font size in force where lengths are read
        self.text_mode = parent.text_mode if parent else "hershey"
        self.language = parent.language if parent else DEFAULT_LANGUAGE
        self.folder = parent.folder if parent else None             # <image> files are read beside the SVG
        self.image_options = parent.image_options if parent else None
        self.image_scale = parent.image_scale if parent else 1.0    # paper metres per document metre
        self.size_to = None
        self.font = parent.font if parent else "futural"
        self.root_viewport = parent.root_viewport if parent else (300.0, 150.0)
        self.parents = parent.parents if parent else None

    def spawn(self, mask: bool = False) -> "_Reader":
        """A reader for a <clipPath>'s (or, with ``mask``, a <mask>'s) children sharing this
        one's ids, styles and problems."""
        sub = _Reader(self.root, self.fills, self.tolerance, parent=self)
        sub.clip_mode, sub.mask_mode = not mask, mask
        return sub

    def mask_geometry(self, target, matrix: np.ndarray, chain: tuple):
        """Painted area (shapely, metres, y down) of the children of the <mask> ``target``
        placed by ``matrix`` (its content space → metres): what the mask lets through, by
        :func:`~.svg_clip.mask_items_region`; chain : the clip paths and masks being read."""
        return self._defined_region(target, matrix, chain, mask=True)

    def clip_geometry(self, target, matrix: np.ndarray, chain: tuple):
        """Filled area (shapely, metres, y down) of the children of the <clipPath> ``target``
        placed by ``matrix`` (its user space → metres); chain : the clip paths being read."""
        return self._defined_region(target, matrix, chain, mask=False)

    def _defined_region(self, target, matrix: np.ndarray, chain: tuple, *, mask: bool):
        """The region a <mask> (``mask``) or <clipPath> ``target`` defines: its children read by a
        sub-reader with the properties inherited from where it stands (clip-rule & co.), placed by
        ``matrix``; :func:`~.svg_clip.mask_items_region` or :func:`~.svg_clip.items_region` of them."""
        sub = self.spawn(mask=mask)
        sub.clip_chain = chain
        if mask:
            sub.mask_target = target
        props = dict(_ROOT_PROPS)
        for ancestor in self._ancestors(target):
            props = sub._properties(ancestor, props) or props
        props = sub._properties(target, props)
        if props is None:
            return svg_clip.empty_region()
        sub.root_viewport = self.root_viewport
        sub._children(target, _Context(matrix, sub._add_matrix(matrix), self.root_viewport, props,
                                       None, (), 0))
        if not sub.stroke_matrix:
            return svg_clip.empty_region()
        segments, seg_stroke = sub._metre_segments()
        kept, seg_stroke = np.unique(seg_stroke, return_inverse=True)
        region = svg_clip.mask_items_region if mask else svg_clip.items_region
        return region(sub, segments, seg_stroke, kept)

    def _ancestors(self, elem) -> list:
        """The elements enclosing ``elem``, outermost (the root) first."""
        if getattr(self, "parents", None) is None:
            self.parents = {c: p for p in self.root.iter() for c in p}
        out = []
        while elem in self.parents:
            elem = self.parents[elem]
            out.append(elem)
        return out[::-1]

    # -- driver --
    def read(self):
        root = self.root
        width_px, height_px, vb_matrix, viewport = self._root_viewport(root)
        vb = self.root_viewbox
        self.root_viewport = viewport
        if self.size_to is not None and None not in (width_px, height_px) and any(v is not None for v in self.size_to):
            unit = tolerances.SVG_USER_UNIT     # as load.scale_factor: the largest size that fits
            self.image_scale = min(t / (d * unit) for t, d in zip(self.size_to, (width_px, height_px))
                                   if t is not None)
        to_metres = G.scale(tolerances.SVG_USER_UNIT, tolerances.SVG_USER_UNIT)
        matrix = to_metres @ self._transform(root) @ vb_matrix
        props = self._properties(root, dict(_ROOT_PROPS))
        if props is None:
            raise EmptyInputError("the root <svg> has display:none; nothing is drawn")
        if not self._conditions_hold(root):
            raise EmptyInputError(f"the root <svg> has systemLanguage '{root.get('systemLanguage')}' (or "
                                  f"requiredExtensions), which does not hold for the language "
                                  f"'{self.language}'; nothing is drawn")
        ctx = _Context(matrix, self._add_matrix(matrix), viewport, props, None, (), 0)
        ctx.clip = svg_clip.element_clip(self, root, ctx, matrix, None)   # clip-path on the root
        try:
            if self._expanded_size(root) > _MAX_ELEMENTS:  # before expanding anything
                raise self._too_many_elements()
            self._children(root, ctx)
        except RecursionError:
            raise InputError("the SVG nests groups too deeply to read; flatten it in your editor") from None
        try:        # clip paths are resolved in _assemble: their problems are reported too
            return self._assemble(width_px, height_px, has_page=vb is not None or None not in (width_px, height_px))
        finally:
            self._report()

    def _root_viewport(self, root):
        """Document size in px, the viewBox map, and the user-space viewport size."""
        vb = self._viewbox(root)
        self.root_viewbox = vb

        def absolute(name):
            text = root.get(name)
            if text is None or text.strip() in ("", "auto") or G.length_unit(text.strip()) == "%":
                return None
            try:
                G.parse_length(text, 0.0)
            except G.ValueSyntaxError as exc:
                self.problems.append(f"the root <svg> {name}: {exc}, ignored")
                return None
            value = self._length(root, name, 0.0)
            if not math.isfinite(value):
                raise InputError(f"the root <svg> has {name}='{text}', which is not a finite size")
            if value < 0:
                raise InputError(f"the root <svg> has a negative {name} '{text}'; give a positive size")
            if value == 0:
                raise EmptyInputError(f"the root <svg> has {name}='{text}', so nothing is drawn")
            return value

        def percent(name):
            text = (root.get(name) or "").strip()
            if text and G.length_unit(text) == "%":
                return self._length(root, name, 1.0)
            return 1.0

        w, h = absolute("width"), absolute("height")
        if vb is not None:
            vbw, vbh = vb[2], vb[3]
            if w is None and h is None:
                w, h = percent("width") * vbw, percent("height") * vbh
            elif w is None:
                w = h * vbw / vbh
            elif h is None:
                h = w * vbh / vbw
            if w <= 0 or h <= 0:
                raise EmptyInputError("the root <svg> has a zero size; nothing is drawn")
            matrix = self._viewbox_matrix(root, vb, (0.0, 0.0, w, h))
            return w, h, matrix, (vbw, vbh)
        viewport = (w or _CSS_DEFAULT_VIEWPORT[0], h or _CSS_DEFAULT_VIEWPORT[1])
        return w, h, G.IDENTITY, viewport

    # -- attributes --
    def _where(self, elem) -> str:
        _, local = _split_tag(elem.tag)
        ident = elem.get("id")
        return f"<{local} id=\"{ident}\">" if ident else f"<{local}>"

    def _length(self, elem, name: str, reference: float, default: float = 0.0) -> float:
        """Attribute ``name`` of ``elem`` in user units (``reference`` = 100 %, em/ex of the
        font size in force, ``self.em`` px); absent → ``default``; unreadable (an unknown unit
        such as vw or rem, junk) → ``default`` with a warning, as a browser ignores it."""
        text = elem.get(name)
        if text is None or not text.strip():
            return default
        try:
            return G.parse_length(text, reference, self.em)
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} attribute {name}: {exc}, ignored")
            return default

    def _viewbox(self, elem):
        text = elem.get("viewBox")
        if text is None or not text.strip():
            return None
        try:
            vb = G.parse_viewbox(text)
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} viewBox: {exc}, ignored")
            return None
        if not all(math.isfinite(v) for v in vb) or vb[2] < 0 or vb[3] < 0:
            self.problems.append(f"{self._where(elem)} viewBox '{text}' (a non-finite number or a "
                                 f"negative size) ignored")
            return None
        if vb[2] == 0 or vb[3] == 0:
            if elem is self.root:
                raise EmptyInputError(f"the root <svg> has an empty viewBox '{text}'; nothing is drawn")
            return "empty"
        return vb

    def _viewbox_matrix(self, elem, viewbox, viewport) -> np.ndarray:
        try:
            return G.viewbox_matrix(viewbox, elem.get("preserveAspectRatio"), viewport)
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} preserveAspectRatio: {exc}, xMidYMid meet used")
            return G.viewbox_matrix(viewbox, None, viewport)

    def _transform(self, elem, viewport=None) -> np.ndarray:
        """The element's transform (3, 3): the ``transform`` attribute, or a CSS ``transform``
        in ``style`` (which wins), about ``transform-origin`` (of ``viewport``, user units,
        for % and keywords; the root viewport when None). An unreadable value is ignored
        (identity) with a warning, as a browser does."""
        text = elem.get("transform")
        css = None
        style = elem.get("style")
        if style and "transform" in style:
            css = G.parse_style(style).get("transform")
        if css is None and self.sheet:
            css = self.sheet.declarations(_split_tag(elem.tag)[1], elem.get("id"), elem.get("class")).get("transform")
        if (text is None or not text.strip()) and css is None:
            return G.IDENTITY
        try:
            matrix = G.parse_css_transform(css) if css is not None else G.parse_transform(text)
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} transform: {exc}, ignored")
            return G.IDENTITY
        origin = elem.get("transform-origin")
        if style and "transform-origin" in style:
            origin = G.parse_style(style).get("transform-origin", origin)
        if origin and origin.strip():
            try:
                ox, oy = G.parse_transform_origin(origin, viewport or self.root_viewport, self.em)
            except G.ValueSyntaxError as exc:
                self.problems.append(f"{self._where(elem)} transform-origin: {exc}, ignored")
            else:
                matrix = G.translate(ox, oy) @ matrix @ G.translate(-ox, -oy)
        return matrix

    def _properties(self, elem, parent: dict) -> dict | None:
        """Inherited CSS properties of ``elem``; None when it has display:none."""
        attrib = elem.attrib
        own = {k: attrib[k] for k in _PROPERTIES if k in attrib}
        if self.sheet:     # presentation attributes < style sheet < style attribute
            rules = self.sheet.declarations(_split_tag(elem.tag)[1], attrib.get("id"), attrib.get("class"))
            own.update((k, v) for k, v in rules.items() if k in _PROPERTIES)
        style = attrib.get("style")
        if style:
            own.update((k, v) for k, v in G.parse_style(style).items() if k in _PROPERTIES)
        if not own:
            return parent
        if own.get("display", "").strip() == "none":
            return None
        props = dict(parent)
        for k, v in own.items():
            v = v.strip()
            if k == "display" or v == "inherit":
                continue
            if k in ("stroke", "fill", "color"):
                try:
                    _paint(v, None)
                except G.ValueSyntaxError as exc:
                    self.problems.append(f"{self._where(elem)} {k}: {exc}, ignored")
                    continue
            if k == "font-size":        # kept in px, resolved against the parent's
                try:
                    v = repr(G.parse_font_size(v, float(parent.get("font-size", 16.0))))
                except (G.ValueSyntaxError, ValueError) as exc:
                    self.problems.append(f"{self._where(elem)} font-size: {exc}, ignored")
                    continue
            props[k] = v
        return props

    def _stylesheet(self, root) -> G.StyleSheet:
        texts = []
        for e in root.iter():
            if isinstance(e.tag, str) and _split_tag(e.tag) in (("", "style"), (SVG_NS, "style")) \
                    and (e.get("type") or "text/css").strip().lower() == "text/css":
                texts.append("".join(e.itertext()))
        sheet = G.StyleSheet("\n".join(texts))
        if sheet.unsupported:
            self.problems.append(f"{sheet.unsupported} CSS selector(s) beyond tag, .class and #id "
                                 f"not applied")
        return sheet

    def _add_matrix(self, matrix: np.ndarray) -> int:
        self.matrices.append(matrix)
        return len(self.matrices) - 1

    def _child_context(self, ctx: _Context, elem, extra: np.ndarray | None = None,
                       viewport=None, viewport_rect=None) -> _Context | None:
        props = self._properties(elem, ctx.props)
        if props is None:
            return None
        self.em = float(props.get("font-size", 16.0))
        transform = self._transform(elem, ctx.viewport)
        clip = svg_clip.element_clip(self, elem, ctx, ctx.matrix @ transform, viewport_rect)
        if extra is not None:
            transform = transform @ extra
        if transform is G.IDENTITY:
            matrix, index = ctx.matrix, ctx.matrix_index
        else:
            matrix = ctx.matrix @ transform
            index = self._add_matrix(matrix)
        layer = ctx.layer
        if elem.get(f"{{{INKSCAPE_NS}}}groupmode") == "layer":
            layer = elem.get(f"{{{INKSCAPE_NS}}}label") or elem.get("id") or layer
        if ctx.depth > _MAX_DEPTH:
            raise InputError(f"the SVG nests elements more than {_MAX_DEPTH} deep; flatten it in your editor")
        return _Context(matrix, index, viewport or ctx.viewport, props, layer, ctx.chain, ctx.depth + 1, clip)

    # -- tree walk (document order) --
    def _children(self, elem, ctx: _Context) -> None:
        for child in elem:
            self._element(child, ctx)

    def _element(self, elem, ctx: _Context) -> None:
        if not isinstance(elem.tag, str):
            return                                     # comment / processing instruction
        self.n_elements += 1
        if self.n_elements > _MAX_ELEMENTS:
            raise self._too_many_elements()
        ns, tag = _split_tag(elem.tag)
        if ns not in ("", SVG_NS):
            return                                     # Inkscape/Sodipodi/RDF metadata
        if not self._conditions_hold(elem):
            return                                     # systemLanguage / requiredExtensions false
        if self.clip_mode and ctx.depth == 0 and tag not in _SHAPES and tag not in _TEXT and tag != "use":
            return      # a <clipPath> takes shapes, text and <use> of them only (SVG 1.1 §14.3.5)
        if tag in _SHAPES:
            child = self._child_context(ctx, elem)
            if child is not None:
                self._shape(elem, tag, child)
        elif tag in _CONTAINERS:
            child = self._child_context(ctx, elem)
            if child is None:
                return
            if tag == "switch":
                self._switch(elem, child)
            else:
                self._children(elem, child)
        elif tag == "svg":
            self._nested_svg(elem, ctx, None, None)
        elif tag == "use":
            self._use(elem, ctx)
        elif tag == "text" and self.text_mode == "hershey" and not (self.clip_mode or self.mask_mode):
            child = self._child_context(ctx, elem)
            if child is not None:
                self._text(elem, child)
        elif tag in _TEXT:
            self.counts["text"] += 1
        elif tag == "image" and not (self.clip_mode or self.mask_mode):
            child = self._child_context(ctx, elem)
            if child is not None:
                from .svg_image import draw_image

                draw_image(self, elem, child)
        # everything else (defs, symbol, clipPath, mask, marker, pattern, gradients,
        # style, metadata, animation, ...) is not drawn by itself

    def _switch(self, elem, ctx: _Context) -> None:
        """A ``<switch>``: its first SVG child element whose conditions hold is drawn."""
        for sub in elem:
            if isinstance(sub.tag, str) and _split_tag(sub.tag)[0] in ("", SVG_NS) and self._conditions_hold(sub):
                self._element(sub, ctx)
                break

    def _conditions_hold(self, elem) -> bool:
        """SVG's conditional processing (§5.8): ``requiredExtensions`` present is false (ssk
        supports none); ``systemLanguage`` (a comma-separated list of language tags) is true
        when one tag is the reader's language (``self.language``, :data:`DEFAULT_LANGUAGE`) or
        one starts with it and "-" ("en" matches "en-GB"), or the language starts with the tag and
        "-"; an empty list is false. An element whose conditions are false is not drawn, and a
        ``<switch>`` draws its first child whose conditions hold."""
        if elem.get("requiredExtensions") is not None:
            return False
        text = elem.get("systemLanguage")
        if text is None:
            return True
        user = self.language.strip().lower()
        for tag in (t.strip().lower() for t in text.split(",")):
            if tag and (tag == user or tag.startswith(user + "-") or user.startswith(tag + "-")):
                return True
        return False

    @staticmethod
    def _too_many_elements() -> InputError:
        return InputError(f"the SVG expands to more than {_MAX_ELEMENTS:,} elements (nested <use>?); "
                          f"simplify the drawing")

    def _expanded_size(self, root) -> int:
        """Element instances a walk from ``root`` visits, each <use> copy counted, computed
        without expanding: every element's size once (memoised), so a few KB of nested
        <use> cannot cost time before it is refused. Not-drawn containers count 1 unless used."""
        memo: dict[tuple[int, bool], int] = {}
        busy: set[int] = set()
        hidden = ("defs", "symbol", "clipPath", "mask", "marker", "pattern")

        def size(e, used: bool) -> int:
            key = (id(e), used)
            if key in memo:
                return memo[key]
            if id(e) in busy:  # a <use> cycle: the walk reports it
                return 0
            busy.add(id(e))
            tag = _split_tag(e.tag)[1]
            n = 1
            if used or tag not in hidden:
                n += sum(size(c, False) for c in e if isinstance(c.tag, str))
            if tag == "use":
                href = (e.get(XLINK_HREF) or e.get("href") or "").strip()
                target = self.ids.get(href[1:]) if href.startswith("#") else None
                n += size(target, True) if target is not None else 0
            busy.discard(id(e))
            memo[key] = n
            return n

        return size(root, True)

    def _viewport_context(self, elem, ctx: _Context, x, y, w, h, viewbox_source) -> _Context | None:
        """Context for the children of a nested <svg> (or an instanced <symbol>)."""
        if w <= 0 or h <= 0:
            return None
        vb = self._viewbox(viewbox_source)
        if vb == "empty":
            return None
        if vb is None:
            extra, viewport = G.translate(x, y), (w, h)
        else:
            extra = self._viewbox_matrix(viewbox_source, vb, (x, y, w, h))
            viewport = (vb[2], vb[3])
        return self._child_context(ctx, elem, extra, viewport, viewport_rect=(x, y, w, h))

    def _nested_svg(self, elem, ctx: _Context, width: float | None, height: float | None) -> None:
        vw, vh = ctx.viewport
        x = self._length(elem, "x", vw)
        y = self._length(elem, "y", vh)
        w = width if width is not None else self._length(elem, "width", vw, vw)
        h = height if height is not None else self._length(elem, "height", vh, vh)
        child = self._viewport_context(elem, ctx, x, y, w, h, elem)
        if child is not None:
            self._children(elem, child)

    def _use(self, elem, ctx: _Context) -> None:
        href = (elem.get(XLINK_HREF) or elem.get("href") or "").strip()
        if not href:
            return
        if not href.startswith("#"):
            self.problems.append(f"{self._where(elem)} refers to another file ('{href}'), not drawn")
            return
        target = self.ids.get(href[1:])
        if target is None:
            self.problems.append(f"{self._where(elem)} refers to a missing element '{href}'")
            return
        if href in ctx.chain or self._contains_use_of(target, elem):
            self.problems.append(f"{self._where(elem)} refers to '{href}', which contains it "
                                 f"(a circular <use>), not drawn")
            return
        if self.clip_mode and ctx.depth == 0 and _split_tag(target.tag)[1] not in _SHAPES | _TEXT:
            return      # in a <clipPath>, <use> of a shape or text only
        vw, vh = ctx.viewport
        x, y = self._length(elem, "x", vw), self._length(elem, "y", vh)
        child = self._child_context(ctx, elem, G.translate(x, y))
        if child is None:
            return
        child.chain = ctx.chain + (href,)
        ns, tag = _split_tag(target.tag)
        if ns not in ("", SVG_NS):
            return
        has_w, has_h = elem.get("width"), elem.get("height")
        w = self._length(elem, "width", vw) if has_w else None
        h = self._length(elem, "height", vh) if has_h else None
        if tag == "symbol":
            inner = self._viewport_context(target, child, 0.0, 0.0,
                                           vw if w is None else w, vh if h is None else h, target)
            if inner is not None:
                self._children(target, inner)
        elif tag == "svg":
            self._nested_svg(target, child, w, h)
        else:
            self._element(target, child)

    def _contains_use_of(self, target, use) -> bool:
        """Whether ``target`` is, or holds, the <use> element ``use`` or an element whose
        <use> chain leads back to it (a cycle a browser refuses: the <use> is not drawn)."""
        memo = self.__dict__.setdefault("_cycle_memo", {})
        key = (id(target), id(use))
        if key in memo:
            return memo[key]
        memo[key] = False          # in progress: a cycle not through ``use`` is found elsewhere
        found = False
        for e in target.iter():
            if e is use:
                found = True
                break
            if isinstance(e.tag, str) and _split_tag(e.tag)[1] == "use":
                href = (e.get(XLINK_HREF) or e.get("href") or "").strip()
                inner = self.ids.get(href[1:]) if href.startswith("#") else None
                if inner is not None and self._contains_use_of(inner, use):
                    found = True
                    break
        memo[key] = found
        return found

    # -- shapes --
    def _shape(self, elem, tag: str, ctx: _Context) -> None:
        props = ctx.props
        color = props.get("color", "black")
        current = _paint(color, "#000000") if color.lower() != "currentcolor" else "#000000"
        stroke = _paint(props.get("stroke", "none"), current)
        if stroke is not None and (_zero(props.get("stroke-width")) or _zero(props.get("stroke-opacity"))):
            stroke = None
        fill = _paint(props.get("fill", "black"), current)
        if fill is not None and (_zero(props.get("fill-opacity")) or tag == "line"):
            fill = None
        hidden = props.get("visibility", "visible").strip() in ("hidden", "collapse")
        if self.mask_mode and not hidden:
            self._mask_paint(elem, props, stroke, fill)
        if self.clip_mode:          # a clip path's child: its geometry, whatever its paint
            stroke, fill = None, (None if hidden else "#000000")
        if stroke is None and fill is None:
            self.counts["unpainted"] += 1
            return
        if hidden:
            self.counts["hidden"] += 1
            return
        subpaths = self._geometry(elem, tag, ctx)
        if not subpaths:
            return
        self._record(elem, subpaths, stroke, fill, ctx)

    def _mask_paint(self, elem, props: dict, stroke, fill) -> None:
        """Mask mode: note for the next recorded item whether its paint is partial (a gradient
        or pattern ``url(…)``, or an opacity strictly between 0 and 1: drawn as visible)."""
        raw = [props.get("fill", "black")] if fill is not None else []
        raw += [props.get("stroke", "none")] if stroke is not None else []
        partial = any(v.strip().startswith("url(") for v in raw)
        for name in ("opacity", "fill-opacity", "stroke-opacity"):
            text = svg_clip.own_property(self, elem, name) if name == "opacity" else props.get(name)
            try:
                value = float(text.strip().rstrip("%")) / (100.0 if text.strip().endswith("%") else 1.0) \
                    if text else 1.0
            except ValueError:
                value = 1.0
            partial |= 0.0 < value < 1.0
        self.pending_partial = partial

    def _record(self, elem, subpaths: list[Subpath], stroke, fill, ctx: _Context) -> None:
        """One painted item of ``subpaths`` (local user units of ``ctx``)."""
        props = ctx.props
        self.counts["shapes"] += 1
        item = len(self.item_stroke)
        rule = props.get("clip-rule" if self.clip_mode else "fill-rule", "nonzero").strip()
        self.item_stroke.append(stroke)
        self.item_fill.append(fill)
        self.item_rule.append("evenodd" if rule == "evenodd" else "nonzero")
        self.item_clip.append(ctx.clip)
        self.item_name.append((ctx.layer or props.get("stroke") or str(stroke)).strip())
        self.item_fill_name.append((ctx.layer or props.get("fill") or str(fill)).strip())
        self.item_dash.append(self._dash(elem, ctx) if stroke is not None else None)
        if self.mask_mode:
            width = _width(props.get("stroke-width"))
            self.item_width.append(width * math.sqrt(abs(float(np.linalg.det(ctx.matrix[:2, :2])))))
            self.item_partial.append(getattr(self, "pending_partial", False))
        for sp in subpaths:
            if stroke is None and not sp.closed and sp.start != sp.end:   # the fill's boundary
                (x0, y0), (x1, y1) = sp.end, sp.start
                dx, dy = (x1 - x0) / 3.0, (y1 - y0) / 3.0
                sp.flat.extend((x0, y0, x0 + dx, y0 + dy, x1 - dx, y1 - dy, x1, y1))
            stroke_index = len(self.stroke_cubics)
            self.flat.extend(sp.flat)
            self.stroke_cubics.append(len(sp.flat) // 8)
            for pos, params in sp.arcs:
                self.arc_params.append(params)
                self.arc_position.append(pos)
                self.arc_stroke.append(stroke_index)
            self.stroke_matrix.append(ctx.matrix_index)
            self.stroke_item.append(item)
            self.n_segments += sp.n_primitives
        if self.n_segments > _MAX_SEGMENTS:
            raise InputError(f"the SVG expands to more than {_MAX_SEGMENTS:,} segments "
                             f"(nested <use>?); simplify the drawing")

    # -- text --
    def _text(self, elem, ctx: _Context) -> None:
        """A ``<text>`` and its ``<tspan>``s drawn in the Hershey font ``self.font``
        (:mod:`.text`): each colour's glyph lines one stroked item in that colour (the text's
        fill, else its stroke)."""
        from . import text as T

        raw: list = []
        lists: dict[int, dict] = {}
        self._text_chars(elem, ctx, (), raw, lists)
        chars = T.collapse_spaces(raw)
        counters: dict[int, int] = {}
        laid = []
        for ch, info in chars:
            pos = {"x": None, "y": None, "dx": 0.0, "dy": 0.0}
            for key in info["chain"]:                    # outermost first: inner lists win
                k = counters.get(key, 0)
                counters[key] = k + 1
                values = lists[key]
                for name in ("x", "y", "dx", "dy"):
                    if k < len(values[name]):
                        pos[name] = values[name][k]
            laid.append((ch, {**info, **pos}))
        try:
            runs, missing = T.layout(laid, self.font)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        if missing:
            self.problems.append(f"{self._where(elem)}: {missing} character(s) the font '{self.font}' "
                                 f"has no glyph for, left blank")
        by_key: dict = {}
        for key, polylines in runs:
            by_key.setdefault(key, []).extend(polylines)
        for (color, sub_ctx), polylines in by_key.items():
            subpaths = [sp for line in polylines for sp in polyline_subpaths(np.asarray(line, dtype=float), False)]
            if subpaths:
                self.counts["text_drawn"] = self.counts.get("text_drawn", 0) + 1
                self._record(elem, subpaths, color, None, sub_ctx)

    def _text_chars(self, elem, ctx: _Context, chain: tuple, out: list, lists: dict, path=None) -> None:
        """Characters of ``elem`` (a <text>, <tspan> or <textPath>) and its children in order,
        each with the size, anchor, colour, the chain of elements whose x/y/dx/dy lists place
        it and, inside a <textPath>, the path (:meth:`_text_path`) it is laid along."""
        vw, vh = ctx.viewport
        key = id(elem)
        values = {}
        for name, ref in (("x", vw), ("y", vh), ("dx", vw), ("dy", vh)):
            text = elem.get(name)
            parsed = []
            if text and text.strip():
                for v in text.replace(",", " ").split():
                    try:
                        parsed.append(G.parse_length(v, ref, self.em))
                    except G.ValueSyntaxError as exc:
                        self.problems.append(f"{self._where(elem)} attribute {name}: {exc}, ignored")
                        parsed = []
                        break
            values[name] = parsed
        lists[key] = values
        chain = chain + (key,)
        props = ctx.props
        color = props.get("color", "black")
        current = _paint(color, "#000000") if color.lower() != "currentcolor" else "#000000"
        fill = _paint(props.get("fill", "black"), current)
        stroke = _paint(props.get("stroke", "none"), current)
        paint = fill if fill is not None and not _zero(props.get("fill-opacity")) else stroke
        hidden = props.get("visibility", "visible").strip() in ("hidden", "collapse")
        info = {"size": float(props.get("font-size", 16.0)), "anchor": (props.get("text-anchor") or "start").strip(),
                "chain": chain, "key": (paint, ctx) if paint is not None and not hidden else None,
                "path": path}

        def add(text):
            for ch in text or "":
                out.append((ch, info))

        add(elem.text)
        for child in elem:
            tag = _split_tag(child.tag)[1] if isinstance(child.tag, str) else ""
            if tag in ("tspan", "a") and self._conditions_hold(child):
                sub = self._child_context(ctx, child)
                if sub is not None:
                    self._text_chars(child, sub, chain, out, lists, path)
            elif tag == "textPath" and path is None:      # a textPath inside a textPath is not drawn
                sub = self._child_context(ctx, child)
                along = self._text_path(child, ctx)
                if sub is not None and along is not None:
                    self._text_chars(child, sub, chain, out, lists, along)
            add(child.tail)

    def _text_path(self, elem, ctx: _Context):
        """The path a ``<textPath>`` lays its characters along: (chords (p, 2, 2) in the text's
        user units, arc length at each chord's start and the end (p + 1,), start offset in user
        units) — the referenced
        ``<path>`` (its own ``transform`` applied) flattened within a hundredth of a user unit,
        its subpaths one after another; ``startOffset`` a length or % of the path's length.
        None (its text not drawn, with a warning) when it refers to no <path>."""
        from .sample import evaluate, flat_pieces

        href = (elem.get(XLINK_HREF) or elem.get("href") or "").strip()
        target = self.ids.get(href[1:]) if href.startswith("#") else None
        own = elem.get("path")                            # SVG 2: the path data itself
        if own is None and (target is None or _split_tag(target.tag)[1] != "path"):
            self.problems.append(f"{self._where(elem)} refers to '{href}', which is no <path>: its text not drawn")
            return None
        subpaths, _ = parse_path_data(own if own is not None else target.get("d") or "")
        sub = self.spawn()
        sub.clip_mode = False
        index = sub._add_matrix(G.IDENTITY if own is not None else self._transform(target, ctx.viewport))
        for sp in subpaths:
            sub.flat.extend(sp.flat)
            sub.stroke_cubics.append(len(sp.flat) // 8)
            for pos, params in sp.arcs:
                sub.arc_params.append(params)
                sub.arc_position.append(pos)
                sub.arc_stroke.append(len(sub.stroke_cubics) - 1)
            sub.stroke_matrix.append(index)
        if not sub.stroke_matrix:
            return None
        local, seg_stroke = sub._local_segments()
        m = sub.matrices[index]
        cubics = local @ m[:2, :2].T + m[:2, 2]
        if not len(cubics):
            return None
        owner, t0, t1 = flat_pieces(cubics, 0.01, math.inf)
        ends = evaluate(cubics[owner], np.stack([t0, t1], axis=1))             # (p, 2, 2)
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1))])
        text = (elem.get("startOffset") or "").strip()
        start = 0.0
        if text:
            try:
                start = G.parse_length(text, float(cum[-1]), self.em)
            except G.ValueSyntaxError as exc:
                self.problems.append(f"{self._where(elem)} startOffset: {exc}, 0 used")
        return ends, cum, start

    def _dash(self, elem, ctx: _Context):
        """The stroke's dash pattern and offset in metres ((list, float)), or None for a solid
        stroke (``none``, an error, a zero sum: SVG's rules, :mod:`.dashes`). Lengths are in
        the element's user units, scaled to metres by the square root of its transform's
        area scale (exact for similarity transforms; under a non-uniform scale the pattern is
        that average size)."""
        from .dashes import normalise_pattern

        text = (ctx.props.get("stroke-dasharray") or "none").strip()
        if text in ("none", ""):
            return None
        vw, vh = ctx.viewport
        diag = math.sqrt((vw * vw + vh * vh) / 2.0)
        try:
            values = [G.parse_length(v, diag, self.em) for v in text.replace(",", " ").split()]
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} stroke-dasharray: {exc}, drawn solid")
            return None
        pattern = normalise_pattern(values)
        if pattern is None:
            if any(v < 0 for v in values):
                self.problems.append(f"{self._where(elem)} stroke-dasharray '{text}' has a negative "
                                     f"length, drawn solid")
            return None
        try:
            offset = G.parse_length((ctx.props.get("stroke-dashoffset") or "0").strip(), diag, self.em)
        except G.ValueSyntaxError as exc:
            self.problems.append(f"{self._where(elem)} stroke-dashoffset: {exc}, 0 used")
            offset = 0.0
        scale = math.sqrt(abs(float(np.linalg.det(ctx.matrix[:2, :2]))))
        if not scale > 0:
            return None
        return [v * scale for v in pattern], offset * scale

    def _geometry(self, elem, tag: str, ctx: _Context) -> list[Subpath]:
        vw, vh = ctx.viewport
        if tag == "path":
            d = elem.get("d") or ""
            subpaths, error = parse_path_data(d)
            if error:
                self.problems.append(f"{self._where(elem)} path data: {error}; drawn up to there")
            return subpaths
        if tag == "line":
            b = PathBuilder()
            b.move(self._length(elem, "x1", vw), self._length(elem, "y1", vh))
            b.line(self._length(elem, "x2", vw), self._length(elem, "y2", vh))
            return b.result()
        if tag in ("polyline", "polygon"):
            text = elem.get("points") or ""
            v, whole = G.number_list_prefix(text)
            if not whole:
                self.problems.append(f"{self._where(elem)} points: not a list of numbers after "
                                     f"{len(v)} of them, drawn up to there")
            if len(v) % 2:
                self.problems.append(f"{self._where(elem)} points: odd count of numbers, the last dropped")
                v = v[:-1]
            return polyline_subpaths(np.array(v, dtype=float).reshape(-1, 2), closed=tag == "polygon")
        diag = math.sqrt((vw * vw + vh * vh) / 2.0)
        if tag == "circle":
            r = self._length(elem, "r", diag)
            if r <= 0:
                return []
            return ellipse_subpaths(self._length(elem, "cx", vw), self._length(elem, "cy", vh), r, r)
        if tag == "ellipse":
            rx, ry = self._radius(elem, "rx", vw), self._radius(elem, "ry", vh)
            rx, ry = (ry if rx is None else rx), (rx if ry is None else ry)
            if rx is None or rx <= 0 or ry <= 0:
                return []
            return ellipse_subpaths(self._length(elem, "cx", vw), self._length(elem, "cy", vh), rx, ry)
        # rect
        x, y = self._length(elem, "x", vw), self._length(elem, "y", vh)
        w, h = self._length(elem, "width", vw), self._length(elem, "height", vh)
        if w <= 0 or h <= 0:
            return []
        rx, ry = self._radius(elem, "rx", vw), self._radius(elem, "ry", vh)
        if rx is None and ry is None:
            rx = ry = 0.0
        rx, ry = (ry if rx is None else rx), (rx if ry is None else ry)
        if rx <= 0 or ry <= 0:            # one radius zero: square corners (SVG 1.1 §9.2)
            rx = ry = 0.0
        return rect_subpaths(x, y, w, h, min(rx, w / 2.0), min(ry, h / 2.0))

    def _radius(self, elem, name: str, reference: float) -> float | None:
        """rx/ry: None when absent, 'auto' or negative (an error, so treated as absent)."""
        text = elem.get(name)
        if text is None or text.strip() in ("", "auto"):
            return None
        value = self._length(elem, name, reference)
        return value if value >= 0 else None

    # -- output --
    def _report(self) -> None:
        c = self.counts
        if c["text"]:
            warnings.warn(f"skipped {c['text']} <text> element(s): text is not drawn; "
                          f"draw it with `text` hershey, or convert it to paths in your editor",
                          SskWarning, stacklevel=3)
        if self.problems:
            more = f" (and {len(self.problems) - 3} more)" if len(self.problems) > 3 else ""
            warnings.warn("; ".join(self.problems[:3]) + more, SskWarning, stacklevel=3)

    def _local_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """All strokes' cubics in local units, arcs converted and put in their place:
        (K, 4, 2) control points and (K,) stroke of each."""
        matrices = np.stack(self.matrices)
        stroke_matrix = np.asarray(self.stroke_matrix)
        cubics = np.array(self.flat, dtype=float).reshape(-1, 4, 2)
        per_stroke = np.asarray(self.stroke_cubics)
        cubic_stroke = np.repeat(np.arange(len(per_stroke)), per_stroke)
        if not self.arc_params:
            return cubics, cubic_stroke
        arc_stroke = np.asarray(self.arc_stroke)
        params = np.array(self.arc_params, dtype=float)
        linear = matrices[stroke_matrix[arc_stroke], :2, :2]
        arc_cubics, arc_counts = arcs_to_cubics(params, linear, self.tolerance)
        # order of the primitives inside each stroke: the arcs placed before cubic ``pos``
        # come first, in their own order; then that cubic
        cubic_index = np.arange(len(cubics)) - np.repeat(np.cumsum(per_stroke) - per_stroke, per_stroke)
        n_arcs = len(params)
        stroke = np.concatenate([arc_stroke, cubic_stroke])
        position = np.concatenate([np.asarray(self.arc_position), cubic_index])
        kind = np.concatenate([np.zeros(n_arcs, np.int64), np.ones(len(cubics), np.int64)])
        order = np.lexsort((np.arange(len(stroke)), kind, position, stroke))
        count = np.concatenate([arc_counts, np.ones(len(cubics), np.int64)])
        offset = np.empty(len(stroke), np.int64)
        offset[order] = np.cumsum(count[order]) - count[order]
        out = np.empty((int(count.sum()), 4, 2))
        out[offset[n_arcs:]] = cubics
        arc_of = np.repeat(np.arange(n_arcs), arc_counts)
        within = np.arange(len(arc_of)) - np.repeat(np.cumsum(arc_counts) - arc_counts, arc_counts)
        out[offset[arc_of] + within] = arc_cubics
        seg_stroke = np.repeat(stroke[order], count[order])
        return out, seg_stroke

    def _metre_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Every subpath's cubics in metres, y down (K, 4, 2), single-point cubics dropped, and
        the subpath of each (K,)."""
        local, seg_stroke = self._local_segments()
        mats = np.stack(self.matrices)[np.asarray(self.stroke_matrix)[seg_stroke]]   # (K, 3, 3)
        with np.errstate(invalid="ignore", over="ignore"):     # 1e999-style input: refused below
            segments = apply_affine(mats[:, :2, :2], mats[:, :2, 2], local)
        if not np.isfinite(segments).all():
            raise InputError("the SVG has coordinates or transforms too large to compute with "
                             "(e.g. 1e999); fix those numbers")
        keep = np.any(segments != segments[:, :1, :], axis=(1, 2))   # drop single-point segments
        return segments[keep], seg_stroke[keep]

    def _assemble(self, width_px: float | None, height_px: float | None, has_page: bool):
        from .compose import Scene

        if not self.stroke_matrix:
            raise EmptyInputError(self._empty_message())
        segments, seg_stroke = self._metre_segments()
        if not len(segments):
            raise EmptyInputError("every shape in the SVG has zero length; nothing is drawn")
        kept_strokes, seg_stroke = np.unique(seg_stroke, return_inverse=True)
        dots = len(self.stroke_matrix) - len(kept_strokes)
        if dots:
            warnings.warn(f"dropped {dots} zero-length subpath(s) (dots, or shapes collapsed by a "
                          f"singular transform); draw dots as small circles to keep them",
                          SskWarning, stacklevel=3)
        unit = tolerances.SVG_USER_UNIT
        if width_px is None:
            extent = max(float(segments[..., 0].max()), 0.0)
            width = extent if extent > 0 else _CSS_DEFAULT_VIEWPORT[0] * unit
        else:
            width = width_px * unit
        if height_px is None:
            extent = max(float(segments[..., 1].max()), 0.0)
            height = extent if extent > 0 else _CSS_DEFAULT_VIEWPORT[1] * unit
        else:
            height = height_px * unit
        clips = svg_clip.resolve(self, segments, seg_stroke, kept_strokes, height)
        segments[..., 1] = height - segments[..., 1]                # y down → y up
        return Scene(segments=segments, segment_stroke=seg_stroke.astype(np.int64),
                     stroke_item=np.asarray(self.stroke_item, dtype=np.int64)[kept_strokes],
                     item_stroke=self.item_stroke, item_fill=self.item_fill, item_rule=self.item_rule,
                     item_clip=[clips[c] if c >= 0 else None for c in self.item_clip],
                     item_name=self.item_name, item_fill_name=self.item_fill_name,
                     width=width, height=height, has_page=has_page, item_dash=self.item_dash)

    def _empty_message(self) -> str:
        c = self.counts
        if c["fill_skipped"] and not (c["hidden"] or c["shapes"]):
            return (f"nothing to draw: all {c['fill_skipped']} shape(s) are fill-only and `fills` skip "
                    f"was given; use `fills` outline to draw their outlines")
        reasons = []
        if c["fill_skipped"]:
            reasons.append(f"{c['fill_skipped']} fill-only shape(s) skipped (`fills` skip)")
        if c["hidden"]:
            reasons.append(f"{c['hidden']} hidden")
        if c["unpainted"]:
            reasons.append(f"{c['unpainted']} with neither stroke nor fill")
        if c["text"]:
            reasons.append(f"{c['text']} <text> skipped")
        if self.problems:  # e.g. path data broken before its first segment
            reasons.append(self.problems[0])
        detail = f" ({', '.join(reasons)})" if reasons else ""
        return (f"the SVG holds no drawable shape{detail}; give a drawing with paths or basic "
                f"shapes (text is drawn with `text` hershey)")


def _width(text: str | None) -> float:
    """A ``stroke-width`` in user units (1 when absent or unreadable; % of 1 px)."""
    if not text:
        return 1.0
    try:
        return max(G.parse_length(text.strip(), 1.0), 0.0)
    except G.ValueSyntaxError:
        return 1.0


def _zero(text: str | None) -> bool:
    """True when a stroke-width/opacity value is exactly zero."""
    if not text:
        return False
    try:
        return G.parse_length(text.strip(), 0.0) == 0.0
    except G.ValueSyntaxError:
        return False
