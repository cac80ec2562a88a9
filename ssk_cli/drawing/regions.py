"""Painted areas of a drawing and what they do to strokes, with shapely.

* :func:`fill_region` — the area a set of closed rings fills under a fill rule (``nonzero`` or
  ``evenodd``): the rings are noded by shapely, the faces polygonised, and a face is kept by
  the winding number of a point inside it.
* :func:`clip_segments` — cubic Bézier strokes restricted to a region. Cubics whose control
  hull lies inside stay exact, those whose hull misses the region go; the others are flattened,
  their chords intersected with the region by shapely, and each kept parameter interval is cut
  out of the original cubic (so curves stay curves, with cut points within the flattening
  tolerance of the boundary). A stroke cut in pieces becomes several strokes; a closed stroke
  whose start is cut away is joined across its start.
* :func:`hatch_region` — parallel lines across a region at a spacing and angle, joined
  boustrophedon-style where the short connector stays inside the region.

Coordinates are paper metres (x right, y up) throughout.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Polygon

from .sample import evaluate, flat_pieces, subsegment

#: parameters closer than this are the same (interval ends meeting)
_T_EPS = 1e-9
#: winding-number points processed per chunk (bounds memory: points × edges)
_CHUNK = 2_000_000


# ----------------------------------------------------------------------------------------
def flatten(segments: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Chords of cubics ``segments`` (K, 4, 2) flat within ``tolerance`` metres.

    Returns ``owner`` (p,) segment of each chord, ``t0``, ``t1`` (p,) its parameter span,
    ``ends`` (p, 2, 2) its end points; sorted by segment then parameter."""
    if not len(segments):
        z = np.zeros(0)
        return z.astype(np.int64), z, z, np.zeros((0, 2, 2))
    owner, t0, t1 = flat_pieces(segments, tolerance, math.inf)
    t = np.stack([t0, t1], axis=1)
    return owner, t0, t1, evaluate(segments[owner], t)


