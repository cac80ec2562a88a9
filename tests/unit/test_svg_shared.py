"""The SVG reader on the real third-party files of ../shared/data/svg (see its SOURCES.md):
every file is read or refused with an SskError, the resvg cases match their stated geometry,
the W3C cases give their stated counts."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from ssk_cli.drawing.svg import svg_to_strokes
from ssk_cli.errors import EmptyInputError, SskError
from tests.conftest import SHARED
from ssk_cli import tolerances
from tests.unit.test_svg import TOL_PX, U, bezier_points, polyline_length, stroke_length, stroke_segments, user

SVG_DIR = SHARED / "data" / "svg"
# the resvg suite (conformance/resvg_suite, 586 files) is scored against its reference PNGs by
# tests/unit/test_svg_oracle.py instead
FILES = sorted(p.relative_to(SVG_DIR).as_posix() for p in SVG_DIR.rglob("*.svg")
               if "resvg_suite" not in p.parts) if SVG_DIR.is_dir() else ["absent"]


def load(shared_data, name: str, **kw):
    data = (shared_data / "svg" / name).read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return svg_to_strokes(data, **kw)


def resvg(shared_data, test: str):
    """A resvg case (viewBox 0 0 200 200 unless stated) and its height in user units."""
    s = load(shared_data, f"conformance/resvg/{test}.svg")
    return s, s.height / U


def points_of(s, index: int, height: float, n: int = 100) -> np.ndarray:
    return user(bezier_points(stroke_segments(s, index), n).reshape(-1, 2), height)


def corners(s, index: int, height: float) -> np.ndarray:
    """Start points of a stroke's segments, in user units."""
    return user(stroke_segments(s, index)[:, 0], height)


# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", FILES)
def test_every_shared_svg_is_read_or_refused_clearly(shared_data, name):
    for fills in ("outline", "skip"):
        try:
            s = load(shared_data, name, fills=fills)
        except SskError as exc:
            assert str(exc) and "\n" not in str(exc)
            assert fills == "skip" and isinstance(exc, EmptyInputError), f"{name}: {exc}"
            continue
        s.validate()
        assert s.width > 0 and s.height > 0 and s.source == "svg"
        assert np.isfinite(s.segments).all()
        # C0 inside every stroke: each segment starts where the previous one ended
        same = s.segment_stroke[1:] == s.segment_stroke[:-1]
        gap = np.linalg.norm(s.segments[1:, 0] - s.segments[:-1, 3], axis=1)[same]
        assert gap.size == 0 or gap.max() <= 1e-12 * max(s.width, s.height, 1.0)


def test_broken_xml_declaration_file_is_read(shared_data):
    s = load(shared_data, "lineart/vpype_plotter_vision_bunny.svg")
    assert s.n_strokes == 2694 and s.layer_color == ["#ff0000"]
    assert (s.width, s.height) == pytest.approx((1760 * U, 1084 * U))


def test_physical_sizes_of_real_drawings(shared_data):
    assert (load(shared_data, "lineart/axidraw_signatures.svg").width,
            load(shared_data, "lineart/axidraw_signatures.svg").height) == pytest.approx((11 * 0.0254, 8.5 * 0.0254))
    skull = load(shared_data, "lineart/vpype_multi_skull.svg")
    assert (skull.width, skull.height) == pytest.approx((0.42, 0.297))
    assert skull.n_strokes == 8744 and skull.layer_color == ["#0000ff"]
    a4 = load(shared_data, "lineart/vpype_two_layers_a4.svg")
    assert (a4.width, a4.height) == pytest.approx((0.21, 0.297))
    # two layers of 200 lines each, the colour set on the layer <g>
    assert a4.layer_color == ["#ff0000", "#0000ff"]
    assert np.bincount(a4.stroke_layer).tolist() == [200, 200]


def test_fill_only_drawing_with_skip_says_why(shared_data):
    with pytest.raises(EmptyInputError, match="fill-only"):
        load(shared_data, "lineart/ocal_peace_dove.svg", fills="skip")


