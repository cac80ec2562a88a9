"""What the pen draws of a read SVG document: fills, clipping, hidden lines (paint order).

The SVG reader gives a :class:`Scene`: every painted shape ("item", in paint order) with
its subpaths as cubics in paper space, its stroke and fill colours, fill rule and clip region.
:func:`compose` turns it into :class:`~ssk_cli.artifacts.Strokes`:

1. ``fills``: a stroked shape draws its subpaths in the stroke colour (cut into dashes when it
   has a ``stroke-dasharray``, :mod:`.dashes`); a fill is drawn as its outline when the shape
   has no stroke (``outline``), as hatch lines inside its area in the fill colour (``hatch``,
   also under a stroke, which is painted after the fill), or not at all (``skip``). A filled
   shape cut by a clip draws, with ``outline``, the outline of (shape ∩ clip): its own
   outline inside the clip and the clip's boundary inside its fill, so clipped outlines,
   hatches and hidden lines agree on what is visible.
2. clipping: each item's strokes and hatch lines are cut to its clip region (``clip-path``,
   nested viewports) and, with ``clip="page"``, to the page ``[0, width] × [0, height]``.
3. ``occlude``: every filled area (drawn or not, white too) hides, inside its clip and the
   page, what the items painted before it drew beneath it.

Then layers: the distinct colours in order, named by the Inkscape layer label of their first
stroke, else the colour as written. The :class:`ComposeReport` says what was cut.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import tolerances
from ..artifacts import Strokes
from ..errors import EmptyInputError, SskWarning, UsageError

# shapely and .regions are imported where a region is needed: a drawing inside its page,
# without clips, fills to hatch or --occlude, is composed without them (a faster start)

FILLS = ("outline", "skip", "hatch")
CLIPS = ("page", "none")


@dataclass
class Scene:
    """Painted shapes of an SVG document in paper space (metres, y up), in paint order.

    segments (K, 4, 2), segment_stroke (K) non-decreasing: subpaths; stroke_item (S) the item
    of each subpath. Per item: item_stroke / item_fill ``#rrggbb`` or None, item_rule
    ``nonzero`` | ``evenodd``, item_clip a shapely region or None, item_name / item_fill_name
    the layer name for the stroke / fill colour. has_page : the document gives a page
    (a size or a viewBox)."""

    segments: np.ndarray
    segment_stroke: np.ndarray
    stroke_item: np.ndarray
    item_stroke: list
    item_fill: list
    item_rule: list
    item_clip: list
    item_name: list
    item_fill_name: list
    width: float
    height: float
    has_page: bool = True
    item_dash: list | None = None      # per item: (pattern, offset) metres of its stroke, or None


@dataclass
class ComposeReport:
    """Lengths in metres of what was drawn and cut."""

    drawn_length: float = 0.0        # before clipping and hiding (measured when a cut applies, else 0)
    cut_page: float = 0.0
    cut_clip: float = 0.0
    cut_hidden: float = 0.0
    hatch_lines: int = 0
    hatch_length: float = 0.0
    page_clip: bool = False
    fills_skipped: int = 0
    notes: list = field(default_factory=list)

    def summary(self) -> str:
        parts = []
        if self.cut_page > 0:
            parts.append(f"{self.cut_page:.3f} m outside the page cut")
        if self.cut_clip > 0:
            parts.append(f"{self.cut_clip:.3f} m outside clip paths cut")
        if self.cut_hidden > 0:
            parts.append(f"{self.cut_hidden:.3f} m hidden")
        if self.hatch_lines:
            parts.append(f"{self.hatch_lines} hatch runs {self.hatch_length:.3f} m")
        return ", ".join(parts)


def check_options(fills: str, clip: str, hatch_spacing: float, hatch_angle: float) -> None:
    """UsageError for a ``--fills``, ``--clip`` or (with hatching) hatch option that is wrong."""
    if fills not in FILLS:
        raise UsageError(f"`fills` must be one of {', '.join(FILLS)}, got '{fills}'")
    if clip not in CLIPS:
        raise UsageError(f"`clip` must be 'page' or 'none', got '{clip}'")
    if fills == "hatch":
        check_hatch(hatch_spacing, hatch_angle)


def check_hatch(spacing: float, angle_deg: float) -> None:
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise UsageError(f"`hatch_spacing` must be a positive length in metres, got {spacing}")
    if not math.isfinite(angle_deg):
        raise UsageError(f"`hatch_angle` must be a finite number of degrees, got {angle_deg}")


def compose(scene: Scene, *, fills: str = "outline", clip: str = "page", occlude: bool = False,
            hatch_spacing: float = 0.003, hatch_angle: float = 45.0, crosshatch: bool = False,
            tolerance: float = tolerances.CLIP_TOLERANCE) -> tuple[Strokes, ComposeReport]:
    """Strokes the pen draws of ``scene`` (see the module doc) and what was cut.

    hatch_spacing : metres on the paper of the scene; hatch_angle : degrees counter-clockwise
    from +x; tolerance : metres, flattening at cut points and of fill areas."""
    check_options(fills, clip, hatch_spacing, hatch_angle)
    report = ComposeReport()
    n_items = len(scene.item_stroke)
    clipped_fill = fills == "outline" and any(
        f is not None and c is not None for f, c in zip(scene.item_fill, scene.item_clip))
    page = _page(scene, report, needed=occlude or fills == "hatch" or clipped_fill) if clip == "page" else None
    raw = ([None] * n_items)
    if occlude or fills == "hatch" or clipped_fill:
        raw = _fill_areas(scene, tolerance, clipped=False)
    areas = [_clipped(a, scene.item_clip[i]) for i, a in enumerate(raw)]
    covers = _Covers(areas, page, scene) if occlude else [None] * n_items
    drawn = _dashed(_Drawn.of_scene(scene, fills, report), scene)
    if clipped_fill:
        edges = _clip_edges(scene, raw)
        drawn = _Drawn.concatenate([_cut(drawn, scene, page, covers, tolerance, report),
                                    _cut(edges, scene, page, covers, tolerance, report, clip=False)])
    else:
        drawn = _cut(drawn, scene, page, covers, tolerance, report)
    if fills == "hatch":
        hatches = [_hatch(item, areas[item], page, covers[item], hatch_spacing, hatch_angle, crosshatch, report)
                   for item in range(n_items) if scene.item_fill[item] is not None and areas[item] is not None]
        if any(f is not None for f in scene.item_fill) and not report.hatch_lines:
            if _any_visible(areas, page, covers):
                raise UsageError(f"`hatch_spacing` {hatch_spacing:g} m is larger than every filled shape, "
                                 f"so no hatch line fits; give a smaller spacing")
            if not len(drawn.segments):
                raise EmptyInputError("nothing is left to hatch: no part of any filled shape is visible "
                                      "(its clip-path, the page, or shapes painted over it hide all of "
                                      "it); check the clip paths, or try `clip` none")
        drawn = _Drawn.concatenate([drawn] + [h for h in hatches if h is not None])
    if not len(drawn.segments):
        raise EmptyInputError(_empty_reason(report, fills))
    return _layers(drawn, scene), report


@dataclass
class _Drawn:
    """Strokes being composed: cubics (K, 4, 2) with their stroke (K) non-decreasing, and per
    stroke its item, phase (0 the fill's hatch, 1 the stroke or outline, painted after) and
    whether it takes the fill's colour."""

    segments: np.ndarray
    seg_stroke: np.ndarray
    item: np.ndarray
    phase: np.ndarray
    of_fill: np.ndarray

    @classmethod
    def of_scene(cls, scene: Scene, fills: str, report: ComposeReport) -> "_Drawn":
        """The stroked subpaths, and the outlines of fill-only shapes with ``fills="outline"``."""
        stroked = np.array([c is not None for c in scene.item_stroke], dtype=bool)
        filled = np.array([c is not None for c in scene.item_fill], dtype=bool)
        report.fills_skipped = int((filled & ~stroked).sum()) if fills == "skip" else 0
        drawn_item = stroked | (filled & (fills == "outline"))
        keep = drawn_item[scene.stroke_item]
        seg_keep = keep[scene.segment_stroke]
        _, seg_stroke = np.unique(scene.segment_stroke[seg_keep], return_inverse=True)
        item = scene.stroke_item[keep]
        return cls(scene.segments[seg_keep], seg_stroke.astype(np.int64), item,
                   np.ones(len(item), np.int64), ~stroked[item])

    def take(self, strokes: np.ndarray) -> "_Drawn":
        """The strokes with a True in the (S,) mask ``strokes``, renumbered."""
        seg_keep = strokes[self.seg_stroke]
        _, seg_stroke = np.unique(self.seg_stroke[seg_keep], return_inverse=True)
        return _Drawn(self.segments[seg_keep], seg_stroke.astype(np.int64), self.item[strokes],
                      self.phase[strokes], self.of_fill[strokes])

    @staticmethod
    def concatenate(parts: list) -> "_Drawn":
        """Parts joined and put in paint order (item, then phase; stable)."""
        parts = [p for p in parts if len(p.item)]
        if not parts:
            z = np.zeros(0, np.int64)
            return _Drawn(np.zeros((0, 4, 2)), z, z, z, z.astype(bool))
        offsets = np.cumsum([0] + [len(p.item) for p in parts])[:-1]
        seg_stroke = np.concatenate([p.seg_stroke + o for p, o in zip(parts, offsets)])
        item, phase = np.concatenate([p.item for p in parts]), np.concatenate([p.phase for p in parts])
        order = np.lexsort((np.arange(len(item)), phase, item))
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        seg_rank = rank[seg_stroke]
        seg_order = np.argsort(seg_rank, kind="stable")
        return _Drawn(np.concatenate([p.segments for p in parts])[seg_order], seg_rank[seg_order],
                      item[order], phase[order], np.concatenate([p.of_fill for p in parts])[order])


# ----------------------------------------------------------------------------------------
def _dashed(drawn: _Drawn, scene: Scene) -> _Drawn:
    """The strokes of items with a dash pattern cut into their dashes (:mod:`.dashes`); the
    outlines of fills (``of_fill``) are not dashed: a pattern belongs to the stroke."""
    dash = scene.item_dash
    if not dash or all(d is None for d in dash):
        return drawn
    from .dashes import MAX_DASHES, dash_strokes

    has = np.array([dash[i] is not None for i in drawn.item.tolist()], dtype=bool) & ~drawn.of_fill
    if not has.any():
        return drawn
    parts = [drawn.take(~has)]
    by_pattern: dict[int, list] = {}
    for s, item in zip(np.flatnonzero(has).tolist(), drawn.item[has].tolist()):
        by_pattern.setdefault(id(dash[item]), []).append(s)
    for strokes in by_pattern.values():
        mask = np.zeros(len(drawn.item), dtype=bool)
        mask[strokes] = True
        sub = drawn.take(mask)
        pattern, offset = dash[int(sub.item[0])]
        try:
            segments, seg_stroke, parent = dash_strokes(sub.segments, sub.seg_stroke, pattern, offset)
        except ValueError as exc:
            raise UsageError(f"stroke-dasharray: {exc} (more than {MAX_DASHES:,}); the pattern is too "
                             f"fine for a pen, simplify it") from None
        parts.append(_Drawn(segments, seg_stroke, sub.item[parent], sub.phase[parent], sub.of_fill[parent]))
    return _Drawn.concatenate(parts)


def _page(scene: Scene, report: ComposeReport, needed: bool):
    """The page region (shapely, grown by CLIP_MARGIN) for ``clip="page"``, or None when the
    scene has no page, or when nothing needs it (``needed`` False: no fill areas) and every
    control point lies on the page (:func:`_inside_page`: the cut would keep all exactly)."""
    if not scene.has_page:
        if len(scene.segments) and (scene.segments[..., 0].min() < 0 or scene.segments[..., 1].max() > scene.height):
            warnings.warn("the SVG has neither width/height nor a viewBox, so it has no page to clip "
                          "to and shapes left of or above its origin are kept (give the root <svg> a "
                          "viewBox)", SskWarning, stacklevel=3)
        return None
    report.page_clip = True
    if not needed and _inside_page(scene):
        return None
    from shapely.geometry import box

    return box(0.0, 0.0, scene.width, scene.height).buffer(tolerances.CLIP_MARGIN, join_style="mitre")


def _inside_page(scene: Scene) -> bool:
    """Whether every control point lies in the page [0, width] × [0, height]: then every
    cubic's hull is inside the (grown) page and the page cut keeps all of it exactly, so it
    is not made."""
    seg = scene.segments
    if not len(seg):
        return True
    x, y = seg[..., 0], seg[..., 1]
    return bool(x.min() >= 0.0 and y.min() >= 0.0 and x.max() <= scene.width and y.max() <= scene.height)


def _any_visible(areas: list, page, covers: list) -> bool:
    """Whether some filled area keeps a part inside the page and not under what covers it."""
    for area, cover in zip(areas, covers):
        if area is None or area.is_empty:
            continue
        if page is not None:
            area = area.intersection(page)
        if cover is not None:
            area = area.difference(cover)
        if not area.is_empty and area.area > 0:
            return True
    return False


def _clipped(area, clip):
    """``area`` ∩ ``clip`` (either may be None: no fill, no clip)."""
    if area is None or clip is None:
        return area
    return area.intersection(clip)


def _clip_edges(scene: Scene, raw: list) -> "_Drawn":
    """What a clip adds to the outline of a filled shape: the part of the clip's boundary
    inside the shape's (unclipped) filled area, so that the outline of (shape ∩ clip) is drawn
    (the shape's own outline inside the clip is the rest of it). One stroke per boundary piece,
    phase 1, in the fill's colour; polylines within :data:`~ssk_cli.tolerances.CLIP_TOLERANCE`."""
    import shapely

    lines, items = [], []
    inset = -4.0 * tolerances.CLIP_MARGIN
    for item, (area, clip) in enumerate(zip(raw, scene.item_clip)):
        if area is None or clip is None or area.is_empty or clip.is_empty:
            continue
        inner = area.buffer(inset, join_style="mitre")
        edge = shapely.intersection(clip.boundary, inner)
        for part in shapely.get_parts(shapely.line_merge(edge) if edge.geom_type == "MultiLineString" else edge):
            if shapely.get_type_id(part) in (1, 2) and not part.is_empty:
                xy = shapely.get_coordinates(part)
                if len(xy) >= 2:
                    lines.append(xy)
                    items.append(item)
    if not lines:
        z = np.zeros(0, np.int64)
        return _Drawn(np.zeros((0, 4, 2)), z, z, z, z.astype(bool))
    segments = np.concatenate([_line_cubics(ln) for ln in lines])
    stroke = np.repeat(np.arange(len(lines)), [len(ln) - 1 for ln in lines])
    n = len(lines)
    return _Drawn(segments, stroke, np.asarray(items, np.int64), np.ones(n, np.int64), np.ones(n, bool))


def _fill_areas(scene: Scene, tolerance: float, clipped: bool = True) -> list:
    """Filled area (shapely) of every item with a fill, inside its clip when ``clipped``;
    None without fill."""
    from .regions import fill_region, stroke_rings

    rings = stroke_rings(scene.segments, scene.segment_stroke, tolerance)
    by_item: dict[int, list] = {}
    for s, item in enumerate(scene.stroke_item.tolist()):
        by_item.setdefault(item, []).append(rings[s])
    out = []
    for item in range(len(scene.item_stroke)):
        if scene.item_fill[item] is None or item not in by_item:
            out.append(None)
            continue
        area = fill_region(by_item[item], scene.item_rule[item])
        if clipped and scene.item_clip[item] is not None:
            area = area.intersection(scene.item_clip[item])
        out.append(area)
    return out


class _Covers:
    """``covers[item]``: the union of the filled areas painted after ``item`` that can reach it
    (None when none does), inside the page — computed when asked.

    Only the later areas whose box meets the item's box (its geometry's control points: its
    strokes, outline, hatch and clip edges lie inside) are united, found with an STRtree, so a
    drawing of many small shapes costs about (shapes × overlapping shapes), not shapes², and
    memory holds the covers asked for only up to :data:`_COVER_CACHE` coordinates (the rest are
    recomputed when asked again)."""

    def __init__(self, areas: list, page, scene: Scene):
        import shapely

        self.areas, self.page, self.n = areas, page, len(areas)
        self.live = np.asarray([i for i, a in enumerate(areas) if a is not None and not a.is_empty], np.int64)
        self.tree = shapely.STRtree([areas[i] for i in self.live.tolist()]) if len(self.live) else None
        self.boxes = _item_boxes(scene, self.n)
        self.cache: dict[int, object] = {}
        self.cached = 0

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, item: int):
        if item in self.cache:
            return self.cache[item]
        import shapely
        from shapely.geometry import box

        cover = None
        if self.tree is not None and np.isfinite(self.boxes[item]).all():
            hits = self.live[self.tree.query(box(*self.boxes[item]))]
            above = np.sort(hits[hits > item])
            if len(above):
                cover = shapely.union_all([self.areas[j] for j in above.tolist()])
                if self.page is not None:
                    cover = cover.intersection(self.page)
        size = shapely.get_num_coordinates(cover) if cover is not None else 0
        if self.cached + size <= _COVER_CACHE:
            self.cache[item] = cover
            self.cached += size
        return cover


