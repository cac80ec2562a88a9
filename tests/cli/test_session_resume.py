"""``ssk simulate --session K``: a session after a shift boundary starts from a base parked at the
wall again (off its plan by ``--repark-error``), which is re-localised from a scan before drawing."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli import tolerances as T
from ssk_cli.sim import experiments as E
from tests.conftest import assert_one_line_error, run_ssk


def _wave(X, Z):
    return 0.08 * np.cos(2 * np.pi * X / 1.2)


@pytest.fixture(scope="module")
def session_plan_file(tmp_path_factory):
    """Two visits on a wave wall (its shape fixes x, y and yaw), one work session each."""
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=60, depth=_wave)
    poses = E.poses_on(wall, E.line_strokes([((-0.06, 0.013), (0.06, 0.013)), ((-0.03, -0.04), (0.03, 0.03))]))
    plan = E.split_plan(poses, [(-0.12, -0.72, np.pi / 2), (0.12, -0.72, np.pi / 2)], split_x=0.0)
    plan.visit_session, plan.session_time, plan.shift = np.array([0, 1]), np.array([600.0, 600.0]), 600.0
    path = tmp_path_factory.mktemp("resume") / "plan.h5"
    A.save(plan.validate(), path)
    return path, plan


def _simulate(plan_file, name, *extra):
    out = plan_file.parent / name
    proc = run_ssk("simulate", plan_file, "-o", out, "--workers", "1", "--seed", "4", *extra)
    assert proc.returncode == 0, proc.stderr.decode()
    return A.load(out, A.Run), proc


@pytest.fixture(scope="module")
def resumed(session_plan_file):
    return _simulate(session_plan_file[0], "s1.h5", "--session", "1")[0]


def test_a_session_after_a_shift_boundary_is_re_localised_before_drawing(session_plan_file, resumed):
    path, plan = session_plan_file
    run = resumed
    planned = plan.base_pose[1]
    off = run.base_true[0] - planned
    # the base stands where an operator parked it: centimetres off, not on its plan ...
    assert np.hypot(*off[:2]) > 0.01 and T.REPARK_ERROR == (0.05, 2.0)
    # ... the scan step ran at the visit and found where it really stands ...
    assert run.localized and run.localize_time_max > 0 and run.localize_unconstrained == 0
    assert np.abs(run.base_believed[0] - run.base_true[0])[:2].max() < 1e-3
    assert abs(run.base_believed[0, 2] - run.base_true[0, 2]) < np.radians(0.1)
    # ... so the ink lands on the planned lines within a millimetre
    assert run.ink_error_p95 < 1e-3 and run.contact_ratio > 0.99


def test_without_the_scan_the_re_parked_session_draws_off_the_lines(session_plan_file, resumed):
    path, plan = session_plan_file
    blind, _ = _simulate(path, "s1_blind.h5", "--session", "1", "--no-localize")
    seen = resumed
    assert np.array_equal(blind.base_true, seen.base_true)          # the same re-parked base (same seed)
    assert np.array_equal(blind.base_believed[0], plan.base_pose[1])   # odometry: the plan's pose
    assert blind.ink_error_p95 > 5e-3 > 1e-3 > seen.ink_error_p95


def test_the_first_session_and_a_zero_repark_error_start_on_the_plan(session_plan_file):
    path, plan = session_plan_file
    first, _ = _simulate(path, "s0.h5", "--session", "0")
    assert np.array_equal(first.base_true[0], plan.base_pose[0])
    exact, _ = _simulate(path, "s1_exact.h5", "--session", "1", "--repark-error", "0,0")
    assert np.array_equal(exact.base_true[0], plan.base_pose[1]) and exact.ink_error_p95 < 1e-3


def test_a_repark_error_no_base_can_have_is_refused(session_plan_file):
    path, _ = session_plan_file
    proc = run_ssk("simulate", path, "-o", path.parent / "bad.h5", "--session", "1", "--repark-error", "5,0")
    assert_one_line_error(proc, "--repark-error")