def test_svgpathtools_groups_path00(shared_data):
    s = load(shared_data, "parser/svgpathtools_groups.svg")
    h = s.height / U
    assert h == pytest.approx(365)
    first = stroke_segments(s, 0)
    np.testing.assert_allclose(user(first[[0], 0], h), [[234.5, 111.5]], atol=1e-9)
    np.testing.assert_allclose(user(first[[-1], 3], h), [[234.5, 86.5]], atol=1e-9)


# ----------------------------------------------------------------------------------------
# resvg: expected geometry from SOURCES.md
@pytest.mark.parametrize("test,index,want,atol", [
    ("transform__nested-transforms-2", 0, [[70, 20], [150, 100], [150, 180], [70, 100]], 1e-9),
    ("transform__transform-list", 1, [[60, 20], [140, 100], [140, 180], [60, 100]], 1e-9),
    ("transform__matrix", 1, [[87.756, 40.104], [178.584, 65.268], [108.024, 152.136], [17.196, 126.972]], 1e-3),
    ("transform__rotate-at-position", 1,
     [[100, 50 - 25 * math.sqrt(2)], [100 + 60 * math.sqrt(2), 50 + 35 * math.sqrt(2)],
      [100, 50 + 95 * math.sqrt(2)], [100 - 60 * math.sqrt(2), 50 + 35 * math.sqrt(2)]], 1e-9),
    ("svg__preserveAspectRatio=xMidYMid", 0, [[85, 10], [115, 10], [115, 40], [85, 40]], 1e-9),
    ("svg__viewBox-not-at-zero-pos", 0, [[170, 70], [230, 70], [230, 130], [170, 130]], 1e-9),
])
def test_resvg_transformed_rect_corners(shared_data, test, index, want, atol):
    s = load(shared_data, f"conformance/resvg/{test}.svg", clip="none")     # whole shapes
    h = s.height / U
    np.testing.assert_allclose(corners(s, index, h), want, atol=atol)


def test_resvg_rotate_at_position_is_inside_the_red_diamond(shared_data):
    # the red path is drawn slightly inset; the exact corner is x = 184.85
    s, h = resvg(shared_data, "transform__rotate-at-position")
    np.testing.assert_allclose(corners(s, 1, h), corners(s, 0, h), atol=1.01)
    assert corners(s, 1, h)[1, 0] == pytest.approx(184.85, abs=0.01)


def test_resvg_arc_radii_scaled_up(shared_data):
    s, h = resvg(shared_data, "path__M-A")
    p = points_of(s, 0, h) - [90, 70]
    c, sn = math.cos(math.radians(20)), math.sin(math.radians(20))
    local = p @ np.array([[c, sn], [-sn, c]]).T      # rotate by -20°
    # radii 67.42 x 50.57 (stated to 2 decimals) → F within 2·0.005/50.57
    f = (local[:, 0] / 67.42) ** 2 + (local[:, 1] / 50.57) ** 2
    np.testing.assert_allclose(f, 1.0, atol=2.5e-4)
    np.testing.assert_allclose(user(stroke_segments(s, 0)[[0, -1]][:, [0, 3]].reshape(-1, 2), h)[[0, 3]],
                               [[30, 40], [150, 100]], atol=1e-9)
    # a large arc of half the ellipse: centre on the chord midpoint (scaled-up radii)
    assert polyline_length(points_of(s, 0, h, 400)) == pytest.approx(
        _ellipse_half_perimeter(67.4222, 50.5666), rel=2e-3)


def _ellipse_half_perimeter(a: float, b: float) -> float:
    from scipy.special import ellipe
    return 2 * a * ellipe(1 - (b / a) ** 2)


@pytest.mark.parametrize("test", ["path__M-A-trimmed", "polyline__simple-case"])
def test_resvg_compact_syntax_equals_the_red_reference(shared_data, test):
    s, _ = resvg(shared_data, test)
    np.testing.assert_allclose(stroke_segments(s, 1), stroke_segments(s, 0), atol=1e-15)
    assert s.layer_color[:2] == ["#ff0000", "#008000"]


def test_resvg_rect_rx_clamping_gives_the_circle(shared_data):
    s, h = resvg(shared_data, "rect__rx-attribute-clamping")
    for index in (0, 1):
        r = np.linalg.norm(points_of(s, index, h) - [100, 100], axis=1)
        np.testing.assert_allclose(r, 80, atol=TOL_PX)
    np.testing.assert_allclose(stroke_segments(s, 1), stroke_segments(s, 0), atol=1e-15)


