"""Reliability sweep (the vpype way): every command on normal, empty, degenerate and wrong input.

Normal input → exit 0 and an artifact of the right kind that reads back valid. Empty input,
wrong artifact kinds and out-of-range options → exit 2, one ``ssk: error:`` line, no output file,
and an existing output file keeps its bytes. Degenerate input → a valid artifact or a clear
one-line error, never a traceback. Commands run in-process (typer's CliRunner) on tiny inputs;
the few artifacts every case needs are made once per module.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ssk_cli import artifacts as A
from ssk_cli.cli import app
from tests.conftest import assert_one_line_error

SQUARE_SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
              '<path d="M 10 10 L 90 10 L 90 90 L 10 90 Z" fill="none" stroke="#000000"/></svg>')
PEN = {"units": "mm", "y_down": True,
       "strokes": [[[10 + k, 20 + 0.5 * k, 0.5, 0.01 * k] for k in range(40)],
                   [[30, 60 - k, 0.8, 1 + 0.01 * k] for k in range(30)]]}
WALL = ("--width", "1.0", "--height", "1.6", "--grid", "11x11")  # a 1 × 1.6 m plane, x along the wall, z up


def _svg(body: str, size: float = 10.0) -> str:
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}mm" height="{size}mm" '
            f'viewBox="0 0 {size} {size}">{body}</svg>')


def _ply(vertices, faces=None) -> str:
    head = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}",
            "property float x", "property float y", "property float z"]
    if faces is not None:
        head += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    rows = [" ".join(map(str, v)) for v in vertices] + [f"3 {a} {b} {c}" for a, b, c in (faces or [])]
    return "\n".join(head + ["end_header"] + rows) + "\n"


class Ssk:
    """Run ``ssk ARGS`` in-process; the result looks like a subprocess's (returncode, stderr bytes)."""

    def __init__(self, root: Path):
        self.root = root
        self.runner = CliRunner(env={"SSK_CACHE": str(root / "cache"), "SSK_DEBUG": None})

    def __call__(self, *args) -> subprocess.CompletedProcess:
        argv = [str(a).replace("{d}", str(self.root)) for a in args]
        result = self.runner.invoke(app, argv)
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise AssertionError(f"ssk {' '.join(argv)} escaped the CLI's error handling") from result.exception
        return subprocess.CompletedProcess(argv, result.exit_code, result.stdout_bytes, result.stderr_bytes)

    def make(self, name: str, kind: type, *args) -> A.Artifact:
        """Run a stage writing ``name``; exit 0, one summary line, and a valid artifact of ``kind``."""
        out = self.root / name
        proc = self(*args, "-o", out)
        err = proc.stderr.decode()
        assert proc.returncode == 0, f"ssk {' '.join(map(str, args))}: exit {proc.returncode}\n{err}"
        assert "Traceback" not in err and "ssk: error" not in err
        art = A.load(out)  # validates shapes, dtypes, invariants
        assert type(art) is kind, f"{name} is {art.schema}, expected ssk.{kind.kind}/1"
        return art


