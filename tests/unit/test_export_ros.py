"""The ROS 2 bag export, read back with rosbags' own reader and checked against the plan: topics
and types as SPEC names them, the URDF's joint names, joint values that put the pen on every
planned pose (forward kinematics), timing from the motion model."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ssk_cli.plan import motion as M
from ssk_cli.cli.exporters import export
from ssk_cli.robot import ik, model
from ssk_cli.sim import experiments as E

pytest.importorskip("rosbags", reason="rosbags (a dependency) reads the ROS 2 bags these tests check")


def two_visit_plan():
    """Three horizontal 10 cm lines on a plane 0.75 m in front of the base, the last drawn from
    a second base pose 0.3 m to the right, in a second colour."""
    wall = E.grid_surface(1.6, 1.0, cells=16)
    lines = [((-0.1, 0.0), (0.0, 0.0)), ((-0.1, 0.05), (0.0, 0.05)), ((0.2, 0.1), (0.3, 0.1))]
    plan = E.single_base_plan(E.poses_on(wall, E.line_strokes(lines)))
    plan.base_pose = np.array([[0.0, -0.75, math.pi / 2], [0.3, -0.72, math.pi / 2 + 0.05]])
    plan.sequence[2, 0] = 1
    plan.point_base[plan.poses.stroke == plan.poses.stroke.max()] = 1
    plan.run_layer = np.array([0, 0, 1])
    plan.poses.layer_color = np.array(["#000000", "#ff0000"])
    plan.pen_lift = 0.04
    return plan


def read_bag(files: dict, tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    bag = tmp_path / "bag"
    bag.mkdir()
    for name, data in files.items():
        (bag / name).write_bytes(data)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    out = []
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t, raw in reader.messages():
            out.append((t * 1e-9, conn.topic, ts.deserialize_cdr(raw, conn.msgtype)))
    return types, out


def urdf_arm_joints() -> list:
    """Movable joints of the shipped URDF that are not the base's, in file order."""
    root = ET.parse(model.DEFAULT_URDF).getroot()
    return [j.get("name") for j in root.iter("joint")
            if j.get("type") in ("revolute", "continuous", "prismatic") and not j.get("name").startswith("base_")]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    plan = two_visit_plan()
    return plan, read_bag(export(plan, "rosbag"), tmp_path_factory.mktemp("b"))


def test_topics_types_and_counts(bag):
    plan, (types, msgs) = bag
    assert types == {"/ssk/arm_trajectory": "trajectory_msgs/msg/JointTrajectory",
                     "/ssk/base_goal": "geometry_msgs/msg/PoseStamped", "/ssk/events": "std_msgs/msg/String"}
    topics = [m[1] for m in msgs]
    assert topics.count("/ssk/arm_trajectory") == 2 and topics.count("/ssk/base_goal") == 2
    assert [m[0] for m in msgs] == sorted(m[0] for m in msgs)


def test_base_goals_are_the_plans_base_poses(bag):
    plan, (_, msgs) = bag
    goals = [m[2] for m in msgs if m[1] == "/ssk/base_goal"]
    for goal, (x, y, yaw) in zip(goals, plan.base_pose):
        q = goal.pose.orientation
        assert goal.header.frame_id == "world"
        assert (goal.pose.position.x, goal.pose.position.y) == pytest.approx((x, y))
        assert 2 * math.atan2(q.z, q.w) == pytest.approx(yaw)


def test_joint_values_put_the_pen_on_every_planned_pose(bag):
    plan, (_, msgs) = bag
    trajs = [m[2] for m in msgs if m[1] == "/ssk/arm_trajectory"]
    assert all(list(t.joint_names) == urdf_arm_joints() for t in trajs)
    for j, traj in enumerate(trajs):
        q = np.array([p.positions for p in traj.points])
        tuck = np.asarray(M.Motion().with_plan(plan).tuck)      # the robot cell's tuck posture
        assert np.allclose(q[0], tuck) and np.allclose(q[-1], tuck)
        tip, axis = ik.forward_kinematics(q, plan.base_pose[j])
        mine = np.flatnonzero(plan.point_base == j)
        dist = np.linalg.norm(plan.poses.position[mine, None] - tip[None], axis=2)
        nearest = dist.argmin(axis=1)
        assert dist.min(axis=1).max() < 2e-3                                   # IK tolerance
        cos = np.einsum("ij,ij->i", axis[nearest], -plan.poses.normal[mine])
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 2.0
        # the arm stays on one branch: no joint jumps between consecutive points
        assert np.abs(np.diff(q, axis=0)).max() < 2.5


