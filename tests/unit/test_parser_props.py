"""Property tests (hypothesis) of the two drawing parsers.

SVG: generated documents of random shapes in random nested transforms give strokes matching the
analytic geometry (straight shapes: their exact transformed lengths and corners; circles and
ellipses: every curve point on the transformed conic); documents with random junk attribute and
transform values give valid strokes or an :class:`SskError`, never another exception.
Pen recordings: random recordings give valid strokes that keep collinear input collinear and do
not depend on the units, the y direction or where the drawing sits; random junk JSON gives
valid strokes or an :class:`SskError`.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ssk_cli.drawing.pen import recording_to_strokes
from ssk_cli.drawing.svg import svg_to_strokes
from ssk_cli.errors import SskError

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
W, H = 400.0, 300.0   # page in mm; viewBox in the same numbers: one user unit = 1 mm
MM = 1e-3


def document(body: str) -> bytes:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{W:g}mm" height="{H:g}mm" '
            f'viewBox="0 0 {W:g} {H:g}">{body}</svg>').encode()


def quiet_parse(data: bytes):
    """Strokes, unclipped: random shapes may leave the page, their geometry is what is checked."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return svg_to_strokes(data, clip="none")


def curve_points(segments: np.ndarray, n: int = 33) -> np.ndarray:
    """(K, 4, 2) cubics → (K, n, 2) points at uniform t."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    basis = np.stack([(1 - t) ** 3, 3 * (1 - t) ** 2 * t, 3 * (1 - t) * t ** 2, t ** 3])  # (4, n, 1)
    return np.einsum("jnx,kjd->knd", basis, segments)


def to_paper(points_user: np.ndarray) -> np.ndarray:
    return np.c_[points_user[:, 0] * MM, (H - points_user[:, 1]) * MM]


# ---- random transforms (SVG definitions written out as matrices) ---------------------------
number = st.floats(-50, 50, allow_nan=False).map(lambda v: round(v, 2))
factor = st.floats(0.4, 2.5).map(lambda v: round(v, 3)) | st.floats(-2.5, -0.4).map(lambda v: round(v, 3))
degrees = st.floats(-180, 180).map(lambda v: round(v, 1))
transform_op = st.one_of(
    st.tuples(st.just("translate"), st.tuples(number, number)),
    st.tuples(st.just("scale"), st.tuples(factor, factor)),
    st.tuples(st.just("rotate"), st.tuples(degrees)),
    st.tuples(st.just("skewX"), st.tuples(st.floats(-40, 40).map(lambda v: round(v, 1)))),
    st.tuples(st.just("matrix"), st.tuples(factor, number.map(lambda v: v / 100), number.map(lambda v: v / 100),
                                           factor, number, number)),
)


def op_matrix(name: str, v: tuple) -> np.ndarray:
    if name == "translate":
        return np.array([[1, 0, v[0]], [0, 1, v[1]], [0, 0, 1]], float)
    if name == "scale":
        return np.diag([v[0], v[1], 1.0])
    if name == "rotate":
        c, s = math.cos(math.radians(v[0])), math.sin(math.radians(v[0]))
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if name == "skewX":
        return np.array([[1, math.tan(math.radians(v[0])), 0], [0, 1, 0], [0, 0, 1]])
    a, b, c, d, e, f = v
    return np.array([[a, c, e], [b, d, f], [0, 0, 1]])


def ops_text(ops) -> str:
    return " ".join(f"{name}({','.join(repr(x) for x in v)})" for name, v in ops)


def ops_matrix(ops) -> np.ndarray:
    m = np.eye(3)
    for name, v in ops:
        m = m @ op_matrix(name, v)
    return m


def apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ m[:2, :2].T + m[:2, 2]


# ---- random shapes, with their analytic description ---------------------------------------
coordinate = st.floats(20, 280, allow_nan=False).map(lambda v: round(v, 2))
point = st.tuples(coordinate, coordinate)


@st.composite
def shape(draw):
    """(SVG element text, kind, data): kind 'poly' with vertices (closed or not), or 'conic'
    with centre and radii."""
    kind = draw(st.sampled_from(["line", "polyline", "polygon", "rect", "circle", "ellipse"]))
    style = 'fill="none" stroke="#000"'
    if kind == "line":
        a, b = draw(point), draw(point)
        assume(math.dist(a, b) > 1.0)
        return f'<line x1="{a[0]}" y1="{a[1]}" x2="{b[0]}" y2="{b[1]}" {style}/>', "poly", (np.array([a, b]), False)
    if kind in ("polyline", "polygon"):
        pts = draw(st.lists(point, min_size=2, max_size=6))
        arr = np.array(pts)
        assume(np.all(np.linalg.norm(np.diff(arr, axis=0), axis=1) > 1.0))
        closed = kind == "polygon"
        if closed:
            assume(math.dist(pts[0], pts[-1]) > 1.0)
        text = " ".join(f"{x},{y}" for x, y in pts)
        return f'<{kind} points="{text}" {style}/>', "poly", (arr, closed)
    if kind == "rect":
        (x, y), w, h = draw(point), draw(st.floats(2, 100).map(lambda v: round(v, 2))), \
            draw(st.floats(2, 100).map(lambda v: round(v, 2)))
        corners = np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
        return f'<rect x="{x}" y="{y}" width="{w}" height="{h}" {style}/>', "poly", (corners, True)
    c = draw(point)
    rx = draw(st.floats(2, 60).map(lambda v: round(v, 2)))
    ry = rx if kind == "circle" else draw(st.floats(2, 60).map(lambda v: round(v, 2)))
    text = (f'<circle cx="{c[0]}" cy="{c[1]}" r="{rx}" {style}/>' if kind == "circle" else
            f'<ellipse cx="{c[0]}" cy="{c[1]}" rx="{rx}" ry="{ry}" {style}/>')
    return text, "conic", (np.array(c), rx, ry)


@st.composite
def placed_shapes(draw):
    """A list of (element text, kind, data, matrix): each shape inside 0–2 nested groups with
    transforms, and a transform of its own."""
    out = []
    for _ in range(draw(st.integers(1, 4))):
        element, kind, data = draw(shape())
        own = draw(st.lists(transform_op, max_size=2))
        groups = draw(st.lists(st.lists(transform_op, min_size=1, max_size=2), max_size=2))
        matrix = np.eye(3)
        for g in groups:
            matrix = matrix @ ops_matrix(g)
        matrix = matrix @ ops_matrix(own)
        assume(abs(np.linalg.det(matrix[:2, :2])) > 0.05)
        if own:
            element = element.replace("/>", f' transform="{ops_text(own)}"/>')
        for g in reversed(groups):
            element = f'<g transform="{ops_text(g)}">{element}</g>'
        out.append((element, kind, data, matrix))
    return out


@SETTINGS
@given(shapes=placed_shapes())
def test_random_shapes_under_nested_transforms_match_their_geometry(shapes):
    strokes = quiet_parse(document("".join(s[0] for s in shapes)))
    strokes.validate()
    assert strokes.width == pytest.approx(W * MM) and strokes.height == pytest.approx(H * MM)
    assert strokes.n_strokes == len(shapes)  # one pen-down run per shape, in document order
    tol = 1e-6 + 1e-9  # the default arc tolerance, metres
    for k, (_, kind, data, matrix) in enumerate(shapes):
        segments = strokes.segments[strokes.segment_stroke == k]
        pts = curve_points(segments).reshape(-1, 2)
        if kind == "poly":
            vertices, closed = data
            if closed:
                vertices = np.vstack([vertices, vertices[:1]])
            paper = to_paper(apply(matrix, vertices))
            expected = np.linalg.norm(np.diff(paper, axis=0), axis=1).sum()
            length = np.linalg.norm(np.diff(curve_points(segments), axis=1), axis=2).sum()
            assert length == pytest.approx(expected, rel=1e-9, abs=1e-12)
            # every drawn corner is one of the analytic vertices, starting at the first
            starts = segments[:, 0]
            assert np.allclose(starts[0], paper[0], atol=1e-12)
            assert np.allclose(segments[-1, 3], paper[-1], atol=1e-12)
            gaps = np.linalg.norm(starts[:, None, :] - paper[None, :, :], axis=2).min(axis=1)
            assert gaps.max() < 1e-12
        else:
            centre, rx, ry = data
            # back to the shape's own frame (user units), where the conic is axis-aligned
            local_user = np.c_[pts[:, 0] / MM, H - pts[:, 1] / MM]
            inverse = np.linalg.inv(matrix)
            local = apply(inverse, local_user) - centre
            radius = np.hypot(local[:, 0] / rx, local[:, 1] / ry)
            # a deviation of tol metres on paper is at most this far in the local frame, relative
            smallest_gain = np.linalg.svd(matrix[:2, :2], compute_uv=False).min()
            slack = tol / MM / smallest_gain / min(rx, ry) * 1.01 + 1e-9
            assert np.abs(radius - 1.0).max() <= slack


# ---- junk documents ------------------------------------------------------------------------
junk_value = st.sampled_from(["", " ", "abc", "-5", "-0", "0", "1e999", "-1e999", "nan", "inf", "10%", "1,2,,3",
                              "1e-320", "5px", "3mm", "2em", "+-3", ".", "1..2", "1e", "0x10", "\u00a0 7"])
junk_transform = st.sampled_from(["rotate(", "scale(0)", "matrix(0 0 0 0 0 0)", "matrix(1 2 3)", "translate()",
                                  "skewX(90)", "scale(1e308)", "rotate(nan)", "foo(1)", "scale(,)",
                                  "translate(1 2) scale(-1)", "matrix(1,0,0,1,1e308,0)", ""])
element_name = st.sampled_from(["line", "rect", "circle", "ellipse", "polyline", "polygon", "path", "g", "use",
                                "svg", "text", "image"])
attribute_name = st.sampled_from(["x", "y", "x1", "y1", "x2", "y2", "width", "height", "r", "rx", "ry", "cx",
                                  "cy", "points", "d", "stroke", "fill", "stroke-width", "viewBox",
                                  "preserveAspectRatio", "href"])


@st.composite
def junk_element(draw):
    name = draw(element_name)
    attrs = {a: draw(junk_value | point.map(lambda p: f"{p[0]} {p[1]}")) for a in
             draw(st.lists(attribute_name, max_size=6, unique=True))}
    if name == "path":
        attrs["d"] = draw(st.sampled_from(["M 0 0 L 10 10", "M", "L 5 5", "M 0 0 A 5 5 0 1 1 0 0", "M 1 1 Q",
                                           "M 0 0 C 1 1 2 2", "M 1e308 0 L -1e308 0", "m 0 0 z z", "M 0,0 h 5 v 5 z",
                                           "M 0 0 A 0 0 0 0 0 10 10", "M 0 0 A 5 5 0 2 1 9 9"]))
    if draw(st.booleans()):
        attrs["transform"] = draw(junk_transform)
    attrs.setdefault("stroke", "#000")
    text = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    if name in ("g", "svg") and draw(st.booleans()):
        return f'<{name} {text}><line x1="0" y1="0" x2="10" y2="10" stroke="#000"/></{name}>'
    return f"<{name} {text}/>"


@settings(max_examples=40, deadline=None, derandomize=True)
@given(elements=st.lists(junk_element(), min_size=1, max_size=5),
       root=st.sampled_from(['width="100mm" height="50mm"', 'width="0" height="10"', 'viewBox="0 0 0 0"',
                             'width="-5mm" height="5mm"', 'viewBox="0 0 100"', 'width="abc"', "",
                             'width="100%" height="1e999"']))
def test_junk_documents_give_strokes_or_an_ssk_error(elements, root):
    data = (f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" {root}>'
            + "".join(elements) + "</svg>").encode()
    try:
        strokes = quiet_parse(data)
    except SskError as exc:
        assert str(exc).strip()
        return
    strokes.validate()
    assert np.isfinite(strokes.segments).all()
    assert strokes.width > 0 and strokes.height > 0


# ---- pen recordings --------------------------------------------------------------------------
sample_xy = st.floats(-300, 300, allow_nan=False, allow_infinity=False)
pressure = st.floats(0, 1)


@st.composite
def recording(draw):
    """A pen recording (mm, y down) of 1–3 strokes of 1–40 samples each."""
    strokes = []
    for _ in range(draw(st.integers(1, 3))):
        n = draw(st.integers(1, 40))
        start = np.array([draw(sample_xy), draw(sample_xy)])
        steps = np.array(draw(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=n, max_size=n)))
        xy = start + np.cumsum(steps, axis=0)
        p = draw(st.lists(pressure, min_size=n, max_size=n))
        strokes.append([[float(x), float(y), float(q), 0.01 * i] for i, ((x, y), q) in enumerate(zip(xy, p))])
    return {"units": "mm", "y_down": True, "strokes": strokes}


def pen(doc) -> object:
    return recording_to_strokes(json.dumps(doc).encode())


def same_strokes(a, b, atol=1e-12):
    assert np.array_equal(a.segment_stroke, b.segment_stroke)
    assert np.allclose(a.segments, b.segments, atol=atol, rtol=1e-9)
    assert np.allclose(a.segment_pressure, b.segment_pressure, atol=1e-9)
    assert a.width == pytest.approx(b.width, rel=1e-9, abs=atol)


@SETTINGS
@given(doc=recording())
def test_random_recordings_give_valid_strokes_in_their_box(doc):
    strokes = pen(doc)
    strokes.validate()
    assert strokes.n_strokes == len(doc["strokes"]) and strokes.source == "pen"
    pts = curve_points(strokes.segments, n=201).reshape(-1, 2)
    # the origin is the strokes' bounding-box corner, width/height its size (to the sampling:
    # an extreme between two samples at t steps of 1/200 is missed by < 1e-5 of the size)
    slack = 1e-5 * max(strokes.width, strokes.height) + 1e-12
    assert np.allclose(pts.min(axis=0), 0.0, atol=slack) and pts.min() >= -1e-15
    assert pts.max(axis=0) == pytest.approx([strokes.width, strokes.height], abs=slack)
    assert np.all(pts.max(axis=0) <= [strokes.width + 1e-15, strokes.height + 1e-15])
    # the smoothed strokes stay within the recorded samples' box
    raw = np.array([s[:2] for stroke in doc["strokes"] for s in stroke]) * MM
    assert strokes.width <= np.ptp(raw[:, 0]) + 1e-9 and strokes.height <= np.ptp(raw[:, 1]) + 1e-9
    assert strokes.segment_pressure.min() >= 0 and strokes.segment_pressure.max() <= 1


@SETTINGS
@given(doc=recording(), shift=st.tuples(st.floats(-1000, 1000), st.floats(-1000, 1000)))
def test_recordings_do_not_depend_on_units_direction_or_position(doc, shift):
    reference = pen(doc)
    in_metres = {"units": "m", "y_down": True,
                 "strokes": [[[x * MM, y * MM, p, t] for x, y, p, t in s] for s in doc["strokes"]]}
    same_strokes(pen(in_metres), reference)
    in_px = {"units": "px", "dpi": 254, "y_down": True,  # 254 dpi: 10 px per mm
             "strokes": [[[x * 10, y * 10, p, t] for x, y, p, t in s] for s in doc["strokes"]]}
    same_strokes(pen(in_px), reference)
    y_up = {"units": "mm", "y_down": False, "strokes": [[[x, -y, p, t] for x, y, p, t in s] for s in doc["strokes"]]}
    same_strokes(pen(y_up), reference)
    moved = {"units": "mm", "y_down": True,
             "strokes": [[[x + shift[0], y + shift[1], p, t] for x, y, p, t in s] for s in doc["strokes"]]}
    same_strokes(pen(moved), reference, atol=1e-9)


@SETTINGS
@given(start=st.tuples(sample_xy, sample_xy), angle=st.floats(0, 2 * math.pi),
       steps=st.lists(st.floats(0.0, 8.0), min_size=2, max_size=40), p=st.lists(pressure, min_size=40, max_size=40))
def test_a_straight_recording_stays_straight(start, angle, steps, p):
    """Samples along one line (any spacing, any pressure) give curves on that line."""
    direction = np.array([math.cos(angle), math.sin(angle)])
    along = np.cumsum(steps)
    xy = np.array(start) + along[:, None] * direction
    doc = {"units": "mm", "strokes": [[[float(x), float(y), q] for (x, y), q in zip(xy, p)]]}
    strokes = pen(doc)
    pts = curve_points(strokes.segments).reshape(-1, 2) / MM
    # the output is the input frame shifted (to its box corner): the same line, offset
    normal = np.array([-direction[1], direction[0]])
    rounding = 1e-9 * (1.0 + np.abs(xy).max())
    assert np.ptp(pts @ normal) < 1e-6 + rounding
    assert np.ptp(pts @ direction) <= np.ptp(xy @ direction) + 1e-6 + rounding


json_scalar = st.none() | st.booleans() | st.integers(-10, 10) | st.floats(allow_nan=False) | st.text(max_size=4)
json_value = st.recursive(json_scalar, lambda inner: st.lists(inner, max_size=4)
                          | st.dictionaries(st.text(max_size=3), inner, max_size=3), max_leaves=20)
junk_recording = st.fixed_dictionaries(
    {}, optional={"units": st.sampled_from(["mm", "px", "m", "in", ""]) | json_scalar,
                  "dpi": json_scalar, "y_down": json_scalar,
                  "strokes": st.lists(st.lists(st.lists(json_scalar | st.floats(-10, 10), max_size=5), max_size=4)
                                      | json_value, max_size=3) | json_value})


@settings(max_examples=60, deadline=None, derandomize=True)
@given(doc=junk_recording | json_value, as_text=st.booleans())
def test_junk_json_gives_strokes_or_an_ssk_error(doc, as_text):
    data = json.dumps(doc)
    try:
        strokes = recording_to_strokes(data if as_text else data.encode())
    except SskError as exc:
        assert str(exc).strip()
        return
    strokes.validate()
    assert np.isfinite(strokes.segments).all()


@settings(max_examples=40, deadline=None, derandomize=True)
@given(data=st.binary(max_size=60) | st.text(max_size=60).map(str.encode))
def test_random_bytes_are_refused_cleanly(data):
    try:
        recording_to_strokes(data)
    except SskError:
        return
