"""Pictures of the mapping stage: ``uv`` (Ω coloured by distortion) and ``poses`` (the drawing
on the wall in 3-D, or in Ω). Big meshes are decimated: Ω is rasterised through exact point
location when it has many faces, and the 3-D wall is drawn from a subset of its vertices."""

from __future__ import annotations

import numpy as np

from .style import OVER_COLOR, label_3d_axes, layer_handles, outline_if_light, plural, proxy_line

#: fixed colour ranges of the distortion pictures (values beyond them are drawn in OVER_COLOR)
CONFORMAL_RANGE = (1.0, 1.05)
AREA_RANGE = (0.8, 1.25)

#: above this many faces, Ω is drawn as a raster image instead of triangle by triangle
TRIANGLE_LIMIT = 30000
#: pixels along Ω's long side in the raster view
RASTER_PIXELS = 700
#: above this many faces, the 3-D view shows the wall as a cloud of this many vertices
SURFACE_3D_LIMIT = 6000
PEN_UP_COLOR = "#9a9a9a"
FLIP_COLOR = "#e0007a"


def _segments(points: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    """Line segments (M,2,D) between consecutive points (N,D) of the same stroke."""
    if len(points) < 2:
        return np.zeros((0, 2, points.shape[1]))
    same = np.flatnonzero(stroke[1:] == stroke[:-1])
    return np.stack([points[same], points[same + 1]], axis=1)


def _segment_colors(stroke: np.ndarray, stroke_layer: np.ndarray, layer_color: list) -> list:
    same = np.flatnonzero(stroke[1:] == stroke[:-1])
    palette = np.asarray(layer_color if len(layer_color) else ["#000000"], dtype=object)
    return list(palette[stroke_layer[stroke[same]]]) if len(layer_color) else ["#000000"] * len(same)


def _pen_up_segments(points: np.ndarray, stroke: np.ndarray) -> np.ndarray:
    change = np.flatnonzero(stroke[1:] != stroke[:-1])
    return np.stack([points[change], points[change + 1]], axis=1) if len(change) else np.zeros((0, 2, points.shape[1]))


def _distortion_values(uv, view: str):
    """(values per face, colormap, vmin, vmax, label) for ``view`` 'conformal' or 'area'."""
    if view == "area":
        lo, hi = AREA_RANGE
        return (uv.face_area_ratio, "coolwarm", lo, hi,
                f"face area ratio UV / 3-D (1 = true size)\nfixed range {lo:g}–{hi:g}")
    lo, hi = CONFORMAL_RANGE
    return uv.face_conformal, "viridis", lo, hi, f"angle distortion σ1/σ2 (1 = none)\nfixed range {lo:g}–{hi:g}"


def _draw_omega(fig, ax, uv, view: str, alpha: float = 1.0, colorbar: bool = True):
    """Ω coloured per face by distortion, its outline, and flipped faces marked."""
    from ..surface.place import UVLocator, boundary_polygon

    values, cmap, vmin, vmax, label = _distortion_values(uv, view)
    if alpha < 1.0:  # pale colours, opaque (transparent triangles show their seams)
        from matplotlib import colormaps
        from matplotlib.colors import ListedColormap

        base = colormaps[cmap](np.linspace(0.0, 1.0, 256))
        base[:, :3] = alpha * base[:, :3] + (1.0 - alpha)
        cmap = ListedColormap(base)
    from matplotlib import colormaps

    cmap = (colormaps[cmap] if isinstance(cmap, str) else cmap).with_extremes(over=OVER_COLOR, under=OVER_COLOR)
    if len(uv.faces) <= TRIANGLE_LIMIT:
        mappable = ax.tripcolor(uv.uv[:, 0], uv.uv[:, 1], uv.faces, facecolors=values, cmap=cmap,
                                vmin=vmin, vmax=vmax, rasterized=True, edgecolors="none",
                                antialiased=False)
    else:  # raster: the face under each pixel centre, found exactly
        lo, hi = uv.uv.min(axis=0), uv.uv.max(axis=0)
        step = float(np.max(hi - lo)) / RASTER_PIXELS
        us = np.arange(lo[0] + step / 2, hi[0], step)
        vs = np.arange(lo[1] + step / 2, hi[1], step)
        grid = np.stack(np.meshgrid(us, vs), axis=-1).reshape(-1, 2)
        face, _, dist = UVLocator(uv.uv, uv.faces).locate(grid)
        image = np.where(dist <= step * 1e-6, values[face], np.nan).reshape(len(vs), len(us))
        mappable = ax.imshow(image, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), cmap=cmap,
                             vmin=vmin, vmax=vmax, interpolation="nearest")
    outline = boundary_polygon(uv)
    closed = np.vstack([outline, outline[:1]])
    ax.plot(closed[:, 0], closed[:, 1], color="#404040", linewidth=0.6)
    flipped = uv.face_area_ratio <= 0
    if flipped.any():
        centres = uv.uv[uv.faces[flipped]].mean(axis=1)
        ax.scatter(centres[:, 0], centres[:, 1], s=8, c=FLIP_COLOR, linewidths=0,
                   label=f"{int(flipped.sum())} flipped")
        ax.legend(loc="upper right", fontsize=8)
    if colorbar:
        over, under = bool(np.any(values > vmax)), bool(np.any(values < vmin))
        extend = {(True, True): "both", (True, False): "max", (False, True): "min"}.get((over, under), "neither")
        if extend != "neither":
            label += "; magenta: beyond it"
        fig.colorbar(mappable, ax=ax, label=label, shrink=0.8, extend=extend)
    ax.set_aspect("equal")
    ax.set_xlabel("u (m)")
    ax.set_ylabel("v (m)")


