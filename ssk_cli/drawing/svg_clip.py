"""Clipping of the SVG reader: ``clip-path`` (SVG 1.1 §14.3) and nested viewports.

A clip is a node of a tree (``reader.clip_nodes``): an element with ``clip-path="url(#c)"``
or a nested ``<svg>``/instanced ``<symbol>`` (whose viewport clips unless ``overflow`` is
``visible`` or ``auto``) adds a node whose parent is the clip in force around it, so nested
clips intersect. A node is ``("rect", (x, y, w, h), matrix, parent)`` or
``("path", clipPath element, matrix, parent)``; ``matrix`` maps the referencing element's user
space to metres (y down). After the tree walk :func:`resolve` turns every node into a shapely
region: a ``<clipPath>``'s children (shapes and ``<use>``, each with its own ``transform``,
visibility and ``clip-rule``) are read by a sub-reader and their filled areas united, in the
user space of the referencing element (``clipPathUnits="userSpaceOnUse"``, the default) or of
its bounding box (``objectBoundingBox``: the exact box of the geometry under the node, in
that user space); the ``<clipPath>``'s own ``transform`` and ``clip-path`` apply. A reference
to no element, or to one that is not a ``<clipPath>``, is dropped with a warning (the element
is drawn unclipped, as resvg and browsers do); a reference back into a clip path being read
(a cycle) is dropped with a warning and the rest of the clip stays.
"""

from __future__ import annotations

import re

import numpy as np

from .. import tolerances
from . import svg_geom as G
from .sample import bernstein_range

# shapely (and .regions) are imported when a clip is resolved: a drawing without clips
# starts without them

_URL_RE = re.compile(r"url\(\s*['\"]?#([^'\")\s]+)['\"]?\s*\)")
_MAX_CLIP_DEPTH = 32


def _local(tag) -> str:
    return tag.rpartition("}")[2] if isinstance(tag, str) else ""


def own_property(reader, elem, name: str) -> str | None:
    """A non-inherited property of ``elem``: ``style`` > style sheet > attribute."""
    style = elem.get("style")
    if style:
        value = G.parse_style(style).get(name)
        if value is not None:
            return value.strip()
    if reader.sheet:
        value = reader.sheet.declarations(_local(elem.tag), elem.get("id"), elem.get("class")).get(name)
        if value is not None:
            return value.strip()
    value = elem.get(name)
    return value.strip() if value is not None else None


def _reference(reader, elem, text: str, kind: str = "clipPath"):
    """The <clipPath> (or ``kind`` "mask": <mask>) element that a ``clip-path`` (``mask``)
    value ``text`` names, or None for ``none``."""
    if text in ("", "none"):
        return None
    attr = "clip-path" if kind == "clipPath" else "mask"
    m = _URL_RE.fullmatch(text)
    where = reader._where(elem)
    if m is None:
        reader.problems.append(f"{where} {attr} '{text}' is not url(#id), ignored")
        return None
    target = reader.ids.get(m.group(1))
    if target is None:
        reader.problems.append(f"{where} has {attr} '{text}', but no element has the id "
                               f"'{m.group(1)}': drawn un{'clipped' if kind == 'clipPath' else 'masked'}")
        return None
    if _local(target.tag) != kind:
        reader.problems.append(f"{where} has {attr} '{text}', which names a "
                               f"<{_local(target.tag)}>, not a <{kind}>: drawn "
                               f"un{'clipped' if kind == 'clipPath' else 'masked'}")
        return None
    return target


def element_clip(reader, elem, ctx, matrix: np.ndarray, viewport_rect) -> int:
    """The clip node in force for ``elem``'s content (``ctx.clip`` when it adds none).
    matrix : (3, 3) its user space → metres; viewport_rect : (x, y, w, h) of a nested
    viewport in that space, or None."""
    node = ctx.clip
    if viewport_rect is not None and reader.viewport_clip and (own_property(reader, elem, "overflow") or "hidden") not in ("visible", "auto"):
        reader.clip_nodes.append(("rect", viewport_rect, matrix, node))
        node = len(reader.clip_nodes) - 1
    target = _reference(reader, elem, own_property(reader, elem, "clip-path") or "")
    if target is not None:
        reader.clip_nodes.append(("path", target, matrix, node))
        node = len(reader.clip_nodes) - 1
    mask = own_property(reader, elem, "mask") if not reader.clip_mode else None
    target = _reference(reader, elem, mask or "", "mask")
    if target is not None:
        reader.clip_nodes.append(("mask", target, matrix, node))
        node = len(reader.clip_nodes) - 1
    return node


