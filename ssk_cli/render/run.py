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
    return 2.0 * (run.force_mean if run.force_mean > 0 else 2.5)


def _ink_colors(run):
    """Colour (M,) of each ink sample when the run draws several layers, else None."""
    if run.ink_layer is None or run.plan is None or len(np.unique(run.ink_layer)) < 2:
        return None
    return np.asarray(run.plan.poses.layer_color)[run.ink_layer]


def _edges(colors) -> list:
    """Marker edges: a dark rim around light colours (white ink on a white wall)."""
    from .drawing import LIGHT_LUMINANCE, OUTLINE_COLOR, luminance

    light = {c: luminance(c) > LIGHT_LUMINANCE for c in set(colors.tolist())}
    return [OUTLINE_COLOR if light[c] else c for c in colors.tolist()]


def _title(run) -> str:
    return (f"{run.controller}: contact {run.contact_ratio:.1%}, force {run.force_mean:.2f} ± {run.force_std:.2f} N, "
            f"ink error p95 {run.ink_error_p95 * 1000:.2f} mm, wall deviation {run.surface_deviation * 1000:.0f} mm")


def render_run(art, view: str | None = None, title: str | None = None, **_ignored):
    """A Figure of the run: ``view`` None/"3d" (ink on the wall), "uv" or "force"."""
    import matplotlib.pyplot as plt

    from ..errors import UsageError

    view = (view or "3d").lower()
    if view not in ("3d", "uv", "force"):
        raise UsageError(f"a run renders with --view 3d, uv or force, not '{view}'")
    if view == "force":
        return _render_force(art, title)
    if art.plan is None and view == "uv":
        raise UsageError("this run holds no plan: the uv view needs it; rerun 'ssk simulate'")
    from matplotlib.collections import LineCollection

    fig = plt.figure(figsize=(8, 6.5))
    top = _force_scale(art)
    ink_colors = _ink_colors(art)          # several colours: ink in its layer's colour
    if view == "uv":
        ax = fig.add_subplot(111)
        uv_poses = art.plan.poses.uv
        ax.add_collection(LineCollection(_path_segments(art, uv_poses), colors=PATH_COLOR, linewidths=0.6))
        gaps = gap_segments(art, uv_poses)
        if len(gaps):
            ax.add_collection(LineCollection(gaps, colors=GAP_COLOR, linewidths=2.0, label="gap (no ink)"))
        pts = ink_uv(art)
        if ink_colors is None:
            sc = ax.scatter(pts[:, 0], pts[:, 1], c=art.ink_force, s=2, cmap="viridis", vmin=0, vmax=top)
        else:
            sc = ax.scatter(pts[:, 0], pts[:, 1], c=ink_colors, s=2, edgecolors=_edges(ink_colors), linewidths=0.2)
        allp = np.vstack([uv_poses, pts]) if len(pts) else uv_poses
        pad = 0.02 * max(np.ptp(allp, axis=0).max(), 1e-3)
        ax.set_xlim(allp[:, 0].min() - pad, allp[:, 0].max() + pad)
        ax.set_ylim(allp[:, 1].min() - pad, allp[:, 1].max() + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("u (m)")
        ax.set_ylabel("v (m)")
    else:
        ax = fig.add_subplot(111, projection="3d")
        V = art.true_vertices if art.true_vertices is not None else (
            art.plan.poses.surface.vertices if art.plan is not None else np.zeros((0, 3)))
        if len(V):
            step = max(1, len(V) // WALL_POINTS)
            ax.scatter(V[::step, 0], V[::step, 1], V[::step, 2], s=0.5, c="#d8d8d8", depthshade=False)
        if art.plan is not None:
            from mpl_toolkits.mplot3d.art3d import Line3DCollection

            pos = art.plan.poses.position
            ax.add_collection3d(Line3DCollection(_path_segments(art, pos), colors=PATH_COLOR, linewidths=0.6))
            gaps = gap_segments(art, pos)
            if len(gaps):
                ax.add_collection3d(Line3DCollection(gaps, colors=GAP_COLOR, linewidths=2.0, label="gap (no ink)"))
        ink = art.ink
        if ink_colors is None:
            sc = ax.scatter(ink[:, 0], ink[:, 1], ink[:, 2], c=art.ink_force, s=2, cmap="viridis", vmin=0, vmax=top,
                            depthshade=False)
        else:
            sc = ax.scatter(ink[:, 0], ink[:, 1], ink[:, 2], c=ink_colors, s=2, edgecolors=_edges(ink_colors),
                            linewidths=0.2, depthshade=False)
        ref = art.plan.poses.position if art.plan is not None else (ink if len(ink) else V)
        if len(ref):
            lo, hi = ref.min(axis=0), ref.max(axis=0)
            mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.01) * 1.1
            ax.set_xlim(mid[0] - half, mid[0] + half)
            ax.set_ylim(mid[1] - half, mid[1] + half)
            ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    if ink_colors is None:
        fig.colorbar(sc, ax=ax, shrink=0.7, label="pen force (N)")
    else:
        from .drawing import layer_legend

        colours = art.plan.poses.layer_color
        layer_legend(ax, list(colours), None, np.bincount(art.ink_layer, minlength=len(colours)), unit="ink sample")
    if ink_colors is None and (view == "uv" or art.plan is not None):
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or _title(art), fontsize=9)
    return fig


def _render_force(art, title):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4))
    trace = art.force_trace
    if trace is None or not len(trace):
        ax.text(0.5, 0.5, "no force trace in this run", ha="center", va="center", transform=ax.transAxes)
    else:
        t, f, c = trace[:, 0], trace[:, 1], trace[:, 2] > 0
        # break the line between pen-down runs (gaps in time)
        breaks = np.flatnonzero(np.diff(t) > 1.5 * np.median(np.diff(t)) if len(t) > 1 else [])
        for part_t, part_f in zip(np.split(t, breaks + 1), np.split(f, breaks + 1)):
            ax.plot(part_t, part_f, lw=0.7, color="#1f5fa8")
        lost = ~c
        if lost.any():
            ax.scatter(t[lost], f[lost], s=4, color=GAP_COLOR, label="no contact", zorder=3)
    target = art.force_target
    if target <= 0:  # runs written before force_target existed: the command's --force
        prov = art.provenance.get("parameters", {}) if isinstance(art.provenance, dict) else {}
        target = float(prov.get("force", 2.5))
    ax.axhline(target, color="#333333", ls="--", lw=1.0, label=f"target {target:g} N")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("pen force (N)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or _title(art), fontsize=9)
    return fig
