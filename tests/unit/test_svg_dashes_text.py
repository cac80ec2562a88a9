"""Dashes (stroke-dasharray/-dashoffset) and <text> in a Hershey font, against independent truths:
dash ends by hand on straight paths, dash lengths by dense polylines on curves, glyphs and
advances from the HersheyFonts library's own data."""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

from ssk_cli.drawing.svg import svg_to_strokes
from ssk_cli.errors import SskWarning, UsageError
from tests.unit.test_svg import U, bezier_points, polyline_length, user


def doc(body: str, size: int = 200) -> bytes:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" '
            f'viewBox="0 0 {size} {size}">{body}</svg>').encode()


def read(body: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return svg_to_strokes(doc(body), **kw)


def ends(s, size: int = 200) -> list:
    """(start, end) of each stroke in user units (y down)."""
    out = []
    for k in range(s.n_strokes):
        seg = s.segments[s.segment_stroke == k]
        out.append((user(seg[0, 0], size), user(seg[-1, 3], size)))
    return out


def lengths(s, n: int = 4000) -> np.ndarray:
    return np.array([polyline_length(bezier_points(s.segments[s.segment_stroke == k], n).reshape(-1, 2))
                     for k in range(s.n_strokes)]) / U


# ----------------------------------------------------------------------------------------
# dashes
def test_dashes_continue_across_segments_with_an_odd_pattern_and_an_offset():
    # pattern 20 10 5 is repeated to 20 10 5 20 10 5 (period 70), started 5 into it
    s = read('<path d="M 10 10 L 110 10 L 110 60" stroke="black" fill="none" '
             'stroke-dasharray="20 10 5" stroke-dashoffset="5"/>')
    want = [((10, 10), (25, 10)), ((35, 10), (40, 10)), ((60, 10), (70, 10)), ((75, 10), (95, 10)),
            ((105, 10), (110, 10)), ((110, 30), (110, 40)), ((110, 45), (110, 60))]
    got = ends(s)
    assert len(got) == len(want)
    for (a, b), (wa, wb) in zip(got, want):
        np.testing.assert_allclose(a, wa, atol=1e-9)
        np.testing.assert_allclose(b, wb, atol=1e-9)


def test_negative_offset_and_commas_and_units():
    s = read('<line x1="0" y1="50" x2="100" y2="50" stroke="black" stroke-dasharray="10,5" '
             'stroke-dashoffset="-5"/>')
    # shifted right by 5: a gap first, then dashes at 5..15, 20..30, ...
    assert ends(s)[0][0] == pytest.approx((5, 50), abs=1e-9)
    np.testing.assert_allclose(lengths(s), [10] * 6 + [5], atol=1e-9)


@pytest.mark.parametrize("value", ["none", "0 0", "0"])
def test_solid_when_the_pattern_sums_to_zero_or_is_none(value):
    s = read(f'<line x2="100" y1="5" y2="5" stroke="black" stroke-dasharray="{value}"/>')
    assert s.n_strokes == 1 and lengths(s)[0] == pytest.approx(100, rel=1e-12)


def test_a_negative_length_makes_the_stroke_solid_with_a_warning():
    with pytest.warns(SskWarning, match="negative"):
        s = svg_to_strokes(doc('<line x2="100" y1="5" y2="5" stroke="black" stroke-dasharray="10 -5"/>'))
    assert s.n_strokes == 1


def test_dashes_on_a_circle_have_their_arc_length_and_stay_on_the_curve():
    s = read('<circle cx="100" cy="100" r="50" stroke="black" fill="none" stroke-dasharray="17 6"/>')
    solid = read('<circle cx="100" cy="100" r="50" stroke="black" fill="none"/>')
    total = lengths(solid, 20000)[0]
    full, rest = divmod(total, 23.0)
    dash = lengths(s, 4000)
    np.testing.assert_allclose(dash[:int(full)], 17.0, rtol=1e-7)        # dense polyline truth
    assert len(dash) == int(full) + (rest > 0)
    pts = user(bezier_points(s.segments, 30).reshape(-1, 2), 200)
    assert np.abs(np.linalg.norm(pts - 100, axis=1) - 50).max() < 50 * 3e-4    # the cubic circle


def test_each_subpath_starts_the_pattern_anew():
    s = read('<path d="M 0 10 H 12 M 0 20 H 12" stroke="black" stroke-dasharray="5 5"/>')
    got = ends(s)
    assert [tuple(np.round(a, 9)) for a, _ in got] == [(0, 10), (10, 10), (0, 20), (10, 20)]


def test_dashes_scale_with_the_transform_and_fill_outlines_are_not_dashed():
    s = read('<g transform="scale(2)"><line x2="50" y1="5" y2="5" stroke="black" stroke-dasharray="5 5"/></g>')
    np.testing.assert_allclose(lengths(s), [10] * 5, atol=1e-9)
    s = read('<rect width="50" height="50" fill="blue" stroke-dasharray="5 5"/>')   # fill only
    assert s.n_strokes == 1


def test_a_pattern_too_fine_for_a_pen_is_refused():
    with pytest.raises(UsageError, match="dasharray"):
        svg_to_strokes(doc('<line x2="200" y1="5" y2="5" stroke="black" stroke-dasharray="0.00001"/>'))


# ----------------------------------------------------------------------------------------
# text
def _library(font: str):
    from HersheyFonts import HersheyFonts

    f = HersheyFonts()
    f.load_default_font(font)
    return f


def _points(s, size: int = 200) -> np.ndarray:
    return user(s.segments[:, [0, 3]].reshape(-1, 2), size)


@pytest.mark.parametrize("font", ["futural", "timesr"])
def test_glyphs_and_advance_come_from_the_font_library(font):
    # font-size 32 = one user unit per font unit (32 units per em)
    s = read('<text x="10" y="100" font-size="32">AB</text>', font=font)
    lib = _library(font)
    base = lib.render_options.base_line
    x = 10.0
    want = []
    for g in lib.glyphs_for_text("AB"):
        for stroke in g.strokes:
            p = np.array(stroke, float)
            want.append(np.column_stack([p[:, 0] - g.left_offset + x, p[:, 1] - base + 100]))
        x += g.char_width
    want = np.vstack(want)
    got = _points(s)
    # every drawn vertex is a glyph vertex and every glyph vertex is drawn
    d = np.linalg.norm(got[:, None] - want[None], axis=2)
    assert d.min(axis=1).max() < 1e-9 and d.min(axis=0).max() < 1e-9


@pytest.mark.parametrize("anchor,share", [("middle", 0.5), ("end", 1.0)])
def test_text_anchor_shifts_by_the_advance(anchor, share):
    lib = _library("futural")
    advance = sum(g.char_width for g in lib.glyphs_for_text("Wall")) * 20 / 32
    start = _points(read('<text x="100" y="100" font-size="20">Wall</text>'))
    moved = _points(read(f'<text x="100" y="100" font-size="20" text-anchor="{anchor}">Wall</text>'))
    np.testing.assert_allclose(moved, start - [share * advance, 0], atol=1e-9)
    # the box of the ink is where the anchor puts it
    lo, hi = moved[:, 0].min(), moved[:, 0].max()
    assert lo < 100 - share * advance + 5 and hi > 100 - share * advance


def test_tspan_size_colour_dy_and_transform():
    s = read('<text x="10" y="50" font-size="10" transform="translate(0 20)">a<tspan fill="red" '
             'font-size="20" dy="30">b</tspan></text>')
    assert s.layer_color == ["#000000", "#ff0000"]
    red = _points(s)[np.repeat(s.stroke_layer[s.segment_stroke] == 1, 2)]
    lib = _library("futural")
    a = next(iter(lib.glyphs_for_text("a")))
    b = next(iter(lib.glyphs_for_text("b")))
    x0 = 10 + a.char_width * 10 / 32
    want = np.vstack([np.array(st, float) for st in b.strokes])
    want = np.column_stack([(want[:, 0] - b.left_offset) * 20 / 32 + x0,
                            (want[:, 1] - lib.render_options.base_line) * 20 / 32 + 50 + 30 + 20])
    d = np.linalg.norm(red[:, None] - want[None], axis=2)
    assert d.min(axis=1).max() < 1e-9


def test_white_space_is_collapsed_and_x_lists_place_characters():
    one = _points(read('<text x="10" y="50">a b</text>'))
    spaced = _points(read('<text x="10" y="50">\n   a \t\n   b  </text>'))
    np.testing.assert_allclose(spaced, one, atol=1e-12)
    placed = read('<text x="10 60" y="50">ab</text>')
    assert _points(placed)[:, 0].max() > 60


def test_text_skip_and_empty_and_unknown_font():
    with pytest.warns(SskWarning, match="text"):
        s = svg_to_strokes(doc('<text x="5" y="5">hello</text><line x2="5" stroke="black"/>'), text="skip")
    assert s.n_strokes == 1
    with pytest.raises(UsageError, match="Hershey font"):
        svg_to_strokes(doc('<text x="5" y="5">hi</text>'), font="comic-sans")
    with pytest.raises(UsageError, match="text"):
        svg_to_strokes(doc('<text x="5" y="5">hi</text>'), text="ocr")
    assert read('<text x="5" y="5">   </text><line x2="5" stroke="black"/>').n_strokes == 1


# ----------------------------------------------------------------------------------------
# hostile: one large jagged polygon hatched in bounded time (issue 27)
def _jagged_polygon(n: int) -> bytes:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 80 + 15 * np.sin(37 * t) + np.random.default_rng(0).uniform(-3, 3, n)
    pts = " ".join(f"{a:.3f},{b:.3f}" for a, b in zip(100 + r * np.cos(t), 100 + r * np.sin(t)))
    return doc(f'<polygon points="{pts}" fill="black"/>')


def test_a_20k_vertex_polygon_hatches_in_bounded_time():
    data = _jagged_polygon(20_000)
    started = time.process_time()
    s = svg_to_strokes(data, fills="hatch", hatch_spacing=0.0008)   # about 3 px on the 200 px page
    spent = time.process_time() - started
    assert s.n_strokes > 100
    assert spent < 30.0, f"hatching took {spent:.1f} s of CPU (before the fix: > 120 s)"
    # every hatch line lies inside the polygon (within the clip tolerance)
    import shapely

    from ssk_cli.drawing.regions import fill_region

    xy = np.array([float(v) for v in data.decode().split('points="')[1].split('"')[0].replace(",", " ").split()])
    ring = xy.reshape(-1, 2) * U
    ring[:, 1] = 200 * U - ring[:, 1]
    area = fill_region([ring]).buffer(1e-6)
    mids = 0.5 * (s.segments[:, 0] + s.segments[:, 3])
    assert shapely.contains_xy(area, mids[:, 0], mids[:, 1]).mean() > 0.999
