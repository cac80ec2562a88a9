"""Plotly traces (plain dicts) of the parts of a scene: the wall, the drawing, base poses, ink.

Pure numpy functions: arrays in metres in, JSON-ready dicts out. A polyline trace holds many
lines separated by ``None`` (a gap). Nothing here knows HTML; :mod:`ssk_cli.view.document` does.
"""

from __future__ import annotations

import math

import numpy as np

from ..words import plural as _count

#: the wall mesh is decimated to at most this many triangles for the page
MAX_WALL_FACES = 60_000
#: at most this many ink samples are drawn
MAX_INK = 60_000
#: drawings of more points than this are sent as lines with one point per LINE_STEP_FRACTION of
#: the scene's extent (2 cm on a 30 m facade, about a pixel of the page at its first zoom; zooming
#: in shows the same points), so a facade's page stays a few MB and loads in seconds
MAX_LINE_POINTS = 100_000
LINE_STEP_FRACTION = 1 / 1500
#: digits kept for coordinates (0.1 mm) and values
DIGITS = 4
WALL_COLOR = "#c9c4ba"
PEN_UP_COLOR = "#7a7a7a"
OVERFLOW_COLOR = "#ff00ff"
#: base visit colours (starting with orange, green, purple: drawings are often black and blue)
BASE_PALETTE = ("#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#d62728",
                "#1f77b4", "#7f7f7f")


def _coords(values: np.ndarray) -> list:
    """A float array -> nested lists rounded to :data:`DIGITS`, NaN -> None (a gap)."""
    arr = np.round(np.asarray(values, dtype=float), DIGITS)
    out = arr.astype(object)
    out[np.isnan(arr)] = None
    return out.tolist()


def _cluster(vertices: np.ndarray, faces: np.ndarray, cell: float):
    """(label (V,), faces (F', 3)): vertices merged per grid cell of side ``cell`` m; degenerate
    and repeated triangles dropped, orientation kept."""
    key = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
    label = np.unique(key, axis=0, return_inverse=True)[1].ravel()
    f = label[faces]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)[1]
    return label, f[np.sort(first)]


def decimate(vertices: np.ndarray, faces: np.ndarray, max_faces: int = MAX_WALL_FACES):
    """(V', 3), (F', 3): the mesh (V, 3) m, (F, 3) merged by vertex clustering on a grid coarse
    enough to leave at most about ``max_faces`` triangles (unchanged when already small enough)."""
    vertices, faces = np.asarray(vertices, float), np.asarray(faces, np.int64)
    if len(faces) <= max_faces:
        return vertices, faces
    extent = np.sort(vertices.max(axis=0) - vertices.min(axis=0))
    cell = math.sqrt(2.0 * max(float(extent[1] * extent[2]), 1e-12) / max_faces) * 0.8
    for _ in range(12):
        label, f = _cluster(vertices, faces, cell)
        if len(f) <= max_faces:
            break
        cell *= 1.25
    counts = np.bincount(label)
    v = np.column_stack([np.bincount(label, weights=vertices[:, k]) for k in range(3)]) / counts[:, None]
    return v, f


def wall_trace(vertices: np.ndarray, faces: np.ndarray, name: str = "wall", *, face_values=None,
               value_range=None, value_title: str = "", color: str = WALL_COLOR) -> dict:
    """A Mesh3d of the wall (V, 3) m / (F, 3); ``face_values`` (F,) colours faces on a fixed
    ``value_range`` (lo, hi) with a colour bar titled ``value_title``."""
    trace = {"type": "mesh3d", "name": name, "showlegend": True, "hoverinfo": "skip",
             "flatshading": False, "lighting": {"ambient": 0.55, "diffuse": 0.6, "specular": 0.05}}
    if face_values is None:
        v, f = decimate(vertices, faces)
        trace.update(color=color, opacity=1.0)
    else:
        v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
        values = np.asarray(face_values, float)
        if len(f) > MAX_WALL_FACES:
            pick = np.linspace(0, len(f) - 1, MAX_WALL_FACES).astype(int)   # the wall colour-coded, thinned
            f, values = f[pick], values[pick]
        lo, hi = value_range
        trace.update(intensity=_coords(np.clip(values, lo, hi)), intensitymode="cell", cmin=lo, cmax=hi,
                     colorscale="Viridis", colorbar={"title": {"text": value_title}, "len": 0.6})
    xyz = _coords(v)
    trace.update(x=[p[0] for p in xyz], y=[p[1] for p in xyz], z=[p[2] for p in xyz],
                 i=f[:, 0].tolist(), j=f[:, 1].tolist(), k=f[:, 2].tolist())
    return trace


