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


def spread_labels(points: np.ndarray, sideways: np.ndarray, gap: float) -> np.ndarray:
    """(K, 2) label positions: ``points`` (K, 2) m, each moved along its ``sideways`` (K, 2) unit
    vector in steps of ``gap`` m (alternating sides) until it is ``gap`` away from the earlier ones."""
    placed = []
    for p, side in zip(np.asarray(points, float), np.asarray(sideways, float)):
        q, k = p.copy(), 0
        while placed and min(np.linalg.norm(np.asarray(placed) - q, axis=1)) < gap and k < 40:
            k += 1
            q = p + side * gap * ((k + 1) // 2) * (1 if k % 2 else -1)
        placed.append(q)
    return np.asarray(placed).reshape(-1, 2)


def plan_title(plan) -> str:
    """The plan's title in plain words."""
    from .style import plural

    j = len(plan.base_pose)
    what = "every pose of the drawing" if plan.universe == "drawing" else "the whole wall"
    text = (f"Plan: {plural(j, 'base visit')} ({plan.solver.upper() if plan.solver == 'ilp' else plan.solver}) "
            f"to reach {what}; {plural(int(plan.seams), 'stroke')} split between bases")
    if plan.cover_size > j:
        text += (f";\nthe cover of {what} has {plural(int(plan.cover_size), 'base pose')}, "
                 f"{plan.cover_size - j} of which draw nothing")
    return text


def render_plan(art, *, view: str | None = None, title: str | None = None, pen_up: bool = False, **_):
    """Figure of a plan (top view by default; ``view`` "3d" or "uv")."""
    view = (view or "top").lower()
    draw = {"3d": _render_3d, "uv": _render_uv}.get(view, _render_top)
    fig, ax = draw(art, pen_up)
    ax.set_title(title or plan_title(art), fontsize=9)
    return fig


def _colors(plan):
    colors = _palette(len(plan.base_pose))
    point_color = np.array([colors[b] if b >= 0 else (0, 0, 0, 1) for b in plan.point_base]).reshape(-1, 4)
    return colors, point_color


def _render_3d(plan, pen_up):
    import matplotlib.pyplot as plt

    from .style import label_3d_axes, proxy_line

    colors, point_color = _colors(plan)
    heading = np.column_stack([np.cos(plan.base_pose[:, 2]), np.sin(plan.base_pose[:, 2])])
    pos = plan.poses.position
    fig = plt.figure(figsize=(9, 7))
    ax = fig.add_subplot(projection="3d")
    wall = _wall_subset(plan)
    ax.scatter(wall[:, 0], wall[:, 1], wall[:, 2], s=1, c="#c8c8c8", depthshade=False)
    ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], s=2, c=point_color, depthshade=False)
    handles = [proxy_line("#c8c8c8", ls="none", marker=".", label="wall (points)")]
    for k, bp in enumerate(plan.base_pose):
        outline = footprint_corners(bp, _footprint())
        ax.plot(outline[:, 0], outline[:, 1], np.zeros(5), color=colors[k])
        ax.quiver(bp[0], bp[1], 0, heading[k, 0] * 0.4, heading[k, 1] * 0.4, 0, color=colors[k])
        ax.text(bp[0] - 0.55 * heading[k, 0], bp[1] - 0.55 * heading[k, 1], 0.05, str(k + 1), color=colors[k],
                weight="bold")
        handles.append(proxy_line(colors[k], label=f"base {k + 1}: footprint, heading; its drawing"))
    lo, hi = np.vstack([wall, pos]).min(axis=0), np.vstack([wall, pos]).max(axis=0)
    lo[2] = min(lo[2], 0.0)
    ax.set_box_aspect(np.maximum(hi - lo, 0.1))
    label_3d_axes(ax, lo, hi)
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.85)
    return fig, ax


def _render_uv(plan, pen_up):
    import matplotlib.pyplot as plt

    from .style import proxy_line

    colors, _ = _colors(plan)
    fig, ax = plt.subplots(figsize=(9, 5))
    uv = plan.poses.uv
    for b, f, l, _r in plan.sequence:
        ax.plot(uv[f:l + 1, 0], uv[f:l + 1, 1], color=colors[b], lw=1)
    handles = [proxy_line(colors[k], label=f"drawn from base {k + 1}") for k in range(len(plan.base_pose))]
    if pen_up and len(plan.sequence) > 1:
        seq = plan.sequence
        exit_ = np.where(seq[:, 3] == 1, seq[:, 1], seq[:, 2])
        entry = np.where(seq[:, 3] == 1, seq[:, 2], seq[:, 1])
        for a, b in zip(exit_[:-1], entry[1:]):
            ax.plot(uv[[a, b], 0], uv[[a, b], 1], ls="--", lw=0.5, color=PEN_UP_COLOR)
        handles.append(proxy_line(PEN_UP_COLOR, lw=0.8, ls="--", label="pen-up moves"))
    ax.set_aspect("equal")
    ax.set_xlabel("u (m)")
    ax.set_ylabel("v (m)")
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    return fig, ax


