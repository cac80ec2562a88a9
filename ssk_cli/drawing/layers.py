"""Choosing layers of a drawing (``--layer``): by colour, index or name."""

from __future__ import annotations

import numpy as np

from ..artifacts import Strokes
from ..errors import UsageError
from . import svg_geom as G


def _matches(spec: str, index: int, color: str, name: str) -> bool:
    text = spec.strip()
    if text.lstrip("-").isdigit():
        return int(text) == index
    if text.startswith("#"):
        try:
            return G.parse_color(text) == color
        except G.ValueSyntaxError:
            return False
    return text == name or text.lower() == name.lower()


def layer_table(strokes: Strokes) -> str:
    """``0 #ff0000 'Layer 1', 1 ...``: the layers as --layer can name them."""
    names = strokes.layer_name or strokes.layer_color
    return ", ".join(f"{i} {c} '{n}'" for i, (c, n) in enumerate(zip(strokes.layer_color, names)))


def select_layers(strokes: Strokes, specs: list[str] | None) -> Strokes:
    """The strokes of the layers any of ``specs`` names: a colour ``#rrggbb`` (or ``#rgb``), a
    0-based layer index, or a layer name (an Inkscape layer label; case-insensitive). Layers
    keep their order and are renumbered. A spec naming no layer is a UsageError."""
    if not specs:
        return strokes
    names = list(strokes.layer_name or strokes.layer_color)
    keep = np.zeros(len(strokes.layer_color), dtype=bool)
    for spec in specs:
        hit = [i for i, (c, n) in enumerate(zip(strokes.layer_color, names)) if _matches(spec, i, c, n)]
        if not hit:
            raise UsageError(f"`layers` '{spec}' names no layer of the drawing; its layers are "
                             f"{layer_table(strokes)}")
        keep[hit] = True
    if keep.all():
        return strokes
    new_index = np.cumsum(keep) - 1
    stroke_keep = keep[strokes.stroke_layer]
    seg_keep = stroke_keep[strokes.segment_stroke]
    stroke_new = np.cumsum(stroke_keep) - 1
    return strokes.replace(segments=strokes.segments[seg_keep],
                           segment_stroke=stroke_new[strokes.segment_stroke[seg_keep]],
                           segment_pressure=strokes.segment_pressure[seg_keep],
                           stroke_layer=new_index[strokes.stroke_layer[stroke_keep]],
                           layer_color=[c for c, k in zip(strokes.layer_color, keep) if k],
                           layer_name=[n for n, k in zip(names, keep) if k]).validate()
