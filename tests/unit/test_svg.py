"""Unit tests of the SVG reader against analytic geometry (lengths, radii, corners)."""

from __future__ import annotations

import gzip
import math
import warnings

import numpy as np
import pytest
from scipy.special import ellipe

from ssk_cli.drawing.svg import svg_to_strokes
from ssk_cli.drawing.svg_path import arc_segment_counts, unit_arc_error
from ssk_cli import tolerances
from ssk_cli.errors import EmptyInputError, InputError, SskWarning, UsageError

U = 0.0254 / 96.0          # one SVG px in metres
TOL_PX = tolerances.ARC_TOLERANCE / U * 1.001   # the default arc tolerance in px


# ----------------------------------------------------------------------------------------
# helpers shared with test_svg_shared.py and test_svg_props.py
def svg(body: str, attrs: str = 'width="200" height="100"') -> bytes:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
            f'{attrs}>{body}</svg>').encode()


def paper(xy, height_px: float, unit: float = U) -> np.ndarray:
    """User-unit points (y down) → paper-space metres (y up)."""
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0] * unit, (height_px - xy[..., 1]) * unit], axis=-1)


def user(xy, height_px: float, unit: float = U) -> np.ndarray:
    """Paper-space metres → user units (y down)."""
    xy = np.asarray(xy, dtype=float)
    return np.stack([xy[..., 0] / unit, height_px - xy[..., 1] / unit], axis=-1)


