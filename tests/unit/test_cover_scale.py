"""Cover at facade scale (issue 25): the planner's memory- and time-saving forms against the plain ones.

Truths: the dense coverage matrix and margin of every (pose, base) pair (``Coverage3D.covers``),
the stroke assignment over every column with a dense margin (the previous algorithm, written
out here), and the motion check of every run in one process.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from ssk_cli.plan import assign as AS
from ssk_cli.plan import coverage3d as C
from ssk_cli.plan import motion_check as M
from ssk_cli.robot import ik, model
from ssk_cli.robot import reach_table as RT
from tests.unit.test_cover import make_poses, make_wall, polyline

LIMITS = np.asarray(model.JOINT_VELOCITY_LIMITS, float)


@pytest.fixture(scope="module")
def table() -> RT.ReachTable:
    reach, _ = RT.cached_table_reach()
    return RT.from_reach(reach)


def test_sparse_coverage_in_blocks_equals_the_dense_matrix_of_every_pair(table):
    from scipy.spatial import cKDTree

    wall = make_wall("wave", length=5.0, height=2.6)
    model_ = C.Coverage3D.build(table, 0.67, (0.0, 1.0), offsets=(-0.05, 0.05, 0.07))
    band = (wall.vertices[:, 2] > 0.4) & (wall.vertices[:, 2] < 2.5)
    pts, nrm = wall.vertices[band], wall.vertex_normals[band]
    cands = C.sample_candidates(model_, pts, nrm, cKDTree(wall.vertices[:, :2]), 40, np.random.default_rng(3))
    ok_d, marg_d = model_.coverage_of(pts, nrm, cands.base)
    ok_s, marg_s = model_.coverage_of(pts, nrm, cands.base, sparse=True, block=3, chunk=500)
    assert ok_d.any() and not ok_d.all()
    assert sp.issparse(marg_s) and marg_s.dtype == np.float32
    assert np.array_equal(ok_s, ok_d)
    assert np.array_equal(marg_s.toarray(), marg_d)             # bit for bit, zeros where not covered
    assert marg_s.nnz == int(ok_d.sum())                        # only the covered pairs are held
    for k in range(0, len(cands.base), 7):                      # the second method: each pair tested alone
        want, m = model_.covers(pts, -nrm, cands.base[k])
        assert np.array_equal(ok_s[:, k], want)
        assert np.array_equal(marg_s[:, [k]].toarray().ravel(), np.where(want, m, 0).astype(np.float32))


def _assign_every_column(stroke_ranges, drawable, margin):
    """The stroke assignment as it was: every column of a dense margin looked at."""
    pieces, seams = [], 0
    for first, last in stroke_ranges:
        ok = drawable[first:last + 1]
        whole = np.flatnonzero(ok.all(axis=0))
        if whole.size:
            worst = margin[first:last + 1][:, whole].min(axis=0)
            pieces.append((int(whole[np.argmax(worst)]), int(first), int(last)))
            continue
        runs, i, parts = AS._run_lengths(ok), 0, 0
        while i < last - first + 1:
            best = runs[i].max()
            if best == 0:
                i += 1
                continue
            tied = np.flatnonzero(runs[i] == best)
            b = int(tied[np.argmax(margin[first + i, tied])])
            pieces.append((b, int(first + i), int(first + i + best - 1)))
            parts, i = parts + 1, i + best
        seams += max(parts - 1, 0)
    return np.array(pieces, dtype=np.int64).reshape(-1, 3), seams


def test_stroke_assignment_over_the_strokes_bases_and_a_sparse_margin_equals_every_column():
    rng = np.random.default_rng(7)
    n, j = 600, 40
    cut = np.sort(rng.choice(np.arange(1, n), 40, replace=False))
    ranges = np.column_stack([np.r_[0, cut], np.r_[cut - 1, n - 1]])
    drawable = np.zeros((n, j), bool)
    for f, l in ranges:                          # each stroke sees a few bases over random spans
        for b in rng.choice(j, 4, replace=False):
            a = rng.integers(f, l + 1)
            drawable[a:rng.integers(a, l + 1) + 1, b] = True
    drawable[ranges[3, 0]:ranges[3, 1] + 1] = False          # a stroke no base draws
    margin = np.where(drawable, rng.integers(0, 4, (n, j)).astype(np.float32), 0).astype(np.float32)  # ties
    want = _assign_every_column(ranges, drawable, margin)
    for m in (margin, sp.csr_matrix(margin)):
        pieces, seams = AS.assign_strokes(ranges, drawable, m)
        assert np.array_equal(pieces, want[0]) and seams == want[1]
    assert want[1] > 0 and len(want[0]) > len(ranges) // 2


def _runs_with_jumps_and_a_shelf():
    """Runs of one base along a 60 cm stroke under a shelf (the elbow meets it), some of them on
    another IK branch (a jump to repair), sharing poses at their seams."""
    from tests.unit.test_motion_check import _shelf_wall

    wall = make_wall("plane", length=2.0, height=2.0)
    poses = make_poses(wall, [polyline(((0.7, 1.0), (1.3, 1.05)))])
    base = np.array([1.0, -0.75, math.pi / 2])
    res = ik.solve_pen_poses(base, poses.position, -poses.normal, seed=0)
    far = ik.solve_pen_poses(base, poses.position, -poses.normal, q_start=[2.0, -1.0, 2.0, 1.5, -2.0, 1.0, 0.0],
                             seed=5)
    assert res.ok.all() and far.ok.all()
    n = len(res.q)
    edges = np.linspace(0, n - 1, 11).astype(int)
    pieces = np.array([[0, edges[k], edges[k + 1]] for k in range(10)])
    q = res.q.copy()
    for k in (2, 5, 8):                         # the second half of these runs on the far branch
        mid = (edges[k] + edges[k + 1]) // 2
        q[mid:edges[k + 1] + 1] = far.q[mid:edges[k + 1] + 1]
    poses, _ = _shelf_wall(poses, 1.25, 0.55)
    return poses, base, pieces, {(0, i): q[i] for i in range(n)}


def test_motion_check_on_two_workers_equals_one_process(monkeypatch):
    poses, base, pieces, q_of = _runs_with_jumps_and_a_shelf()
    monkeypatch.setattr(M, "CHUNK_RUNS", 3)                  # 4 chunks; seams between them share poses

    def make_probe():
        return M.WallProbe(poses.surface, near=poses.position)

    out = {}
    for workers in (1, 2):
        joints = dict(q_of)
        probe = make_probe()
        try:
            got, report = M.check_runs(pieces, poses, base[None], joints, ik.solve_pen_poses, speed=0.05,
                                       velocity_limits=LIMITS, probe=probe, workers=workers,
                                       probe_factory=make_probe)
        finally:
            probe.close()
        out[workers] = got, report, joints
    (p1, r1, q1), (p2, r2, q2) = out[1], out[2]
    assert r1.repaired > 0 and r1.collisions                 # both kinds of repair happened
    assert np.array_equal(p1, p2)
    assert (r1.splits, r1.seams, r1.repaired, r1.collisions, r1.checked_runs, r1.reposed, r1.moved) == \
        (r2.splits, r2.seams, r2.repaired, r2.collisions, r2.checked_runs, r2.reposed, r2.moved)
    assert q1.keys() == q2.keys() and all(np.array_equal(q1[k], q2[k]) for k in q1)


def test_a_chunk_reading_a_joint_an_earlier_chunk_rewrote_is_checked_again():
    pieces = np.array([[0, 0, 10], [0, 10, 20], [1, 20, 30]])
    assert M._reads_written(pieces, (1, 3), {(0, 10): np.zeros(7)})        # the seam pose, same base
    assert not M._reads_written(pieces, (2, 3), {(0, 20): np.zeros(7)})    # another base's entry
    assert not M._reads_written(pieces, (1, 3), {})


def test_resolve_each_equals_the_compiled_solver_called_pose_by_pose():
    from ssk_cli.plan import ik_runs

    wall = make_wall("plane", length=3.0, height=2.0)
    poses = make_poses(wall, [polyline(((0.4, 1.0), (2.2, 1.2)))])    # runs out of reach at its far end
    base = np.array([1.0, -0.75, math.pi / 2, 0.1])
    pos, axes = poses.position[::4], -poses.normal[::4]
    q0 = model.REST_POSTURE.copy()
    ok, q = ik_runs.resolve_each(base, pos, axes, q0, seed=3)
    want_ok, want_q, prev = [], [], q0
    for i in range(len(pos)):
        res = ik_runs.solve_lifted(base, pos[i:i + 1], axes[i:i + 1], q_start=prev, restarts=0, seed=3)
        want_ok.append(bool(res.ok[0]))
        want_q.append(res.q[0])
        prev = res.q[0] if res.ok[0] else prev
    assert ok.tolist() == want_ok and 0 < sum(want_ok) < len(want_ok)
    assert np.array_equal(q, np.array(want_q))


def test_the_probe_sets_the_arm_in_one_call_as_joint_by_joint_resets_do():
    from tests.unit.test_motion_check import _shelf_wall, _stroke

    poses, base, q = _stroke()
    poses, _ = _shelf_wall(poses, 1.25, 0.55)
    rows = np.vstack([q[::6], q[::6] + np.random.default_rng(0).normal(0, 0.3, q[::6].shape)])
    probe = M.WallProbe(poses.surface, near=poses.position)
    try:
        probe.set_base(base)
        p, c, body = probe.p, probe.client, probe.robot.body
        touched = 0
        for row in rows:
            for j, v in zip(probe.robot.arm_joints, row):       # the second method: joint by joint
                p.resetJointState(body, j, float(v), physicsClientId=c)
            want = p.getClosestPoints(body, probe.wall, M.PROBE_DISTANCE, physicsClientId=c)
            probe.touching(np.zeros((1, 7)))                      # elsewhere first
            touched += int(probe.touching(row[None])[0])          # leaves the arm where it set it
            assert p.getClosestPoints(body, probe.wall, M.PROBE_DISTANCE, physicsClientId=c) == want
    finally:
        probe.close()
    assert 0 < touched < len(rows)


def test_a_plan_on_two_workers_equals_the_plan_on_one(monkeypatch):
    """Every parallel stage on (the IK check, coverage blocks, motion check, travel), cut small."""
    import dataclasses

    from ssk_cli.plan import ik_runs, timing
    from ssk_cli.plan.cover import plan_cover

    monkeypatch.setattr(ik_runs, "MIN_POSES", 1)
    monkeypatch.setattr(ik_runs, "CHUNK_POSES", 60)
    monkeypatch.setattr(C, "COVERAGE_BLOCK", 2)
    monkeypatch.setattr(M, "CHUNK_RUNS", 1)
    monkeypatch.setattr(timing, "VISITS_PER_JOB", 1)
    wall = make_wall("wave", length=4.0, height=2.8)
    strokes = [polyline([(0.4, 0.6), (1.0, 0.7)]), polyline([(0.6, 2.3), (1.6, 2.4)]),
               polyline([(3.0, 0.6), (3.1, 2.0)])]
    poses = make_poses(wall, strokes)
    reach, _ = RT.cached_table_reach()
    reach = dataclasses.replace(reach, z_min=0.5, z_max=2.5)
    plans = [plan_cover(poses, reach, lift=(0.0, 1.0), universe="drawing", shift=600.0, pen_capacity=1.0,
                        workers=w, seed=2)[0] for w in (1, 2)]
    one, two = plans
    assert len(one.base_pose) >= 3 and len(one.sequence) >= 3 and one.reachable_fraction == 1.0
    for name in ("base_pose", "point_base", "sequence", "base_lift", "run_travel", "cover_pose", "base_path",
                 "visit_session", "session_time", "run_pen_swap", "pose_margin"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert (one.estimated_time, one.seams, one.pen_swaps) == (two.estimated_time, two.seams, two.pen_swaps)


def test_failures_solved_alone_on_workers_equal_solve_in_base(monkeypatch):
    from ssk_cli.plan import ik_runs

    monkeypatch.setattr(ik_runs, "ALONE_CHUNK", 4)
    chain = ik.arm_chain()
    rng = np.random.default_rng(4)
    # targets in the base frame: some near the rest posture's tip, some far, some out of reach
    pos = np.column_stack([rng.uniform(0.2, 1.25, 30), rng.uniform(-0.7, 0.7, 30), rng.uniform(0.1, 1.6, 30)])
    axes = np.column_stack([np.ones(30), rng.normal(0, 0.4, (30, 2))])
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    want = ik.solve_in_base(chain, pos, axes, restarts=2, seed=5)
    ok, q = ik_runs.solve_alone({}, chain, pos, axes, restarts=2, seed=5, workers=2)
    ok3, q3 = ik_runs.solve_alone({}, chain, pos, axes, restarts=2, seed=5, workers=3)     # other jobs
    assert 0 < want.ok.sum() < len(pos)
    assert np.array_equal(ok, want.ok) and np.array_equal(q, want.q)
    assert np.array_equal(ok3, want.ok) and np.array_equal(q3, want.q)
    start = np.where(want.ok[:, None], want.q, model.REST_POSTURE)             # the margin tips' call
    tips = ik.solve_in_base(chain, pos - 0.05 * axes, axes, q_start=start, restarts=2, seed=5, warm_start=False)
    ok_t, q_t = ik_runs.solve_alone({}, chain, pos - 0.05 * axes, axes, q_start=start, restarts=2, seed=5,
                                    warm_start=False, workers=2)
    assert np.array_equal(ok_t, tips.ok) and np.array_equal(q_t, tips.q) and 0 < tips.ok.sum() < len(pos)
