"""Polylines in paper metres → ordered, simplified cubic Bézier strokes (one layer per pen)."""

from __future__ import annotations

import numpy as np

from ...artifacts import Strokes


def simplify_polyline(polyline: np.ndarray, tolerance: float) -> np.ndarray:
    """Ramer–Douglas–Peucker (``pen.simplify``): the vertices kept, every dropped one within
    ``tolerance`` metres of the result; polyline (n, 2) → (m, 2), ends kept."""
    from ..pen import simplify

    if len(polyline) <= 2:
        return polyline
    samples = np.column_stack([polyline, np.zeros(len(polyline))])
    return polyline[simplify(samples, tolerance, 1.0)]


def order_polylines(polylines: list[np.ndarray]) -> list[np.ndarray]:
    """The polylines in a short drawing order (pen-up travel), each maybe reversed: greedy
    nearest end from the paper origin + 2-opt over stroke ends (:func:`tour.order_items`)."""
    from .tour import order_items

    if len(polylines) < 2:
        return list(polylines)
    ends = np.stack([np.stack([p[0], p[-1]]) for p in polylines])
    order, flip = order_items(ends)
    return [polylines[i][::-1] if f else polylines[i] for i, f in zip(order, flip)]


def pen_up_travel(polylines: list[np.ndarray]) -> float:
    """Pen-up travel from the paper origin through the polylines in their order, metres."""
    if not polylines:
        return 0.0
    starts = np.array([p[0] for p in polylines])
    stops = np.array([p[-1] for p in polylines])
    return float(np.linalg.norm(starts[0]) + np.linalg.norm(starts[1:] - stops[:-1], axis=1).sum())


def ink_length(polylines: list[np.ndarray]) -> float:
    """Pen-down length of the polylines, metres."""
    return float(sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in polylines))


def to_strokes(layers: list[tuple[str, list[np.ndarray]]], width: float, height: float) -> Strokes:
    """Strokes of ``layers`` [(#rrggbb, polylines (n_i, 2) metres)], each polyline one stroke of
    straight cubics (control points at 1/3 and 2/3); a one-point polyline is a dot (a
    zero-length cubic). Pressure 1 everywhere."""
    segments, seg_stroke, stroke_layer = [], [], []
    stroke = 0
    for index, (_, polylines) in enumerate(layers):
        for p in polylines:
            p = np.asarray(p, dtype=np.float64)
            if len(p) == 1:
                p = np.repeat(p, 2, axis=0)
            a, b = p[:-1], p[1:]
            segments.append(np.stack([a, a + (b - a) / 3.0, b - (b - a) / 3.0, b], axis=1))
            seg_stroke.append(np.full(len(a), stroke, dtype=np.int64))
            stroke_layer.append(index)
            stroke += 1
    seg = np.concatenate(segments) if segments else np.zeros((0, 4, 2))
    return Strokes(segments=seg, segment_stroke=np.concatenate(seg_stroke) if seg_stroke else np.zeros(0, np.int64),
                   segment_pressure=np.ones((len(seg), 2)), stroke_layer=np.asarray(stroke_layer, dtype=np.int64),
                   layer_color=[c for c, _ in layers], layer_name=[f"pen {i + 1} {c}" for i, (c, _) in enumerate(layers)],
                   width=float(width), height=float(height), source="raster").validate()
