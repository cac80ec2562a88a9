"""Dashed strokes (``stroke-dasharray``, ``stroke-dashoffset``): cubic Bézier subpaths cut into
the dashes a browser paints, at exact arc-length positions.

SVG's rules (SVG 1.1 §11.4, SVG 2 §13.5.2): the pattern is a list of lengths, dash, gap,
dash, ...; an odd count is repeated once to make it even; a negative length makes the whole
value an error (ignored: the stroke is solid); a pattern whose sum is zero is solid too. The
pattern starts ``offset`` into itself (a negative offset shifts it the other way) at the
start of each subpath and runs along it, continuing across the subpath's segments; every
subpath starts the pattern anew.

Arc length: each cubic is split into :data:`PIECES` equal parameter spans and ``|B'(t)|``
integrated on each with :data:`GAUSS`-point Gauss–Legendre (error far below 1e-12 relative on
smooth spans); the parameter of an arc length is found by Newton steps on that integral
inside its span (safeguarded by bisection), so dash ends lie on the curve within ~1e-12 of
the cubic's length. The dashes are cut out of the original cubics by blossoming
(:func:`~ssk_cli.drawing.sample.subsegment`): curves stay exactly the original curves.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .sample import subsegment

PIECES = 16
GAUSS = 8
#: dashes at most this many per subpath (a 1e-9 dash on a 100 m path is refused by the caller)
MAX_DASHES = 1_000_000


@lru_cache(maxsize=1)
def _gauss() -> tuple[np.ndarray, np.ndarray]:
    """The :data:`GAUSS`-point Gauss–Legendre nodes and weights on [-1, 1] (computed when first
    needed: ``numpy.polynomial`` is not imported by a drawing without dashes)."""
    return np.polynomial.legendre.leggauss(GAUSS)


def normalise_pattern(values: list[float]) -> list[float] | None:
    """A dash pattern as SVG uses it: None (solid) for an empty list, a negative value or a
    zero sum; an odd count repeated to even."""
    if not values or any(v < 0 or not math.isfinite(v) for v in values) or sum(values) <= 0:
        return None
    return list(values) * (2 if len(values) % 2 else 1)


def _speed(segments: np.ndarray, t: np.ndarray) -> np.ndarray:
    """|B'(t)| of cubics (m, 4, 2) at parameters t (m, j) → (m, j)."""
    d = 3.0 * np.diff(segments, axis=1)                       # (m, 3, 2) hodograph
    u = 1.0 - t
    basis = np.stack([u * u, 2 * u * t, t * t], axis=-1)      # (m, j, 3)
    return np.linalg.norm(np.einsum("mjk,mkd->mjd", basis, d), axis=-1)


