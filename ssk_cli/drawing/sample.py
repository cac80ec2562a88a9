"""Bézier strokes → drawing points D (paper §IV-A: de Casteljau's algorithm).

Every cubic segment is cut by de Casteljau's construction, all segments at once, level by
level, until each piece is *flat*: the exact largest distance between the piece and its
chord (:func:`flatness`, a two-sided Hausdorff bound) is within ``tolerance``. A piece that
is not flat is cut into as many equal parameter spans as its flatness and length call for
(not just halved), so the point count stays close to the minimum. Flat pieces longer than
``max_spacing`` are then cut into the fewest equal-length steps that fit (the cut points are
on the curve, placed by arc length, each step checked flat again). Pressure is interpolated
linearly in the parameter.
"""

from __future__ import annotations

import math

import numpy as np

from .. import tolerances
from ..artifacts import Points, Strokes
from ..errors import EmptyInputError, InputError, UsageError

#: subdivision levels before a piece is accepted whatever its flatness
MAX_LEVELS = 40
#: most pieces one piece is cut into at one level
MAX_SPLIT = 4096
#: consecutive points of a stroke closer than this are one point, metres
DUPLICATE_DISTANCE = 1e-12
#: samples per piece used to measure its arc length when it must be cut to max_spacing
LENGTH_SAMPLES = 16


