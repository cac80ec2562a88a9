"""3-D coverage: the reach table, its lookup, the lift and the 3-D cover (issue 13).

Truths: analytic geometry of the table's coordinates, the exact IK (``robot.ik``) for what the
table claims, pybullet's forward kinematics of the generated lift URDF, brute-force minima.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli.errors import ReachError, UsageError
from ssk_cli.plan import coverage3d as C
from ssk_cli.robot import ik, lift, model
from ssk_cli.robot import reach_table as RT
from tests.unit.test_cover import make_poses, make_wall, polyline


# the stock 3-D reach table built once per test run (tests/conftest.py stock_table)
pytestmark = pytest.mark.usefixtures("stock_table")


@pytest.fixture(scope="module")
def table() -> RT.ReachTable:
    reach, _ = RT.cached_table_reach()
    return RT.from_reach(reach)


def test_node_targets_and_relative_coordinates_are_inverse():
    z, d, a, e = np.array([0.5, 1.2]), np.array([0.6, 0.9]), np.radians([-30.0, 0, 45]), np.radians([-15.0, 20])
    mount = np.array([0.1, -0.05])
    pos, axes = RT.node_targets(z, d, a, e, mount)
    Z, D, P, E = np.meshgrid(z, d, a, e, indexing="ij")
    # geometry of the nodes: the tip on the mount's +x bearing at distance d, unit pen axes at
    # elevation e whose horizontal part is a from the bearing
    assert np.allclose(pos[:, 0] - mount[0], D.ravel()) and np.allclose(pos[:, 1], mount[1])
    assert np.allclose(np.linalg.norm(axes, axis=1), 1.0)
    assert np.allclose(np.arcsin(axes[:, 2]), E.ravel()) and np.allclose(np.arctan2(axes[:, 1], axes[:, 0]), P.ravel())
    # the same nodes seen from a moved, turned and lifted base come back as their table coordinates
    base = np.array([3.0, -2.0, 0.7])
    h = 0.35
    c, s = math.cos(base[2]), math.sin(base[2])
    R = np.array([[c, -s], [s, c]])
    world = np.column_stack([pos[:, :2] @ R.T + base[:2], pos[:, 2] + h])
    world_axes = np.column_stack([axes[:, :2] @ R.T, axes[:, 2]])
    zz, dd, pp, bb, bearing = RT.relative_coordinates(world, world_axes, base, h, mount)
    assert np.allclose(zz, Z.ravel()) and np.allclose(dd, D.ravel())
    assert np.allclose(pp, P.ravel()) and np.allclose(bb, E.ravel())
    mx = mount @ R.T + base[:2]
    expect = np.arctan2(world[:, 1] - mx[1], world[:, 0] - mx[0]) - base[2]
    assert np.allclose(np.cos(bearing - expect), 1.0)


def test_block_margin_is_the_minimum_over_each_cells_height_distance_corners():
    rng = np.random.default_rng(1)
    m = rng.random((4, 3, 5, 2))
    block = RT.block_margin(m)
    assert block.shape == (3, 2, 5, 2)
    for idx in [(0, 0, 0, 0), (2, 1, 3, 1), (1, 0, 4, 0)]:
        corners = [m[idx[0] + a, idx[1] + b, idx[2], idx[3]] for a in (0, 1) for b in (0, 1)]
        assert block[idx] == pytest.approx(min(corners))


def test_table_height_band_matches_exact_ik(table):
    """At 0.45 m from the mount with the pen horizontal, the table's band ends are reachable by
    IK and 10 cm beyond them is not (the issue measured about 0.40-1.75 m)."""
    chain = ik.arm_chain()
    k = int(np.argmin(np.abs(table.distance - 0.45)))
    p0, e0 = int(np.argmin(np.abs(table.azimuth))), int(np.argmin(np.abs(table.elevation)))
    hit = np.flatnonzero(table.ok[:, k, p0, e0])
    lo, hi = table.z[hit[0]], table.z[hit[-1]]
    assert 0.3 <= lo <= 0.5 and 1.65 <= hi <= 1.85
    d = table.distance[k]
    targets = np.array([[d, 0, lo], [d, 0, hi], [d, 0, lo - 0.1], [d, 0, hi + 0.1]])
    res = ik.solve_in_base(chain, targets, np.tile([1.0, 0, 0], (4, 1)), restarts=12, seed=3)
    assert res.ok.tolist() == [True, True, False, False]


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_what_the_table_covers_exact_ik_reaches(table):
    """Random wall points and base poses (lifted too): of the pairs the table covers, exact IK
    solves at least 97 %; of those it refuses with a zero margin deep inside, IK mostly fails."""
    rng = np.random.default_rng(7)
    n = 400
    pts = np.column_stack([rng.uniform(-0.6, 0.6, n), np.zeros(n), rng.uniform(0.2, 2.6, n)])
    normals = np.tile([0.0, -1.0, 0.0], (n, 1))
    tilt = rng.uniform(-0.4, 0.4, n)
    normals = np.column_stack([np.zeros(n), -np.cos(tilt), np.sin(tilt)])
    model_ = C.Coverage3D.build(table, 0.67, (0.0, 1.0))
    base = np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-0.95, -0.6, n),
                            math.pi / 2 + rng.uniform(-0.5, 0.5, n), rng.uniform(0.0, 1.0, n)])
    ok, _ = model_.covers(pts, -normals, base)
    assert 40 < ok.sum() < n - 40
    solved = np.array([bool(lift.solve_lifted(b, p[None], -nn[None], restarts=8).ok[0])
                       for b, p, nn in zip(base, pts, normals)])
    assert solved[ok].mean() >= 0.97
    assert solved[~ok].mean() < 0.5


def test_lift_urdf_moves_the_tip_up_by_the_lift_in_pybullet():
    from ssk_cli.sim.world import import_pybullet

    p = import_pybullet()
    path = lift.lift_urdf_path((0.0, 1.0))
    client = p.connect(p.DIRECT)
    try:
        handle = model.load_robot(client, urdf=path)
        assert handle.lift_joint >= 0 and len(handle.arm_joints) == 7
        q = np.array([0.3, 0.7, -0.2, -1.4, 0.4, 0.8, 0.1])
        model.set_base(handle, client, (1.0, -2.0, 0.4))
        model.set_arm(handle, client, q)
        tips = []
        for h in (0.0, 0.62):
            p.resetJointState(handle.body, handle.lift_joint, h, physicsClientId=client)
            tips.append(model.tip_pose(handle, client)[0])
    finally:
        p.disconnect(client)
    assert np.allclose(tips[1] - tips[0], [0, 0, 0.62], atol=1e-9)
    stock, _ = ik.forward_kinematics(q[None], (1.0, -2.0, 0.4))
    assert np.allclose(tips[0], stock[0], atol=1e-6)
    assert ik.arm_chain(str(path)).dof == 7        # the lift is not an arm joint for the IK


def test_solve_lifted_reaches_the_target_with_the_arm_raised():
    target = np.array([[0.1, 0.0, 2.3]])
    base = (0.0, -0.7, math.pi / 2, 0.9)
    res = lift.solve_lifted(base, target, [[0.0, 1.0, 0.0]])
    assert res.ok[0]
    tip, axis = ik.forward_kinematics(res.q, base[:3])
    assert np.allclose(tip[0] + [0, 0, 0.9], target[0], atol=2e-3) and axis[0] @ [0, 1, 0] > 0.999
    assert not lift.solve_lifted(base[:3], target, [[0.0, 1.0, 0.0]]).ok[0]


@pytest.mark.parametrize("travel,fragment", [((0.0, 0.0), "empty"), ((1.0, 0.5), "empty"),
                                             ((-0.2, 1.0), "below"), ((0.0, 9.0), "taller")])
def test_bad_lift_travel(travel, fragment):
    with pytest.raises(UsageError, match=fragment):
        lift.check_lift(travel)


def test_a_point_above_arm_and_lift_is_refused_with_the_reachable_band(table):
    model_ = C.Coverage3D.build(table, 0.67, (0.0, 1.0))
    lo, hi = table.height_band(0.0)
    pts = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, hi + 1.0 + 0.2]])
    normals = np.tile([0.0, -1.0, 0.0], (2, 1))
    with pytest.raises(ReachError, match=f"{lo:.2f}..{hi + 1.0:.2f} m with the lift at 0..1 m"):
        C.check_reachable(model_, pts, normals, (0.0, 1.0))
    C.check_reachable(model_, pts[:1], normals[:1], (0.0, 1.0))


def test_candidates_keep_clear_of_the_wall_and_cover_what_they_claim(table):
    from scipy.spatial import cKDTree

    wall = make_wall("wave", length=4.0, height=2.6)
    model_ = C.Coverage3D.build(table, 0.67, (0.0, 1.0))
    band = (wall.vertices[:, 2] > 0.5) & (wall.vertices[:, 2] < 2.5)
    pts, nrm, _ = model_.targets(wall.vertices[band], wall.vertex_normals[band])
    tree = cKDTree(wall.vertices[:, :2])
    cands = C.sample_candidates(model_, pts, nrm, tree, 300, np.random.default_rng(0))
    assert len(cands.members) > 50
    assert np.all(tree.query(cands.base[:, :2])[0] >= 0.67)
    assert np.all((cands.base[:, 3] >= 0) & (cands.base[:, 3] <= 1.0))
    for k in range(0, len(cands.members), 17):
        ok, _ = model_.covers(pts, -nrm, cands.base[k])
        assert np.array_equal(np.flatnonzero(ok), cands.members[k])
    # heights above the stock arm's reach are covered only by lifted candidates
    high = np.flatnonzero(pts[:, 2] > table.height_band(0.0)[1] + 0.05)
    for k, m in enumerate(cands.members):
        if np.intersect1d(m, high).size:
            assert cands.base[k, 3] > 0


def test_a_mural_taller_than_the_stock_reach_plans_with_the_lift_and_every_pose_verified(table):
    import dataclasses

    from ssk_cli.plan.cover import plan_cover

    wall = make_wall("plane", length=3.0, height=2.8)
    strokes = [polyline([(0.4, 0.55), (1.2, 0.55)]), polyline([(0.6, 2.4), (1.4, 2.45)]),
               polyline([(2.0, 0.6), (2.0, 2.35)])]
    poses = make_poses(wall, strokes)
    reach, _ = RT.cached_table_reach()
    reach = dataclasses.replace(reach, z_min=0.5, z_max=2.5)
    with pytest.raises(ReachError, match="`lift`"):
        plan_cover(poses, reach, coverage="3d", universe="drawing")
    plan, info = plan_cover(poses, reach, coverage="3d", lift=(0.0, 1.0), universe="drawing", solver="ilp")
    assert plan.reachable_fraction == 1.0 and np.all(plan.point_base >= 0)
    assert plan.base_lift is not None and plan.base_lift.max() > 0.3 and plan.lift_max == 1.0
    assert info["cover_size"] <= info["greedy_size"]
    # independent check: exact IK of every pose from its base at its lift, then FK back
    for j, (b, h) in enumerate(zip(plan.base_pose, plan.base_lift)):
        idx = np.flatnonzero(plan.point_base == j)
        res = lift.solve_lifted((*b, h), poses.position[idx], -poses.normal[idx], seed=1)
        assert res.ok.all()
        tip, _ = ik.forward_kinematics(res.q, b)
        assert np.allclose(tip + [0, 0, h], poses.position[idx], atol=2.5e-3)


def test_table_margin_is_scipys_euclidean_distance_transform():
    from scipy.ndimage import distance_transform_edt

    rng = np.random.default_rng(3)
    for shape in [(9,), (7, 11), (6, 5, 4, 3)]:
        mask = np.pad(rng.random(shape) < 0.75, 1)
        assert np.allclose(RT.edt(mask), distance_transform_edt(mask))


def test_a_point_is_covered_with_offsets_only_when_the_offset_tips_are_covered(table):
    rng = np.random.default_rng(11)
    n = 3000
    pts = np.column_stack([rng.uniform(-0.6, 0.6, n), np.zeros(n), rng.uniform(0.3, 1.9, n)])
    normals = np.tile([0.0, -1.0, 0.0], (n, 1))
    base = np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-1.0, -0.5, n),
                            math.pi / 2 + rng.uniform(-0.4, 0.4, n), np.zeros(n)])
    plain = C.Coverage3D.build(table, 0.67)
    offsets = (-0.05, 0.05, 0.07)
    strict = C.Coverage3D.build(table, 0.67, offsets=offsets)
    ok_strict, _ = strict.covers(pts, -normals, base)
    expected = plain.covers(pts, -normals, base)[0]
    for s in offsets:     # the tip s m along the normal (toward the robot)
        expected &= plain.covers(pts + s * normals, -normals, base)[0]
    assert np.array_equal(ok_strict, expected)
    assert 100 < ok_strict.sum() < plain.covers(pts, -normals, base)[0].sum()


def test_a_lift_never_costs_base_poses_the_stock_mount_would_not(table):
    """A drawing the stock arm reaches: with a lift (travel holding 0) the cover picks from the
    stock candidates too, so the exact cover is no larger than without the lift."""
    import dataclasses

    from ssk_cli.plan.cover import plan_cover

    wall = make_wall("plane", length=4.0, height=2.0)
    strokes = [polyline([(0.3, 0.7), (3.6, 0.75)]), polyline([(0.4, 1.4), (3.5, 1.35)]),
               polyline([(1.0, 0.6), (1.1, 1.5)]), polyline([(2.9, 0.6), (2.8, 1.5)])]
    poses = make_poses(wall, strokes)
    reach, _ = RT.cached_table_reach()
    reach = dataclasses.replace(reach, z_min=0.5, z_max=1.6)
    stock, s_info = plan_cover(poses, reach, coverage="3d", universe="drawing", solver="ilp", seed=3)
    lifted, l_info = plan_cover(poses, reach, coverage="3d", universe="drawing", solver="ilp", seed=3,
                                lift=(0.0, 1.0))
    assert lifted.reachable_fraction == 1.0 and stock.reachable_fraction == 1.0
    assert l_info["cover_size"] <= s_info["cover_size"]
    assert lifted.distinct_bases() <= stock.distinct_bases()


def test_coverage_of_tests_only_pairs_in_reach_and_equals_every_pair_tested(table):
    """The KD-tree pruned coverage matrix against covers() of every (point, base) pair."""
    wall = make_wall("wave", length=6.0, height=2.6)
    model_ = C.Coverage3D.build(table, 0.67, (0.0, 1.0), offsets=(-0.05, 0.05, 0.07))
    from scipy.spatial import cKDTree

    band = (wall.vertices[:, 2] > 0.4) & (wall.vertices[:, 2] < 2.5)
    pts, nrm = wall.vertices[band], wall.vertex_normals[band]
    cands = C.sample_candidates(model_, pts, nrm, cKDTree(wall.vertices[:, :2]), 80, np.random.default_rng(1))
    ok, marg = model_.coverage_of(pts, nrm, cands.base)
    assert ok.any() and not ok.all()
    for k in range(len(cands.base)):
        want, m = model_.covers(pts, -nrm, cands.base[k])
        assert np.array_equal(ok[:, k], want)
        assert np.allclose(marg[:, k], m, rtol=1e-6)
    rows, owner = C.pairs_in_reach(model_, pts, cands.base)
    assert len(rows) < 0.5 * len(pts) * len(cands.base)       # the pruning prunes
