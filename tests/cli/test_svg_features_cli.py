"""`ssk strokes` on SVGs with an <image> file beside them, a mask, a textPath and a switch,
through the CLI: what a user runs (the image is found next to the SVG from any working
directory; from stdin it cannot be, and the one-line error says why)."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk

PIL = pytest.importorskip("PIL.Image", reason="Pillow writes the test image")

DOC = ('<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="200mm" viewBox="0 0 200 200">{}</svg>')


@pytest.mark.slow      # ~25 s on a loaded 2-core machine: two CLI runs start the raster pipeline (numba)
def test_an_image_beside_the_svg_is_drawn_from_another_working_directory(tmp_path):
    (tmp_path / "art").mkdir()
    PIL.new("L", (20, 10), 0).save(tmp_path / "art" / "pic.png")
    svg = tmp_path / "art" / "d.svg"
    svg.write_text(DOC.format('<image x="10" y="10" width="100" height="50" href="pic.png"/>'))
    run_ssk("strokes", svg, "-o", tmp_path / "s.h5", "-q", cwd=tmp_path, check=True)
    s = A.load(tmp_path / "s.h5", A.Strokes)
    xy = np.asarray(s.segments).reshape(-1, 2) * 1e3                  # mm = user units here
    assert s.n_strokes > 5
    assert xy[:, 0].min() >= 10 - 1e-6 and xy[:, 0].max() <= 110 + 1e-6
    assert (200 - xy[:, 1]).min() >= 10 - 1e-6 and (200 - xy[:, 1]).max() <= 60 + 1e-6
    proc = run_ssk("strokes", "-", "-o", tmp_path / "t.h5", input=svg.read_bytes(), cwd=tmp_path)
    assert_one_line_error(proc, "stdin", "no folder")


def test_mask_textpath_and_switch_through_the_cli(tmp_path):
    body = ('<mask id="m" maskUnits="userSpaceOnUse" x="0" y="0" width="200" height="200">'
            '<rect x="20" y="20" width="40" height="40" fill="white"/></mask>'
            '<rect width="100" height="100" fill="black" mask="url(#m)"/>'
            '<path id="p" d="M 10 150 L 190 150" fill="none"/>'
            '<text font-size="20"><textPath href="#p" startOffset="100">ab</textPath></text>'
            '<switch><circle cx="150" cy="50" r="5" fill="red" systemLanguage="fr"/>'
            '<circle cx="180" cy="50" r="5" fill="blue"/></switch>')
    svg = tmp_path / "d.svg"
    svg.write_text(DOC.format(body))
    proc = run_ssk("strokes", svg, "-o", tmp_path / "s.h5", check=True)
    assert b"warning" not in proc.stderr.lower()
    s = A.load(tmp_path / "s.h5", A.Strokes)
    assert sorted(s.layer_color) == ["#000000", "#0000ff"]            # the French circle is not drawn
    xy = np.asarray(s.segments).reshape(-1, 2) * 1e3
    y = 200 - xy[:, 1]
    square = xy[y < 100]
    square = square[square[:, 0] < 100]
    assert square[:, 0].min() == pytest.approx(20, abs=1e-3) and square[:, 0].max() == pytest.approx(60, abs=1e-3)
    text = xy[(y > 120) & (y < 160)]
    assert text[:, 0].min() >= 110 - 1e-6                              # the text starts 100 along the path


def test_language_option_picks_the_switch_child(tmp_path):
    svg = tmp_path / "d.svg"
    svg.write_text(DOC.format('<switch><circle cx="50" cy="50" r="5" fill="red" systemLanguage="fr-CA"/>'
                              '<circle cx="80" cy="50" r="5" fill="blue"/></switch>'))
    for language, color in (("fr", "#ff0000"), ("en", "#0000ff")):
        run_ssk("strokes", svg, "--language", language, "-o", tmp_path / "s.h5", "-q", check=True)
        assert A.load(tmp_path / "s.h5", A.Strokes).layer_color == [color]