def test_resvg_rect_in_mm(shared_data):
    s, h = resvg(shared_data, "rect__mm-values")
    mm = 96 / 25.4
    x, w, r = 5 * mm, 44 * mm, 6 * mm
    p = points_of(s, 0, h)
    np.testing.assert_allclose(p.min(axis=0), [x, x], atol=1e-9)
    np.testing.assert_allclose(p.max(axis=0), [x + w, x + w], atol=1e-9)
    assert polyline_length(points_of(s, 0, h, 400)) == pytest.approx(4 * (w - 2 * r) + 2 * math.pi * r, rel=1e-4)
    assert s.layer_color[0] == "#008000"     # fill-only, outlined in its fill colour


def test_resvg_rounded_rect_matches_the_red_path(shared_data):
    s, h = resvg(shared_data, "rect__rounded-rect")
    red = polyline_length(points_of(s, 0, h, 400))
    green = polyline_length(points_of(s, 1, h, 400))
    assert green == pytest.approx(4 * 120 + 2 * math.pi * 20, rel=1e-4)
    assert red == pytest.approx(green, rel=1e-3)      # the red path is rounded to 0.01


def test_resvg_nested_svg_circle(shared_data):
    s, h = resvg(shared_data, "svg__nested-svg-with-rect-and-viewBox-1")
    np.testing.assert_allclose(np.linalg.norm(points_of(s, 0, h) - [100, 100], axis=1), 30, atol=TOL_PX)
    # the nested viewport (75..125 square) clips the r = 30 circle: four arcs of
    # 90° - 2 acos(25/30) each are left, the frame (198 x 198) is whole
    circle = [i for i in range(s.n_strokes) if s.layer_color[s.stroke_layer[i]] == "#008000"]
    inside = np.vstack([points_of(s, i, h) for i in circle])
    assert np.abs(inside - 100).max() <= 25 + tolerances.CLIP_TOLERANCE / U     # cut within it
    # the visible disc's outline: those arcs and the viewport's sides inside the circle
    arcs = 30 * (2 * math.pi - 8 * math.acos(25 / 30))
    sides = 4 * 2 * math.sqrt(30 ** 2 - 25 ** 2)
    assert sum(stroke_length(s, i) for i in circle) / U == pytest.approx(arcs + sides, rel=1e-3)


def test_resvg_viewbox_offset_is_clipped_to_the_page(shared_data):
    """viewBox="-100 -50 200 100" on a 200 x 100 page: of the frame (198 x 98 at 101, 51 on
    the page) 99 + 49 px show, of the green 60 x 60 square (at 170, 70) 30 + 30 px; a browser
    shows these 208 px, unclipped there are 832."""
    name = "conformance/resvg/svg__viewBox-not-at-zero-pos.svg"
    clipped, whole = load(shared_data, name), load(shared_data, name, clip="none")
    def length(s):
        return sum(stroke_length(s, i) for i in range(s.n_strokes)) / U

    assert length(whole) == pytest.approx(832, rel=1e-9)
    assert length(clipped) == pytest.approx(208, rel=1e-7)
    ink = user(bezier_points(clipped.segments, 50).reshape(-1, 2), 100)
    assert ink.min() >= -1e-5 and ink[:, 0].max() <= 200 + 1e-5 and ink[:, 1].max() <= 100 + 1e-5


def test_resvg_line_with_transform(shared_data):
    s, h = resvg(shared_data, "line__with-transform")
    seg = stroke_segments(s, 0)
    np.testing.assert_allclose(user(seg[[0], [0, 3]], h), [[20, 140], [180, 60]], atol=1e-9)


def test_resvg_named_colour(shared_data):
    s, _ = resvg(shared_data, "stroke__named-color")
    assert s.layer_color == ["#008000", "#000000"]