def polylines(points: np.ndarray, ranges, step: float = 0.0) -> np.ndarray:
    """(n, 3) points of the lines ``points[a:b + 1]`` for (a, b) in ``ranges``, NaN rows between;
    with ``step`` (m) > 0 each line keeps its ends and one point per ``step`` of its length."""
    pieces = []
    for a, b in ranges:
        line = points[a:b + 1]
        if step > 0 and len(line) > 2:
            s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))]
            cell = np.floor(s / step)
            keep = np.r_[True, cell[1:] != cell[:-1]]
            keep[-1] = True
            line = line[keep]
        pieces.append(line)
        pieces.append(np.full((1, points.shape[1]), np.nan))
    return np.vstack(pieces) if pieces else np.zeros((0, points.shape[1]))


def line_trace(xyz: np.ndarray, name: str, color: str, *, width: float = 4, dash: str | None = None,
               group: str | None = None, showlegend: bool = True, visible=True) -> dict:
    """A Scatter3d line trace of (n, 3) points (NaN rows = gaps)."""
    c = _coords(xyz)
    line = {"color": color, "width": width}
    if dash:
        line["dash"] = dash
    trace = {"type": "scatter3d", "mode": "lines", "name": name, "line": line, "connectgaps": False,
             "x": [p[0] for p in c], "y": [p[1] for p in c], "z": [p[2] for p in c], "hoverinfo": "name",
             "showlegend": showlegend, "visible": visible}
    if group:
        trace["legendgroup"] = group
    return trace


def layer_traces(points: np.ndarray, ranges, layers, layer_color, layer_name=None) -> list[dict]:
    """One line trace per layer: the runs ``ranges`` (R, 2) of ``points`` (N, 3), run r in layer
    ``layers[r]`` drawn in ``layer_color[layer]``. At most ``tolerances.VIEW_MAX_LAYERS``
    traces: past that the layers with the most runs keep theirs and the others are merged into
    one grey trace named for how many layers it holds (a browser does not load a page of tens of
    thousands of traces). O(R log R)."""
    from .. import tolerances

    ranges, layers = np.asarray(ranges, int).reshape(-1, 2), np.asarray(layers, int)
    if not len(layers):
        return []
    order = np.argsort(layers, kind="stable")
    ids, first, counts = np.unique(layers[order], return_index=True, return_counts=True)
    groups = np.split(order, first[1:])
    cap = tolerances.VIEW_MAX_LAYERS
    own = set(range(len(ids))) if len(ids) <= cap else \
        set(np.argsort(-counts, kind="stable")[:cap - 1].tolist())
    drawn = int(np.sum(ranges[:, 1] - ranges[:, 0] + 1)) if len(ranges) else 0
    step = float(np.ptp(points, axis=0).max()) * LINE_STEP_FRACTION if drawn > MAX_LINE_POINTS else 0.0
    traces = []
    for g, layer in enumerate(ids):
        if g not in own:
            continue
        color = layer_color[layer] if 0 <= layer < len(layer_color) else "#000000"
        label = layer_name[layer] if layer_name is not None and 0 <= layer < len(layer_name) else None
        name = f"layer {layer} {color}" + (f" ({label})" if label else "") + f": {_count(int(counts[g]), 'run')}"
        traces.append(line_trace(polylines(points, ranges[groups[g]], step), name, color, width=4))
    rest = [g for g in range(len(ids)) if g not in own]
    if rest:
        runs = np.sort(np.concatenate([groups[g] for g in rest]))
        traces.append(line_trace(polylines(points, ranges[runs], step),
                                 f"+ {len(rest):,} more layers ({_count(len(runs), 'run')}), merged in grey: "
                                 f"a page shows at most {cap} layers apart", "#808080", width=4))
    return traces


