"""``ssk canvas`` and ``ssk surface`` through the real command line."""

from __future__ import annotations

import io

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk


@pytest.fixture(scope="module")
def column_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("column")
    wall = folder / "w.ply"
    proc = run_ssk("canvas", "column", "--grid", "131x101", "-o", wall, check=True)
    assert "V=13231" in proc.stderr.decode()
    surface = folder / "s.h5"
    proc = run_ssk("surface", wall, "-o", surface, check=True)
    return wall, surface, proc


def test_canvas_then_surface_round_trip(column_files):
    wall, surface, proc = column_files
    art = A.load(surface, A.Surface)
    assert art.source == "mesh" and len(art.vertices) == 131 * 101 and len(art.faces) == 2 * 130 * 100
    np.testing.assert_allclose(np.ptp(art.vertices, axis=0), [2.6, 0.3, 2.0], atol=1e-6)
    assert np.all(art.vertex_normals[:, 1] < 0)
    r = (1.3 ** 2 + 0.3 ** 2) / 0.6
    assert art.area == pytest.approx(r * 2 * np.arcsin(1.3 / r) * 2.0, rel=1e-3)
    line = proc.stderr.decode().strip()
    assert line.startswith("ssk: surface V=13231 F=26000 area=")
    assert art.provenance["inputs"][0]["name"] == str(wall)


def test_table_iv_grid_from_the_command_line(tmp_path):
    import trimesh

    out = tmp_path / "c.ply"
    run_ssk("canvas", "curved", "--grid", "376x2", "-o", out, "-q", check=True)
    mesh = trimesh.load(out, process=False)
    assert (len(mesh.vertices), len(mesh.faces)) == (752, 750)


def test_scan_with_defaults_meshes_toward_the_camera(tmp_path):
    scan = tmp_path / "scan.ply"
    run_ssk("canvas", "column", "--points", "20000", "--noise", "0.002", "--seed", "2", "-o", scan, check=True)
    out = tmp_path / "s.h5"
    proc = run_ssk("surface", scan, "-o", out, check=True)
    art = A.load(out, A.Surface)
    assert art.source == "cloud"
    assert np.all(art.vertex_normals[:, 1] < 0)       # toward the robot at -y, via the PLY's viewpoint
    assert "outliers" in proc.stderr.decode()
    run_ssk("canvas", "column", "--points", "20000", "--noise", "0.002", "--seed", "2", "-o", tmp_path / "b.ply",
            check=True)
    assert (tmp_path / "b.ply").read_bytes() == scan.read_bytes()   # same seed, same scan


def test_stdin_and_stdout_pipe(column_files):
    wall, _, _ = column_files
    proc = run_ssk("surface", "-", "-q", input=wall.read_bytes())
    assert proc.returncode == 0, proc.stderr.decode()
    art = A.from_bytes(proc.stdout)
    assert art.kind == "surface" and len(art.vertices) == 13231


def test_render_surface(column_files, tmp_path):
    _, surface, _ = column_files
    png = tmp_path / "s.png"
    run_ssk("render", surface, "-o", png, check=True)
    assert png.read_bytes().startswith(b"\x89PNG")


def test_crop_and_viewpoint_options(column_files, tmp_path):
    wall, _, _ = column_files
    out = tmp_path / "c.h5"
    run_ssk("surface", wall, "--crop", "-0.5,0.5,-1,1,0,1", "--viewpoint", "0,-3,1", "-o", out, check=True)
    art = A.load(out)
    assert art.vertices[:, 0].max() <= 0.5 and art.vertices[:, 2].max() <= 1.0
    assert np.all(art.vertex_normals[:, 1] < 0)


