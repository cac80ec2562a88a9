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
    for axis, name, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz", span):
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


def proxy_line(color, *, lw: float = 1.5, ls: str = "-", marker: str | None = None, label: str):
    """A legend handle for a mark that has no artist of its own in the legend."""
    from matplotlib.lines import Line2D

    return Line2D([], [], color=color, lw=lw, ls=ls, marker=marker, label=label,
                  markersize=6 if marker else 0)


def is_light(color) -> bool:
    """True for a colour that hardly shows on white (relative luminance above 0.75)."""
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(color)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.75


def outline_if_light(collection, colors, width: float) -> None:
    """Give ``collection``'s lines a thin grey outline when any of ``colors`` is light, so that
    white or yellow strokes stay visible on the white page."""
    if any(is_light(c) for c in colors):
        from matplotlib import patheffects

        collection.set_path_effects([patheffects.Stroke(linewidth=width + 1.2, foreground="#8a8a8a"),
                                     patheffects.Normal()])


def layer_handles(stroke_layer, layer_color, layer_name=None, pen_up_color: str | None = None) -> list:
    """Legend handles: one per layer used by ``stroke_layer`` (its number, colour and name) and,
    with ``pen_up_color``, the dashed pen-up moves."""
    used = sorted({int(k) for k in np.asarray(stroke_layer).ravel()})
    handles = []
    for k in used:
        color = layer_color[k] if 0 <= k < len(layer_color) else "#000000"
        name = layer_name[k] if layer_name is not None and k < len(layer_name) and layer_name[k] else ""
        name = "" if name.lower() == color.lower() else name
        handle = proxy_line(color, lw=2.0, label=f"layer {k + 1} {color}" + (f" ({name})" if name else ""))
        if is_light(color):
            from matplotlib import patheffects

            handle.set_path_effects([patheffects.Stroke(linewidth=3.2, foreground="#8a8a8a"), patheffects.Normal()])
        handles.append(handle)
    if pen_up_color is not None:
        handles.append(proxy_line(pen_up_color, lw=0.8, ls="--", label="pen-up moves"))
    return handles
