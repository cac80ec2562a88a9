"""Pictures of 2-D drawings: ``strokes`` and ``points`` artifacts (axes in millimetres)."""

from __future__ import annotations

import numpy as np

from .style import plural

#: figure width, inches; the height follows the drawing's aspect ratio (clamped)
FIGURE_WIDTH = 8.0
#: below this many points the points view also marks each point
DOT_LIMIT = 2000
PEN_UP_COLOR = "#9a9a9a"


def figure_size(width: float, height: float) -> tuple[float, float]:
    """(w, h) inches of the figure for a drawing of width × height metres."""
    aspect = height / width if width > 0 and height > 0 else 1.0
    return FIGURE_WIDTH, float(np.clip(FIGURE_WIDTH * aspect, 3.0, 12.0)) + 0.6


def _stroke_polylines(xy: np.ndarray, stroke: np.ndarray) -> list[np.ndarray]:
    """Split points (N, 2) into per-stroke polylines by the non-decreasing ``stroke``."""
    if len(xy) == 0:
        return []
    cuts = np.flatnonzero(np.diff(stroke)) + 1
    return np.split(xy, cuts)


def _draw(xy: np.ndarray, stroke: np.ndarray, stroke_layer: np.ndarray, layer_color: list,
          width: float, height: float, title: str, pen_up: bool, dots: bool, layer_name: list | None = None):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from .style import layer_handles, outline_if_light

    fig = Figure(figsize=figure_size(width, height))
    ax = fig.add_subplot(1, 1, 1)
    mm = xy * 1e3
    lines = _stroke_polylines(mm, stroke)
    ids = np.unique(stroke) if len(stroke) else np.array([], dtype=int)
    colors = [layer_color[stroke_layer[i]] if len(layer_color) else "#000000" for i in ids]
    # a one-point stroke (a dot) is drawn as a marker
    drawn = LineCollection([ln for ln in lines if len(ln) > 1],
                           colors=[c for c, ln in zip(colors, lines) if len(ln) > 1],
                           linewidths=0.8, capstyle="round", joinstyle="round")
    outline_if_light(drawn, colors, 0.8)
    ax.add_collection(drawn)
    single = [i for i, ln in enumerate(lines) if len(ln) == 1]
    if single:
        pts = np.vstack([lines[i] for i in single])
        ax.scatter(pts[:, 0], pts[:, 1], s=6, c=[colors[i] for i in single], linewidths=0)
    if dots and len(mm):
        ax.scatter(mm[:, 0], mm[:, 1], s=4, c=[layer_color[stroke_layer[s]] for s in stroke],
                   linewidths=0, alpha=0.7)
    moves_info = None
    if pen_up and len(lines) > 1:
        moves = [np.array([a[-1], b[0]]) for a, b in zip(lines[:-1], lines[1:])]
        ax.add_collection(LineCollection(moves, colors=PEN_UP_COLOR, linewidths=0.6,
                                         linestyles="dashed"))
        moves_info = (len(moves), float(sum(np.linalg.norm(m[1] - m[0]) for m in moves)) * 1e-3)
    w_mm, h_mm = width * 1e3, height * 1e3
    if len(mm):
        lo = np.minimum(mm.min(axis=0), 0.0)
        hi = np.maximum(mm.max(axis=0), [w_mm, h_mm])
    else:
        lo, hi = np.zeros(2), np.array([max(w_mm, 1.0), max(h_mm, 1.0)])
    pad = 0.02 * max(hi - lo) if np.any(hi > lo) else 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.add_patch(Rectangle((0, 0), w_mm, h_mm, fill=False, edgecolor="#d0d0d0",
                                              linewidth=0.6, linestyle=":"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    handles = layer_handles(np.asarray(stroke_layer)[ids] if len(ids) else [], layer_color, layer_name,
                            PEN_UP_COLOR if moves_info else None, pen_up=moves_info)
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)
    ax.set_title(title, fontsize=10)
    return fig


def render_strokes(art, *, pen_up: bool = False, title: str | None = None, **_ignored):
    """Figure of a :class:`~ssk_cli.artifacts.Strokes`: the curves (finely sampled), coloured by
    layer; ``pen_up`` draws the moves between strokes dashed grey."""
    from ..drawing.sample import sample_strokes

    size = max(art.width, art.height, 1e-3)
    if len(art.segments):
        pts = sample_strokes(art, tolerance=size * 2e-4, max_spacing=size / 50)
        xy, stroke = pts.xy, pts.stroke
    else:
        xy, stroke = np.zeros((0, 2)), np.zeros(0, dtype=int)
    default = (f"Drawing: {plural(art.n_strokes, 'stroke')} ({plural(len(art.segments), 'curve segment')}) in "
               f"{plural(len(art.layer_color), 'layer')}, {art.width * 1e3:.1f} × {art.height * 1e3:.1f} mm")
    return _draw(xy, stroke, art.stroke_layer, art.layer_color, art.width, art.height,
                 title or default, pen_up, dots=False, layer_name=art.layer_name)


def render_points(art, *, pen_up: bool = False, title: str | None = None, **_ignored):
    """Figure of a :class:`~ssk_cli.artifacts.Points`: the polylines through the drawing points,
    coloured by layer, with the points marked when there are few."""
    n_strokes = len(np.unique(art.stroke))
    default = (f"Drawing sampled: {plural(len(art.xy), 'point')} in {plural(n_strokes, 'stroke')}, "
               f"{plural(len(art.layer_color), 'layer')}, {art.width * 1e3:.1f} × {art.height * 1e3:.1f} mm")
    return _draw(art.xy, art.stroke, art.stroke_layer, art.layer_color, art.width, art.height,
                 title or default, pen_up, dots=len(art.xy) <= DOT_LIMIT)