# ----------------------------------------------------------------------------------------
# W3C: stated counts (the last stroke is the harness's test-frame rect 1..479 x 1..359)
def w3c(shared_data, test: str):
    s = load(shared_data, f"conformance/w3c/{test}.svg")
    h = s.height / U
    assert (s.width / U, h) == pytest.approx((480, 360))
    frame = corners(s, s.n_strokes - 1, h)
    np.testing.assert_allclose(frame, [[1, 1], [479, 1], [479, 359], [1, 359]], atol=1e-9)
    return s, h, s.n_strokes - 1


def test_w3c_paths_data_14_three_triangles(shared_data):
    s, h, n = w3c(shared_data, "paths-data-14-t")
    assert n == 4      # 2 black triangles + the blue triangle's outer and inner boundary
    for i in range(n):
        seg = stroke_segments(s, i)
        chord = np.linalg.norm(seg[:, 3] - seg[:, 0], axis=1) / U
        # three sides; the inner black one's data miss its start by 0.03, so Z adds a stub
        assert np.sum(chord > 1.0) == 3 and np.all((chord > 1.0) | (chord < 0.06))
        np.testing.assert_array_equal(seg[-1, 3], seg[0, 0])
    assert [s.layer_color[k] for k in s.stroke_layer[:n]] == ["#000000"] * 2 + ["#0000ff"] * 2
    # the leading 'm' is absolute; scale(1.8) applies
    np.testing.assert_allclose(corners(s, 0, h)[0], [62 * 1.8, 56 * 1.8], atol=1e-9)


def test_w3c_rect_defaults_four_rects(shared_data):
    s, h, n = w3c(shared_data, "shapes-rect-02-t")
    assert n == 4
    counts = [len(stroke_segments(s, i)) for i in range(n)]
    assert counts[:2] == [4, 4] and all(c > 4 for c in counts[2:])   # two with rounded corners
    np.testing.assert_allclose(corners(s, 0, h)[0], [0, 46], atol=1e-9)      # x defaults to 0
    np.testing.assert_allclose(corners(s, 1, h)[0], [130, 0], atol=1e-9)     # y defaults to 0
    for i in (2, 3):   # rx = ry = 20 from the one given
        r = np.linalg.norm(points_of(s, i, h) - (corners(s, i, h)[0] + [0, 20]), axis=1)
        assert np.sum(np.abs(r - 20) < 1e-2) > 50


def test_w3c_viewattr_03_six_identical_shapes(shared_data):
    s, h, n = w3c(shared_data, "coords-viewattr-03-b")
    assert n == 18
    shapes = [s.segments[s.segment_stroke == i] for i in range(n)]
    first = np.concatenate(shapes[0:3])
    offsets = [(35, 50), (35, 180), (190, 50), (190, 180), (345, 50), (345, 180)]
    for k, (dx, dy) in enumerate(offsets):
        other = np.concatenate(shapes[3 * k:3 * k + 3])
        np.testing.assert_allclose(other - [(dx - 35) * U, -(dy - 50) * U], first, atol=1e-12)


def test_w3c_circles(shared_data):
    s, h, n = w3c(shared_data, "shapes-circle-01-t")
    assert n == 6
    want = [(100, 100, 50), (220, 100, 35), (340, 100, 20), (100, 260, 20), (220, 260, 35), (340, 260, 50)]
    for i, (cx, cy, r) in enumerate(want):
        np.testing.assert_allclose(np.linalg.norm(points_of(s, i, h) - [cx, cy], axis=1), r, atol=TOL_PX)


def test_w3c_ellipses(shared_data):
    s, h, n = w3c(shared_data, "shapes-ellipse-01-t")
    assert n == 7
    want = [(50, 75, 30, 50), (160, 75, 30, 50), (270, 80, 35, 35), (370, 80, 35, 35),
            (50, 220, 30, 50), (160, 220, 30, 50), (330, 220, 70, 40)]
    for i, (cx, cy, rx, ry) in enumerate(want):
        p = points_of(s, i, h) - [cx, cy]
        np.testing.assert_allclose((p[:, 0] / rx) ** 2 + (p[:, 1] / ry) ** 2, 1, atol=2 * TOL_PX / min(rx, ry))