#: coordinates of --occlude covers kept between uses (about 16 bytes each)
_COVER_CACHE = 4_000_000


def _item_boxes(scene: Scene, n: int) -> np.ndarray:
    """(n, 4) xmin, ymin, xmax, ymax of each item's control points (inf for an item without
    geometry)."""
    out = np.full((n, 4), np.inf)
    out[:, 2:] = -np.inf
    if not len(scene.segments):
        return out
    item_of_seg = scene.stroke_item[scene.segment_stroke]
    lo, hi = scene.segments.min(axis=1), scene.segments.max(axis=1)
    for k in range(2):
        np.minimum.at(out[:, k], item_of_seg, lo[:, k])
        np.maximum.at(out[:, 2 + k], item_of_seg, hi[:, k])
    return out


def _hatch(item, area, page, cover, spacing, angle_deg, crosshatch, report) -> _Drawn | None:
    """Hatch lines of one item's filled area (inside its clip, the page, not under ``cover``)."""
    from .regions import hatch_region

    region = area.intersection(page) if page is not None else area
    if cover is not None:
        region = region.difference(cover)
    lines = hatch_region(region, spacing, math.radians(angle_deg))
    if crosshatch:
        lines += hatch_region(region, spacing, math.radians(angle_deg + 90.0))
    lines = [ln for ln in lines if len(ln) >= 2]
    if not lines:
        return None
    segments = np.concatenate([_line_cubics(ln) for ln in lines])
    stroke = np.repeat(np.arange(len(lines)), [len(ln) - 1 for ln in lines])
    report.hatch_lines += len(lines)
    report.hatch_length += float(sum(np.linalg.norm(np.diff(ln, axis=0), axis=1).sum() for ln in lines))
    n = len(lines)
    return _Drawn(segments, stroke, np.full(n, item), np.zeros(n, np.int64), np.ones(n, bool))


