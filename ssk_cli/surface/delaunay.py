"""2-D Delaunay triangulation by GEOS (through shapely), in overlapping pieces on threads.

GEOS triangulates 156k chart points in about 0.8 s against qhull's 1.1 s, and shapely lets go
of the GIL while it runs, so the pieces of a large chart are triangulated on two threads (or
as many as there are cores), and what GEOS holds at once stays bounded by the piece size.
The chart is cut across its longer side (x below) at quantiles s_1 < s_2 < ... into slabs of
about SLAB_POINTS points; piece j holds the points of slab j widened by w on both sides. A
triangle of DT(piece j) whose circumdisk lies inside that strip is a triangle of DT(all
points): its disk is empty of the piece's points and every point in the strip is one of them.
Each such triangle is taken once, from the slab that holds its centre when that piece
certifies it too. The few triangles no piece certifies (circumradius above w: hull slivers,
the rim of a hole) leave gaps; they are the triangles of DT(the points around the gaps) that
tile the gaps, found by a walk from the gaps' edges. The union is then checked to
triangulate the whole convex hull (every distinct point used, each edge walked at most once
each way, Euler's count, one boundary loop turning left all the way round); when anything is
off — or a centre falls within rounding of a cut, where cocircular points could be split two
ways — the points are triangulated in one piece.

Each point goes to GEOS with its index as its z coordinate, which GEOS carries to the
triangles' corners (checked: the corners' x, y must be the indexed points' bit for bit).
Points that coincide are merged beforehand: the first in lexicographic order is used, the
others stay unreferenced.
"""

from __future__ import annotations

import os

import numpy as np

from .. import tolerances as T
from ..errors import GeometryError
from .mesh import edge_keys, half_edges

#: charts with fewer points are triangulated in one piece (threads would not pay)
SPLIT_MIN_POINTS = 20_000
#: points per piece (about): what GEOS holds at once stays bounded (~1.4 kB a point)
SLAB_POINTS = 40_000
#: half-width w of the strip two neighbouring pieces share, in mean chart spacings sqrt(area / N)
SPLIT_OVERLAP_SPACINGS = 8.0

_COLLINEAR = ("cannot triangulate the cloud: its points lie on a line (or are too few "
              "to span a surface); check the scan or the crop box")


class LostIndex(RuntimeError):
    """GEOS returned corners whose z is not the index of a point with their x, y."""


