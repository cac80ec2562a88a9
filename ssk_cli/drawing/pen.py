"""Tablet pen recordings → C1 Bézier strokes (paper §IV-A, the "vector graphics engine").

A recording is JSON (see ``assets/drawings/README.md``)::

    {"units": "mm" | "px" | "m", "dpi": 96, "y_down": true,
     "strokes": [[[x, y, pressure, t], ...], ...]}

one list of samples per pen-down stroke; ``pressure`` in [0, 1]; ``t`` (seconds) optional;
``dpi`` only for ``px`` (default 96). Each stroke goes through the paper's steps:

1. a median filter (window 5) on x, y and pressure — removes single-sample jitter;
2. a bilateral filter — a spatial Gaussian kernel times a pressure range kernel, so that
   positions are smoothed along the stroke but not across a change of pen pressure;
3. removal of redundant co-linear points — Ramer–Douglas–Peucker in (x, y, pressure·s),
   so a point survives where the path bends by more than ``collinear_tolerance`` or the
   pressure changes by more than :data:`PRESSURE_TOLERANCE` (``s`` makes the two comparable);
4. mid-points m_i of successive points p_i, p_{i+1};
5. one quadratic Bézier (m_{i-1}, p_i, m_i) per interior point; the first starts at p_0 and
   the last ends at p_{n-1}. Both tangents at m_i equal (p_{i+1} − p_i)/2, so the spline is
   C1 everywhere; each quadratic is elevated exactly to a cubic.

Output is paper space (x right, y up, metres) with the origin at the minimum of the strokes'
exact bounding box; ``width``/``height`` are that box's size. A stroke of a single sample (a
tap) is kept as a dot: one zero-length segment.
"""

from __future__ import annotations

import json
import math

import numpy as np

from .. import tolerances
from ..artifacts import Strokes
from ..errors import EmptyInputError, InputError, UsageError

PEN_SPATIAL_SIGMA = tolerances.PEN_SPATIAL_SIGMA
PEN_PRESSURE_SIGMA = tolerances.PEN_PRESSURE_SIGMA
PRESSURE_TOLERANCE = tolerances.PEN_PRESSURE_TOLERANCE
#: half-width of the bilateral filter window, samples
BILATERAL_RADIUS = 4

UNIT_SCALE = {"mm": 1e-3, "m": 1.0}
PEN_COLOR = "#000000"


