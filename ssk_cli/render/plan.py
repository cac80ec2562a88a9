"""Picture of a plan, like the paper's Fig. 8: the wall S′ seen from above, the chosen coverage
circles C and base circles B, the base footprints with their headings and execution order, and
the drawing coloured by the base that draws it. ``view="3d"``: the same in 3-D; ``view="uv"``:
the drawing in Ω coloured by base (pen-up moves dashed with ``pen_up``)."""

from __future__ import annotations

import math

import numpy as np

#: at most this many wall points are drawn
WALL_POINTS = 6000
#: poses closer than this share of the picture's width are drawn as one dot (the dots are
#: 2-3 px wide on a ~700 px plot: what the eye cannot tell apart is not drawn); the lines of the
#: uv view are cut to the same step
DOT_FRACTION = 1 / 1500
#: beyond this many base poses the legend lists the first ones and says how many more, and
#: only every k-th visit is numbered (at most MAX_VISIT_LABELS numbers)
MAX_LEGEND_BASES = 12
MAX_VISIT_LABELS = 40
PEN_UP_COLOR = "#9a9a9a"


def _footprint(plan):
    """(length, width) m of the plan's robot's base body (robot.cell)."""
    from ..robot.embedded import of_reach

    return tuple(of_reach(plan.reach).footprint_size)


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


def decimate(xy: np.ndarray, cell: float) -> np.ndarray:
    """Indices (sorted) of one point per ``cell`` m square of ``xy`` (n, 2): the first in each,
    so a picture draws what its pixels can show (n points → at most one per cell)."""
    if len(xy) == 0 or cell <= 0:
        return np.arange(len(xy))
    keys = np.floor((xy - xy.min(axis=0)) / cell).astype(np.int64)
    packed = keys[:, 0] * (int(keys[:, 1].max()) + 1) + keys[:, 1]
    _, first = np.unique(packed, return_index=True)
    return np.sort(first)


def _legend_bases(items: list) -> list:
    """At most MAX_LEGEND_BASES of the (colour, label) base entries, then one for the rest."""
    return items[:MAX_LEGEND_BASES]


def _numbered(visit_labels: dict) -> dict:
    """The visit labels to print: all, or every k-th when there are more than MAX_VISIT_LABELS."""
    keys = sorted(visit_labels)
    step = max(1, math.ceil(len(keys) / MAX_VISIT_LABELS))
    return {k: visit_labels[k] for k in keys[::step]}


def _visit_pose(base_pose: np.ndarray) -> np.ndarray:
    """(J,) index of the distinct base pose each visit (row of ``base_pose`` (J, 3)) stands at,
    numbered in order of first visit (a colour-major plan visits a pose once per colour)."""
    first: dict = {}
    return np.array([first.setdefault(tuple(bp), len(first)) for bp in np.round(base_pose, 9)], dtype=np.int64)


def _visit_labels(base_pose: np.ndarray) -> dict:
    """Label of each base pose's first visit: its visit numbers (1-based) joined, e.g. "1,6,7"."""
    pose = _visit_pose(base_pose)
    return {int(np.argmax(pose == p)): ",".join(str(k + 1) for k in np.flatnonzero(pose == p))
            for p in range(pose.max() + 1 if len(pose) else 0)}


def height_bands(plan) -> np.ndarray:
    """(J, 2) m: the heights the pen reaches on a vertical wall from each visit, pen
    perpendicular — the reach table's band (``robot.reach_table``) raised by the visit's lift
    (3-D coverage), or the reach map's slab (the paper's model)."""
    from ..robot import reach_table

    table = reach_table.from_reach(plan.reach)
    if plan.coverage != "3d" or table is None:
        return np.tile([plan.reach.z_min, plan.reach.z_max], (len(plan.base_pose), 1))
    lo, hi = table.height_band(0.0)
    lift = np.zeros(len(plan.base_pose)) if plan.base_lift is None else np.asarray(plan.base_lift, float)
    return np.column_stack([lo + lift, hi + lift])


def _reach_text(plan, bands: np.ndarray, k: int) -> str:
    """'reaches 0.45–1.80 m' (with ', lift 0.35 m' when the plan has a lift) for visit ``k``."""
    lift = "" if plan.base_lift is None else f", lift {plan.base_lift[k]:.2f} m"
    return f"reaches {bands[k, 0]:.2f}–{bands[k, 1]:.2f} m{lift}"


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


#: the colour orders in plain words
COLOR_MODE_WORDS = {"base-major": "all colours at a base before moving on",
                    "colour-major": "one pass over the bases per colour"}