def _line_cubics(polyline: np.ndarray) -> np.ndarray:
    """A polyline (n, 2) as n − 1 straight cubics (control points at 1/3 and 2/3)."""
    a, b = polyline[:-1], polyline[1:]
    return np.stack([a, a + (b - a) / 3.0, b - (b - a) / 3.0, b], axis=1)


def _cut(drawn: _Drawn, scene: Scene, page, covers, tolerance, report, clip: bool = True) -> _Drawn:
    """Clip the strokes to their item's clip (unless not ``clip``: the clip edges, which lie
    on it), the page, and what covers them, strokes that share a region at once; the lengths
    cut are added to ``report``."""
    steps = (("cut_clip", scene.item_clip), ("cut_page", [page] * len(scene.item_clip)), ("cut_hidden", covers))
    steps = steps[0 if clip else 1:]
    if page is None and all(c is None for c in scene.item_clip) and not isinstance(covers, _Covers):
        return drawn        # nothing to cut: shapely not needed
    from .regions import clip_segments, polyline_length

    report.drawn_length += polyline_length(drawn.segments, tolerance)
    for what, region_of_item in steps:
        if isinstance(region_of_item, _Covers):
            drawn = _cut_hidden(drawn, region_of_item, tolerance, report)
            continue
        groups: dict[int, tuple] = {}
        for item in np.flatnonzero(np.bincount(drawn.item)).tolist():      # the items present, sorted
            region = region_of_item[item]
            if region is not None:
                groups.setdefault(id(region), (region, []))[1].append(item)
        parts, untouched = [], np.ones(len(drawn.item), dtype=bool)
        for region, items in groups.values():
            mine = np.isin(drawn.item, items)
            untouched &= ~mine
            sub = drawn.take(mine)
            if what == "cut_hidden":
                region = _complement(region, sub.segments)
            segments, seg_stroke, parent = clip_segments(sub.segments, sub.seg_stroke, region, tolerance)
            cut = polyline_length(sub.segments, tolerance) - polyline_length(segments, tolerance)
            setattr(report, what, getattr(report, what) + max(cut, 0.0))
            parts.append(_Drawn(segments, seg_stroke, sub.item[parent], sub.phase[parent], sub.of_fill[parent]))
        if groups:
            drawn = _Drawn.concatenate([drawn.take(untouched)] + parts)
    return drawn