@pytest.fixture(scope="module")
def ssk(tmp_path_factory, warm_cache) -> Ssk:
    """The normal pipeline on tiny inputs, every artifact checked, plus the empty/degenerate files."""
    d = tmp_path_factory.mktemp("sweep")
    warm_cache(d / "cache")      # the stock 3-D reach table (built once per test run) for reach and cover
    run = Ssk(d)
    (d / "square.svg").write_text(SQUARE_SVG)
    (d / "pen.json").write_text(json.dumps(PEN))
    files = {
        "empty.svg": "", "empty.h5": "", "empty.xyz": "",
        "nodraw.svg": _svg("<text>hi</text><defs><path d='M 0 0 L 5 5'/></defs>"),
        "empty.json": '{"units": "mm", "strokes": []}',
        "junk.json": '{"units": "mm", "strokes": [[1, 2',
        "empty.ply": _ply([]),
        "empty_faces.ply": _ply([], []),
        "dot.svg": _svg('<path d="M 5 5" stroke="#000"/>'),
        "zero_line.svg": _svg('<line x1="5" y1="5" x2="5" y2="5" stroke="#000"/>'),
        "zero_circle.svg": _svg('<circle cx="5" cy="5" r="0" stroke="#000" fill="none"/>'),
        "one_sample.json": '{"units": "mm", "strokes": [[[1, 1, 0.5, 0]]]}',
        "two_triangles.ply": _ply([(0, 0, 0.5), (1, 0, 0.5), (1, 0, 1.5), (0, 0, 1.5)], [(0, 1, 2), (0, 2, 3)]),
        "flat_faces.ply": _ply([(0, 0, 0), (1, 0, 0), (2, 0, 0)], [(0, 1, 2)]),
        "three_points.xyz": "0 0 0\n1 0 0\n0 0 1\n",
        "wall_size.svg": ('<svg xmlns="http://www.w3.org/2000/svg" width="1000mm" height="1600mm" '
                          'viewBox="0 0 1000 1600"><path d="M 0 0 L 1000 0 L 1000 1600 L 0 1600 Z" '
                          'fill="none" stroke="#000"/></svg>'),
    }
    for name, text in files.items():
        (d / name).write_text(text)
    line = np.c_[np.linspace(0, 1, 60), np.zeros(60), np.linspace(0.5, 1.5, 60)]
    np.savetxt(d / "collinear.xyz", line)
    np.save(d / "empty.npy", np.zeros((0, 3)))

    # the normal pipeline
    assert run("canvas", "plane", *WALL, "-o", d / "wall.ply").returncode == 0
    assert run("canvas", "plane", *WALL, "--points", "900", "--noise", "0.001", "-o", d / "cloud.ply").returncode == 0
    run.make("strokes.h5", A.Strokes, "strokes", d / "square.svg")
    run.make("pen_strokes.h5", A.Strokes, "strokes", d / "pen.json")
    run.make("points.h5", A.Points, "sample", d / "strokes.h5")
    run.make("surface.h5", A.Surface, "surface", d / "wall.ply")
    run.make("cloud_surface.h5", A.Surface, "surface", d / "cloud.ply")
    run.make("uv.h5", A.UV, "unwrap", d / "surface.h5")
    run.make("poses.h5", A.Poses, "place", d / "points.h5", d / "uv.h5")
    run.make("map.h5", A.Poses, "map", d / "wall.ply", d / "pen.json", "--method", "projection")
    run.make("reach.h5", A.Reach, "reach", "--resolution", "0.15", "--z-range", "0.7,0.9")
    run.make("plan.h5", A.Plan, "cover", d / "poses.h5", "--reach", d / "reach.h5")
    run.make("run.h5", A.Run, "simulate", d / "plan.h5")

    # empty artifacts of each kind the stages read
    st, pts, poses = A.load(d / "strokes.h5"), A.load(d / "points.h5"), A.load(d / "poses.h5")
    A.save(st.replace(segments=st.segments[:0], segment_stroke=st.segment_stroke[:0],
                      segment_pressure=st.segment_pressure[:0], stroke_layer=st.stroke_layer[:0]), d / "strokes0.h5")
    A.save(pts.replace(xy=pts.xy[:0], stroke=pts.stroke[:0], pressure=pts.pressure[:0],
                       stroke_layer=pts.stroke_layer[:0]), d / "points0.h5")
    empty_poses = poses.replace(**{k: getattr(poses, k)[:0] for k in
                                   ("position", "normal", "quaternion", "stroke", "xy", "pressure",
                                    "stroke_layer", "uv", "face")})
    A.save(empty_poses, d / "poses0.h5")
    plan = A.load(d / "plan.h5")
    A.save(plan.replace(poses=empty_poses, point_base=plan.point_base[:0], sequence=plan.sequence[:0],
                        run_layer=plan.run_layer[:0], run_travel=None, base_path=None), d / "plan0.h5")
    return run


# ---- normal input ------------------------------------------------------------------------
def test_normal_pipeline_artifacts(ssk):
    """The fixture ran every stage; the artifacts also agree with each other."""
    d = ssk.root
    points, poses, plan, run = (A.load(d / n) for n in ("points.h5", "poses.h5", "plan.h5", "run.h5"))
    assert len(points.xy) == len(poses.position) > 0
    assert np.abs(poses.position[:, 1]).max() < 1e-9  # the plane wall is y = 0
    assert plan.covered_fraction == 1.0 and np.all(plan.point_base >= 0)
    assert len(run.ink) > 0 and 0 < run.contact_ratio <= 1.0
    cloud = A.load(d / "cloud_surface.h5")
    assert np.abs(cloud.vertices[:, 1]).max() < 0.01  # the scan's noise, smoothed
    assert len(A.load(d / "pen_strokes.h5").stroke_layer) == 2