def _render_top(plan, pen_up):
    """Fig. 8 style: the wall from above, circles C and B, footprints, headings, order, drawing."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from .style import proxy_line

    colors, point_color = _colors(plan)
    reach = plan.reach
    heading = np.column_stack([np.cos(plan.base_pose[:, 2]), np.sin(plan.base_pose[:, 2])])
    centres = plan.base_pose[:, :2] + reach.coverage_offset * heading
    pos = plan.poses.position
    fig, ax = plt.subplots(figsize=(9, 7))
    wall = _wall_subset(plan)
    ax.scatter(wall[:, 0], wall[:, 1], s=1, c="#b0b0b0", zorder=1)
    ax.scatter(pos[:, 0], pos[:, 1], s=3, c=point_color, zorder=3)
    handles = [proxy_line("#b0b0b0", ls="none", marker=".", label="wall seen from above")]
    handles += [proxy_line(colors[k], lw=2.0, label=f"base {k + 1}: footprint and the drawing it reaches")
                for k in range(len(plan.base_pose))]
    if np.any(plan.point_base < 0):
        handles.append(proxy_line("black", ls="none", marker=".", label="poses no base draws"))
    handles += [proxy_line("#555555", lw=1.2, ls="--", label="coverage circle C (where the pen reaches)"),
                proxy_line("black", lw=0.6, label="base circle B (the base's clearance)"),
                proxy_line("#c000c0", lw=0, marker=r"$\rightarrow$", label="heading of the base"),
                proxy_line("black", lw=0, marker="$1$", label="visit order")]
    if plan.base_path is not None and len(plan.base_path) > 1:
        ax.plot(plan.base_path[:, 0], plan.base_path[:, 1], ls=":", lw=1, color="#555555")
        handles.append(proxy_line("#555555", lw=1, ls=":", label="base moves"))
    if plan.cover_pose is not None:  # the whole set cover of the universe, drawing or not (Fig. 8)
        unused = [c for c in plan.cover_pose
                  if not np.any(np.all(np.isclose(plan.base_pose, c, atol=1e-9), axis=1))]
        for cp in unused:
            centre = cp[:2] + reach.coverage_offset * np.array([np.cos(cp[2]), np.sin(cp[2])])
            ax.add_patch(Circle(centre, reach.coverage_radius, fill=False, ls=":", color="#888888", lw=1.0))
            ax.add_patch(Circle(cp[:2], reach.base_radius, fill=False, color="#bbbbbb", lw=0.5))
        if unused:
            handles.append(proxy_line("#888888", lw=1.0, ls=":", label="cover pose that draws nothing (C, B)"))
    sideways = np.column_stack([-heading[:, 1], heading[:, 0]])
    labels = spread_labels(plan.base_pose[:, :2] - 0.25 * heading, sideways, 0.16)
    for k, bp in enumerate(plan.base_pose):
        ax.add_patch(Circle(centres[k], reach.coverage_radius, fill=False, ls="--", color=colors[k], lw=1.2))
        ax.add_patch(Circle(bp[:2], reach.base_radius, fill=False, color="black", lw=0.6))
        outline = footprint_corners(bp, _footprint())
        ax.plot(outline[:, 0], outline[:, 1], color=colors[k], lw=1.5)
        ax.arrow(bp[0], bp[1], heading[k, 0] * 0.35, heading[k, 1] * 0.35, width=0.015, color="#c000c0",
                 length_includes_head=True, zorder=4)
        back = labels[k]                             # the order number behind the arrow, on white, apart
        ax.text(back[0], back[1], str(k + 1), ha="center", va="center", fontsize=10, weight="bold", zorder=5,
                bbox={"boxstyle": "circle,pad=0.2", "fc": "white", "ec": colors[k], "lw": 1.0})
    bases_xy = plan.base_pose[:, :2] if plan.cover_pose is None else np.vstack([plan.base_pose[:, :2],
                                                                                 plan.cover_pose[:, :2]])
    every = np.vstack([wall[:, :2], bases_xy - reach.base_radius, bases_xy + reach.base_radius,
                       centres - reach.coverage_radius, centres + reach.coverage_radius])
    lo, hi = every.min(axis=0) - 0.2, every.max(axis=0) + 0.2
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, framealpha=0.9)
    return fig, ax
