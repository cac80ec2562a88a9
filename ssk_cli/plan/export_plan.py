"""Export poses and plans for other tools and real robot cells (CSV / JSON).

- :func:`export_poses`: one file, a row per pose in the world: x y z qx qy qz qw stroke.
- :func:`export_plan`: a folder — per base pose ``base_00.csv`` / ``base_00.json``: the pen
  poses in **that base's frame** (origin on the floor under the base centre, x forward, z up)
  in execution order, with their times (the motion model, :mod:`.motion`), pen flags (1 =
  drawing; 0 = approach/retract points the plan's ``pen_lift`` off the wall along the normal
  before and after each run) and the colour of each run
  (``layer``, ``color``); and ``plan.json``: the base poses (visits) in the world, their order,
  the base's waypoints, the operator's events (the first pen, every pen change: before which
  run, at which visit, from and to which colour) and the plan's figures.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np

from ..errors import UsageError
from . import motion as motion_mod

POSE_COLUMNS = ["x", "y", "z", "qx", "qy", "qz", "qw", "stroke"]
BASE_COLUMNS = ["x", "y", "z", "qx", "qy", "qz", "qw", "time", "pen", "point", "run", "layer", "color"]
#: the numeric columns of a base trajectory (``color`` is added as text)
_BASE_NUMERIC = BASE_COLUMNS[:-1]


def _csv(columns: list[str], table: np.ndarray, int_columns: int, text: list | None = None) -> bytes:
    """CSV text: float columns with 6 decimals (µm, 1e-6 for quaternions), then
    ``int_columns`` integers, then (when given) one text column ``text`` (one string a row)."""
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    n_float = len(columns) - int_columns - (text is not None)
    fmt = ",".join(["%.6f"] * n_float + ["%d"] * int_columns)
    if len(table):
        body = io.StringIO()
        np.savetxt(body, table, fmt=fmt, delimiter=",")
        lines = body.getvalue().splitlines()
        if text is not None:
            lines = [f"{line},{t}" for line, t in zip(lines, text)]
        buf.write("\n".join(lines) + "\n")
    return buf.getvalue().encode()


def _json(obj) -> bytes:
    return (json.dumps(obj, indent=1) + "\n").encode()


def _rows(table: np.ndarray, int_columns: int) -> list:
    n_float = table.shape[1] - int_columns
    return [[round(float(v), 6) for v in row[:n_float]] + [int(v) for v in row[n_float:]] for row in table]


def export_poses(poses, fmt: str) -> dict[str, bytes]:
    """The poses (world frame, metres, quaternions xyzw) as CSV or JSON: ``{"": bytes}``."""
    fmt = fmt.lower()
    table = np.column_stack([poses.position, poses.quaternion, poses.stroke])
    if fmt == "csv":
        return {"": _csv(POSE_COLUMNS, table, 1)}
    if fmt == "json":
        return {"": _json({"frame": "world", "units": "m", "quaternion": "xyzw", "columns": POSE_COLUMNS,
                           "rows": _rows(table, 1)})}
    raise UsageError(f"poses export to '{fmt}' is not supported: use an output ending in .csv or .json")


def world_to_base(base_pose, positions: np.ndarray, quaternions: np.ndarray):
    """Positions (n, 3) and quaternions (n, 4, xyzw) from the world into the frame of a base at
    ``base_pose`` = (x, y, yaw): p_b = R_z(yaw)ᵀ (p − (x, y, 0)), q_b = q_z(yaw)⁻¹ q."""
    x, y, yaw = (float(v) for v in base_pose)
    return _turn(-yaw, np.asarray(positions, dtype=float) - np.array([x, y, 0.0]), quaternions)


def _turn(yaw: float, positions: np.ndarray, quaternions: np.ndarray):
    """Positions (n, 3) and unit quaternions (n, 4, xyzw) turned by ``yaw`` rad about world z."""
    from ..geometry import axis_angle_quat, quat_multiply, quat_to_matrix

    turn = axis_angle_quat(np.array([0.0, 0.0, 1.0]), yaw)
    q = np.asarray(quaternions, dtype=float)
    q = quat_multiply(turn, q / np.linalg.norm(q, axis=-1, keepdims=True))
    return positions @ quat_to_matrix(turn).T, q


def base_trajectory(plan, base: int, motion=None, timeline=None, first_run: int = 0) -> np.ndarray:
    """The rows (m, 12) a base's arm runs, in the base frame: BASE_COLUMNS but ``color``, runs
    from ``first_run`` in order, each framed by an approach and a retract point the pen lift off
    the wall along the normal, the pen frames those it is drawn with (its z the plan's
    ``pen_axes``); ``time`` (s from the start of the execution) from the motion
    model: the approach row when the pen leaves the hop point, pen-down rows at the drawing
    speed, the retract row when the lift ends."""
    if motion is None or timeline is None:
        motion, timeline = motion_mod.plan_motion(plan, first_run)
    from .tilt import plan_frames

    poses = plan.poses
    frames = plan_frames(plan)              # the poses' pen frames, tilted where the plan tilts the pen
    run_layer = plan.runs_layer()
    parts = []
    for r, (b, _first, _last, _rev) in enumerate(plan.sequence):
        if b != base or r < first_run:
            continue
        idx = motion_mod.run_points(plan.sequence[r])
        pos = poses.position[idx]
        quat = frames[idx]
        approach = pos[0] + motion.pen_lift * poses.normal[idx[0]]
        retract = pos[-1] + motion.pen_lift * poses.normal[idx[-1]]
        t_draw, _ = timeline.segment("draw", r)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))])
        t_lift, d_lift = timeline.segment("lift", r)
        time = np.r_[timeline.segment("approach", r)[0], t_draw + motion_mod.draw_clock(s, motion), t_lift + d_lift]
        p = np.vstack([approach, pos, retract])
        q = np.vstack([quat[:1], quat, quat[-1:]])
        pen = np.r_[0, np.ones(len(idx)), 0]
        point = np.r_[idx[0], idx, idx[-1]]
        parts.append((p, q, time, pen, point, np.full(len(p), r), np.full(len(p), run_layer[r])))
    if not parts:
        return np.zeros((0, len(_BASE_NUMERIC)))
    p = np.vstack([x[0] for x in parts])
    q = np.vstack([x[1] for x in parts])
    pb, qb = world_to_base(plan.base_pose[base], p, q)
    return np.column_stack([pb, qb] + [np.concatenate([x[k] for x in parts]) for k in (2, 3, 4, 5, 6)])


def pen_events(plan) -> list[dict]:
    """The operator's steps along ``sequence``: the first pen, then every pen change (the run
    it comes before, the visit, from and to which layer and colour)."""
    layer = plan.runs_layer()
    names = plan.poses.layer_name if getattr(plan.poses, "layer_name", None) else plan.poses.layer_color
    events = []
    for r in range(len(layer)):
        if r and layer[r] == layer[r - 1]:
            continue
        c = int(layer[r])
        event = {"type": "pen" if r == 0 else "pen_change", "before_run": r, "visit": int(plan.sequence[r, 0]),
                 "layer": c, "color": plan.poses.layer_color[c],
                 "message": f"put in the {plan.poses.layer_color[c]} pen (layer {c} '{names[c]}')"}
        if r:
            event["from_layer"] = int(layer[r - 1])
            event["from_color"] = plan.poses.layer_color[int(layer[r - 1])]
        events.append(event)
    return events


def export_plan(plan, fmt: str, first_run: int = 0) -> dict[str, bytes]:
    """A plan as a folder of files: ``base_NN.csv`` and/or ``base_NN.json`` per base pose
    (fmt ``csv``, ``json``, or ``dir`` = both) and ``plan.json``; ``rosbag``: a ROS 2 bag
    (:mod:`.export_ros`). ``first_run``: resume at that row of ``sequence`` (0-based)."""
    fmt = fmt.lower()
    if fmt == "rosbag":
        from .export_ros import export_rosbag

        return export_rosbag(plan, first_run)
    if fmt not in ("csv", "json", "dir"):
        raise UsageError(f"plan export to '{fmt}' is not supported: give a folder (-o DIR), or "
                         f"`format` csv|json|rosbag")
    motion, timeline = motion_mod.plan_motion(plan, first_run)
    width = max(2, len(str(max(len(plan.base_pose) - 1, 0))))
    files: dict[str, bytes] = {}
    bases = []
    for j, pose in enumerate(plan.base_pose):
        name = f"base_{j:0{width}d}"
        table = base_trajectory(plan, j, motion, timeline, first_run)
        lift = 0.0 if plan.base_lift is None else float(plan.base_lift[j])
        colors = [plan.poses.layer_color[int(k)] for k in table[:, -1]] if len(table) else []
        entry = {"index": j, "x": float(pose[0]), "y": float(pose[1]), "yaw": float(pose[2]), "lift": lift,
                 "runs": int(np.sum(plan.sequence[first_run:, 0] == j)), "points": int(np.sum(plan.point_base == j)),
                 "files": []}
        if fmt in ("csv", "dir"):
            files[f"{name}.csv"] = _csv(BASE_COLUMNS, table, 4, colors)
            entry["files"].append(f"{name}.csv")
        if fmt in ("json", "dir"):
            files[f"{name}.json"] = _json({
                "base": j, "base_pose": [float(v) for v in pose], "lift": lift, "frame": "base",
                "frame_doc": "origin on the floor under the base centre, x forward, z up; metres; quaternion xyzw",
                "pen_doc": "1 = pen on the wall (drawing), 0 = approach/retract off the wall",
                "time_doc": "seconds from the start of the execution (motion model of ssk cover / simulate)",
                "colors": sorted(set(colors)),
                "columns": BASE_COLUMNS, "rows": [row + [c] for row, c in zip(_rows(table, 4), colors)]})
            entry["files"].append(f"{name}.json")
        bases.append(entry)
    summary = {
        "schema": "ssk.plan-export/1", "frame": "world", "units": {"length": "m", "angle": "rad", "time": "s"},
        "order": list(range(len(plan.base_pose))), "bases": bases,
        "base_path": {"columns": ["x", "y", "yaw", "leg"],
                      "rows": [] if plan.base_path is None else
                      [[round(float(a), 6), round(float(b), 6), round(float(c), 6), int(d)]
                       for a, b, c, d in plan.base_path]},
        "pen_lift": motion.pen_lift, "first_run": int(first_run), "execution_time": timeline.total,
        "solver": plan.solver, "universe": plan.universe, "seed": int(plan.seed),
        "covered_fraction": float(plan.covered_fraction), "reachable_fraction": float(plan.reachable_fraction),
        "pen_down_length": float(plan.pen_down_length), "pen_up_length": float(plan.pen_up_length),
        "estimated_time": float(plan.estimated_time), "seams": int(plan.seams),
        "pen_changes": int(plan.pen_changes), "pen_change_time": float(plan.pen_change_time),
        "color_mode": plan.color_mode, "events": pen_events(plan),
        "heading_doc": "a base faces yaw (radians, world); its arm draws in front of it",
        "lift": None if plan.base_lift is None else {
            "joint": "arm_lift", "min": float(plan.lift_min), "max": float(plan.lift_max),
            "doc": "each base's 'lift': the arm's height above its stock mount (m), set before its runs; "
                   "the poses stay in the base frame on the floor"},
    }
    if not all(math.isfinite(v) for v in (summary["estimated_time"],)):
        raise UsageError("the plan's estimated time is not finite; rerun ssk cover")
    files["plan.json"] = _json(summary)
    return files
