"""`ssk export --format joints`: a plan's (or run's plan's) joint trajectory as CSV in the robot's
joint names, read back with the csv module and checked against the plan's poses through
pybullet's own forward kinematics of the URDF (an independent judge of the joint values)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, pen_states, run_ssk
from tests.golden.pipeline import GOLDEN


def _read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


@pytest.mark.parametrize("artifact", ["plan.h5", "run.h5"])
def test_joint_csv_draws_every_pose_of_the_plan(tmp_path, artifact):
    from ssk_cli.robot import model as M

    run_ssk("export", GOLDEN / artifact, "--format", "joints", "-o", tmp_path / "joints.csv", "-q", check=True)
    header, table = _read(tmp_path / "joints.csv")
    plan = A.load(GOLDEN / "plan.h5", A.Plan)
    assert header == ["time", "base_x", "base_y", "base_yaw", *M.ARM_JOINTS]
    assert table.shape[1] == len(header) and len(table) > len(plan.poses.position) // 2
    from ssk_cli.plan.motion import Motion

    final_tuck = Motion().joint_min_time + Motion().settle_time      # the bag's last tuck, after the plan's time
    assert np.all(np.diff(table[:, 0]) > 0) and table[-1, 0] == pytest.approx(plan.estimated_time + final_tuck, abs=1e-3)
    # the base joints hold a visit's pose of the plan
    assert {tuple(np.round(r, 6)) for r in table[:, 1:4]} <= {tuple(np.round(b, 6)) for b in plan.base_pose}
    tips = pen_states(header, table, M.urdf_text(), tmp_path)[0]
    drawn = np.unique(np.concatenate([plan.run_points(r) for r in range(len(plan.sequence))]))
    gap = np.linalg.norm(plan.poses.position[drawn][:, None] - tips[None], axis=2).min(axis=1)
    assert gap.max() < 1e-3          # every pose drawn is a waypoint of the trajectory, within IK tolerance


def test_joint_csv_of_poses_is_one_line(tmp_path):
    proc = run_ssk("export", GOLDEN / "poses.h5", "--format", "joints", "-o", tmp_path / "j.csv")
    assert_one_line_error(proc, "joints", "plan or a run")