def _integral(segments: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Arc length of each cubic (m, 4, 2) from parameter a (m,) to b (m,), Gauss–Legendre."""
    half = 0.5 * (b - a)
    nodes, weights = _gauss()
    t = (0.5 * (a + b))[:, None] + half[:, None] * nodes[None, :]
    return half * (_speed(segments, t) * weights[None, :]).sum(axis=1)


def length_table(segments: np.ndarray) -> np.ndarray:
    """(K, PIECES + 1) arc length of each cubic from t = 0 to t = k / PIECES."""
    k = len(segments)
    rep = np.repeat(segments, PIECES, axis=0)
    a = np.tile(np.arange(PIECES) / PIECES, k)
    piece = _integral(rep, a, a + 1.0 / PIECES).reshape(k, PIECES)
    return np.concatenate([np.zeros((k, 1)), np.cumsum(piece, axis=1)], axis=1)


def parameters_at(segments: np.ndarray, table: np.ndarray, seg: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Parameter t (m,) where cubic ``seg`` (m,) reaches arc length ``s`` (m,) from its start."""
    rows = table[seg]
    k = np.clip((rows <= s[:, None]).sum(axis=1) - 1, 0, PIECES - 1)
    t_lo, t_hi = k / PIECES, (k + 1) / PIECES
    s_lo, s_hi = rows[np.arange(len(s)), k], rows[np.arange(len(s)), k + 1]
    span = np.maximum(s_hi - s_lo, 1e-300)
    t = t_lo + (s - s_lo) / span * (t_hi - t_lo)               # linear guess
    cubic = segments[seg]
    lo, hi = t_lo.copy(), t_hi.copy()
    for _ in range(30):
        f = s_lo + _integral(cubic, t_lo, t) - s
        lo = np.where(f < 0, t, lo)
        hi = np.where(f > 0, t, hi)
        v = _speed(cubic, t[:, None])[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(v > 0, f / v, 0.0)
        new = t - step
        bad = ~np.isfinite(new) | (new <= lo) | (new >= hi)
        new = np.where(bad, 0.5 * (lo + hi), new)
        if np.all(np.abs(new - t) < 1e-15):
            t = new
            break
        t = new
    return np.clip(t, 0.0, 1.0)


def dash_strokes(segments: np.ndarray, seg_stroke: np.ndarray, pattern: list[float], offset: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut strokes (cubics (K, 4, 2) in metres, ``seg_stroke`` (K) non-decreasing) into the
    dashes of ``pattern`` (metres, as :func:`normalise_pattern` returns) started ``offset``
    metres into it at each stroke's start.

    Returns the dash cubics (K', 4, 2), their stroke (K') numbered 0..S'−1 and ``parent`` (S')
    the input stroke of each dash. Raises ValueError when a stroke would get more than
    :data:`MAX_DASHES` dashes."""
    if not len(segments):
        return segments, seg_stroke, np.zeros(0, np.int64)
    period = float(sum(pattern))
    starts_in = np.cumsum(np.r_[0.0, pattern])[:-1]           # dash/gap starts within a period
    table = length_table(segments)
    seg_len = table[:, -1]
    strokes, first = np.unique(seg_stroke, return_index=True)
    bounds = np.append(first, len(seg_stroke))
    cum_all = np.concatenate([[0.0], np.cumsum(seg_len)])     # global running length
    dash_a, dash_b, dash_parent = [], [], []
    for j in range(len(strokes)):
        a, b = int(bounds[j]), int(bounds[j + 1])
        start, total = float(cum_all[a]), float(cum_all[b] - cum_all[a])
        if total <= 0:
            continue
        phase = offset % period
        n_periods = math.ceil((total + phase) / period) + 1
        if n_periods * len(pattern) > 2 * MAX_DASHES:
            raise ValueError(f"a dash pattern of period {period:g} m gives more than {MAX_DASHES:,} "
                             f"dashes on a {total:g} m subpath")
        base = np.arange(n_periods)[:, None] * period + starts_in[None, ::2] - phase
        on_a = np.maximum(base.ravel(), 0.0)
        on_b = np.minimum((base + np.asarray(pattern[::2])[None, :]).ravel(), total)
        keep = on_b - on_a > 1e-15 * total
        dash_a.append(on_a[keep] + start)
        dash_b.append(on_b[keep] + start)
        dash_parent.append(np.full(int(keep.sum()), j))
    if not dash_a or not sum(len(d) for d in dash_a):
        return np.zeros((0, 4, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64)
    s0, s1, owner = np.concatenate(dash_a), np.concatenate(dash_b), np.concatenate(dash_parent)
    lo_seg, hi_seg = bounds[owner], bounds[owner + 1] - 1
    # the segments each dash spans (global indices), its end parameters
    i0 = np.clip(np.searchsorted(cum_all, s0, side="right") - 1, lo_seg, hi_seg)
    i1 = np.clip(np.searchsorted(cum_all, s1, side="left") - 1, lo_seg, hi_seg)
    i1 = np.maximum(i1, i0)
    t0 = parameters_at(segments, table, i0, s0 - cum_all[i0])
    t1 = parameters_at(segments, table, i1, s1 - cum_all[i1])
    count = i1 - i0 + 1
    dash = np.repeat(np.arange(len(s0)), count)
    seg = np.repeat(i0, count) + (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count))
    ta = np.where(seg == i0[dash], t0[dash], 0.0)
    tb = np.where(seg == i1[dash], t1[dash], 1.0)
    ok = tb - ta > 0
    dash, seg, ta, tb = dash[ok], seg[ok], ta[ok], tb[ok]
    if not len(dash):
        return np.zeros((0, 4, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64)
    pieces = subsegment(segments[seg], ta, tb)
    kept, new_stroke = np.unique(dash, return_inverse=True)
    return pieces, new_stroke.astype(np.int64), strokes[owner[kept]].astype(np.int64)
