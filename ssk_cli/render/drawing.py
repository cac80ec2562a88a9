"""Pictures of 2-D drawings: ``strokes`` and ``points`` artifacts (axes in millimetres)."""

from __future__ import annotations

import numpy as np

#: figure width, inches; the height follows the drawing's aspect ratio (clamped)
FIGURE_WIDTH = 8.0
#: below this many points the points view also marks each point
DOT_LIMIT = 2000
PEN_UP_COLOR = "#9a9a9a"
#: strokes whose colour is lighter than this (relative luminance, 0..1) get a dark outline
LIGHT_LUMINANCE = 0.8
OUTLINE_COLOR = "#5a5a5a"
#: most layers listed one by one in the legend
LEGEND_LAYERS = 12


def luminance(color: str) -> float:
    """Relative luminance (WCAG, 0 black .. 1 white) of a colour ``#rrggbb``."""
    from matplotlib.colors import to_rgb

    rgb = np.asarray(to_rgb(color))
    linear = np.where(rgb <= 0.03928, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return float(linear @ [0.2126, 0.7152, 0.0722])


def light_outline(width: float):
    """Path effect that draws a thin dark outline under a light line (white on white)."""
    from matplotlib import patheffects

    return [patheffects.Stroke(linewidth=width + 1.0, foreground=OUTLINE_COLOR), patheffects.Normal()]


def layer_legend(ax, layer_color: list, layer_name: list | None, counts: np.ndarray,
                 pen_up: tuple[int, float] | None = None, unit: str = "stroke") -> None:
    """Legend of the layers (colour, name, count of ``unit``; light colours outlined) and,
    when given as (count, metres), the pen-up moves."""
    unit = unit.rstrip("s")
    from matplotlib.lines import Line2D

    names = layer_name if layer_name and len(layer_name) == len(layer_color) else layer_color
    handles = []
    for i, (color, name) in enumerate(zip(layer_color, names)):
        if i == LEGEND_LAYERS:
            rest = len(layer_color) - LEGEND_LAYERS
            handles.append(Line2D([], [], color="none", label=f"+ {rest} more layers"))
            break
        label = f"{i}: {name}" if name == color else f"{i}: {name} ({color})"
        n = int(counts[i])
        line = Line2D([], [], color=color, lw=2.0, label=f"{label}, {n} {unit}{'s' if n != 1 else ''}")
        if luminance(color) > LIGHT_LUMINANCE:
            line.set_path_effects(light_outline(2.0))
        handles.append(line)
    if pen_up is not None:
        handles.append(Line2D([], [], color=PEN_UP_COLOR, lw=0.8, ls="--",
                              label=f"pen-up moves: {pen_up[0]}, {pen_up[1]:.3f} m"))
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)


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

    fig = Figure(figsize=figure_size(width, height))
    ax = fig.add_subplot(1, 1, 1)
    mm = xy * 1e3
    lines = _stroke_polylines(mm, stroke)
    ids = np.unique(stroke) if len(stroke) else np.array([], dtype=int)
    colors = [layer_color[stroke_layer[i]] if len(layer_color) else "#000000" for i in ids]
    # a one-point stroke (a dot) is drawn as a marker; light colours get a dark outline
    # underneath, so white on white still shows
    light = {c for c in set(colors) if luminance(c) > LIGHT_LUMINANCE}
    if light:
        ax.add_collection(LineCollection([ln for c, ln in zip(colors, lines) if len(ln) > 1 and c in light],
                                         colors=OUTLINE_COLOR, linewidths=1.8, capstyle="round",
                                         joinstyle="round"))
    ax.add_collection(LineCollection([ln for ln in lines if len(ln) > 1],
                                     colors=[c for c, ln in zip(colors, lines) if len(ln) > 1],
                                     linewidths=0.8, capstyle="round", joinstyle="round"))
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
    if len(layer_color):
        counts = np.bincount(np.asarray(stroke_layer, dtype=int), minlength=len(layer_color))
        layer_legend(ax, list(layer_color), layer_name, counts, moves_info)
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
    default = (f"strokes: {art.n_strokes} strokes, {len(art.segments)} segments, "
               f"{len(art.layer_color)} layers, {art.width * 1e3:.1f} x {art.height * 1e3:.1f} mm")
    return _draw(xy, stroke, art.stroke_layer, art.layer_color, art.width, art.height,
                 title or default, pen_up, dots=False, layer_name=art.layer_name)


def render_points(art, *, pen_up: bool = False, title: str | None = None, **_ignored):
    """Figure of a :class:`~ssk_cli.artifacts.Points`: the polylines through the drawing points,
    coloured by layer, with the points marked when there are few."""
    n_strokes = len(np.unique(art.stroke))
    default = (f"points: {len(art.xy)} points, {n_strokes} strokes, {len(art.layer_color)} layers, "
               f"{art.width * 1e3:.1f} x {art.height * 1e3:.1f} mm")
    return _draw(art.xy, art.stroke, art.stroke_layer, art.layer_color, art.width, art.height,
                 title or default, pen_up, dots=len(art.xy) <= DOT_LIMIT)
