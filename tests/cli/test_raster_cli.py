"""``ssk strokes`` and ``ssk map`` on raster images, through the real command line."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests import raster_images as R
from tests.conftest import assert_one_line_error, run_ssk
from tests.unit.test_raster_decode import png_header_only


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    root = tmp_path_factory.mktemp("raster")
    R.portrait(120, 160).save(root / "face.png")
    R.scene(240, 160).save(root / "scene.jpg", quality=92)
    R.text(240, 80).save(root / "text.tif")
    data = (root / "face.png").read_bytes()
    (root / "cut.png").write_bytes(data[: len(data) // 2])
    (root / "bomb.png").write_bytes(png_header_only(20000, 20000))
    Image = R.Image
    Image.new("L", (64, 48), 255).save(root / "blank.png")
    (root / "empty.png").write_bytes(b"")
    return root


@pytest.mark.parametrize("style", ["contours", "hatch", "stipple-tsp", "flow"])
def test_each_style_makes_ordinary_strokes(images, style):
    out = images / f"face-{style}.h5"
    proc = run_ssk("strokes", images / "face.png", "--style", style, "--width", "0.24", "-o", out)
    assert proc.returncode == 0, proc.stderr.decode()
    err = proc.stderr.decode()
    assert f"{style} of a 120 x 160 px image, pen 2.0 mm" in err and "240.0 x 320.0 mm" in err
    strokes = A.load(out, A.Strokes)
    assert strokes.source == "raster" and strokes.layer_color == ["#000000"]
    assert strokes.width == pytest.approx(0.24)
    lo, hi = strokes.segments.reshape(-1, 2).min(0), strokes.segments.reshape(-1, 2).max(0)
    assert np.all(lo >= -1e-9) and hi[0] <= 0.24 + 1e-9 and hi[1] <= 0.32 + 1e-9


def test_colours_jpeg_and_stdin(images):
    proc = run_ssk("strokes", "-", "--colors", "3", "--width", "0.3", "-o", images / "scene.h5",
                   input=(images / "scene.jpg").read_bytes())
    assert proc.returncode == 0, proc.stderr.decode()
    strokes = A.load(images / "scene.h5", A.Strokes)
    assert 2 <= len(strokes.layer_color) <= 3 and "#000000" not in strokes.layer_color
    assert set(np.unique(strokes.stroke_layer)) == set(range(len(strokes.layer_color)))


def test_tiff_text_with_a_finer_pen_has_more_ink(images):
    coarse = run_ssk("strokes", images / "text.tif", "--style", "hatch", "--width", "0.3", "-o", images / "t1.h5")
    fine = run_ssk("strokes", images / "text.tif", "--style", "hatch", "--width", "0.3", "--pen-width", "0.001",
                   "-o", images / "t2.h5")
    assert coarse.returncode == 0 and fine.returncode == 0, fine.stderr.decode()
    a, b = A.load(images / "t1.h5", A.Strokes), A.load(images / "t2.h5", A.Strokes)
    # the same ink coverage at half the line width takes twice the line length
    length = [np.linalg.norm(s.segments[:, 3] - s.segments[:, 0], axis=1).sum() for s in (a, b)]
    assert length[1] / length[0] == pytest.approx(2.0, rel=0.15)


def test_map_a_picture_onto_a_wall(images, tmp_path):
    import trimesh

    from tests.unit.test_unwrap import cylinder_section

    wall = cylinder_section(radius=1.3, half_angle=0.6, height=2.0, nu=41, nv=31)
    trimesh.Trimesh(wall.vertices, wall.faces, process=False).export(tmp_path / "wall.ply")
    proc = run_ssk("map", tmp_path / "wall.ply", images / "text.tif", "--style", "contours", "--width", "0.6",
                   "-o", tmp_path / "poses.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    poses = A.load(tmp_path / "poses.h5", A.Poses)
    assert poses.width == pytest.approx(0.6, rel=1e-6) and len(poses.position) > 100
    assert poses.provenance["parameters"]["style"] == "contours"


@pytest.mark.parametrize("name,args,fragments", [
    ("cut.png", [], ["truncated or damaged"]),
    ("bomb.png", [], ["20000 x 20000", "--max-pixels"]),
    ("blank.png", [], ["blank"]),
    ("empty.png", [], ["empty"]),
    ("face.png", ["--style", "crayon"], ["--style must be one of"]),
    ("face.png", ["--pen-width", "0"], ["--pen-width"]),
    ("face.png", ["--colors", "40"], ["--colors"]),
    ("face.png", ["--max-pixels", "100"], ["over the cap of 100", "--max-pixels"]),
])
def test_bad_input_is_one_line(images, name, args, fragments):
    proc = run_ssk("strokes", images / name, *args, "-o", images / "never.h5")
    assert_one_line_error(proc, *fragments)
    assert not (images / "never.h5").exists()