def pen_up_trace(points: np.ndarray, ranges, name: str = "pen-up moves") -> dict:
    """Dashed straight lines from each run's last point to the next run's first (R, 2) ``ranges``
    in drawing order (exit and entry already swapped for reversed runs)."""
    ranges = np.asarray(ranges, int).reshape(-1, 2)
    pairs = [(ranges[k, 1], ranges[k + 1, 0]) for k in range(len(ranges) - 1)]
    xyz = polylines(np.vstack([points[[a, b]] for a, b in pairs]) if pairs else np.zeros((0, 3)),
                    [(2 * k, 2 * k + 1) for k in range(len(pairs))])
    return line_trace(xyz, name, PEN_UP_COLOR, width=2, dash="dash")


def base_traces(index: int, pose, *, footprint, color: str, lift: float | None = None, mount: float = 0.66,
                coverage: tuple[float, float, float] | None = None, runs: int = 0) -> list[dict]:
    """Traces of base visit ``index`` at ``pose`` (x, y, yaw): its footprint (length, width) m on
    the floor, its heading, the arm's mast up to ``mount`` (+ ``lift``) m, a label with the order
    (and lift), and the coverage circle ``coverage`` (offset, radius, height) — all one legend group."""
    from ..render.plan import footprint_corners

    x, y, yaw = (float(v) for v in pose[:3])
    group = f"base{index}"
    top = mount + (lift or 0.0)
    outline = np.column_stack([footprint_corners((x, y, yaw), footprint), np.zeros(5)])
    head = np.array([[x, y, 0.0], [x + 0.45 * math.cos(yaw), y + 0.45 * math.sin(yaw), 0.0]])
    mast = np.array([[x, y, 0.0], [x, y, top]])
    name = f"base {index + 1}" + (f", lift {lift:.2f} m" if lift is not None else "") + f": {_count(runs, 'run')}"
    xyz = np.vstack([outline, [[np.nan] * 3], head, [[np.nan] * 3], mast])
    traces = [line_trace(xyz, name, color, width=6, group=group)]
    if coverage is not None:
        offset, radius, height = coverage
        t = np.linspace(0.0, 2.0 * math.pi, 73)
        cx, cy = x + offset * math.cos(yaw), y + offset * math.sin(yaw)
        ring = np.column_stack([cx + radius * np.cos(t), cy + radius * np.sin(t), np.full_like(t, height)])
        traces.append(line_trace(ring, f"{name} coverage circle", color, width=2, dash="dot", group=group,
                                 showlegend=False))
    label = f"{index + 1}" + (f" (lift {lift:.2f} m)" if lift is not None else "")
    traces.append({"type": "scatter3d", "mode": "text+markers", "x": [x], "y": [y], "z": [top + 0.08],
                   "text": [label], "textfont": {"size": 16, "color": color}, "textposition": "top center",
                   "marker": {"size": 5, "color": color}, "legendgroup": group, "showlegend": False,
                   "name": f"base {index + 1}", "hoverinfo": "name"})
    return traces


#: beyond this many base visits they are drawn as one trace of footprints and masts and one of
#: numbers (every k-th of at most MAX_BASE_LABELS), not a legend group each: a thousand WebGL
#: traces make a facade's page slow to open
MAX_BASE_GROUPS = 40
MAX_BASE_LABELS = 60


