"""Pen-down runs checked as continuous motions (plan.motion_check, issue 13).

Truths: joint steps computed by hand, the exact IK and FK (``robot.ik``), pybullet's closest
points between the robot and a wall placed at a known distance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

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


def _stroke(points=((0.7, 1.0), (1.3, 1.05))):
    wall = make_wall("plane", length=2.0, height=2.0)
    poses = make_poses(wall, [polyline(points)])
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


def _shelf_wall(poses, height: float, depth: float = 0.55):
    """The poses' plane wall (y = 0, facing −y) with a shelf under which the arm draws: a
    horizontal plate at ``height`` m from the wall out to y = −``depth``, facing down."""
    from dataclasses import replace

    from ssk_cli import artifacts as A

    wall = poses.surface
    k = len(wall.vertices)
    shelf = np.array([[0.3, 0.0, height], [1.7, 0.0, height], [1.7, -depth, height], [0.3, -depth, height]])
    surface = A.UV(vertices=np.vstack([wall.vertices, shelf]),
                   faces=np.vstack([wall.faces, k + np.array([[0, 1, 2], [0, 2, 3]])]),
                   vertex_normals=np.vstack([wall.vertex_normals, np.tile([0.0, 0.0, -1.0], (4, 1))]),
                   area=wall.area + 1.4 * depth, uv=np.vstack([wall.uv, np.zeros((4, 2))]),
                   face_conformal=np.r_[wall.face_conformal, 1.0, 1.0],
                   face_area_ratio=np.r_[wall.face_area_ratio, 1.0, 1.0])
    return replace(poses, surface=surface), shelf


def _solid_contacts(base, q_rows, shelf_height: float, depth: float) -> np.ndarray:
    """Independent truth: pybullet's closest points between the robot and two SOLID boxes, the
    wall slab behind y = 0 and the shelf slab above ``shelf_height`` (2 cm thick), every link but
    the pen's; (L,) bool contact (distance <= 0) per posture."""
    from ssk_cli.robot.bullet import import_pybullet

    p = import_pybullet()
    c = p.connect(p.DIRECT)
    try:
        robot = model.load_robot(c)
        model.set_base(robot, c, base)
        boxes = []
        for half, centre in (((1.5, 0.01, 1.5), (1.0, 0.01, 1.5)), ((0.7, depth / 2, 0.01), (1.0, -depth / 2, shelf_height + 0.01))):
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            boxes.append(p.createMultiBody(0, shape, basePosition=centre, physicsClientId=c))
        pen = {j for j in range(p.getNumJoints(robot.body, physicsClientId=c))
               if p.getJointInfo(robot.body, j, physicsClientId=c)[12].decode() in M.PEN_LINKS}
        out = []
        for q in q_rows:
            for j, v in zip(robot.arm_joints, q):
                p.resetJointState(robot.body, j, float(v), physicsClientId=c)
            hits = [h for b in boxes for h in p.getClosestPoints(robot.body, b, 0.0, physicsClientId=c)
                    if h[3] not in pen and h[8] <= 0.0]
            out.append(bool(hits))
        return np.array(out)
    finally:
        p.disconnect(c)


def test_a_run_whose_elbow_meets_a_shelf_is_split_and_drawn_without_contact():
    poses, base, q = _stroke()
    height, depth = 1.25, 0.55
    poses, _ = _shelf_wall(poses, height, depth)
    n = len(q)
    assert _solid_contacts(base, q, height, depth).any()          # the first IK posture hits the shelf
    q_of = {(0, i): q[i] for i in range(n)}
    probe = M.WallProbe(poses.surface, near=poses.position)
    try:
        pieces, report = M.check_runs(np.array([[0, 0, n - 1]]), poses, base[None], q_of, ik.solve_pen_poses,
                                      speed=0.05, velocity_limits=LIMITS, probe=probe)
    finally:
        probe.close()
    assert report.collisions and report.reposed == len(report.collisions)
    covered = np.zeros(n, bool)
    for k, (b, f, l) in enumerate(pieces):
        rows = np.array([q_of[(int(b), i)] for i in range(f, l + 1)])
        assert not _solid_contacts(base, rows, height, depth).any()
        tip, _ = ik.forward_kinematics(rows, base)
        assert np.allclose(tip, poses.position[f:l + 1], atol=2e-3)
        # a run starting at a seam shares its first pose with the run before (the pen lifts and
        # the arm changes posture there): its motion starts at the second pose
        skip = int(k > 0 and f == pieces[k - 1][2])
        assert M.joint_steps(rows[skip:], poses.position[f + skip:l + 1], 0.05, LIMITS).all()
        covered[f:l + 1] = True
    assert covered.all()
    assert report.splits == len(pieces) - 1 == len(report.seams)


def test_a_run_no_posture_draws_without_touching_is_refused_naming_it():
    from ssk_cli.errors import ReachError

    # 2 cm of the stroke (6 poses, the part at x = 0.98..1.00 m): each pose is refused on its
    # own (every posture tried touches), so the refusal is the same as for the whole 60 cm
    # stroke, which took a minute (121 poses, 22 postures tried at each)
    poses, base, q = _stroke(((0.98, 1.024), (1.0, 1.025)))
    poses, _ = _shelf_wall(poses, 1.06, 0.55)                       # just above the pen: the wrist must pass it
    n = len(q)
    q_of = {(0, i): q[i] for i in range(n)}
    probe = M.WallProbe(poses.surface, near=poses.position)
    try:
        with pytest.raises(ReachError, match=r"run 0 \(poses 0\.\.\d+, base pose 0\).*touches the wall"):
            M.check_runs(np.array([[0, 0, n - 1]]), poses, base[None], q_of, ik.solve_pen_poses, speed=0.05,
                         velocity_limits=LIMITS, probe=probe)
    finally:
        probe.close()