def lexicographic(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sort chart points ``uv`` (N, 2) by x then y: (order (N,), the sorted points (N, 2),
    first (N,) bool: True at the first of each run of coinciding points)."""
    order = np.lexsort((uv[:, 1], uv[:, 0]))
    xy = np.ascontiguousarray(uv[order], dtype=np.float64)
    first = np.ones(len(xy), dtype=bool)
    first[1:] = np.any(xy[1:] != xy[:-1], axis=1)
    return order, xy, first


def geos_triangles(xy: np.ndarray, first: np.ndarray, lo: int = 0, hi: int | None = None) -> np.ndarray:
    """Delaunay triangles (F, 3) of the distinct points (``first`` (N,) bool) among
    ``xy[lo:hi]`` (N, 2), as indices into ``xy``; (0, 3) when they are collinear or fewer
    than 3. Each point goes to GEOS with its index as its z, which GEOS carries to the
    triangles' corners. Lets go of the GIL while GEOS runs."""
    import shapely

    index = np.flatnonzero(first[lo:hi]) + lo
    points = np.column_stack([xy[index], index.astype(np.float64)])
    rings = shapely.get_coordinates(shapely.delaunay_triangles(shapely.multipoints(points)), include_z=True)
    corners = rings.reshape(-1, 4, 3)[:, :3].reshape(-1, 3)      # rings are closed: 4 corners
    faces = corners[:, 2].astype(np.int64)
    if len(faces) and not (faces.min() >= 0 and faces.max() < len(xy) and np.array_equal(xy[faces], corners[:, :2])):
        raise LostIndex("GEOS's Delaunay triangulation did not keep its corners' indices (z)")
    return faces.reshape(-1, 3)


def circumcircles(xy: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Circumcentres (F, 2) and circumradii (F,) of triangles ``faces`` (F, 3) of points ``xy``
    (N, 2), computed from the corners in ascending index order, so the same triangle from two
    triangulations gives bit-identical circles. A degenerate triangle gets an infinite radius."""
    ordered = np.sort(faces, axis=1)
    a = xy[ordered[:, 0]]
    b = xy[ordered[:, 1]] - a
    c = xy[ordered[:, 2]] - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (c[:, 1] * bb - b[:, 1] * cc) / d
        uy = (b[:, 0] * cc - c[:, 0] * bb) / d
    radius = np.hypot(ux, uy)
    radius[~np.isfinite(radius)] = np.inf
    return a + np.column_stack([ux, uy]), radius


def counter_clockwise(xy: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``faces`` (F, 3) with each row re-wound so it turns counter-clockwise in ``xy`` (N, 2)."""
    a, b, c = xy[faces[:, 0]], xy[faces[:, 1]], xy[faces[:, 2]]
    signed = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    out = faces.copy()
    out[signed < 0] = faces[signed < 0][:, ::-1]
    return out


def strips(cuts: np.ndarray, overlap: float) -> tuple[np.ndarray, np.ndarray]:
    """The open x-ranges (low (K,), high (K,)) of the K = len(``cuts``) + 1 pieces: slab j
    between cuts j - 1 and j (unbounded at the ends) widened by ``overlap`` on both sides."""
    low = np.concatenate([[-np.inf], cuts - overlap])
    high = np.concatenate([cuts + overlap, [np.inf]])
    return low, high


def certified(xy: np.ndarray, faces: np.ndarray, piece: int, cuts: np.ndarray, overlap: float) -> np.ndarray | None:
    """Triangles (K, 3) of DT(all) among the Delaunay triangles ``faces`` (F, 3) (indices into
    ``xy`` (N, 2)) of the points in strip ``piece`` (:func:`strips`): those whose disk lies
    inside the strip (by a margin ``CIRCLE_MARGIN`` of the chart's size) and that the piece
    whose slab holds their centre does not certify too (it takes them: each is taken once).
    None when a centre lies within the margin of a cut (cocircular points there could be
    split into two overlapping pairs of triangles). The slabs must be wider than 2 ``overlap``."""
    margin = T.CIRCLE_MARGIN * float(np.ptp(xy, axis=0).max())
    low, high = strips(cuts, overlap)
    centre, radius = circumcircles(xy, faces)
    cx = centre[:, 0]
    owner = np.searchsorted(cuts, cx, side="right")
    mine = (cx - radius - margin > low[piece]) & (cx + radius + margin < high[piece])
    theirs = (cx - radius - margin > low[owner]) & (cx + radius + margin < high[owner])
    near = np.minimum(np.abs(cx - cuts[np.maximum(owner - 1, 0)]), np.abs(cx - cuts[np.minimum(owner, len(cuts) - 1)]))
    if np.any(mine & (near <= margin)):
        return None
    return faces[mine & ((owner == piece) | ~theirs)]


def _piece(xy: np.ndarray, first: np.ndarray, piece: int, cuts: np.ndarray, overlap: float,
           start: int, stop: int) -> np.ndarray | None:
    """One thread's work: the certified triangles (K, 3) of piece ``piece`` (points
    ``xy[start:stop]``), counter-clockwise; None on a tie at a cut (:func:`certified`)."""
    kept = certified(xy, geos_triangles(xy, first, start, stop), piece, cuts, overlap)
    return None if kept is None else counter_clockwise(xy, kept)


def unmatched_halves(halves: np.ndarray) -> tuple[np.ndarray, bool]:
    """The directed edges among ``halves`` (H, 2) that no edge walks the other way: the
    boundary (B, 2) of the faces they come from; and False when an edge is walked twice the
    same way (overlapping or inconsistently wound faces). One integer sort, no argsort."""
    if len(halves) == 0:
        return halves, True
    n = np.int64(halves.max()) + 1
    lo, hi = np.minimum(halves[:, 0], halves[:, 1]), np.maximum(halves[:, 0], halves[:, 1])
    code = np.sort((lo * n + hi) * 2 + (halves[:, 0] > halves[:, 1]))
    if np.any(code[1:] == code[:-1]):
        return halves[:0], False
    edge = code >> 1
    alone = np.ones(len(code), dtype=bool)
    alone[1:] &= edge[1:] != edge[:-1]
    alone[:-1] &= edge[:-1] != edge[1:]
    code = code[alone]
    lo, hi, backward = (code >> 1) // n, (code >> 1) % n, (code & 1).astype(bool)
    return np.column_stack([np.where(backward, hi, lo), np.where(backward, lo, hi)]), True


def fill_gaps(xy: np.ndarray, first: np.ndarray, kept: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """Triangles (M, 3) of DT(all points ``xy`` (N, 2)) missing from ``kept`` (K, 3), a
    counter-clockwise subset of it whose boundary edges are ``boundary`` (B, 2).

    The gaps are bounded by ``kept``'s boundary and hold no point but those on it and the
    distinct points (``first`` (N,) bool) ``kept`` leaves unused; every missing triangle has
    an empty disk, so it is a triangle of DT(those points), and those triangles tile the gaps.
    They are found by walking DT(those points) from each boundary edge's far side across its
    edges but ``kept``'s boundary: no circle is computed, so no rounding decides."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    around = np.zeros(len(xy), dtype=bool)
    around[kept.ravel()] = True
    around = first & ~around
    around[boundary.ravel()] = True
    candidates = counter_clockwise(xy, geos_triangles(xy, around))
    if len(candidates) == 0:
        return candidates
    n, m = np.int64(len(xy)), len(candidates)
    halves = half_edges(candidates)                       # half h belongs to face h % m
    directed = halves[:, 0] * n + halves[:, 1]
    order = np.argsort(directed)
    # a seed: the candidate walking a boundary edge backwards lies on the gap's side of it
    back = boundary[:, 1] * n + boundary[:, 0]
    pos = np.minimum(np.searchsorted(directed[order], back), len(order) - 1)
    seeds = order[pos][directed[order][pos] == back] % m
    # neighbours: candidates sharing an edge that is not on ``kept``'s boundary
    undirected, wall = edge_keys(halves, n), edge_keys(boundary, n)
    by_edge = np.argsort(undirected, kind="stable")
    ordered = undirected[by_edge]
    pair = np.flatnonzero((ordered[1:] == ordered[:-1]) & ~np.isin(ordered[1:], wall))
    graph = coo_matrix((np.ones(len(pair)), (by_edge[pair] % m, by_edge[pair + 1] % m)), shape=(m, m))
    _, label = connected_components(graph, directed=False)
    return candidates[np.isin(label, label[seeds])]


def is_hull_triangulation(xy: np.ndarray, first: np.ndarray, faces: np.ndarray,
                          boundary: np.ndarray) -> bool:
    """True when counter-clockwise ``faces`` (F, 3), an oriented manifold whose boundary edges
    are ``boundary`` (B, 2), triangulate the convex hull of the points ``xy`` (N, 2): every
    distinct point (``first`` (N,) bool) used and only those, F = 2 V - 2 - B (Euler's count of
    a triangulated disk), and the boundary one loop turning left (or straight) at every vertex
    and once around in all."""
    used = np.zeros(len(xy), dtype=bool)
    used[faces.ravel()] = True
    if not np.array_equal(used, first) or len(boundary) < 3:
        return False
    if len(faces) != 2 * int(used.sum()) - 2 - len(boundary):
        return False
    successor = np.full(len(xy), -1, dtype=np.int64)
    successor[boundary[:, 0]] = boundary[:, 1]
    if np.count_nonzero(successor >= 0) != len(boundary):
        return False                               # a vertex the boundary passes twice
    nxt = successor[boundary[:, 1]]
    if np.any(nxt < 0):
        return False
    a, b = xy[boundary[:, 0]], xy[boundary[:, 1]]
    u, v = b - a, xy[nxt] - b
    turn = np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], np.einsum("ij,ij->i", u, v))
    return bool(np.all(turn >= 0.0) and abs(turn.sum() - 2.0 * np.pi) < 1e-6)


def plan_pieces(xy: np.ndarray) -> tuple[np.ndarray, list[tuple[int, int]], float] | None:
    """How to cut the lexicographically sorted points ``xy`` (N, 2): cuts (K - 1,) at quantiles
    of x into K slabs of about SLAB_POINTS points, each piece's slice [start, stop) of the
    points inside its strip, and the overlap w (chart units); None when a slab is not wider
    than 2.5 w or the strips would triangulate half the points again."""
    n = len(xy)
    x = xy[:, 0]
    size = np.ptp(xy, axis=0)
    overlap = SPLIT_OVERLAP_SPACINGS * float(np.sqrt(size[0] * size[1] / n))
    count = max(2, int(round(n / SLAB_POINTS)))
    cuts = x[(np.arange(1, count) * n) // count].astype(np.float64)
    if count > 2 and np.any(np.diff(cuts) <= 2.5 * overlap):
        return None
    low, high = strips(cuts, overlap)
    slices = [(int(np.searchsorted(x, lo, side="right")), int(np.searchsorted(x, hi, side="left")))
              for lo, hi in zip(low, high)]
    if any(b - a < 3 for a, b in slices) or sum(b - a for a, b in slices) > 1.5 * n:
        return None
    return cuts, slices, overlap


def _split_triangulation(xy: np.ndarray, first: np.ndarray, workers: int = 2) -> tuple[np.ndarray, np.ndarray] | None:
    """(faces (F, 3), boundary (B, 2)) of the lexicographically sorted points ``xy`` (N, 2)
    (distinct ones: ``first``) triangulated as overlapping pieces of about SLAB_POINTS points,
    ``workers`` at a time (module docstring), or None when the result is not the whole
    triangulation."""
    plan = plan_pieces(xy)
    if plan is None:
        return None
    cuts, slices, overlap = plan
    from .. import workers as threads               # Ctrl-C: queued pieces cancelled

    pieces = threads.thread_map(lambda j: _piece(xy, first, j, cuts, overlap, *slices[j]), range(len(slices)),
                                max(1, min(workers, len(slices))))
    if any(kept is None for kept in pieces):
        return None
    kept = np.concatenate(pieces)
    if len(kept) == 0:
        return None
    boundary, manifold = unmatched_halves(half_edges(kept))
    if not manifold:
        return None
    gaps = fill_gaps(xy, first, kept, boundary)                    # counter-clockwise already
    boundary, manifold = unmatched_halves(np.concatenate([boundary, half_edges(gaps)]))
    faces = np.concatenate([kept, gaps])
    if manifold and is_hull_triangulation(xy, first, faces, boundary):
        return faces, boundary
    return None


def _workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                         # not on Linux
        return os.cpu_count() or 1


def delaunay(uv: np.ndarray, *, split: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay triangulation of chart points ``uv`` (N, 2): (faces (F, 3) int64 indices into
    ``uv``, counter-clockwise, in :func:`canonical_rows` order; hull (H, 2) its boundary edges,
    directed counter-clockwise, sorted).
    Coinciding points are merged (all but one unreferenced). ``split``: triangulate overlapping
    pieces on threads (None: when the chart has at least SPLIT_MIN_POINTS points and two cores
    are ours). Raises :class:`GeometryError` when the points are collinear or fewer than three."""
    from shapely.errors import GEOSException

    uv = np.asarray(uv, dtype=np.float64)
    # pieces across the longer side; swapping the axes mirrors the chart, which turns every
    # triangle's orientation exactly (the signed areas change sign bit for bit)
    swap = len(uv) > 0 and np.ptp(uv[:, 1]) > np.ptp(uv[:, 0])
    order, xy, first = lexicographic(uv[:, ::-1] if swap else uv)
    if split is None:
        split = len(uv) >= SPLIT_MIN_POINTS and _workers() >= 2
    result = None
    if split and len(uv) >= 8:
        try:
            result = _split_triangulation(xy, first, max(2, _workers()))
        except (GEOSException, LostIndex):
            result = None
    if result is None:
        try:
            faces = geos_triangles(xy, first)
        except (GEOSException, LostIndex):          # qhull, as before GEOS, when GEOS gives up
            faces = np.flatnonzero(first)[_qhull(xy[first])]
        if len(faces) == 0:
            raise GeometryError(_COLLINEAR)
        faces = counter_clockwise(xy, faces)
        result = faces, unmatched_halves(half_edges(faces))[0]
    faces, hull = order[result[0]], order[result[1]]
    if swap:
        faces, hull = faces[:, ::-1], hull[:, ::-1]
    return canonical_rows(faces), hull[np.lexsort(hull.T[::-1])]


def canonical_rows(faces: np.ndarray) -> np.ndarray:
    """Triangles (F, 3) in one order whatever produced them (GEOS in pieces or whole, another
    GEOS version, qhull): each row turned to start at its smallest index (its orientation
    kept), then the rows sorted."""
    if len(faces) == 0:
        return faces
    turn = np.argmin(faces, axis=1)
    rows = faces[np.arange(len(faces))[:, None], (turn[:, None] + np.arange(3)) % 3]
    return rows[np.lexsort(rows.T[::-1])]


def _qhull(xy: np.ndarray) -> np.ndarray:
    """qhull's Delaunay triangles (F, 3) of distinct points ``xy`` (N, 2), the fallback when
    GEOS gives up; raises :class:`GeometryError` on collinear or too few points."""
    from scipy.spatial import Delaunay, QhullError

    try:
        return np.asarray(Delaunay(xy).simplices, dtype=np.int64)
    except (QhullError, ValueError):
        raise GeometryError(_COLLINEAR) from None
