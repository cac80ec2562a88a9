"""Plans with a margin for model error (plan/margin.py), against the iiwa's analytic reach: the
wrist centre (flange 0.126 m + pen 0.12 m behind the tip) must lie between 0.4 m (elbow at its
120° limit) and 0.8 m (arm stretched) from the shoulder, 1.0 m above the floor on the default riser."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli.errors import ReachError
from ssk_cli.plan import margin as MG
from ssk_cli.plan import motion as M
from ssk_cli.robot import ik
from ssk_cli.sim import experiments as E

WRIST_BACK = 0.126 + 0.12     # tip to wrist centre along the pen, m
SHOULDER_Z = 1.0
FORWARD = np.array([[1.0, 0.0, 0.0]])   # pen axis: horizontal, forward (wall normal −x)


def tip_at(wrist_distance: float) -> np.ndarray:
    """A pen tip in front of a base at the origin whose wrist lies ``wrist_distance`` m from the shoulder."""
    return np.array([[wrist_distance + WRIST_BACK, 0.0, SHOULDER_Z]])


def test_a_pose_near_full_stretch_holds_only_the_margin_left_to_it():
    p = tip_at(0.7725)            # 27.5 mm short of full stretch
    solve = ik.solve_pen_poses
    assert solve((0, 0, 0), p, FORWARD).ok.all()
    assert not MG.margin_solver(solve, 0.05)((0, 0, 0), p, FORWARD).ok.any()   # a wall 5 cm further: 0.8225 m
    assert MG.margin_solver(solve, 0.025)((0, 0, 0), p, FORWARD).ok.all()
    assert MG.largest_margin(solve, (0, 0, 0), p, FORWARD, 0.05) == pytest.approx(0.025)
    assert MG.margin_solver(solve, 0.0) is solve


def test_the_hop_point_in_front_is_checked_too():
    p = tip_at(0.45)              # 5 cm outside the inner limit: a 7 cm hop puts the wrist at 0.38 m
    solve = ik.solve_pen_poses
    assert solve((0, 0, 0), p, FORWARD).ok.all()
    assert not MG.margin_solver(solve, 0.0, 0.07)((0, 0, 0), p, FORWARD).ok.any()
    assert MG.margin_solver(solve, 0.0, 0.04)((0, 0, 0), p, FORWARD).ok.all()


def test_refusal_names_the_poses_and_the_margin_that_can_be_met():
    p = np.vstack([tip_at(0.6), tip_at(0.7725), tip_at(0.7725)])
    err = MG.pose_refusal(ik.solve_pen_poses, np.zeros((1, 3)), np.zeros(3, int), p, -np.tile(FORWARD, (3, 1)),
                          np.array([1, 2]), 0.05)
    assert isinstance(err, ReachError)
    text = str(err)
    assert "±0.050 m" in text and "poses 1, 2" in text and "--model-error 0.025" in text


def _plan_at(wrist_distance: float, lift: float):
    """One 10 cm vertical line at shoulder height, 0.75 m in front of... a base standing so that
    the line's wrist distance is ``wrist_distance``."""
    wall = E.grid_surface(1.0, 1.0, cells=10)
    plan = E.single_base_plan(E.poses_on(wall, E.line_strokes([((0.0, -0.05), (0.0, 0.05))])),
                              base_pose=(0.0, -(wrist_distance + WRIST_BACK), math.pi / 2))
    plan.pen_lift = lift
    return plan


def test_check_hops_refuses_a_lift_the_arm_cannot_back_off_to():
    solve = ik.solve_pen_poses
    plan = _plan_at(0.45, 0.07)
    m = M.Motion().with_plan(plan)
    with pytest.raises(ReachError, match=r"sequence rows 0\b") as info:
        MG.check_hops(plan, m, solve, 0.05)
    text = str(info.value)
    lift = float(text.split("a pen lift of ")[1].split(" m")[0])
    # the line spans ±5 cm in height: its ends' wrists are farther out, so ~4.5..5.5 cm of lift fits
    assert 0.04 <= lift <= 0.055
    MG.check_hops(plan, M.Motion(pen_lift=0.03), solve, 0.01)   # a 3 cm hop fits: no error


