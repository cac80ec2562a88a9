"""What every picture shares: plain-word counts, 3-D axes that read the right way round, colour
bars with a fixed, stated range and an overflow mark, and legend entries for every mark."""

from __future__ import annotations

import numpy as np

from ..words import plural  # noqa: F401  (the pictures' plain-word counts)

#: colour of values above a colour bar's fixed range
OVER_COLOR = "#ff00ff"


def label_3d_axes(ax, lo, hi, unit: str = "m") -> None:
    """x/y/z labels of a 3-D axes box spanning ``lo``..``hi`` (3,) metres; the z label upright
    (matplotlib turns it with the view, which can mirror it), and few ticks on thin sides."""
    from matplotlib.ticker import MaxNLocator

    span = np.maximum(np.asarray(hi, float) - np.asarray(lo, float), 1e-12)
    for axis, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), span):
        bins = int(np.clip(round(5 * extent / span.max()), 2, 5))    # a 10 cm side of a 2 m wall: 2 ticks
        axis.set_major_locator(MaxNLocator(bins))
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.zaxis.set_rotate_label(False)
    ax.set_zlabel(f"z ({unit})", rotation=90)


def fixed_cmap(name: str = "viridis"):
    """A copy of colormap ``name`` whose values above the range are :data:`OVER_COLOR`."""
    from matplotlib import colormaps

    return colormaps[name].with_extremes(over=OVER_COLOR)


def colorbar_fixed(fig, mappable, ax, *, quantity: str, unit: str, top: float, largest: float, **kw):
    """A colour bar for ``mappable`` on the fixed range 0..``top``, saying so; with an overflow
    triangle (in :data:`OVER_COLOR`) when the ``largest`` value is above ``top``."""
    over = largest > top
    label = f"{quantity} ({unit})\nfixed range 0–{top:g} {unit}"
    if over:
        label += f"; magenta: above it (up to {largest:.1f} {unit})"
    kw.setdefault("shrink", 0.7)
    return fig.colorbar(mappable, ax=ax, extend="max" if over else "neither", label=label, **kw)


def plain(text: str, limit: int = 200) -> str:
    """``text`` as matplotlib shows it literally: '$' escaped (no mathtext parsing, which
    fails on an unbalanced or unknown command), cut to ``limit`` characters."""
    text = str(text)
    if len(text) > limit:
        text = text[:limit - 1] + "…"
    return text.replace("$", r"\$")


def proxy_line(color, *, lw: float = 1.5, ls: str = "-", marker: str | None = None, label: str):
    """A legend handle for a mark that has no artist of its own in the legend; ``label`` is
    plain text (:func:`plain`: a '$' in a layer name is a dollar sign, not mathtext)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], color=color, lw=lw, ls=ls, marker=marker, label=plain(label),
                  markersize=6 if marker else 0)


#: colours lighter than this (relative luminance, 0..1) get a dark outline on the white page
LIGHT_LUMINANCE = 0.8
OUTLINE_COLOR = "#5a5a5a"
#: most layers listed one by one in a legend
LEGEND_LAYERS = 12


def luminance(color) -> float:
    """Relative luminance (WCAG, 0 black .. 1 white) of a matplotlib colour (``#rrggbb``)."""
    from matplotlib.colors import to_rgb

    rgb = np.asarray(to_rgb(color))
    linear = np.where(rgb <= 0.03928, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return float(linear @ [0.2126, 0.7152, 0.0722])


def is_light(color) -> bool:
    """True for a colour that hardly shows on white (luminance above :data:`LIGHT_LUMINANCE`)."""
    return luminance(color) > LIGHT_LUMINANCE


def light_outline(width: float) -> list:
    """Path effects that draw a thin dark outline under a line of ``width`` points."""
    from matplotlib import patheffects

    return [patheffects.Stroke(linewidth=width + 1.2, foreground=OUTLINE_COLOR), patheffects.Normal()]


def outline_if_light(artist, colors, width: float) -> None:
    """Give ``artist``'s lines a thin dark outline when any of ``colors`` is light, so that
    white or yellow strokes stay visible on the white page."""
    if any(is_light(c) for c in colors):
        artist.set_path_effects(light_outline(width))


def layer_handles(layers, layer_color, layer_name=None, pen_up_color: str | None = None, *,
                  unit: str = "stroke", pen_up: tuple[int, float] | None = None) -> list:
    """Legend handles: one per layer used by ``layers`` (the layer of each stroke, run or ink
    sample: its 0-based number as ``--layer`` takes it, colour, name and how many ``unit``s;
    light colours outlined; at most :data:`LEGEND_LAYERS`) and, with ``pen_up_color``, the
    dashed pen-up moves (with ``pen_up`` = (count, metres): how many and how long)."""
    layers = np.asarray(layers, dtype=np.int64).ravel()
    used = sorted({int(k) for k in layers})
    counts = np.bincount(layers[layers >= 0], minlength=max(used, default=0) + 1) if len(layers) else []
    handles = []
    for i, k in enumerate(used):
        if i == LEGEND_LAYERS:
            handles.append(proxy_line("none", label=f"+ {plural(len(used) - LEGEND_LAYERS, 'more layer')}"))
            break
        color = layer_color[k] if 0 <= k < len(layer_color) else "#000000"
        name = layer_name[k] if layer_name is not None and 0 <= k < len(layer_name) and layer_name[k] else ""
        name = "" if name.lower() == color.lower() else name
        label = f"layer {k} {color}" + (f" ({name})" if name else "") + f": {plural(int(counts[k]), unit)}"
        handle = proxy_line(color, lw=2.0, label=label)
        if is_light(color):
            handle.set_path_effects(light_outline(2.0))
        handles.append(handle)
    if pen_up_color is not None:
        handles.append(pen_up_handle(pen_up_color, pen_up))
    return handles


def pen_up_handle(color, moves: tuple[int, float] | None = None):
    """The legend handle of the dashed pen-up moves; ``moves`` = (count, metres) says how many
    and how long."""
    label = "pen-up moves" + (f": {moves[0]:,}, {moves[1]:.3f} m" if moves is not None else "")
    return proxy_line(color, lw=0.8, ls="--", label=label)
