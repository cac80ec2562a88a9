"""ssk unwrap / place / map through the real command line (subprocesses)."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.unit.test_place import grid_lines, points_artifact
from tests.unit.test_unwrap import cylinder_section

RADIUS = 1.3
SQUARE_SVG = (b'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
              b'<path d="M 0 0 L 100 0 L 100 100 L 0 100 Z" fill="none" stroke="#000000"/></svg>')


def wall_length(poses: A.Poses) -> float:
    """Pen-down length on the wall: 3-D segments between consecutive poses of one stroke."""
    same = poses.stroke[1:] == poses.stroke[:-1]
    return float(np.sum(np.linalg.norm(np.diff(poses.position, axis=0), axis=1)[same]))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    import trimesh

    root = tmp_path_factory.mktemp("mapping")
    wall = cylinder_section(radius=RADIUS, half_angle=0.6, height=2.0, nu=61, nv=41)
    trimesh.Trimesh(wall.vertices, wall.faces, process=False).export(root / "wall.ply")
    (root / "square.svg").write_bytes(SQUARE_SVG)
    A.save(points_artifact(grid_lines(3.0, 1.0, step=0.01)), root / "big.h5")
    A.save(wall, root / "surface.h5")
    proc = run_ssk("unwrap", root / "wall.ply", "-o", root / "uv.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    return root, proc


def test_unwrap_a_mesh_file(files):
    root, proc = files
    err = proc.stderr.decode()
    assert "uv (lscm)" in err and "0 flipped" in err and "sigma1/sigma2 median" in err
    uv = A.load(root / "uv.h5", A.UV)
    assert uv.method == "lscm" and uv.flipped_faces == 0
    assert np.ptp(uv.uv[:, 0]) == pytest.approx(1.2 * RADIUS, rel=1e-3)  # the unrolled arc
    assert uv.provenance["inputs"][0]["name"].endswith("wall.ply")


def test_unwrap_an_artifact_with_projection(files):
    root, _ = files
    proc = run_ssk("unwrap", root / "surface.h5", "--method", "projection", "--voxel", "0.01",
                   "-o", root / "proj.h5", "-q")
    assert proc.returncode == 0
    lines = proc.stderr.decode().splitlines()  # -q: no summary, only the warning about --voxel
    assert len(lines) == 1 and lines[0].startswith("ssk: warning:") and "--voxel" in lines[0]
    uv = A.load(root / "proj.h5", A.UV)
    assert uv.method == "projection"
    assert uv.conformal_p95 > 1.05  # the flat projection's stretch toward the sides


def test_strokes_sample_place_pipeline(files):
    root, _ = files
    strokes = run_ssk("strokes", root / "square.svg", check=True)
    points = run_ssk("sample", "-", input=strokes.stdout, check=True)
    proc = run_ssk("place", "-", root / "uv.h5", "-o", root / "poses.h5", input=points.stdout)
    assert proc.returncode == 0, proc.stderr.decode()
    poses = A.load(root / "poses.h5", A.Poses)
    assert wall_length(poses) == pytest.approx(0.4, rel=0.005)  # the 100 mm square's perimeter
    assert np.max(np.abs(np.hypot(poses.position[:, 0], poses.position[:, 1]) - RADIUS)) < 1e-4
    assert "poses:" in proc.stderr.decode()


def test_map_in_one_go(files):
    root, _ = files
    proc = run_ssk("map", root / "wall.ply", root / "square.svg", "--width", "0.5", "--rotate", "45",
                   "-o", root / "mapped.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    poses = A.load(root / "mapped.h5", A.Poses)
    assert poses.width == pytest.approx(0.5, rel=1e-6)
    assert wall_length(poses) == pytest.approx(2.0, rel=0.005)
    assert [i["name"] for i in poses.provenance["inputs"]][1].endswith("square.svg")
    # turned 45°: the square's corners sit on the vertical and horizontal axes through its centre
    top = poses.position[np.argmax(poses.position[:, 2])]
    assert abs(np.arctan2(top[0], -top[1])) < 2e-3


def test_render_uv_and_poses(files):
    from ssk_cli import render

    root, _ = files
    proc = run_ssk("render", root / "uv.h5", "-o", root / "uv.png")
    assert proc.returncode == 0, proc.stderr.decode()
    assert (root / "uv.png").read_bytes().startswith(b"\x89PNG")
    from ssk_cli.surface.place import place

    uv = A.load(root / "uv.h5", A.UV)
    poses = place(points_artifact(grid_lines(0.4, 0.3, step=0.01)), uv)
    for options in ({"view": "3d", "pen_up": True}, {"view": "uv"}):
        assert render.png_bytes(poses, dpi=40, **options).startswith(b"\x89PNG")
    assert render.png_bytes(uv, dpi=40, view="area").startswith(b"\x89PNG")


# ---- bad input: exit 2, one line, nothing written --------------------------------------------
def test_drawing_bigger_than_the_wall(files):
    root, _ = files
    out = root / "never.h5"
    proc = run_ssk("place", root / "big.h5", root / "uv.h5", "-o", out)
    assert_one_line_error(proc, "outside", "--fit", "--outside clip")
    assert not out.exists()


def test_clip_through_the_cli(files):
    root, _ = files
    proc = run_ssk("place", root / "big.h5", root / "uv.h5", "--outside", "clip", "-o", root / "clipped.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    poses = A.load(root / "clipped.h5", A.Poses)
    # 5 horizontal lines cut at both ends + the 3 verticals (of 5) that lie on Ω
    assert len(poses.stroke_layer) == 8


@pytest.mark.parametrize("case", ["junk", "empty", "wrong-kind", "method", "not-uv", "center", "missing",
                                  "closed"])
def test_bad_input(files, case):
    root, _ = files
    out = root / f"bad-{case}.h5"
    if case == "junk":
        (root / "junk.ply").write_bytes(b"ply\nthis is not a mesh\n\x00\x01")
        proc, fragments = run_ssk("unwrap", root / "junk.ply", "-o", out), ["junk.ply"]
    elif case == "empty":
        (root / "empty.obj").write_bytes(b"")
        proc, fragments = run_ssk("unwrap", root / "empty.obj", "-o", out), ["empty"]
    elif case == "wrong-kind":
        proc, fragments = run_ssk("unwrap", root / "big.h5", "-o", out), ["ssk.points/1", "ssk.surface/1"]
    elif case == "method":
        proc, fragments = run_ssk("unwrap", root / "uv.h5", "--method", "magic", "-o", out), ["lscm"]
    elif case == "not-uv":
        proc, fragments = run_ssk("place", root / "big.h5", root / "surface.h5", "-o", out), ["ssk.uv/1"]
    elif case == "center":
        proc, fragments = run_ssk("place", root / "big.h5", root / "uv.h5", "--center", "1", "-o", out), ["--center"]
    elif case == "missing":
        proc, fragments = run_ssk("map", root / "nowhere.ply", root / "square.svg", "-o", out), ["no such file"]
    else:  # a closed tetrahedron cannot be unwrapped
        (root / "tetra.off").write_text("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                        "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n")
        proc, fragments = run_ssk("map", root / "tetra.off", root / "square.svg", "-o", out), ["closed"]
    assert_one_line_error(proc, *fragments)
    assert not out.exists()


def test_map_passes_the_drawing_options_on(files):
    """ssk map --fills hatch: a filled 100 mm square drawn 0.5 m wide is 50 lines 10 mm apart
    on the drawing as placed, joined into one run (49 connectors of 10 mm); --layer picks it."""
    root, _ = files
    svg = root / "filled.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
                   '<rect width="100" height="100" fill="#00ff00"/><circle cx="50" cy="50" r="10" '
                   'stroke="#ff0000" fill="none"/></svg>')
    proc = run_ssk("map", root / "wall.ply", svg, "--width", "0.5", "--fills", "hatch", "--hatch-spacing", "0.01",
                   "--hatch-angle", "0", "--layer", "#00ff00", "-o", root / "hatched.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    poses = A.load(root / "hatched.h5", A.Poses)
    assert poses.layer_color == ["#00ff00"] and len(poses.stroke_layer) == 1
    assert wall_length(poses) == pytest.approx(50 * 0.5 + 49 * 0.01, rel=0.005)
    assert poses.provenance["parameters"]["hatch_spacing"] == 0.01


def test_crop_polygon_on_unwrap_and_map(files, tmp_path):
    """--crop-polygon (inline and as a .csv file) keeps the part of Ω inside it, in Ω's own
    coordinates: the cropped uv's area is shapely's area of the polygon ∩ Ω's outline within a
    strip of one triangle along the cut; a drawing placed there maps, one that leaves it is refused."""
    import shapely

    root, _ = files
    whole = A.load(root / "uv.h5", A.UV)
    outline = shapely.Polygon(whole.uv[__import__("igl").boundary_loop(whole.faces)])
    box = [(-0.5, -0.6), (0.6, -0.6), (0.6, 0.5), (-0.5, 0.5)]
    out = tmp_path / "crop.h5"
    run_ssk("unwrap", root / "wall.ply", "--crop-polygon", ";".join(f"{u},{v}" for u, v in box), "-o", out,
            check=True)
    cropped = A.load(out, A.UV)
    truth = shapely.Polygon(box).intersection(outline)
    assert abs(cropped.area - truth.area) <= shapely.Polygon(box).boundary.length * 0.05
    assert cropped.uv[:, 0].min() >= -0.5 - 0.05 and cropped.uv[:, 0].max() <= 0.6 + 0.05
    polygon_file = tmp_path / "crop.csv"
    polygon_file.write_text("# u,v\n" + "".join(f"{u},{v}\n" for u, v in box))
    poses = tmp_path / "poses.h5"
    run_ssk("map", root / "wall.ply", root / "square.svg", "--crop-polygon", polygon_file, "--center", "0,0",
            "-o", poses, check=True)
    assert len(A.load(poses, A.Poses).surface.faces) == len(cropped.faces)
    proc = run_ssk("map", root / "wall.ply", root / "square.svg", "--crop-polygon", polygon_file, "--center",
                   "0.58,0", "-o", tmp_path / "no.h5")
    assert_one_line_error(proc, "fall outside")
    proc = run_ssk("unwrap", root / "wall.ply", "--crop-polygon", "0,0;1,1", "-o", tmp_path / "no.h5")
    assert_one_line_error(proc, "at least 3")
    proc = run_ssk("unwrap", root / "wall.ply", "--crop-polygon", "50,50;51,50;51,51", "-o", tmp_path / "no.h5")
    assert_one_line_error(proc, "no face of Ω lies inside")
    assert not (tmp_path / "no.h5").exists()
