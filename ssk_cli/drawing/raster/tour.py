"""Short tours: the stipple tour and the order strokes are drawn in.

Both start from the greedy nearest-neighbour tour (from the pen's home, the paper origin) and
improve it by 2-opt (and, for stipples, Or-opt) moves on a k-nearest-neighbour candidate graph
(:data:`~ssk_cli.tolerances.RASTER_KNN` neighbours), the kernels in ``_tour_kernels`` (numba).
Bound: every move made shortens the tour, so the result is never longer than the greedy tour;
for stipples :func:`mst_length` gives a lower bound on the optimal tour (the Euclidean minimum
spanning tree, from the Delaunay edges), so ``length / mst`` bounds how far from optimal a tour
is (2-opt + Or-opt tours are typically within ~5 % of optimal, ~1.2-1.3 x the MST).
"""

from __future__ import annotations

import numpy as np

from ... import tolerances


def _neighbours(ends: np.ndarray, k: int) -> np.ndarray:
    """(m, k) indices of each endpoint's k nearest other endpoints, nearest first (−1: none),
    the endpoint's own item's other end excluded."""
    from scipy.spatial import cKDTree

    m = len(ends)
    kk = min(k + 2, m)
    _, idx = cKDTree(ends).query(ends, k=kk, workers=-1)
    idx = np.asarray(idx).reshape(m, kk)
    own = np.arange(m)[:, None]
    keep = (idx != own) & (idx // 2 != own // 2) & (idx < m)
    out = np.full((m, k), -1, dtype=np.int64)
    rank = np.cumsum(keep, axis=1) - 1
    rows, cols = np.nonzero(keep & (rank < k))
    out[rows, rank[rows, cols]] = idx[rows, cols]
    return out


def _cell(ends: np.ndarray) -> float:
    span = np.ptp(ends, axis=0)
    area = max(float(span[0] * span[1]), float(max(span.max(), 1e-9)) ** 2 * 1e-6)
    return max(np.sqrt(area / max(len(ends) / 2.0, 1.0)) * 1.5, 1e-9)


def order_items(ends: np.ndarray, *, points: bool = False, max_moves: int | None = None,
                greedy_only: bool = False):
    """A short tour through items with two ends each, from the paper origin.

    ends : (n, 2, 2) float metres, item i drawn from ends[i, 0] to ends[i, 1] or reversed
    (stipples: both ends equal, pass ``points=True`` to add Or-opt moves). Returns
    (order (n,) int, flip (n,) bool: item drawn reversed) of the open path from the origin (the
    tour's closing leg back home is not part of it). The improved cycle is cut either way round
    and the shorter open path kept, never longer than the greedy one (which is kept if shorter).
    """
    from . import _tour_kernels as K

    n = len(ends)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
    flat = np.concatenate([np.zeros((1, 2, 2)), np.asarray(ends, dtype=np.float64)]).reshape(-1, 2)
    order, flip = K.nearest_neighbour(flat, 0, _cell(flat))
    greedy_order, greedy_flip = order.copy(), flip.copy()
    if not greedy_only and n > 2:
        neighbours = _neighbours(flat, tolerances.RASTER_KNN)
        cap = max_moves if max_moves is not None else 50 * (n + 1)
        K.two_opt(flat, order, flip, neighbours, cap)
        if points:
            K.or_opt(flat, order, flip, neighbours, cap)
            K.two_opt(flat, order, flip, neighbours, cap)
    best = None
    for o, f in ((order, flip), (greedy_order, greedy_flip)):
        home = int(np.flatnonzero(o == 0)[0])
        o = np.roll(o, -home)
        for way in (o, np.concatenate([o[:1], o[1:][::-1]])):  # the cycle either way round
            f_way = f[way[1:]].astype(bool) ^ (way is not o)
            result = (way[1:] - 1, f_way)
            length = path_length(ends, *result)
            if best is None or length < best[0] - 1e-12:
                best = (length, result)
    return best[1][0].astype(np.int64), best[1][1]


def path_length(ends: np.ndarray, order: np.ndarray, flip: np.ndarray) -> float:
    """Pen-up travel of drawing items ``ends`` (n, 2, 2) in ``order`` with ``flip``, from the
    paper origin, metres (the items' own lengths are not counted)."""
    if len(order) == 0:
        return 0.0
    e = np.asarray(ends)[order]
    e = np.where(np.asarray(flip)[:, None, None], e[:, ::-1], e)
    starts, stops = e[:, 0], e[:, 1]
    hops = np.linalg.norm(starts[1:] - stops[:-1], axis=1).sum()
    return float(hops + np.linalg.norm(starts[0]))


def mst_length(points: np.ndarray) -> float:
    """Length of the Euclidean minimum spanning tree of ``points`` (n, 2), metres (a lower bound
    on any tour through them): Kruskal/Prim by scipy on the Delaunay edges, which hold it."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial import Delaunay, QhullError

    pts = np.unique(np.asarray(points, dtype=np.float64), axis=0)
    if len(pts) < 2:
        return 0.0
    try:
        tri = Delaunay(pts)
        s = tri.simplices
        edges = np.concatenate([s[:, [0, 1]], s[:, [1, 2]], s[:, [2, 0]]])
    except (QhullError, ValueError):  # collinear: the sorted chain is the tree
        order = np.lexsort((pts[:, 1], pts[:, 0]))
        return float(np.linalg.norm(np.diff(pts[order], axis=0), axis=1).sum())
    w = np.linalg.norm(pts[edges[:, 0]] - pts[edges[:, 1]], axis=1) + 1e-15
    graph = coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(len(pts), len(pts))).tocsr()
    return float(minimum_spanning_tree(graph).sum())