# ----------------------------------------------------------------------------------------
# parsing and validation
def parse_recording(data: bytes | str) -> list[np.ndarray]:
    """Validate a pen recording and return its strokes in metres, y up (not yet shifted).

    Returns a list of (n_i, 3) float arrays of (x, y, pressure); x, y in metres.
    Raises :class:`InputError` naming the stroke/sample index and what to fix.
    """
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8-sig")
        except UnicodeDecodeError:
            raise InputError("pen recording is not UTF-8 text: expected a JSON file") from None
    if not data.strip():
        raise EmptyInputError("pen recording is empty: expected JSON with a 'strokes' list")
    try:
        doc = json.loads(data, parse_constant=_reject_constant, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise InputError(f"pen recording is not valid JSON (line {exc.lineno}, column {exc.colno}: "
                         f"{exc.msg}); fix the file") from None
    except RecursionError:
        raise InputError("pen recording nests JSON lists or objects thousands deep; a recording is "
                         "{'strokes': [[[x, y, pressure, t], ...], ...]}: fix the file") from None
    if not isinstance(doc, dict):
        raise InputError("pen recording must be a JSON object with 'units', 'y_down' and 'strokes'")
    units = doc.get("units", "mm")
    if units == "px":
        dpi = doc.get("dpi", 96)
        if not _is_number(dpi) or not dpi > 0:
            raise InputError(f"pen recording: 'dpi' must be a positive number, got {dpi!r}")
        scale = 0.0254 / float(dpi)
    elif units in UNIT_SCALE:
        scale = UNIT_SCALE[units]
    else:
        raise InputError(f"pen recording: unknown units {units!r}; use \"mm\", \"px\" or \"m\"")
    y_down = doc.get("y_down", False)
    if not isinstance(y_down, bool):
        raise InputError(f"pen recording: 'y_down' must be true or false, got {y_down!r}")
    strokes = doc.get("strokes")
    if not isinstance(strokes, list):
        raise InputError("pen recording: 'strokes' must be a list of strokes, each a list of "
                         "[x, y, pressure, t] samples")
    out = []
    for i, stroke in enumerate(strokes):
        if not isinstance(stroke, list) or not stroke:
            raise InputError(f"pen recording: stroke {i} must be a non-empty list of "
                             "[x, y, pressure, t] samples")
        for j, sample in enumerate(stroke):
            if not isinstance(sample, list) or len(sample) not in (3, 4):
                raise InputError(f"pen recording: stroke {i} sample {j} must be [x, y, pressure] "
                                 f"or [x, y, pressure, t], got {_short(sample)}")
            for k, value in enumerate(sample):
                if not _is_number(value):
                    name = ("x", "y", "pressure", "t")[k]
                    raise InputError(f"pen recording: stroke {i} sample {j}: {name} must be a finite "
                                     f"number, got {_short(value)}")
        _check_times(i, stroke)
        arr = np.array([s[:3] for s in stroke], dtype=float)
        bad = np.flatnonzero((arr[:, 2] < 0) | (arr[:, 2] > 1))
        if bad.size:
            raise InputError(f"pen recording: stroke {i} sample {bad[0]}: pressure "
                             f"{arr[bad[0], 2]:g} is outside [0, 1]; normalise pressures to [0, 1]")
        xy = arr[:, :2] * scale
        if y_down:
            xy[:, 1] = -xy[:, 1]
        out.append(np.column_stack([xy, arr[:, 2]]))
    if not out:
        raise EmptyInputError("pen recording holds no strokes: nothing to draw")
    return out


def _check_times(i: int, stroke: list) -> None:
    """Timestamps ``t`` (seconds, where given) never run backwards within a stroke (each stroke
    may count from its own start)."""
    before = -math.inf
    for j, sample in enumerate(stroke):
        if len(sample) == 4:
            if sample[3] < before:
                raise InputError(f"pen recording: stroke {i} sample {j}: t = {sample[3]:g} s is before the "
                                 f"previous sample's {before:g} s; timestamps must not decrease")
            before = sample[3]


def _reject_constant(name: str):
    raise InputError(f"pen recording holds {name}, which is not a number; write finite numbers")


def _parse_int(text: str):
    """A JSON integer: an int, or as a float when it has more digits than any coordinate
    (Python refuses to make ints of over 4300 digits; a float of them is inf and refused)."""
    return int(text) if len(text) <= 30 else float(text)


def _is_number(value) -> bool:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond any float
        return False


def _short(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


# ----------------------------------------------------------------------------------------
# the filters (per stroke; vectorised over its samples)
def median_filter(samples: np.ndarray, window: int = tolerances.PEN_MEDIAN_WINDOW) -> np.ndarray:
    """Running median of each column over ``window`` samples; end samples kept.

    samples : (n, c) float. The window shrinks symmetrically near the ends, so the first
    and last samples (where the pen touched down and lifted) stay where they are.
    """
    n = len(samples)
    half = window // 2
    if n < 3 or half < 1:
        return samples.copy()
    index = np.arange(n)[:, None] + np.arange(-half, half + 1)[None, :]
    # shrink the window near the ends: radius r_i = min(half, i, n-1-i)
    radius = np.minimum(half, np.minimum(np.arange(n), n - 1 - np.arange(n)))
    offset = np.arange(-half, half + 1)[None, :]
    inside = np.abs(offset) <= radius[:, None]
    stacked = samples[np.clip(index, 0, n - 1)]              # (n, w, c)
    stacked = np.where(inside[:, :, None], stacked, np.nan)
    return np.nanmedian(stacked, axis=1)


def bilateral_filter(samples: np.ndarray, spatial_sigma: float, pressure_sigma: float,
                     radius: int = BILATERAL_RADIUS) -> np.ndarray:
    """Bilateral filter of positions along a stroke; end samples kept.

    samples : (n, 3) float (x, y in metres, pressure). Weight of neighbour j for sample i is
    exp(−|x_i − x_j|² / 2σs²) · exp(−(p_i − p_j)² / 2σp²) over j ∈ [i − radius, i + radius];
    positions and pressure are both replaced by the weighted means.
    """
    n = len(samples)
    if n < 3:
        return samples.copy()
    offsets = np.arange(-radius, radius + 1)
    index = np.arange(n)[:, None] + offsets[None, :]
    valid = (index >= 0) & (index < n)
    neigh = samples[np.clip(index, 0, n - 1)]                # (n, w, 3)
    d2 = np.sum((neigh[:, :, :2] - samples[:, None, :2]) ** 2, axis=2)
    dp2 = (neigh[:, :, 2] - samples[:, None, 2]) ** 2
    weight = np.exp(-d2 / (2 * spatial_sigma ** 2) - dp2 / (2 * pressure_sigma ** 2)) * valid
    out = np.einsum("nw,nwc->nc", weight, neigh) / weight.sum(axis=1, keepdims=True)
    out[0], out[-1] = samples[0], samples[-1]
    return out


def simplify(samples: np.ndarray, tolerance: float,
             pressure_tolerance: float = PRESSURE_TOLERANCE) -> np.ndarray:
    """Indices of the samples kept by Ramer–Douglas–Peucker in (x, y, pressure·s).

    samples : (n, 3) float; s = tolerance / pressure_tolerance. Every dropped sample lies
    within ``tolerance`` (metres) of the kept polyline, and its pressure within
    ``pressure_tolerance`` of the polyline's. Returns sorted int indices, ends included.
    """
    n = len(samples)
    if n <= 2:
        return np.arange(n)
    pts = samples * np.array([1.0, 1.0, tolerance / pressure_tolerance])
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    a, b = np.array([0]), np.array([n - 1])
    while a.size:  # one level of the recursion per pass, all its intervals at once
        inner = b - a - 1
        a, b, inner = a[inner > 0], b[inner > 0], inner[inner > 0]
        if not a.size:
            break
        owner = np.repeat(np.arange(len(a)), inner)
        first = np.cumsum(inner) - inner
        index = a[owner] + 1 + np.arange(int(inner.sum())) - first[owner]
        dist = _distance_to_segments(pts[index], pts[a[owner]], pts[b[owner]])
        best = np.lexsort((-dist, owner))[first]               # farthest sample per interval
        split = dist[best] > tolerance
        mid = index[best][split]
        keep[mid] = True
        a, b = np.concatenate([a[split], mid]), np.concatenate([mid, b[split]])
    return np.flatnonzero(keep)


def _distance_to_segments(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of points (m, d) to the segments a–b (m, d) each."""
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(length2 > 0, np.einsum("ij,ij->i", points - a, ab) / length2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


# ----------------------------------------------------------------------------------------
# the spline
def midpoint_spline(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C1 spline of quadratic Béziers through the mid-points of ``points``, as cubics.

    points : (n, 3) float (x, y, pressure), n ≥ 1. Returns ``segments`` (K, 4, 2) cubic control
    points and ``pressure`` (K, 2) at each segment's start/end; K = max(n − 2, 1). Two points
    give a straight line; one point (or all equal) gives a zero-length dot.
    """
    xy, pressure = points[:, :2], points[:, 2]
    n = len(points)
    if n == 1 or np.all(xy == xy[0]):
        seg = np.repeat(xy[:1], 4, axis=0)[None]
        return seg, np.array([[pressure[0], pressure[-1]]])
    if n == 2:
        seg = (xy[0] + np.linspace(0, 1, 4)[:, None] * (xy[1] - xy[0]))[None]
        return seg, np.array([[pressure[0], pressure[1]]])
    mid_xy = 0.5 * (xy[:-1] + xy[1:])                         # (n-1, 2)
    mid_p = 0.5 * (pressure[:-1] + pressure[1:])
    start, end = mid_xy[:-1].copy(), mid_xy[1:].copy()        # quadratic i: (m_i, p_{i+1}, m_{i+1})
    p_start, p_end = mid_p[:-1].copy(), mid_p[1:].copy()
    start[0], p_start[0] = xy[0], pressure[0]
    end[-1], p_end[-1] = xy[-1], pressure[-1]
    control = xy[1:-1]
    cubic = np.stack([start, start + 2.0 / 3.0 * (control - start),
                      end + 2.0 / 3.0 * (control - end), end], axis=1)
    return cubic, np.column_stack([p_start, p_end])


def cubic_bounds(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact bounding box (lo (2,), hi (2,)) of cubic Béziers ``segments`` (K, 4, 2)."""
    from .sample import bernstein_range

    lo, hi = bernstein_range(np.swapaxes(segments, 1, 2))      # (K, 2) each
    return lo.min(axis=0), hi.max(axis=0)


# ----------------------------------------------------------------------------------------
def recording_to_strokes(data: bytes | str, *, median_window: int = tolerances.PEN_MEDIAN_WINDOW,
                         spatial_sigma: float = PEN_SPATIAL_SIGMA,
                         pressure_sigma: float = PEN_PRESSURE_SIGMA,
                         collinear_tolerance: float = tolerances.PEN_COLLINEAR_TOLERANCE) -> Strokes:
    """Pen recording (JSON bytes) → :class:`Strokes` (paper §IV-A steps 1–3, see module doc).

    median_window : samples (odd, ≥ 1); spatial_sigma : metres; pressure_sigma : pressure
    units; collinear_tolerance : metres. All strokes go to one black layer.
    """
    if not (isinstance(median_window, int) and median_window >= 1 and median_window % 2 == 1):
        raise UsageError(f"median window must be an odd number of samples ≥ 1, got {median_window}")
    for name, value in (("spatial sigma", spatial_sigma), ("pressure sigma", pressure_sigma),
                        ("co-linear tolerance", collinear_tolerance)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{name} must be a positive number, got {value}")
    strokes = parse_recording(data)
    all_segments, all_pressure, segment_stroke = [], [], []
    for i, samples in enumerate(strokes):
        filtered = median_filter(samples, median_window)
        filtered = bilateral_filter(filtered, spatial_sigma, pressure_sigma)
        kept = filtered[simplify(filtered, collinear_tolerance)]
        segments, pressure = midpoint_spline(kept)
        all_segments.append(segments)
        all_pressure.append(pressure)
        segment_stroke.append(np.full(len(segments), i))
    segments = np.concatenate(all_segments)
    pressure = np.clip(np.concatenate(all_pressure), 0.0, 1.0)
    lo, hi = cubic_bounds(segments)
    segments = segments - lo
    size = hi - lo
    return Strokes(segments=segments, segment_stroke=np.concatenate(segment_stroke),
                   segment_pressure=pressure, stroke_layer=np.zeros(len(strokes), dtype=int),
                   layer_color=[PEN_COLOR], layer_name=["pen"], width=float(size[0]),
                   height=float(size[1]), source="pen").validate()