def test_mesh_wound_away_from_the_robot_is_refused(tmp_path):
    """The column wall is wound toward -y (its faces face the robot there); the same mesh with
    every face reversed faces +y: with the robot at -y it is refused in one line naming
    --flip-normals, which then turns it; without --viewpoint the winding is kept (SPEC)."""
    from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
    from ssk_cli.surface.mesh import face_cross

    v, f = make_canvas("column", grid=(60, 40))
    assert np.all(face_cross(v, f)[:, 1] < 0)
    right, reversed_ = tmp_path / "right.ply", tmp_path / "reversed.ply"
    right.write_bytes(to_ply_bytes(v, f))
    reversed_.write_bytes(to_ply_bytes(v, f[:, ::-1]))
    robot = ["--viewpoint", "0,-3,1"]
    run_ssk("surface", right, *robot, "-o", tmp_path / "a.h5", check=True)
    assert np.all(A.load(tmp_path / "a.h5").vertex_normals[:, 1] < 0)
    for command in (["surface", reversed_], ["map", reversed_, _square_svg(tmp_path)]):
        line = assert_one_line_error(run_ssk(*command, *robot, "-o", tmp_path / "b.h5"),
                                     "face away from --viewpoint 0,-3,1", "--flip-normals")
        assert "`" not in line
        assert not (tmp_path / "b.h5").exists()
    run_ssk("surface", reversed_, *robot, "--flip-normals", "-o", tmp_path / "c.h5", check=True)
    flipped = A.load(tmp_path / "c.h5")
    assert np.all(flipped.vertex_normals[:, 1] < 0)
    np.testing.assert_array_equal(flipped.faces, f)
    run_ssk("surface", reversed_, "-o", tmp_path / "d.h5", check=True)      # no robot side given: as wound
    assert np.all(A.load(tmp_path / "d.h5").vertex_normals[:, 1] > 0)


def _square_svg(folder):
    path = folder / "square.svg"
    path.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
                    '<path d="M10 10 H90 V90 H10 Z" fill="none" stroke="#000"/></svg>')
    return path


# ----------------------------------------------------------------------------------------
def _closed_tetrahedron_ply():
    from ssk_cli.surface.canvas import to_ply_bytes

    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    return to_ply_bytes(v, f)


@pytest.mark.parametrize("setup, args, fragments", [
    (None, ["surface", "missing.ply"], ["no such file"]),
    ({"junk.ply": b"not a mesh at all"}, ["surface", "junk.ply"], ["junk.ply", "ply"]),
    ({"closed.ply": "tetra"}, ["surface", "closed.ply"], ["closed"]),
    ({"nan.npy": "nan"}, ["surface", "nan.npy"], ["nan", "1 of 50"]),
    ({"w.h5": b"\x89HDF\r\n\x1a\n"}, ["surface", "w.h5"], ["unknown file type"]),
    (None, ["canvas", "torus"], ["unknown canvas"]),
    (None, ["canvas", "column", "--grid", "abc"], ["--grid"]),
    (None, ["canvas", "column", "--depth", "5"], ["half circle"]),
    ({"w.ply": "tetra"}, ["surface", "w.ply", "--crop", "1,0,0,1,0,1"], ["--crop"]),
    ({"w.ply": "tetra"}, ["surface", "w.ply", "--viewpoint", "1,2"], ["--viewpoint", "3"]),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, setup, args, fragments):
    for name, content in (setup or {}).items():
        if content == "tetra":
            content = _closed_tetrahedron_ply()
        elif content == "nan":
            buf = io.BytesIO()
            p = np.random.default_rng(0).uniform(size=(50, 3))
            p[7, 1] = np.nan
            np.save(buf, p)
            content = buf.getvalue()
        (tmp_path / name).write_bytes(content)
    out = tmp_path / "out.h5"
    proc = run_ssk(*args, "-o", out, cwd=tmp_path)
    assert_one_line_error(proc, *fragments)
    assert not out.exists()


def test_warnings_before_a_failure_are_not_printed(shared_data, tmp_path):
    out = tmp_path / "s.h5"
    proc = run_ssk("surface", shared_data / "mesh" / "scans" / "bunny000_meshlab.ply", "-o", out)
    assert_one_line_error(proc, "2 hole", "--fill-holes")
    proc = run_ssk("surface", shared_data / "mesh" / "scans" / "bunny000_meshlab.ply", "--fill-holes", "-o", out)
    err = proc.stderr.decode()
    assert proc.returncode == 0 and "ssk: warning: the mesh has 2 connected parts" in err
    assert A.load(out).kind == "surface"


def test_closed_real_mesh_is_refused(shared_data, tmp_path):
    out = tmp_path / "s.h5"
    proc = run_ssk("surface", shared_data / "mesh" / "libigl" / "3holes.off", "-o", out)
    assert_one_line_error(proc, "closed", "--crop")
    assert not out.exists()


def test_display_decimation_keeps_the_shape():
    from ssk_cli.render.surface import decimate
    from ssk_cli.surface import mesh as M
    from ssk_cli.surface.canvas import make_canvas
    from ssk_cli.surface.load import mesh_to_surface

    s = mesh_to_surface(*make_canvas("column", grid=(301, 201)))
    v, f, n = decimate(s.vertices, s.faces, s.vertex_normals, 5000)
    assert 2500 < len(f) < 10000
    assert M.face_areas(v, f).sum() == pytest.approx(s.area, rel=0.05)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.all(n[:, 1] < 0)
