"""Runs cut into base visits: the same run for any number of workers, resuming at a row, the
ink-gap measure checked against the ink itself."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import UsageError
from ssk_cli.sim import experiments as E
from ssk_cli.sim.pieces import plan_pieces
from ssk_cli.sim.run import simulate

#: pybullet runs of whole plans: tens of seconds each; make check leaves this module out
pytestmark = pytest.mark.slow

# four 2 cm strokes; the first two drawn from one base pose, the last two from another
LINES = [((-0.04, 0.01), (-0.02, 0.01)), ((-0.04, -0.02), (-0.02, -0.02)),
         ((0.02, 0.01), (0.04, 0.01)), ((0.02, -0.02), (0.04, -0.02))]


def two_base_plan() -> A.Plan:
    wall = E.grid_surface(1.0, 1.0, cells=20)
    plan = E.single_base_plan(E.poses_on(wall, E.line_strokes(LINES)))
    plan.base_pose = np.array([[-0.03, -0.75, np.pi / 2], [0.03, -0.75, np.pi / 2]])
    plan.sequence[2:, 0] = 1
    for r in plan.sequence[2:]:
        plan.point_base[r[1]:r[2] + 1] = 1
    return plan


def test_pieces_are_the_base_visits_in_sequence_order():
    seq = np.array([[0, 0, 1, 0], [0, 2, 3, 0], [1, 4, 5, 0], [0, 6, 7, 0]])
    pieces = plan_pieces(seq)
    assert [(p.base, p.rows, p.drive_from) for p in pieces] == [(0, [0, 1], None), (1, [2], 0), (0, [3], 1)]
    assert [(p.base, p.rows, p.drive_from) for p in plan_pieces(seq, 1)] == [(0, [1], None), (1, [2], 0),
                                                                            (0, [3], 1)]


def test_a_long_visit_is_cut_into_pieces_of_about_the_piece_length():
    seq = np.array([[0, 0, 1, 0], [0, 2, 3, 0], [0, 4, 5, 0], [0, 6, 7, 0], [1, 8, 9, 0]])
    pieces = plan_pieces(seq, 0, lengths=[0.6, 0.5, 0.3, 0.9, 0.2], piece_length=1.0)
    assert [(p.base, p.rows, p.drive_from, p.after) for p in pieces] == [
        (0, [0, 1], None, None), (0, [2, 3], None, 1), (1, [4], 0, None)]
    # resuming inside a visit starts where the row before it left the pen
    assert [(p.rows, p.after) for p in plan_pieces(seq, 3, lengths=[1.0] * 5)] == [([3], 2), ([4], None)]


def one_core_run(shared_artifact) -> A.Run:
    """``two_base_plan`` simulated on one core (perturb 1 cm, seed 3), as written and read back:
    computed once per test run for this module and test_sim_cluster (the same call in both)."""
    return shared_artifact("two-base-plan-perturb0.01-seed3-workers1",
                           lambda: simulate(two_base_plan(), perturb=0.01, seed=3, workers=1))


@pytest.fixture(scope="module")
def runs(shared_artifact):
    plan = two_base_plan()
    return plan, one_core_run(shared_artifact), simulate(plan, perturb=0.01, seed=3, workers=2)


def test_the_same_seed_gives_the_same_run_for_one_or_two_workers(runs):
    _, one, two = runs
    for name in ("ink", "ink_force", "ink_time", "ink_point", "force_trace"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert one.sim_time == two.sim_time and one.ink_gap_max == two.ink_gap_max
    assert one.complete and one.first_run == 0 and one.next_run == 4
    # times run on across the base visits: the second visit's ink comes after the first's
    first_visit = np.isin(one.ink_point, np.arange(one.plan.sequence[1, 2] + 1))
    assert one.ink_time[first_visit].max() < one.ink_time[~first_visit].min()


def test_ink_gap_max_agrees_with_the_gaps_between_inked_poses(runs):
    """Second method: along each planned run, the arc length of the pose nearest each ink sample;
    the largest step between them (and to the run's ends) is the longest un-inked stretch, up to
    the pose spacing (2 mm) and the ink spacing (0.5 mm)."""
    plan, run, _ = runs
    pos = plan.poses.position
    worst = 0.0
    for first, last in plan.sequence[:, 1:3]:
        arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos[first:last + 1], axis=0), axis=1))]
        mine = (run.ink_point >= first) & (run.ink_point <= last)
        marks = np.unique(np.r_[0.0, arc[run.ink_point[mine] - first], arc[-1]])
        worst = max(worst, float(np.diff(marks).max()))
    assert run.ink_gap_max < 0.005
    assert run.ink_gap_max == pytest.approx(worst, abs=0.0025)


def test_resuming_at_a_row_draws_that_row_and_the_rest_only(runs):
    plan, full, _ = runs
    tail = simulate(plan, perturb=0.01, seed=3, from_run=2)
    assert tail.first_run == 2 and tail.next_run == 4 and tail.complete
    assert tail.ink_point.min() >= plan.sequence[2, 1]                 # nothing of rows 0 and 1
    assert tail.contact_ratio > 0.99                                   # measured over rows 2..3 only
    assert tail.sim_time < full.sim_time
    inside = simulate(plan, perturb=0.01, seed=3, from_run=1)          # mid-visit: from where row 0 left the pen
    assert inside.first_run == 1 and inside.next_run == 4 and inside.contact_ratio > 0.99
    assert inside.ink_point.min() >= plan.sequence[1, 1]
    with pytest.raises(UsageError, match="`from_run`"):
        simulate(plan, from_run=4)
