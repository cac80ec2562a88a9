"""Issue 12's failing case, as a user runs it: a 200 × 120 mm grid on a small wave wall, planned by
`ssk cover` with its default model-error margin (5 cm), simulated on a wall 5 cm off the model
(`--perturb 0.05`, the edge of the margin). Before the margin `simulate` stopped at 3 cm ("cannot
place the pen above the start of run 4"); a plan cover accepted must now draw to the end, with
the run report's quality goals met (the margin table for 0-5 cm is in benchmarks/bench_execution.py)."""

from __future__ import annotations

import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_run_goals, run_ssk


@pytest.fixture(scope="module")
def wave_plan(tmp_path_factory, stock_table):
    # stock_table: the stock 3-D reach table computed once per test run, not in the user's ~/.cache/ssk
    yield from _wave_plan(tmp_path_factory.mktemp("margin"))


def _wave_plan(out):
    for args in (("canvas", "wave", "--width", "1.2", "--height", "1.6", "--depth", "0.1", "-o", "wave.ply"),
                 ("pattern", "grid", "--size", "0.2,0.12", "--order", "1", "-o", "grid.svg"),
                 ("map", "wave.ply", "grid.svg", "--width", "0.2", "-o", "poses.h5"),
                 ("reach", "--z-range", "0.5,1.5", "-o", "reach.h5"),
                 ("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "-o", "plan.h5")):
        proc = run_ssk(*args, "-q", cwd=out)
        assert proc.returncode == 0, proc.stderr.decode()
    yield out


def test_a_plan_cover_accepted_draws_on_a_wall_at_the_edge_of_its_margin(wave_plan):
    plan = A.load(wave_plan / "plan.h5", A.Plan)
    assert plan.model_error == pytest.approx(0.05)           # cover's default margin
    proc = run_ssk("simulate", "plan.h5", "--perturb", "0.05", "--seed", "0", "-o", "run.h5", "-q", cwd=wave_plan)
    assert proc.returncode == 0, proc.stderr.decode()
    assert b"warning" not in proc.stderr                      # no pen-up contact either
    run = A.load(wave_plan / "run.h5", A.Run)
    assert run.complete and run.next_run == len(plan.sequence)
    assert run.surface_deviation == pytest.approx(0.05, rel=1e-4)
    # the goals for the run report
    assert_run_goals(run)
