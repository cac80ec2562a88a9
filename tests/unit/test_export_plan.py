"""Exports: poses as CSV/JSON, and a plan as per-base trajectories in the base frame."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from ssk_cli.errors import UsageError
from ssk_cli.plan.motion import Motion
from ssk_cli.plan.cover import plan_cover
from ssk_cli.plan.export_plan import export_plan, export_poses
from tests.unit.test_cover import grid_drawing, make_poses, make_reach, make_wall


@pytest.fixture(scope="module")
def plan():
    poses = make_poses(make_wall("wave"), grid_drawing(cols=6, rows=2))
    return plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=2)[0]


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of unit quaternions (x, y, z, w), written out by hand."""
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def test_poses_csv_and_json_round_trip(plan):
    poses = plan.poses
    files = export_poses(poses, "csv")
    rows = list(csv.reader(io.StringIO(files[""].decode())))
    assert rows[0] == ["x", "y", "z", "qx", "qy", "qz", "qw", "stroke"]
    table = np.array(rows[1:], dtype=float)
    assert np.abs(table[:, :3] - poses.position).max() < 1e-6
    assert np.abs(table[:, 3:7] - poses.quaternion).max() < 1e-6
    assert np.array_equal(table[:, 7].astype(int), poses.stroke)
    data = json.loads(export_poses(poses, "json")[""])
    assert np.abs(np.array(data["rows"])[:, :3] - poses.position).max() < 1e-6
    with pytest.raises(UsageError, match="csv or .json"):
        export_poses(poses, "ply")


def test_plan_files_transform_back_to_the_world_poses(plan):
    poses = plan.poses
    files = export_plan(plan, "dir")
    summary = json.loads(files["plan.json"])
    assert len(summary["bases"]) == len(plan.base_pose)
    drawn = []
    for entry in summary["bases"]:
        j = entry["index"]
        x, y, yaw = entry["x"], entry["y"], entry["yaw"]
        assert np.allclose([x, y, yaw], plan.base_pose[j])
        rows = list(csv.reader(io.StringIO(files[f"base_{j:02d}.csv"].decode())))
        assert rows[0] == ["x", "y", "z", "qx", "qy", "qz", "qw", "time", "pen", "point", "run", "layer", "color"]
        assert {r[-1] for r in rows[1:]} == {"#000000"}
        t = np.array([r[:-1] for r in rows[1:]], dtype=float)
        js = np.array([r[:-1] for r in json.loads(files[f"base_{j:02d}.json"])["rows"]], dtype=float)
        assert np.abs(js - t).max() < 2e-6
        c, s = math.cos(yaw), math.sin(yaw)
        turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        world = t[:, :3] @ turn.T + np.array([x, y, 0.0])
        point = t[:, 9].astype(int)
        down = t[:, 8] == 1
        assert np.abs(world[down] - poses.position[point[down]]).max() < 2e-6
        rot = turn @ quat_to_matrix(t[:, 3:7])
        want = quat_to_matrix(poses.quaternion[point])
        assert np.abs(rot - want).max() < 1e-5
        # approach / retract points hover the plan's pen lift off the wall along the normal
        up = ~down
        offset = world[up] - poses.position[point[up]]
        assert np.allclose(offset, plan.pen_lift * poses.normal[point[up]], atol=2e-6)
        assert summary["pen_lift"] == plan.pen_lift
        # each run is framed: pen up, pen down..., pen up; time rises, at the drawing speed pen-down
        # between the speed's ramps from and to rest (draw_ramp s each, v draw_ramp / 2 m of path)
        v, ramp = plan.draw_speed, Motion(draw_speed=plan.draw_speed).ramp_time
        for r in np.unique(t[:, 10]):
            mine = t[t[:, 10] == r]
            pen = mine[:, 8]
            assert pen[0] == 0 and pen[-1] == 0 and np.all(pen[1:-1] == 1)
            assert np.all(np.diff(mine[:, 7]) > 0)
            step = np.linalg.norm(np.diff(mine[1:-1, :3], axis=0), axis=1)
            arc = np.r_[0.0, np.cumsum(step)]
            middle = (arc[:-1] >= v * ramp / 2) & (arc[1:] <= arc[-1] - v * ramp / 2)
            assert np.allclose(np.diff(mine[1:-1, 7])[middle], step[middle] / v, atol=1e-4)  # µm, µs in the CSV
            # each ramp costs ramp / 2 s; a run too short for both peaks lower and takes 2 ramps
            assert mine[-2, 7] - mine[1, 7] == pytest.approx(max(arc[-1] / v + ramp, 2 * ramp), abs=1e-4)
        drawn.append(point[down])
    assert np.array_equal(np.unique(np.concatenate(drawn)), np.arange(len(poses.position)))


def test_plan_formats(plan):
    assert all(name.endswith((".csv", "plan.json")) for name in export_plan(plan, "csv"))
    assert all(name.endswith(".json") for name in export_plan(plan, "json"))
    with pytest.raises(UsageError, match="not supported"):
        export_plan(plan, "ply")
