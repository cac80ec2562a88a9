"""Real walls through the CLI (issue 10): bad walls get one line and exit 2 — a mesh that is
all noise, a scan of the wrong side, a drawing on flipped faces — and the wall options
(--units, --smooth/--no-smooth, --smooth-radius) behave the same on surface, unwrap and map."""

from __future__ import annotations

import numpy as np

from ssk_cli import artifacts as A
from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
from ssk_cli.geometry import vertex_normals
from tests.conftest import assert_one_line_error, run_ssk

SQUARE = ('<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="200mm" viewBox="0 0 200 200">'
          '<path d="M0 0 L200 0 L200 200 L0 200 Z" stroke="black" fill="none"/></svg>')


def write_wall(path, sigma=0.0, scale=1.0):
    v, f = make_canvas("column", width=1.2, height=1.0, grid=(241, 201))        # 5 mm spacing
    if sigma:
        v = v + np.random.default_rng(0).normal(0, sigma, len(v))[:, None] * vertex_normals(v, f)
    path.write_bytes(to_ply_bytes(v * scale, f))
    return path


def test_mesh_that_is_all_noise_is_refused(tmp_path):
    wall = write_wall(tmp_path / "noise.ply", sigma=0.005)
    (tmp_path / "d.svg").write_text(SQUARE)
    out = tmp_path / "p.h5"
    assert_one_line_error(run_ssk("map", wall, tmp_path / "d.svg", "-o", out), "looks like noise")
    assert not out.exists()


def test_noisy_mesh_is_denoised_and_says_so(tmp_path):
    wall = write_wall(tmp_path / "noisy.ply", sigma=0.001)
    proc = run_ssk("surface", wall, "-o", tmp_path / "s.h5", check=True)
    assert "smoothed over" in proc.stderr.decode()
    assert A.load(tmp_path / "s.h5").smooth_radius > 0
    run_ssk("surface", wall, "--no-smooth", "-o", tmp_path / "raw.h5", check=True)
    assert A.load(tmp_path / "raw.h5").smooth_radius == 0
    assert_one_line_error(run_ssk("unwrap", wall, "--no-smooth", "--smooth-radius", "0.02", "-o",
                                  tmp_path / "u.h5"), "--smooth-radius")


def test_units_on_map_and_the_warning(tmp_path):
    wall = write_wall(tmp_path / "mm.ply", scale=1000.0)
    (tmp_path / "d.svg").write_text(SQUARE)
    proc = run_ssk("map", wall, tmp_path / "d.svg", "-o", tmp_path / "p.h5", check=True)
    assert "--units mm" in proc.stderr.decode()
    proc = run_ssk("map", wall, tmp_path / "d.svg", "--units", "mm", "-o", tmp_path / "q.h5", check=True)
    assert "warning" not in proc.stderr.decode()
    poses = A.load(tmp_path / "q.h5")
    assert np.ptp(poses.surface.vertices, axis=0).max() < 1.3
    assert_one_line_error(run_ssk("surface", wall, "--units", "ft", "-o", tmp_path / "s.h5"), "--units")


def test_scan_of_the_wrong_side_is_refused(tmp_path):
    scan = tmp_path / "scan.ply"
    scan.write_bytes(run_ssk("canvas", "plane", "--points", "5000", "--noise", "0.001", "-o", "-",
                             check=True).stdout)
    assert_one_line_error(run_ssk("surface", scan, "--viewpoint", "1.3,5,1", "-o", tmp_path / "s.h5"),
                          "wrong side")
    run_ssk("surface", scan, "--viewpoint", "1.3,-3,1", "-o", tmp_path / "s.h5", check=True)


def test_drawing_on_flipped_faces_is_refused(tmp_path, shared_data):
    (tmp_path / "d.svg").write_text(SQUARE)
    camel = shared_data / "mesh" / "libigl" / "camelhead.off"
    proc = run_ssk("unwrap", camel, "--method", "projection", "-o", tmp_path / "u.h5", check=True)
    assert "flips 10867 of 22704 faces" in proc.stderr.decode()
    assert_one_line_error(run_ssk("map", tmp_path / "u.h5", tmp_path / "d.svg", "--method", "projection",
                                  "-o", tmp_path / "p.h5"), "flipped", "--method lscm")
