"""Property tests of the SVG reader (hypothesis): random shapes under random transforms
match their analytic geometry; random paths written in shorthand, relative, implicit and
compact forms equal the same path written out in absolute M/L/C/Q/A."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ssk_cli.drawing.svg import svg_to_strokes
from tests.unit.test_svg import TOL_PX, bezier_points, polyline_length, svg, user

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True)
H = 1000.0   # document height in px

# ----------------------------------------------------------------------------------------
# transforms, with their matrices written out from the SVG definitions
def _op_matrix(name: str, v: tuple) -> np.ndarray:
    if name == "translate":
        return np.array([[1, 0, v[0]], [0, 1, v[1]], [0, 0, 1]], float)
    if name == "scale":
        return np.diag([v[0], v[1], 1.0])
    if name == "rotate":
        a = math.radians(v[0])
        r = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        t = np.array([[1, 0, v[1]], [0, 1, v[2]], [0, 0, 1]], float)
        return t @ r @ np.linalg.inv(t)
    if name == "skewX":
        return np.array([[1, math.tan(math.radians(v[0])), 0], [0, 1, 0], [0, 0, 1]])
    if name == "skewY":
        return np.array([[1, 0, 0], [math.tan(math.radians(v[0])), 1, 0], [0, 0, 1]])
    a, b, c, d, e, f = v
    return np.array([[a, c, e], [b, d, f], [0, 0, 1]])


coord = st.floats(-200, 200, allow_nan=False).map(lambda v: round(v, 3))
positive = st.floats(0.3, 3.0).map(lambda v: round(v, 3))
angle = st.floats(-180, 180).map(lambda v: round(v, 2))
op = st.one_of(
    st.tuples(st.just("translate"), st.tuples(coord, coord)),
    st.tuples(st.just("scale"), st.tuples(positive, positive)),
    st.tuples(st.just("rotate"), st.tuples(angle, coord, coord)),
    st.tuples(st.just("skewX"), st.tuples(st.floats(-50, 50).map(lambda v: round(v, 2)))),
    st.tuples(st.just("skewY"), st.tuples(st.floats(-50, 50).map(lambda v: round(v, 2)))),
    st.tuples(st.just("matrix"), st.tuples(positive, st.floats(-0.5, 0.5).map(lambda v: round(v, 3)),
                                           st.floats(-0.5, 0.5).map(lambda v: round(v, 3)), positive, coord, coord)),
)
transforms = st.lists(op, min_size=0, max_size=3)
separators = st.sampled_from([" ", ",", ", ", "  "])


def transform_text(ops, sep: str) -> str:
    return sep.join(f"{name}({' '.join(repr(x) for x in v)})" for name, v in ops)


def transform_matrix(ops) -> np.ndarray:
    m = np.eye(3)
    for name, v in ops:
        m = m @ _op_matrix(name, v)
    return m


def to_local(points_user: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    inv = np.linalg.inv(matrix)
    return points_user @ inv[:2, :2].T + inv[:2, 2]


def local_tolerance(matrix: np.ndarray) -> float:
    """A deviation of TOL_PX in the document is at most this much in local units."""
    return TOL_PX / np.linalg.svd(matrix[:2, :2], compute_uv=False).min() + 1e-7


# ----------------------------------------------------------------------------------------
@SETTINGS
@given(x=coord, y=coord, w=st.floats(1, 300), h=st.floats(1, 300), r_fraction=st.floats(0, 1),
       ops=transforms, sep=separators, split=st.booleans())
def test_rounded_rect_under_transforms_lies_on_its_outline(x, y, w, h, r_fraction, ops, sep, split):
    # circular corners: ry follows the one rx given (clamping of each is tested elsewhere)
    matrix = transform_matrix(ops)
    r = r_fraction * min(w, h) / 2
    shape = f'<rect x="{x}" y="{y}" width="{w}" height="{h}" rx="{r}" stroke="black"/>'
    if split and ops:   # the same transform list spread over nested groups
        body = shape
        for name, v in reversed(ops):
            body = f'<g transform="{transform_text([(name, v)], sep)}">{body}</g>'
    else:
        body = shape.replace("<rect", f'<rect transform="{transform_text(ops, sep)}"')
    s = svg_to_strokes(svg(body, f'width="{H}" height="{H}"'), clip="none")
    pts = to_local(user(bezier_points(s.segments, 60).reshape(-1, 2), H), matrix)
    rr = min(r, w / 2, h / 2)
    half = np.array([w / 2, h / 2])
    q = np.abs(pts - [x + w / 2, y + h / 2]) - (half - rr)
    distance = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0) - rr
    assert np.abs(distance).max() <= local_tolerance(matrix) + 1e-9 * (abs(x) + abs(y) + w + h)
    perimeter = 2 * (w + h) - (8 - 2 * math.pi) * rr
    assert abs(polyline_length(pts) - perimeter) <= 2e-3 * perimeter


@SETTINGS
@given(cx=coord, cy=coord, r=st.floats(0.5, 400), ops=transforms, tolerance=st.sampled_from([1e-4, 1e-6]))
def test_circle_under_transforms_stays_within_the_arc_tolerance(cx, cy, r, ops, tolerance):
    matrix = transform_matrix(ops)
    body = f'<circle cx="{cx}" cy="{cy}" r="{r}" stroke="black" transform="{transform_text(ops, " ")}"/>'
    s = svg_to_strokes(svg(body, f'width="{H}" height="{H}"'), arc_tolerance=tolerance, clip="none")
    pts = to_local(user(bezier_points(s.segments, 60).reshape(-1, 2), H), matrix)
    radial = np.abs(np.linalg.norm(pts - [cx, cy], axis=1) - r)
    sigma_max = np.linalg.norm(matrix[:2, :2], 2)
    # the deviation in the document, in metres, is at most σ_max × the local deviation
    assert radial.max() * sigma_max * (0.0254 / 96) <= tolerance * 1.001 + 1e-12
    # closed, and C0 between consecutive cubics
    np.testing.assert_array_equal(s.segments[-1, 3], s.segments[0, 0])
    np.testing.assert_allclose(s.segments[1:, 0], s.segments[:-1, 3], atol=1e-15)


# ----------------------------------------------------------------------------------------
# random paths: shorthand/relative/implicit/compact text vs an absolute reference
dyadic = st.integers(-1600, 1600).map(lambda k: k / 8.0)      # exact sums in binary
point = st.tuples(dyadic, dyadic)
step = st.one_of(
    st.tuples(st.just("L"), point),
    st.tuples(st.just("H"), dyadic),
    st.tuples(st.just("V"), dyadic),
    st.tuples(st.just("C"), st.tuples(point, point, point)),
    st.tuples(st.just("S"), st.tuples(point, point)),
    st.tuples(st.just("Q"), st.tuples(point, point)),
    st.tuples(st.just("T"), point),
    st.tuples(st.just("A"), st.tuples(st.integers(1, 80).map(float), st.integers(1, 80).map(float),
                                      st.integers(-90, 90).map(float), st.booleans(), st.booleans(), point)),
    st.tuples(st.just("Z"), st.none()),
)


def fmt(v: float, compact: bool) -> str:
    text = repr(float(v))
    text = text[:-2] if text.endswith(".0") else text
    if compact and text.startswith("0."):
        text = text[1:]
    elif compact and text.startswith("-0."):
        text = "-" + text[2:]
    return text


def join(numbers: list[str], compact: bool) -> str:
    out = ""
    for t in numbers:
        if out and not (compact and (t[0] == "-" or (t[0] == "." and "." in out.split(" ")[-1].split(",")[-1]))):
            out += " "
        out += t
    return out


def write_paths(start, steps, compact: bool):
    """(reference d, tested d): the reference uses absolute M/L/C/Q/A and Z only."""
    x, y = start
    sx, sy = start
    ref = [f"M {x} {y}"]
    test = ["m" + join([fmt(x, compact), fmt(y, compact)], compact)]
    prev_c = prev_q = None
    last_letter = None
    for kind, arg in steps:
        letter = None
        if kind == "L":
            nx, ny = arg
            ref.append(f"L {nx} {ny}")
            nums, letter = [nx - x, ny - y], "l"
            prev_c = prev_q = None
        elif kind == "H":
            nx, ny = arg, y
            ref.append(f"L {nx} {ny}")
            nums, letter = [nx - x], "h"
            prev_c = prev_q = None
        elif kind == "V":
            nx, ny = x, arg
            ref.append(f"L {nx} {ny}")
            nums, letter = [ny - y], "v"
            prev_c = prev_q = None
        elif kind == "C":
            (x1, y1), (x2, y2), (nx, ny) = arg
            ref.append(f"C {x1} {y1} {x2} {y2} {nx} {ny}")
            nums, letter = [x1 - x, y1 - y, x2 - x, y2 - y, nx - x, ny - y], "c"
            prev_c, prev_q = (x2, y2), None
        elif kind == "S":
            (x2, y2), (nx, ny) = arg
            x1, y1 = (2 * x - prev_c[0], 2 * y - prev_c[1]) if prev_c else (x, y)
            ref.append(f"C {x1} {y1} {x2} {y2} {nx} {ny}")
            nums, letter = [x2 - x, y2 - y, nx - x, ny - y], "s"
            prev_c, prev_q = (x2, y2), None
        elif kind == "Q":
            (x1, y1), (nx, ny) = arg
            ref.append(f"Q {x1} {y1} {nx} {ny}")
            nums, letter = [x1 - x, y1 - y, nx - x, ny - y], "q"
            prev_c, prev_q = None, (x1, y1)
        elif kind == "T":
            nx, ny = arg
            x1, y1 = (2 * x - prev_q[0], 2 * y - prev_q[1]) if prev_q else (x, y)
            ref.append(f"Q {x1} {y1} {nx} {ny}")
            nums, letter = [nx - x, ny - y], "t"
            prev_c, prev_q = None, (x1, y1)
        elif kind == "A":
            rx, ry, phi, large, sweep, (nx, ny) = arg
            ref.append(f"A {rx} {ry} {phi} {int(large)} {int(sweep)} {nx} {ny}")
            flags = f"{int(large)}{int(sweep)}" if compact else f"{int(large)} {int(sweep)}"
            test.append(("" if last_letter == "a" else "a") + " " + " ".join(
                [fmt(rx, compact), fmt(ry, compact), fmt(phi, compact), flags,
                 join([fmt(nx - x, compact), fmt(ny - y, compact)], compact)]))
            x, y = nx, ny
            last_letter = "a"
            prev_c = prev_q = None
            continue
        else:  # Z
            ref.append("Z")
            test.append("z")
            x, y = sx, sy
            last_letter = "z"
            prev_c = prev_q = None
            continue
        # implicit repetition: the letter is left out when it repeats (not after M for l)
        text = join([fmt(v, compact) for v in nums], compact)
        repeat = letter == last_letter and letter not in "hv"
        test.append((" " if repeat else letter) + text)
        x, y = nx, ny
        last_letter = letter
    return " ".join(ref), "".join(test)


@SETTINGS
@given(start=point, steps=st.lists(step, min_size=1, max_size=12), compact=st.booleans())
def test_random_paths_equal_their_absolute_longhand(start, steps, compact):
    ref, tested = write_paths(start, steps, compact)
    attrs = f'width="{H}" height="{H}"'
    try:
        want = svg_to_strokes(svg(f'<path d="{ref}" stroke="black" fill="none"/>', attrs))
    except Exception as exc:     # only the "nothing drawable" case is allowed (all zero-length)
        from ssk_cli.errors import EmptyInputError
        assert isinstance(exc, EmptyInputError)
        return
    got = svg_to_strokes(svg(f'<path d="{tested}" stroke="black" fill="none"/>', attrs))
    np.testing.assert_allclose(got.segments, want.segments, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got.segment_stroke, want.segment_stroke)


# ----------------------------------------------------------------------------------------
# damaged documents: a valid drawing or an SskError, never another exception
CORPUS = [
    svg('<g transform="translate(10 20) rotate(30)" stroke="red"><rect x="1mm" width="50%" height="20" rx="4"/>'
        '<path d="M10-20A5.5.3-4 010-.1q 5 5 10 0t 10 0s 5 5 10 0z"/></g>'
        '<svg x="10" y="10" width="50" height="50" viewBox="0 0 10 10" preserveAspectRatio="xMinYMax slice">'
        '<circle cx="5" cy="5" r="4" fill="blue"/></svg><use href="#e" x="5"/>'
        '<defs><ellipse id="e" rx="3" ry="2" style="stroke: rgb(10%, 20%, 30%)"/></defs>'
        '<polyline points="0,0 10,10 20 0" stroke="currentColor" color="#abc"/><text>t</text>'),
    b'<?xml version="1.0" encoding="UTF-8"?><!DOCTYPE svg [<!ENTITY w "120">]>'
    + svg('<style>.a{stroke:#00f} #b{fill:none}</style><line class="a" x2="&w;"/><polygon id="b" class="a" points="1 1 5 5 1 5"/>',
          'width="10cm" height="5cm" viewBox="0,0,100,50"'),
]


@settings(max_examples=150, deadline=None, derandomize=True)
@given(which=st.integers(0, len(CORPUS) - 1),
       edits=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 3), st.binary(min_size=0, max_size=4)),
                      min_size=1, max_size=4))
def test_damaged_documents_give_strokes_or_an_ssk_error(which, edits):
    import warnings

    from ssk_cli.errors import SskError

    data = bytearray(CORPUS[which])
    for where, cut, insert in edits:
        i = int(where * (len(data) - 1))
        data[i:i + cut] = insert
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            s = svg_to_strokes(bytes(data))
        except SskError as exc:
            assert str(exc)
            return
    s.validate()
    assert np.isfinite(s.segments).all() and s.width > 0 and s.height > 0