def plan_title(plan) -> str:
    """The plan's title in plain words: base poses and visits, what they reach, the strokes split
    between bases, and with several colours the pen changes and the colour order."""
    from .style import plural

    j = len(plan.base_pose)
    distinct = len(set(_visit_labels(plan.base_pose).values()))
    what = "every pose of the drawing" if plan.universe == "drawing" else "the whole wall"
    visits = f" in {plural(j, 'visit')}" if distinct != j else ""
    solver = plan.solver.upper() if plan.solver == "ilp" else plan.solver
    verb = "draws" if distinct == 1 else "draw"
    text = (f"Plan: {plural(distinct, 'base pose')}{visits} {verb} the drawing; "
            f"{plural(int(plan.seams), 'stroke')} split between bases")
    n_colors = len(np.unique(plan.runs_layer()))
    if n_colors > 1:
        words = COLOR_MODE_WORDS.get(plan.color_mode, plan.color_mode)
        text += (f";\n{plural(n_colors, 'colour')}, {plural(int(plan.pen_changes), 'pen change')} "
                 f"({plan.color_mode}): {words}")
    drawing = cover_poses_drawing(plan)
    if plan.cover_size and (drawing is None or drawing < plan.cover_size):
        size = int(plan.cover_size)
        idle = size - distinct if drawing is None else size - drawing
        others = "the drawing's base pose is another" if distinct == 1 else "the drawing's base poses are others"
        what_idle = (f"none of them draws ({others})" if idle == size else
                     f"{idle} of which draw{'s' * (idle == 1)} nothing")
        text += f";\nreaching {what} takes {plural(size, 'base pose')} ({solver} cover), {what_idle}"
    elif plan.cover_size:
        text += f" ({solver} cover of {what})"
    if getattr(plan, "session_time", None) is not None:
        shift = f"{plan.shift / 60:.0f} min" if plan.shift < 7200 else f"{plan.shift / 3600:.1f} h"
        text += f";\n{plural(len(plan.session_time), 'work session')} of at most {shift}"
    if getattr(plan, "pen_swaps", 0):
        text += f", {plural(int(plan.pen_swaps), 'pen swap')} ({plan.pen_capacity:g} m of line a pen)"
    return text


def cover_poses_drawing(plan) -> int | None:
    """How many of the plan's cover poses (``cover_pose``: the set cover of the universe) are base
    poses that draw (the same pose within 1e-9), None for a plan that records no cover poses."""
    if plan.cover_pose is None:
        return None
    return sum(bool(np.any(np.all(np.isclose(plan.base_pose, c, atol=1e-9), axis=1))) for c in plan.cover_pose)


def render_plan(art, *, view: str | None = None, title: str | None = None, pen_up: bool = False, **_):
    """Figure of a plan (top view by default; ``view`` "3d" or "uv")."""
    view = (view or ("front" if is_facade(art) else "top")).lower()
    draw = {"3d": _render_3d, "uv": _render_uv, "front": _render_front}.get(view, _render_top)
    fig, ax = draw(art, pen_up)
    ax.set_title(title or plan_title(art), fontsize=9)
    return fig


def is_facade(plan) -> bool:
    """A plan too wide and with too many bases for the top view to read: more than
    MAX_LEGEND_BASES base visits along a wall over 5 times wider than it is deep (from above)."""
    xy = plan.poses.surface.vertices[:, :2]
    span = np.ptp(xy, axis=0) if len(xy) else np.zeros(2)
    return len(plan.base_pose) > MAX_LEGEND_BASES and span.max() > 5 * max(span.min(), 0.2)


