"""Issue 22's pen tilt: an 8 cm line at 1.68 m on a plane wall, above what the built-in arm holds
with the pen along -normal (main: "18 poses cannot be drawn from any base pose ... out of reach even
on the model wall"). `ssk cover` now tilts the pen (up, within --max-tilt) for the poses that need
it; the joint trajectory it exports is checked by pybullet's own forward kinematics (an independent
judge): the pen tip on every drawn pose, its axis the plan's pose_axis, within the cone of -normal;
the plan simulated on a wall 5 cm off its model meets the run report's goals. --max-tilt 0 is
main's behaviour: refused. Untilted plans are unchanged: tests/cli/test_golden.py."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.plan import tilt
from tests.conftest import assert_one_line_error, assert_run_goals, pen_states, run_ssk


LINE_SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="80mm" height="10mm" viewBox="0 0 80 10">'
            '<path d="M0 5 H80" fill="none" stroke="black"/></svg>')


@pytest.fixture(scope="module")
def high_line(tmp_path_factory, stock_table):
    """An 8 cm line at 1.68 m on a plane wall, planned by cover with its defaults: (folder, summary);
    the stock reach table from ``stock_table`` (computed once per run)."""
    out = tmp_path_factory.mktemp("tilt")
    (out / "line.svg").write_text(LINE_SVG)
    for args in (("canvas", "plane", "--width", "2", "--height", "2.2", "-o", "plane.ply"),
                 ("map", "plane.ply", "line.svg", "--width", "0.08", "--center", "0,0.58", "-o", "poses.h5")):
        proc = run_ssk(*args, "-q", cwd=out)
        assert proc.returncode == 0, proc.stderr.decode()
    from ssk_cli.robot import reach_table as RT

    A.save(RT.cached_table_reach()[0], out / "reach.h5")   # the built-in robot's reach map: its 3-D table
    proc = run_ssk("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "-o", "plan.h5", cwd=out)
    assert proc.returncode == 0, proc.stderr.decode()
    return out, proc.stderr.decode().strip().splitlines()[-1]


def test_a_line_above_the_untilted_reach_is_planned_with_tilted_pens(high_line, tmp_path):
    import csv

    from ssk_cli.robot import model as M

    folder, summary = high_line
    plan = A.load(folder / "plan.h5", A.Plan)
    assert plan.reachable_fraction == 1.0 and plan.pose_axis is not None
    deg = tilt.tilt_degrees(plan.poses.normal, plan.pose_axis)
    assert deg.max() <= 15.0 + 1e-6 and (deg > 0.01).all()
    assert np.all(plan.pose_axis[deg > 0.01, 2] > 0)          # tilted up: the wrist lower, for a pose this high
    assert f"pen tilted for {int((deg > 0.01).sum())} poses" in summary
    # the exported joints, by pybullet's FK: tip on each drawn pose, pen along its recorded axis
    out = tmp_path / "joints.csv"
    run_ssk("export", folder / "plan.h5", "--format", "joints", "-o", out, "-q", check=True)
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    header, table = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    tips, axes = pen_states(header, table, M.urdf_text(), tmp_path)
    drawn = np.unique(np.concatenate(plan.runs()))
    d = np.linalg.norm(plan.poses.position[drawn][:, None] - tips[None], axis=2)
    row = d.argmin(axis=1)
    assert d.min(axis=1).max() < 1e-3
    got = axes[row]
    cos_recorded = np.einsum("ij,ij->i", got, plan.pose_axis[drawn])
    cos_normal = np.einsum("ij,ij->i", got, -plan.poses.normal[drawn])
    assert np.degrees(np.arccos(np.clip(cos_recorded, -1, 1))).max() < 1.0     # IK's axis tolerance
    assert np.degrees(np.arccos(np.clip(cos_normal, -1, 1))).max() < 15.0 + 1.0


def test_without_tilt_the_line_is_refused_in_one_line(high_line):
    folder, _ = high_line
    proc = run_ssk("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "--max-tilt", "0", "-o", "no.h5",
                   cwd=folder)
    assert_one_line_error(proc, "cannot be drawn from any base pose")
    assert not (folder / "no.h5").exists()


def test_tilted_frames_put_z_on_the_axis_and_leave_untilted_ones_alone():
    from ssk_cli.geometry import quat_to_matrix
    from ssk_cli.surface.frames import pen_frames

    n = np.array([[0.0, -1.0, 0.0], [0.6, -0.8, 0.0], [0.0, 0.0, 1.0]])
    q = pen_frames(n)
    for deg, a in tilt.candidate_axes(n, 15.0):
        np.testing.assert_allclose(tilt.tilt_degrees(n, a), deg, atol=1e-9)
        t = tilt.tilted_quaternions(q, a)
        np.testing.assert_allclose(quat_to_matrix(t)[:, :, 2], a, atol=1e-12)
    assert np.array_equal(tilt.tilted_quaternions(q, quat_to_matrix(q)[:, :, 2]), q)
    assert len(tilt.candidate_axes(n, 0.0)) == 1


def test_the_margin_search_tilts_only_where_the_pen_along_the_normal_falls_short():
    from ssk_cli.plan import margin as MG
    from ssk_cli.robot import lift

    P = np.array([[0.0, 0.0, 1.20], [0.0, 0.0, 1.68]])        # mid-height, and above the untilted ±5 cm reach
    N = np.tile([0.0, -1.0, 0.0], (2, 1))
    base = np.array([[0.0, -0.68, np.pi / 2, 0.0]])
    flat, _, _ = MG.best_margins(lift.solve_lifted, base, P, N, np.arange(2), 0.05, 0.02, 0.07, reach=2.0)
    held, holders, _, axes = MG.best_tilted_margins(lift.solve_lifted, base, P, N, np.arange(2), 0.05, 0.02, 0.07,
                                                    reach=2.0, max_tilt_deg=15.0)
    assert flat[0] == held[0] == 0.05 and np.array_equal(axes[0], -N[0])   # no tilt where none is needed
    assert held[1] > flat[1] and holders[1, 0] and axes[1, 2] > 0
    # the IK itself, with the axis found: the pose and its tips ±held along the normal
    assert MG.margin_solver(lift.solve_lifted, held[1], 0.07)(base[0], P[1:], axes[1:], along=-N[1:]).ok[0]


def test_the_tilted_plan_draws_on_a_wall_at_the_edge_of_its_margin(high_line):
    folder, _ = high_line
    plan = A.load(folder / "plan.h5", A.Plan)
    proc = run_ssk("simulate", "plan.h5", "--perturb", "0.05", "--seed", "0", "-o", "run.h5", "-q", cwd=folder)
    assert proc.returncode == 0, proc.stderr.decode()
    run = A.load(folder / "run.h5", A.Run)
    assert run.complete and run.next_run == len(plan.sequence)
    assert run.surface_deviation == pytest.approx(0.05, rel=1e-4)
    # the goals of the run report (as tests/cli/test_margin_cli.py asks of an untilted plan)
    assert_run_goals(run)


def test_tilts_ramp_along_a_stroke():
    n = np.tile([0.0, -1.0, 0.0], (12, 1))
    P = np.column_stack([np.arange(12) * 0.005, np.zeros(12), np.full(12, 1.6)])
    axes = -n.copy()
    up15 = tilt.candidate_axes(n, 15.0)[9]
    assert up15[0] == 15.0
    axes[6] = up15[1][6]
    ramped = tilt.ramped_axes(P, n, np.zeros(12, int), axes, 200.0)          # 2 deg per cm: 1 deg per pose
    np.testing.assert_allclose(tilt.tilt_degrees(n, ramped), 15.0 - np.abs(np.arange(12) - 6), atol=1e-9)
    assert np.all(ramped[:, 2] > 0)                                         # the same direction: up
    other = np.r_[np.zeros(6, int), np.ones(6, int)]                        # another stroke is left alone
    kept = tilt.ramped_axes(P, n, other, axes, 200.0)
    assert np.array_equal(kept[:6], axes[:6])                               # bit for bit
    np.testing.assert_allclose(kept[6:], ramped[6:], atol=1e-12)