def _figure_for(width: float, height: float):
    from matplotlib.figure import Figure

    aspect = height / width if width > 0 and height > 0 else 1.0
    return Figure(figsize=(8.0, float(np.clip(8.0 * aspect, 3.0, 11.0)) + 0.6))


def render_uv(art, *, view: str | None = None, title: str | None = None, **_ignored):
    """Figure of a :class:`~ssk_cli.artifacts.UV`: Ω coloured by σ1/σ2 per face (``view``
    'conformal', default) or by area ratio (``view='area'``), with a colour bar."""
    import matplotlib

    matplotlib.use("Agg")
    view = "area" if view == "area" else "conformal"
    view_word = {"area": "area ratio (UV / 3-D)", "conformal": "angle distortion σ1/σ2"}
    size = np.ptp(art.uv, axis=0)
    fig = _figure_for(float(size[0]), float(size[1]))
    ax = fig.add_subplot(1, 1, 1)
    _draw_omega(fig, ax, art, view)
    ax.set_title(title or (f"Wall unwrapped ({art.method}): {view_word[view]} per face\n"
                           f"σ1/σ2 median {art.conformal_median:.4f}, p95 {art.conformal_p95:.4f}; "
                           f"{plural(len(art.faces), 'face')}, {int(art.flipped_faces)} flipped"), fontsize=9)
    return fig


def render_poses(art, *, view: str | None = None, pen_up: bool = False, title: str | None = None, **_ignored):
    """Figure of a :class:`~ssk_cli.artifacts.Poses`: the drawing on the wall in 3-D
    (``view='3d'``, default) or in Ω over its distortion (``view='uv'``), coloured by layer;
    ``pen_up`` draws the moves between strokes dashed grey."""
    import matplotlib

    matplotlib.use("Agg")
    default = (f"Drawing on the wall: {plural(len(art.position), 'pose')} in {plural(len(art.stroke_layer), 'stroke')}, "
               f"{art.width * 1e3:.0f} × {art.height * 1e3:.0f} mm, mapped by {art.surface.method}")
    if view == "uv":
        return _render_poses_uv(art, pen_up, title or default)
    return _render_poses_3d(art, pen_up, title or default)


def _render_poses_uv(art, pen_up: bool, title: str):
    from matplotlib.collections import LineCollection

    size = np.ptp(art.surface.uv, axis=0)
    fig = _figure_for(float(size[0]), float(size[1]))
    ax = fig.add_subplot(1, 1, 1)
    _draw_omega(fig, ax, art.surface, "conformal", alpha=0.35)
    colors = _segment_colors(art.stroke, art.stroke_layer, art.layer_color)
    drawn = LineCollection(_segments(art.uv, art.stroke), colors=colors, linewidths=0.8, capstyle="round")
    outline_if_light(drawn, colors, 0.8)
    ax.add_collection(drawn)
    if pen_up:
        ax.add_collection(LineCollection(_pen_up_segments(art.uv, art.stroke), colors=PEN_UP_COLOR,
                                         linewidths=0.5, linestyles="dashed"))
    ax.legend(handles=layer_handles(art.stroke_layer, art.layer_color, pen_up_color=PEN_UP_COLOR if pen_up else None),
              loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(title, fontsize=9)
    return fig


def _render_poses_3d(art, pen_up: bool, title: str):
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    surface = art.surface
    fig = Figure(figsize=(8.0, 7.0))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    vertices = surface.vertices
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    if len(art.position):  # frame the drawing with some wall around it, not the whole wall
        d_lo, d_hi = art.position.min(axis=0), art.position.max(axis=0)
        pad = max(0.3 * float(np.max(d_hi - d_lo)), 0.1)
        lo, hi = np.maximum(lo, d_lo - pad), np.minimum(hi, d_hi + pad)
    inside = np.all((vertices >= lo - 1e-9) & (vertices <= hi + 1e-9), axis=1)
    faces = surface.faces[inside[surface.faces].all(axis=1)]
    if 0 < len(faces) <= SURFACE_3D_LIMIT:
        ax.plot_trisurf(vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=faces,
                        color="#c8c8c8", alpha=0.35, linewidth=0, shade=True)
    else:  # decimated: a fixed, evenly strided subset of the vertices in view
        shown = vertices[inside]
        stride = max(1, len(shown) // SURFACE_3D_LIMIT)
        sub = shown[::stride]
        ax.scatter(sub[:, 0], sub[:, 1], sub[:, 2], s=0.3, c="#c8c8c8", depthshade=False)
    segments = _segments(art.position, art.stroke)
    if len(segments):
        colors = _segment_colors(art.stroke, art.stroke_layer, art.layer_color)
        drawn = Line3DCollection(segments, linewidths=0.9, colors=colors)
        outline_if_light(drawn, colors, 0.9)
        ax.add_collection3d(drawn)
    moves = _pen_up_segments(art.position, art.stroke)
    if pen_up and len(moves):
        ax.add_collection3d(Line3DCollection(moves, colors=PEN_UP_COLOR, linewidths=0.5, linestyles="dashed"))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-3 * float(np.max(hi - lo))))
    # look from the drawing side: the camera on the mean normal, a little from above
    mean_normal = surface.vertex_normals.mean(axis=0)
    ax.view_init(elev=15.0 + float(np.degrees(np.arcsin(np.clip(mean_normal[2], -1, 1)))) * 0.5,
                 azim=float(np.degrees(np.arctan2(mean_normal[1], mean_normal[0]))) - 30.0)
    label_3d_axes(ax, lo, hi)
    handles = [proxy_line("#c8c8c8", lw=4, label="wall")]
    handles += layer_handles(art.stroke_layer, art.layer_color, pen_up_color=PEN_UP_COLOR if pen_up else None)
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(title, fontsize=9)
    return fig
