"""Test drawings of the paper's Table III / Fig. 11: fractal curves written as SVG.

Kinds and defaults (sizes from Table III; stroke counts are our reading of it):

``grid``       384 × 216 mm, order 5. A Hilbert curve of order n fills the square of side
               min(W, H) at the centre of the canvas (one stroke through the centres of its
               2^n × 2^n cells); a square grid of the same cell size covers the whole canvas,
               one stroke per grid line. Defaults: 57 vertical + 33 horizontal lines + the
               curve = 91 strokes (Table III: 95) and about 7,000 points at the default 5 mm
               spacing (Table III: 6,930), so the cell size (6.75 mm) is close to the paper's.
``hilbert``    216 × 216 mm, order 5: the Hilbert curve alone, one stroke, 4^n cells visited.
``arrowhead``  432 × 216 mm, order 7: the Sierpiński arrowhead curve (3^n unit steps) in the
               largest equilateral triangle that fits the canvas, centred. Table III counts 12
               strokes but the paper does not say where the pen lifted, so the curve is cut
               into 12 runs of (nearly) equal step count; at order 7 its 2,187 steps of 1.95 mm
               give about 2,200 points (Table III: 2,360).
``snowflake``  384 × 192 mm, order 5: the Koch snowflake (3·4^n edges) in the largest size
               that fits, centred. Its 12 strokes are the natural pieces: each of the 3 sides
               of order n is 4 Koch curves of order n − 1 that meet at the 12 tips and notches
               of the order-1 star (Table III: 12 strokes; 3,072 edges ≈ 3,100 points vs 4,128).

All geometry is in paper space (x right, y up, metres, origin at the canvas's lower-left
corner); the SVG is written in millimetres with a matching viewBox, black, no fill.
"""

from __future__ import annotations

import math

import numpy as np

from .. import tolerances
from ..errors import UsageError

#: kind -> (default size (W, H) metres, default order, allowed order range)
PATTERNS = {
    "grid": ((0.384, 0.216), 5, (1, 9)),
    "hilbert": ((0.216, 0.216), 5, (1, 10)),
    "arrowhead": ((0.432, 0.216), 7, (1, 11)),
    "snowflake": ((0.384, 0.192), 5, (0, 8)),
}
ARROWHEAD_STROKES = 12
STROKE_WIDTH_MM = 0.5


def _check(kind: str, size, order):
    if kind not in PATTERNS:
        raise UsageError(f"unknown pattern '{kind}'; choose one of {', '.join(PATTERNS)}")
    default_size, default_order, (lo, hi) = PATTERNS[kind]
    size = default_size if size is None else tuple(float(v) for v in size)
    if len(size) != 2 or not all(math.isfinite(v) and v > 0 for v in size):
        raise UsageError(f"pattern size must be two positive lengths (width, height) in metres, got {size}")
    if max(size) > tolerances.PLAUSIBLE_COORDINATE:
        raise UsageError(f"pattern size {size[0]:g},{size[1]:g} m: a drawing is at most "
                         f"{tolerances.PLAUSIBLE_COORDINATE:g} m wide or high (sizes are metres)")
    order = default_order if order is None else order
    if not isinstance(order, (int, np.integer)) or not lo <= order <= hi:
        raise UsageError(f"`order` for '{kind}' must be an integer in [{lo}, {hi}], got {order}")
    return size, int(order)


# ----------------------------------------------------------------------------------------
# the curves, in their own unit coordinates
def hilbert_cells(order: int) -> np.ndarray:
    """Cells (4^n, 2) int of the Hilbert curve of order n, in visiting order.

    Consecutive cells are 4-neighbours; the curve starts at (0, 0) and ends at (2^n − 1, 0).
    """
    d = np.arange(4 ** order)
    x = np.zeros_like(d)
    y = np.zeros_like(d)
    t = d.copy()
    s = 1
    while s < 2 ** order:
        rx = 1 & (t // 2)
        ry = 1 & (t ^ rx)
        flip = (ry == 0) & (rx == 1)
        x = np.where(flip, s - 1 - x, x)
        y = np.where(flip, s - 1 - y, y)
        x, y = np.where(ry == 0, y, x), np.where(ry == 0, x, y)
        x, y = x + s * rx, y + s * ry
        t //= 4
        s *= 2
    return np.column_stack([x, y])


def arrowhead_vertices(order: int) -> np.ndarray:
    """Vertices (3^n + 1, 2) of the Sierpiński arrowhead curve with unit steps.

    L-system A → B−A−B, B → A+B+A, turns of 60°. Returned rotated so that it runs from
    (0, 0) to (2^n, 0) with the triangle above the base.
    """
    # tokens: 0 = A, 1 = B (draw a unit step), 2 = + (turn +60°), 3 = − (turn −60°)
    rules = np.array([[1, 3, 0, 3, 1], [0, 2, 1, 2, 0], [2, -1, -1, -1, -1], [3, -1, -1, -1, -1]])
    tokens = np.array([0])
    for _ in range(order):
        tokens = rules[tokens].ravel()
        tokens = tokens[tokens >= 0]
    turn = np.where(tokens == 2, 1, np.where(tokens == 3, -1, 0))
    heading = np.cumsum(turn)[tokens < 2]              # heading of each step, in 60° units
    angle = heading * (math.pi / 3)
    steps = np.column_stack([np.cos(angle), np.sin(angle)])
    verts = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    end = verts[-1]
    rot = -math.atan2(end[1], end[0])
    c, s = math.cos(rot), math.sin(rot)
    verts = verts @ np.array([[c, s], [-s, c]])
    if verts[:, 1].mean() < 0:
        verts[:, 1] = -verts[:, 1]
    verts[np.abs(verts) < 1e-9] = 0.0
    return verts


def koch_snowflake(order: int) -> np.ndarray:
    """Closed vertex loop (3·4^n + 1, 2) of the Koch snowflake on a unit-side triangle.

    Counter-clockwise; the bumps point outwards. Vertices 0, 4^n and 2·4^n are the corners of
    the order-0 triangle.
    """
    h = math.sqrt(3) / 2
    loop = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, h], [0.0, 0.0]])
    for _ in range(order):
        a, d = loop[:-1], np.diff(loop, axis=0)
        outward = np.column_stack([d[:, 1], -d[:, 0]])  # right of a ccw edge
        apex = a + d / 2 + outward * (math.sqrt(3) / 6)
        new = np.stack([a, a + d / 3, apex, a + 2 * d / 3], axis=1).reshape(-1, 2)
        loop = np.vstack([new, loop[-1:]])
    return loop


