"""2-D Delaunay triangulation by GEOS (through shapely), in two halves at once.

GEOS triangulates 156k chart points in about 0.8 s against qhull's 1.2 s, and shapely lets go
of the GIL while it runs, so two halves of a large chart are triangulated in two threads.
The halves overlap: ``A`` holds the points with x < s + w, ``B`` those with x > s - w (x
along the chart's longer side, s the median). A
triangle of DT(A) whose circumdisk lies inside {x < s + w} is a triangle of DT(all points):
its disk is empty of A's points and every point in that half-plane is one of A's (likewise
for B). The few triangles neither half certifies this way (circumradius above w: hull
slivers, the rim of a hole) are found by triangulating only the points around the gaps they
leave and keeping the triangles whose disk a nearest-neighbour query shows empty. The union
is then checked to be a triangulation of the whole convex hull (every distinct point used,
edges shared by at most two faces in opposite directions, one convex boundary loop, Euler's
count); when anything is off the points are triangulated in one piece.

Each point goes to GEOS with its index as its z coordinate, which GEOS carries to the
triangles' corners (checked: the corners' x, y must be the indexed points' bit for bit).
Points that coincide are merged beforehand: the first in lexicographic order is used, the
others stay unreferenced.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .. import tolerances as T
from ..errors import GeometryError
from .mesh import half_edges

#: charts with fewer points are triangulated in one piece (two threads would not pay)
SPLIT_MIN_POINTS = 20_000
#: half-width w of the strip both halves triangulate, in mean chart spacings sqrt(area / N)
SPLIT_OVERLAP_SPACINGS = 8.0

_COLLINEAR = ("cannot triangulate the cloud: its points lie on a line (or are too few "
              "to span a surface); check the scan or the crop box")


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
        raise GeometryError("GEOS's Delaunay triangulation lost the indices of its corners")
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


def certified_halves(xy: np.ndarray, faces_a: np.ndarray, faces_b: np.ndarray, split: float,
                     overlap: float) -> np.ndarray | None:
    """Triangles (K, 3) of DT(all) among DT(A) ``faces_a`` and DT(B) ``faces_b`` (indices into
    ``xy`` (N, 2)), A = {x < split + overlap}, B = {x > split - overlap}: those whose disk lies
    inside their half's half-plane (by a margin ``CIRCLE_MARGIN`` of the chart's size), a
    triangle both certify taken once (from A when its centre has x < ``split``). None when a
    centre lies within the margin of ``split`` (cocircular points there could be split into
    two overlapping pairs of triangles)."""
    margin = T.CIRCLE_MARGIN * float(np.ptp(xy, axis=0).max())
    kept = []
    for faces, side in ((faces_a, 0), (faces_b, 1)):
        centre, radius = circumcircles(xy, faces)
        in_a = centre[:, 0] + radius + margin < split + overlap
        in_b = centre[:, 0] - radius - margin > split - overlap
        if np.any((in_a | in_b) & (np.abs(centre[:, 0] - split) <= margin)):
            return None
        if side == 0:
            kept.append(faces[in_a & ~(in_b & (centre[:, 0] >= split))])
        else:
            kept.append(faces[in_b & ~(in_a & (centre[:, 0] < split))])
    return np.concatenate(kept)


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
    """Triangles of DT(all points ``xy`` (N, 2)) missing from ``kept`` (K, 3), a subset of it
    whose boundary edges are ``boundary`` (B, 2): the Delaunay triangles of the points on that
    boundary and the distinct points (``first`` (N,) bool) ``kept`` leaves unused whose
    circumcircle has no point of ``xy`` inside or on it but their own three corners. Returns
    (M, 3) indices into ``xy``; ``xy`` must be sorted lexicographically."""
    from scipy.spatial import cKDTree

    around = np.zeros(len(xy), dtype=bool)
    around[kept.ravel()] = True
    around = first & ~around
    around[boundary.ravel()] = True
    local = np.flatnonzero(around)
    candidates = geos_triangles(xy, around)
    if len(candidates) == 0:
        return candidates
    # drop the candidates ``kept`` already has (those with all three corners around the gaps)
    rank = np.full(len(xy), -1, dtype=np.int64)
    rank[local] = np.arange(len(local))
    m = np.int64(len(local))

    def code(faces):
        s = np.sort(rank[faces], axis=1)
        return (s[:, 0] * m + s[:, 1]) * m + s[:, 2]

    candidates = candidates[~np.isin(code(candidates), code(kept[around[kept].all(axis=1)]))]
    centre, radius = circumcircles(xy, candidates)
    candidates, centre, radius = candidates[np.isfinite(radius)], centre[np.isfinite(radius)], radius[np.isfinite(radius)]
    if len(candidates) == 0:
        return candidates
    distinct = xy[first]
    near, _ = cKDTree(distinct).query(centre, k=min(4, len(distinct)))
    empty = near[:, 0] >= radius * (1.0 - T.CIRCLE_MARGIN)
    if near.shape[1] == 4:
        empty &= near[:, 3] > radius * (1.0 + T.CIRCLE_MARGIN)
    return candidates[empty]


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


def _split_triangulation(xy: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(faces (F, 3), boundary (B, 2)) of the lexicographically sorted points ``xy`` (N, 2)
    (distinct ones: ``first``) triangulated as two overlapping halves in two threads (module
    docstring), or None when the result is not the whole triangulation."""
    x = xy[:, 0]
    n = len(xy)
    split = float(x[n // 2])
    size = np.ptp(xy, axis=0)
    overlap = SPLIT_OVERLAP_SPACINGS * float(np.sqrt(size[0] * size[1] / n))
    end_a = int(np.searchsorted(x, split + overlap, side="left"))
    start_b = int(np.searchsorted(x, split - overlap, side="right"))
    if not (0 < start_b < end_a < n) or end_a - start_b > n // 2:
        return None
    with ThreadPoolExecutor(max_workers=2) as pool:
        job_a = pool.submit(geos_triangles, xy, first, 0, end_a)
        job_b = pool.submit(geos_triangles, xy, first, start_b, n)
        faces_a, faces_b = job_a.result(), job_b.result()
    kept = certified_halves(xy, faces_a, faces_b, split, overlap)
    if kept is None or len(kept) == 0:
        return None
    kept = counter_clockwise(xy, kept)
    boundary, manifold = unmatched_halves(half_edges(kept))
    if not manifold:
        return None
    gaps = counter_clockwise(xy, fill_gaps(xy, first, kept, boundary))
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
    ``uv``, counter-clockwise; hull (H, 2) its boundary edges, directed counter-clockwise).
    Coinciding points are merged (all but one unreferenced). ``split``: triangulate two halves
    in two threads (None: when the chart has at least SPLIT_MIN_POINTS points and two cores are
    ours). Raises :class:`GeometryError` when the points are collinear or fewer than three."""
    from shapely.errors import GEOSException

    uv = np.asarray(uv, dtype=np.float64)
    # halves across the longer side; swapping the axes mirrors the chart, which turns every
    # triangle's orientation exactly (the signed areas change sign bit for bit)
    swap = len(uv) > 0 and np.ptp(uv[:, 1]) > np.ptp(uv[:, 0])
    order, xy, first = lexicographic(uv[:, ::-1] if swap else uv)
    if split is None:
        split = len(uv) >= SPLIT_MIN_POINTS and _workers() >= 2
    result = _split_triangulation(xy, first) if split and len(uv) >= 8 else None
    if result is None:
        try:
            faces = geos_triangles(xy, first)
        except GEOSException:
            faces = np.flatnonzero(first)[_qhull(xy[first])]
        if len(faces) == 0:
            raise GeometryError(_COLLINEAR)
        faces = counter_clockwise(xy, faces)
        result = faces, unmatched_halves(half_edges(faces))[0]
    faces, hull = order[result[0]], order[result[1]]
    return (faces[:, ::-1], hull[:, ::-1]) if swap else (faces, hull)


def _qhull(xy: np.ndarray) -> np.ndarray:
    """qhull's Delaunay triangles (F, 3) of distinct points ``xy`` (N, 2), the fallback when
    GEOS gives up; raises :class:`GeometryError` on collinear or too few points."""
    from scipy.spatial import Delaunay, QhullError

    try:
        return np.asarray(Delaunay(xy).simplices, dtype=np.int64)
    except (QhullError, ValueError):
        raise GeometryError(_COLLINEAR) from None
