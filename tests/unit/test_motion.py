"""The motion model (plan/motion.py): its durations against the trajectories simulate executes,
analytic timelines of hand-made plans, and a real pybullet run against the estimate."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import UsageError
from ssk_cli.plan import motion as M
from ssk_cli.robot import model
from ssk_cli.sim import experiments as E
from ssk_cli.sim.execution import _min_jerk, _segment


def _peak_rates(x: np.ndarray, dt: float):
    """Peak speed and acceleration (finite differences) of samples x (n, d) taken dt apart,
    starting at rest at x[0] - (the profile's first sample is one step in)."""
    x = np.vstack([np.zeros((1, x.shape[1])), x])
    v = np.diff(x, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    return np.linalg.norm(v, axis=1).max(), np.linalg.norm(a, axis=1).max()


def test_min_jerk_time_peaks_at_the_speed_and_acceleration_limits():
    dt = 1e-4
    for d, v, acc in ((0.5, 0.3, 0.5), (0.05, 0.3, 0.5), (2.0, 0.3, None)):
        t = float(M.min_jerk_time(d, v, peak_accel=acc))
        x, _ = _segment(np.zeros(1), np.array([d]), t, dt)   # what simulate executes for that duration
        peak_v, peak_a = _peak_rates(x, dt)
        assert peak_v <= v * 1.001
        if acc is not None:
            assert peak_a <= acc * 1.01
        # the binding limit is met, not just respected
        assert max(peak_v / v, peak_a / acc if acc else 0) == pytest.approx(1.0, rel=0.01)
    assert float(M.min_jerk_time(0.0, 1.0, minimum=0.4)) == 0.4


def test_joint_moves_peak_at_the_fraction_of_the_slowest_joints_limit():
    m = M.Motion()
    q0 = np.zeros(7)
    q1 = np.array([0.3, -1.2, 0.1, 0.9, 2.0, 0.0, -0.4])
    t = M.joint_move_time(q0, q1, m)
    n = int(round(t / 1e-3))
    s, ds = _min_jerk(n)
    qdot = np.abs(np.outer(ds / t, q1 - q0))                 # joint speeds along the executed profile
    share = qdot.max(axis=0) / np.asarray(model.JOINT_VELOCITY_LIMITS)
    assert share.max() == pytest.approx(0.2, rel=1e-3)       # the paper's 20 %, on the binding joint
    assert np.argmax(share) == 4                             # joint 5: 2.0 rad at 140 deg/s (vs 1.2 at 98)
    assert M.joint_move_time(q0, q0, m) == m.joint_min_time


def test_base_legs_and_yaw_take_the_short_way_round():
    m = M.Motion(base_speed=0.3, base_yaw_speed=0.3, base_accel=0.5)
    way = np.array([[0.0, 0.0, 3.0], [3.0, 4.0, 3.0], [3.0, 4.0, -3.0]])
    legs = M.base_leg_times(way, m)
    assert legs[0] == pytest.approx(1.875 * 5.0 / 0.3)
    # +3 rad -> -3 rad is a 0.283 rad turn through ±pi, not 6 rad
    assert legs[1] == pytest.approx(max(0.5, 1.875 * (2 * math.pi - 6.0) / 0.3))


def _line_plan(lines, base=(0.0, -0.75, np.pi / 2)):
    wall = E.grid_surface(1.0, 1.0, cells=10)
    return E.single_base_plan(E.poses_on(wall, E.line_strokes(lines)), base_pose=base)


def _two_visits(lines):
    """A plan of ``lines`` whose last run is drawn from a second base pose 0.6 m to the right."""
    plan = _line_plan(lines)
    two = A.Plan(base_pose=np.array([[0.0, -0.75, np.pi / 2], [0.6, -0.8, np.pi / 2]]),
                 point_base=plan.point_base, sequence=plan.sequence.copy(), poses=plan.poses, reach=plan.reach,
                 pen_down_length=plan.pen_down_length)
    two.sequence[-1, 0] = 1
    return two


def test_timeline_of_a_one_base_plan_is_the_sum_of_its_parts():
    lines = [((-0.1, 0.0), (0.1, 0.0)), ((0.1, 0.05), (-0.1, 0.05)), ((0.0, -0.1), (0.0, 0.1))]
    plan = _line_plan(lines)
    m = M.Motion(draw_speed=0.04)
    q = {(0, 0): model.REST_POSTURE + 0.1, (2, 1): model.REST_POSTURE}
    tl = M.plan_timeline(plan, m, q)
    parts = tl.by_kind()
    # lines drawn on a plane, each run's speed ramped from and to rest (draw_ramp / 2 s more per ramp)
    assert parts["draw"] == pytest.approx(3 * (0.2 / 0.04 + m.ramp_time), rel=1e-6)
    tuck = np.asarray(m.with_plan(plan).tuck)                                     # the cell's tuck posture
    assert parts["move"] == pytest.approx(M.joint_move_time(tuck, q[(0, 0)], m) + m.settle_time + m.move_in_time)
    assert parts["tuck"] == parts["drive"] == parts["pen_change"] == 0.0          # one visit
    # travel between runs at hop_out off the plane: from the end of one line to the start of the next
    hop = np.array([0.0, -m.hop_out, 0.0])
    ends = [(0.1, 0.0), (-0.1, 0.05)]
    starts = [(0.1, 0.05), (0.0, -0.1)]
    expect = sum(max(m.travel_min_time, 1.875 * math.dist(a, b) / m.travel_speed) for a, b in zip(ends, starts))
    assert parts["travel"] == pytest.approx(expect, rel=1e-3)
    fixed = M.run_phase_times(m)
    assert parts["approach"] == pytest.approx(3 * fixed["approach"])
    assert tl.total == pytest.approx(sum(parts[k] for k in M.KINDS))
    assert np.allclose(np.diff(tl.start), tl.duration[:-1])                        # contiguous
    assert hop[1] < 0  # the pen hops toward the robot (the plane's normal is -y)


def test_visits_drive_tuck_and_pen_changes():
    two = _two_visits([((-0.1, 0.0), (0.1, 0.0)), ((-0.1, 0.05), (0.1, 0.05)), ((-0.1, 0.1), (0.1, 0.1))])
    m = M.Motion()
    tl = M.plan_timeline(two, m)
    parts = tl.by_kind()
    leg = float(M.base_leg_times(two.base_pose, m)[0])
    assert parts["drive"] == pytest.approx(leg + m.base_settle_time)
    assert leg == pytest.approx(max(1.875 * math.hypot(0.6, 0.05) / 0.3, math.sqrt(5.7735 * math.hypot(0.6, 0.05) / 0.5)))
    assert tl.kind.count("tuck") == 1 and tl.kind.count("move") == 2
    assert parts["pen_change"] == 0.0
    # a layer per run: a pen change inside visit 0 (tuck, change, move) and one before the drive
    two.run_layer = np.array([0, 1, 2])
    tl2 = M.plan_timeline(two, m)
    assert tl2.kind.count("pen_change") == 2
    assert tl2.total == pytest.approx(tl.total + 2 * m.pen_change_time + (tl2.by_kind()["tuck"] - parts["tuck"])
                                      + (tl2.by_kind()["move"] - parts["move"]) - tl.by_kind()["travel"])
    # resuming at row 2 starts tucked at visit 1: no drive, no change, one move
    tl3 = M.plan_timeline(two, m, first_run=2)
    assert tl3.kind[0] == "move" and set(tl3.run) == {2}
    with pytest.raises(UsageError, match="`from_run` 3"):
        M.plan_timeline(two, m, first_run=3)


def test_lift_moves_between_visits_are_timed_at_the_lifts_speed():
    two = _two_visits([((-0.1, 0.0), (0.1, 0.0)), ((-0.1, 0.05), (0.1, 0.05))])
    m = M.Motion()
    flat = M.plan_timeline(two, m)
    assert flat.by_kind()["lift_axis"] == 0.0
    two.base_lift, two.lift_max = np.array([0.2, 0.9]), 1.0
    lifted = M.plan_timeline(two, m)
    # 0.7 m min-jerk at the lift's rated speed (robot/model.py), then its settle time
    expect = 1.875 * 0.7 / model.LIFT_VELOCITY + m.lift_axis_settle_time
    assert lifted.by_kind()["lift_axis"] == pytest.approx(expect)
    assert lifted.total == pytest.approx(flat.total + expect)
    assert list(M.visit_pose(two, 1)) == pytest.approx([0.6, -0.8, np.pi / 2, 0.9])


def test_with_plan_takes_the_plans_lift_and_speed():
    plan = _line_plan([((-0.1, 0.0), (0.1, 0.0))])
    m = M.Motion().for_robot()                     # the built-in cell's speeds and postures
    assert m.with_plan(plan) == m                  # a plan from before: nothing set
    plan.pen_lift, plan.draw_speed = 0.07, 0.03
    assert m.with_plan(plan).pen_lift == 0.07 and m.with_plan(plan).draw_speed == 0.03
    assert m.with_plan(plan).hop_out == M.TRAVEL_HEIGHT
    assert replace(m, pen_lift=0.1).hop_out == 0.1
    with pytest.raises(UsageError, match="draw_speed"):
        M.check_motion(replace(m, draw_speed=0.0))


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_estimate_matches_the_pybullet_run():
    """The estimate and simulate's executed time agree within 10 % (the dwell is the only
    phase simulate lets the contact decide)."""
    from ssk_cli.sim.run import simulate

    plan = _line_plan([((-0.03, 0.013), (0.02, 0.013)), ((0.037, -0.03), (0.037, 0.02))])
    plan.pen_lift = 0.04
    run = simulate(plan, speed=0.05)
    m = replace(M.Motion().with_plan(plan), draw_speed=0.05)
    tl = M.plan_timeline(plan, m, M.travel_configs(plan, m))
    assert run.sim_time == pytest.approx(tl.total, rel=0.1)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_a_pen_change_in_the_pybullet_run_takes_the_estimates_time():
    """Two runs of different layers at one base: simulate tucks, waits the pen-change time and
    moves out again, and its executed time still agrees with the estimate within 10 %; the
    change adds at least the pen-change time to the one-colour run."""
    from ssk_cli.sim.run import simulate

    lines = [((-0.03, 0.013), (0.02, 0.013)), ((0.037, -0.03), (0.037, 0.02))]
    same = _line_plan(lines)
    two = _line_plan(lines)
    two.run_layer, two.pen_change_time = np.array([0, 1]), 30.0
    runs = {name: simulate(p, speed=0.05) for name, p in (("same", same), ("two", two))}
    m = replace(M.Motion().with_plan(two), draw_speed=0.05)
    tl = M.plan_timeline(two, m, M.travel_configs(two, m))
    assert tl.by_kind()["pen_change"] == 30.0
    assert runs["two"].sim_time == pytest.approx(tl.total, rel=0.1)
    assert runs["two"].sim_time - runs["same"].sim_time > 30.0
    assert runs["two"].contact_ratio > 0.9
