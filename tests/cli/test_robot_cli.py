"""Issue 22 as a user runs it: a public arm ssk did not write (pybullet_data's xArm 6, six axes,
and Franka Panda, seven) on a cart of our own description, through reach → cover → simulate →
export, with no --robot after `reach` (the map and the plan carry the robot's copy, so the
cell file may even be gone).

Slow (about 1-2 min each on an idle 2-core machine: the 3-D reach table of a new arm and a
simulated drawing), so marked slow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import run_ssk

ROOT = Path(__file__).resolve().parents[2]
CELLS = ROOT / "assets" / "robots" / "cells"


@pytest.mark.slow
@pytest.mark.parametrize("cell,joints", [("xarm6_cart.toml", [f"joint{i}" for i in range(1, 7)]),
                                         ("panda_cart.toml", [f"panda_joint{i}" for i in range(1, 8)])])
def test_public_arm_reach_cover_simulate_export(tmp_path, monkeypatch, cell, joints):
    pytest.importorskip("pybullet_data", reason="the public arm URDFs ship with pybullet (pybullet_data)")
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    mine = tmp_path / cell                       # the user's own copy of the cell file
    mine.write_text((CELLS / cell).read_text())
    for args in (("canvas", "plane", "--width", "1.2", "--height", "1.6", "-o", "wall.ply"),
                 ("pattern", "grid", "--size", "0.12,0.08", "--order", "1", "-o", "grid.svg"),
                 ("map", "wall.ply", "grid.svg", "--width", "0.12", "-o", "poses.h5"),
                 # cells of 10 cm (the default 5 cm ones cost a fifth more of the reach step's CPU): the
                 # 12 x 8 cm drawing is still covered from one base and drawn as below
                 ("reach", "--robot", str(mine), "--z-range", "0.75,1.05", "--resolution", "0.1", "-o", "reach.h5"),
                 # the map carries its robot (issue 22): no --robot after reach, and the cell file is
                 # not read again (#27: deleted here, so a read would fail)
                 ("cover", "poses.h5", "--reach", "reach.h5", "-o", "plan.h5"),
                 ("simulate", "plan.h5", "-o", "run.h5"),
                 ("export", "plan.h5", "--format", "rosbag", "-o", "bag")):
        proc = run_ssk(*args, "-q", cwd=tmp_path)
        assert proc.returncode == 0, f"{args[0]}: {proc.stderr.decode()}"
        if args[0] == "reach":
            mine.unlink()
    reach = A.load(tmp_path / "reach.h5", A.Reach)
    assert reach.robot == str(mine.resolve()) and reach.robot_embedded is not None
    plan = A.load(tmp_path / "plan.h5", A.Plan)
    assert plan.reach.robot == reach.robot and plan.reachable_fraction == 1.0
    assert plan.reach.robot_digest == reach.robot_digest
    run = A.load(tmp_path / "run.h5", A.Run)
    assert run.complete and run.contact_ratio >= 0.99
    assert abs(run.force_mean - 2.5) < 0.3 and run.ink_gap_max <= 0.005
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(tmp_path / "bag") as reader:
        names = [ts.deserialize_cdr(raw, c.msgtype).joint_names for c, _, raw in reader.messages()
                 if c.msgtype == "trajectory_msgs/msg/JointTrajectory"]
    assert names and all(list(n) == joints for n in names)
    # the base circle B is the cart's own footprint, not the built-in robot's
    from ssk_cli.robot import cell as C

    assert reach.base_radius == pytest.approx(C.resolve(CELLS / cell).footprint_radius + reach.safety)
    assert np.isfinite(reach.coverage_radius)