def bernstein_range(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact (min, max) over t in [0, 1] of cubic Bernstein polynomials with coefficients
    ``c`` (..., 4): at the ends or where the derivative (a quadratic) vanishes."""
    c0, c1, c2, c3 = (c[..., i] for i in range(4))
    # derivative / 3 = a t^2 + b t + d
    a = -c0 + 3 * c1 - 3 * c2 + c3
    b = 2 * (c0 - 2 * c1 + c2)
    d = c1 - c0
    # stable roots q/a and d/q; candidates that are no extremes are still values of the
    # polynomial on [0, 1] once clipped, so they cannot spoil the range
    disc = np.sqrt(np.maximum(b * b - 4 * a * d, 0.0))
    q = -0.5 * (b + np.where(b >= 0, disc, -disc))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r1 = np.where(a != 0, q / a, 0.0)
        r2 = np.where(q != 0, d / q, 0.0)
    t = np.stack([np.zeros_like(r1), np.ones_like(r1), np.clip(np.nan_to_num(r1), 0, 1),
                  np.clip(np.nan_to_num(r2), 0, 1)], axis=-1)
    u = 1 - t
    val = (u ** 3 * c0[..., None] + 3 * u * u * t * c1[..., None]
           + 3 * u * t * t * c2[..., None] + t ** 3 * c3[..., None])
    return val.min(axis=-1), val.max(axis=-1)


def flatness(pieces: np.ndarray) -> np.ndarray:
    """Hausdorff distance bound between each cubic and its chord, metres.

    pieces : (m, 4, 2) → (m,). In the chord's frame the curve's offset d(t) and its position
    along the chord a(t) are cubic Bernstein polynomials with coefficients (0, d1, d2, 0)
    and (0, a1, a2, |chord|), so their exact ranges give the largest offset and any overshoot
    past the chord's ends; the bound is √(offset² + overshoot²). The other direction needs no
    extra term: a(t) runs continuously from 0 to |chord|, so every chord point has a curve
    point at most the largest offset away. A closed piece (zero chord) is bounded by its
    control points' distance to its end point.
    """
    p0 = pieces[:, :1]
    rel = pieces - p0                                          # (m, 4, 2), rel[:, 0] = 0
    chord = rel[:, 3]
    length = np.linalg.norm(chord, axis=1)
    closed = length <= 1e-300
    u = chord / np.where(closed, 1.0, length)[:, None]
    normal = np.column_stack([-u[:, 1], u[:, 0]])
    along = np.einsum("mkj,mj->mk", rel, u)
    across = np.einsum("mkj,mj->mk", rel, normal)
    lo_d, hi_d = bernstein_range(across)
    lo_a, hi_a = bernstein_range(along)
    offset = np.maximum(-lo_d, hi_d)
    overshoot = np.maximum(0.0, np.maximum(-lo_a, hi_a - length))
    bound = np.hypot(offset, overshoot)
    return np.where(closed, np.linalg.norm(rel, axis=2).max(axis=1), bound)


def control_length(pieces: np.ndarray) -> np.ndarray:
    """Length of each control polygon (m,) — an upper bound of the arc length, metres."""
    return np.linalg.norm(np.diff(pieces, axis=1), axis=2).sum(axis=1)


def evaluate(segments: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of cubics ``segments`` (m, 4, 2) at parameters ``t`` (m, j) → (m, j, 2)."""
    u = 1.0 - t
    basis = np.stack([u ** 3, 3 * u * u * t, 3 * u * t * t, t ** 3], axis=-1)  # (m, j, 4)
    return np.einsum("mjk,mkd->mjd", basis, segments)


def blossom(segments: np.ndarray, u1: np.ndarray, u2: np.ndarray, u3: np.ndarray) -> np.ndarray:
    """Polar form f(u1, u2, u3) of cubics ``segments`` (m, 4, 2), parameters (m,) → (m, 2)."""
    pts = segments
    for u in (u1, u2, u3):
        pts = (1.0 - u)[:, None, None] * pts[:, :-1] + u[:, None, None] * pts[:, 1:]
    return pts[:, 0]


def subsegment(segments: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Control points (m, 4, 2) of each cubic restricted to [a, b] (blossoming)."""
    return np.stack([blossom(segments, a, a, a), blossom(segments, a, a, b),
                     blossom(segments, a, b, b), blossom(segments, b, b, b)], axis=1)


def too_many_points(count: int, max_points: int) -> UsageError:
    """The error of a sampling that would make more than ``max_points`` points."""
    return UsageError(f"sampling would make more than {max_points:,} points (at least {count:,}): raise "
                      f"`max_spacing` or `tolerance`, shrink the drawing, or raise `max_points`")


def flat_pieces(segments: np.ndarray, tolerance: float, max_spacing: float,
                max_points: int = tolerances.MAX_POINTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Subdivide every segment by de Casteljau until each piece is flat within ``tolerance``.

    All pieces of a level are handled at once. A piece that is not flat is cut at m − 1
    equal parameter steps, m = max(⌈√(flatness / tolerance)⌉, ⌈length / max_spacing⌉, 2):
    an offset from the chord shrinks with the square of the parameter span, so a piece of
    even curvature comes out flat and short enough in one step, while pieces that still fail
    are cut again at the next level (curvature that varies is refined where it is high).
    Returns ``owner`` (p,) segment index, ``t0``, ``t1`` (p,) parameter intervals, sorted
    by segment then parameter.
    """
    k = len(segments)
    active = segments.copy()
    owner = np.arange(k)
    t0, t1 = np.zeros(k), np.ones(k)
    done_owner, done_t0, done_t1 = [], [], []
    for level in range(MAX_LEVELS + 1):
        flat_by = flatness(active)
        flat = flat_by <= tolerance
        if level == MAX_LEVELS:
            flat[:] = True
        done_owner.append(owner[flat]), done_t0.append(t0[flat]), done_t1.append(t1[flat])
        if flat.all():
            break
        rest = ~flat
        with np.errstate(invalid="ignore"):
            m = np.maximum(np.ceil(np.sqrt(flat_by[rest] / tolerance)),
                           np.ceil(control_length(active[rest]) / max_spacing))
        m = np.clip(np.nan_to_num(m, nan=2.0), 2, MAX_SPLIT).astype(int)
        pending = sum(len(o) for o in done_owner) + int(m.sum())
        if pending > max_points:  # checked before the pieces are made
            raise too_many_points(pending, max_points)
        parent = np.repeat(np.arange(int(rest.sum())), m)
        first = np.concatenate([[0], np.cumsum(m)[:-1]])
        j = np.arange(len(parent)) - first[parent]
        a, b = j / m[parent], (j + 1) / m[parent]
        active = subsegment(active[rest][parent], a, b)
        span = (t1 - t0)[rest][parent]
        owner = owner[rest][parent]
        t0, t1 = t0[rest][parent] + span * a, t0[rest][parent] + span * b
    owner, t0, t1 = np.concatenate(done_owner), np.concatenate(done_t0), np.concatenate(done_t1)
    order = np.lexsort((t0, owner))
    return owner[order], t0[order], t1[order]


def spaced_parameters(segments: np.ndarray, owner: np.ndarray, t0: np.ndarray, t1: np.ndarray,
                      max_spacing: float, tolerance: float, max_points: int = tolerances.MAX_POINTS
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Parameters of the points of each piece, its end excluded, so that no step exceeds
    ``max_spacing`` and every step is still flat within ``tolerance``.

    Returns ``point_owner`` (p,) segment index and ``point_t`` (p,), in drawing order.
    Each piece gets n = ⌈length / max_spacing⌉ steps of equal arc length (length measured on
    :data:`LENGTH_SAMPLES` sub-chords); pieces whose steps still come out too long get one step
    more until none does.
    """
    s = np.linspace(0.0, 1.0, LENGTH_SAMPLES + 1)
    t_fine = t0[:, None] + (t1 - t0)[:, None] * s[None, :]          # (m, L+1)
    pts = evaluate(segments[owner], t_fine)
    cum = np.concatenate([np.zeros((len(owner), 1)),
                          np.cumsum(np.linalg.norm(np.diff(pts, axis=1), axis=2), axis=1)], axis=1)
    length = cum[:, -1]
    with np.errstate(over="ignore", invalid="ignore"):
        wanted = np.nan_to_num(np.ceil(length / max_spacing * (1 + 1e-12)), nan=np.inf)
    if wanted.sum() > max_points:
        raise too_many_points(int(min(wanted.sum(), 1e18)), max_points)
    steps = np.maximum(1, wanted).astype(int)
    for _ in range(MAX_LEVELS):
        if steps.sum() > max_points:
            raise too_many_points(int(steps.sum()), max_points)
        params = _arc_length_params(cum, t_fine, steps)              # list per piece, flattened
        point_piece = np.repeat(np.arange(len(owner)), steps)
        nxt = np.append(params[1:], 0.0)
        # a piece's last step ends at its t1
        last = np.append(point_piece[1:] != point_piece[:-1], True)
        nxt[last] = t1[point_piece[last]]
        split = steps[point_piece] > 1
        if not split.any():
            return owner[point_piece], params
        sub = subsegment(segments[owner[point_piece[split]]], params[split], nxt[split])
        too_long = np.zeros(len(params), dtype=bool)
        too_long[split] = ((np.linalg.norm(sub[:, 3] - sub[:, 0], axis=1) > max_spacing)
                           | (flatness(sub) > tolerance))
        if not too_long.any():
            return owner[point_piece], params
        bad = np.unique(point_piece[too_long])
        steps[bad] += 1
    return owner[point_piece], params


def _arc_length_params(cum: np.ndarray, t_fine: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Start parameters of ``steps[i]`` equal-arc-length steps of each piece, concatenated."""
    piece = np.repeat(np.arange(len(steps)), steps)
    first = np.concatenate([[0], np.cumsum(steps)[:-1]])
    j = np.arange(len(piece)) - first[piece]
    total = cum[piece, -1]
    target = total * j / steps[piece]
    # locate target in the piece's cumulative length, interpolate the parameter linearly
    rows = cum[piece]
    idx = np.clip(np.sum(rows <= target[:, None], axis=1) - 1, 0, cum.shape[1] - 2)
    row = np.arange(len(piece))
    c0, c1 = rows[row, idx], rows[row, idx + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(c1 > c0, (target - c0) / (c1 - c0), 0.0)
    rows_t = t_fine[piece]
    return rows_t[row, idx] + w * (rows_t[row, idx + 1] - rows_t[row, idx])


def sample_strokes(strokes: Strokes, *, tolerance: float = tolerances.SAMPLE_TOLERANCE,
                   max_spacing: float = tolerances.SAMPLE_MAX_SPACING,
                   max_points: int = tolerances.MAX_POINTS) -> Points:
    """Drawing points of ``strokes``: within ``tolerance`` (m) of the curves, steps ≤
    ``max_spacing`` (m); refuses (before allocating) to make more than ``max_points``.

    Points of one stroke are in drawing order; a segment's end point that is the next
    segment's start appears once. Pressure is linear in each segment's parameter.
    """
    for name, value in (("`tolerance`", tolerance), ("`max_spacing`", max_spacing)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise UsageError(f"{name} must be a positive length in metres, got {value}")
    if not (isinstance(max_points, int) and max_points > 0):
        raise UsageError(f"`max_points` must be a positive integer, got {max_points}")
    segments = strokes.segments
    if len(segments) == 0:
        raise EmptyInputError("the strokes artifact holds no segments: nothing to sample")
    extent = float(np.abs(segments).max())
    if not extent <= tolerances.PLAUSIBLE_COORDINATE:
        raise InputError(f"the drawing reaches {extent:.3g} m from its origin, beyond "
                         f"{tolerances.PLAUSIBLE_COORDINATE:g} m: check its width/height units, or give `width`")
    chords = np.linalg.norm(segments[:, 3] - segments[:, 0], axis=1)
    need = float(np.ceil(chords / max_spacing).sum())  # an arc is never shorter than its chord
    if not need <= max_points:   # also inf: a subnormal max_spacing
        raise too_many_points(int(min(need, 1e18)), max_points)
    owner, t0, t1 = flat_pieces(segments, tolerance, max_spacing, max_points)
    point_owner, point_t = spaced_parameters(segments, owner, t0, t1, max_spacing, tolerance, max_points)
    # add each segment's end point (t = 1) after its last point
    seg_end = np.append(point_owner[1:] != point_owner[:-1], True)
    insert_at = np.flatnonzero(seg_end) + 1
    point_owner = np.insert(point_owner, insert_at, point_owner[seg_end])
    point_t = np.insert(point_t, insert_at, 1.0)
    xy = evaluate(segments[point_owner], point_t[:, None])[:, 0]
    # exact end points (evaluation at 0 and 1 rounds them)
    xy[point_t == 0.0] = segments[point_owner[point_t == 0.0], 0]
    xy[point_t == 1.0] = segments[point_owner[point_t == 1.0], 3]
    pressure_ends = strokes.segment_pressure[point_owner]
    pressure = pressure_ends[:, 0] + point_t * (pressure_ends[:, 1] - pressure_ends[:, 0])
    stroke = strokes.segment_stroke[point_owner]
    # drop a point equal to its predecessor in the same stroke (shared segment ends, dots)
    same = (stroke[1:] == stroke[:-1]) & (np.linalg.norm(np.diff(xy, axis=0), axis=1) <= DUPLICATE_DISTANCE)
    keep = np.concatenate([[True], ~same])
    return Points(xy=xy[keep], stroke=stroke[keep], pressure=np.clip(pressure[keep], 0.0, 1.0),
                  stroke_layer=strokes.stroke_layer.copy(), layer_color=list(strokes.layer_color),
                  tolerance=float(tolerance), max_spacing=float(max_spacing),
                  width=float(strokes.width), height=float(strokes.height)).validate()
