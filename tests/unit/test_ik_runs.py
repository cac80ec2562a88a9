"""plan/ik_runs.py (the facade's IK check, run by run, on several cores) and its compiled kernel
against the robot's own IK (robot/ik.py): the same verdicts, joints the FK confirms, and the
same result for one or two worker processes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli import tolerances as T
from ssk_cli.plan import ik_runs
from ssk_cli.robot import ik


@pytest.fixture(scope="module")
def chain():
    return ik.arm_chain(None, None, ik.TIP)


def _paths(chain, runs=6, length=60, seed=0):
    """Targets (N, 3) m and pen axes (N, 3), base frame, along smooth joint-space paths near the
    rest posture (reachable by construction), every third run moved 2 m away (unreachable)."""
    rng = np.random.default_rng(seed)
    home = ik.home_posture(chain)
    pos, axes, stroke = [], [], []
    for r in range(runs):
        t = np.linspace(0.0, 1.0, length)[:, None]
        q = home + 0.3 * rng.uniform(-1, 1, chain.dof) + 0.2 * t * rng.uniform(-1, 1, chain.dof)
        Tm, _, _ = chain.fk(np.clip(q, chain.lower, chain.upper))
        p = Tm[:, :3, 3] + (np.array([0.0, 2.0, 0.0]) if r % 3 == 2 else 0.0)
        pos.append(p)
        axes.append(Tm[:, :3, 2])
        stroke.append(np.full(length, r))
    return np.vstack(pos), np.vstack(axes), np.concatenate(stroke)


def test_the_kernel_is_the_robots_dls(chain):
    """From the same starts the compiled solver and robot.ik._dls reach the same verdicts, and the
    same joints where the solve is short (a few steps: rounding cannot grow)."""
    pos, axes, _ = _paths(chain)
    n = len(pos)
    rows = np.arange(n + 1)                                   # each target a run of its own: no chaining
    for start in (np.broadcast_to(ik.home_posture(chain), (n, chain.dof)).copy(),):
        ok, q = ik_runs._walk(chain, pos, axes, rows, start, np.ones(n, bool))
        qd = ik._dls(chain, pos, axes, start, ik.home_posture(chain), iterations=100)
        pe, ae = ik._errors(chain, qd, pos, axes)
        assert np.array_equal(ok, ik._accept(chain, qd, pe, ae))
    near = np.clip(ik.home_posture(chain) + 0.01, chain.lower, chain.upper)
    Tm, _, _ = chain.fk(near[None])
    start = np.broadcast_to(ik.home_posture(chain), (1, chain.dof)).copy()
    _, q1 = ik_runs._walk(chain, Tm[:, :3, 3], Tm[:, :3, 2], np.array([0, 1]), start, np.ones(1, bool))
    q2 = ik._dls(chain, Tm[:, :3, 3], Tm[:, :3, 2], start, ik.home_posture(chain), iterations=100)
    assert np.abs(q1 - q2).max() < 1e-9


def test_verified_poses_are_reached_by_the_fk_and_refused_ones_by_the_solver_too(chain):
    pos, axes, stroke = _paths(chain)
    n = len(pos)
    base = np.zeros((1, 3))
    ok, q = ik_runs.verify_runs(pos, axes, stroke, base, np.zeros(n, np.int64), np.arange(n), seed=0)
    far = (stroke % 3) == 2
    assert ok[~far].all() and not ok[far].any()
    Tm, _, _ = chain.fk(q[ok])                                # the joints really put the pen there
    assert np.linalg.norm(Tm[:, :3, 3] - pos[ok], axis=1).max() < T.IK_POSITION_TOLERANCE
    angle = np.arccos(np.clip(np.einsum("ij,ij->i", Tm[:, :3, 2], axes[ok]), -1, 1))
    assert angle.max() < math.radians(T.IK_ANGLE_TOLERANCE_DEG)
    alone = ik.solve_pen_poses((0.0, 0.0, 0.0), pos, axes, seed=0)   # the judge, pose by pose
    assert np.array_equal(alone.ok, ok)


def test_the_tips_off_the_wall_are_judged_like_the_poses(chain):
    pos, axes, stroke = _paths(chain, runs=2)
    n = len(pos)
    args = (pos, axes, stroke, np.zeros((1, 3)), np.zeros(n, np.int64), np.arange(n))
    ok0, _ = ik_runs.verify_runs(*args)
    ok, _ = ik_runs.verify_runs(*args, offsets=(-0.05, 0.05))
    tips = [ik.solve_pen_poses((0.0, 0.0, 0.0), pos + s * axes, axes, seed=0).ok for s in (0.05, -0.05)]
    assert np.array_equal(ok, ok0 & tips[0] & tips[1])


def test_the_same_result_for_one_or_two_worker_processes(chain, monkeypatch):
    pos, axes, stroke = _paths(chain, runs=9)
    n = len(pos)
    monkeypatch.setattr(ik_runs, "CHUNK_POSES", 100)        # several chunks, so two workers share them
    args = (pos, axes, stroke, np.zeros((1, 3)), np.zeros(n, np.int64), np.arange(n))
    one = ik_runs.verify_runs(*args, offsets=(0.05,), workers=1)
    two = ik_runs.verify_runs(*args, offsets=(0.05,), workers=2)
    assert len(ik_runs._chunks(np.full(9, 60), 100)) == 5
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])
    assert 0 < one[0].sum() <= 6 * 60 and not one[0][(stroke % 3) == 2].any()


def test_nothing_to_verify():
    ok, q = ik_runs.verify_runs(np.zeros((3, 3)), np.tile([0.0, 1.0, 0.0], (3, 1)), np.zeros(3, np.int64),
                                np.zeros((1, 3)), np.zeros(3, np.int64), np.zeros(0, np.int64))
    assert ok.shape == (0,) and q.shape == (0, 7)


def test_the_compiled_pen_ik_agrees_with_the_robots(chain):
    """ik_runs.solve_lifted (cover's IK) against robot.lift.solve_lifted on reachable, far and
    lifted targets: the same verdicts, joints the FK confirms, the same refusals of bad input."""
    from ssk_cli.errors import UsageError
    from ssk_cli.robot import lift

    pos, axes, _ = _paths(chain, runs=3, length=40)
    yaw = 0.4
    Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    base = (0.5, -0.2, yaw, 0.3)
    world, waxes = pos @ Rz.T + [0.5, -0.2, 0.3], axes @ Rz.T
    ours = ik_runs.solve_lifted(base, world, waxes, seed=2)
    theirs = lift.solve_lifted(base, world, waxes, seed=2)
    assert np.array_equal(ours.ok, theirs.ok) and ours.ok.sum() == 80
    assert ours.position_error[ours.ok].max() < T.IK_POSITION_TOLERANCE
    start = ik.home_posture(chain) + 0.05
    assert np.array_equal(ik_runs.solve_lifted(base, world, waxes, q_start=start, restarts=0).ok,
                          lift.solve_lifted(base, world, waxes, q_start=start, restarts=0).ok)
    with pytest.raises(UsageError):
        ik_runs.solve_lifted(base, world[:2], np.zeros((2, 3)))
    assert ik_runs.solve_lifted(base, np.zeros((0, 3)), np.zeros((0, 3))).ok.shape == (0,)
