"""Issue 22: the public arms' simulated pen force stays near its target, touchdown and pen-up
moves included (`ssk simulate`'s force_max), as a user runs it.

A 4 cm horizontal line on a plane wall, drawn by the Panda and the xArm 6 cells from one base
pose 0.52 m before the wall, facing it (where `ssk cover` puts these carts: 0.49-0.53 m on a
plane). The plan is made here (not by `cover`, whose reach map of a new arm takes a minute) with
the reach map naming the cell, so `simulate --robot CELL` loads the arm as after `cover`.

The bounds: force_max <= FORCE_BOUND x the 2.5 N target, and the pen-down steps' force <=
STROKE_BOUND x. On a plane the force tracking holds the force within a few tenths of a newton of
its target while drawing, and each run's speed ramps from and to rest, so its ends stay there
too (before the ramp the runs' ends stepped the target's velocity: 3.07 N at the Panda's stroke
start here, 3.35 N at an xArm lift on the bench's grid); what remains of force_max is the
touchdown (the Panda's 4.28 N here). Before the cells
had a tuck posture, the first move out of the tuck (their rest posture, reaching past the wall)
dragged the pen through the wall: 9-27 N.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import run_ssk

ROOT = Path(__file__).resolve().parents[2]
CELLS = ROOT / "assets" / "robots" / "cells"
FORCE_BOUND = 2.0          # x the target force, at any step (the Panda's touchdown here: 4.28 N)
STROKE_BOUND = 1.2         # x the target force, at the pen-down steps


def _line_plan(cell: Path, height: float) -> A.Plan:
    """A 4 cm line at ``height`` m on a 1 x 1 m plane at y = 0, one base 0.52 m before it."""
    from ssk_cli.sim import experiments as E

    wall = E.grid_surface(1.0, 1.0, centre=(0.0, 0.0, height), cells=10)
    poses = E.poses_on(wall, E.line_strokes([((-0.02, 0.0), (0.02, 0.0))]))
    plan = E.single_base_plan(poses, base_pose=(0.0, -0.52, np.pi / 2))
    reach = dataclasses.replace(plan.reach, robot=str(cell.resolve()), tip_link="pen_tip")
    return dataclasses.replace(plan, reach=reach).validate()


@pytest.mark.parametrize("cell,height", [("panda_cart.toml", 1.05), ("xarm6_cart.toml", 1.0)])
def test_public_arm_peak_force_under_bound(tmp_path, monkeypatch, cell, height):
    pytest.importorskip("pybullet_data", reason="the public arm URDFs ship with pybullet (pybullet_data)")
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    A.save(_line_plan(CELLS / cell, height), tmp_path / "plan.h5")
    proc = run_ssk("simulate", "plan.h5", "--robot", str(CELLS / cell), "--no-localize", "-o", "run.h5", "-q",
                   cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr.decode()
    err = proc.stderr.decode()
    assert "touched the wall" not in err and "tucked" not in err, err
    run = A.load(tmp_path / "run.h5", A.Run)
    assert run.complete and run.contact_ratio >= 0.99
    assert abs(run.force_mean - 2.5) < 0.2
    assert run.pen_up_contact_time == 0.0
    assert 2.5 <= run.force_max <= FORCE_BOUND * run.force_target, run.force_max
    # pen down, the runs' ends included: each run's speed ramps from and to rest (plan.motion.ramp_warp;
    # without it the Panda's stroke began at 3.07 N), measured 2.62 N Panda, 2.57 N xArm
    assert run.force_trace[:, 1].max() <= STROKE_BOUND * run.force_target, run.force_trace[:, 1].max()
