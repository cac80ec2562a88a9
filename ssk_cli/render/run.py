"""Pictures of a simulated drawing (``ssk.run/1``): the ink on the wall coloured by force with
the gaps marked (3-D, default), the ink unrolled in the plan's UV (``view="uv"``), and the force
over time with the target (``view="force"``)."""

from __future__ import annotations

import numpy as np

GAP_COLOR = "#e0007a"
PATH_COLOR = "#9a9a9a"
WALL_POINTS = 4000


def gap_segments(run, points: np.ndarray | None = None) -> np.ndarray:
    """Planned pen-down segments (G, 2, D) whose two poses received no ink (ink_point); in the
    coordinates ``points`` (N, D) of the poses (default their 3-D positions)."""
    plan = run.plan
    if plan is None:
        return np.zeros((0, 2, 3))
    pts = plan.poses.position if points is None else points
    inked = np.zeros(len(plan.poses.position), bool)
    inked[run.ink_point] = True
    out = []
    for row in plan.sequence:
        idx = np.arange(int(row[1]), int(row[2]) + 1)
        if len(idx) < 2:
            continue
        gap = ~inked[idx[:-1]] & ~inked[idx[1:]]
        if gap.any():
            out.append(np.stack([pts[idx[:-1][gap]], pts[idx[1:][gap]]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, pts.shape[1]))


def _path_segments(run, points: np.ndarray) -> np.ndarray:
    segs = []
    for row in run.plan.sequence:
        idx = np.arange(int(row[1]), int(row[2]) + 1)
        if len(idx) >= 2:
            segs.append(np.stack([points[idx[:-1]], points[idx[1:]]], axis=1))
    return np.concatenate(segs) if segs else np.zeros((0, 2, points.shape[1]))


def ink_uv(run) -> np.ndarray:
    """The ink (M, 2) in the plan's UV (metres): each ink point's closest point on the model
    surface, mapped through that face's barycentric coordinates."""
    import igl

    surf = run.plan.poses.surface
    V, F = np.asarray(surf.vertices, float), np.asarray(surf.faces, np.int64)
    if not len(run.ink):
        return np.zeros((0, 2))
    _, face, closest = igl.point_mesh_squared_distance(np.asarray(run.ink, float), V, F)
    a, b, c = V[F[face, 0]], V[F[face, 1]], V[F[face, 2]]
    v0, v1, v2 = b - a, c - a, closest - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = d00 * d11 - d01 * d01
    den = np.where(np.abs(den) > 0, den, 1.0)
    l1 = (d11 * d20 - d01 * d21) / den
    l2 = (d00 * d21 - d01 * d20) / den
    l0 = 1.0 - l1 - l2
    uv = surf.uv
    return l0[:, None] * uv[F[face, 0]] + l1[:, None] * uv[F[face, 1]] + l2[:, None] * uv[F[face, 2]]


def _force_scale(run) -> float:
    """The top of the fixed force colour range: twice the target force (N)."""
    target = run.force_target if run.force_target > 0 else (run.force_mean if run.force_mean > 0 else 2.5)
    return 2.0 * target


def _ink_colors(run):
    """Colour (M,) of each ink sample when the run draws several layers, else None."""
    if run.ink_layer is None or run.plan is None or len(np.unique(run.ink_layer)) < 2:
        return None
    return np.asarray(run.plan.poses.layer_color)[run.ink_layer]


def _edges(colors) -> list:
    """Marker edges: a dark rim around light colours (white ink on a white wall)."""
    from .style import OUTLINE_COLOR, is_light

    light = {c: is_light(c) for c in set(colors.tolist())}
    return [OUTLINE_COLOR if light[c] else c for c in colors.tolist()]


def _title(run) -> str:
    gap = "" if not np.isfinite(run.ink_gap_max) else f", longest ink gap {run.ink_gap_max * 1000:.1f} mm"
    part = "" if run.complete else f"\nINCOMPLETE: runs {run.first_run}..{run.next_run - 1} only"
    return (f"{run.controller}: contact {run.contact_ratio:.1%}, force {run.force_mean:.2f} ± {run.force_std:.2f} N "
            f"(max {run.force_max:.1f} N){gap},\nink error p95 {run.ink_error_p95 * 1000:.2f} mm, "
            f"wall deviation {run.surface_deviation * 1000:.0f} mm{_seam_words(run)}{part}")


def _seam_words(run) -> str:
    """', seam error 0.12 mm (base error 3 cm / 2°, localised)' for runs with seams or base error, else ''."""
    words = ""
    if run.seam_errors is not None and len(run.seam_errors):
        words = f", seam error {run.seam_error_max * 1000:.2f} mm"
    if run.base_error_xy > 0 or run.base_error_yaw > 0:
        how = "localised" if run.localized else "not localised"
        words += f" (base error {run.base_error_xy * 100:.0f} cm / {run.base_error_yaw:.0f}°, {how})"
    return words


def force_bands(t: np.ndarray, f: np.ndarray, window: float, low: float = 5.0, high: float = 95.0):
    """(time (B,), p_low (B,), median (B,), p_high (B,)): the force ``f`` (T,) N over time ``t``
    (T,) s in consecutive windows of ``window`` s; windows without samples are NaN (a gap)."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    if not len(t):
        return (np.zeros(0),) * 4
    edges = t.min() + window * np.arange(int(np.floor((t.max() - t.min()) / window)) + 1)
    which = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(edges) - 1)
    out = np.full((len(edges), 3), np.nan)
    order = np.argsort(which, kind="stable")
    cuts = np.flatnonzero(np.diff(which[order])) + 1
    for part in np.split(order, cuts):
        out[which[part[0]]] = np.percentile(f[part], [low, 50.0, high])
    return edges + window / 2, out[:, 0], out[:, 1], out[:, 2]


def render_run(art, view: str | None = None, title: str | None = None, raw: bool = False, **_ignored):
    """A Figure of the run: ``view`` None/"3d" (ink on the wall), "uv" or "force" (``raw``: the
    force at every control step instead of its smoothed median and p5–p95 band)."""
    import matplotlib.pyplot as plt

    from ..errors import UsageError
    from .style import colorbar_fixed, fixed_cmap, layer_handles, proxy_line

    view = (view or "3d").lower()
    if view not in ("3d", "uv", "force"):
        raise UsageError(f"a run renders with `view` 3d, uv or force, not '{view}'")
    if view == "force":
        return _render_force(art, title, raw)
    if art.plan is None and view == "uv":
        raise UsageError("this run holds no plan: the uv view needs it; rerun 'ssk simulate'")

    fig = plt.figure(figsize=(8.5, 6.5))
    top = _force_scale(art)
    ink_colors = _ink_colors(art)          # several colours: ink in its layer's colour
    cmap = fixed_cmap("viridis")
    handles = []
    if view == "uv":
        ax, sc = _draw_uv(fig, art, ink_colors, cmap, top)
    else:
        ax, sc = _draw_3d(fig, art, ink_colors, cmap, top, handles)
    if art.plan is not None:
        handles.append(proxy_line(PATH_COLOR, lw=0.8, label="planned pen-down path"))
        n_gaps = len(gap_segments(art))
        handles.append(proxy_line(GAP_COLOR, lw=2.0, label=f"planned but not inked ({n_gaps} segments)"))
    if ink_colors is None:
        handles.append(proxy_line(cmap(0.5), ls="none", marker="o", label="ink, coloured by pen force"))
        colorbar_fixed(fig, sc, ax, quantity="pen force", unit="N", top=top,
                       largest=float(art.ink_force.max()) if len(art.ink_force) else 0.0, pad=0.12)
    else:                                  # the force stays available as --view force
        handles.append(proxy_line("none", label="ink in its layer's colour (force: --view force)"))
        handles += layer_handles(art.ink_layer, list(art.plan.poses.layer_color), unit="ink sample")
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.85)
    ax.set_title(title or _title(art), fontsize=9)
    return fig


def _draw_uv(fig, art, ink_colors, cmap, top: float):
    """The uv view's axes: the planned path, its gaps and the ink in Ω; returns (axes, ink scatter)."""
    from matplotlib.collections import LineCollection

    ax = fig.add_subplot(111)
    uv_poses = art.plan.poses.uv
    ax.add_collection(LineCollection(_path_segments(art, uv_poses), colors=PATH_COLOR, linewidths=0.6))
    gaps = gap_segments(art, uv_poses)
    if len(gaps):
        ax.add_collection(LineCollection(gaps, colors=GAP_COLOR, linewidths=2.0))
    pts = ink_uv(art)
    if ink_colors is None:
        sc = ax.scatter(pts[:, 0], pts[:, 1], c=art.ink_force, s=2, cmap=cmap, vmin=0, vmax=top)
    else:
        sc = ax.scatter(pts[:, 0], pts[:, 1], c=ink_colors, s=2, edgecolors=_edges(ink_colors), linewidths=0.2)
    allp = np.vstack([uv_poses, pts]) if len(pts) else uv_poses
    pad = 0.02 * max(np.ptp(allp, axis=0).max(), 1e-3)
    ax.set_xlim(allp[:, 0].min() - pad, allp[:, 0].max() + pad)
    ax.set_ylim(allp[:, 1].min() - pad, allp[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("u (m)")
    ax.set_ylabel("v (m)")
    return ax, sc


def _draw_3d(fig, art, ink_colors, cmap, top: float, handles: list):
    """The 3-D view's axes: the wall as simulated, the planned path, its gaps and the ink (legend
    entries appended to ``handles``); returns (axes, ink scatter)."""
    from .style import label_3d_axes, proxy_line

    ax = fig.add_subplot(111, projection="3d")
    V = art.true_vertices if art.true_vertices is not None else (
        art.plan.poses.surface.vertices if art.plan is not None else np.zeros((0, 3)))
    ref = art.plan.poses.position if art.plan is not None else (art.ink if len(art.ink) else V)
    if len(ref):
        lo, hi = ref.min(axis=0), ref.max(axis=0)
        mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.01) * 1.1
        V = V[np.all(np.abs(V - mid) <= half, axis=1)]     # 3-D axes do not clip: keep the wall in the box
    if len(V):
        step = max(1, len(V) // WALL_POINTS)
        ax.scatter(V[::step, 0], V[::step, 1], V[::step, 2], s=0.5, c="#d8d8d8", depthshade=False)
        handles.append(proxy_line("#c8c8c8", ls="none", marker=".", label="wall as simulated (points)"))
    gaps = np.zeros((0, 2, 3))
    if art.plan is not None:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        pos = art.plan.poses.position
        ax.add_collection3d(Line3DCollection(_path_segments(art, pos), colors=PATH_COLOR, linewidths=0.6))
        gaps = gap_segments(art, pos)
        if len(gaps):
            ax.add_collection3d(Line3DCollection(gaps, colors=GAP_COLOR, linewidths=2.0))
    ink = art.ink
    if ink_colors is None:
        sc = ax.scatter(ink[:, 0], ink[:, 1], ink[:, 2], c=art.ink_force, s=2, cmap=cmap, vmin=0, vmax=top,
                        depthshade=False)
    else:
        sc = ax.scatter(ink[:, 0], ink[:, 1], ink[:, 2], c=ink_colors, s=2, edgecolors=_edges(ink_colors),
                        linewidths=0.2, depthshade=False)
    if len(ref):
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        label_3d_axes(ax, mid - half, mid + half)
    return ax, sc


def _render_force(art, title, raw: bool):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.2))
    trace = art.force_trace
    if trace is None or not len(trace):
        ax.text(0.5, 0.5, "no force trace in this run", ha="center", va="center", transform=ax.transAxes)
    else:
        t, f, c = trace[:, 0], trace[:, 1], trace[:, 2] > 0
        if raw:
            # break the line between pen-down runs (gaps in time)
            breaks = np.flatnonzero(np.diff(t) > 1.5 * np.median(np.diff(t)) if len(t) > 1 else [])
            for k, (part_t, part_f) in enumerate(zip(np.split(t, breaks + 1), np.split(f, breaks + 1))):
                ax.plot(part_t, part_f, lw=0.5, color="#1f5fa8",
                        label="force at every control step" if k == 0 else None)
        else:
            window = max(0.25, float(np.ptp(t)) / 300.0)
            mid, p5, p50, p95 = force_bands(t, f, window)
            ax.fill_between(mid, p5, p95, color="#9ec1e8", lw=0, label=f"p5–p95 in {window:.2g} s windows")
            ax.plot(mid, p50, lw=1.0, color="#1f5fa8", label="median")
        lost = ~c
        if lost.any():
            ax.scatter(t[lost], f[lost], s=4, color=GAP_COLOR, label="pen off the wall", zorder=3)
    target = art.force_target
    if target <= 0:  # runs written before force_target existed: the command's --force
        prov = art.provenance.get("parameters", {}) if isinstance(art.provenance, dict) else {}
        target = float(prov.get("force", 2.5))
    ax.axhline(target, color="#333333", ls="--", lw=1.0, label=f"target {target:g} N")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("pen force (N)")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.85)
    what = "every control step (raw)" if raw else "smoothed"
    ax.set_title(title or f"Pen force over time, {what}: {art.force_mean:.2f} ± {art.force_std:.2f} N, "
                          f"max {art.force_max:.1f} N", fontsize=9)
    return fig
