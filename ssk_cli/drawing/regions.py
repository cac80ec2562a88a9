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
    closed implicitly): signed crossings of the rightward ray from the point.

    The points are taken in y order, in groups; a group is tested only against the edges
    whose y-span meets the group's, so a ring of many short edges costs about
    points × (edges in a band) rather than points × edges (exact: an edge outside the band
    cannot cross a ray of the group)."""
    a = np.concatenate([r for r in rings])
    b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    out = np.zeros(len(points), dtype=np.int64)
    if not len(points) or not len(a):
        return out
    e_lo, e_hi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    by_y = np.argsort(points[:, 1], kind="stable")
    group = max(64, min(len(points), int(math.sqrt(len(points) * 4) + 1)))
    for g0 in range(0, len(points), group):
        idx = by_y[g0:g0 + group]
        ylo, yhi = points[idx[0], 1], points[idx[-1], 1]
        near = np.flatnonzero((e_hi >= ylo) & (e_lo <= yhi))
        if not len(near):
            continue
        ga, gb = a[near], b[near]
        step = max(1, _CHUNK // len(near))
        for lo in range(0, len(idx), step):
            sel = idx[lo:lo + step]
            p = points[sel, None, :]
            up = (ga[None, :, 1] <= p[..., 1]) & (gb[None, :, 1] > p[..., 1])
            down = (gb[None, :, 1] <= p[..., 1]) & (ga[None, :, 1] > p[..., 1])
            cross = ((gb[None, :, 0] - ga[None, :, 0]) * (p[..., 1] - ga[None, :, 1])
                     - (p[..., 0] - ga[None, :, 0]) * (gb[None, :, 1] - ga[None, :, 1]))
            out[sel] = (up & (cross > 0)).sum(axis=1) - (down & (cross < 0)).sum(axis=1)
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
        # only the chords crossing the region's boundary are cut (the prepared region tells a
        # chord wholly inside, or wholly outside, without building an intersection)
        whole = shapely.contains_properly(region, chords)
        crossing = np.flatnonzero(~whole & shapely.intersects(region, chords))
        parts, index = shapely.get_parts(shapely.intersection(chords[crossing], region), return_index=True)
        is_line = (shapely.get_type_id(parts) == 1) & ~shapely.is_empty(parts)
        parts, index = parts[is_line], crossing[index[is_line]]
        inner = np.flatnonzero(whole)
        index = np.concatenate([inner, index])
        if len(index):
            p0 = np.concatenate([ends[inner, 0], shapely.get_coordinates(shapely.get_point(parts, 0))])
            p1 = np.concatenate([ends[inner, 1], shapely.get_coordinates(shapely.get_point(parts, -1))])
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
                            _Inside(shapely.buffer(turned, spacing * 1e-6)), spacing)
    back = np.array([[c, s], [-s, c]])
    return [chain @ back for chain in chains]


#: candidate chains tried per hatch piece when joining (nearest first)
_JOIN_CANDIDATES = 64


class _Inside:
    """Which straight connectors lie inside a region, for many at once, near-linearly.

    A connector between two hatch pieces starts and ends on the region's boundary, where
    GEOS's ``covers`` falls back to a full relate of the whole region per connector (seconds on
    a 50k-vertex region). Instead: a connector lies in the region when no boundary edge crosses
    it strictly between its ends (edges found with an STRtree, crossing parameters computed
    exactly with numpy; a crossing within ``_END_T`` of an end is its own end touching) and its
    midpoint is inside (prepared point-in-polygon). A boundary that only touches the
    connector's interior from inside is counted as a crossing: conservative, the pieces stay
    apart."""

    _END_T = 1e-3

    def __init__(self, area):
        self.area = area
        shapely.prepare(area)
        rings = [shapely.get_coordinates(r) for r in shapely.get_parts(shapely.get_rings(area))] \
            if not area.is_empty else []
        a = [r[:-1] for r in rings if len(r) >= 2]
        b = [r[1:] for r in rings if len(r) >= 2]
        self.a = np.concatenate(a) if a else np.zeros((0, 2))
        self.b = np.concatenate(b) if b else np.zeros((0, 2))
        self.tree = shapely.STRtree(shapely.linestrings(np.stack([self.a, self.b], axis=1))) if len(self.a) else None

    def __call__(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """(m,) bool: the connectors p[i] → q[i] (each (m, 2)) inside the region. A connector
        whose box meets more than :data:`_CROWDED` boundary edges (a boundary far finer than
        the hatch, e.g. a scribbled fill) is refused untested: it stays a pen lift."""
        m = len(p)
        ok = np.ones(m, bool)
        if self.tree is not None and m:
            which, edge = self.tree.query(shapely.linestrings(np.stack([p, q], axis=1)))   # boxes only
            if len(which):
                crowded = np.bincount(which, minlength=m) > _CROWDED
                ok &= ~crowded
                keep = ~crowded[which]
                which, edge = which[keep], edge[keep]
                d = q[which] - p[which]
                e = self.b[edge] - self.a[edge]
                w = self.a[edge] - p[which]
                den = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den      # along the connector
                    u = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / den      # along the edge
                scale = (np.abs(d).sum(axis=1)) * (np.abs(e).sum(axis=1))
                crossing = ((np.abs(den) > 1e-12 * scale) & (t > self._END_T) & (t < 1.0 - self._END_T)
                            & (u >= 0.0) & (u <= 1.0))
                ok[which[crossing]] = False
        live = np.flatnonzero(ok)
        if len(live):
            mid = 0.5 * (p[live] + q[live])
            ok[live] = shapely.contains_xy(self.area, mid[:, 0], mid[:, 1])
        return ok


#: boundary edges near one connector above which it is not tested (see _Inside)
_CROWDED = 256


def _boustrophedon(row, lo, hi, y, area, spacing) -> list[np.ndarray]:
    """Chain scan-line pieces (sorted by row then x) into few polylines: a piece continues the
    chain that ended on the previous row nearest to it (within 3 spacings, among its
    :data:`_JOIN_CANDIDATES` nearest), if the connector lies in ``area``.

    Row by row: the candidates come from a sorted search of the previous row's chain ends, and
    their connectors are tested together by ``area`` (an :class:`_Inside`), so the cost is
    near-linear in the pieces and the region's vertices, not their product."""
    chains: list[list] = []
    n = len(row)
    if not n:
        return []
    starts = np.flatnonzero(np.r_[True, row[1:] != row[:-1]])
    stops = np.append(starts[1:], n)
    reach = 3.0 * spacing
    prev_row, prev_ids = None, np.zeros(0, np.int64)
    for a, b in zip(starts.tolist(), stops.tolist()):
        r, yy = int(row[a]), float(y[a])
        x0, x1 = lo[a:b], hi[a:b]
        taken_by = np.full(b - a, -1, np.int64)
        if prev_row is not None and r == prev_row + 1 and len(prev_ids):
            ends = np.array([chains[c][-1] for c in prev_ids.tolist()])
            taken_by = _join_row(x0, x1, yy, ends, prev_ids, area, reach)
        ids = np.empty(b - a, np.int64)
        for i in range(b - a):
            cid, flip = int(taken_by[i] // 2), bool(taken_by[i] % 2)
            seg = [(float(x1[i]), yy), (float(x0[i]), yy)] if flip else [(float(x0[i]), yy), (float(x1[i]), yy)]
            if taken_by[i] < 0:
                chains.append(seg)
                ids[i] = len(chains) - 1
            else:
                chains[cid].extend(seg)
                ids[i] = cid
        prev_row, prev_ids = r, ids
    return [np.asarray(ch, dtype=float) for ch in chains]


def _join_row(x0, x1, yy, ends, end_ids, inside, reach) -> np.ndarray:
    """For each piece [x0, x1] at height yy: 2·chain + flip of the chain it continues (flip:
    entered from its right end), or −1. ends (k, 2) the chains' last points (on the row
    below), end_ids (k) their chain ids. Greedy in x order, nearest covered candidate first."""
    order = np.argsort(ends[:, 0], kind="stable")
    ex, ey, eid = ends[order, 0], ends[order, 1], end_ids[order]
    dy = abs(yy - float(ey[0]))
    w = math.sqrt(max(reach * reach - dy * dy, 0.0))
    first = np.searchsorted(ex, x0 - w, side="left")
    last = np.searchsorted(ex, x1 + w, side="right")
    count = np.maximum(last - first, 0)
    out = np.full(len(x0), -1, np.int64)
    if not count.sum():
        return out
    piece = np.repeat(np.arange(len(x0)), count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) + np.repeat(first, count)
    piece = np.concatenate([piece, piece])
    k = np.concatenate([k, k])
    flip = np.repeat([False, True], len(k) // 2)
    sx = np.where(flip, x1[piece], x0[piece])
    d = np.hypot(sx - ex[k], yy - ey[k])
    keep = d < reach
    piece, k, flip, sx, d = piece[keep], k[keep], flip[keep], sx[keep], d[keep]
    if not len(piece):
        return out
    rank = np.lexsort((d, piece))
    piece, k, flip, sx, d = piece[rank], k[rank], flip[rank], sx[rank], d[rank]
    nth = np.arange(len(piece)) - np.searchsorted(piece, piece, side="left")
    keep = nth < _JOIN_CANDIDATES
    piece, k, flip, sx, nth = piece[keep], k[keep], flip[keep], sx[keep], nth[keep]
    # nearest candidates first, in rounds of ranks 0, 1-2, 3-6, ...: a piece's further
    # candidates are tested only while it has found no chain (most join their nearest)
    used: set[int] = set()
    tested = np.zeros(len(piece), bool)
    ok = np.zeros(len(piece), bool)
    lo_rank, width = 0, 1
    while lo_rank < _JOIN_CANDIDATES:
        todo = (nth >= lo_rank) & (nth < lo_rank + width) & (out[piece] < 0)
        if not todo.any():
            if not (nth >= lo_rank).any():
                break
        else:
            sel = np.flatnonzero(todo)
            ok[sel] = inside(np.column_stack([ex[k[sel]], ey[k[sel]]]),
                             np.column_stack([sx[sel], np.full(len(sel), yy)]))
            tested[sel] = True
            for j in np.flatnonzero(tested & ok).tolist():     # greedy in x order, nearest first
                p = int(piece[j])
                if out[p] >= 0 or int(k[j]) in used:
                    continue
                used.add(int(k[j]))
                out[p] = 2 * int(eid[k[j]]) + int(flip[j])
        lo_rank, width = lo_rank + width, 2 * width
    return out
