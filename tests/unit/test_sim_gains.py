"""The simulation's cell-derived quantities: the touchdown speed bound and the tucked pen's clearance."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli.sim.execution import creep_speed_bound, tuck_clearance


def _impact_peak(v: float, k: float, m: float) -> float:
    """Peak spring force (N) of a mass m kg meeting a spring k N/m at v m/s, integrated numerically."""
    from scipy.integrate import solve_ivp

    def rhs(_, y):
        return [y[1], -k * max(y[0], 0.0) / m]

    period = 2 * np.pi * np.sqrt(m / k)
    sol = solve_ivp(rhs, (0, period), [0.0, v], max_step=period / 2000, rtol=1e-9, atol=1e-12)
    return float(k * sol.y[0].max())


@pytest.mark.parametrize("m", [1.6, 3.1, 4.7, 20.0])
def test_creep_speed_bound_meets_the_force_at_impact(m):
    k, force = 2.0e3, 2.5
    v = creep_speed_bound(force, k, m)
    assert _impact_peak(v, k, m) == pytest.approx(force, rel=1e-3)
    assert _impact_peak(1.2 * v, k, m) > 1.19 * force            # faster overshoots it
    assert creep_speed_bound(force, k, 0.0) == float("inf")


def test_creep_speed_bound_leaves_the_shipped_arms_at_the_motion_models_creep():
    """Measured inertias along the pen at touchdown (built-in 3.1 kg, Panda 4.7, xArm 6 1.6): all
    may creep at the motion model's 2 cm/s, so the built-in robot's run is unchanged."""
    from ssk_cli.plan.motion import Motion
    from ssk_cli.sim.world import PEN_CONTACT_STIFFNESS

    for m in (3.1, 4.7, 1.6):
        assert creep_speed_bound(2.5, PEN_CONTACT_STIFFNESS, m) > Motion().creep_speed
    assert creep_speed_bound(2.5, PEN_CONTACT_STIFFNESS, 15.0) < Motion().creep_speed   # a heavy arm is slowed


def test_tuck_clearance_against_pybullet_forward_kinematics():
    """The built-in robot's tucked pen before a plane at y = 0: the distance tuck_clearance finds
    (numpy FK of the chain) equals the tip's y in pybullet with the arm tucked."""
    import pybullet as p

    from ssk_cli.sim import experiments as E
    from ssk_cli.sim.world import create_world, reset_state

    wall = E.grid_surface(2.0, 2.0, centre=(0.0, 0.0, 1.0), cells=4)
    poses = E.poses_on(wall, E.line_strokes([((-0.02, 0.0), (0.02, 0.0))]))
    plan = E.single_base_plan(poses, base_pose=(0.1, -0.7, np.pi / 2 + 0.2))
    d, j = tuck_clearance(plan, wall.vertices, wall.faces, wall.vertex_normals)
    w = create_world(wall.vertices, wall.faces, wall.vertex_normals)
    try:
        reset_state(w, plan.base_pose[0], w.tuck)
        tip = p.getLinkState(w.body, w.tip, computeForwardKinematics=1, physicsClientId=w.client)[4]
    finally:
        w.close()
    assert j == 0 and d == pytest.approx(-tip[1], abs=1e-6)
    assert d > 0.2                                              # the built-in tuck keeps well clear
