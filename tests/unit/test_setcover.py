"""Set-cover solvers: greedy (Algorithm 1), exact reductions and the HiGHS ILP."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from ssk_cli.errors import GeometryError, UsageError
from ssk_cli.plan.setcover import greedy_cover, ilp_cover, is_cover, lp_lower_bound, reduce_instance


def disk_instance(seed: int, n_points: int = 300, n_cand: int = 120, radius: float = 1.3):
    """Random points in a 10 m square and random disks; rows no disk covers are dropped."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, (n_points, 2))
    centres = np.vstack([pts[rng.choice(n_points, n_cand // 2, replace=False)],
                         rng.uniform(0, 10, (n_cand - n_cand // 2, 2))])
    dense = np.linalg.norm(pts[:, None] - centres[None], axis=2) <= radius
    return sp.csr_matrix(dense[dense.any(axis=1)])


def test_greedy_takes_the_biggest_set_first_and_is_beaten_by_the_ilp():
    # S0 = {0,1,2}, S1 = {3,4,5}, S2 = {0,1,3,4}: greedy takes S2 (4 points), then S0 and S1;
    # the optimum is {S0, S1}.
    dense = np.zeros((6, 3), dtype=bool)
    dense[[0, 1, 2], 0] = True
    dense[[3, 4, 5], 1] = True
    dense[[0, 1, 3, 4], 2] = True
    assert greedy_cover(dense) == [2, 0, 1]
    res = ilp_cover(dense)
    assert res.chosen == [0, 1]
    assert res.optimal and res.lower_bound == 2 and res.gap == 0.0
    # points 2 and 5 lie only in S0 and S1, so even the LP relaxation needs x0 = x1 = 1
    assert lp_lower_bound(dense) == 2


@pytest.mark.parametrize("n_points,spacing,radius", [(23, 0.1, 0.25), (40, 0.07, 0.3)])
def test_points_on_a_line_need_exactly_the_analytic_number_of_circles(n_points, spacing, radius):
    """Points x_i = i·s on a line; a circle of radius r meets the line in an interval of length
    at most 2r, which holds at most m = floor(2r/s) + 1 of the points, so any cover needs
    ceil(n/m) circles. A circle centred on the line midway between x_{k·m} and x_{k·m+m−1}
    (half-distance (m−1)s/2 ≤ r) covers points k·m .. k·m+m−1, so ceil(n/m) circles suffice:
    the optimum is ceil(n/m)."""
    rng = np.random.default_rng(3)
    x = np.arange(n_points) * spacing
    pts = np.column_stack([x, np.zeros(n_points)])
    m = int(math.floor(2 * radius / spacing + 1e-9)) + 1
    optimum = math.ceil(n_points / m)
    tiling = np.column_stack([x[::m] + (m - 1) * spacing / 2, np.zeros(len(x[::m]))])
    random_c = np.column_stack([rng.uniform(-0.2, x[-1] + 0.2, 200), rng.uniform(-0.2, 0.2, 200)])
    centres = np.vstack([random_c, tiling])
    dense = np.linalg.norm(pts[:, None] - centres[None], axis=2) <= radius
    res = ilp_cover(dense, time_limit=20)
    assert is_cover(dense, res.chosen)
    assert len(res.chosen) == optimum
    assert res.optimal and res.lower_bound == optimum
    assert len(greedy_cover(dense)) >= optimum
    # each circle covers consecutive points of the line (consecutive-ones columns): the matrix is
    # totally unimodular, so the LP relaxation is integral and its bound is the optimum itself
    assert lp_lower_bound(dense) == optimum


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ilp_never_uses_more_sets_than_greedy(seed):
    matrix = disk_instance(seed)
    greedy = greedy_cover(matrix)
    assert is_cover(matrix, greedy)
    res = ilp_cover(matrix, warm_start=greedy, time_limit=10)
    assert is_cover(matrix, res.chosen)
    assert len(res.chosen) <= len(greedy)
    assert 1 <= res.lower_bound <= len(res.chosen)
    assert lp_lower_bound(matrix) <= len(res.chosen)
    assert res.gap == pytest.approx((len(res.chosen) - res.lower_bound) / len(res.chosen))


def test_reductions_keep_the_optimum_and_remove_duplicates():
    matrix = disk_instance(5, n_points=250, n_cand=90)
    rows, cols = reduce_instance(matrix)
    dense = matrix.toarray()
    # duplicates: at most one row per distinct covering set survives
    assert len(rows) <= len(np.unique(dense, axis=0))
    assert len(np.unique(dense[rows], axis=0)) == len(rows)
    # a cover of the reduced instance covers the original
    sub_cover = greedy_cover(dense[np.ix_(rows, cols)])
    assert is_cover(dense, cols[sub_cover])
    full = ilp_cover(matrix, reduce=False, time_limit=20)
    reduced = ilp_cover(matrix, reduce=True, time_limit=20)
    assert full.optimal and reduced.optimal
    assert len(full.chosen) == len(reduced.chosen)


def test_dominated_columns_and_ties_keep_the_lower_index():
    dense = np.array([[1, 1, 1, 0],
                      [1, 0, 1, 1],
                      [0, 0, 0, 1]], dtype=bool)
    # column 1 ⊂ column 0; column 2 == column 0 (tie: keep 0); column 3 is not dominated
    rows, cols = reduce_instance(dense, row_dominance=False)
    assert list(cols) == [0, 3]
    assert list(rows) == [0, 1, 2]


def test_an_uncoverable_point_is_an_error():
    dense = np.array([[1, 0], [0, 0]], dtype=bool)
    with pytest.raises(GeometryError, match="covered by no candidate"):
        greedy_cover(dense)
    with pytest.raises(GeometryError):
        ilp_cover(dense)


def test_a_warm_start_that_is_not_a_cover_is_refused():
    with pytest.raises(UsageError, match="not a cover"):
        ilp_cover(np.eye(3, dtype=bool), warm_start=[0, 1])


def test_a_time_limited_ilp_still_returns_a_cover_with_an_honest_bound():
    matrix = disk_instance(7, n_points=1500, n_cand=500, radius=1.0)
    greedy = greedy_cover(matrix)
    res = ilp_cover(matrix, warm_start=greedy, time_limit=0.5)
    assert is_cover(matrix, res.chosen)
    assert len(res.chosen) <= len(greedy)
    assert res.lower_bound <= len(res.chosen)
    assert res.optimal == (res.lower_bound == len(res.chosen))


def test_empty_instance():
    assert greedy_cover(sp.csr_matrix((0, 4))) == []
    assert ilp_cover(sp.csr_matrix((0, 4))).chosen == []


def test_the_ilp_stops_on_its_node_limit_the_same_way_every_time():
    """The deterministic stop (issue 13): a node limit beside the time limit; same seed, same cover."""
    import scipy.sparse as sp

    from ssk_cli.plan import setcover as SC

    rng = np.random.default_rng(11)
    dense = rng.random((160, 90)) < 0.06
    dense[np.arange(160), rng.integers(90, size=160)] = True          # every row coverable
    m = sp.csr_matrix(dense)
    runs = [SC.ilp_cover(m, time_limit=60.0, seed=3, node_limit=1) for _ in range(2)]
    assert runs[0].chosen == runs[1].chosen and runs[0].lower_bound == runs[1].lower_bound
    assert SC.is_cover(m, runs[0].chosen)
    full = SC.ilp_cover(m, time_limit=60.0, seed=3)
    assert len(full.chosen) <= len(runs[0].chosen) and full.lower_bound >= runs[0].lower_bound


def test_pruning_keeps_a_cover_with_no_redundant_column_and_never_grows_greedy():
    from ssk_cli.plan import setcover as S

    rng = np.random.default_rng(5)
    for _trial in range(30):
        m = rng.random((40, 25)) < 0.15
        m[np.arange(40), rng.integers(25, size=40)] = True        # coverable
        greedy = S.greedy_cover(m)
        pruned = S.prune_redundant(m, greedy)
        assert set(pruned) <= set(greedy) and S.is_cover(m, pruned)
        for c in pruned:                                             # brute force: none can go
            assert not S.is_cover(m, [k for k in pruned if k != c])
    # greedy's classic trap: the big middle column first, then both halves make it redundant
    m = np.zeros((6, 3), bool)
    m[:3, 0] = True
    m[3:, 1] = True
    m[1:5, 2] = True
    m[[0, 5], 2] = False
    assert sorted(S.prune_redundant(m, [2, 0, 1])) == [0, 1]