def _render_front(plan, pen_up):
    """The wall seen from the robot's side (along its mean normal): the drawing (one dot per
    DOT_FRACTION of the width) coloured by the base visit drawing it, and under each visit a
    bar of the heights its arm reaches (lift included) at the base's position along the wall,
    every k-th numbered — the picture of a facade, where the top view is a thin strip."""
    import matplotlib.pyplot as plt

    from .style import proxy_line

    colors, point_color = _colors(plan)
    pos = plan.poses.position
    nrm = np.asarray(plan.poses.normal, float).mean(axis=0) if len(pos) else np.array([0.0, -1.0, 0.0])
    side = np.array([-nrm[1], nrm[0]])
    side = side / max(np.linalg.norm(side), 1e-9)
    if side[0] < 0:
        side = -side
    along = pos[:, :2] @ side
    width = float(np.ptp(along)) if len(pos) else 1.0
    keep = decimate(np.column_stack([along, pos[:, 2]]), width * DOT_FRACTION)
    fig, ax = plt.subplots(figsize=(14, 5.5))
    wall = plan.poses.surface.vertices
    ax.fill_between([float((wall[:, :2] @ side).min()), float((wall[:, :2] @ side).max())], wall[:, 2].min(),
                    wall[:, 2].max(), color="#eeeeee", zorder=0)
    ax.scatter(along[keep], pos[keep, 2], s=1.5, c=point_color[keep], zorder=2, linewidths=0)
    bands = height_bands(plan)
    bx = plan.base_pose[:, :2] @ side
    for k in range(len(plan.base_pose)):
        ax.plot([bx[k], bx[k]], bands[k], color=colors[k], lw=2.5, alpha=0.6, solid_capstyle="butt", zorder=3)
    for k, label in _numbered(_visit_labels(plan.base_pose)).items():
        ax.text(bx[k], bands[k, 0] - 0.12, label, ha="center", va="top", fontsize=7, zorder=4)
    handles = [proxy_line("#eeeeee", lw=6, label="the wall"),
               proxy_line("#555555", ls="none", marker=".", label=f"drawing, coloured by the base visit drawing it "
                                                                f"(1 dot per {width * DOT_FRACTION * 100:.1f} cm)"),
               proxy_line("#555555", lw=2.5, label="a visit: the heights its arm reaches, at its place along the wall"),
               proxy_line("black", lw=0, marker="$1$", label=f"visit order (every "
                                                            f"{max(1, math.ceil(len(plan.base_pose) / MAX_VISIT_LABELS))}"
                                                            f" numbered)")]
    if np.any(plan.point_base < 0):
        handles.append(proxy_line("black", ls="none", marker=".", label="poses no base draws"))
    ax.set_aspect("equal")
    ax.set_xlabel("along the wall (m)")
    ax.set_ylabel("height z (m)")
    ax.set_ylim(min(0.0, float(bands[:, 0].min()) - 0.4), max(float(wall[:, 2].max()), float(bands[:, 1].max())) + 0.2)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8, framealpha=0.9)
    return fig, ax


def _colors(plan):
    """(J,) colour of each visit (one per base pose: repeated visits of a pose share it) and
    (N, 4) of each pose (black where no base draws it)."""
    pose = _visit_pose(plan.base_pose)
    palette = _palette(int(pose.max()) + 1 if len(pose) else 0)
    colors = [palette[p] for p in pose]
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
    visit_labels = _visit_labels(plan.base_pose)
    bands = height_bands(plan)
    for k, bp in enumerate(plan.base_pose):
        outline = footprint_corners(bp, _footprint(plan))
        ax.plot(outline[:, 0], outline[:, 1], np.zeros(5), color=colors[k])
        ax.quiver(bp[0], bp[1], 0, heading[k, 0] * 0.4, heading[k, 1] * 0.4, 0, color=colors[k])
        if k in visit_labels:
            ax.text(bp[0] - 0.55 * heading[k, 0], bp[1] - 0.55 * heading[k, 1], 0.05, visit_labels[k],
                    color=colors[k], weight="bold")
            # the heights it reaches: a bar standing on the base's front edge
            front = bp[:2] + 0.4 * heading[k]
            ax.plot([front[0]] * 2, [front[1]] * 2, bands[k], color=colors[k], lw=5, alpha=0.55,
                    solid_capstyle="butt")
            handles.append(proxy_line(colors[k], label=f"base {visit_labels[k]}: footprint, heading; its drawing; "
                                                       f"{_reach_text(plan, bands, k)} (bar)"))
    lo, hi = np.vstack([wall, pos]).min(axis=0), np.vstack([wall, pos]).max(axis=0)
    lo[2] = min(lo[2], 0.0)
    ax.set_box_aspect(np.maximum(hi - lo, 0.1))
    label_3d_axes(ax, lo, hi)
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.85)
    return fig, ax