# ----------------------------------------------------------------------------------------
def _transform_points(matrix: np.ndarray, xy: np.ndarray) -> np.ndarray:
    return xy @ matrix[:2, :2].T + matrix[:2, 2]


def empty_region():
    """The empty region (a shapely Polygon)."""
    from shapely.geometry import Polygon

    return Polygon()


def _rect_region(rect, matrix):
    from shapely.geometry import Polygon

    x, y, w, h = rect
    corners = _transform_points(matrix, np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]]))
    return grown(Polygon(corners))


def grown(region):
    """``region`` grown by :data:`~ssk_cli.tolerances.CLIP_MARGIN`, so that a line drawn on
    its edge (a frame on the page's border) is kept whatever the rounding."""
    return region.buffer(tolerances.CLIP_MARGIN, join_style="mitre") if not region.is_empty else region


def _bounding_box(matrix, segments) -> tuple[float, float, float, float] | None:
    """Exact box (x, y, w, h) in the user space of ``matrix`` of cubics in metres (K, 4, 2)."""
    if not len(segments):
        return None
    local = _transform_points(np.linalg.inv(matrix), segments.reshape(-1, 2)).reshape(-1, 4, 2)
    lo, hi = bernstein_range(np.swapaxes(local, 1, 2))
    lo, hi = lo.min(axis=0), hi.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0] - lo[0]), float(hi[1] - lo[1])


def _clip_path_region(reader, target, matrix, under_segments, depth: int):
    """Region (metres, y down) of the <clipPath> ``target`` referenced from user space
    ``matrix``; under_segments : the cubics it clips (for objectBoundingBox)."""
    ident = target.get("id")
    if ident in reader.clip_chain or depth > _MAX_CLIP_DEPTH:
        reader.problems.append(f"<clipPath id=\"{ident}\"> is referred to from inside itself "
                               f"(a circular clip-path): that reference ignored")
        return None
    if (target.get("clipPathUnits") or "").strip() == "objectBoundingBox":
        box = _bounding_box(matrix, under_segments)
        if box is None or box[2] <= 0 or box[3] <= 0:
            return empty_region()
        matrix = matrix @ G.translate(box[0], box[1]) @ G.scale(box[2], box[3])
    region = grown(reader.clip_geometry(target, matrix @ reader._transform(target), reader.clip_chain + (ident,)))
    outer = _reference(reader, target, own_property(reader, target, "clip-path") or "")
    return _within_outer(reader, ident, region, outer, lambda: _clip_path_region(reader, outer, matrix, under_segments,
                                                                                   depth + 1))


def items_region(sub, segments: np.ndarray, seg_stroke: np.ndarray, kept: np.ndarray):
    """Union of the filled areas of a clip sub-reader's shapes (metres, y down), each under
    its ``clip-rule`` and its own clip."""
    import shapely

    from .regions import fill_region, stroke_rings

    clips = resolve(sub, segments, seg_stroke, kept, None)
    stroke_item = np.asarray(sub.stroke_item)[kept]
    rings = stroke_rings(segments, seg_stroke, tolerances.CLIP_TOLERANCE)
    parts = []
    for item in np.unique(stroke_item):
        mine = [rings[i] for i in np.flatnonzero(stroke_item == item)]
        area = fill_region(mine, sub.item_rule[item])
        node = sub.item_clip[item]
        parts.append(area if node < 0 or clips[node] is None else area.intersection(clips[node]))
    return shapely.union_all(parts) if parts else empty_region()


