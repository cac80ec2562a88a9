"""Masks (a clip by what the mask paints), systemLanguage on <switch> and elsewhere, and
<textPath> in the Hershey font, against analytic truths: the visible square of a masked
square, the child a language picks, and glyphs on a straight path equal to the same text
placed by x/y (turned by a rotation for a vertical path)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ssk_cli.drawing.svg import svg_scene, svg_to_strokes
from ssk_cli.errors import EmptyInputError, SskWarning
from tests.unit.test_svg import bezier_points, polyline_length, user
from tests.unit.test_svg_dashes_text import doc


def read(body: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return svg_to_strokes(doc(body), **kw)


def points(s, size: int = 200) -> np.ndarray:
    """Every stroke's points (n, 2) in user units (y down)."""
    return user(bezier_points(s.segments, 50).reshape(-1, 2), size)


def box(s) -> np.ndarray:
    p = points(s)
    return np.array([p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()])


def length_px(s) -> float:
    return sum(polyline_length(points_of(s, k)) for k in range(s.n_strokes))


def points_of(s, k: int) -> np.ndarray:
    return user(bezier_points(s.segments[s.segment_stroke == k], 400).reshape(-1, 2), 200)


# ----------------------------------------------------------------------------------------
# masks
#: the masked shape; boxes are compared within 1e-5 px: clips are grown by CLIP_MARGIN (4e-6 px)
MASKED = '<rect x="0" y="0" width="100" height="100" fill="green" mask="url(#m)"/>'


def test_a_mask_keeps_the_outline_of_what_it_paints_over_the_shape():
    # white square 20..60 over a black background rect: the visible part is the square
    s = read(f'<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
             f'<rect x="20" y="20" width="40" height="40" fill="white"/></mask>{MASKED}')
    np.testing.assert_allclose(box(s), [20, 20, 60, 60], atol=1e-5)
    assert length_px(s) == pytest.approx(160.0, rel=1e-6)


def test_black_in_a_mask_hides_and_a_later_white_shows_again():
    # luminance 0 (black) hides what the white before it showed; a later colour shows again
    s = read('<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
             '<rect x="0" y="0" width="100" height="100" fill="white"/>'
             '<rect x="0" y="0" width="50" height="100" fill="black"/>'
             '<rect x="0" y="0" width="10" height="10" fill="#0000ff"/></mask>' + MASKED)
    p = points(s)
    inside = (p[:, 0] > 10.5) & (p[:, 0] < 49.5)
    assert not inside.any()                                     # the black band draws nothing
    np.testing.assert_allclose(box(s), [0, 0, 100, 100], atol=1e-5)
    # perimeter of the right half (50 x 100) plus the small blue square (10 x 10)
    assert length_px(s) == pytest.approx(300.0 + 40.0, rel=1e-6)


def test_the_mask_region_default_is_the_bounding_box_grown_by_ten_percent():
    # a white disc much larger than the shape: the mask's rectangle (−10 %, 120 % of the
    # shape's box) does not cut the shape, which is drawn whole
    s = read('<mask id="m"><circle cx="50" cy="50" r="500" fill="white"/></mask>' + MASKED)
    np.testing.assert_allclose(box(s), [0, 0, 100, 100], atol=1e-5)
    # maskUnits objectBoundingBox with a half-width region: the left half of the square
    s = read('<mask id="m" x="0" y="0" width="0.5" height="1"><rect x="-10" y="-10" width="300" '
             'height="300" fill="white"/></mask>' + MASKED)
    np.testing.assert_allclose(box(s), [0, 0, 50, 100], atol=1e-5)


def test_mask_content_in_object_bounding_box_units_and_a_missing_mask():
    s = read('<mask id="m" maskContentUnits="objectBoundingBox"><rect x="0.25" y="0.25" width="0.5" '
             'height="0.5" fill="white"/></mask>' + MASKED)
    np.testing.assert_allclose(box(s), [25, 25, 75, 75], atol=1e-5)
    with pytest.warns(SskWarning, match="no element has the id 'nope': drawn unmasked"):
        s = svg_to_strokes(doc('<rect width="100" height="100" fill="green" mask="url(#nope)"/>'))
    np.testing.assert_allclose(box(s), [0, 0, 100, 100], atol=1e-5)


def test_partial_opacity_and_gradients_in_a_mask_are_drawn_visible_with_one_warning():
    body = ('<linearGradient id="g"><stop offset="0" stop-color="white"/></linearGradient>'
            '<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
            '<rect x="20" y="20" width="20" height="20" fill="white" fill-opacity="0.5"/>'
            '<rect x="60" y="20" width="20" height="20" fill="url(#g)"/></mask>' + MASKED)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = svg_to_strokes(doc(body))
    notes = [str(w.message) for w in caught if "pen cannot draw alpha" in str(w.message)]
    assert len(notes) == 1 and notes[0].count("pen cannot draw alpha") == 1
    assert length_px(s) == pytest.approx(160.0, rel=1e-6)       # both squares, whole