def test_times_follow_the_motion_model(bag):
    plan, (_, msgs) = bag
    m = M.Motion().with_plan(plan)
    tl = M.plan_timeline(plan, m, M.travel_configs(plan, m))
    events = [(t, json.loads(x.data)) for t, topic, x in msgs if topic == "/ssk/events"]
    assert events[0][1]["event"] == "start" and events[-1][1]["event"] == "done"
    assert events[-1][0] == pytest.approx(tl.total, abs=1e-6)
    change = [e for e in events if e[1]["event"] == "pen_change"]
    assert len(change) == 1 and change[0][1]["color"] == "#ff0000"
    assert change[0][0] == pytest.approx(tl.start[tl.kind.index("pen_change")])
    traj = [x for _, topic, x in msgs if topic == "/ssk/arm_trajectory"][0]
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in traj.points])
    assert np.all(np.diff(t) > 0)
    # pen-down stretch of the first run: FK points 2 mm apart along the line, at the drawing speed
    # between the ramps from and to rest (m.ramp_time s, v draw_ramp / 2 m of path each), slower in them
    q = np.array([p.positions for p in traj.points])
    tip, _ = ik.forward_kinematics(q, plan.base_pose[0])
    start = traj.header.stamp.sec + 1e-9 * traj.header.stamp.nanosec
    d0, dd = tl.segment("draw", 0)
    down = (t + start > d0 - 1e-6) & (t + start < d0 + dd + 1e-6)
    step = np.linalg.norm(np.diff(tip[down], axis=0), axis=1)
    speed = step / np.diff(t[down])
    arc, ramp_path = np.r_[0.0, np.cumsum(step)], m.draw_speed * m.ramp_time / 2
    middle = (arc[:-1] >= ramp_path) & (arc[1:] <= arc[-1] - ramp_path)
    assert middle.sum() > 30 and speed[middle] == pytest.approx(np.full(middle.sum(), m.draw_speed), rel=0.1)
    assert np.all(speed[~middle] < 1.01 * m.draw_speed) and speed[0] < 0.5 * m.draw_speed


def test_from_run_resumes_at_the_row(tmp_path):
    plan = two_visit_plan()
    types, msgs = read_bag(export(plan, "rosbag", from_run=2), tmp_path)
    assert [m[1] for m in msgs].count("/ssk/arm_trajectory") == 1
    start = json.loads(msgs[0][2].data)
    assert start == {"event": "start", "first_run": 2, "runs": 1, "execution_time": pytest.approx(
        M.plan_timeline(plan, M.Motion().with_plan(plan), M.travel_configs(plan, M.Motion().with_plan(plan), 2), 2).total,
        abs=1e-3)}
    goal = [m[2] for m in msgs if m[1] == "/ssk/base_goal"][0]
    assert goal.pose.position.x == pytest.approx(0.3)


def test_a_lifted_visit_carries_the_lift_and_reaches_its_raised_poses(tmp_path):
    """Visit 1 on a lift 0.3 m up draws its line 0.3 m higher: its trajectory names ``arm_lift``
    held at 0.3 m, and the stock arm's FK of its arm joints, raised 0.3 m, puts the pen on the
    raised poses; the lift's move is in the timing."""
    plan = two_visit_plan()
    raised = plan.point_base == 1
    plan.poses.position[raised, 2] += 0.3
    plan.base_lift, plan.lift_max = np.array([0.0, 0.3]), 0.5
    _, msgs = read_bag(export(plan, "rosbag"), tmp_path)
    trajs = [m[2] for m in msgs if m[1] == "/ssk/arm_trajectory"]
    assert [list(t.joint_names)[-1] for t in trajs] == [model.LIFT_JOINT] * 2
    q = np.array([p.positions for p in trajs[1].points])
    assert np.allclose(q[:, -1], 0.3)
    tip, _ = ik.forward_kinematics(q[:, :-1], plan.base_pose[1])
    dist = np.linalg.norm(plan.poses.position[raised, None] - (tip + [0.0, 0.0, 0.3])[None], axis=2)
    assert dist.min(axis=1).max() < 2e-3
    visits = [json.loads(x.data) for _, topic, x in msgs if topic == "/ssk/events"]
    assert [v["lift"] for v in visits if v["event"] == "base_visit"] == [0.0, 0.3]
    m = M.Motion().with_plan(plan)
    tl = M.plan_timeline(plan, m, M.travel_configs(plan, m))
    assert "lift_axis" in tl.kind and [t for t, topic, x in msgs if topic == "/ssk/events"][-1] == pytest.approx(tl.total)