def test_w3c_units_pairs_coincide(shared_data):
    s, h, n = w3c(shared_data, "coords-units-02-b")
    centre = [points_of(s, i, h).mean(axis=0) for i in range(n)]
    size = [np.ptp(points_of(s, i, h), axis=0) for i in range(n)]
    np.testing.assert_allclose(centre[1], centre[0], atol=1e-6)      # px circle on the user-unit one
    np.testing.assert_allclose(centre[3], centre[2], atol=0.01)      # percent circle (3 decimals)
    np.testing.assert_allclose(size[5], size[4], atol=1e-9)          # px rect size = user-unit rect
    np.testing.assert_allclose(size[7], size[6], atol=0.02)          # percent rect size
    # three skewed circles of the same radius (user units, px, % of the diagonal)
    np.testing.assert_allclose(size[9], size[8], atol=1e-9)
    np.testing.assert_allclose(size[10], size[8], atol=0.02)


def test_w3c_viewattr_01_every_preserve_aspect_ratio_case(shared_data):
    # each nested <svg viewBox="0 0 30 40"> sits on a blue rect marking its viewport; the
    # orange-stroked 29x39 rect at (.5, .5) inside it must land where the align/meet/slice
    # rule of SVG 1.1 §7.8 puts it (read unclipped, so slice overflows its viewport)
    s = load(shared_data, "conformance/w3c/coords-viewattr-01-b.svg", clip="none")
    h = s.height / U
    cases = [("xMin", "YMin", "meet", 50, 30), ("xMid", "YMid", "meet", 50, 30), ("xMax", "YMax", "meet", 50, 30),
             ("xMin", "YMin", "meet", 30, 60), ("xMid", "YMid", "meet", 30, 60), ("xMax", "YMax", "meet", 30, 60),
             ("xMin", "YMin", "slice", 30, 60), ("xMid", "YMid", "slice", 30, 60), ("xMax", "YMax", "slice", 30, 60),
             ("xMin", "YMin", "slice", 50, 30), ("xMid", "YMid", "slice", 50, 30), ("xMax", "YMax", "slice", 50, 30)]
    layer = {c: i for i, c in enumerate(s.layer_color)}
    blue = np.flatnonzero(s.stroke_layer == layer["#0000ff"])[-12:]
    orange = np.flatnonzero(s.stroke_layer == layer["#ffa500"])[-12:]
    fraction = {"xMin": 0.0, "xMid": 0.5, "xMax": 1.0, "YMin": 0.0, "YMid": 0.5, "YMax": 1.0}
    for (ax, ay, mode, vw, vh), b, o in zip(cases, blue, orange):
        origin = points_of(s, b, h).min(axis=0) - 0.5
        k = (min if mode == "meet" else max)(vw / 30, vh / 40)
        shift = origin + [fraction[ax] * (vw - 30 * k), fraction[ay] * (vh - 40 * k)]
        got = points_of(s, o, h)
        np.testing.assert_allclose(got.min(axis=0), shift + 0.5 * k, atol=1e-9)
        np.testing.assert_allclose(got.max(axis=0), shift + [29.5 * k, 39.5 * k], atol=1e-9)


def test_w3c_trans_07_translate_rotate_order(shared_data):
    s, h, n = w3c(shared_data, "coords-trans-07-t")
    assert n == 4
    c30, s30 = math.cos(math.radians(30)), math.sin(math.radians(30))
    four_oclock, seven_oclock = np.array([c30, s30]), np.array([-s30, c30])   # screen, y down
    origin_1 = np.array([200 * c30 - 100 * s30, 200 * s30 + 100 * c30])     # rotate(30) translate(...)
    origin_2 = np.array([200.0, 100.0])                                     # translate(...) rotate(30)
    for index, origin, colour, long_side in [(0, origin_1, "#008000", 150), (2, origin_2, "#0000ff", 150)]:
        c = corners(s, index, h)
        np.testing.assert_allclose(c[0], origin, atol=1e-9)
        np.testing.assert_allclose(c[1] - c[0], long_side * four_oclock, atol=1e-9)
        assert s.layer_color[s.stroke_layer[index]] == colour
        red = corners(s, index + 1, h)
        np.testing.assert_allclose(red[0], origin, atol=1e-9)
        np.testing.assert_allclose(red[3] - red[0], 50 * seven_oclock, atol=1e-9)
        assert s.layer_color[s.stroke_layer[index + 1]] == "#ff0000"