def test_a_circular_mask_reference_is_dropped_not_refused():
    with pytest.warns(SskWarning, match="circular mask"):
        s = svg_to_strokes(doc('<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
                               '<rect x="20" y="20" width="40" height="40" fill="white" mask="url(#m)"/>'
                               '</mask>' + MASKED))
    np.testing.assert_allclose(box(s), [20, 20, 60, 60], atol=1e-5)


def test_hatching_and_occlusion_agree_with_the_mask():
    body = ('<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
            '<rect x="20" y="20" width="40" height="40" fill="white"/></mask>' + MASKED)
    s = svg_to_strokes(doc(body), fills="hatch", hatch_spacing=0.001)
    b = box(s)
    assert b[0] >= 20 - 1e-5 and b[2] <= 60 + 1e-5 and b[1] >= 20 - 1e-5 and b[3] <= 60 + 1e-5


# ----------------------------------------------------------------------------------------
# systemLanguage
SWITCH = ('<switch><rect x="10" y="10" width="10" height="10" fill="red" systemLanguage="ru, de"/>'
          '<rect x="30" y="30" width="10" height="10" fill="green" systemLanguage="en-GB"/>'
          '<rect x="50" y="50" width="10" height="10" fill="blue"/></switch>')


@pytest.mark.parametrize("language,want", [("en", [30, 30, 40, 40]), ("ru", [10, 10, 20, 20]),
                                           ("fr", [50, 50, 60, 60]), ("en-GB", [30, 30, 40, 40]),
                                           ("de-CH", [10, 10, 20, 20])])
def test_switch_draws_its_first_child_whose_language_matches(language, want):
    from ssk_cli.drawing.compose import compose

    scene = svg_scene(doc(SWITCH), language=language)
    s = compose(scene)[0]
    np.testing.assert_allclose(box(s), want, atol=1e-5)


def test_system_language_outside_a_switch_and_on_the_root():
    s = read('<rect x="10" y="10" width="10" height="10" fill="red" systemLanguage="ru-RU"/>'
             '<rect x="30" y="30" width="10" height="10" fill="green" systemLanguage="en-US"/>'
             '<rect x="50" y="50" width="10" height="10" fill="green" systemLanguage=""/>')
    np.testing.assert_allclose(box(s), [30, 30, 40, 40], atol=1e-5)
    root = b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 9 9" systemLanguage="ru"><rect width="5" height="5"/></svg>'
    with pytest.raises(EmptyInputError, match="systemLanguage 'ru'"):
        svg_to_strokes(root)


# ----------------------------------------------------------------------------------------
# textPath
def _text(body: str, **kw):
    return read(f'<path id="p" d="M 10 100 L 190 100" fill="none"/>{body}', **kw)


def test_text_on_a_straight_path_is_the_text_placed_at_its_start_offset():
    on_path = _text('<text font-size="20"><textPath href="#p" startOffset="15">Hello</textPath></text>')
    placed = _text('<text font-size="20" x="25" y="100">Hello</text>')
    np.testing.assert_allclose(on_path.segments, placed.segments, atol=1e-12)
    # text-anchor middle on the path: centred on the start offset
    mid_path = _text('<text font-size="20" text-anchor="middle"><textPath href="#p" startOffset="90">Hi</textPath></text>')
    mid = _text('<text font-size="20" text-anchor="middle" x="100" y="100">Hi</text>')
    np.testing.assert_allclose(mid_path.segments, mid.segments, atol=1e-12)


def test_text_on_a_vertical_path_is_the_text_turned_by_ninety_degrees():
    on_path = read('<path id="p" d="M 50 10 L 50 190" fill="none"/><text font-size="20"><textPath xlink:href="#p" '
                   'xmlns:xlink="http://www.w3.org/1999/xlink">Ok</textPath></text>')
    turned = read('<text font-size="20" x="50" y="10" transform="rotate(90 50 10)">Ok</text>')
    np.testing.assert_allclose(on_path.segments, turned.segments, atol=1e-9)


def test_glyphs_past_the_end_of_the_path_and_a_missing_path_are_not_drawn():
    full = _text('<text font-size="20"><textPath href="#p">abc</textPath></text>')
    cut = _text('<text font-size="20"><textPath href="#p" startOffset="170">abc</textPath></text>')
    assert 0 < cut.n_strokes < full.n_strokes
    assert points(cut)[:, 0].max() <= 190 + 20
    with pytest.warns(SskWarning, match="which is no <path>: its text not drawn"):
        s = svg_to_strokes(doc('<rect width="5" height="5"/><text><textPath href="#nothing">abc</textPath></text>'))
    assert s.n_strokes == 1