def test_travel_heights_back_off_as_far_as_the_arm_reaches():
    plan = _plan_at(0.47, 0.02)
    m = M.Motion().with_plan(plan)
    h = MG.travel_heights(plan, m, ik.solve_pen_poses)
    # inner limit 0.4 m: the wrists of the line's ends lie sqrt(0.47² + 0.05²) from the shoulder
    room = math.sqrt(0.47 ** 2 + 0.05 ** 2) - 0.4
    assert h[0] <= max(room, m.pen_lift) + 1e-9 and h[0] >= min(m.hop_out, room) - 0.011


def per_pose_margins(solve, bases: np.ndarray, positions: np.ndarray, normals: np.ndarray, bad: np.ndarray,
                    margin: float, floor: float, lift: float, *, step: float = MG.MARGIN_STEP, nearest: int = 3,
                    **options) -> np.ndarray:
    """(len(bad),) m: for each pose ``bad`` the largest margin in ``floor`` .. ``margin`` (``margin``
    itself, a multiple of ``step`` below it, or ``floor``) at which some base of ``bases``
    (J, 3|4) — its ``nearest`` in the floor plane — reaches it by :func:`margin.margin_solver` with the
    hop ``lift`` m in front; -1 where none reaches it even at ``floor``. The plain per-pose,
    per-base search: the second method cover's :func:`margin.best_margins` is checked against
    (tests/unit/test_margin_best.py)."""
    bad = np.asarray(bad, dtype=np.int64)
    best = np.full(len(bad), -1.0)
    levels = [float(margin)] + [float(v) for v in np.arange(np.floor((margin - 1e-9) / step) * step, floor - 1e-9,
                                                             -step)]
    if not levels or levels[-1] > floor + 1e-12:
        levels.append(float(floor))
    P, X = positions[bad], -normals[bad]
    d = np.linalg.norm(P[:, None, :2] - np.asarray(bases)[None, :, :2], axis=2)        # (B, J)
    near = np.argsort(d, axis=1)[:, :max(1, int(nearest))]
    for b in np.unique(near):
        mine = np.flatnonzero((near == b).any(axis=1))
        for m in levels:
            todo = mine[best[mine] < m - 1e-12]
            if not todo.size:
                break
            ok = np.asarray(MG.margin_solver(solve, m, lift)(bases[b], P[todo], X[todo], **options).ok, dtype=bool)
            best[todo[ok]] = np.maximum(best[todo[ok]], m)
    return best


def test_the_per_pose_search_finds_what_each_pose_holds():
    """Each pose gets the largest margin some base allows (the analytic stretch: 27.5 mm and
    12.5 mm short of it hold 25 and 10 mm), -1 below the floor; a second base that holds more wins."""
    p = np.vstack([tip_at(0.7725), tip_at(0.7875), tip_at(0.7975)])
    normals = -np.tile(FORWARD, (3, 1))
    bases = np.zeros((1, 3))
    held = per_pose_margins(ik.solve_pen_poses, bases, p, normals, np.arange(3), 0.05, 0.01, 0.0)
    assert held == pytest.approx([0.025, 0.01, -1.0])
    # a base 3 cm closer holds 3 cm more for every pose (capped at the asked margin)
    closer = np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]])
    held = per_pose_margins(ik.solve_pen_poses, closer, p, normals, np.arange(3), 0.05, 0.01, 0.0)
    assert held == pytest.approx([0.05, 0.04, 0.03])


def test_pose_margins_look_up_by_position():
    p = np.vstack([tip_at(0.5), tip_at(0.6), tip_at(0.7)])
    m = MG.PoseMargins(0.05, p[1:2], np.array([0.03]))
    assert list(m(p)) == [0.05, 0.03, 0.05]
    # the wrapped solver checks each target at its own margin: 0.7725 holds 0.025 only
    q = tip_at(0.7725)
    solve = MG.margin_solver(ik.solve_pen_poses, MG.PoseMargins(0.05, q, np.array([0.025])))
    assert solve((0, 0, 0), q, FORWARD).ok.all()
    assert not MG.margin_solver(ik.solve_pen_poses, MG.PoseMargins(0.05))((0, 0, 0), q, FORWARD).ok.any()