def test_w3c_trans_09_matrices(shared_data):
    s, h, n = w3c(shared_data, "coords-trans-09-t")
    # matrix(0 0 0 0 0 0) collapses its rects to a point: nothing drawn; six pairs remain
    assert n == 12
    matrices = [(1, 0, 0, 1, 100, 100), (1.5, 0, 0, 1.5, 70, 60), (1, 0, 0.5, 1, 30, 170),
                (1, 0.5, 0, 1, 100, 200), (0, 1, -1, 0, 450, 0), (1, 0.8, 0.8, 1, 300, 220)]
    for k, (a, b, c, d, e, f) in enumerate(matrices):
        blue, red = corners(s, 2 * k, h), corners(s, 2 * k + 1, h)
        np.testing.assert_allclose(blue[0], [e, f], atol=1e-9)
        np.testing.assert_allclose(blue[1] - blue[0], [150 * a, 150 * b], atol=1e-9)
        np.testing.assert_allclose(red[3] - red[0], [50 * c, 50 * d], atol=1e-9)


def test_w3c_polygons_follow_their_points(shared_data):
    import re
    import xml.etree.ElementTree as ET

    s, h, n = w3c(shared_data, "shapes-polygon-01-t")
    assert n == 6
    root = ET.parse(shared_data / "svg/conformance/w3c/shapes-polygon-01-t.svg").getroot()
    polygons = [e for e in root.iter("{http://www.w3.org/2000/svg}polygon")]
    for i, element in enumerate(polygons):
        xy = np.array([float(v) for v in re.split(r"[\s,]+", element.get("points").strip())]).reshape(-1, 2)
        if np.array_equal(xy[0], xy[-1]):
            xy = xy[:-1]
        seg = stroke_segments(s, i)
        assert len(seg) == len(xy)          # closed: one side per vertex
        np.testing.assert_allclose(user(seg[:, 0], h), xy, atol=1e-9)
        np.testing.assert_array_equal(seg[-1, 3], seg[0, 0])


def test_w3c_painting_stroke_fill_only_and_stroked(shared_data):
    s, h, n = w3c(shared_data, "painting-stroke-01-t")
    assert n == 2
    assert [s.layer_color[k] for k in s.stroke_layer[:2]] == ["#0000ff", "#008000"]
    np.testing.assert_allclose(corners(s, 0, h)[[0, 2]], [[90, 70], [390, 120]], atol=1e-9)
    assert load(shared_data, "conformance/w3c/painting-stroke-01-t.svg", fills="skip").n_strokes == 2   # green + frame


@pytest.mark.parametrize("name,user_unit", [
    ("eggbot_reindeer_outline", U), ("ocal_dove_w_branch", U), ("eggbot_ny_skyline", U),
    ("ocal_reindeer", U), ("axidraw_wiresphere", 11 * 0.0254 / 279.40001), ("axidraw_signatures", 0.0254),
])
def test_line_art_lengths_agree_with_svgpathtools(shared_data, name, user_unit):
    # a second method: svgpathtools' arc-length integration of the same paths (transforms
    # applied, user units), for files without the features it gets wrong (SOURCES.md)
    from svgpathtools import Document

    path = shared_data / "svg" / "lineart" / f"{name}.svg"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = sum(p.length() for p in Document(str(path)).paths())
    ours = polyline_length(bezier_points(load(shared_data, f"lineart/{name}.svg").segments, 64))
    assert ours == pytest.approx(reference * user_unit, rel=1e-4)


def test_negative_scale_slot_in_mm(shared_data):
    # width 100mm over viewBox -100 -200 500 500 (1 unit = 0.2 mm) and scale(1,-1): the two
    # y flips cancel, paper = (0.02 + 0.0002 x, 0.06 + 0.0002 y)
    s = load(shared_data, "parser/svgpathtools_negative-scale.svg")
    assert (s.width, s.height) == pytest.approx((0.1, 0.1))
    assert s.n_strokes == 1 and s.layer_color == ["#ff0000"]
    np.testing.assert_allclose(s.segments[0, 0], [0.02, 0.06 + 0.0002 * 10], atol=1e-15)
    # sides 70 + 100 + 70 + 80; half circles r 30, 20 (radius 10 scaled up), 20, 30; two quarters r 10
    want = (320 + math.pi * (30 + 20 + 20 + 30 + 5 + 5)) * 0.0002
    assert polyline_length(bezier_points(s.segments, 400)) == pytest.approx(want, rel=1e-4)


