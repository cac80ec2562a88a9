"""margin.best_margins (cover's search for the margin each short pose can hold) against the
plain per-pose search (tests/unit/test_margin.py per_pose_margins) over the same bases, and against the IK itself."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli.plan import margin as M
from ssk_cli.robot import lift
from tests.unit.test_margin import per_pose_margins


# the stock 3-D reach table built once per test run (tests/conftest.py stock_table)
pytestmark = pytest.mark.usefixtures("stock_table")


def test_best_margins_agree_with_the_per_pose_search_and_the_holders_hold_it():
    rng = np.random.default_rng(3)
    P = np.column_stack([rng.uniform(0.6, 1.0, 12), rng.uniform(-0.3, 0.3, 12), rng.uniform(0.9, 1.75, 12)])
    P[0] = (3.0, 0.0, 1.0)                                   # beyond every base's reach
    N = np.tile([-1.0, 0.0, 0.0], (len(P), 1))
    bases = np.array([[0.0, 0.0, 0.0], [0.1, 0.1, 0.2], [-0.2, -0.1, -0.2]])
    idx = np.arange(len(P))
    held, holders, q = M.best_margins(lift.solve_lifted, bases, P, N, idx, 0.05, 0.02, 0.07, reach=3.0)
    other = per_pose_margins(lift.solve_lifted, bases, P, N, idx, 0.05, 0.02, 0.07, nearest=len(bases))
    np.testing.assert_allclose(held, other)
    assert held[0] == -1 and not holders[0].any()
    assert (held > 0).any() and (held[held > 0] >= 0.02).all()
    for i in np.flatnonzero(held > 0):                       # every holder holds the margin, by the IK
        for b in np.flatnonzero(holders[i]):
            assert M.margin_solver(lift.solve_lifted, held[i], 0.07)(bases[b], P[i:i + 1], N[i:i + 1] * -1).ok[0]
            assert (b, i) in q


def test_no_base_in_reach_is_no_margin():
    P = np.array([[0.8, 0.0, 1.0]])
    held, holders, q = M.best_margins(lift.solve_lifted, np.array([[5.0, 5.0, 0.0]]), P, np.array([[-1.0, 0, 0]]),
                                      np.array([0]), 0.05, 0.02, 0.07, reach=1.0)
    assert held.tolist() == [-1.0] and not holders.any() and not q


# ----------------------------------------------------------------------------------------
# the built-in robot's reach map is its 3-D table alone (no circle C: coverage_radius 0), yet its
# arm draws poses well beyond circle B: cover's margin search must try the bases that far away
def _builtin_reach():
    from ssk_cli.robot import reach_table as RT

    reach, _ = RT.cached_table_reach()
    return reach


def test_the_margin_search_reaches_as_far_as_the_arm_on_a_table_only_reach_map():
    from ssk_cli.plan import cover

    reach = _builtin_reach()
    assert reach.coverage_radius == 0                        # the case: the slab bound is circle B alone
    P, N = np.array([[0.85, 0.0, 1.0]]), np.array([[-1.0, 0.0, 0.0]])
    base = np.array([[0.0, 0.0, 0.0, 0.0]])
    assert 0.85 > reach.base_radius                          # the pose lies beyond circle B ...
    assert M.margin_solver(lift.solve_lifted, 0.05, 0.07)(base[0], P, -N).ok[0]   # ... and the IK holds ±5 cm there
    held, holders, _ = M.best_margins(lift.solve_lifted, base, P, N, np.array([0]), 0.05, 0.02, 0.07,
                                      reach=cover._margin_reach(reach, 0.07))
    assert held.tolist() == [0.05] and holders[0, 0]


def test_a_refused_pose_without_a_base_is_tried_from_every_base_within_reach():
    from ssk_cli.plan import cover

    reach = _builtin_reach()
    P, N = np.array([[0.85, 0.0, 1.0]]), np.array([[-1.0, 0.0, 0.0]])
    # the nearest base is lifted 4 m (the pose is far below its arm); the other, 0.85 m away, draws it
    bases = np.array([[0.65, 0.0, 0.0, 4.0], [0.0, 0.0, 0.0, 0.0]])
    assert not lift.solve_lifted(bases[0], P, -N).ok[0]
    err = M.pose_refusal(lift.solve_lifted, bases, np.array([-1]), P, N, np.array([0]), 0.05,
                         near=cover._margin_reach(reach, 0.07))
    assert "out of reach even on the model wall" not in str(err)
    assert "reached with a margin of 0.045 m" in str(err)
    alone = M.pose_refusal(lift.solve_lifted, bases[:1], np.array([-1]), P, N, np.array([0]), 0.05,
                           near=cover._margin_reach(reach, 0.07))
    assert "out of reach even on the model wall" in str(alone)          # true: the only base does not reach it
