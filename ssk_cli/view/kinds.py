"""The scene of each viewable artifact kind: a title and a list of plotly traces.

``scene_<kind>(art) -> (title, traces, toward)``, ``toward`` (3,) the side to look from (the
drawing side of the wall); :data:`SCENES` maps kind -> builder.
"""

from __future__ import annotations

import numpy as np

from ..plan.assign import stroke_ranges
from ..words import plural as _plural
from . import scene as scene_mod

#: σ1/σ2 colour range of a uv view (1 = conformal; worse is shown in the top colour)
CONFORMAL_RANGE = (1.0, 1.1)


def scene_uv(art):
    """The wall coloured by the conformal distortion σ1/σ2 of each face."""
    lo, hi = CONFORMAL_RANGE
    worse = int(np.sum(art.face_conformal > hi))
    trace = scene_mod.wall_trace(art.vertices, art.faces, f"wall, {len(art.faces):,} faces",
                                 face_values=art.face_conformal, value_range=CONFORMAL_RANGE,
                                 value_title=f"angle distortion σ1/σ2<br>fixed {lo:g}–{hi:g}<br>{worse} faces above")
    title = (f"Wall unwrapped by {art.method}: angle distortion per face, median {art.conformal_median:.4f}, "
             f"{_plural(int(art.flipped_faces), 'flipped face')}")
    return title, [trace], art.vertex_normals.mean(axis=0)


def _drawing(poses, points=None):
    """Traces of the poses' drawing per layer and its pen-up moves in stroke order."""
    pts = poses.position if points is None else points
    ranges = stroke_ranges(poses.stroke)
    layers = np.asarray(poses.stroke_layer)[poses.stroke[ranges[:, 0]]] if len(ranges) else np.zeros(0, int)
    traces = scene_mod.layer_traces(pts, ranges, layers, list(poses.layer_color))
    if len(ranges) > 1:
        traces.append(scene_mod.pen_up_trace(pts, ranges, "pen-up moves (stroke order)"))
    return traces


