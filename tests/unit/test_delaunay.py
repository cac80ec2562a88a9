"""The chart's Delaunay triangulation (GEOS, in one piece or in overlapping pieces on threads) against
qhull's (scipy.spatial.Delaunay), the independent truth: for points in general position the
Delaunay triangulation is unique, so both must give the same set of triangles."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from ssk_cli.errors import GeometryError
from ssk_cli.surface import cloud as C
from ssk_cli.surface import delaunay as D


def triangle_set(faces: np.ndarray) -> set:
    return set(map(tuple, np.sort(faces, axis=1).tolist()))


def qhull(uv: np.ndarray) -> set:
    return triangle_set(Delaunay(uv).simplices)


def jittered_grid(n: int, rng) -> np.ndarray:
    g = np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2).astype(float)
    return g + rng.uniform(-0.3, 0.3, g.shape)


def holed(rng) -> np.ndarray:
    """A jittered grid with a round hole of 12 spacings' radius right on the split line."""
    uv = jittered_grid(120, rng)
    return uv[np.hypot(uv[:, 0] - 60, uv[:, 1] - 60) > 12]


def assert_delaunay(uv, faces):
    """Every circumdisk empty (no point nearer its centre than the radius, to 1e-9), every
    face counter-clockwise, and the faces' areas adding up to the convex hull's."""
    from scipy.spatial import ConvexHull, cKDTree

    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    b, c = b - a, c - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    assert (d > 0).all()
    bb, cc = (b * b).sum(1), (c * c).sum(1)
    centre = a + np.column_stack([c[:, 1] * bb - b[:, 1] * cc, b[:, 0] * cc - c[:, 0] * bb]) / d[:, None]
    radius = np.hypot(*(centre - a).T)
    nearest, _ = cKDTree(uv).query(centre)
    assert (nearest >= radius * (1 - 1e-9)).all()
    assert 0.5 * d.sum() / 2.0 == pytest.approx(ConvexHull(uv).volume, rel=1e-12)


def ccw(uv, faces):
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) > 0


@pytest.mark.parametrize("make", [
    lambda rng: rng.random((30_000, 2)),
    lambda rng: jittered_grid(160, rng),
    lambda rng: holed(rng),
    lambda rng: rng.normal(size=(25_000, 2)) * [3.0, 0.2],        # a thin, round-ended cloud
    lambda rng: rng.normal(size=(25_000, 2)) * [0.2, 3.0],        # the same, standing
], ids=["random", "jittered grid", "hole", "thin", "tall"])
@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
@pytest.mark.parametrize("slab", [None, 40_000, 7_000], ids=["one piece", "two pieces", "more pieces"])
def test_same_triangles_as_qhull(make, slab, monkeypatch):
    uv = make(np.random.default_rng(7))
    monkeypatch.setattr(D, "SLAB_POINTS", slab or D.SLAB_POINTS)
    answers = []
    pieces = D._split_triangulation
    monkeypatch.setattr(D, "_split_triangulation", lambda *a: answers.append(pieces(*a)) or answers[-1])
    faces, hull = D.delaunay(uv, split=slab is not None)
    assert len(answers) == (slab is not None) and all(a is not None for a in answers)   # no fallback
    assert triangle_set(faces) == qhull(uv)
    assert ccw(uv, faces).all()
    # the hull edges are the convex hull of the points, walked counter-clockwise
    from scipy.spatial import ConvexHull

    assert set(hull[:, 0]) == set(ConvexHull(uv).vertices)
    a, b = uv[hull[:, 0]], uv[hull[:, 1]]
    assert 0.5 * np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) == pytest.approx(ConvexHull(uv).volume, rel=1e-12)


@pytest.mark.parametrize("slab", [40_000, 5_000], ids=["two pieces", "three pieces"])
def test_the_pieces_are_actually_used_and_their_gaps_filled(slab, monkeypatch):
    """On the holed grid the pieces answer (no fallback) although the triangles over the hole
    span the strip the pieces share: the gaps' triangulation recovers them."""
    monkeypatch.setattr(D, "SLAB_POINTS", slab)
    uv = holed(np.random.default_rng(3))
    order, xy, first = D.lexicographic(uv)
    result = D._split_triangulation(xy, first)
    assert result is not None
    cuts, slices, overlap = D.plan_pieces(xy)
    assert len(slices) == max(2, round(len(xy) / slab))
    kept = np.concatenate([D.certified(xy, D.geos_triangles(xy, first, *ab), j, cuts, overlap)
                           for j, ab in enumerate(slices)])
    assert len(kept) < len(result[0])                       # some came from the gaps
    assert triangle_set(order[result[0]]) == qhull(uv)


