"""info / render / export on the golden artifacts, and the refusals added around them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.golden.pipeline import GOLDEN


def test_info_json_lists_every_dataset_shape():
    proc = run_ssk("info", GOLDEN / "plan.h5", "--json", check=True)
    summary = json.loads(proc.stdout)
    assert summary["kind"] == "ssk.plan/1"
    plan = A.load(GOLDEN / "plan.h5")
    assert summary["datasets"]["base_pose"] == list(plan.base_pose.shape)
    assert summary["groups"]["poses"]["kind"] == "ssk.poses/1"
    assert summary["provenance"]["inputs"][0]["sha256"]


@pytest.mark.parametrize("artifact,view", [("uv.h5", "area"), ("poses.h5", "uv"), ("plan.h5", "3d"),
                                           ("reach.h5", "3d"), ("run.h5", "force"), ("strokes.h5", None)])
def test_render_views_write_png(artifact, view, tmp_path):
    out = tmp_path / "x.png"
    args = ["render", GOLDEN / artifact, "-o", out] + (["--view", view] if view else [])
    run_ssk(*args, check=True)
    assert out.read_bytes().startswith(b"\x89PNG")


def test_render_refuses_a_view_the_kind_does_not_draw_and_non_png(tmp_path):
    out = tmp_path / "x.png"
    assert_one_line_error(run_ssk("render", GOLDEN / "strokes.h5", "-o", out, "--view", "force"),
                          "does not apply", "paper")
    assert_one_line_error(run_ssk("render", GOLDEN / "strokes.h5", "-o", tmp_path / "x.svg"), ".png")
    assert not list(tmp_path.iterdir())


def test_export_plan_folder_and_refusals(tmp_path):
    out = tmp_path / "export"
    run_ssk("export", GOLDEN / "plan.h5", "-o", out, check=True)
    names = sorted(p.name for p in out.iterdir())
    assert "plan.json" in names and "base_00.csv" in names
    plan = json.loads((out / "plan.json").read_text())
    assert len(plan["bases"]) == len(A.load(GOLDEN / "plan.h5").base_pose)
    assert [p.name for p in tmp_path.iterdir()] == ["export"]  # no temporary folder left
    assert_one_line_error(run_ssk("export", GOLDEN / "strokes.h5", "-o", tmp_path / "s.csv"), "cannot export")


def test_export_plan_as_a_ros2_bag_and_from_a_run(tmp_path):
    """The bag folder as rosbags' reader sees it; --from-run drops the earlier rows and restarts the clock."""
    from rosbags.rosbag2 import Reader

    plan = A.load(GOLDEN / "plan.h5")
    bag = tmp_path / "bag"
    run_ssk("export", GOLDEN / "plan.h5", "--format", "rosbag", "-o", bag, check=True)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "ssk_plan.db3"]
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts["/ssk/arm_trajectory"] == counts["/ssk/base_goal"] == len(np.unique(plan.sequence[:, 0]))
        assert reader.duration * 1e-9 == pytest.approx(plan.estimated_time, rel=1e-6)
    last = len(plan.sequence) - 1
    folder = tmp_path / "resume"
    run_ssk("export", GOLDEN / "plan.h5", "-o", folder, "--from-run", str(last), check=True)
    summary = json.loads((folder / "plan.json").read_text())
    assert summary["first_run"] == last and summary["execution_time"] < plan.estimated_time
    import csv

    with open(folder / f"base_{plan.sequence[last, 0]:02d}.csv") as f:
        rows = list(csv.DictReader(f))
    assert {int(r["run"]) for r in rows} == {last}
    assert_one_line_error(run_ssk("export", GOLDEN / "plan.h5", "-o", tmp_path / "x", "--from-run", str(last + 1)),
                          "--from-run", f"0..{last}")
    assert_one_line_error(run_ssk("export", GOLDEN / "poses.h5", "-o", tmp_path / "p.csv", "--from-run", "0"),
                          "--from-run applies to plans")


def test_cover_refuses_a_reach_map_without_cells(tmp_path):
    reach = A.load(GOLDEN / "reach.h5")
    empty = reach.replace(cells=np.zeros((0, 3)))
    A.save(empty, tmp_path / "empty_reach.h5")
    out = tmp_path / "plan.h5"
    # the slab model needs the map's cells (the 3-D model its reach table)
    assert_one_line_error(run_ssk("cover", GOLDEN / "poses.h5", "--reach", tmp_path / "empty_reach.h5", "-o", out,
                                  "--coverage", "slab"), "no reachable cells", "--z-range")
    assert not out.exists()


def test_simulate_refuses_an_incomplete_plan(tmp_path):
    plan = A.load(GOLDEN / "plan.h5")
    point_base = plan.point_base.copy()
    point_base[:3] = -1
    A.save(plan.replace(point_base=point_base), tmp_path / "partial.h5")
    out = tmp_path / "run.h5"
    assert_one_line_error(run_ssk("simulate", tmp_path / "partial.h5", "-o", out), "incomplete", "3 of")
    assert not out.exists()


def test_canvas_refuses_meaningless_sizes(tmp_path):
    assert_one_line_error(run_ssk("canvas", "plane", "--depth", "0.5", "-o", tmp_path / "w.ply"), "no depth")
    assert_one_line_error(run_ssk("canvas", "wave", "--width", "1e-9", "-o", tmp_path / "w.ply"), "5 cm")
    assert not list(tmp_path.iterdir())


def test_render_view_names_are_case_insensitive():
    from ssk_cli import render as R

    poses = A.load(GOLDEN / "poses.h5")
    upper, lower, default = (R.png_bytes(poses, dpi=30, view=v) for v in ("UV", "uv", None))
    assert upper == lower != default


@pytest.mark.parametrize("command", ["surface", "unwrap"])
def test_inverted_crop_box_is_refused_the_same_everywhere(command, tmp_path):
    out = tmp_path / "x.h5"
    proc = run_ssk(command, GOLDEN / "wall.ply", "--crop", "1,0,-1,1,0,2", "-o", out)
    assert_one_line_error(proc, "min below its max")
    assert not out.exists()
