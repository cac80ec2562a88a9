"""Pen-down runs checked as continuous motions (plan.motion_check, issue 13).

Truths: joint steps computed by hand, the exact IK and FK (``robot.ik``), pybullet's closest
points between the robot and a wall placed at a known distance.
"""

from __future__ import annotations

import math

import numpy as np

from ssk_cli.plan import motion_check as M
from ssk_cli.robot import ik, model
from tests.unit.test_cover import make_poses, make_wall, polyline

LIMITS = np.asarray(model.JOINT_VELOCITY_LIMITS, float)


def test_joint_steps_flag_branch_jumps_and_speeding():
    n = 11
    positions = np.column_stack([np.linspace(0, 0.05, n), np.zeros(n), np.ones(n)])   # 5 mm apart
    q = np.zeros((n, 7))
    q[:, 0] = np.linspace(0, 0.02, n)                       # 2 mrad per 5 mm: 0.02 rad/s at 0.05 m/s
    assert M.joint_steps(q, positions, 0.05, LIMITS).all()
    q[6:, 3] += 0.5                                         # an elbow flip between poses 5 and 6
    ok = M.joint_steps(q, positions, 0.05, LIMITS)
    assert ok.tolist() == [True] * 5 + [False] + [True] * 4
    q = np.zeros((n, 7))
    q[:, 1] = np.arange(n) * 0.2                            # 0.2 rad per 0.1 s = 2 rad/s > 1.71 rad/s of J2
    assert not M.joint_steps(q, positions, 0.05, LIMITS).any()
    assert M.joint_steps(q, positions, 0.005, LIMITS).all()  # at a tenth of the speed: within limits


def _stroke():
    wall = make_wall("plane", length=2.0, height=2.0)
    poses = make_poses(wall, [polyline([(0.7, 1.0), (1.3, 1.05)])])
    base = np.array([1.0, -0.75, math.pi / 2])
    res = ik.solve_pen_poses(base, poses.position, -poses.normal, seed=0)
    assert res.ok.all()
    return poses, base, res.q


def test_a_branch_jump_is_repaired_by_re_solving_from_the_previous_pose():
    poses, base, q = _stroke()
    n = len(q)
    k = n // 2
    # the second half from another IK branch: the arm mirrored through J1 + pi... found by IK
    # from a far posture, then the run checked
    far = ik.solve_pen_poses(base, poses.position[k:], -poses.normal[k:], q_start=[2.0, -1.0, 2.0, 1.5, -2.0, 1.0, 0.0],
                             seed=5)
    assert far.ok.all()
    q_bad = np.vstack([q[:k], far.q])
    assert not M.joint_steps(q_bad, poses.position, 0.05, LIMITS).all()
    q_of = {(0, i): q_bad[i] for i in range(n)}
    pieces, report = M.check_runs(np.array([[0, 0, n - 1]]), poses, base[None], q_of, ik.solve_pen_poses,
                                  speed=0.05, velocity_limits=LIMITS)
    assert report.splits == 0 and report.repaired > 0 and pieces.tolist() == [[0, 0, n - 1]]
    q_new = np.array([q_of[(0, i)] for i in range(n)])
    assert M.joint_steps(q_new, poses.position, 0.05, LIMITS).all()
    tip, axis = ik.forward_kinematics(q_new, base)
    assert np.allclose(tip, poses.position, atol=2e-3)


def test_a_jump_that_cannot_be_repaired_splits_the_run_sharing_the_pose():
    poses, base, q = _stroke()
    n = len(q)
    q = q.copy()
    q[20:, 6] += 1.0                                        # the last joint flips a radian after pose 19

    def no_solution(base_, positions, axes, **_):
        return ik.IKResult(ok=np.zeros(len(positions), bool), q=np.zeros((len(positions), 7)),
                           position_error=np.full(len(positions), 1.0), axis_error=np.ones(len(positions)))

    q_of = {(0, i): q[i] for i in range(n)}
    pieces, report = M.check_runs(np.array([[0, 0, n - 1]]), poses, base[None], q_of, no_solution,
                                  speed=0.05, velocity_limits=LIMITS)
    assert report.splits == 1 and report.seams == [19]
    assert pieces.tolist() == [[0, 0, 19], [0, 19, n - 1]]   # the step 19 -> 20 is drawn by the second run


def test_wall_probe_sees_the_arm_through_a_near_wall_only():
    from ssk_cli import artifacts as A

    # a vertical wall x = 0.55 m in front of a base at the origin facing +x, 3 m wide, 2.5 m tall
    v = np.array([[0.55, -1.5, 0.0], [0.55, 1.5, 0.0], [0.55, 1.5, 2.5], [0.55, -1.5, 2.5]])
    f = np.array([[0, 1, 2], [0, 2, 3]])
    wall = A.Surface(vertices=v, faces=f, vertex_normals=np.tile([-1.0, 0, 0], (4, 1)), area=7.5)
    probe = M.WallProbe(wall)
    try:
        probe.set_base((0.0, 0.0, 0.0))
        rest = model.REST_POSTURE                      # pen tip at about (0.80, 0, 1.00): through the wall
        tucked = np.array([0.0, -0.6, 0.0, -2.05, 0.0, 0.1, 0.0])
        assert probe.touching(np.vstack([rest, tucked])).tolist() == [True, False]
        probe.set_base((-2.0, 0.0, 0.0))               # the wall 2.55 m away
        assert not probe.touching(rest[None]).any()
    finally:
        probe.close()