def _cut_hidden(drawn: _Drawn, covers: "_Covers", tolerance, report) -> _Drawn:
    """``drawn`` without what each item's cover hides, one item at a time (one cover in
    memory at a time)."""
    from .regions import clip_segments, polyline_length

    order = np.argsort(drawn.item, kind="stable")
    items, first = np.unique(drawn.item[order], return_index=True)
    bounds = np.append(first, len(order))
    parts, untouched = [], np.ones(len(drawn.item), dtype=bool)
    for j, item in enumerate(items.tolist()):
        cover = covers[item]
        if cover is None or cover.is_empty:
            continue
        mine = np.zeros(len(drawn.item), dtype=bool)
        mine[order[bounds[j]:bounds[j + 1]]] = True
        untouched &= ~mine
        sub = drawn.take(mine)
        segments, seg_stroke, parent = clip_segments(sub.segments, sub.seg_stroke,
                                                     _complement(cover, sub.segments), tolerance)
        cut = polyline_length(sub.segments, tolerance) - polyline_length(segments, tolerance)
        report.cut_hidden += max(cut, 0.0)
        parts.append(_Drawn(segments, seg_stroke, sub.item[parent], sub.phase[parent], sub.of_fill[parent]))
    return _Drawn.concatenate([drawn.take(untouched)] + parts) if parts else drawn