def bezier_points(segments: np.ndarray, n: int = 200) -> np.ndarray:
    """(K, 4, 2) cubic control points → (K, n, 2) points at uniform t (Bernstein form)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    b = np.stack([(1 - t) ** 3, 3 * (1 - t) ** 2 * t, 3 * (1 - t) * t ** 2, t ** 3], axis=0)  # (4, n, 1)
    return np.einsum("jnx,kjd->knd", b, segments)


def polyline_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=-2), axis=-1).sum())


def stroke_segments(strokes, index: int) -> np.ndarray:
    return strokes.segments[strokes.segment_stroke == index]


def stroke_length(strokes, index: int | None = None) -> float:
    segs = strokes.segments if index is None else stroke_segments(strokes, index)
    return polyline_length(bezier_points(segs))


def read(data: bytes, **kw):
    """Strokes of an SVG, warnings as errors; unclipped unless ``clip`` is given (these tests
    check the geometry the reader builds, the page clip has its own tests)."""
    kw.setdefault("clip", "none")
    with warnings.catch_warnings():
        warnings.simplefilter("error", SskWarning)
        return svg_to_strokes(data, **kw)


# ----------------------------------------------------------------------------------------
# basic geometry and paper space
def test_line_becomes_one_cubic_with_thirds_and_y_flipped():
    s = read(svg('<line x1="10" y1="20" x2="110" y2="80" stroke="black"/>'))
    assert s.segments.shape == (1, 4, 2)
    want = paper([[10, 20], [110 / 3 + 20 / 3, 40], [230 / 3, 60], [110, 80]], 100)
    np.testing.assert_allclose(s.segments[0], want, atol=1e-15)
    assert s.width == pytest.approx(200 * U) and s.height == pytest.approx(100 * U)
    assert s.source == "svg" and s.layer_color == ["#000000"]
    np.testing.assert_array_equal(s.segment_pressure, 1.0)


@pytest.mark.parametrize("size,metres", [("210mm", 0.21), ("21cm", 0.21), ("8.5in", 8.5 * 0.0254),
                                         ("72pt", 0.0254), ("6pc", 0.0254), ("96px", 0.0254),
                                         ("96", 0.0254), ("6em", 0.0254), ("840Q", 0.21)])
def test_physical_size_from_units(size, metres):
    s = read(svg('<line x1="0" y1="0" x2="100" y2="0" stroke="black"/>',
                 f'width="{size}" height="{size}" viewBox="0 0 100 100"'))
    assert s.width == pytest.approx(metres, rel=1e-12)
    assert s.height == pytest.approx(metres, rel=1e-12)
    # the line spans the whole width along the top edge
    np.testing.assert_allclose(s.segments[0, [0, 3]], [[0, metres], [metres, metres]], atol=1e-15)


def test_size_from_one_dimension_and_viewbox_aspect():
    s = read(svg('<line x1="0" y1="0" x2="1" y2="1" stroke="red"/>', 'width="100mm" viewBox="0 0 200 50"'))
    assert (s.width, s.height) == pytest.approx((0.1, 0.025))


def test_percent_size_is_relative_to_viewbox_and_missing_size_uses_content_extent():
    s = read(svg('<line x1="0" y1="0" x2="1" y2="1" stroke="red"/>', 'width="100%" height="50%" viewBox="0 0 480 360"'))
    assert (s.width, s.height) == pytest.approx((480 * U, 180 * U))
    s = read(svg('<line x1="10" y1="20" x2="300" y2="40" stroke="red"/>', ''))
    assert (s.width, s.height) == pytest.approx((300 * U, 40 * U))
    np.testing.assert_allclose(s.segments[0, 0], [10 * U, 20 * U])


def test_user_unit_of_viewbox_is_scaled_to_the_physical_size():
    # axidraw style: 11in wide page, viewBox in inches
    s = read(svg('<path d="M 1 1 h 2" stroke="black"/>', 'width="11in" height="8.5in" viewBox="0 0 11 8.5"'))
    assert stroke_length(s) == pytest.approx(2 * 0.0254, rel=1e-9)
    np.testing.assert_allclose(s.segments[0, 0], [0.0254, 7.5 * 0.0254], atol=1e-15)


def test_circle_length_and_points_within_tolerance():
    s = read(svg('<circle cx="100" cy="50" r="40" stroke="black" fill="none"/>'))
    assert s.n_strokes == 1
    assert stroke_length(s) == pytest.approx(2 * math.pi * 40 * U, rel=1e-4)
    pts = bezier_points(s.segments).reshape(-1, 2)
    radius = np.linalg.norm(pts - paper([100, 50], 100), axis=1)
    assert np.abs(radius - 40 * U).max() <= 1e-6
    seg = s.segments
    np.testing.assert_array_equal(seg[-1, 3], seg[0, 0])          # closed exactly
    np.testing.assert_allclose(seg[0, 0], paper([140, 50], 100))  # starts at (cx + r, cy)


@pytest.mark.parametrize("tolerance", [1e-3, 1e-5, 1e-7])
def test_arc_tolerance_holds_in_metres_after_transform(tolerance):
    # a 2 m circle (r = 1000 px under scale(2)) with a strongly anisotropic skew
    body = '<g transform="scale(2) skewX(30)"><circle cx="0" cy="0" r="1000" stroke="black"/></g>'
    s = svg_to_strokes(svg(body), arc_tolerance=tolerance, clip="none")
    pts = user(bezier_points(s.segments, 400).reshape(-1, 2), 100)
    m = np.array([[2.0, 2.0 * math.tan(math.radians(30))], [0.0, 2.0]])
    local = pts @ np.linalg.inv(m).T
    radial_error_px = np.abs(np.linalg.norm(local, axis=1) - 1000)
    sigma_max = np.linalg.norm(m, 2)
    assert radial_error_px.max() * sigma_max * U <= tolerance * 1.001
    # and the tolerance is used, not a fixed fine subdivision (the circle is 4 quarter arcs)
    assert len(s.segments) == 4 * arc_segment_counts(np.array([math.pi / 2]), np.array([sigma_max * 1000 * U]), tolerance)[0]


def test_unit_arc_error_matches_dense_measurement():
    for theta in (math.pi / 2, 1.0, 0.3):
        k = 4 / 3 * math.tan(theta / 4)
        seg = np.array([[[1, 0], [1, k], [math.cos(theta) + k * math.sin(theta), math.sin(theta) - k * math.cos(theta)],
                         [math.cos(theta), math.sin(theta)]]])
        measured = np.abs(np.linalg.norm(bezier_points(seg, 20001)[0], axis=1) - 1).max()
        assert measured == pytest.approx(unit_arc_error(theta), rel=1e-3)


def test_ellipse_perimeter_against_complete_elliptic_integral():
    s = read(svg('<ellipse cx="100" cy="50" rx="80" ry="30" stroke="black"/>'))
    a, b = 80, 30
    perimeter = 4 * a * ellipe(1 - (b / a) ** 2)
    assert stroke_length(s) == pytest.approx(perimeter * U, rel=2e-3 / 10)
    local = user(bezier_points(s.segments).reshape(-1, 2), 100) - [100, 50]
    # within the tolerance of the ellipse: |F| ≈ 2 d / r_min for the implicit F = (x/a)² + (y/b)² - 1
    np.testing.assert_allclose((local[:, 0] / a) ** 2 + (local[:, 1] / b) ** 2, 1.0, atol=2 * TOL_PX / b)


@pytest.mark.parametrize("large,sweep", [(0, 0), (0, 1), (1, 0), (1, 1)])
def test_arc_flags_give_the_four_arcs(large, sweep):
    # chord (50,50)->(100,50) on circles of r = 50: small arc 60 degrees, large 300
    s = read(svg(f'<path d="M 50 50 A 50 50 0 {large} {sweep} 100 50" stroke="black" fill="none"/>'))
    theta = 2 * math.asin(25 / 50)
    want = 50 * (2 * math.pi - theta if large else theta)
    assert stroke_length(s) / U == pytest.approx(want, rel=1e-4)
    pts = user(bezier_points(s.segments).reshape(-1, 2), 100)
    # sweep=1 turns in the positive-angle direction (clockwise on screen, y down): the
    # small clockwise arc from left to right bulges up (smaller y), so its centre is below
    # the chord (y = 50 + 43.3); the large one of the same sweep has the other centre
    h = math.sqrt(50 ** 2 - 25 ** 2)
    centre_y = 50 + h if large != sweep else 50 - h
    assert (pts[:, 1].min() < 50 - 1) == bool(sweep)   # passes above the chord iff clockwise
    np.testing.assert_allclose(np.linalg.norm(pts - [75, centre_y], axis=1), 50, atol=TOL_PX)


def test_arc_radii_scaled_up_when_too_small_and_degenerate_arcs():
    s = read(svg('<path d="M 0 50 A 10 10 0 0 1 100 50 A 0 5 0 0 1 150 50 A 5 5 0 0 1 150 50" stroke="black"/>'))
    pts = user(bezier_points(s.segments[:-1]).reshape(-1, 2), 100)
    np.testing.assert_allclose(np.linalg.norm(pts - [50, 50], axis=1), 50, atol=TOL_PX)   # r 10 → 50
    assert stroke_length(s) / U == pytest.approx(50 * math.pi + 50, rel=1e-4)        # rx=0: a line


def test_transformed_rect_perimeter_and_corners():
    body = '<rect x="10" y="5" width="60" height="30" transform="translate(100 20) rotate(30) scale(2 1)" stroke="black"/>'
    s = read(svg(body))
    c, sn = math.cos(math.radians(30)), math.sin(math.radians(30))
    m = np.array([[2 * c, -sn, 100], [2 * sn, c, 20]])
    corners = np.array([[10, 5, 1], [70, 5, 1], [70, 35, 1], [10, 35, 1]]) @ m.T
    np.testing.assert_allclose(s.segments[:, 0], paper(corners, 100), atol=1e-14)
    assert stroke_length(s) / U == pytest.approx(2 * (120 + 30), rel=1e-9)


def test_rounded_rect_rx_ry_defaults_and_clamping():
    def perimeter(w, h, rx, ry):
        straight = 2 * (w - 2 * rx) + 2 * (h - 2 * ry)
        return straight + 4 * rx * ellipe(1 - (ry / rx) ** 2) if rx >= ry else straight + 4 * ry * ellipe(1 - (rx / ry) ** 2)

    s = read(svg('<rect x="10" y="10" width="100" height="60" rx="15" stroke="black"/>'))   # ry = rx
    assert stroke_length(s) / U == pytest.approx(perimeter(100, 60, 15, 15), rel=1e-4)
    s = read(svg('<rect x="10" y="10" width="100" height="60" ry="10" stroke="black"/>'))   # rx = ry
    assert stroke_length(s) / U == pytest.approx(perimeter(100, 60, 10, 10), rel=1e-4)
    s = read(svg('<rect x="10" y="10" width="100" height="60" rx="500" ry="20" stroke="black"/>'))
    assert stroke_length(s) / U == pytest.approx(perimeter(100, 60, 50, 20), rel=1e-4)  # rx → w/2
    s = read(svg('<rect width="80" height="80" rx="300" stroke="black"/>'))   # a circle r=40
    pts = user(bezier_points(s.segments).reshape(-1, 2), 100)
    np.testing.assert_allclose(np.linalg.norm(pts - [40, 40], axis=1), 40, atol=TOL_PX)


# ----------------------------------------------------------------------------------------
# path grammar
def _ends(s, height=100) -> np.ndarray:
    return user(s.segments[:, 3], height)


def test_relative_implicit_and_closing_commands():
    s = read(svg('<path d="m 10 10 20 0 0 20 z m 5 0 h 10 v 10 H 15 V 10" stroke="black" fill="none"/>'))
    assert s.n_strokes == 2
    np.testing.assert_allclose(_ends(s), [[30, 10], [30, 30], [10, 10], [25, 10], [25, 20], [15, 20], [15, 10]], atol=1e-12)
    first = stroke_segments(s, 0)
    np.testing.assert_array_equal(first[-1, 3], first[0, 0])


def test_quadratic_is_elevated_exactly_and_t_reflects():
    s = read(svg('<path d="M 0 0 Q 50 100 100 0 T 200 0" stroke="black" fill="none"/>', 'width="200" height="100"'))
    t = np.linspace(0, 1, 50)[:, None]

    def quad(p0, p1, p2):
        return (1 - t) ** 2 * np.array(p0) + 2 * (1 - t) * t * np.array(p1) + t ** 2 * np.array(p2)

    got = user(bezier_points(s.segments, 50), 100)
    np.testing.assert_allclose(got[0], quad([0, 0], [50, 100], [100, 0]), atol=1e-10)
    np.testing.assert_allclose(got[1], quad([100, 0], [150, -100], [200, 0]), atol=1e-10)


def test_smooth_cubic_reflects_previous_control_point():
    s = read(svg('<path d="M 0 50 C 0 0 50 0 50 50 S 100 100 100 50 s 50 -50 50 0 M 0 0 S 10 10 20 0" stroke="black" fill="none"/>'))
    ctrl = user(s.segments, 100)
    np.testing.assert_allclose(ctrl[1, 1], [50, 100], atol=1e-12)     # 2*(50,50) - (50,0)
    np.testing.assert_allclose(ctrl[2, 1], [100, 0], atol=1e-12)      # 2*(100,50) - (100,100)
    np.testing.assert_allclose(ctrl[2, 2], [150, 0], atol=1e-12)
    np.testing.assert_allclose(ctrl[3, 1], [0, 0], atol=1e-12)        # no previous cubic: current point


def test_compact_number_and_flag_syntax():
    compact = read(svg('<path d="M10-20A5.5.3-4 010-.1L.5.5l1e1-2E0" stroke="black" fill="none"/>'))
    spaced = read(svg('<path d="M 10 -20 A 5.5 0.3 -4 0 1 0 -0.1 L 0.5 0.5 l 10 -2" stroke="black" fill="none"/>'))
    np.testing.assert_array_equal(compact.segments, spaced.segments)


def test_path_error_keeps_the_part_before_it_and_warns():
    with pytest.warns(SskWarning, match="drawn up to"):
        s = svg_to_strokes(svg('<path d="M 0 0 L 10 0 L 20 x 30 0" stroke="black"/>'))
    np.testing.assert_allclose(_ends(s), [[10, 0]], atol=1e-12)


def test_near_closed_relative_subpath_is_snapped_not_extended():
    s = read(svg('<path d="m 1 1 l 0.1 0.3 l 0.2 -0.1 l -0.3 -0.2 z" stroke="black"/>'))
    assert len(s.segments) == 3
    np.testing.assert_array_equal(s.segments[-1, 3], s.segments[0, 0])


def test_zero_length_segments_are_dropped():
    s = read(svg('<path d="M 10 10 L 10 10 L 20 10 M 30 30 Z" stroke="black"/>'))
    assert len(s.segments) == 1 and s.n_strokes == 1
    with pytest.warns(SskWarning, match="zero-length"):     # a dot is a stroke that vanishes
        s = svg_to_strokes(svg('<path d="M 10 10 L 20 10 M 30 30 l 0 0" stroke="black"/>'))
    assert len(s.segments) == 1 and s.n_strokes == 1


def test_polyline_polygon_points_syntax():
    s = read(svg('<polyline points="0,0 10-5,20 0" stroke="black" fill="none"/><polygon points="50 50 60 50 60 60" stroke="red"/>'))
    np.testing.assert_allclose(_ends(s), [[10, -5], [20, 0], [60, 50], [60, 60], [50, 50]], atol=1e-12)
    assert s.segment_stroke.tolist() == [0, 0, 1, 1, 1]


# ----------------------------------------------------------------------------------------
# structure
def test_document_order_across_groups_and_use():
    body = ('<defs><line id="L" x1="0" y1="3" x2="1" y2="3"/></defs>'
            '<line x1="0" y1="1" x2="1" y2="1" stroke="black"/>'
            '<g stroke="black"><line x1="0" y1="2" x2="1" y2="2"/><use href="#L"/></g>'
            '<line x1="0" y1="4" x2="1" y2="4" stroke="black"/>')
    s = read(svg(body))
    np.testing.assert_allclose(user(s.segments[:, 0], 100)[:, 1], [1, 2, 3, 4])


def test_defs_symbol_not_drawn_unless_used_and_use_placement():
    body = ('<defs><circle id="c" r="10" stroke="black"/></defs>'
            '<symbol id="sym" viewBox="0 0 10 10"><rect width="10" height="10" stroke="blue"/></symbol>'
            '<use xlink:href="#c" x="50" y="40"/>'
            '<use href="#sym" x="100" y="0" width="40" height="40"/>')
    s = read(svg(body))
    assert s.n_strokes == 2 and s.layer_color == ["#000000", "#0000ff"]
    circle = user(bezier_points(stroke_segments(s, 0)).reshape(-1, 2), 100)
    np.testing.assert_allclose(np.linalg.norm(circle - [50, 40], axis=1), 10, atol=TOL_PX)
    corners = user(stroke_segments(s, 1)[:, 0], 100)
    np.testing.assert_allclose(corners, [[100, 0], [140, 0], [140, 40], [100, 40]], atol=1e-12)


def test_use_of_hidden_or_clip_content_and_circular_use():
    body = ('<clipPath id="cp"><rect width="5" height="5"/></clipPath><mask id="m"><rect width="5" height="5"/></mask>'
            '<marker id="mk"><path d="M0 0 L1 1"/></marker><pattern id="p"><path d="M0 0 L1 1"/></pattern>'
            '<line x1="0" y1="0" x2="1" y2="1" stroke="black"/>')
    assert read(svg(body)).n_strokes == 1


@pytest.mark.parametrize("align", ["none", "xMinYMin", "xMidYMin", "xMaxYMin", "xMinYMid", "xMidYMid",
                                   "xMaxYMid", "xMinYMax", "xMidYMax", "xMaxYMax"])
@pytest.mark.parametrize("mode", ["meet", "slice"])
def test_nested_svg_preserve_aspect_ratio(align, mode):
    # viewport 200x100 at (20,10) shows viewBox 0 0 100 100
    body = (f'<svg x="20" y="10" width="200" height="100" viewBox="0 0 100 100" preserveAspectRatio="{align} {mode}">'
            f'<rect width="100" height="100" stroke="black" fill="none"/></svg>')
    s = read(svg(body, 'width="400" height="300"'), clip="page")     # the page holds the viewport
    if align == "none":
        sx, sy, ox, oy = 2.0, 1.0, 0.0, 0.0
    else:
        k = 1.0 if mode == "meet" else 2.0
        sx = sy = k
        free_x, free_y = 200 - 100 * k, 100 - 100 * k
        ox = {"xMin": 0, "xMid": free_x / 2, "xMax": free_x}[align[:4]]
        oy = {"YMin": 0, "YMid": free_y / 2, "YMax": free_y}[align[4:]]
    want = np.array([[0, 0], [100 * sx, 0], [100 * sx, 100 * sy], [0, 100 * sy]]) + [20 + ox, 10 + oy]
    if mode == "meet" or align == "none":
        np.testing.assert_allclose(user(s.segments[:, 0], 300), want, atol=1e-10)
        return
    # slice: the 200 x 200 square is cut to the 200 x 100 viewport; both its sides lie on the
    # viewport's sides (kept), its top shows for YMin, its bottom for YMax
    ink = user(bezier_points(s.segments, 50).reshape(-1, 2), 300)
    assert ink.min(axis=0) == pytest.approx([20, 10], abs=1e-5)      # the 1e-9 m clip margin
    assert ink.max(axis=0) == pytest.approx([220, 110], abs=1e-5)
    assert stroke_length(s) / U == pytest.approx(200 + (200 if oy in (0, -100) else 0), rel=1e-7)


def test_nested_svg_without_viewbox_translates_and_percentages_follow_viewport():
    body = ('<svg x="10" y="20" width="50%" height="50"><circle cx="50%" cy="50%" r="10%" stroke="black"/></svg>')
    s = read(svg(body, 'viewBox="0 0 200 100"'))
    pts = user(bezier_points(s.segments).reshape(-1, 2), 100)
    # inner viewport 100x50: centre (50, 25) + (10, 20); r = 10 % of sqrt((100²+50²)/2)
    r = 0.1 * math.sqrt((100 ** 2 + 50 ** 2) / 2)
    np.testing.assert_allclose(np.linalg.norm(pts - [60, 45], axis=1), r, atol=TOL_PX)


def test_units_on_coordinates():
    s = read(svg('<line x1="1in" y1="10mm" x2="2.54cm" y2="72pt" stroke="black"/>', 'width="200" height="100"'))
    np.testing.assert_allclose(user(s.segments[0, [0, 3]], 100), [[96, 10 * 96 / 25.4], [96, 96]], atol=1e-10)


def test_internal_dtd_entity_and_broken_leading_declaration():
    doc = (b'<?xml version="1.0"?><!DOCTYPE svg [<!ENTITY Len "120">]>'
           + svg('<line x1="0" y1="0" x2="&Len;" y2="0" stroke="black"/>'))
    assert stroke_length(read(doc)) / U == pytest.approx(120)
    doc = b"<?xm version='1.0'?>\n" + svg('<line x1="0" y1="0" x2="50" y2="0" stroke="black"/>')
    assert stroke_length(read(doc)) / U == pytest.approx(50)


def test_switch_draws_only_its_first_eligible_child():
    body = ('<switch><g requiredExtensions="http://example.org/x"><line x2="5" stroke="red"/></g>'
            '<line x2="10" stroke="blue"/><line x2="20" stroke="green"/></switch>')
    s = read(svg(body))
    assert s.layer_color == ["#0000ff"]


# ----------------------------------------------------------------------------------------
# style, colours, layers
def test_display_and_visibility():
    body = ('<g style="display:none"><line x2="10" stroke="red"/></g>'
            '<g visibility="hidden"><line x2="10" stroke="green"/><line x2="10" stroke="blue" visibility="visible"/></g>'
            '<line x2="10" stroke="black" display="none"/>')
    s = read(svg(body))
    assert s.layer_color == ["#0000ff"]


def test_colours_inheritance_and_layers_in_document_order():
    body = ('<g stroke="red"><line x2="1"/><line x2="2" style="stroke:#0f0"/><line x2="3" stroke="blue" style="stroke: inherit"/></g>'
            '<line x2="4" stroke="rgb(0, 0, 255)"/><line x2="5" stroke="rgb(100%, 50%, 0%)"/>'
            '<g color="#123456"><line x2="6" stroke="currentColor"/></g><line x2="7" stroke="RED"/>'
            '<line x2="8" stroke="url(#grad) #abcdef"/><line x2="9" stroke="url(#grad)"/>'
            '<circle r="3" fill="purple"/>')
    s = read(svg(body))
    assert s.layer_color == ["#ff0000", "#00ff00", "#0000ff", "#ff8000", "#123456", "#abcdef", "#000000", "#800080"]
    assert s.stroke_layer.tolist() == [0, 1, 0, 2, 3, 4, 0, 5, 6, 7]
    assert s.layer_name[0] == "red"


def test_style_sheet_rules_by_specificity_between_attributes_and_style():
    body = ('<style>/* as Illustrator writes */ .st0{fill:none;stroke:#ff0000} path.st1{stroke:#00ff00}'
            ' #special{stroke:#0000ff} line{stroke:#123456} g > line{stroke:#999999}'
            ' @media print { line { stroke: #888888 } }</style>'
            '<path class="st0" d="M0 0 L1 1"/>'                  # class
            '<path class="st0 st1" d="M0 0 L1 2"/>'              # tag.class beats .class
            '<path id="special" class="st1" d="M0 0 L1 3"/>'     # #id beats tag.class
            '<line x2="4"/>'                                      # type selector
            '<line x2="5" stroke="#ffffff"/>'                     # sheet beats the attribute
            '<line x2="6" style="stroke:#abcdef"/>')              # style attribute beats sheet
    with pytest.warns(SskWarning, match="CSS selector"):      # the 'g > line' rule
        s = svg_to_strokes(svg(body))
    assert [s.layer_color[k] for k in s.stroke_layer] == [
        "#ff0000", "#00ff00", "#0000ff", "#123456", "#123456", "#abcdef"]


def test_use_of_an_svg_element_takes_the_use_size():
    body = ('<defs><svg id="icon" viewBox="0 0 10 10" width="10" height="10">'
            '<rect width="10" height="10" stroke="black"/></svg></defs>'
            '<use href="#icon" x="20" y="30" width="50" height="50"/>')
    s = read(svg(body))
    np.testing.assert_allclose(user(s.segments[:, 0], 100), [[20, 30], [70, 30], [70, 80], [20, 80]], atol=1e-12)


def test_inkscape_layer_label_names_the_layer():
    body = ('<g xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" inkscape:groupmode="layer" '
            'inkscape:label="Outline" stroke="#00f"><line x2="5"/></g>')
    assert read(svg(body)).layer_name == ["Outline"]


def test_fill_only_outline_or_skip():
    body = ('<polyline points="0 0 10 0 10 10" fill="green"/>'                # fill-only, open: closed
            '<rect width="5" height="5" stroke="black" fill="yellow"/>'       # stroked
            '<rect width="5" height="5" fill="none"/>')                        # invisible
    s = read(svg(body))
    assert s.layer_color == ["#008000", "#000000"]
    first = stroke_segments(s, 0)
    assert len(first) == 3
    np.testing.assert_array_equal(first[-1, 3], first[0, 0])
    s = read(svg(body), fills="skip")
    assert s.layer_color == ["#000000"] and s.n_strokes == 1


def test_all_fill_only_with_skip_is_an_empty_input_that_says_so():
    with pytest.raises(EmptyInputError, match="fill-only.*`fills` skip"):
        svg_to_strokes(svg('<circle r="5" cx="10" cy="10"/><path d="M0 0 L 5 5 Z" fill="red"/>'), fills="skip")


def test_zero_stroke_width_or_opacity_falls_back_to_fill():
    s = read(svg('<line x2="5" stroke="red" stroke-width="0"/><rect width="5" height="5" stroke="red" stroke-opacity="0" fill="blue"/>'))
    assert s.layer_color == ["#0000ff"]


def test_text_is_skipped_with_a_warning():
    with pytest.warns(SskWarning, match="<text>"):
        s = svg_to_strokes(svg('<text x="5" y="5">hello</text><line x2="5" stroke="black"/>'))
    assert s.n_strokes == 1
    with pytest.warns(SskWarning), pytest.raises(EmptyInputError, match="text"):
        svg_to_strokes(svg('<text x="5" y="5">only text</text>'))


# ----------------------------------------------------------------------------------------
# bad input
@pytest.mark.parametrize("data,error,fragment", [
    (b"", EmptyInputError, "empty"),
    (b"   \n", EmptyInputError, "empty"),
    (b'<svg xmlns="http://www.w3.org/2000/svg">\n<g>\n<line x2="5"\n</svg>', InputError, "line 4"),
    (b"not xml at all", InputError, "malformed"),
    (b'<html><body/></html>', InputError, "not an SVG"),
    (b'<svg xmlns="http://www.w3.org/2000/svg"/>', EmptyInputError, "no drawable"),
    (svg('<line x2="10furlongs" stroke="black"/>'), EmptyInputError, "zero length"),
    (svg('<line x2="5" stroke="black"/>', 'width="0" height="10"'), EmptyInputError, "nothing is drawn"),
    (svg('<rect width="0" height="10" stroke="black"/>'), EmptyInputError, "no drawable"),
    (svg('<line x2="1e999" stroke="black"/>'), InputError, "too large"),
    (svg('<line x2="5" stroke="black"/>', 'width="1e999" height="5"'), InputError, "finite"),
    (gzip.compress(svg('<line x2="5" stroke="black"/>'))[:-6] + b"\0" * 6, InputError, "svgz"),
])
def test_bad_input_raises_a_clear_error(data, error, fragment):
    with pytest.raises(error, match=fragment):
        svg_to_strokes(data)


@pytest.mark.parametrize("body,attrs,fragment,length", [
    # a browser drops the attribute it cannot read (x2 → 0, transform → none) and draws the rest
    ('<line x2="10vw" stroke="black"/><line y2="7" stroke="black"/>', "", "unknown unit 'vw'", 7),
    ('<line x2="2rem" stroke="black"/><line y2="7" stroke="black"/>', "", "unknown unit 'rem'", 7),
    ('<line x2="abc" stroke="black"/><line y2="7" stroke="black"/>', "", "not a length", 7),
    ('<g transform="rotate(10, 20)"><line x2="5" stroke="black"/></g>', "", "rotate", 5),
    ('<g transform="spin(10)"><line x2="5" stroke="black"/></g>', "", "transform", 5),
    ('<line x2="5" stroke="black"/>', 'viewBox="0 0 10"', "viewBox", 5),
    ('<g id="g"><use href="#g"/><line x2="5" stroke="black"/></g>', "", "circular", 5),
    ('<g id="a"><use href="#b"/></g><g id="b"><use href="#a"/></g><line x2="5" stroke="black"/>', "", "circular", 5),
])
def test_unreadable_values_are_dropped_with_a_warning_naming_them(body, attrs, fragment, length):
    with pytest.warns(SskWarning, match=fragment):
        s = svg_to_strokes(svg(body, attrs))
    assert stroke_length(s) / U == pytest.approx(length, rel=1e-9)


def test_em_and_ex_follow_the_inherited_font_size():
    s = read(svg('<g font-size="20"><g style="font-size:150%"><line x2="2em" y2="1ex" stroke="black"/></g></g>'))
    assert stroke_length(s) / U == pytest.approx(math.hypot(60, 15), rel=1e-12)
    s = read(svg('<line font-size="10pt" x2="1em" stroke="black"/>'))
    assert stroke_length(s) / U == pytest.approx(10 * 96 / 72, rel=1e-12)


@pytest.mark.parametrize("origin,centre", [("center", (50, 50)), ("50% 50%", (50, 50)), ("top left", (0, 0)),
                                           ("right bottom", (100, 100)), ("20px 30px", (20, 30)),
                                           ("left", (0, 50)), ("bottom", (50, 100))])
def test_transform_origin_moves_the_fixed_point(origin, centre):
    # rotate(90) about the origin O maps p to O + R(p − O): check one end of a line
    s = read(svg(f'<line x1="60" y1="50" x2="90" y2="50" stroke="black" transform="rotate(90)" '
                 f'transform-origin="{origin}"/>', 'viewBox="0 0 100 100" width="100" height="100"'))
    ox, oy = centre
    start = user(s.segments[0, 0], 100)
    np.testing.assert_allclose(start, [ox - (50 - oy), oy + (60 - ox)], atol=1e-9)


def test_css_transform_in_style_wins_over_the_attribute():
    s = read(svg('<line x2="10" stroke="black" transform="scale(5)" style="transform: rotate(90deg) scale(2)"/>',
                 'viewBox="0 0 100 100" width="100" height="100"'))
    np.testing.assert_allclose(user(s.segments[0, 3], 100), [0, 20], atol=1e-9)


def test_rect_with_one_zero_radius_has_square_corners():
    s = read(svg('<rect width="100" height="50" rx="20" ry="0" stroke="black"/>'))
    assert stroke_length(s) / U == pytest.approx(300, rel=1e-12)
    np.testing.assert_allclose(np.unique(np.round(user(s.segments[:, 0], s.height / U), 9), axis=0),
                               [[0, 0], [0, 50], [100, 0], [100, 50]], atol=1e-9)


def test_polygon_points_with_trailing_junk_are_drawn_up_to_the_error():
    with pytest.warns(SskWarning, match="drawn up to there"):
        s = svg_to_strokes(svg('<polygon points="0 0 30 0 30 40 junk 5 5" stroke="black"/>'))
    assert stroke_length(s) / U == pytest.approx(120, rel=1e-12)


def test_bad_options():
    with pytest.raises(UsageError, match="fills"):
        svg_to_strokes(svg('<line x2="5" stroke="black"/>'), fills="crayon")
    with pytest.raises(UsageError, match="tolerance"):
        svg_to_strokes(svg('<line x2="5" stroke="black"/>'), arc_tolerance=0.0)


def test_compressed_svgz_is_read():
    s = read(gzip.compress(svg('<line x1="0" y1="0" x2="30" y2="40" stroke="black"/>')))
    assert stroke_length(s) / U == pytest.approx(50)


def test_exponential_use_expansion_is_refused(monkeypatch):
    import ssk_cli.drawing.svg as svg_module

    monkeypatch.setattr(svg_module, "_MAX_ELEMENTS", 5000)
    defs = '<line id="u0" x2="1" stroke="black"/>' + "".join(
        f'<g id="u{i}"><use href="#u{i - 1}"/><use href="#u{i - 1}"/></g>' for i in range(1, 20))
    with pytest.raises(InputError, match="nested <use>"):
        svg_to_strokes(svg(f'<defs>{defs}</defs><use href="#u19"/>'))


def test_arc_numbers_are_never_split_to_fill_missing_arguments():
    # "20" must not be read as x=2, y=0: the arc lacks its y, so it is dropped with a warning
    with pytest.warns(SskWarning, match="arc arguments"):
        s = svg_to_strokes(svg('<path d="M 0 0 L 5 0 A 10 10 0 1 1 20" stroke="black"/>'))
    assert len(s.segments) == 1
    # flags need no separators, numbers are read whole: "1110" = flags 1, 1 and x = 10
    s = read(svg('<path d="M0 0 A 5 5 0 1110 10" stroke="black" fill="none"/>'))
    np.testing.assert_allclose(user(s.segments[-1, 3], 100), [10, 10], atol=1e-12)


@pytest.mark.parametrize("text,want", [
    ("#ABC", "#aabbcc"), ("#11223344", "#112233"), ("#a1B2c3", "#a1b2c3"), ("rgb(255,0,0)", "#ff0000"),
    ("rgba(0, 128, 0, 0.5)", "#008000"), ("rgb(0 0 255 / 50%)", "#0000ff"), ("hsl(120, 100%, 25%)", "#008000"),
    ("hsl(0 0% 50%)", "#808080"), ("hsl(240deg, 100%, 50%)", "#0000ff"), ("RebeccaPurple", "#663399"),
    ("none", None), ("transparent", None),
])
def test_colour_values(text, want):
    from ssk_cli.drawing.svg_geom import parse_color

    assert parse_color(text) == want


def test_invalid_colour_is_ignored_with_a_warning_and_inherits():
    with pytest.warns(SskWarning, match="not a colour"):
        s = svg_to_strokes(svg('<g stroke="#00f"><line x2="5" stroke="bluish"/></g>'))
    assert s.layer_color == ["#0000ff"]


def test_arc_tolerance_holds_after_the_viewbox_scaling():
    # 1 user unit = 1 m: a 0.4 m circle must still be within 1 µm of round
    s = read(svg('<circle cx="0.5" cy="0.5" r="0.4" stroke="black"/>', 'width="1000mm" height="1000mm" viewBox="0 0 1 1"'))
    pts = bezier_points(s.segments, 400).reshape(-1, 2)
    radius = np.linalg.norm(pts - [0.5, 0.5], axis=1)
    assert np.abs(radius - 0.4).max() <= tolerances.ARC_TOLERANCE
    assert len(s.segments) > 8          # more than one cubic per quarter was needed


@pytest.mark.parametrize("text", ["#12", "#12345", "rgb(1,2)", "rgb(nan,0,0)", "hsl(1,2,3)", "hsl(inf,10%,10%)", "bluish"])
def test_invalid_colour_values(text):
    from ssk_cli.drawing.svg_geom import ValueSyntaxError, parse_color

    with pytest.raises(ValueSyntaxError):
        parse_color(text)


@pytest.mark.parametrize("text", ["nan", "inf", "1_0", "5 furlongs", "px"])
def test_invalid_lengths(text):
    from ssk_cli.drawing.svg_geom import ValueSyntaxError, parse_length

    with pytest.raises(ValueSyntaxError):
        parse_length(text, 100.0)
