"""A plan's joint trajectory as CSV, in the robot's own joint names (``ssk export --format joints``).

One file: a header ``time,<joint>,<joint>,...`` then one row per waypoint, time (s from the start
of the execution, the motion model of :mod:`.motion`) then each joint's position (rad, or m for
prismatic joints). The joints are the URDF's names: the holonomic base joints when the cell has
them (``base_x``, ``base_y`` m in the world, ``base_yaw`` rad: the visit's base pose, held while
the arm works), the arm joints in chain order, and the lift joint (m) when the plan has a lift.
The waypoints are those of the ROS 2 bag's ``JointTrajectory`` (:func:`.export_ros.visit_waypoints`:
tucked, each run's travel and hop points, every pose at the drawing speed, back out, tucked), the
joints from the same numpy IK (:func:`.export_ros.visit_joints`), so the CSV and the bag agree.
"""

from __future__ import annotations

import io

import numpy as np

from ..errors import UsageError
from . import motion as motion_mod


def joint_names(plan) -> list[str]:
    """The CSV's joint columns for ``plan``'s robot: base joints, arm joints, lift joint."""
    from ..robot import ik

    options = ik.robot_of_reach(plan.reach)
    cell = ik.robot_cell(options["urdf"], options["tip"])
    names = list(cell.base_joints)
    names += list(ik.arm_chain(options["urdf"], options["pen_length"], options["tip"]).names)
    if getattr(plan, "base_lift", None) is not None:
        names.append(cell.lift_joint)
    return names


def joint_table(plan, first_run: int = 0) -> tuple[list[str], np.ndarray]:
    """(column names ``["time", joints...]``, table (K, 1 + n)): the plan's joint trajectory from
    sequence row ``first_run``, rows in time order."""
    from ..robot import ik
    from .export_ros import visit_joints, visit_waypoints

    motion, timeline = motion_mod.plan_motion(plan, first_run)
    options = ik.robot_of_reach(plan.reach)
    cell = ik.robot_cell(options["urdf"], options["tip"])
    names = joint_names(plan)
    lifted = getattr(plan, "base_lift", None) is not None
    visits = motion_mod.visit_runs(plan, first_run)
    rows = []
    for k, (j, runs) in enumerate(visits):
        nxt = [d for kind, v, d in zip(timeline.kind, timeline.visit, timeline.duration)
               if kind == "tuck" and k + 1 < len(visits) and v == visits[k + 1][0]]
        tuck = nxt[0] if nxt else motion.joint_min_time + motion.settle_time
        times, positions, axes, _, _ = visit_waypoints(plan, motion, timeline, j, runs, tuck)
        q = visit_joints(plan, j, positions, axes, options)
        t0 = timeline.segment("move", runs[0])[0]
        parts = [np.asarray(times, float)[:, None] + t0]
        if cell.base_joints:
            parts.append(np.tile(np.asarray(plan.base_pose[j], float)[:3], (len(q), 1)))
        parts.append(q)
        if lifted:
            parts.append(np.full((len(q), 1), float(plan.base_lift[j])))
        rows.append(np.hstack(parts))
    table = np.vstack(rows) if rows else np.zeros((0, 1 + len(names)))
    return ["time", *names], table


def export_joints(plan, first_run: int = 0) -> dict[str, bytes]:
    """``{"": CSV bytes}`` of :func:`joint_table` (times to µs, joints to 1e-9 rad or m)."""
    if plan is None:
        raise UsageError("this run holds no plan, so there is no joint trajectory to export; export its plan")
    columns, table = joint_table(plan, first_run)
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    if len(table):
        np.savetxt(buf, table, fmt=["%.6f"] + ["%.9f"] * (table.shape[1] - 1), delimiter=",")
    return {"": buf.getvalue().encode()}
