"""Picture of a plan, like the paper's Fig. 8: the wall S′ seen from above, the chosen coverage
circles C and base circles B, the base footprints with their headings and execution order, and
the drawing coloured by the base that draws it. ``view="3d"``: the same in 3-D; ``view="uv"``:
the drawing in Ω coloured by base (pen-up moves dashed with ``pen_up``)."""

from __future__ import annotations

import math

import numpy as np

#: at most this many wall points are drawn
WALL_POINTS = 6000
PEN_UP_COLOR = "#9a9a9a"


def _footprint():
    from ..robot.model import BASE_FOOTPRINT

    return tuple(BASE_FOOTPRINT)


def _palette(count: int):
    from matplotlib import colormaps

    cmap = colormaps["tab10" if count <= 10 else "tab20"]
    return [cmap(k % cmap.N) for k in range(max(count, 1))]


def footprint_corners(base_pose, size) -> np.ndarray:
    """(5, 2) closed outline of the base rectangle (length x width, m) at (x, y, yaw)."""
    half_l, half_w = size[0] / 2, size[1] / 2
    local = np.array([[half_l, half_w], [-half_l, half_w], [-half_l, -half_w], [half_l, -half_w],
                      [half_l, half_w]])
    c, s = math.cos(base_pose[2]), math.sin(base_pose[2])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(base_pose[:2])


def _wall_subset(plan) -> np.ndarray:
    v = plan.poses.surface.vertices
    if len(v) > WALL_POINTS:
        v = v[np.random.default_rng(0).choice(len(v), WALL_POINTS, replace=False)]
    return v


def _visit_labels(base_pose: np.ndarray) -> dict:
    """Label of each base pose's first visit: its visit numbers (1-based) joined, e.g. "1,6,7"."""
    groups: dict = {}
    for k, bp in enumerate(np.round(base_pose, 9)):
        groups.setdefault(tuple(bp), []).append(k)
    return {ks[0]: ",".join(str(k + 1) for k in ks) for ks in groups.values()}


