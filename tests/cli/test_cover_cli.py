"""``ssk cover`` through the command line (subprocess), plus render/export of its plan."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.unit.test_cover import grid_drawing, make_poses, make_reach, make_wall, polyline


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cover")
    poses = make_poses(make_wall("wave", length=3.0), grid_drawing(u1=2.8, cols=5, rows=2))
    A.save(poses, folder / "poses.h5")
    A.save(make_reach(), folder / "reach.h5")
    high = make_poses(make_wall("plane", height=2.5), [polyline([(0.5, 1.7), (0.9, 1.9)])])
    A.save(high, folder / "high.h5")
    return folder


@pytest.fixture(scope="module")
def plan_file(inputs):
    out = inputs / "plan.h5"
    proc = run_ssk("cover", inputs / "poses.h5", "--reach", inputs / "reach.h5", "-o", out, "--no-ik",
                   "--seed", "4", "--coverage", "slab")
    assert proc.returncode == 0, proc.stderr.decode()
    return out, proc


def test_cover_writes_a_complete_plan(plan_file, inputs):
    out, proc = plan_file
    plan = A.load(out, A.Plan)
    assert plan.seed == 4 and plan.solver == "greedy" and plan.universe == "surface"
    assert np.all(plan.point_base >= 0) and plan.covered_fraction == 1.0
    err = proc.stderr.decode()
    assert "base pose" in err and "pen-up" in err and "IK not checked" in err
    assert plan.provenance["seed"] == 4
    # the margin for model error and the pen-up hop that clears it (the defaults)
    assert plan.model_error == 0.05 and plan.pen_lift == pytest.approx(0.07) and plan.draw_speed == 0.05
    assert plan.estimated_time > plan.pen_down_length / 0.05
    assert "margin ±0.050 m, pen lift 0.070 m" in err


def test_ilp_to_stdout_is_a_clean_artifact(inputs):
    proc = run_ssk("cover", inputs / "poses.h5", "--reach", inputs / "reach.h5", "--no-ik", "--solver", "ilp",
                   "--time-limit", "10", "--candidates", "500", "-o", "-")
    assert proc.returncode == 0, proc.stderr.decode()
    plan = A.from_bytes(proc.stdout)  # nothing but the HDF5 file on stdout (no solver banner)
    assert plan.kind == "plan" and plan.solver == "ilp"
    assert "cover" in proc.stderr.decode() and "(ilp" in proc.stderr.decode()


def test_a_drawing_above_the_reach_fails_with_the_reachable_heights(inputs, tmp_path):
    out = tmp_path / "p.h5"
    proc = run_ssk("cover", inputs / "high.h5", "--reach", inputs / "reach.h5", "-o", out, "--no-ik",
                   "--coverage", "slab")
    assert_one_line_error(proc, "1.700..1.900 m", "0.300..1.600 m", "--z-range")
    assert not out.exists()


@pytest.mark.parametrize("args,fragment", [
    (["--solver", "lp"], "greedy or ilp"),
    (["--universe", "moon"], "surface or drawing"),
    (["--candidates", "0"], "--candidates"),
    (["--model-error", "-0.01"], "--model-error"),
    (["--model-error", "0.05", "--pen-lift", "0.03"], "--pen-lift 0.03 m is below --model-error"),
    (["--speed", "0"], "--speed"),
])
def test_bad_options(inputs, tmp_path, args, fragment):
    out = tmp_path / "p.h5"
    proc = run_ssk("cover", inputs / "poses.h5", "--reach", inputs / "reach.h5", "-o", out, "--no-ik", *args)
    assert_one_line_error(proc, fragment)
    assert not out.exists()


def test_wrong_kind_and_empty_inputs(inputs, tmp_path):
    out = tmp_path / "p.h5"
    proc = run_ssk("cover", inputs / "reach.h5", "--reach", inputs / "reach.h5", "-o", out)
    assert_one_line_error(proc, "ssk.reach/1", "ssk.poses/1")
    proc = run_ssk("cover", inputs / "poses.h5", "--reach", inputs / "poses.h5", "-o", out)
    assert_one_line_error(proc, "ssk.poses/1", "ssk.reach/1")
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    proc = run_ssk("cover", empty, "--reach", inputs / "reach.h5", "-o", out)
    assert_one_line_error(proc, "empty")
    assert not out.exists()


def test_render_and_export_the_plan(plan_file, tmp_path):
    out, _ = plan_file
    png = tmp_path / "plan.png"
    proc = run_ssk("render", out, "-o", png)
    assert proc.returncode == 0, proc.stderr.decode()
    assert png.read_bytes().startswith(b"\x89PNG")
    folder = tmp_path / "cell"
    proc = run_ssk("export", out, "-o", folder)
    assert proc.returncode == 0, proc.stderr.decode()
    summary = json.loads((folder / "plan.json").read_text())
    plan = A.load(out, A.Plan)
    assert len(summary["bases"]) == len(plan.base_pose)
    assert (folder / "base_00.csv").exists() and (folder / "base_00.json").exists()