def scene_poses(art):
    """The wall, the drawing on it by layer, pen-up moves, and the pen axes (hidden at first)."""
    traces = [scene_mod.wall_trace(art.surface.vertices, art.surface.faces)]
    traces += _drawing(art)
    step = max(1, len(art.position) // 400)
    tips = art.position[::step]
    axes = np.stack([tips, tips + 0.05 * art.normal[::step], np.full_like(tips, np.nan)], axis=1).reshape(-1, 3)
    every = "at every pose" if step == 1 else f"at every {step}th pose"
    traces.append(scene_mod.line_trace(axes, f"pen axis (wall normal) {every}", "#2a9d8f", width=2, visible="legendonly"))
    n_strokes = len(stroke_ranges(art.stroke))
    title = (f"Drawing on the wall: {_plural(len(art.position), 'pose')} in {_plural(n_strokes, 'stroke')}, "
             f"{art.width * 1000:.0f} × {art.height * 1000:.0f} mm")
    return title, traces, art.normal.mean(axis=0)


def _plan_runs(plan):
    """(R, 2) point ranges of the plan's runs in drawing order (entry, exit) and (R,) layers."""
    seq = np.asarray(plan.sequence, int).reshape(-1, 4)
    entry = np.where(seq[:, 3] == 1, seq[:, 2], seq[:, 1])
    exit_ = np.where(seq[:, 3] == 1, seq[:, 1], seq[:, 2])
    layers = getattr(plan, "run_layer", None)
    if layers is None:
        poses = plan.poses
        layers = np.asarray(poses.stroke_layer)[poses.stroke[seq[:, 1]]] if len(seq) else np.zeros(0, int)
    return seq, np.column_stack([entry, exit_]), np.asarray(layers, int)


def _plan_traces(plan, *, drawing: bool = True):
    """Layers, pen-up moves and one legend group per base visit of ``plan``."""
    from ..errors import SskError
    from ..robot import ik
    from ..robot.embedded import of_reach

    cell = of_reach(plan.reach)
    BASE_FOOTPRINT = cell.footprint_size
    try:                                   # the arm's mount height: its first joint's origin
        MOUNT_HEIGHT = float(ik.arm_chain(None if cell.builtin else cell.source, None, cell.tip).pre[0][2, 3])
    except SskError:                       # a cell that no longer loads: draw no mount mark
        MOUNT_HEIGHT = 0.0

    seq, order, layers = _plan_runs(plan)
    pos = plan.poses.position
    traces = []
    if drawing:
        traces += scene_mod.layer_traces(pos, seq[:, 1:3], layers, list(plan.poses.layer_color))
        if len(order) > 1:
            traces.append(scene_mod.pen_up_trace(pos, order, "pen-up moves (execution order)"))
    lift = getattr(plan, "base_lift", None)
    reach = plan.reach
    slab = 0.5 * (reach.z_min + reach.z_max)
    if len(plan.base_pose) > scene_mod.MAX_BASE_GROUPS:           # a facade: all visits in a few traces
        traces += scene_mod.many_bases_trace(plan.base_pose, footprint=BASE_FOOTPRINT, mount=MOUNT_HEIGHT,
                                     lift=None if lift is None else np.asarray(lift, float))
        if plan.base_path is not None and len(plan.base_path) > 1:
            path = np.column_stack([plan.base_path[:, :2], np.full(len(plan.base_path), 0.01)])
            traces.append(scene_mod.line_trace(path, "base moves", "#333333", width=3, dash="dot"))
        return traces
    for j, bp in enumerate(plan.base_pose):
        palette = scene_mod.BASE_PALETTE
        traces += scene_mod.base_traces(j, bp, footprint=BASE_FOOTPRINT, color=palette[j % len(palette)],
                                        lift=None if lift is None else float(lift[j]), mount=MOUNT_HEIGHT,
                                        coverage=(reach.coverage_offset, reach.coverage_radius, slab),
                                        runs=int(np.sum(seq[:, 0] == j)))
    if plan.base_path is not None and len(plan.base_path) > 1:
        path = np.column_stack([plan.base_path[:, :2], np.full(len(plan.base_path), 0.01)])
        traces.append(scene_mod.line_trace(path, "base moves", "#333333", width=3, dash="dot"))
    return traces


def scene_plan(art):
    """The wall, the drawing by layer, pen-up moves, base visits with footprints, order and lift."""
    traces = [scene_mod.wall_trace(art.poses.surface.vertices, art.poses.surface.faces)] + _plan_traces(art)
    j = len(art.base_pose)
    title = (f"Plan: {_plural(j, 'base visit')} ({art.solver}), {_plural(len(art.sequence), 'pen-down run')}, "
             f"{_plural(int(art.seams), 'stroke')} split between bases; "
             f"pen down {art.pen_down_length:.2f} m, pen up {art.pen_up_length:.2f} m")
    return title, traces, art.poses.normal.mean(axis=0)


def scene_run(art):
    """The simulated wall, the ink coloured by pen force (fixed range, overflow marked), the plan's
    bases and drawing (drawing hidden at first)."""
    plan = art.plan
    if art.true_vertices is not None and art.true_faces is not None:
        traces = [scene_mod.wall_trace(art.true_vertices, art.true_faces, "wall as simulated")]
    elif plan is not None:
        traces = [scene_mod.wall_trace(plan.poses.surface.vertices, plan.poses.surface.faces)]
    else:
        traces = []
    value_range = scene_mod.force_range(art.ink_force, art.force_target)
    traces += scene_mod.ink_traces(art.ink, art.ink_force, value_range)
    if plan is not None:
        planned = _plan_traces(plan)
        for t in planned:
            if t["name"].startswith("layer "):
                t["name"] = "planned " + t["name"]
                t["visible"] = "legendonly"
        traces += planned
    title = (f"Simulated drawing: pen force {art.force_mean:.2f} ± {art.force_std:.2f} N "
             f"(max {art.force_max:.1f} N), contact {art.contact_ratio:.1%}, "
             f"ink error {art.ink_error_mean * 1000:.2f} mm mean")
    return title, traces, None if plan is None else plan.poses.normal.mean(axis=0)


SCENES = {"uv": scene_uv, "poses": scene_poses, "plan": scene_plan, "run": scene_run}
