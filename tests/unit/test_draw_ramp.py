"""The pen-down speed ramp (plan.motion.ramp_warp, sim.posture.arc_schedule): a run starts and
ends at rest, its speed rising and falling smoothly over ``draw_ramp`` s, and the motion model's
time of the run (draw_time, the exports' clock) is the time the simulation's schedule takes.
Checked against the ramp's closed form (a smoothstep speed: distance v T / 2 per ramp, peak
acceleration 1.5 v / T) by finite differences of the schedules."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli.errors import UsageError
from ssk_cli.plan import motion as M
from ssk_cli.sim.posture import arc_schedule

DT = 1e-3


def _speeds(s: np.ndarray, dt: float = DT) -> np.ndarray:
    return np.diff(np.r_[0.0, s]) / dt


@pytest.mark.parametrize("length", [0.1, 0.004])
def test_a_run_starts_and_ends_at_rest_and_takes_the_models_time(length):
    """A 10 cm run (longer than its ramps) and a 4 mm one (shorter: it peaks below the speed)."""
    v, ramp = 0.05, M.Motion().ramp_time
    s = arc_schedule(length, np.array([0.0, length]), np.array([v, v]), DT, ramp)
    m = M.Motion(draw_speed=v)
    positions = np.c_[np.linspace(0.0, length, 7), np.zeros((7, 2))]
    assert len(s) * DT == pytest.approx(M.draw_time(positions, m), abs=DT)       # the step count is the model's
    t0 = length / v
    assert M.draw_time(positions, m) == pytest.approx(max(t0 + ramp, 2 * ramp), rel=1e-12)
    assert s[-1] == pytest.approx(length, abs=1e-9) and np.all(np.diff(s) >= 0)
    speed = _speeds(s)
    peak = v * min(1.0, t0 / ramp)
    assert speed[0] < 1e-3 * v and speed[-1] < 1e-3 * v + 1e-9        # from rest, to rest
    assert speed.max() == pytest.approx(peak, rel=2e-3)
    accel = np.diff(speed) / DT
    assert np.abs(accel).max() == pytest.approx(1.5 * peak / ramp, rel=0.02)   # smoothstep: 1.5 v / T
    # the first ramp covers v_peak T / 2 of the path in its T seconds
    assert s[int(round(ramp / DT)) - 1] == pytest.approx(peak * ramp / 2, abs=peak * DT)


def test_no_ramp_is_the_schedule_of_before():
    v, length = 0.05, 0.03
    s = arc_schedule(length, np.array([0.0, length]), np.array([v, v]), DT, 0.0)
    assert np.allclose(s, np.minimum(np.arange(1, len(s) + 1) * v * DT, length), atol=1e-9)
    assert M.ramped_time(3.0, 0.0) == 3.0 and M.ramped_time(0.0, 0.25) == 0.0


def test_a_slowed_stretch_keeps_its_speed_and_the_ramp_its_shape():
    """Where the joints slow the pen (speed_profile), the ramped schedule passes it at the same
    speed: the ramp only warps the clock at the ends."""
    nodes = np.array([0.0, 0.04, 0.05, 0.06, 0.1])
    speeds = np.array([0.05, 0.05, 0.02, 0.05, 0.05])
    ramp = 0.25
    plain = arc_schedule(0.1, nodes, speeds, DT)
    ramped = arc_schedule(0.1, nodes, speeds, DT, ramp)
    assert len(ramped) == pytest.approx(len(plain) + ramp / DT, abs=1)
    at = lambda s, x: _speeds(s)[np.searchsorted(s, x)]                      # noqa: E731
    for x in (0.03, 0.05, 0.07):
        assert at(ramped, x) == pytest.approx(at(plain, x), rel=0.02)


def test_the_exports_clock_inverts_the_simulations():
    for t0, ramp in ((4.0, 0.25), (0.1, 0.25), (0.25, 0.25)):
        tau = np.linspace(0.0, M.ramped_time(t0, ramp), 20001)
        phi = M.ramp_warp(tau, t0, ramp)
        assert phi[0] == 0.0 and phi[-1] == pytest.approx(t0, abs=1e-12)
        assert np.abs(M.ramped_clock(phi, t0, ramp) - tau).max() < 1e-6
    m = M.Motion(draw_speed=0.05)
    arc = np.linspace(0.0, 0.2, 41)
    clock = M.draw_clock(arc, m)
    assert clock[0] == 0.0 and clock[-1] == pytest.approx(0.2 / 0.05 + m.ramp_time, abs=1e-6)
    middle = (arc > 0.05 * m.ramp_time) & (arc < 0.2 - 0.05 * m.ramp_time)
    assert np.allclose(np.diff(clock)[middle[1:] & middle[:-1]], 0.005 / 0.05, atol=1e-9)


def test_a_faster_drawing_speed_ramps_longer_to_keep_its_acceleration():
    """The ramp lasts draw_ramp, or longer where the speed would accelerate faster than
    draw_ramp_accel: 1.5 v / T <= 0.3 m/s² (8 cm/s: 0.4 s)."""
    slow, fast = M.Motion(draw_speed=0.05), M.Motion(draw_speed=0.08)
    assert slow.ramp_time == pytest.approx(slow.draw_ramp) and fast.ramp_time == pytest.approx(0.4)
    for m in (slow, fast, M.Motion(draw_speed=0.02)):
        s = arc_schedule(0.1, np.array([0.0, 0.1]), np.full(2, m.draw_speed), DT, m.ramp_time)
        accel = np.abs(np.diff(_speeds(s))) / DT
        assert accel.max() <= 1.02 * m.draw_ramp_accel
        assert len(s) * DT == pytest.approx(0.1 / m.draw_speed + m.ramp_time, abs=1.5 * DT)   # ceil(T / dt) steps
    with pytest.raises(UsageError, match="draw_ramp_accel"):
        M.check_motion(M.Motion(draw_ramp_accel=0.0))