def stroke_rings(segments: np.ndarray, segment_stroke: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Each stroke flattened to a polyline (n, 2) within ``tolerance``: the rings of a fill."""
    owner, _, _, ends = flatten(segments, tolerance)
    if not len(owner):
        return []
    stroke = segment_stroke[owner]
    cuts = np.flatnonzero(np.diff(stroke)) + 1
    rings = []
    for piece in np.split(ends, cuts):
        rings.append(np.vstack([piece[:, 0], piece[-1:, 1]]))
    return rings


def polyline_length(segments: np.ndarray, tolerance: float) -> float:
    """Arc length of cubics (K, 4, 2), metres, by chords flat within ``tolerance``."""
    if not len(segments):
        return 0.0
    _, _, _, ends = flatten(segments, tolerance)
    return float(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1).sum())


# ----------------------------------------------------------------------------------------
def winding_numbers(points: np.ndarray, rings: list[np.ndarray]) -> np.ndarray:
    """Winding number (m,) int of each point (m, 2) about the closed rings (each (n, 2),
    closed implicitly): signed crossings of the rightward ray from the point."""
    a = np.concatenate([r for r in rings])
    b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    out = np.zeros(len(points), dtype=np.int64)
    step = max(1, _CHUNK // max(len(a), 1))
    for lo in range(0, len(points), step):
        p = points[lo:lo + step, None, :]
        up = (a[None, :, 1] <= p[..., 1]) & (b[None, :, 1] > p[..., 1])
        down = (b[None, :, 1] <= p[..., 1]) & (a[None, :, 1] > p[..., 1])
        cross = ((b[None, :, 0] - a[None, :, 0]) * (p[..., 1] - a[None, :, 1])
                 - (p[..., 0] - a[None, :, 0]) * (b[None, :, 1] - a[None, :, 1]))
        out[lo:lo + step] = (up & (cross > 0)).sum(axis=1) - (down & (cross < 0)).sum(axis=1)
    return out


def fill_region(rings: list[np.ndarray], rule: str = "nonzero"):
    """Area filled by closed ``rings`` (each (n, 2)) under ``rule`` ("nonzero" | "evenodd"):
    a shapely (Multi)Polygon, possibly empty."""
    rings = [r for r in rings if len(r) >= 3 and np.ptp(r, axis=0).min() > 0]
    if not rings:
        return Polygon()
    if len(rings) == 1:
        poly = Polygon(rings[0])
        if poly.is_valid:
            return poly
    lines = [LineString(np.vstack([r, r[:1]])) for r in rings]
    noded = shapely.union_all(lines)
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    if not len(faces):
        return Polygon()
    points = shapely.get_coordinates(shapely.point_on_surface(faces))
    w = winding_numbers(points, rings)
    keep = (w % 2 == 1) if rule == "evenodd" else (w != 0)
    return shapely.union_all(faces[keep]) if keep.any() else Polygon()


# ----------------------------------------------------------------------------------------
def _inside_intervals(segments: np.ndarray, region, tolerance: float):
    """Parameter intervals of cubics (K, 4, 2) inside ``region``: (owner, ta, tb) arrays."""
    hulls = shapely.convex_hull(shapely.multipoints(segments))
    shapely.prepare(region)
    inside = shapely.contains_properly(region, hulls)
    touch = shapely.intersects(region, hulls) & ~inside
    owners, tas, tbs = [np.flatnonzero(inside)], [np.zeros(int(inside.sum()))], [np.ones(int(inside.sum()))]
    mixed = np.flatnonzero(touch)
    if len(mixed):
        # a tenth of the tolerance: a chord's point and the curve at the same parameter may
        # be further apart than chord and curve are
        owner, t0, t1, ends = flatten(segments[mixed], tolerance / 10.0)
        chords = shapely.linestrings(ends)
        cut = shapely.intersection(chords, region)
        parts, index = shapely.get_parts(cut, return_index=True)
        is_line = (shapely.get_type_id(parts) == 1) & ~shapely.is_empty(parts)
        parts, index = parts[is_line], index[is_line]
        if len(parts):
            p0 = shapely.get_coordinates(shapely.get_point(parts, 0))
            p1 = shapely.get_coordinates(shapely.get_point(parts, -1))
            a, b = ends[index, 0], ends[index, 1]
            ab = b - a
            denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            s0 = np.einsum("ij,ij->i", p0 - a, ab) / denom
            s1 = np.einsum("ij,ij->i", p1 - a, ab) / denom
            s0, s1 = np.clip(np.minimum(s0, s1), 0, 1), np.clip(np.maximum(s0, s1), 0, 1)
            s0[s0 < _T_EPS], s1[s1 > 1 - _T_EPS] = 0.0, 1.0
            span = t1[index] - t0[index]
            owners.append(mixed[owner[index]])
            tas.append(t0[index] + span * s0)
            tbs.append(t0[index] + span * s1)
    owner, ta, tb = np.concatenate(owners), np.concatenate(tas), np.concatenate(tbs)
    order = np.lexsort((ta, owner))
    owner, ta, tb = owner[order], ta[order], tb[order]
    # merge intervals of one cubic that meet (consecutive chords inside)
    if len(owner):
        meets = np.zeros(len(owner), dtype=bool)
        meets[1:] = (owner[1:] == owner[:-1]) & (np.abs(ta[1:] - tb[:-1]) <= _T_EPS)
        first = np.flatnonzero(~meets)
        last = np.append(first[1:] - 1, len(owner) - 1)
        owner, ta, tb = owner[first], ta[first], tb[last]
    return owner, ta, tb


def clip_segments(segments: np.ndarray, segment_stroke: np.ndarray, region, tolerance: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Strokes (cubics ``segments`` (K, 4, 2), ``segment_stroke`` (K) non-decreasing) restricted
    to the shapely ``region``; ``tolerance`` metres is the flattening used at the boundary.

    Returns the kept ``segments`` (K', 4, 2), their ``segment_stroke`` (K') renumbered 0..S'−1
    and ``parent`` (S') the input stroke each output stroke comes from."""
    if not len(segments) or region is None:
        ids, inverse = np.unique(segment_stroke, return_inverse=True)
        return segments, inverse.astype(np.int64), ids
    if region.is_empty:
        return np.zeros((0, 4, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64)
    ids, segment_stroke = np.unique(segment_stroke, return_inverse=True)
    owner, ta, tb = _inside_intervals(segments, region, tolerance)
    keep = tb - ta > _T_EPS
    owner, ta, tb = owner[keep], ta[keep], tb[keep]
    if not len(owner):
        return np.zeros((0, 4, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64)
    stroke = segment_stroke[owner]
    joined = np.zeros(len(owner), dtype=bool)
    joined[1:] = ((stroke[1:] == stroke[:-1]) & (owner[1:] == owner[:-1] + 1)
                  & (ta[1:] <= _T_EPS) & (tb[:-1] >= 1 - _T_EPS))
    new_stroke = np.cumsum(~joined) - 1
    pieces = subsegment(segments[owner], ta, tb)
    pieces[ta <= _T_EPS, 0] = segments[owner[ta <= _T_EPS], 0]      # exact where untouched
    pieces[tb >= 1 - _T_EPS, 3] = segments[owner[tb >= 1 - _T_EPS], 3]
    pieces, new_stroke, stroke = _join_closed(segments, segment_stroke, pieces, new_stroke, owner, ta, tb)
    first = np.flatnonzero(np.r_[True, new_stroke[1:] != new_stroke[:-1]])
    return pieces, new_stroke.astype(np.int64), ids[stroke[first]]


def _join_closed(segments, segment_stroke, pieces, new_stroke, owner, ta, tb):
    """A closed input stroke cut open at its start: its last output piece continues into its
    first, so move the last output stroke in front of the first."""
    stroke = segment_stroke[owner]
    starts = np.flatnonzero(np.r_[True, segment_stroke[1:] != segment_stroke[:-1]])
    ends = np.append(starts[1:] - 1, len(segment_stroke) - 1)
    closed = np.linalg.norm(segments[starts, 0] - segments[ends, 3], axis=1) <= 1e-12
    order = np.arange(len(owner))
    changed = False
    for s in np.unique(stroke):
        if not closed[s]:
            continue
        rows = np.flatnonzero(stroke == s)
        a, b = rows[0], rows[-1]
        if new_stroke[a] == new_stroke[b]:
            continue
        if not (owner[a] == starts[s] and ta[a] <= _T_EPS and owner[b] == ends[s] and tb[b] >= 1 - _T_EPS):
            continue
        last = rows[new_stroke[rows] == new_stroke[b]]
        rest = rows[new_stroke[rows] != new_stroke[b]]
        order[rows] = np.concatenate([last, rest])
        changed = True
    if not changed:
        return pieces, new_stroke, stroke
    pieces, owner_stroke = pieces[order], stroke[order]
    # renumber: a new stroke starts where the old numbering changed, except at the join
    old = new_stroke[order]
    cont = np.zeros(len(order), dtype=bool)
    cont[1:] = (old[1:] == old[:-1]) | ((owner_stroke[1:] == owner_stroke[:-1])
                                       & (np.linalg.norm(pieces[1:, 0] - pieces[:-1, 3], axis=1) <= 1e-12)
                                       & (owner[order][1:] == starts[owner_stroke[1:]])
                                       & (owner[order][:-1] == ends[owner_stroke[:-1]]))
    return pieces, np.cumsum(~cont) - 1, owner_stroke


# ----------------------------------------------------------------------------------------
def hatch_region(region, spacing: float, angle: float) -> list[np.ndarray]:
    """Parallel lines filling ``region`` (shapely), ``spacing`` metres apart, at ``angle``
    radians counter-clockwise from +x, on the global grid of lines (k + ½)·spacing from the
    origin; consecutive lines are joined boustrophedon-style where the connector stays inside.
    Returns polylines, each (n, 2)."""
    if region is None or region.is_empty:
        return []
    c, s = math.cos(angle), math.sin(angle)
    turned = shapely.affinity.rotate(region, -angle, origin=(0.0, 0.0), use_radians=True)
    xmin, ymin, xmax, ymax = turned.bounds
    k = np.arange(math.ceil(ymin / spacing - 0.5), math.floor(ymax / spacing - 0.5) + 1)
    if not len(k):
        return []
    ys = (k + 0.5) * spacing
    scan = MultiLineString([[(xmin - 1.0, y), (xmax + 1.0, y)] for y in ys])
    cut = shapely.get_parts(turned.intersection(scan))
    cut = cut[(shapely.get_type_id(cut) == 1) & ~shapely.is_empty(cut)]
    if not len(cut):
        return []
    a = shapely.get_coordinates(shapely.get_point(cut, 0))
    b = shapely.get_coordinates(shapely.get_point(cut, -1))
    lo, hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    row = np.rint(a[:, 1] / spacing - 0.5).astype(np.int64)
    order = np.lexsort((lo, row))
    chains = _boustrophedon(row[order], lo[order], hi[order], (row[order] + 0.5) * spacing,
                            shapely.buffer(turned, spacing * 1e-6), spacing)
    back = np.array([[c, s], [-s, c]])
    return [chain @ back for chain in chains]


def _boustrophedon(row, lo, hi, y, area, spacing) -> list[np.ndarray]:
    """Chain scan-line pieces (sorted by row then x) into few polylines: a piece continues the
    chain that ended on the previous row nearest to it, if the connector lies in ``area``."""
    shapely.prepare(area)
    open_chains: dict[int, list] = {}       # chain id -> points, for chains ending on row-1
    chains: list[list] = []
    current_row, ending_here = None, {}
    for r, x0, x1, yy in zip(row.tolist(), lo.tolist(), hi.tolist(), y.tolist()):
        if r != current_row:
            open_chains = ending_here if current_row is not None and r == current_row + 1 else {}
            ending_here, current_row = {}, r
        best, best_d, flip = None, 3.0 * spacing, False
        for cid, pts in open_chains.items():
            ex, ey = pts[-1]
            for reverse, (sx, sy) in ((False, (x0, yy)), (True, (x1, yy))):
                d = math.hypot(sx - ex, sy - ey)
                if d < best_d and area.covers(LineString([(ex, ey), (sx, sy)])):
                    best, best_d, flip = cid, d, reverse
        seg = [(x1, yy), (x0, yy)] if flip else [(x0, yy), (x1, yy)]
        if best is None:
            chains.append(seg)
            cid = len(chains) - 1
        else:
            cid = best
            chains[cid].extend(seg)
            del open_chains[cid]
        ending_here[cid] = chains[cid]
    return [np.asarray(ch, dtype=float) for ch in chains]