def resolve(reader, segments: np.ndarray, seg_stroke: np.ndarray, kept: np.ndarray,
            height: float | None) -> list:
    """Shapely region of every clip node of ``reader``. segments : (K, 4, 2) every kept
    subpath's cubics in metres, y down; seg_stroke (K) renumbered 0..S−1; kept (S) the
    reader's subpath index of each. height : metres, flip the regions to y up; None keeps y
    down."""
    nodes = reader.clip_nodes
    if not nodes:
        return []
    node_items = _items_under(reader, nodes)
    sub_item = np.asarray(reader.stroke_item, dtype=np.int64)[kept]
    out = []
    for index, (kind, what, matrix, parent) in enumerate(nodes):
        if kind == "rect":
            region = _rect_region(what, matrix)
        elif kind == "mask":
            under = np.isin(sub_item[seg_stroke], node_items[index])
            region = _mask_region(reader, what, matrix, segments[under], 0)
        else:
            under = np.isin(sub_item[seg_stroke], node_items[index]) if node_items else None
            region = _clip_path_region(reader, what, matrix, segments[under] if under is not None else
                                       segments[:0], 0)
        if parent >= 0 and out[parent] is not None:
            region = out[parent] if region is None else region.intersection(out[parent])
        out.append(region)            # None: no clip (a circular reference dropped)
    if height is not None:
        import shapely

        out = [shapely.transform(g, lambda xy: xy * [1.0, -1.0] + [0.0, height]) if g is not None else None
               for g in out]
    return out


def _items_under(reader, nodes) -> list[np.ndarray] | None:
    """Items whose clip chain holds each node (only when some clip uses objectBoundingBox)."""
    if not any(k == "mask" or (k == "path" and (w.get("clipPathUnits") or "").strip() == "objectBoundingBox")
               for k, w, _, _ in nodes):
        return None
    under: list[list[int]] = [[] for _ in nodes]
    for item, node in enumerate(reader.item_clip):
        while node >= 0:
            under[node].append(item)
            node = nodes[node][3]
    return [np.asarray(u, dtype=np.int64) for u in under]


# ----------------------------------------------------------------------------------------
# masks: a plotter cannot draw alpha, so a mask is a clip by what it paints
_MASK_DEFAULTS = (("x", -0.1), ("y", -0.1), ("width", 1.2), ("height", 1.2))
PARTIAL_NOTE = ("a <mask> paints with partial opacity or a gradient: a pen cannot draw alpha, so "
                "whatever it paints is drawn as visible")


def _fraction(reader, elem, name: str, default: float) -> float:
    """A maskUnits="objectBoundingBox" value: a number or a percentage of the box."""
    text = (elem.get(name) or "").strip()
    if not text:
        return default
    try:
        return float(text[:-1]) / 100.0 if text.endswith("%") else float(text)
    except ValueError:
        reader.problems.append(f"{reader._where(elem)} {name} '{text}' is not a number, {default:g} used")
        return default


def _mask_rect(reader, target, bbox) -> tuple | None:
    """The mask's region (x, y, w, h) in the referencing user space: ``x``/``y``/``width``/
    ``height`` (default −10 %, −10 %, 120 %, 120 %) of the bounding box ``bbox`` (maskUnits
    objectBoundingBox, the default) or in user space (userSpaceOnUse); None without a box."""
    if (target.get("maskUnits") or "").strip() == "userSpaceOnUse":
        vw, vh = reader.root_viewport
        refs = {"x": vw, "y": vh, "width": vw, "height": vh}
        return tuple(reader._length(target, name, refs[name], d * refs[name]) for name, d in _MASK_DEFAULTS)
    if bbox is None or bbox[2] <= 0 or bbox[3] <= 0:
        return None
    fx, fy, fw, fh = (_fraction(reader, target, name, d) for name, d in _MASK_DEFAULTS)
    return bbox[0] + fx * bbox[2], bbox[1] + fy * bbox[3], fw * bbox[2], fh * bbox[3]


def _mask_region(reader, target, matrix, under_segments, depth: int):
    """Region (metres, y down) a <mask> ``target`` lets through when referenced from user
    space ``matrix``: its painted area (:func:`mask_items_region`) inside its rectangle;
    the mask's own ``transform`` has no effect (SVG 1.1 §14.4); a ``mask`` on the <mask>
    intersects. None for a reference back into a mask being read (dropped with a warning)."""
    ident = target.get("id")
    if ident in reader.clip_chain or depth > _MAX_CLIP_DEPTH:
        reader.problems.append(f"<mask id=\"{ident}\"> is referred to from inside itself "
                               f"(a circular mask): that reference ignored")
        return None
    bbox = _bounding_box(matrix, under_segments)
    rect = _mask_rect(reader, target, bbox)
    if rect is None or rect[2] <= 0 or rect[3] <= 0:
        return empty_region()
    content = matrix
    if (target.get("maskContentUnits") or "").strip() == "objectBoundingBox":
        if bbox is None or bbox[2] <= 0 or bbox[3] <= 0:
            return empty_region()
        content = matrix @ G.translate(bbox[0], bbox[1]) @ G.scale(bbox[2], bbox[3])
    painted = reader.mask_geometry(target, content, reader.clip_chain + (ident,))
    region = grown(painted).intersection(_rect_region(rect, matrix))
    outer = _reference(reader, target, own_property(reader, target, "mask") or "", "mask")
    return _within_outer(reader, ident, region, outer, lambda: _mask_region(reader, outer, matrix, under_segments,
                                                                              depth + 1))