def _render_uv(plan, pen_up):
    """The drawing in Ω: with several colours each run in its layer's colour (light ones
    outlined), else coloured by the base that draws it; pen-up moves dashed with ``pen_up``."""
    import matplotlib.pyplot as plt

    from .style import is_light, layer_handles, light_outline, pen_up_handle, proxy_line

    colors, _ = _colors(plan)
    fig, ax = plt.subplots(figsize=(9, 5))
    uv = plan.poses.uv
    run_layer = plan.runs_layer()
    layer_color = list(plan.poses.layer_color)
    by_layer = len(np.unique(run_layer)) > 1
    for k, (b, f, l, _r) in enumerate(plan.sequence):
        c = layer_color[run_layer[k]] if by_layer else colors[b]
        ax.plot(uv[f:l + 1, 0], uv[f:l + 1, 1], color=c, lw=1,
                path_effects=light_outline(1.0) if by_layer and is_light(c) else None)
    moves = None
    if pen_up and len(plan.sequence) > 1:
        seq = plan.sequence
        exit_ = np.where(seq[:, 3] == 1, seq[:, 1], seq[:, 2])
        entry = np.where(seq[:, 3] == 1, seq[:, 2], seq[:, 1])
        for a, b in zip(exit_[:-1], entry[1:]):
            ax.plot(uv[[a, b], 0], uv[[a, b], 1], ls="--", lw=0.5, color=PEN_UP_COLOR)
        moves = (len(seq) - 1, float(np.linalg.norm(uv[entry[1:]] - uv[exit_[:-1]], axis=1).sum()))
    if by_layer:
        handles = layer_handles(run_layer, layer_color, getattr(plan.poses, "layer_name", None), unit="run")
    else:
        handles = [proxy_line(colors[k], label=f"drawn from base {label}")
                   for k, label in _visit_labels(plan.base_pose).items()]
    if moves is not None:
        handles.append(pen_up_handle(PEN_UP_COLOR, moves))
    ax.set_aspect("equal")
    ax.set_xlabel("u (m)")
    ax.set_ylabel("v (m)")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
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
    width = float(np.ptp(np.r_[pos[:, 0], wall[:, 0]])) if len(pos) else 1.0
    keep = decimate(pos[:, :2], width * DOT_FRACTION)
    ax.scatter(pos[keep, 0], pos[keep, 1], s=3, c=point_color[keep], zorder=3)
    handles = [proxy_line("#b0b0b0", ls="none", marker=".", label="wall seen from above")]
    bands = height_bands(plan)
    entries = list(_visit_labels(plan.base_pose).items())
    handles += [proxy_line(colors[k], lw=2.0, label=f"base {label}: footprint and the drawing it reaches; "
                                                    f"{_reach_text(plan, bands, k)}")
                for k, label in _legend_bases(entries)]
    if len(entries) > MAX_LEGEND_BASES:
        handles.append(proxy_line("#555555", lw=2.0, label=f"... {len(entries) - MAX_LEGEND_BASES} more base poses "
                                                           f"(colours repeat; poses drawn 1 dot per "
                                                           f"{width * DOT_FRACTION * 100:.1f} cm)"))
    if np.any(plan.point_base < 0):
        handles.append(proxy_line("black", ls="none", marker=".", label="poses no base draws"))
    circles = reach.coverage_radius > 0       # 3-D coverage plans have no circle C
    handles += [proxy_line("#555555", lw=1.2, ls="--", label="coverage circle C (where the pen reaches)")] * circles
    handles += [proxy_line("black", lw=0.6, label="base circle B (the base's clearance)"),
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
            if circles:
                ax.add_patch(Circle(centre, reach.coverage_radius, fill=False, ls=":", color="#888888", lw=1.0))
            ax.add_patch(Circle(cp[:2], reach.base_radius, fill=False, color="#bbbbbb", lw=0.5))
        if unused:
            handles.append(proxy_line("#888888", lw=1.0, ls=":", label="cover pose that draws nothing (C, B)") if circles
                           else proxy_line("#bbbbbb", lw=0.5, label="cover pose that draws nothing (its B)"))
    sideways = np.column_stack([-heading[:, 1], heading[:, 0]])
    visit_labels = _numbered(_visit_labels(plan.base_pose))
    labels = spread_labels(plan.base_pose[:, :2] - 0.25 * heading, sideways, 0.16)
    for k, bp in enumerate(plan.base_pose):
        if circles:
            ax.add_patch(Circle(centres[k], reach.coverage_radius, fill=False, ls="--", color=colors[k], lw=1.2))
        ax.add_patch(Circle(bp[:2], reach.base_radius, fill=False, color="black", lw=0.6))
        outline = footprint_corners(bp, _footprint(plan))
        ax.plot(outline[:, 0], outline[:, 1], color=colors[k], lw=1.5)
        ax.arrow(bp[0], bp[1], heading[k, 0] * 0.35, heading[k, 1] * 0.35, width=0.015, color="#c000c0",
                 length_includes_head=True, zorder=4)
        if k in visit_labels:                        # its visit numbers behind the arrow, on white, apart
            back = labels[k]
            ax.text(back[0], back[1], visit_labels[k], ha="center", va="center", fontsize=10, weight="bold",
                    zorder=5, bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": colors[k], "lw": 1.0})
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
