"""Issue 22's margin case, smaller: a 0.6 m grid spanning 0.565-1.615 m on a 3 m wave wall, planned
by `ssk cover` with the default ±5 cm margin. Before the margins converged, cover stopped with
"160 poses cannot be drawn from any base pose ... reached with a margin of 0.045 m" (its re-plan
looked at the 3 nearest bases of a new cover each round); now each short pose gets the best margin
some base within reach holds, the plan is made and its margins are reported."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk


@pytest.fixture(scope="module")
def high_drawing(tmp_path_factory, stock_table):
    # stock_table: the stock 3-D reach table computed once per test run (not in the user's
    # ~/.cache/ssk, which on a fresh machine made this module compute it again: ~27 s of CPU)
    yield from _high_drawing(tmp_path_factory.mktemp("degrade"))


def _high_drawing(out):
    for args in (("canvas", "wave", "--width", "3", "--height", "2.0", "-o", "wave.ply"),
                 ("pattern", "grid", "--size", "0.6,1.17", "--order", "3", "-o", "grid.svg"),
                 ("map", "wave.ply", "grid.svg", "--width", "0.6", "--center", "0,0.09", "-o", "poses.h5"),
                 ("reach", "-o", "reach.h5")):
        proc = run_ssk(*args, "-q", cwd=out)
        assert proc.returncode == 0, proc.stderr.decode()
    yield out


@pytest.mark.slow  # cover (~15 CPU s) on 2 cores (and reach's table, unless another test made it)
def test_a_drawing_up_to_the_arms_reach_gets_a_plan_with_its_margins(high_drawing):
    poses = A.load(high_drawing / "poses.h5", A.Poses)
    assert poses.position[:, 2].max() > 1.61                  # the top row the old re-plan refused
    proc = run_ssk("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "-o", "plan.h5", cwd=high_drawing)
    assert proc.returncode == 0, proc.stderr.decode()
    summary = proc.stderr.decode().strip().splitlines()[-1]
    assert "margin ±0.050 m" in summary
    plan = A.load(high_drawing / "plan.h5", A.Plan)
    assert plan.model_error == pytest.approx(0.05) and plan.reachable_fraction == 1.0
    margin = np.full(len(poses.position), 0.05) if plan.pose_margin is None else plan.pose_margin
    assert margin.min() >= 0.02 - 1e-9 and margin.max() <= 0.05 + 1e-9   # the floor (--min-model-error) and target
    if (margin < 0.05 - 1e-9).any():                          # poses below target are named in the summary
        assert f"less for {int((margin < 0.05 - 1e-9).sum())}" in summary


@pytest.mark.slow  # shares the fixture above
def test_no_room_below_the_target_is_one_line(high_drawing):
    # --min-model-error at the target and --max-tilt 0 leave cover nothing to lower or tilt: the
    # poses a first base cannot hold at ±5 cm are refused, naming what can be met (with tilts allowed,
    # the default, the search over every base within reach runs even then, and finds bases that hold
    # ±5 cm for them: the plan is made at ±5 cm throughout, no pen tilted)
    proc = run_ssk("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "--min-model-error", "0.05",
                   "--max-tilt", "0", "-o", "refused.h5", cwd=high_drawing)
    assert_one_line_error(proc, "cannot be drawn from any base pose", "--model-error")