def test_arcs_under_nested_rotations(shared_data):
    s = load(shared_data, "parser/vpype_arc_with_rotate.svg")
    h = s.height / U
    lengths = [polyline_length(points_of(s, i, h, 400)) for i in range(s.n_strokes)]
    # within the arc tolerance: 1 µm on a 3.2 mm radius allows a relative error of 3e-4
    np.testing.assert_allclose(lengths, [12 * math.pi] * 5 + [24 * math.pi], rtol=5e-4)
    # second arc: translate(80,40) rotate(36) of the start (12,-12)
    a = math.radians(36)
    start = [80 + 12 * math.cos(a) + 12 * math.sin(a), 40 + 12 * math.sin(a) - 12 * math.cos(a)]
    np.testing.assert_allclose(corners(s, 1, h)[0], start, atol=1e-9)
    # the last one: translate(80,120) rotate(18) rotate(18) scale(2)
    start = [80 + 24 * math.cos(a) + 24 * math.sin(a), 120 + 24 * math.sin(a) - 24 * math.cos(a)]
    np.testing.assert_allclose(corners(s, 5, h)[0], start, atol=1e-9)


# ----------------------------------------------------------------------------------------
# the page clip on every file (issue 11): nothing outside the page, never longer than unclipped
@pytest.mark.parametrize("name", FILES)
def test_every_shared_svg_stays_on_its_page(shared_data, name):
    from ssk_cli.drawing.regions import polyline_length as length

    try:
        page, whole = load(shared_data, name), load(shared_data, name, clip="none")
    except SskError:
        return                         # refused files are checked above
    ink = bezier_points(page.segments, 9).reshape(-1, 2)
    margin = tolerances.CLIP_MARGIN + tolerances.CLIP_TOLERANCE     # cut points within the tolerance
    assert ink.min() >= -margin
    assert ink[:, 0].max() <= page.width + margin and ink[:, 1].max() <= page.height + margin
    assert length(page.segments, 1e-6) <= length(whole.segments, 1e-6) * (1 + 1e-9)


@pytest.mark.parametrize("name,clipped_px,whole_px", [
    # measured against vpype 1.15 (read --crop, quantization 0.01 px): the same page cut
    ("parser/svgpathtools_transforms.svg", 1481.4, 1712.7),
    ("conformance/resvg/svg__viewBox-not-at-zero-pos.svg", 208.0, 832.0),
])
def test_page_clip_matches_vpype_crop(shared_data, name, clipped_px, whole_px):
    from ssk_cli.drawing.regions import polyline_length as length

    page, whole = load(shared_data, name), load(shared_data, name, clip="none")
    assert length(page.segments, 1e-7) / U == pytest.approx(clipped_px, abs=0.2)
    assert length(whole.segments, 1e-7) / U == pytest.approx(whole_px, abs=0.2)


def test_fill_only_line_art_hatches_inside_its_outline(shared_data):
    """ocal_peace_dove is fill-only: hatch lines lie inside the outline's filled area."""
    from shapely import multipoints

    from ssk_cli.drawing.compose import compose
    from ssk_cli.drawing.regions import fill_region, stroke_rings
    from ssk_cli.drawing.svg import svg_scene

    data = (shared_data / "svg" / "lineart/ocal_peace_dove.svg").read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = svg_scene(data)
        hatched, report = compose(scene, fills="hatch", hatch_spacing=0.002)
    area = None
    for item in range(len(scene.item_fill)):
        rings = stroke_rings(scene.segments[scene.stroke_item[scene.segment_stroke] == item],
                             scene.segment_stroke[scene.stroke_item[scene.segment_stroke] == item], 1e-6)
        a = fill_region(rings, scene.item_rule[item])
        area = a if area is None else area.union(a)
    assert report.hatch_lines > 0 and report.hatch_length > 0.5
    assert area.buffer(2e-5).covers(multipoints(bezier_points(hatched.segments, 3).reshape(-1, 2)))
