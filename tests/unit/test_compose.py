"""Clipping, fill rules, hatching, hidden lines and layer choice (drawing/compose.py,
regions.py, svg_clip.py), on fixtures whose drawn lengths are known analytically.

Every fixture's page is 100 x 100 mm with viewBox 0 0 100 100, so one user unit is 1 mm."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon, box

from ssk_cli import tolerances
from ssk_cli.drawing.load import read_drawing
from ssk_cli.drawing.regions import clip_segments, fill_region, hatch_region
from ssk_cli.drawing.svg import svg_to_strokes
from ssk_cli.errors import EmptyInputError, SskWarning, UsageError
from tests.unit.test_svg import bezier_points, polyline_length

MM = 1e-3
R = 30.0                      # the test circle's radius, mm
# a cubic circle is within 2.7e-4 r of round; its length is within 1e-4 relative of 2πr
LEN_REL = 2e-4


def doc(body: str) -> bytes:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
            f'{body}</svg>').encode()


def read(body: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return svg_to_strokes(doc(body), **kw)


def length_mm(s, layer: int | None = None) -> float:
    total = 0.0
    for i in range(s.n_strokes):
        if layer is None or s.stroke_layer[i] == layer:
            total += polyline_length(bezier_points(s.segments[s.segment_stroke == i], 200).reshape(-1, 2))
    return total / MM


def user_points(s, n: int = 50) -> np.ndarray:
    """All curve points in user units (mm, y down)."""
    p = bezier_points(s.segments, n).reshape(-1, 2) / MM
    return np.column_stack([p[:, 0], 100 - p[:, 1]])


CIRCLE = f'<circle cx="50" cy="50" r="{R}" stroke="red" fill="none" {{}}/>'
LEFT = '<clipPath id="left"><rect width="50" height="100"/></clipPath>'
TOP = '<clipPath id="top"><rect width="100" height="50"/></clipPath>'
EPS = tolerances.CLIP_TOLERANCE / MM + 1e-6


# ----------------------------------------------------------------------------------------
# clip-path
def test_unclipped_circle_length():
    assert length_mm(read(CIRCLE.format(""))) == pytest.approx(2 * math.pi * R, rel=LEN_REL)


def test_rect_clip_path_keeps_the_left_half():
    s = read(LEFT + CIRCLE.format('clip-path="url(#left)"'))
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)
    assert user_points(s)[:, 0].max() <= 50 + EPS
    assert s.n_strokes == 1          # one arc: the two pieces meet across the circle's start


def test_clip_path_as_style_and_in_a_style_sheet():
    s = read(LEFT + CIRCLE.format('style="clip-path: url(#left)"'))
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)
    s = read('<style>circle { clip-path: url(#left) }</style>' + LEFT + CIRCLE.format(""))
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)


def test_clip_path_transforms_of_the_clip_and_of_the_element():
    # the clipPath's rotate(90 50 50) maps (x, y) to (100 − y, x): the left half becomes the
    # top half (y ≤ 50, y down); the element's
    # own translate moves clip and circle together
    clip = '<clipPath id="c" transform="rotate(90 50 50)"><rect width="50" height="100"/></clipPath>'
    s = read(clip + f'<circle cx="40" cy="50" r="{R}" stroke="red" fill="none" transform="translate(10 0)" '
                    f'clip-path="url(#c)"/>')
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)
    assert user_points(s)[:, 1].max() <= 50 + EPS


def test_object_bounding_box_units():
    # the circle's box is 20..80: the clip's left half of the box is x ≤ 50
    clip = '<clipPath id="b" clipPathUnits="objectBoundingBox"><rect width="0.5" height="1"/></clipPath>'
    s = read(clip + CIRCLE.format('clip-path="url(#b)"'))
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)
    assert user_points(s)[:, 0].max() <= 50 + EPS
    # on a group, the box is its content's
    s = read(clip + '<g clip-path="url(#b)">' + CIRCLE.format("") + '</g>')
    assert length_mm(s) == pytest.approx(math.pi * R, rel=LEN_REL)


def test_nested_clips_intersect():
    quarter = math.pi * R / 2
    s = read(LEFT + TOP + '<g clip-path="url(#left)">' + CIRCLE.format('clip-path="url(#top)"') + '</g>')
    assert length_mm(s) == pytest.approx(quarter, rel=LEN_REL)
    # a clipPath with its own clip-path
    both = '<clipPath id="lt" clip-path="url(#top)"><rect width="50" height="100"/></clipPath>'
    s = read(TOP + both + CIRCLE.format('clip-path="url(#lt)"'))
    assert length_mm(s) == pytest.approx(quarter, rel=LEN_REL)
    p = user_points(s)
    assert p[:, 0].max() <= 50 + EPS and p[:, 1].max() <= 50 + EPS


def test_path_clip_cuts_a_square_outline():
    # circle clip r = 50 about the centre of an 80 x 80 square: each side keeps 2·√(50² − 40²)
    clip = '<clipPath id="o"><path d="M100 50 A50 50 0 0 0 0 50 A50 50 0 0 0 100 50 Z"/></clipPath>'
    s = read(clip + '<rect x="10" y="10" width="80" height="80" stroke="black" fill="none" clip-path="url(#o)"/>')
    # the clip circle is flattened within CLIP_TOLERANCE, which moves each of the 8 cuts by
    # at most that over the sine of the crossing angle (0.6)
    assert length_mm(s) == pytest.approx(4 * 2 * 30, abs=8 * EPS / 0.6)
    assert s.n_strokes == 4


def test_clip_rule_evenodd_of_a_ring():
    # ring clip (outer r 40, inner r 20, evenodd): a horizontal line through the centre keeps 2 × 20
    ring = ('<clipPath id="ring"><path clip-rule="evenodd" d="M90 50 A40 40 0 0 0 10 50 A40 40 0 0 0 90 50 Z '
            'M70 50 A20 20 0 0 0 30 50 A20 20 0 0 0 70 50 Z"/></clipPath>')
    s = read(ring + '<line x1="0" y1="50" x2="100" y2="50" stroke="black" clip-path="url(#ring)"/>')
    assert length_mm(s) == pytest.approx(40, abs=2 * EPS)
    assert s.n_strokes == 2


def test_clip_path_errors_drop_the_reference_with_a_warning():
    def warned(body, fragment):
        with pytest.warns(SskWarning, match=fragment):
            return length_mm(svg_to_strokes(doc(body)))

    whole = length_mm(read(CIRCLE.format("")))
    assert warned(CIRCLE.format('clip-path="url(#nowhere)"'), "no element has the id 'nowhere'") \
        == pytest.approx(whole, rel=1e-12)
    assert warned('<rect id="r" width="5" height="5" fill="none"/>' + CIRCLE.format('clip-path="url(#r)"'),
                  "not a <clipPath>") == pytest.approx(whole, rel=1e-12)
    # a clip path clipped by itself: the inner reference is dropped, the clip path stays
    plain = length_mm(read('<clipPath id="a"><rect width="50" height="50"/></clipPath>'
                           + CIRCLE.format('clip-path="url(#a)"')))
    assert plain < whole
    assert warned('<clipPath id="a" clip-path="url(#a)"><rect width="50" height="50"/></clipPath>'
                  + CIRCLE.format('clip-path="url(#a)"'), "circular") == pytest.approx(plain, rel=1e-12)


# ----------------------------------------------------------------------------------------
# the page
def test_page_clip_and_none():
    body = '<line x1="-50" y1="50" x2="150" y2="50" stroke="black"/>'
    assert length_mm(read(body)) == pytest.approx(100, abs=2 * EPS)
    assert length_mm(read(body, clip="none")) == pytest.approx(200, rel=1e-12)


def test_no_page_warns_only_when_something_lies_off_it():
    bare = b'<svg xmlns="http://www.w3.org/2000/svg"><line x1="-5" y1="5" x2="10" y2="5" stroke="black"/></svg>'
    with pytest.warns(UserWarning, match="no page"):
        svg_to_strokes(bare)


# ----------------------------------------------------------------------------------------
# fill rules and hatching
OUTER = "M0 0 H100 V100 H0 Z"
INNER_SAME = "M25 25 H75 V75 H25 Z"
INNER_REVERSED = "M25 25 V75 H75 V25 Z"


def hatch_rows(s, angle_deg: float = 0.0):
    """Hatch runs cut into their straight pieces along the hatch direction: (offset across
    the lines, length) of each piece in mm."""
    seg = s.segments / MM
    d = seg[:, 3] - seg[:, 0]
    a = math.radians(angle_deg)
    along, across = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    length = np.linalg.norm(d, axis=1)
    on_line = np.abs(d @ across) <= 1e-9 * np.maximum(length, 1)
    offset = seg[on_line, 0] @ across
    return offset, np.abs(d[on_line] @ along)


@pytest.mark.parametrize("rule,inner,want", [
    ("evenodd", INNER_SAME, 20 * 100 - 10 * 50),        # hole
    ("nonzero", INNER_SAME, 20 * 100),                  # same winding: filled
    ("nonzero", INNER_REVERSED, 20 * 100 - 10 * 50),    # opposite winding: hole
    ("evenodd", INNER_REVERSED, 20 * 100 - 10 * 50),
])
def test_fill_rules_in_hatching(rule, inner, want):
    s = read(f'<path d="{OUTER} {inner}" fill="blue" fill-rule="{rule}"/>', fills="hatch",
             hatch_spacing=0.005, hatch_angle=0.0)
    offset, length = hatch_rows(s)
    assert length.sum() == pytest.approx(want, abs=1e-6)
    rows = np.unique(np.round(offset, 9))
    np.testing.assert_allclose(np.diff(rows), 5.0, atol=0.1)     # spacing within 0.1 mm
    assert len(rows) == 20 and s.layer_color == ["#0000ff"]
    if want < 2000:     # nothing inside the hole
        p = user_points(s)
        inside_hole = (p[:, 0] > 25 + EPS) & (p[:, 0] < 75 - EPS) & (p[:, 1] > 25 + EPS) & (p[:, 1] < 75 - EPS)
        assert not inside_hole.any()


def test_hatch_spacing_angle_and_boundary_after_rescale():
    # a 60 mm disc on a 100 mm page drawn at 200 mm wide: lines 3 mm apart on the result,
    # at 30° counter-clockwise from +x, all inside the scaled disc
    data = doc('<circle cx="50" cy="50" r="30" fill="#00ff00"/>')
    s, report = read_drawing("d.svg", data, fills="hatch", hatch_spacing=0.003, hatch_angle=30.0, width=0.2)
    offset, length = hatch_rows(s, 30.0)
    rows = np.unique(np.round(offset, 7))
    np.testing.assert_allclose(np.diff(rows), 3.0, atol=0.1)
    assert len(rows) == pytest.approx(120 / 3, abs=1)
    p = bezier_points(s.segments, 5).reshape(-1, 2) / MM
    assert np.linalg.norm(p - [100, 100], axis=1).max() <= 60 + 0.01
    # the hatched length of a disc: area / spacing, within the chord error of the ends
    assert length.sum() == pytest.approx(math.pi * 60 ** 2 / 3.0, rel=0.01)
    assert report.hatch_lines <= 3          # boustrophedon: a disc is (nearly) one run


def test_crosshatch_draws_both_directions():
    body = '<rect x="10" y="10" width="80" height="80" fill="black"/>'
    one = read(body, fills="hatch", hatch_spacing=0.004, hatch_angle=0.0)
    two = read(body, fills="hatch", hatch_spacing=0.004, hatch_angle=0.0, crosshatch=True)
    other = read(body, fills="hatch", hatch_spacing=0.004, hatch_angle=90.0)
    assert hatch_rows(one, 0.0)[1].sum() == pytest.approx(20 * 80, abs=1e-6)
    assert hatch_rows(other, 90.0)[1].sum() == pytest.approx(20 * 80, abs=1e-6)
    assert length_mm(two) == pytest.approx(length_mm(one) + length_mm(other), rel=1e-9)
    assert two.n_strokes == one.n_strokes + other.n_strokes


def test_hatch_under_a_stroke_and_its_colour():
    s = read('<rect x="10" y="10" width="80" height="80" fill="#00ff00" stroke="#ff0000"/>', fills="hatch",
             hatch_spacing=0.01, hatch_angle=0.0)
    assert s.layer_color == ["#00ff00", "#ff0000"]          # the fill first (paint order)
    assert length_mm(s, 1) == pytest.approx(320, rel=1e-9)


def test_hatch_errors():
    body = '<rect x="10" y="10" width="8" height="8" fill="black"/>'
    with pytest.raises(UsageError, match="positive"):
        read(body, fills="hatch", hatch_spacing=0.0)
    with pytest.raises(UsageError, match="larger than every filled shape"):
        read(body, fills="hatch", hatch_spacing=0.05)        # no 45° line at 25 + 50 k mm meets it


# ----------------------------------------------------------------------------------------
# hidden lines
LINE = '<line x1="0" y1="50" x2="100" y2="50" stroke="black"/>'
WHITE_BOX = '<rect x="25" y="25" width="50" height="50" fill="white"/>'


def test_filled_shape_hides_what_lies_beneath():
    assert length_mm(read(LINE + WHITE_BOX, fills="skip")) == pytest.approx(100, rel=1e-12)
    hidden = read(LINE + WHITE_BOX, fills="skip", occlude=True)
    assert length_mm(hidden) == pytest.approx(50, abs=2 * EPS)
    assert hidden.n_strokes == 2
    # painted before the line, the box hides nothing
    assert length_mm(read(WHITE_BOX + LINE, fills="skip", occlude=True)) == pytest.approx(100, rel=1e-12)


def test_occluding_outline_is_its_own_stroke_and_circle_hides_circle():
    # two r = 30 circles 30 apart, the second on top: the first loses the arc inside the
    # second (120°), the second is whole (outline mode draws fill-only outlines)
    s = read('<circle cx="35" cy="50" r="30" fill="red"/><circle cx="65" cy="50" r="30" fill="blue"/>',
             occlude=True)
    assert length_mm(s, 0) == pytest.approx(2 * math.pi * R * (240 / 360), rel=1e-3)
    assert length_mm(s, 1) == pytest.approx(2 * math.pi * R, rel=LEN_REL)


def test_occluder_is_cut_by_its_own_clip_and_layers_are_chosen_after():
    # the box only hides inside its clip (x ≤ 50): 25..50 of the line goes; picking the line's
    # layer afterwards keeps that result
    body = LEFT + LINE + '<rect x="25" y="25" width="50" height="50" fill="white" clip-path="url(#left)"/>'
    s = read(body, occlude=True)
    assert length_mm(s, 0) == pytest.approx(75, abs=2 * EPS)
    picked, _ = read_drawing("d.svg", doc(body), occlude=True, layers=["#000000"])
    assert picked.layer_color == ["#000000"] and length_mm(picked) == pytest.approx(75, abs=2 * EPS)


# ----------------------------------------------------------------------------------------
# layers
def test_layer_choice_by_colour_index_and_label():
    body = ('<g inkscape:groupmode="layer" inkscape:label="Sky" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape">'
            '<line x2="10" y1="1" y2="1" stroke="#0000ff"/></g><line x2="20" y1="2" y2="2" stroke="#ff0000"/>'
            '<line x2="30" y1="3" y2="3" stroke="#00ff00"/>')
    data = doc(body)
    for spec, want in ((["sky"], ["#0000ff"]), (["#f00"], ["#ff0000"]), (["2", "Sky"], ["#0000ff", "#00ff00"])):
        s, _ = read_drawing("d.svg", data, layers=spec)
        assert s.layer_color == want
        assert s.stroke_layer.max() == len(want) - 1
    with pytest.raises(UsageError, match="names no layer.*0 #0000ff 'Sky'"):
        read_drawing("d.svg", data, layers=["clouds"])


# ----------------------------------------------------------------------------------------
# the geometry functions against shapely's own measures
def test_fill_region_of_a_pentagram_by_rule():
    star = np.array([[math.cos(a), math.sin(a)] for a in math.pi / 2 + np.arange(5) * 4 * math.pi / 5])
    inner = Polygon(np.array([[math.cos(a), math.sin(a)] for a in math.pi / 2 + np.arange(5) * 2 * math.pi / 5
                              + math.pi / 5]) * (math.cos(2 * math.pi / 5) / math.cos(math.pi / 5)))
    nonzero, evenodd = fill_region([star], "nonzero"), fill_region([star], "evenodd")
    assert nonzero.area - evenodd.area == pytest.approx(inner.area, rel=1e-9)
    assert evenodd.intersection(inner).area == pytest.approx(0, abs=1e-12)


def test_clip_segments_against_shapely_line_clipping():
    rng = np.random.default_rng(3)
    segments = rng.uniform(-1, 2, size=(40, 4, 2))
    region = Point(0.5, 0.5).buffer(0.7, 256).difference(box(0.4, 0.4, 0.6, 0.6))
    out, stroke, parent = clip_segments(segments, np.arange(40), region, 1e-7)
    # same length as shapely's intersection of the densely flattened curves
    dense = bezier_points(segments, 2000)
    want = sum(shapely.intersection(shapely.linestrings(c), region).length for c in dense)
    got = sum(polyline_length(bezier_points(out[stroke == i], 400).reshape(-1, 2)) for i in range(stroke.max() + 1))
    assert got == pytest.approx(want, rel=1e-5)
    assert set(parent.tolist()) <= set(range(40))
    assert region.buffer(1e-6).covers(shapely.multipoints(bezier_points(out, 50).reshape(-1, 2)))


def test_hatch_region_is_inside_and_evenly_spaced():
    region = Polygon([(0, 0), (1, 0), (1, 0.3), (0.5, 0.3), (0.5, 1), (0, 1)])   # an L
    lines = hatch_region(region, 0.05, math.radians(60))
    pts = np.vstack(lines)
    assert region.buffer(1e-9).covers(shapely.multipoints(pts))
    for ln in lines:
        assert region.buffer(1e-9).covers(shapely.linestrings(ln))    # connectors too


def test_hatching_a_fill_clipped_to_nothing_says_so_not_the_spacing():
    body = ('<clipPath id="far"><rect x="80" y="80" width="5" height="5"/></clipPath>'
            '<rect width="20" height="20" fill="black" clip-path="url(#far)"/>')
    with pytest.raises(EmptyInputError, match="nothing is left to hatch") as exc:
        read(body, fills="hatch", hatch_spacing=0.001)
    assert "spacing" not in str(exc.value)
    with pytest.raises(UsageError, match="larger than every filled shape"):      # a real too-large spacing
        read('<rect width="2" height="2" fill="black"/>', fills="hatch", hatch_spacing=0.05)


def test_clipped_fill_draws_the_outline_of_shape_and_clip():
    # a 60 x 60 square clipped to a disc of r 20 inside it: the disc's circumference is drawn
    body = ('<clipPath id="d"><circle cx="50" cy="50" r="20"/></clipPath>'
            '<rect x="20" y="20" width="60" height="60" fill="green" clip-path="url(#d)"/>')
    assert length_mm(read(body)) == pytest.approx(2 * math.pi * 20, rel=1e-3)
    # half inside: the disc cut by the square's edge x = 50 → a half circle and its diameter
    body = ('<clipPath id="d"><circle cx="50" cy="50" r="20"/></clipPath>'
            '<rect x="0" y="0" width="50" height="100" fill="green" clip-path="url(#d)"/>')
    assert length_mm(read(body)) == pytest.approx(math.pi * 20 + 40, rel=1e-3)