def many_bases_trace(poses, *, footprint, mount: float, lift=None) -> list[dict]:
    """Two traces for base visits ``poses`` (J, 3): every footprint, heading and mast (up to
    ``mount`` + ``lift`` (J,) m) as one line trace, and the visit numbers (every k-th) as one text trace."""
    from ..render.plan import footprint_corners

    poses = np.asarray(poses, float)
    top = mount + (np.zeros(len(poses)) if lift is None else np.asarray(lift, float))
    gap = [[np.nan] * 3]
    parts = []
    for (x, y, yaw), h in zip(poses[:, :3], top):
        parts += [np.column_stack([footprint_corners((x, y, yaw), footprint), np.zeros(5)]), gap,
                  [[x, y, 0.0], [x + 0.45 * math.cos(yaw), y + 0.45 * math.sin(yaw), 0.0]], gap,
                  [[x, y, 0.0], [x, y, h]], gap]
    step = max(1, math.ceil(len(poses) / MAX_BASE_LABELS))
    pick = np.arange(0, len(poses), step)
    labels = {"type": "scatter3d", "mode": "text+markers", "x": poses[pick, 0].tolist(), "y": poses[pick, 1].tolist(),
              "z": (top[pick] + 0.08).tolist(), "text": [str(k + 1) for k in pick],
              "textfont": {"size": 12, "color": "#333333"}, "marker": {"size": 3, "color": "#333333"},
              "name": f"visit order (every {step} numbered)", "hoverinfo": "text"}
    return [line_trace(np.vstack(parts), f"{_count(len(poses), 'base visit')}: footprint, heading, mast to the "
                                         f"lifted arm", "#555555", width=4), labels]


def force_range(force: np.ndarray, target: float) -> tuple[float, float]:
    """The fixed colour range (0, top) N of a force picture: twice the target force when known,
    else the 99th percentile (rounded up to 0.5 N)."""
    if target > 0:
        return 0.0, 2.0 * float(target)
    top = float(np.percentile(force, 99)) if len(force) else 1.0
    return 0.0, max(0.5, math.ceil(top * 2.0) / 2.0)


def ink_traces(ink: np.ndarray, force: np.ndarray, value_range: tuple[float, float]) -> list[dict]:
    """Ink samples (M, 3) m coloured by ``force`` (M,) N on the fixed ``value_range``; samples
    above its top are a separate trace in :data:`OVERFLOW_COLOR`."""
    ink, force = np.asarray(ink, float), np.asarray(force, float)
    if len(ink) > MAX_INK:
        pick = np.linspace(0, len(ink) - 1, MAX_INK).astype(int)
        ink, force = ink[pick], force[pick]
    lo, hi = value_range
    over = force > hi
    c = _coords(ink[~over])
    traces = [{"type": "scatter3d", "mode": "markers", "name": f"ink, coloured by pen force ({_count(len(c), 'sample')})",
               "x": [p[0] for p in c], "y": [p[1] for p in c], "z": [p[2] for p in c],
               "marker": {"size": 2, "color": _coords(force[~over]), "cmin": lo, "cmax": hi,
                          "colorscale": "Viridis",
                          "colorbar": {"title": {"text": f"pen force (N)<br>fixed {lo:g}–{hi:g} N"}, "len": 0.6}},
               "hovertemplate": "%{marker.color:.2f} N<extra></extra>"}]
    if np.any(over):
        c = _coords(ink[over])
        traces.append({"type": "scatter3d", "mode": "markers", "name": f"ink above {hi:g} N, beyond the scale ({_count(int(over.sum()), 'sample')})",
                       "x": [p[0] for p in c], "y": [p[1] for p in c], "z": [p[2] for p in c],
                       "marker": {"size": 3, "color": OVERFLOW_COLOR, "symbol": "diamond"}})
    return traces
