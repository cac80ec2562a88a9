"""SVG <image> drawn by the raster pipeline: the strokes are the raster pipeline's own strokes
of the same image at the same size (read_raster, an independent call), moved to where SVG's
placement rules (x/y/width/height, preserveAspectRatio, transform) put the image; linked
files only beside the SVG."""

from __future__ import annotations

import base64
import io
import warnings

import numpy as np
import pytest

from ssk_cli.drawing.load import load_drawing
from tests.unit.test_svg import U

PIL = pytest.importorskip("PIL.Image", reason="Pillow decodes the images")


def png(w: int = 20, h: int = 10, value: int = 0) -> bytes:
    im = PIL.new("L", (w, h), value)
    for x in range(w // 2):            # a lighter left half: a tone the hatch must follow
        for y in range(h):
            im.putpixel((x, y), 128)
    out = io.BytesIO()
    im.save(out, format="PNG")
    return out.getvalue()


def svg(image: str, size: int = 200) -> bytes:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" '
            f'viewBox="0 0 {size} {size}">{image}</svg>').encode()


def data_uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode()


def raster_alone(data: bytes, width_m: float):
    from ssk_cli.drawing.raster import read_raster

    return read_raster("x.png", data, width=width_m)[0]


def test_an_embedded_image_is_the_raster_pipelines_strokes_placed_by_x_y_width_height():
    data = png()
    s = load_drawing("d.svg", svg(f'<image x="30" y="40" width="120" height="60" href="{data_uri(data)}"/>'))
    alone = raster_alone(data, 120 * U)
    assert s.n_strokes == alone.n_strokes and len(s.segments) == len(alone.segments)
    # the image's top-left at (30, 40) px, y down: paper y = 200 − 40 px at the image's top
    moved = np.asarray(alone.segments) + [30 * U, (200 - 40) * U - alone.height]
    np.testing.assert_allclose(s.segments, moved, atol=1e-9)


def test_preserve_aspect_ratio_meet_centres_the_image_and_slice_clips_it():
    data = png(20, 10)
    meet = load_drawing("d.svg", svg(f'<image x="0" y="0" width="100" height="100" href="{data_uri(data)}"/>'))
    ys = 200 - meet.segments[..., 1].reshape(-1) / U
    assert ys.min() >= 25 - 1e-6 and ys.max() <= 75 + 1e-6        # 100 x 50 centred in 100 x 100
    slice_ = load_drawing("d.svg", svg(f'<image x="0" y="0" width="100" height="100" '
                                       f'preserveAspectRatio="xMinYMin slice" href="{data_uri(data)}"/>'))
    xs = slice_.segments[..., 0].reshape(-1) / U
    assert xs.max() <= 100 + 1e-3 and xs.min() >= -1e-3             # 200 x 100 cut to the viewport


def test_a_linked_file_beside_the_svg_is_drawn_and_others_are_refused_with_a_warning(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "pic.png").write_bytes(png())
    (tmp_path / "outside.png").write_bytes(png())
    page = tmp_path / "sub" / "d.svg"
    body = svg('<image x="0" y="0" width="100" height="50" href="pic.png"/>')
    s = load_drawing(str(page), body)
    assert s.n_strokes == raster_alone(png(), 100 * U).n_strokes
    for href, why in (("../outside.png", "leads out of the SVG's folder"), ("http://example.com/a.png", "URL"),
                      (str(tmp_path / "outside.png"), "absolute path")):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            s = load_drawing(str(page), svg(f'<rect width="5" height="5"/><image width="50" height="50" href="{href}"/>'))
        assert s.n_strokes == 1
        assert any(why in str(w.message) for w in caught), [str(w.message) for w in caught]
    with warnings.catch_warnings(record=True) as caught:      # stdin: no folder to look in
        warnings.simplefilter("always")
        load_drawing("stdin", svg('<rect width="5" height="5"/><image width="50" height="50" href="pic.png"/>'))
    assert any("stdin" in str(w.message) for w in caught)


def test_an_svg_image_and_a_damaged_one_are_skipped_with_a_warning():
    for href, why in (("data:image/svg+xml;base64,PHN2Zy8+", "SVG image"),
                      ("data:image/png;base64,AAAA", "cannot be read")):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            s = load_drawing("d.svg", svg(f'<rect width="5" height="5"/><image width="50" height="50" href="{href}"/>'))
        assert s.n_strokes == 1 and any(why in str(w.message) for w in caught)


def test_css_clip_rect_insets_the_image():
    s = load_drawing("d.svg", svg(f'<image x="0" y="0" width="100" height="50" clip="rect(10, 20, 5, 15)" '
                                  f'href="{data_uri(png())}"/>'))
    x, y = s.segments[..., 0].reshape(-1) / U, 200 - s.segments[..., 1].reshape(-1) / U
    assert x.min() >= 15 - 1e-3 and x.max() <= 80 + 1e-3 and y.min() >= 10 - 1e-3 and y.max() <= 45 + 1e-3
