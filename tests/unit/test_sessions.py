"""Shifts and pens (plan/sessions.py): durations, pen swaps, sessions at visit boundaries, the
plan of one session, and ``cover --shift --pen-capacity`` through the planner."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import tolerances as T
from ssk_cli.errors import SskWarning, UsageError
from ssk_cli.plan import sessions as S


@pytest.mark.parametrize("text,seconds", [("8h", 28800), ("90m", 5400), ("1h30m", 5400), ("45s", 45),
                                          ("3600", 3600), ("1.5h", 5400), (" 2h ", 7200)])
def test_durations(text, seconds):
    assert S.parse_duration(text) == pytest.approx(seconds)


@pytest.mark.parametrize("text", ["", "8x", "h", "-1h", "0", "nan", "8h-1m"])
def test_bad_durations_are_refused_naming_the_option(text):
    with pytest.raises(UsageError, match="shift"):
        S.parse_duration(text)


def test_pen_swaps_keep_each_pen_within_its_capacity_and_colours_bring_fresh_pens():
    lengths = np.array([0.4, 0.4, 0.4, 0.3, 0.5, 0.5, 0.2])
    layer = np.array([0, 0, 0, 0, 1, 1, 1])
    swap = S.pen_swaps(lengths, layer, 1.0)
    assert swap.tolist() == [False, False, True, False, False, False, True]
    # an independent count: every pen (between swaps and colour changes) draws at most 1 m
    starts = np.flatnonzero(swap | np.r_[True, layer[1:] != layer[:-1]])
    assert all(lengths[a:b].sum() <= 1.0 + 1e-12 for a, b in zip(starts, np.r_[starts[1:], len(lengths)]))
    assert not S.pen_swaps(lengths, layer, 100.0).any()
    with pytest.raises(UsageError, match="pen_capacity"):
        S.pen_swaps(lengths, layer, 0.45)


def test_sessions_end_at_visit_boundaries_within_the_shift_and_are_as_few_as_possible():
    rng = np.random.default_rng(0)
    times = rng.uniform(600, 3000, 40)
    closing = np.full(40, 200.0)
    shift = 8 * 3600.0
    session, spans = S.split_sessions(times, shift, closing)
    assert session[0] == 0 and np.all(np.diff(session) >= 0) and np.all(np.diff(session) <= 1)
    assert np.all(spans <= shift + 1e-9)
    for k in range(len(spans)):                        # each span = its visits + closing + opening
        mine = np.flatnonzero(session == k)
        want = times[mine].sum() + closing[mine[-1]] + (T.SESSION_OPEN_TIME if k else 0.0)
        assert spans[k] == pytest.approx(want)
        if k + 1 < len(spans):                         # the next visit would not have fitted
            nxt = mine[-1] + 1
            assert want - closing[mine[-1]] + times[nxt] + closing[nxt] > shift
    # a lower bound on the count: total work / shift
    assert len(spans) >= np.ceil(times.sum() / shift)


def test_a_visit_longer_than_the_shift_is_a_session_of_its_own():
    with pytest.warns(SskWarning, match="session of its own"):
        session, spans = S.split_sessions(np.array([100.0, 5000.0, 100.0]), 3600.0, np.zeros(3))
    assert session.tolist() == [0, 1, 2]


def test_cover_with_a_shift_and_a_pen_capacity_plans_sessions_and_swaps_and_one_session_exports():
    import dataclasses

    from ssk_cli import artifacts as A
    from ssk_cli.plan import motion as M
    from ssk_cli.plan.cover import cut_sessions, schedule_pen_swaps
    from tests.unit.test_sim_resume import two_base_plan

    plan = two_base_plan()
    plan.base_path = None
    plan = dataclasses.replace(plan)
    schedule_pen_swaps(plan, 0.045)                    # the four 2 cm runs: two per pen
    assert plan.pen_swaps == 1 and plan.run_pen_swap.tolist() == [0, 0, 1, 0]
    motion, timeline = M.plan_motion(plan)
    assert timeline.kind.count("pen_change") == 1      # the swap is timed as a pen change
    _, without = M.plan_motion(dataclasses.replace(plan, run_pen_swap=None))
    assert timeline.total - without.total == pytest.approx(motion.pen_change_time, abs=30.0)
    times = S.visit_times(timeline, 2)
    with pytest.warns(SskWarning, match="base visit 1 .* session of its own"):   # with the re-localisation it does not fit
        cut_sessions(plan, motion, timeline, shift=float(times[0] + T.SESSION_CLOSE_TIME + 1.0))
    assert plan.visit_session.tolist() == [0, 1] and len(plan.session_time) == 2
    back = A.from_bytes(A.to_bytes(plan.validate()))
    assert back.visit_session.tolist() == [0, 1] and back.pen_swaps == 1
    one = S.session_plan(back, 1).validate()
    assert len(one.base_pose) == 1 and np.allclose(one.base_pose[0], back.base_pose[1])
    assert len(one.sequence) == 2 and set(one.sequence[:, 0]) == {0}
    assert np.all(one.point_base[back.point_base == 0] == -1)
    with pytest.raises(UsageError, match="session"):
        S.session_plan(back, 2)