def _within_outer(reader, ident: str, region, outer, read_outer):
    """``region`` cut by the region of the clip path or mask ``outer`` that the element
    ``ident`` itself refers to (None: no such reference), read by ``read_outer()`` with
    ``ident`` on the reader's chain of references being read (so a loop back to it is dropped)."""
    if outer is None:
        return region
    saved = reader.clip_chain
    reader.clip_chain = saved + (ident,)
    try:
        outer_region = read_outer()
    finally:
        reader.clip_chain = saved
    return region if outer_region is None else region.intersection(outer_region)


def luminance(color: str | None) -> float:
    """Relative luminance in [0, 1] of a ``#rrggbb`` colour (sRGB coefficients of SVG's
    luminance mask, on the gamma-encoded values as ``color-interpolation: sRGB`` does); 0 for None."""
    if not color:
        return 0.0
    r, g, b = (int(color[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
    return 0.2125 * r + 0.7154 * g + 0.0721 * b


def mask_items_region(sub, segments: np.ndarray, seg_stroke: np.ndarray, kept: np.ndarray):
    """What a mask sub-reader's shapes let through (metres, y down), in paint order: a shape's
    fill area (by its ``fill-rule``) and stroke area (its centreline grown by half its stroke
    width) let through where their paint's luminance is above 0 (``mask-type: alpha``: where
    anything is painted) and hide where it is 0 (black); each inside its own clip. A paint of
    partial opacity or a gradient counts as visible, with one warning."""
    import shapely

    from .regions import fill_region, stroke_rings

    clips = resolve(sub, segments, seg_stroke, kept, None)
    stroke_item = np.asarray(sub.stroke_item)[kept]
    rings = stroke_rings(segments, seg_stroke, tolerances.CLIP_TOLERANCE)
    alpha = _mask_type(sub) == "alpha"
    region = empty_region()
    for item in np.flatnonzero(np.bincount(stroke_item, minlength=len(sub.item_stroke))).tolist():
        mine = [rings[i] for i in np.flatnonzero(stroke_item == item)]
        for color, what in ((sub.item_fill[item], "fill"), (sub.item_stroke[item], "stroke")):
            if color is None:
                continue
            part = fill_region(mine, sub.item_rule[item]) if what == "fill" else _stroke_area(mine, sub.item_width[item])
            node = sub.item_clip[item]
            if node >= 0 and clips[node] is not None:
                part = part.intersection(clips[node])
            if alpha or luminance(color) > 0 or sub.item_partial[item]:
                region = shapely.union(region, part)
            else:
                region = shapely.difference(region, part)
        if sub.item_partial[item] and PARTIAL_NOTE not in sub.problems:
            sub.problems.append(PARTIAL_NOTE)
    return region


def _stroke_area(polylines: list, width: float):
    """The area a stroke of ``width`` metres paints along ``polylines`` (butt caps, mitre joins)."""
    import shapely

    if width <= 0:
        return empty_region()
    lines = shapely.linestrings([p for p in polylines if len(p) >= 2]) if polylines else []
    return shapely.union_all(shapely.buffer(lines, width / 2.0, cap_style="flat", join_style="mitre")) \
        if len(lines) else empty_region()


def _mask_type(sub) -> str:
    """``mask-type`` of the <mask> being read ("luminance" or "alpha")."""
    target = getattr(sub, "mask_target", None)
    if target is None:
        return "luminance"
    value = own_property(sub, target, "mask-type") or "luminance"
    return "alpha" if value == "alpha" else "luminance"