@pytest.mark.parametrize("shape", [(150, 150), (60, 400)], ids=["square", "tall"])
def test_an_exact_grid_gives_a_delaunay_triangulation_from_the_pieces(shape):
    """An exact grid: every cell's four corners are cocircular, so the triangulation is not
    unique; the pieces' must still be one (empty circumdisks, the hull covered, F = 2 N - 2 - H
    with the collinear points on the hull counted), here split across the longer side."""
    x, y = np.meshgrid(np.arange(shape[0]) * 0.01, np.arange(shape[1]) * 0.01)
    uv = np.column_stack([x.ravel(), y.ravel()])
    order, xy, first = D.lexicographic(uv[:, ::-1] if shape[1] > shape[0] else uv)
    assert D._split_triangulation(xy, first) is not None
    faces, hull = D.delaunay(uv, split=True)
    assert_delaunay(uv, faces)
    assert len(hull) == 2 * (shape[0] - 1 + shape[1] - 1)
    assert len(faces) == 2 * len(uv) - 2 - len(hull)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_duplicate_points_are_merged_and_left_unused():
    rng = np.random.default_rng(4)
    base = rng.random((25_000, 2))
    copies = rng.choice(len(base), 500, replace=False)
    uv = np.vstack([base, base[copies]])
    for split in (False, True):
        faces, _ = D.delaunay(uv, split=split)
        used = np.zeros(len(uv), bool)
        used[faces.ravel()] = True
        assert used[:len(base)].sum() + used[len(base):].sum() == len(base)   # one of each pair
        # same triangles as qhull on the distinct points, by their coordinates
        ours = {tuple(sorted(map(tuple, t))) for t in uv[faces].tolist()}
        theirs = {tuple(sorted(map(tuple, t))) for t in base[Delaunay(base).simplices].tolist()}
        assert ours == theirs


def test_near_collinear_points_still_triangulate_like_qhull():
    rng = np.random.default_rng(5)
    x = rng.random(2000)
    uv = np.column_stack([x, 1e-3 * rng.random(2000)])
    faces, _ = D.delaunay(uv, split=False)
    assert triangle_set(faces) == qhull(uv)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_cocircular_points_at_the_split_fall_back_to_one_piece():
    """Eight points on a small circle centred on the split line (the cloud is mirrored, so the
    median x is 0): the tie guard refuses the two pieces (cocircular triangles could overlap
    across the split) and the one-piece triangulation answers, still a triangulation of the
    hull: F = 2 N - 2 - H, every circumdisk empty, the hull covered."""
    rng = np.random.default_rng(8)
    outer = rng.uniform(-1, 1, (15_000, 2))
    outer = outer[np.hypot(*outer.T) > 0.05]
    r, a = 0.01, 0.01 / np.sqrt(2.0)
    ring = np.array([[0, r], [0, -r], [r, 0], [-r, 0], [a, a], [a, -a], [-a, a], [-a, -a]])
    uv = np.vstack([outer, outer * [-1, 1], ring])
    order, xy, first = D.lexicographic(uv)
    assert xy[len(xy) // 2, 0] == 0.0
    assert D._split_triangulation(xy, first) is None
    faces, hull = D.delaunay(uv, split=True)
    assert triangle_set(faces) == triangle_set(D.delaunay(uv, split=False)[0])
    assert len(faces) == 2 * len(uv) - 2 - len(hull)
    assert_delaunay(uv, faces)


@pytest.mark.parametrize("uv", [
    np.column_stack([np.arange(50.0), 2.0 * np.arange(50.0)]),     # on a line
    np.array([[0.0, 0.0], [1.0, 1.0]]),                             # too few
    np.zeros((40, 2)),                                              # all the same point
], ids=["collinear", "two points", "one point"])
def test_degenerate_charts_raise_the_cloud_error(uv):
    for split in (False, True):
        with pytest.raises(GeometryError, match="points lie on a line"):
            D.delaunay(uv, split=split)


def test_peel_matches_a_breadth_first_walk():
    """peel_from_hull against a plain Python flood fill over face adjacency (a second method)."""
    rng = np.random.default_rng(6)
    uv = rng.random((3000, 2))
    faces, hull = D.delaunay(uv)
    bad = rng.random(len(faces)) < 0.45
    peel = C.peel_from_hull(faces, hull, bad)
    edge_faces: dict = {}
    for f, tri in enumerate(faces.tolist()):
        for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edge_faces.setdefault(frozenset(e), []).append(f)
    hull_edges = {frozenset(e) for e in hull.tolist()}
    assert hull_edges == {e for e, fs in edge_faces.items() if len(fs) == 1}
    seen = {f for e in hull_edges for f in edge_faces[e] if bad[f]}
    todo = list(seen)
    while todo:
        tri = faces[todo.pop()].tolist()
        for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            for g in edge_faces[frozenset(e)]:
                if bad[g] and g not in seen:
                    seen.add(g)
                    todo.append(g)
    assert set(np.flatnonzero(peel).tolist()) == seen
    assert 0 < len(seen) < bad.sum()


def test_qhull_answers_when_geos_gives_up(monkeypatch):
    """Were GEOS to drop the corners' indices (or fail), qhull triangulates, as before GEOS."""
    def lose(*args, **kwargs):
        raise D.LostIndex("test")

    monkeypatch.setattr(D, "geos_triangles", lose)
    uv = np.random.default_rng(9).random((25_000, 2))
    faces, hull = D.delaunay(uv, split=True)
    assert triangle_set(faces) == qhull(uv) and ccw(uv, faces).all()
    with pytest.raises(GeometryError, match="points lie on a line"):
        D.delaunay(np.column_stack([np.arange(9.0), np.arange(9.0)]))


def test_faces_come_in_one_order_whether_split_or_whole():
    from ssk_cli.surface.delaunay import delaunay

    rng = np.random.default_rng(21)
    uv = rng.random((30000, 2)) * np.array([3.0, 1.0])
    whole, hull_whole = delaunay(uv, split=False)
    pieces, hull_pieces = delaunay(uv, split=True)
    assert np.array_equal(whole, pieces) and np.array_equal(hull_whole, hull_pieces)
    assert np.all(whole[:, 0] < whole[:, 1]) and np.all(whole[:, 0] < whole[:, 2])
    a, b, c = uv[whole[:, 0]], uv[whole[:, 1]], uv[whole[:, 2]]
    assert np.all((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) > 0)