def render_plan(art, *, view: str | None = None, title: str | None = None, pen_up: bool = False, **_):
    """Figure of a plan (top view by default; ``view`` "3d" or "uv")."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    plan = art
    j = len(plan.base_pose)
    colors = _palette(j)
    reach = plan.reach
    heading = np.column_stack([np.cos(plan.base_pose[:, 2]), np.sin(plan.base_pose[:, 2])])
    centres = plan.base_pose[:, :2] + reach.coverage_offset * heading
    pos = plan.poses.position
    point_color = np.array([colors[b] if b >= 0 else (0, 0, 0, 1) for b in plan.point_base]).reshape(-1, 4)
    size = _footprint()
    run_layer = plan.runs_layer()
    n_colours = len(np.unique(run_layer))
    visit_labels = _visit_labels(plan.base_pose)
    distinct = len(set(visit_labels.values()))
    visits = f" ({j} visits)" if distinct != j else ""
    head = (f"{distinct} base pose{'s' * (distinct != 1)}{visits} ({plan.solver}, universe {plan.universe}), "
            f"{plan.seams} seam{'s' * (plan.seams != 1)}"
            + (f"; cover of the universe: {plan.cover_size}" if plan.cover_size > j else "")
            + (f"; {n_colours} colours, {plan.pen_changes} pen changes ({plan.color_mode})" if n_colours > 1 else ""))
    view = (view or "top").lower()

    if view == "3d":
        fig = plt.figure(figsize=(9, 7))
        ax = fig.add_subplot(projection="3d")
        wall = _wall_subset(plan)
        ax.scatter(wall[:, 0], wall[:, 1], wall[:, 2], s=1, c="#c8c8c8", depthshade=False)
        ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], s=2, c=point_color, depthshade=False)
        for k, bp in enumerate(plan.base_pose):
            outline = footprint_corners(bp, size)
            ax.plot(outline[:, 0], outline[:, 1], np.zeros(5), color=colors[k])
            ax.quiver(bp[0], bp[1], 0, heading[k, 0] * 0.4, heading[k, 1] * 0.4, 0, color=colors[k])
            ax.text(bp[0], bp[1], 0.05, str(k + 1), color=colors[k])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        lo, hi = np.vstack([wall, pos]).min(axis=0), np.vstack([wall, pos]).max(axis=0)
        ax.set_box_aspect(np.maximum(hi - lo, 0.1))
        ax.set_title(title or head)
        return fig

    if view == "uv":
        from .drawing import LIGHT_LUMINANCE, OUTLINE_COLOR, layer_legend, luminance

        fig, ax = plt.subplots(figsize=(9, 5))
        uv = plan.poses.uv
        # several colours: each run in its layer's colour (light ones outlined); else by base
        by_layer = n_colours > 1
        layer_color = plan.poses.layer_color
        for k, (b, f, l, _r) in enumerate(plan.sequence):
            c = layer_color[run_layer[k]] if by_layer else colors[b]
            if by_layer and luminance(c) > LIGHT_LUMINANCE:
                ax.plot(uv[f:l + 1, 0], uv[f:l + 1, 1], color=OUTLINE_COLOR, lw=2.0)
            ax.plot(uv[f:l + 1, 0], uv[f:l + 1, 1], color=c, lw=1)
        moves = None
        if pen_up and len(plan.sequence) > 1:
            seq = plan.sequence
            exit_ = np.where(seq[:, 3] == 1, seq[:, 1], seq[:, 2])
            entry = np.where(seq[:, 3] == 1, seq[:, 2], seq[:, 1])
            for a, b in zip(exit_[:-1], entry[1:]):
                ax.plot(uv[[a, b], 0], uv[[a, b], 1], ls="--", lw=0.5, color=PEN_UP_COLOR)
            moves = (len(seq) - 1, float(np.linalg.norm(uv[entry[1:]] - uv[exit_[:-1]], axis=1).sum()))
        if by_layer or moves is not None:
            counts = np.bincount(run_layer, minlength=len(layer_color))
            layer_legend(ax, list(layer_color), None, counts, moves, unit="runs")
        ax.set_aspect("equal")
        ax.set_xlabel("u (m)")
        ax.set_ylabel("v (m)")
        ax.set_title(title or head)
        return fig

    fig, ax = plt.subplots(figsize=(9, 7))
    wall = _wall_subset(plan)
    ax.scatter(wall[:, 0], wall[:, 1], s=1, c="#b0b0b0", label="surface S′", zorder=1)
    ax.scatter(pos[:, 0], pos[:, 1], s=3, c=point_color, zorder=3)
    if plan.base_path is not None and len(plan.base_path) > 1:
        ax.plot(plan.base_path[:, 0], plan.base_path[:, 1], ls=":", lw=1, color="#555555", label="base moves")
    if plan.cover_pose is not None:  # the whole set cover of the universe, drawing or not (Fig. 8)
        unused = [c for c in plan.cover_pose
                  if not np.any(np.all(np.isclose(plan.base_pose, c, atol=1e-9), axis=1))]
        for k, cp in enumerate(unused):
            centre = cp[:2] + reach.coverage_offset * np.array([np.cos(cp[2]), np.sin(cp[2])])
            ax.add_patch(Circle(centre, reach.coverage_radius, fill=False, ls=":", color="#888888", lw=1.0,
                                label="cover, draws nothing" if k == 0 else None))
            ax.add_patch(Circle(cp[:2], reach.base_radius, fill=False, color="#bbbbbb", lw=0.5))
    for k, bp in enumerate(plan.base_pose):
        ax.add_patch(Circle(centres[k], reach.coverage_radius, fill=False, ls="--", color=colors[k], lw=1.2))
        ax.add_patch(Circle(bp[:2], reach.base_radius, fill=False, color="black", lw=0.6))
        outline = footprint_corners(bp, size)
        ax.plot(outline[:, 0], outline[:, 1], color=colors[k], lw=1.5)
        ax.arrow(bp[0], bp[1], heading[k, 0] * 0.35, heading[k, 1] * 0.35, width=0.015, color="#c000c0",
                 length_includes_head=True, zorder=4)
        if k in visit_labels:
            ax.text(bp[0], bp[1], visit_labels[k], ha="center", va="center", fontsize=10, weight="bold", zorder=5)
    bases_xy = plan.base_pose[:, :2] if plan.cover_pose is None else np.vstack([plan.base_pose[:, :2],
                                                                                 plan.cover_pose[:, :2]])
    every = np.vstack([wall[:, :2], bases_xy - reach.base_radius, bases_xy + reach.base_radius])
    lo, hi = every.min(axis=0) - 0.2, every.max(axis=0) + 0.2
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or head)
    ax.legend(loc="upper right", fontsize=8)
    return fig