def test_pattern_and_canvas_outputs_feed_the_next_stage(ssk):
    d = ssk.root
    proc = ssk("pattern", "hilbert", "--order", "2", "-o", d / "hilbert.svg")
    assert proc.returncode == 0
    strokes = ssk.make("hilbert.h5", A.Strokes, "strokes", d / "hilbert.svg")
    assert strokes.width == pytest.approx(0.216, rel=1e-6)
    assert ssk("canvas", "column", "--grid", "9x5", "-o", d / "column.ply").returncode == 0
    surface = ssk.make("column.h5", A.Surface, "surface", d / "column.ply")
    assert len(surface.vertices) == 45


def test_info_render_export_on_normal_input(ssk):
    d = ssk.root
    proc = ssk("info", d / "plan.h5", "--json")
    assert proc.returncode == 0
    info = json.loads(proc.stdout)
    assert info["kind"] == "ssk.plan/1"
    assert info["datasets"]["base_pose"] == list(A.load(d / "plan.h5").base_pose.shape)
    for name in ("strokes", "points", "surface", "uv", "poses", "reach", "plan", "run"):
        out = d / f"{name}.png"
        assert ssk("render", d / f"{name}.h5", "-o", out).returncode == 0, name
        assert out.read_bytes().startswith(b"\x89PNG")
    assert ssk("export", d / "poses.h5", "-o", d / "poses.csv").returncode == 0
    rows = (d / "poses.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + len(A.load(d / "poses.h5").position)
    assert ssk("export", d / "plan.h5", "-o", d / "plan_out").returncode == 0
    assert any((d / "plan_out").iterdir())
    assert ssk("export", d / "run.h5", "-o", d / "ink.ply").returncode == 0
    assert (d / "ink.ply").read_bytes().startswith(b"ply")


# ---- failing input: exit 2, one line, no output, an existing output untouched ----------------
EMPTY = [
    ("strokes", ["{d}/empty.svg"], ["empty"]),
    ("strokes", ["{d}/nodraw.svg", "--text", "skip"], ["no drawable"]),
    ("strokes", ["{d}/empty.json"], ["no strokes"]),
    ("strokes", ["{d}/junk.json"], ["json"]),
    ("sample", ["{d}/empty.h5"], ["empty"]),
    ("sample", ["{d}/strokes0.h5"], ["no segments"]),
    ("surface", ["{d}/empty.ply"], ["no triangles and no points"]),
    ("surface", ["{d}/empty_faces.ply"], []),
    ("surface", ["{d}/empty.xyz"], ["empty"]),
    ("surface", ["{d}/empty.npy"], []),
    ("unwrap", ["{d}/empty.ply"], []),
    ("unwrap", ["{d}/empty.h5"], ["empty"]),
    ("place", ["{d}/points0.h5", "{d}/uv.h5"], ["no points"]),
    ("place", ["{d}/empty.h5", "{d}/uv.h5"], ["empty"]),
    ("map", ["{d}/wall.ply", "{d}/empty.svg"], ["empty"]),
    ("map", ["{d}/wall.ply", "{d}/empty.json"], ["no strokes"]),
    ("map", ["{d}/empty.ply", "{d}/square.svg"], []),
    ("cover", ["{d}/poses0.h5", "--reach", "{d}/reach.h5"], ["no poses"]),
    ("cover", ["{d}/empty.h5", "--reach", "{d}/reach.h5"], ["empty"]),
    ("simulate", ["{d}/empty.h5"], ["empty"]),
    ("simulate", ["{d}/plan0.h5"], []),
    ("render", ["{d}/empty.h5"], ["empty"]),
    ("export", ["{d}/empty.h5"], ["empty"]),
]
WRONG_KIND = [
    ("sample", ["{d}/points.h5"], ["ssk.strokes/1"]),
    ("unwrap", ["{d}/points.h5"], ["ssk.surface/1"]),
    ("place", ["{d}/uv.h5", "{d}/uv.h5"], ["ssk.points/1"]),
    ("place", ["{d}/points.h5", "{d}/surface.h5"], ["ssk.uv/1"]),
    ("map", ["{d}/points.h5", "{d}/square.svg"], ["ssk.surface/1"]),
    ("cover", ["{d}/uv.h5", "--reach", "{d}/reach.h5"], ["ssk.poses/1"]),
    ("cover", ["{d}/poses.h5", "--reach", "{d}/poses.h5"], ["ssk.reach/1"]),
    ("simulate", ["{d}/poses.h5"], ["ssk.plan/1"]),
    ("simulate", ["{d}/plan.h5", "--true-surface", "{d}/poses.h5"], ["ssk.surface/1"]),
    ("simulate", ["{d}/plan.h5", "--true-surface", "{d}/square.svg"], ["mesh", "point cloud"]),
    ("export", ["{d}/strokes.h5"], ["poses", "plan", "run"]),
    ("strokes", ["{d}/strokes.h5"], ["svg", "json"]),
    ("surface", ["{d}/square.svg"], ["mesh", "point cloud"]),
]
OUT_OF_RANGE = [
    ("strokes", ["{d}/square.svg", "--width", "-1"], ["--width"]),
    ("strokes", ["{d}/square.svg", "--height", "0"], ["--height"]),
    ("strokes", ["{d}/square.svg", "--fills", "paint"], ["--fills"]),
    ("sample", ["{d}/strokes.h5", "--tolerance", "-1e-4"], ["--tolerance"]),
    ("sample", ["{d}/strokes.h5", "--tolerance", "0"], ["--tolerance"]),
    ("sample", ["{d}/strokes.h5", "--max-spacing", "0"], ["--max-spacing"]),
    ("surface", ["{d}/wall.ply", "--voxel", "-0.01"], ["--voxel"]),
    ("surface", ["{d}/wall.ply", "--max-edge", "0"], ["--max-edge"]),
    ("surface", ["{d}/wall.ply", "--crop", "1,2,3"], ["--crop"]),
    ("surface", ["{d}/wall.ply", "--crop", "a,b,c,d,e,f"], ["--crop"]),
    ("surface", ["{d}/wall.ply", "--crop", "1,0,0,1,0,1"], ["--crop"]),
    ("surface", ["{d}/wall.ply", "--viewpoint", "0,-1"], ["--viewpoint"]),
    ("surface", ["{d}/wall.ply", "--outlier-std", "-1"], ["--outlier-std"]),
    ("unwrap", ["{d}/surface.h5", "--method", "conformal"], ["method"]),
    ("unwrap", ["{d}/wall.ply", "--crop", "1,2"], ["--crop"]),
    ("unwrap", ["{d}/wall.ply", "--crop", "5,6,5,6,5,6"], ["--crop"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--chord-tol", "-1"], ["--chord-tol"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--chord-tol", "0"], ["--chord-tol"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--fit", "--margin", "-0.1"], ["--margin"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--width", "0"], ["--width"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--outside", "wrap"], ["--outside"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--rotate", "nan"], ["--rotate"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--center", "1"], ["--center"]),
    ("place", ["{d}/points.h5", "{d}/uv.h5", "--width", "5"], ["outside"]),
    ("map", ["{d}/wall.ply", "{d}/square.svg", "--max-spacing", "-1"], ["--max-spacing"]),
    ("map", ["{d}/wall.ply", "{d}/square.svg", "--method", "foo"], ["method"]),
    ("map", ["{d}/wall.ply", "{d}/wall_size.svg", "--rotate", "90"], ["outside"]),
    ("reach", ["--resolution", "0"], ["--resolution"]),
    ("reach", ["--resolution", "-0.05"], ["--resolution"]),
    ("reach", ["--z-range", "2,1"], ["--z-range"]),
    ("reach", ["--z-range", "1"], ["--z-range"]),
    ("reach", ["--cone", "90"], ["--cone"]),
    ("reach", ["--safety", "-1"], ["--safety"]),
    ("reach", ["--pen-length", "-1", "--resolution", "0.15", "--z-range", "0.7,0.9"], ["pen length"]),
    ("cover", ["{d}/poses.h5", "--reach", "{d}/reach.h5", "--solver", "foo"], ["--solver"]),
    ("cover", ["{d}/poses.h5", "--reach", "{d}/reach.h5", "--universe", "wall"], ["--universe"]),
    ("cover", ["{d}/poses.h5", "--reach", "{d}/reach.h5", "--candidates", "0"], ["--candidates"]),
    ("cover", ["{d}/poses.h5", "--reach", "{d}/reach.h5", "--time-limit", "-1"], ["--time-limit"]),
    ("simulate", ["{d}/plan.h5", "--force", "-1"], ["--force"]),
    ("simulate", ["{d}/plan.h5", "--rate", "10"], ["--rate"]),
    ("simulate", ["{d}/plan.h5", "--speed", "0"], ["--speed"]),
    ("simulate", ["{d}/plan.h5", "--perturb", "-0.01"], ["--perturb"]),
    ("simulate", ["{d}/plan.h5", "--controller", "foo"], ["--controller"]),
    ("canvas", ["dome"], ["canvas"]),
    ("canvas", ["plane", "--width", "-1"], ["--width"]),
    ("canvas", ["plane", "--grid", "1x1"], ["--grid"]),
    ("canvas", ["plane", "--grid", "axb"], ["--grid"]),
    ("canvas", ["column", "--depth", "-1"], ["--depth"]),
    ("canvas", ["plane", "--noise", "-1"], ["--noise"]),
    ("pattern", ["spiral"], ["pattern"]),
    ("pattern", ["grid", "--order", "0"], ["--order"]),
    ("pattern", ["hilbert", "--order", "30"], ["--order"]),
    ("pattern", ["grid", "--size", "0,0"], ["size"]),
    ("pattern", ["grid", "--size", "1"], ["--size"]),
    ("render", ["{d}/strokes.h5", "--dpi", "0"], ["--dpi"]),
    ("export", ["{d}/poses.h5", "--format", "foo"], ["foo"]),
]
OUTPUT_SUFFIX = {"canvas": ".ply", "pattern": ".svg", "render": ".png", "export": ".csv"}


def _case_id(case) -> str:
    command, args, _ = case
    return "-".join([command] + [Path(a).name for a in args])[:60]


@pytest.mark.parametrize("case", EMPTY + WRONG_KIND + OUT_OF_RANGE, ids=_case_id)
def test_failing_input_is_one_line_and_writes_nothing(ssk, case):
    command, args, fragments = case
    out = ssk.root / f"out_{abs(hash(_case_id(case)))}{OUTPUT_SUFFIX.get(command, '.h5')}"
    assert_one_line_error(ssk(command, *args, "-o", out), *fragments)
    assert not out.exists()
    assert not list(ssk.root.glob(f".{out.name}.*")), "a temporary file was left"
    out.write_bytes(b"keep me")  # an existing output survives the failure byte for byte
    assert_one_line_error(ssk(command, *args, "-o", out), *fragments)
    assert out.read_bytes() == b"keep me"


def test_info_refuses_empty_and_non_artifacts(ssk):
    assert_one_line_error(ssk("info", "{d}/empty.h5"), "empty")
    assert_one_line_error(ssk("info", "{d}/square.svg"), "not an hdf5")
    assert_one_line_error(ssk("info", "{d}/missing.h5"), "missing.h5")


# ---- degenerate input: a valid artifact or a clear error ---------------------------------------
def valid_or_clear_error(ssk, name, kind, *args):
    """Exit 0 with a valid ``kind`` artifact, or exit 2 with one error line and no file."""
    out = ssk.root / name
    proc = ssk(*args, "-o", out)
    err = proc.stderr.decode()
    assert "Traceback" not in err and proc.returncode in (0, 2), err
    if proc.returncode == 2:
        assert_one_line_error(proc)
        assert not out.exists()
        return None
    art = A.load(out)
    assert type(art) is kind
    return art


@pytest.mark.parametrize("drawing", ["dot.svg", "zero_line.svg", "zero_circle.svg", "one_sample.json"])
def test_degenerate_drawings(ssk, drawing):
    strokes = valid_or_clear_error(ssk, f"{drawing}.h5", A.Strokes, "strokes", f"{{d}}/{drawing}")
    if strokes is None:
        return
    points = valid_or_clear_error(ssk, f"{drawing}.points.h5", A.Points, "sample", f"{{d}}/{drawing}.h5")
    if points is not None:
        poses = valid_or_clear_error(ssk, f"{drawing}.poses.h5", A.Poses, "place", f"{{d}}/{drawing}.points.h5",
                                     "{d}/uv.h5")
        if poses is not None:
            assert len(poses.position) == len(points.xy)


def test_one_sample_recording_gives_a_one_pose_plan_that_simulates(ssk):
    """A drawing of one dot: one pose, one base pose; the simulation runs (ink or not)."""
    poses = valid_or_clear_error(ssk, "dot_poses.h5", A.Poses, "map", "{d}/wall.ply", "{d}/one_sample.json")
    assert poses is not None and len(poses.position) == 1
    plan = valid_or_clear_error(ssk, "dot_plan.h5", A.Plan, "cover", "{d}/dot_poses.h5", "--reach", "{d}/reach.h5",
                                "--universe", "drawing")
    assert plan is not None and len(plan.base_pose) == 1 and plan.point_base.tolist() == [0]
    valid_or_clear_error(ssk, "dot_run.h5", A.Run, "simulate", "{d}/dot_plan.h5")


def test_two_triangle_wall(ssk):
    surface = valid_or_clear_error(ssk, "two.h5", A.Surface, "surface", "{d}/two_triangles.ply")
    assert surface is not None and surface.area == pytest.approx(1.0)
    uv = valid_or_clear_error(ssk, "two_uv.h5", A.UV, "unwrap", "{d}/two.h5")
    assert uv is not None and uv.conformal_p95 == pytest.approx(1.0)
    poses = valid_or_clear_error(ssk, "two_poses.h5", A.Poses, "map", "{d}/two_triangles.ply", "{d}/square.svg")
    assert poses is not None and np.abs(poses.position[:, 1]).max() < 1e-9


@pytest.mark.parametrize("scan", ["collinear.xyz", "three_points.xyz", "flat_faces.ply"])
def test_degenerate_scans(ssk, scan):
    surface = valid_or_clear_error(ssk, f"{scan}.h5", A.Surface, "surface", f"{{d}}/{scan}")
    if scan != "three_points.xyz":
        assert surface is None  # a line or zero-area faces hold no surface
    elif surface is not None:
        assert len(surface.faces) == 1 and surface.area == pytest.approx(0.5)


def test_drawing_exactly_the_size_of_the_wall(ssk):
    d = ssk.root
    ssk.make("wall_size.h5", A.Strokes, "strokes", d / "wall_size.svg")
    ssk.make("wall_size.points.h5", A.Points, "sample", d / "wall_size.h5")
    wall = A.load(d / "surface.h5").vertices
    for extra in ([], ["--fit"]):
        poses = valid_or_clear_error(ssk, "wall_size.poses.h5", A.Poses, "place", d / "wall_size.points.h5",
                                     d / "uv.h5", *extra)
        if poses is not None:  # the frame runs along the wall's edge
            extent = np.r_[poses.position.min(axis=0), poses.position.max(axis=0)][[0, 2, 3, 5]]
            wall_extent = np.r_[wall.min(axis=0), wall.max(axis=0)][[0, 2, 3, 5]]
            assert np.allclose(extent, wall_extent, atol=1e-6)
            assert np.abs(poses.position[:, 1]).max() < 1e-9


def test_degenerate_options(ssk):
    d = ssk.root
    valid_or_clear_error(ssk, "coarse.h5", A.Points, "sample", d / "strokes.h5", "--tolerance", "10",
                         "--max-spacing", "10")
    valid_or_clear_error(ssk, "thin_reach.h5", A.Reach, "reach", "--resolution", "0.15", "--z-range", "0.8,0.8")
    valid_or_clear_error(ssk, "tiny_canvas.h5", A.Surface, "surface", d / "two_triangles.ply", "--crop",
                         "-1,2,-1,1,0.5,0.6")
    proc = ssk("canvas", "plane", "--grid", "2x2", "-o", d / "grid2.ply")
    assert proc.returncode == 0
    surface = ssk.make("grid2.h5", A.Surface, "surface", d / "grid2.ply")
    assert len(surface.faces) == 2
    assert ssk("pattern", "grid", "--order", "1", "-o", d / "grid1.svg").returncode == 0
    ssk.make("grid1.h5", A.Strokes, "strokes", d / "grid1.svg")
    for name, _kind in (("poses0.h5", "poses"), ("plan0.h5", "plan")):  # empty but valid artifacts
        proc = ssk("render", d / name, "-o", d / f"{name}.png")
        assert proc.returncode in (0, 2) and "Traceback" not in proc.stderr.decode()
        if proc.returncode == 2:
            assert_one_line_error(proc)


# ---- real pipes (subprocesses): empty stdin, a failing first stage of a pipe ------------------
def test_empty_stdin_and_a_failing_pipe(ssk):
    from tests.conftest import run_ssk

    d = ssk.root
    for command in ("strokes", "sample"):
        out = d / f"stdin_{command}.h5"
        assert_one_line_error(run_ssk(command, "-", "-o", out, input=b""), "stdin is empty")
        assert not out.exists()
    first = run_ssk("strokes", d / "nodraw.svg", "--text", "skip")  # stdout is a pipe: the artifact would go there
    assert_one_line_error(first, "no drawable")
    assert first.stdout == b""
    out = d / "piped.h5"
    assert_one_line_error(run_ssk("sample", "-", "-o", out, input=first.stdout), "stdin is empty")
    assert not out.exists()
