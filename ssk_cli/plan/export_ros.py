"""A plan as a ROS 2 bag (rosbag2, SQLite storage), written with the pure-Python ``rosbags``.

Topics (SPEC):

* ``/ssk/base_goal`` — ``geometry_msgs/msg/PoseStamped``, one per base visit, frame ``world``,
  stamped when the base should start driving there (the first at the start);
* ``/ssk/arm_trajectory`` — ``trajectory_msgs/msg/JointTrajectory``, one per base visit, with
  the URDF's arm joint names (and ``arm_lift``, m, held at the visit's height, when the plan has
  a lift); its points (positions, rad) are timed by the motion model
  (:mod:`.motion`) from the header stamp: tucked, each run's travel point, hop point, the
  first pose on the modelled wall, every pose at the drawing speed, back out, and tucked again;
* ``/ssk/events`` — ``std_msgs/msg/String``, JSON: ``start``, ``base_visit`` (with its lift), ``pen_change``
  (the layer and colour to put in), ``done`` — the operator's steps.

Bag time 0 is the start of the (resumed) execution. Joint values come from the numpy IK
(robot.ik) with the pen along −normal (or the plan's tilted ``pose_axis``), each solution seeded from
the previous point's.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ReachError, UsageError
from . import motion as motion_mod

TOPIC_TRAJECTORY = "/ssk/arm_trajectory"
TOPIC_BASE_GOAL = "/ssk/base_goal"
TOPIC_EVENTS = "/ssk/events"
FRAME = "world"
#: name of the bag inside the output folder (``<name>.db3`` beside ``metadata.yaml``)
BAG_NAME = "ssk_plan"
#: a joint solution jumping more than this (rad) from its neighbour is re-solved from it
JUMP = 0.3


def _typestore():
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise UsageError("the rosbag export needs the 'rosbags' package: pip install rosbags") from None
    return get_typestore(Stores.ROS2_HUMBLE)


def _stamp(ts, t: float):
    sec = int(np.floor(t))
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def _duration(ts, t: float):
    sec = int(np.floor(t))
    return ts.types["builtin_interfaces/msg/Duration"](sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def visit_waypoints(plan, motion, timeline, j: int, runs: list, tuck_time: float):
    """The arm's Cartesian waypoints at visit ``j``: (times (k,) s from the visit's arm start,
    positions (k, 3) world m or None for the tuck, pen axes (k, 3), pen (k,) 1 = on the wall,
    point (k,) pose index or -1). Starts and ends tucked (the last tuck lasts ``tuck_time``)."""
    pos, nrm, pen = plan.poses.position, plan.poses.normal, plan.pen_axes()
    t0 = timeline.segment("move", runs[0])[0]
    rows = [(0.0, None, None, 0, -1)]
    for r in runs:
        idx = motion_mod.run_points(plan.sequence[r])
        for kind in ("tuck", "pen_change"):
            try:
                s, d = timeline.segment(kind, r)
                rows.append((s + d - t0, None, None, 0, -1))
            except KeyError:
                pass
        travel = motion_mod.run_travel(plan, motion, r)
        far, hop = motion_mod.hop_points(pos[idx[0]], nrm[idx[0]], motion, travel)
        start = timeline.segment("travel" if ("travel", r) in _keys(timeline) else "move", r)
        rows.append((sum(start) - t0, far, pen[idx[0]], 0, idx[0]))
        a_s, a_d = timeline.segment("approach", r)
        rows.append((a_s - t0, hop, pen[idx[0]], 0, idx[0]))
        d_s, _ = timeline.segment("draw", r)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pos[idx], axis=0), axis=1))])
        rows.append((a_s + a_d - t0, pos[idx[0]], pen[idx[0]], 1, idx[0]))
        for i, t in zip(idx, motion_mod.draw_clock(arc, motion)):
            rows.append((d_s + t - t0, pos[i], pen[i], 1, i))
        far, hop = motion_mod.hop_points(pos[idx[-1]], nrm[idx[-1]], motion, travel)
        l_s, l_d = timeline.segment("lift", r)
        rows.append((l_s + l_d - t0, hop, pen[idx[-1]], 0, idx[-1]))
        if ("retreat", r) in _keys(timeline):
            s, d = timeline.segment("retreat", r)
            rows.append((s + d - t0, far, pen[idx[-1]], 0, idx[-1]))
    rows.append((rows[-1][0] + tuck_time, None, None, 0, -1))
    # a segment of zero length (no descend when the travel point is the hop point) gives two
    # rows at one time: keep the first, so time rises strictly
    kept = [rows[0]]
    for row in rows[1:]:
        if row[0] > kept[-1][0] + 1e-6:
            kept.append(row)
    rows = kept
    times = np.array([r[0] for r in rows])
    return times, [r[1] for r in rows], [r[2] for r in rows], np.array([r[3] for r in rows]), \
        np.array([r[4] for r in rows])


def _keys(timeline) -> set:
    return set(zip(timeline.kind, timeline.run))


def visit_joints(plan, j: int, positions: list, axes: list, options: dict) -> np.ndarray:
    """Arm joints (k, n) for the waypoints (None = the tuck), each IK seeded from the previous
    solution (the arm raised by the visit's lift, robot.lift); ReachError naming the point when
    one is out of reach."""
    from ..robot import ik, lift

    chain = ik.arm_chain(options.get("urdf"), options.get("pen_length"), options.get("tip", "pen_tip"))
    tuck = np.asarray(motion_mod.Motion().for_robot(options.get("urdf"), options.get("tip", "pen_tip")).tuck, float)
    if len(tuck) != chain.dof:
        tuck = ik.home_posture(chain)
    pts = [k for k, p in enumerate(positions) if p is not None]
    q = np.tile(tuck, (len(positions), 1))
    if not pts:
        return q
    P = np.array([positions[k] for k in pts])
    X = np.array([axes[k] for k in pts])
    base = motion_mod.visit_pose(plan, j)
    res = lift.solve_lifted(base, P, X, seed=int(plan.seed), **options)
    sol, ok = np.asarray(res.q, dtype=float).copy(), np.asarray(res.ok, dtype=bool).copy()
    for k in range(1, len(pts)):                      # keep the arm on one branch: re-seed jumps
        if np.max(np.abs(sol[k] - sol[k - 1])) > JUMP:
            again = lift.solve_lifted(base, P[k:k + 1], X[k:k + 1], q_start=sol[k - 1],
                                      seed=int(plan.seed), **options)
            if again.ok[0]:
                sol[k], ok[k] = again.q[0], True
    if not ok.all():
        bad = pts[int(np.flatnonzero(~ok)[0])]
        raise ReachError(f"the arm cannot reach waypoint {bad} of base visit {j} ({int((~ok).sum())} of "
                         f"{len(pts)} out of reach); re-plan with 'ssk cover'")
    q[pts] = sol
    return q


def bag_messages(plan, first_run: int = 0) -> list:
    """[(time s, topic, msgtype, message)] of the bag, in time order."""
    from ..robot import ik

    ts = _typestore()
    T = ts.types
    motion, timeline = motion_mod.plan_motion(plan, first_run)
    options = ik.robot_of_reach(plan.reach)
    names = list(ik.arm_chain(options["urdf"], options["pen_length"], options["tip"]).names)
    lifted = getattr(plan, "base_lift", None) is not None
    if lifted:
        names.append(ik.robot_cell(options["urdf"], options["tip"]).lift_joint)
    out = [(0.0, TOPIC_EVENTS, "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(
        {"event": "start", "first_run": int(first_run), "runs": int(len(plan.sequence) - first_run),
         "execution_time": round(timeline.total, 3)})))]
    visits = motion_mod.visit_runs(plan, first_run)
    for k, (j, runs) in enumerate(visits):
        drive = [s for kind, v, s in zip(timeline.kind, timeline.visit, timeline.start) if v == j and kind == "drive"]
        t_goal = drive[0] if drive else 0.0
        x, y, yaw = (float(v) for v in plan.base_pose[j])
        header = T["std_msgs/msg/Header"](stamp=_stamp(ts, t_goal), frame_id=FRAME)
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(yaw / 2)), w=float(np.cos(yaw / 2))))
        out.append((t_goal, TOPIC_BASE_GOAL, "geometry_msgs/msg/PoseStamped",
                    T["geometry_msgs/msg/PoseStamped"](header=header, pose=pose)))
        out.append((t_goal, TOPIC_EVENTS, "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(
            {"event": "base_visit", "visit": int(j), "x": round(x, 6), "y": round(y, 6), "yaw": round(yaw, 6),
             "lift": round(float(plan.base_lift[j]), 6) if lifted else 0.0}))))
        out += _pen_events(plan, timeline, j, runs, T)
        nxt = [d for kind, v, d in zip(timeline.kind, timeline.visit, timeline.duration)
               if kind == "tuck" and k + 1 < len(visits) and v == visits[k + 1][0]]
        tuck = nxt[0] if nxt else motion.joint_min_time + motion.settle_time
        times, positions, axes, _, _ = visit_waypoints(plan, motion, timeline, j, runs, tuck)
        q = visit_joints(plan, j, positions, axes, options)
        if lifted:                                   # the lift held at the visit's height
            q = np.column_stack([q, np.full(len(q), float(plan.base_lift[j]))])
        t_arm = timeline.segment("move", runs[0])[0]
        points = [T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.asarray(qq, dtype=np.float64), velocities=np.zeros(0), accelerations=np.zeros(0),
            effort=np.zeros(0), time_from_start=_duration(ts, float(t))) for qq, t in zip(q, times)]
        traj = T["trajectory_msgs/msg/JointTrajectory"](
            header=T["std_msgs/msg/Header"](stamp=_stamp(ts, t_arm), frame_id=FRAME), joint_names=names,
            points=points)
        out.append((t_arm, TOPIC_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory", traj))
    out.append((timeline.total, TOPIC_EVENTS, "std_msgs/msg/String",
                T["std_msgs/msg/String"](data=json.dumps({"event": "done"}))))
    order = sorted(range(len(out)), key=lambda i: (out[i][0], i))
    return [out[i] for i in order]


def _pen_events(plan, timeline, j: int, runs: list, T) -> list:
    """pen_change events of visit ``j``: at each pen_change segment, the layer and colour of the run after it."""
    colors = getattr(plan.poses, "layer_color", None)
    colors = [] if colors is None else [str(c) for c in colors]
    layers = getattr(plan, "run_layer", None)
    out = []
    for kind, v, r, s in zip(timeline.kind, timeline.visit, timeline.run, timeline.start):
        if kind != "pen_change" or v != j:
            continue
        run = r if r >= 0 else runs[0]
        layer = int(layers[run]) if layers is not None else 0
        color = colors[layer] if layer < len(colors) else ""
        out.append((s, TOPIC_EVENTS, "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(
            {"event": "pen_change", "visit": int(j), "run": int(run), "layer": layer, "color": str(color)}))))
    return out


def export_rosbag(plan, first_run: int = 0) -> dict[str, bytes]:
    """The bag's files: ``{"metadata.yaml": ..., "ssk_plan.db3": ...}`` (a rosbag2 folder)."""
    from rosbags.rosbag2 import Writer

    ts = _typestore()
    messages = bag_messages(plan, first_run)
    import sqlite3

    from .. import files

    # rosbags writes a folder: a private scratch one under $TMPDIR, named with our pid so that
    # one left by a killed export is removed by the next (files.scratch_folder)
    with files.scratch_folder("bag") as tmp:
        path = Path(tmp) / BAG_NAME
        try:
            with Writer(path, version=8) as writer:
                conns = {}
                for topic, msgtype in ((TOPIC_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory"),
                                       (TOPIC_BASE_GOAL, "geometry_msgs/msg/PoseStamped"),
                                       (TOPIC_EVENTS, "std_msgs/msg/String")):
                    conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
                for t, topic, msgtype, msg in messages:
                    writer.write(conns[topic], int(round(t * 1e9)), ts.serialize_cdr(msg, msgtype))
            return {f.name: f.read_bytes() for f in sorted(path.iterdir())}
        except (OSError, sqlite3.Error) as exc:     # a full or read-only $TMPDIR
            raise UsageError(files.scratch_problem(Path(tmp).parent, exc)) from None
