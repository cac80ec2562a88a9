"""Simulated drawing: perturbed walls, metrics, and runs of tiny plans in pybullet."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.sim import experiments as E
from ssk_cli.sim import metrics as MX
from ssk_cli.sim import perturb as PT
from ssk_cli.sim.run import simulate

# two 5 cm strokes (horizontal, vertical) 6 cm apart, off the mesh edges
LINES = [((-0.03, 0.013), (0.02, 0.013)), ((0.037, -0.03), (0.037, 0.02))]


def tiny_plan(lines=LINES, cells=20):
    wall = E.grid_surface(1.0, 1.0, cells=cells)
    return E.single_base_plan(E.poses_on(wall, E.line_strokes(lines)))


# ---------------------------------------------------------------------------- pure parts
def test_deviation_field_amplitude_smooth_and_seeded():
    wall = E.grid_surface(1.0, 1.0, cells=30)
    d = PT.deviation_field(wall.vertices, 0.03, seed=5)
    assert np.abs(d).max() == pytest.approx(0.03)
    assert np.array_equal(d, PT.deviation_field(wall.vertices, 0.03, seed=5))
    assert not np.allclose(d, PT.deviation_field(wall.vertices, 0.03, seed=6))
    # smooth: neighbouring vertices (3.3 cm apart) differ by far less than the amplitude
    grid = d.reshape(31, 31)
    assert np.abs(np.diff(grid, axis=0)).max() < 0.3 * 0.03
    assert np.abs(np.diff(grid, axis=1)).max() < 0.3 * 0.03


def test_surface_deviation_of_a_shifted_plane_is_the_shift():
    wall = E.grid_surface(1.0, 1.0, cells=6)
    moved = PT.displace(wall, np.full(len(wall.vertices), 0.021))
    assert np.allclose(moved.vertices[:, 1], -0.021)       # along the normal (−y)
    assert PT.surface_deviation(wall, moved.vertices, moved.faces) == pytest.approx(0.021, abs=1e-9)
    bumped = PT.perturb_surface(wall, 0.04, seed=1)
    assert PT.surface_deviation(wall, bumped.vertices, bumped.faces) == pytest.approx(0.04, rel=1e-6)


def test_project_along_normals_onto_a_tilted_plane():
    # plane y = 0.2 z - 0.1 (tilted), lines from points on y = 0 along -y
    u = np.linspace(-1, 1, 5)
    X, Z = np.meshgrid(u, u)
    V = np.column_stack([X.ravel(), 0.2 * Z.ravel() - 0.1, Z.ravel()])
    F = np.array([[i * 5 + j, i * 5 + j + 1, (i + 1) * 5 + j + 1] for i in range(4) for j in range(4)]
                 + [[i * 5 + j, (i + 1) * 5 + j + 1, (i + 1) * 5 + j] for i in range(4) for j in range(4)])
    pts = np.array([[0.1, 0.0, 0.3], [-0.4, 0.0, -0.2]])
    hit = MX.project_along_normals(pts, np.tile([0.0, -1.0, 0.0], (2, 1)), V, F)
    assert np.allclose(hit, [[0.1, 0.2 * 0.3 - 0.1, 0.3], [-0.4, 0.2 * -0.2 - 0.1, -0.2]], atol=1e-7)


def test_point_polyline_distance_analytic():
    line = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    pts = np.array([[0.5, 0.3, 0], [1.2, 0.5, 0], [-0.3, 0.4, 0]])
    near = np.array([0, 2, 0])
    assert np.allclose(MX.point_polyline_distance(pts, line, near), [0.3, 0.2, 0.5])


def test_contact_ratio_counts_advance_while_in_contact():
    # run 0: 10 steps of 1 mm, contact lost on 3 of them; run 1: 5 steps of 2 mm, all in contact
    s0 = np.arange(1, 11) * 1e-3
    c0 = np.ones(10)
    c0[[2, 3, 7]] = 0
    s1 = np.arange(1, 6) * 2e-3
    trace = np.vstack([np.column_stack([np.zeros(10), np.ones(10), c0, np.zeros(10), s0]),
                       np.column_stack([np.zeros(5), np.ones(5), np.ones(5), np.ones(5), s1])])
    assert MX.contact_ratio(trace, 0.02) == pytest.approx((7e-3 + 10e-3) / 0.02)


# ---------------------------------------------------------------------------- simulations
@pytest.fixture(scope="module")
def flat_run():
    return simulate(tiny_plan())


@pytest.fixture(scope="module")
def bumpy_runs():
    plan = tiny_plan()
    return simulate(plan, perturb=0.03, seed=2), simulate(plan, perturb=0.03, seed=2, controller="position")


def test_flat_wall_force_on_target_and_ink_on_the_path(flat_run):
    run = flat_run.validate()
    assert run.force_mean == pytest.approx(2.5, abs=0.5)
    assert run.force_std < 0.6
    assert run.force_max < 10.0
    assert run.contact_ratio > 0.99
    assert run.ink_error_p95 < 2e-3
    # independent check of the ink error: the wall is the plane y = 0 and the strokes are lines
    ink = run.ink
    assert np.abs(ink[:, 1]).max() < 1e-3
    on_h = np.abs(ink[:, 2] - 1.013) < 2e-3
    on_v = np.abs(ink[:, 0] - 0.037) < 2e-3
    assert np.all(on_h | on_v)
    assert run.surface_deviation == 0.0
    assert run.real_time_factor > 0 and run.steps_per_second > 0


def test_pen_up_moves_leave_no_ink(flat_run):
    run = flat_run
    plan = run.plan
    # every ink point lies on a pen-down run, none on the pen-up travel between them
    horizontal = (run.ink[:, 2] > 1.013 - 2e-3) & (run.ink[:, 0] <= 0.02 + 2e-3)
    vertical = (np.abs(run.ink[:, 0] - 0.037) < 2e-3) & (run.ink[:, 2] <= 1.02 + 2e-3)
    assert np.all(horizontal | vertical)
    between = (run.ink[:, 0] > 0.023) & (run.ink[:, 0] < 0.034)
    assert not between.any()
    # ink times fall inside the pen-down parts of the force trace
    t_down = run.force_trace[:, 0]
    gaps = np.flatnonzero(np.diff(t_down) > 0.01)
    assert len(gaps) == 1                                   # two runs: one pen-up gap
    gap_lo, gap_hi = t_down[gaps[0]], t_down[gaps[0] + 1]
    assert not np.any((run.ink_time > gap_lo + 1e-9) & (run.ink_time < gap_hi - 1e-9))
    # ink_point is the nearest pose of the right run
    pos = plan.poses.position[run.ink_point]
    assert np.linalg.norm(pos - run.ink, axis=1).max() < 3e-3


def test_wall_with_model_error_is_still_drawn(bumpy_runs):
    imp, _ = bumpy_runs
    assert imp.surface_deviation == pytest.approx(0.03, rel=1e-6)
    assert imp.contact_ratio > 0.95
    assert imp.force_max < 10.0
    assert imp.ink_error_p95 < 2e-3
    # the ink lies on the simulated wall, not on the model
    d2 = __import__("igl").point_mesh_squared_distance(imp.ink, imp.true_vertices, imp.true_faces)[0]
    assert np.sqrt(d2).max() < 1e-3


def test_position_baseline_is_worse_under_model_error(bumpy_runs):
    imp, pos = bumpy_runs
    assert pos.controller == "position"
    lost = pos.contact_ratio < imp.contact_ratio - 0.3
    spiky = pos.force_max > 3 * imp.force_max or pos.force_std > 3 * imp.force_std
    assert lost or spiky


def test_same_seed_same_run():
    plan = tiny_plan(lines=[((0.0, 0.0), (0.012, 0.0))], cells=8)
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = simulate(plan, perturb=0.01, seed=7, check=False)
    assert not [w for w in caught if "touched the wall" in str(w.message)]   # pen-up moves stay clear
    b = simulate(plan, perturb=0.01, seed=7, check=False)
    for name in ("ink", "ink_force", "ink_time", "ink_point", "force_trace", "true_vertices"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    other = PT.perturb_surface(plan.poses.surface, 0.01, seed=8)
    assert not np.allclose(other.vertices, a.true_vertices)


def test_export_ply_and_csv(flat_run):
    from ssk_cli.sim.export_run import export_run

    ply = export_run(flat_run, "ply")[""].decode()
    head, body = ply.split("end_header\n")
    assert f"element vertex {len(flat_run.ink)}" in head
    rows = np.loadtxt(body.splitlines())
    assert np.allclose(rows[:, :3], flat_run.ink, atol=1e-6)
    assert np.allclose(rows[:, 6], flat_run.ink_force, atol=1e-4)
    csv = export_run(flat_run, "csv")[""].decode().splitlines()
    assert csv[0] == "x,y,z,force,time,point" and len(csv) == len(flat_run.ink) + 1
    from ssk_cli.errors import UsageError

    with pytest.raises(UsageError):
        export_run(flat_run, "obj")


def test_render_views_and_gap_marking(flat_run):
    import matplotlib

    matplotlib.use("Agg")
    from ssk_cli.render.run import gap_segments, ink_uv, render_run

    assert len(gap_segments(flat_run)) == 0
    # drop the ink of the second half of the vertical stroke: its poses become a marked gap
    plan = flat_run.plan
    second = plan.sequence[1]
    mid = (second[1] + second[2]) // 2
    keep = flat_run.ink_point < mid
    holed = flat_run.replace(ink=flat_run.ink[keep], ink_force=flat_run.ink_force[keep],
                             ink_time=flat_run.ink_time[keep], ink_point=flat_run.ink_point[keep],
                             ink_error=flat_run.ink_error[keep])
    gaps = gap_segments(holed)
    assert len(gaps) >= (second[2] - mid) - 2
    assert np.allclose(gaps[:, :, 0], 0.037, atol=1e-9)
    # UV of the ink on the flat wall is (x, z - 1) exactly
    uv = ink_uv(flat_run)
    assert np.allclose(uv, flat_run.ink[:, [0, 2]] - [0.0, 1.0], atol=1e-6)
    for view in (None, "uv", "force"):
        fig = render_run(holed, view=view)
        assert fig.axes
        matplotlib.pyplot.close(fig)


def test_cell_shape_of_known_grids():
    # a 3x3-corner grid of 2 x 1 rectangles: aspect 2, right angles; then a sheared grid
    i, j = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    rect = np.stack([2.0 * j, np.zeros_like(j, float), 1.0 * i], axis=-1).astype(float)
    aspect, angles = E.cell_shape(rect)
    assert np.allclose(aspect, 2.0) and np.allclose(angles, np.pi / 2)
    sheared = rect.copy()
    sheared[..., 0] += 1.0 * i                               # x += z: 45° shear
    aspect, angles = E.cell_shape(sheared)
    assert np.allclose(np.sort(angles, axis=1), [[np.pi / 4, np.pi / 4, 3 * np.pi / 4, 3 * np.pi / 4]] * 4)
    assert np.allclose(aspect, 2.0 / np.sqrt(2.0))


def test_hemisphere_grid_experiment_small():
    """The §VIII-D pipeline (LSCM unwrap, place, simulate, measure) on a 2 x 2 grid."""
    res = E.hemisphere_grid_experiment(cells=2, width=0.12)
    run = res["run"]
    assert res["hausdorff_relative"] == pytest.approx(0.035, rel=1e-6)
    assert res["cells_measured"] >= 3                      # a corner may lie in an ink gap
    assert run.contact_ratio > 0.9
    # the inked cells keep the planned shape better than the paper's physical robot did
    assert res["aspect_deviation"] < res["paper"]["aspect_deviation"]
    assert res["angle_deviation"] < res["paper"]["angle_deviation"]


def test_multi_base_plan_from_the_coverage_planner():
    """A plan of the real planner (two base poses, base_path between them) is driven and drawn."""
    from ssk_cli.plan.cover import plan_cover
    from ssk_cli.robot.reach import cached_reach

    wall = E.grid_surface(2.4, 0.8, cells=30)
    lines = [((-0.9, 0.013), (-0.87, 0.013)), ((0.86, -0.01), (0.9, -0.01))]
    poses = E.poses_on(wall, E.line_strokes(lines))
    reach, _ = cached_reach(z_range=(0.95, 1.05))
    plan, _ = plan_cover(poses, reach, coverage="slab", universe="drawing", seed=0)
    assert len(plan.base_pose) == 2
    run = simulate(plan)
    assert run.contact_ratio > 0.99
    drawn = plan.poses.stroke[run.ink_point]
    assert set(drawn.tolist()) == {0, 1}
    from ssk_cli.plan.motion import Motion

    assert run.sim_time > np.linalg.norm(np.diff(plan.base_pose[:, :2], axis=0)) / Motion().base_speed
    # each stroke's ink is where it was planned, 1.8 m apart: the base really drove between them
    for s, x0 in ((0, -0.9), (1, 0.86)):
        xs = run.ink[drawn == s, 0]
        assert xs.min() > x0 - 2e-3 and xs.max() < x0 + 0.04 + 2e-3


def test_cover_and_simulate_agree_on_what_is_reachable():
    """One IK decides: on a wall wider than the arm reaches, cover's IK verification and
    simulate's reach check accept exactly the same poses, and a second method (forward
    kinematics of the joints the IK found) confirms the accepted ones."""
    from ssk_cli.errors import ReachError
    from ssk_cli.plan import assign as AS
    from ssk_cli.plan import cover as C
    from ssk_cli.robot import ik
    from ssk_cli.sim.run import check_reach, unreachable_poses

    surface = E.grid_surface(2.4, 0.6, cells=12)
    lines = E.line_strokes([((-1.15, 0.1), (1.15, 0.1)), ((-1.15, -0.15), (1.15, -0.15))], spacing=0.05)
    plan = E.single_base_plan(E.poses_on(surface, lines))
    poses, n = plan.poses, len(plan.poses.position)
    ok, q_of = AS.verify_by_ik(poses, plan.base_pose, np.zeros(n, np.int64), np.arange(n), C._ik_solver(),
                               C._ik_options(plan.reach), plan.seed)
    bad_sim = unreachable_poses(plan)[0]
    assert 0 < ok.sum() < n                               # a real mix of reachable and not
    assert (np.flatnonzero(~ok) == bad_sim).all()
    # the middle of the wall (in front of the base) is reachable, its far ends are not
    x = poses.position[:, 0]
    assert ok[np.abs(x) < 0.3].all() and not ok[np.abs(x) > 1.1].any()
    # the accepted joints put the pen on its pose (FK, independent of the solver's own errors)
    good = np.flatnonzero(ok)
    tip, axis = ik.forward_kinematics(np.array([q_of[(0, int(i))] for i in good]), plan.base_pose[0])
    assert np.abs(tip - poses.position[good]).max() < 2e-3
    assert np.min(np.einsum("ij,ij->i", axis, -poses.normal[good])) > np.cos(np.radians(3))
    with pytest.raises(ReachError, match="cannot reach"):
        check_reach(plan)
    inner = plan.replace(sequence=np.array([[0, i, i, 0] for i in good]), point_base=np.where(ok, 0, -1))
    check_reach(inner)                                    # only accepted poses: no error


def test_simulate_drives_the_lift_between_visits():
    """A second visit on a lift 0.3 m up draws its line 0.3 m higher on the plane: pybullet inks
    it where planned, and the simulated clock matches the motion model's timeline, whose lift
    move is 1.875 · 0.3 / 0.05 + 0.5 s (without a lift joint in the world, or without the move,
    the clock would fall 11.75 s short)."""
    from ssk_cli.plan import motion as M
    from tests.unit.test_export_ros import two_visit_plan

    plan = two_visit_plan()
    raised = plan.point_base == 1
    plan.poses.position[raised, 2] += 0.3
    plan.base_lift, plan.lift_max = np.array([0.0, 0.3]), 0.5
    run = simulate(plan, seed=0)
    _, timeline = M.plan_motion(plan)
    assert timeline.by_kind()["lift_axis"] == pytest.approx(1.875 * 0.3 / 0.05 + 0.5)
    # measured 119.0 s simulated vs 117.7 s in the timeline (1.1 %: the posture-following slow-downs
    # are not in the model); the goal of issue 12 is 10 %
    assert run.sim_time == pytest.approx(timeline.total, rel=0.02)
    on_raised = raised[run.ink_point]
    assert on_raised.sum() > 100
    assert np.abs(run.ink[on_raised] - plan.poses.position[run.ink_point[on_raised]]).max() < 2e-3