def _complement(cover, segments):
    """The part of the strokes' bounding box (padded) that ``cover`` leaves visible."""
    from shapely.geometry import box

    lo, hi = segments.reshape(-1, 2).min(axis=0) - 1.0, segments.reshape(-1, 2).max(axis=0) + 1.0
    return box(lo[0], lo[1], hi[0], hi[1]).difference(cover)


def _layers(drawn: _Drawn, scene: Scene) -> Strokes:
    """Strokes with layers: the distinct colours in paint order."""
    colors = [scene.item_fill[i] if f else scene.item_stroke[i] for i, f in zip(drawn.item.tolist(), drawn.of_fill)]
    names = [scene.item_fill_name[i] if f else scene.item_name[i] for i, f in zip(drawn.item.tolist(), drawn.of_fill)]
    layer_of: dict[str, int] = {}
    layer_name: list[str] = []
    stroke_layer = np.empty(len(colors), dtype=np.int64)
    for i, color in enumerate(colors):
        if color not in layer_of:
            layer_of[color] = len(layer_of)
            layer_name.append(names[i])
        stroke_layer[i] = layer_of[color]
    return Strokes(segments=drawn.segments, segment_stroke=drawn.seg_stroke.astype(np.int64),
                   segment_pressure=np.ones((len(drawn.segments), 2)), stroke_layer=stroke_layer,
                   layer_color=list(layer_of), layer_name=layer_name, width=scene.width,
                   height=scene.height, source="svg").validate()


def _empty_reason(report: ComposeReport, fills: str) -> str:
    if report.fills_skipped and report.drawn_length == 0:
        return (f"nothing to draw: all {report.fills_skipped} shape(s) are fill-only and `fills` skip "
                f"was given; use `fills` outline or hatch to draw them")
    if report.drawn_length > 0:
        return ("nothing is left to draw: every stroke lies outside the page, its clip path, or under "
                "a filled shape; try `clip` none or drop `occlude`")
    return "the SVG holds no drawable shape; give a drawing with paths or basic shapes"