# ----------------------------------------------------------------------------------------
def pattern_polylines(kind: str, *, size=None, order=None) -> tuple[list[np.ndarray], tuple[float, float]]:
    """Strokes of a test drawing as polylines: ``([ (n_i, 2) float metres ...], (W, H))``.

    Paper space, origin at the canvas's lower-left corner; see the module doc for the kinds.
    size : (width, height) metres (default: Table III); order : recursion depth.
    """
    (width, height), order = _check(kind, size, order)
    if kind in ("grid", "hilbert"):
        side = min(width, height)
        cell = side / 2 ** order
        x0, y0 = (width - side) / 2, (height - side) / 2
        curve = (hilbert_cells(order) + 0.5) * cell + [x0, y0]
        if kind == "hilbert":
            return [curve], (width, height)
        kx = np.arange(-math.floor(x0 / cell + 1e-9), math.floor((width - x0) / cell + 1e-9) + 1)
        ky = np.arange(-math.floor(y0 / cell + 1e-9), math.floor((height - y0) / cell + 1e-9) + 1)
        xs, ys = x0 + kx * cell, y0 + ky * cell
        lines = []
        for i, y in enumerate(ys):  # boustrophedon: the pen-up moves stay short
            ends = [xs[0], xs[-1]] if i % 2 == 0 else [xs[-1], xs[0]]
            lines.append(np.array([[ends[0], y], [ends[1], y]]))
        for i, x in enumerate(xs):
            ends = [ys[-1], ys[0]] if i % 2 == 0 else [ys[0], ys[-1]]
            lines.append(np.array([[x, ends[0]], [x, ends[1]]]))
        return lines + [curve], (width, height)
    if kind == "arrowhead":
        unit = arrowhead_vertices(order)                  # base 2^n, height 2^n·√3/2
        side = min(width, height * 2 / math.sqrt(3))
        scale = side / 2 ** order
        verts = unit * scale + [(width - side) / 2, (height - side * math.sqrt(3) / 2) / 2]
        n_strokes = min(ARROWHEAD_STROKES, len(verts) - 1)
        cuts = np.linspace(0, len(verts) - 1, n_strokes + 1).round().astype(int)
        return [verts[a:b + 1] for a, b in zip(cuts[:-1], cuts[1:])], (width, height)
    # snowflake
    loop = koch_snowflake(order)
    lo, hi = loop.min(axis=0), loop.max(axis=0)
    scale = min(width / (hi[0] - lo[0]), height / (hi[1] - lo[1]))
    verts = (loop - (lo + hi) / 2) * scale + [width / 2, height / 2]
    pieces = 3 * 4 ** min(order, 1)
    step = (len(verts) - 1) // pieces
    return [verts[i * step:(i + 1) * step + 1] for i in range(pieces)], (width, height)


def polylines_to_svg(polylines: list[np.ndarray], width: float, height: float,
                     color: str = "#000000") -> str:
    """SVG text of polylines (paper space, metres, y up): millimetre user units, y down."""
    w_mm, h_mm = width * 1e3, height * 1e3
    paths = []
    for line in polylines:
        mm = np.column_stack([line[:, 0] * 1e3, h_mm - line[:, 1] * 1e3])
        coords = [f"{_num(x)},{_num(y)}" for x, y in mm]
        paths.append(f'    <path d="M{coords[0]} L' + " ".join(coords[1:]) + '"/>')
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{_num(w_mm)}mm" height="{_num(h_mm)}mm" '
        f'viewBox="0 0 {_num(w_mm)} {_num(h_mm)}">\n'
        f'  <g fill="none" stroke="{color}" stroke-width="{STROKE_WIDTH_MM}" '
        'stroke-linecap="round" stroke-linejoin="round">\n'
        + "\n".join(paths) + "\n  </g>\n</svg>\n")


def _num(value: float) -> str:
    text = f"{value:.4f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def make_pattern(kind: str, *, size=None, order=None) -> str:
    """SVG text of the test drawing ``kind`` (see module doc); size (W, H) metres, order int."""
    polylines, (width, height) = pattern_polylines(kind, size=size, order=order)
    return polylines_to_svg(polylines, width, height)
