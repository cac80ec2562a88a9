"""Run ordering (nearest neighbour + 2-opt with reversals), base ordering and time estimates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli.plan.order import nearest_neighbor, order_bases, order_runs, pen_up_length, two_opt, wall_direction


def test_pen_up_length_by_hand():
    starts = np.array([[0.0, 0, 0], [3.0, 0, 0], [1.0, 1, 0]])
    ends = np.array([[1.0, 0, 0], [2.0, 0, 0], [1.0, 2, 0]])
    # input order: (1,0,0)->(3,0,0) = 2, then (2,0,0)->(1,1,0) = sqrt 2
    assert pen_up_length(starts, ends) == pytest.approx(2 + math.sqrt(2))
    # order 0, 1 reversed, 2: (1,0,0)->(2,0,0) = 1, then (3,0,0)->(1,1,0) = sqrt 5
    assert pen_up_length(starts, ends, [0, 1, 2], [False, True, False]) == pytest.approx(1 + math.sqrt(5))


def test_a_run_is_reversed_when_that_saves_travel():
    starts = np.array([[0.0, 0, 0], [2.0, 0, 0]])
    ends = np.array([[1.0, 0, 0], [1.01, 0, 0]])
    order, rev = order_runs(starts, ends)
    assert list(order) == [0, 1] and list(rev) == [False, True]
    assert pen_up_length(starts, ends, order, rev) == pytest.approx(0.01)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_collinear_runs_in_shuffled_order_reach_the_optimum(seed):
    """Disjoint runs on a line: the shortest pen-up travel is the sum of the gaps between
    neighbouring runs (sweep from one end), whatever the input order and orientation."""
    rng = np.random.default_rng(seed)
    edges = np.sort(rng.uniform(0, 10, 2 * 30))
    lo, hi = edges[0::2], edges[1::2]
    optimum = float(np.sum(lo[1:] - hi[:-1]))
    perm = rng.permutation(30)
    flip = rng.random(30) < 0.5
    a = np.where(flip, hi, lo)[perm]
    b = np.where(flip, lo, hi)[perm]
    starts = np.column_stack([a, np.zeros(30), np.zeros(30)])
    ends = np.column_stack([b, np.zeros(30), np.zeros(30)])
    order, rev = order_runs(starts, ends)
    assert sorted(order) == list(range(30))
    got = pen_up_length(starts, ends, order, rev)
    assert got == pytest.approx(optimum, rel=1e-9)
    assert got < pen_up_length(starts, ends)


def test_two_opt_improves_nearest_neighbour_on_random_runs():
    rng = np.random.default_rng(4)
    starts = rng.uniform(0, 1, (120, 3))
    ends = starts + rng.normal(0, 0.03, (120, 3))
    nn_order, nn_rev = nearest_neighbor(starts, ends)
    nn = pen_up_length(starts, ends, nn_order, nn_rev)
    order, rev = two_opt(starts, ends, nn_order, nn_rev)
    opt = pen_up_length(starts, ends, order, rev)
    assert sorted(order) == list(range(120))
    assert opt < nn < pen_up_length(starts, ends)
    # 2-opt local optimum: no single block reversal shortens the tour further
    again, again_rev = two_opt(starts, ends, order, rev, max_passes=1)
    assert pen_up_length(starts, ends, again, again_rev) == pytest.approx(opt)


def test_bases_are_ordered_along_the_wall():
    d = np.array([1.0, 1.0]) / math.sqrt(2)
    wall = np.outer(np.linspace(0, 5, 50), d) + np.array([0.3, -0.1])
    centres = np.outer([3.0, 0.5, 4.2, 1.7], d) + np.array([[0.0, 0.4]])
    assert list(order_bases(centres, wall)) == [1, 3, 0, 2]
    assert wall_direction(wall) == pytest.approx(d)
    assert wall_direction(wall[::-1]) == pytest.approx(d)  # sign does not depend on point order
