"""``ssk simulate`` end to end, its bad inputs, and rendering/exporting its run."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.sim import experiments as E
from tests.conftest import assert_one_line_error, run_ssk

LINE = [((0.0, 0.013), (0.03, 0.013))]


def _plan(base_pose=(0.0, -0.75, np.pi / 2), lines=LINE):
    wall = E.grid_surface(1.0, 1.0, cells=10)
    return E.single_base_plan(E.poses_on(wall, E.line_strokes(lines)), base_pose=base_pose)


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sim") / "plan.h5"
    A.save(_plan(), path)
    return path


@pytest.fixture(scope="module")
def run_file(plan_file):
    out = plan_file.parent / "run.h5"
    proc = run_ssk("simulate", plan_file, "-o", out, "--perturb", "0.02", "--seed", "3")
    assert proc.returncode == 0, proc.stderr.decode()
    return out, proc


def test_simulate_writes_a_complete_run(run_file):
    out, proc = run_file
    run = A.load(out, A.Run)
    assert run.contact_ratio > 0.95 and run.surface_deviation == pytest.approx(0.02, rel=1e-6)
    assert len(run.ink) > 20 and run.plan is not None and run.true_vertices is not None
    assert run.provenance["seed"] == 3 and run.provenance["parameters"]["perturb"] == 0.02
    err = proc.stderr.decode()
    assert "contact" in err and "real time" in err and "Traceback" not in err


def test_render_and_export_the_run(run_file, tmp_path):
    out, _ = run_file
    for view in ("3d", "uv", "force"):
        png = tmp_path / f"{view}.png"
        proc = run_ssk("render", out, "-o", png, "--view", view)
        assert proc.returncode == 0, proc.stderr.decode()
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ply = tmp_path / "ink.ply"
    proc = run_ssk("export", out, "-o", ply)
    assert proc.returncode == 0, proc.stderr.decode()
    text = ply.read_text()
    assert f"element vertex {len(A.load(out).ink)}" in text


def test_unreachable_plan_is_refused(tmp_path):
    plan = tmp_path / "far.h5"
    A.save(_plan(base_pose=(0.0, -2.5, np.pi / 2)), plan)
    out = tmp_path / "run.h5"
    proc = run_ssk("simulate", plan, "-o", out)
    assert_one_line_error(proc, "cannot reach", "base pose 0")
    assert not out.exists()


def test_empty_plan_is_refused(tmp_path):
    full = _plan()
    empty = full.replace(base_pose=np.zeros((0, 3)), sequence=np.zeros((0, 4), np.int64), run_layer=None,
                         point_base=np.full(len(full.point_base), -1))
    plan = tmp_path / "empty.h5"
    A.save(empty, plan)
    out = tmp_path / "run.h5"
    assert_one_line_error(run_ssk("simulate", plan, "-o", out), "no pen-down runs")
    assert not out.exists()


@pytest.mark.parametrize("args, fragment", [
    (("--perturb", "-0.01"), "--perturb"),
    (("--controller", "magic"), "--controller"),
    (("--speed", "0"), "--speed"),
    (("--force", "-1"), "--force"),
    (("--rate", "240"), "--rate"),
])
def test_bad_options_are_refused(plan_file, tmp_path, args, fragment):
    out = tmp_path / "run.h5"
    assert_one_line_error(run_ssk("simulate", plan_file, "-o", out, *args), fragment)
    assert not out.exists()


def test_wrong_artifact_kind_and_missing_file(plan_file, tmp_path):
    poses = tmp_path / "poses.h5"
    A.save(A.load(plan_file).poses, poses)
    out = tmp_path / "run.h5"
    assert_one_line_error(run_ssk("simulate", poses, "-o", out), "ssk.plan/1")
    assert_one_line_error(run_ssk("simulate", tmp_path / "nope.h5", "-o", out), "no such file")
    assert not out.exists()


def test_true_surface_mesh_nearer_than_the_model(plan_file, tmp_path):
    """A scanned wall 1.5 cm nearer than the model: still drawn, pressed harder by k_z * 1.5 cm."""
    import trimesh

    from ssk_cli.sim import perturb as PT

    model = A.load(plan_file).poses.surface
    nearer = PT.displace(model, np.full(len(model.vertices), 0.015))
    mesh = tmp_path / "scan.ply"
    mesh.write_bytes(trimesh.Trimesh(nearer.vertices, nearer.faces, process=False).export(file_type="ply"))
    out = tmp_path / "run.h5"
    # Eq. 7 alone: Hooke's law, k_z * (gamma_z + 1.5 cm)
    proc = run_ssk("simulate", plan_file, "-o", out, "--true-surface", mesh, "--no-force-feedback")
    assert proc.returncode == 0, proc.stderr.decode()
    run = A.load(out, A.Run)
    assert run.surface_deviation == pytest.approx(0.015, abs=1e-6)
    assert run.contact_ratio > 0.95
    assert run.force_mean == pytest.approx(2.5 / 0.08 * (0.08 + 0.015), abs=0.4)
    assert np.abs(run.ink[:, 1] + 0.015).max() < 1e-3          # the ink is on the nearer wall
    # with force tracking (the default) the force stays at its target on the nearer wall
    tracked = tmp_path / "tracked.h5"
    run_ssk("simulate", plan_file, "-o", tracked, "--true-surface", mesh, check=True)
    run = A.load(tracked, A.Run)
    assert run.force_feedback and run.contact_ratio > 0.95
    assert run.force_mean == pytest.approx(2.5, abs=0.15)
    assert np.abs(run.ink[:, 1] + 0.015).max() < 1e-3


def test_seam_summary_says_when_a_seam_could_not_be_measured():
    """A seam whose halves are not both inked near the split has no misalignment (NaN): the
    summary says so instead of printing 'nan mm'."""
    from types import SimpleNamespace

    import numpy as np

    from ssk_cli.cli.sim import _seam_summary

    def run(errors):
        e = np.asarray(errors, float)
        worst = float(np.nanmax(e)) if np.isfinite(e).any() else float("nan")
        return SimpleNamespace(seam_errors=e, seam_error_max=worst, localized=False, localize_time_max=0.0)

    assert _seam_summary(run([0.0002, 0.0004])) == ", seam error 0.40 mm (2 seams)"
    assert _seam_summary(run([np.nan, 0.0003])) == ", seam error 0.30 mm (2 seams, 1 not inked near the split)"
    text = _seam_summary(run([np.nan, np.nan]))
    assert "not measured" in text and "nan" not in text
