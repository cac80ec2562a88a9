"""Reach map: cells verified by IK/FK, shell bounds, coverage circle rule, determinism, cache."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import ReachError, UsageError
from ssk_cli.robot import cache, ik, model as M, reach as R

COARSE = dict(resolution=0.1, z_range=(0.95, 1.05), cone_deg=15.0, seed=0)
SHOULDER = np.array([M.MOUNT_XY[0], M.MOUNT_XY[1], M.MOUNT_HEIGHT + 0.340])


@pytest.fixture(scope="module")
def coarse():
    return R.compute_reach(workers=2, **COARSE)


def test_map_is_non_empty_and_valid(coarse):
    coarse.validate()
    assert len(coarse.cells) > 50
    assert set(np.round(coarse.tested_cells[:, 2], 6)) == {0.95, 1.05}
    assert coarse.z_min == 0.95 and coarse.z_max == 1.05 and coarse.robot == M.ROBOT_NAME


def test_every_cell_is_verified_by_ik_and_fk(coarse):
    for axis in R.pen_axes(coarse.cone_deg):
        axes = np.tile(axis, (len(coarse.cells), 1))
        res = ik.solve_pen_poses((0, 0, 0), coarse.cells, axes)
        assert res.ok.all()
        pos, got_axis = ik.forward_kinematics(res.q)
        assert np.linalg.norm(pos - coarse.cells, axis=1).max() < 2e-3
        assert np.all(np.einsum("ij,ij->i", got_axis, axes) > math.cos(math.radians(2)))


def test_cells_respect_the_arm_shell(coarse):
    # pen tip at most 0.8 (shoulder->wrist) + 0.126 + 0.12 m from the shoulder; nothing beyond 1.3 m
    d = np.linalg.norm(coarse.cells - SHOULDER, axis=1)
    assert d.max() <= 0.8 + 0.246 + 1e-6
    far = np.linalg.norm(coarse.tested_cells - SHOULDER, axis=1) > 1.3
    assert far.any() and not any(np.isclose(coarse.cells[:, None], coarse.tested_cells[far][None]).all(-1).any(0))
    # and the forward reach at shoulder height is close to the analytic 1.046 m
    row = coarse.cells[(np.abs(coarse.cells[:, 1]) < 1e-9)]
    assert 0.9 <= row[:, 0].max() <= 1.046


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_unreachable_cells_really_fail(coarse):
    tested = {tuple(np.round(c, 6)) for c in coarse.tested_cells}
    reached = {tuple(np.round(c, 6)) for c in coarse.cells}
    missing = np.array(sorted(tested - reached))
    near = missing[np.linalg.norm(missing - SHOULDER, axis=1) < 1.1]     # not trivially out of reach
    ok_all = np.ones(len(near), dtype=bool)
    for axis in R.pen_axes(coarse.cone_deg):
        res = ik.solve_pen_poses((0, 0, 0), near, np.tile(axis, (len(near), 1)), restarts=12, seed=7)
        ok_all &= res.ok
    assert ok_all.mean() < 0.1        # a different seed with more restarts rarely finds more


def test_coverage_circle_is_inside_the_reachable_projection(coarse):
    res = coarse.resolution
    assert coarse.base_radius == pytest.approx(0.5 * math.hypot(0.96, 0.79) + 0.05)
    assert coarse.coverage_radius > 0.2
    levels = np.unique(np.round(coarse.tested_cells[:, 2], 6))
    cols = {}
    for c in coarse.cells:
        cols.setdefault((round(c[0] / res), round(c[1] / res)), set()).add(round(c[2], 6))
    full = {k for k, v in cols.items() if len(v) == len(levels)}
    # every grid column inside C and outside B is reachable at every height
    g = np.arange(-20, 21)
    X, Y = np.meshgrid(g, g, indexing="ij")
    xy = np.column_stack([X.ravel(), Y.ravel()]) * res
    inside = (np.hypot(xy[:, 0] - coarse.coverage_offset, xy[:, 1]) <= coarse.coverage_radius) & \
             (np.hypot(xy[:, 0], xy[:, 1]) > coarse.base_radius)
    assert inside.any()
    for x, y in xy[inside]:
        assert (round(x / res), round(y / res)) in full
    # maximal: some column within half a cell beyond C's edge (outside B) is not fully reachable
    ring = (np.abs(np.hypot(xy[:, 0] - coarse.coverage_offset, xy[:, 1]) - coarse.coverage_radius - res / 2) < 1e-6) & \
           (np.hypot(xy[:, 0], xy[:, 1]) > coarse.base_radius)
    assert any((round(x / res), round(y / res)) not in full for x, y in xy[ring])


def test_coverage_circle_on_a_synthetic_map():
    # reachable: the disk of radius 1.0 about (0.5, 0): C must be centred there with r ~ 1 - res/2
    res = 0.05
    g = np.arange(-40, 41) * res
    X, Y = np.meshgrid(g, g, indexing="ij")
    xy = np.column_stack([X.ravel(), Y.ravel()])
    tested = np.column_stack([xy, np.full(len(xy), 1.0)])
    flags = np.hypot(xy[:, 0] - 0.5, xy[:, 1]) <= 1.0 + 1e-9
    offset, radius = R.coverage_circle(tested, flags, res, b_radius=0.3)
    assert offset == pytest.approx(0.5, abs=res)
    assert 1.0 - res <= radius <= 1.0


def test_lens_area():
    assert R._lens_area(1.0, 1.0, 3.0) == 0.0
    assert R._lens_area(1.0, 0.5, 0.2) == pytest.approx(math.pi * 0.25)
    # two unit circles one radius apart: 2*pi/3 - sqrt(3)/2
    assert R._lens_area(1.0, 1.0, 1.0) == pytest.approx(2 * math.pi / 3 - math.sqrt(3) / 2)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_deterministic_and_independent_of_workers(coarse):
    again = R.compute_reach(workers=1, **COARSE)
    np.testing.assert_array_equal(again.cells, coarse.cells)
    assert (again.coverage_radius, again.coverage_offset) == (coarse.coverage_radius, coarse.coverage_offset)
    # two processes on a slice of the tested cells give the same flags as one
    cells = coarse.tested_cells[::4]
    one = R.reachable_cells(cells, workers=1, cone_deg=COARSE["cone_deg"])
    two = R.reachable_cells(cells, workers=2, min_chunk=1, cone_deg=COARSE["cone_deg"])
    np.testing.assert_array_equal(one, two)
    assert one.any() and not one.all()


def test_cache_hit_returns_the_same_map_and_corrupt_files_are_recomputed(tmp_path, monkeypatch, coarse):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path))
    calls = []

    def compute():
        calls.append(1)
        return coarse

    text = M.urdf_text()
    params = R.reach_parameters(pen_length=None, tip="pen_tip", safety=0.05, **COARSE)
    first, hit1 = cache.cached_reach(text, params, compute)
    second, hit2 = cache.cached_reach(text, params, compute)
    assert (hit1, hit2) == (False, True) and len(calls) == 1
    np.testing.assert_array_equal(second.cells, coarse.cells)
    assert second.coverage_radius == coarse.coverage_radius
    # another parameter set or robot text is another key
    assert cache.reach_key(text, params) != cache.reach_key(text + " ", params)
    assert cache.reach_key(text, params) != cache.reach_key(text, {**params, "cone_deg": 10.0})
    path = cache.reach_path(cache.reach_key(text, params))
    path.write_bytes(b"not hdf5")
    third, hit3 = cache.cached_reach(text, params, compute)
    assert not hit3 and len(calls) == 2
    assert A.load(path, A.Reach).cells.shape == coarse.cells.shape      # rewritten


def test_bad_parameters():
    with pytest.raises(UsageError):
        R.compute_reach(resolution=0.0, z_range=(1.0, 1.0))
    with pytest.raises(UsageError):
        R.compute_reach(resolution=0.1, z_range=(1.2, 1.0))
    with pytest.raises(ReachError, match="0.20 to 1.80"):
        R.compute_reach(resolution=0.1, z_range=(2.5, 3.0))


def test_height_levels_include_both_ends():
    np.testing.assert_allclose(R.height_levels((0.5, 0.62), 0.05), [0.5, 0.54, 0.58, 0.62])
    np.testing.assert_allclose(R.height_levels((1.0, 1.0), 0.05), [1.0])


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_own_urdf_without_base_joints_gives_the_same_map(tmp_path, coarse):
    # the built-in robot with its base joints frozen, loaded as "another arm" (no prefilter,
    # generic start posture): the maps must agree up to a few cells found from other starts
    import re

    text = M.urdf_text()
    for name in M.BASE_JOINTS:
        text = re.sub(rf'<joint name="{name}" type="\w+">', f'<joint name="{name}_frozen" type="fixed">', text)
    urdf = tmp_path / "arm_only.urdf"
    urdf.write_text(text)
    own = R.compute_reach(urdf=urdf, tip="pen_tip", workers=2, **COARSE)
    a = {tuple(np.round(c, 6)) for c in own.cells}
    b = {tuple(np.round(c, 6)) for c in coarse.cells}
    assert len(a ^ b) <= 0.03 * len(b)
    assert own.robot == str(urdf) and own.coverage_radius == pytest.approx(coarse.coverage_radius, abs=0.1)


def test_map_solutions_outside_b_are_free_of_self_collision(coarse):
    import pybullet as p

    cid = p.connect(p.DIRECT)
    try:
        h = M.load_robot(cid, flags=p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT)

        def contacts(q):
            M.set_arm(h, cid, q)
            p.performCollisionDetection(physicsClientId=cid)
            return [c for c in p.getContactPoints(h.body, h.body, physicsClientId=cid) if c[8] < -1e-4]

        assert contacts([0, 2.09, 0, -2.09, 0, 0, 0])          # the wrist folded into the riser: detected
        assert not contacts(M.REST_POSTURE)
        cells = coarse.cells[np.hypot(coarse.cells[:, 0], coarse.cells[:, 1]) > coarse.base_radius]
        for axis in R.pen_axes(coarse.cone_deg):
            res = ik.solve_pen_poses((0, 0, 0), cells, np.tile(axis, (len(cells), 1)))
            assert all(not contacts(q) for q in res.q[res.ok])
    finally:
        p.disconnect(cid)
