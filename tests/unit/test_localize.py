"""Re-localisation against the wall model (sim/localize) and seam errors (sim/seams)."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import LocalizationError
from ssk_cli.sim import experiments as E
from ssk_cli.sim import localize as L
from ssk_cli.sim import registration as RG
from ssk_cli.sim import seams as SM

PLANNED = np.array([0.0, -0.80, np.pi / 2])          # facing the wall at y ~ 0 (base +x = world +y)


def wave(X, Z):
    return 0.08 * np.cos(2 * np.pi * X / 1.2)


def column_depth(X, Z, radius=0.6):
    """A half column of ``radius`` m (axis x = 0, y = radius) standing out of a flat wall at
    y = radius; the corners where it meets the wall break the column's own rotational symmetry
    (a column alone cannot fix sliding around its axis, see the plane test)."""
    return radius - np.sqrt(np.maximum(radius ** 2 - X ** 2, 0.0))


def scan(wall, true_pose, sensor=L.Sensor(), seed=0):
    with L.Scanner(wall.vertices, wall.faces) as scanner:
        return scanner.scan(true_pose, sensor, np.random.default_rng(seed))


# ---------------------------------------------------------------------------- frames
def test_pose_matrix_is_rpy_and_correction_maps_believed_to_true():
    X = L.pose_matrix((0.1, 0.2, 0.3, 0.0, np.pi / 2, 0.0))
    assert np.allclose(X[:3, :3] @ [1, 0, 0], [0, 0, -1])          # pitch +90° looks straight down
    assert np.allclose(X[:3, 3], [0.1, 0.2, 0.3])
    true, believed = np.array([0.3, -0.1, 0.2]), np.array([0.28, -0.05, 0.17])
    C = L.correction(true, believed)
    # a target the robot places at base-frame point b (computed from the believed pose) lands at
    # T(true) b in the world
    b = np.array([0.7, 0.05, 1.1, 1.0])
    aimed = L.base_matrix(believed) @ b
    assert np.allclose(C @ aimed, L.base_matrix(true) @ b)
    assert np.allclose(L.correction(true, true), np.eye(4))
    pos, nrm, q = L.move_poses(C, aimed[None, :3], np.array([[0.0, -1.0, 0.0]]), np.array([[0.0, 0.0, 0.0, 1.0]]))
    from ssk_cli.geometry import quat_to_matrix

    assert np.allclose(quat_to_matrix(q[0]), C[:3, :3]) and np.allclose(nrm[0], C[:3, :3] @ [0, -1, 0])


def test_base_errors_are_seeded_and_have_the_asked_spread():
    e = L.draw_base_errors(4000, 0.03, 2.0, seed=3)
    assert np.array_equal(e, L.draw_base_errors(4000, 0.03, 2.0, seed=3))
    assert not np.array_equal(e, L.draw_base_errors(4000, 0.03, 2.0, seed=4))
    assert e[:, :2].std() == pytest.approx(0.03, rel=0.05)
    assert np.degrees(e[:, 2]).std() == pytest.approx(2.0, rel=0.05)
    assert not L.draw_base_errors(5, 0.0, 0.0, seed=1).any()


# ---------------------------------------------------------------------------- registration
@pytest.mark.parametrize("depth", [wave, column_depth], ids=["wave", "column"])
def test_registration_recovers_a_known_pose_on_a_curved_wall(depth):
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=60, depth=depth)
    true = PLANNED + [0.031, -0.022, np.radians(2.0)]
    loc = L.register(scan(wall, true), L.WallModel(wall.vertices, wall.faces), PLANNED)
    assert loc.constrained.all()
    assert np.hypot(*(loc.pose[:2] - true[:2])) < 3e-4
    assert abs(loc.pose[2] - true[2]) < np.radians(0.02)
    assert 0.7e-3 < loc.residual_rms < 1.3e-3             # the simulated 1 mm range noise
    assert loc.inliers > 0.9 * loc.points


def test_a_plane_whose_ends_are_out_of_view_leaves_sliding_along_it_unconstrained():
    wall = E.grid_surface(8.0, 2.0, centre=(0.0, 0.0, 1.0), cells=40)      # ends 4 m away: out of view
    true = PLANNED + [0.04, -0.02, np.radians(1.5)]
    loc = L.register(scan(wall, true), L.WallModel(wall.vertices, wall.faces), PLANNED)
    assert np.count_nonzero(loc.constrained) == 2 and loc.fixed_by.count("shape") == 2
    (free,) = loc.unconstrained
    assert abs(free[0]) == pytest.approx(1.0, abs=1e-6)     # world x: along the wall
    assert loc.pose[0] == pytest.approx(PLANNED[0], abs=1e-9)   # kept from odometry, not made up
    assert loc.pose[1] == pytest.approx(true[1], abs=3e-4)      # distance to the wall: fixed
    assert loc.pose[2] == pytest.approx(true[2], abs=np.radians(0.02))
    assert "sliding along" in loc.describe_unconstrained()
    (edge,) = loc.edges
    assert edge["fixed"] is False and edge["lo"] is None and edge["hi"] is None   # no edge bounds it


@pytest.mark.parametrize("slide", [0.021, -0.017, 0.035])
def test_a_plane_with_its_end_in_view_is_fixed_by_the_end(slide):
    """The base 40 cm from the wall's end at x = 1.5: the rays that hit the wall and those that went
    past its end onto the floor behind bracket the slide along the wall (analytic truth: the base's
    true x)."""
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=30)
    planned = np.array([1.1, -0.80, np.pi / 2])
    true = planned + [slide, -0.02, np.radians(1.5)]
    loc = L.register(scan(wall, true), L.WallModel(wall.vertices, wall.faces), planned)
    assert loc.constrained.all() and loc.fixed_by == ["edge", "shape", "shape"]
    assert abs(loc.pose[0] - true[0]) < 1e-3                  # the slide recovered to < 1 mm
    assert np.hypot(*(loc.pose[:2] - true[:2])) < 1e-3 and abs(loc.pose[2] - true[2]) < np.radians(0.02)
    (edge,) = loc.edges
    # the bracket holds the true slide (within the 0.1 mm the fixed directions are known to)
    assert edge["lo"] - 1e-4 <= slide <= edge["hi"] + 1e-4 and edge["hi"] - edge["lo"] <= 2e-3
    # the same scan without its readings past the end (only the wall's own points): the end is
    # seen from one side only, so it bounds the slide on one side and fixes nothing
    points = scan(wall, true)
    world = RG._to_world(RG._in_base(points, L.Sensor().pose), true)
    alone = L.register(points[(world[:, 1] < 0.01) & (world[:, 2] > 0.05)], L.WallModel(wall.vertices, wall.faces),
                       planned)
    assert not alone.constrained[0] and alone.fixed_by[0] == ""
    assert (alone.edges[0]["lo"] is None) != (alone.edges[0]["hi"] is None)


def test_a_wall_that_repeats_within_the_odometry_error_is_refused():
    """A 5 cm corrugation, odometry σ 3 cm: the scan lays on the wall equally well one period
    along, so the registration refuses and names the 5 cm and the direction along the wall."""
    V, F = E.corrugated_wall(period=0.05)
    true = PLANNED + [0.012, -0.02, np.radians(1.5)]
    with L.Scanner(V, F) as scanner:
        points = scanner.scan(true, L.Sensor(), np.random.default_rng(0))
    with pytest.raises(LocalizationError, match=r"equally well at two base poses 5\.0 cm apart along \(\+1\.00, [+-]0\.00\)"):
        L.register(points, L.WallModel(V, F), PLANNED, odometry=(0.03, 2.0))
    # the same scan from a prior 2 mm off, odometry trusted to 3 mm: the next period is outside the
    # search, and the registration finds the true pose (the corrugation fixes the slide)
    loc = L.register(points, L.WallModel(V, F), true + [-0.002, 0.0, 0.0], odometry=(0.003, 0.1))
    assert loc.constrained.all() and abs(loc.pose[0] - true[0]) < 5e-4


def test_the_floor_gives_the_sensors_height_and_tilt():
    """The mast sits 1 cm lower and pitched 1° more than declared; the floor the scan sees (the
    base 1.5 m from the wall) measures both, and the registration is not biased by them."""
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=60, depth=wave)
    planned = np.array([0.0, -1.5, np.pi / 2])
    true = planned + [0.031, -0.022, np.radians(2.0)]
    real = L.Sensor(pose=(-0.30, 0.0, 1.59, 0.0, 0.35 + np.radians(1.0), 0.0))
    loc = L.register(scan(wall, true, real), L.WallModel(wall.vertices, wall.faces), planned)
    assert loc.floor is not None and loc.floor.points > 1000
    assert loc.floor.height == pytest.approx(1.59, abs=2e-4)
    assert loc.floor.pitch == pytest.approx(real.pose[4], abs=np.radians(0.02)) and abs(loc.floor.roll) < 1e-3
    assert np.hypot(*(loc.pose[:2] - true[:2])) < 5e-4 and loc.residual_rms < 1.3e-3
    # no floor in the world: the declared mount is all there is, and the same error biases the pose
    with L.Scanner(wall.vertices, wall.faces, floor=False) as scanner:
        blind = L.register(scanner.scan(true, real, np.random.default_rng(0)),
                           L.WallModel(wall.vertices, wall.faces), planned)
    assert blind.floor is None and np.hypot(*(blind.pose[:2] - true[:2])) > 3e-3


def test_a_featureless_plane_seen_edge_on_is_refused():
    # a vertical line scanner sees the plane as one vertical line: only the distance is fixed
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=30)
    line = L.Sensor(fov_deg=(0.2, 60.0), rays=(2, 300))
    points = scan(wall, PLANNED, line)
    assert len(points) > 500
    with pytest.raises(LocalizationError, match="matches many base poses equally"):
        L.register(points, L.WallModel(wall.vertices, wall.faces), PLANNED)


def test_a_scan_that_misses_the_wall_is_refused():
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=30, depth=wave)
    away = PLANNED + [0.0, 0.0, np.pi]                     # the base turned its back to the wall
    points = scan(wall, away)                              # floor readings only
    with pytest.raises(LocalizationError, match="does not see the wall"):
        L.register(points, L.WallModel(wall.vertices, wall.faces), PLANNED)


# ---------------------------------------------------------------------------- seams
def _split_line(n=41):
    wall = E.grid_surface(1.0, 1.0, cells=10)
    poses = E.poses_on(wall, E.line_strokes([((-0.04, 0.0), (0.04, 0.0))]))
    return E.split_plan(poses, [(-0.1, -0.75, np.pi / 2), (0.1, -0.75, np.pi / 2)], split_x=0.0)


def test_seam_misalignment_of_synthetic_ink_is_its_shift():
    plan = _split_line()
    (a, b), = SM.seams(plan)
    P = plan.poses.position
    # ink every 0.5 mm along each half's planned path; half b moved 1 mm up (across the
    # horizontal line) and 2 mm to the right (a wider gap along it)
    ink, point = [], []
    for r, shift in ((a, np.zeros(3)), (b, np.array([0.002, 0.0, 0.001]))):
        first, last = plan.sequence[r, 1], plan.sequence[r, 2]
        x = np.arange(P[first, 0], P[last, 0] + 1e-9, 5e-4)
        pts = np.column_stack([x, np.full_like(x, P[first, 1]), np.full_like(x, P[first, 2])]) + shift
        ink.append(pts)
        point.append(np.clip(first + np.round((x - P[first, 0]) / 0.002).astype(int), first, last))
    step, gap = SM.seam_misalignment(plan, np.vstack(ink), np.concatenate(point), a, b)
    assert abs(step) == pytest.approx(1e-3, abs=1e-9)
    assert gap == pytest.approx(2e-3, abs=1e-9)
    assert SM.seam_errors(plan, np.vstack(ink), np.concatenate(point)) == pytest.approx([np.hypot(1e-3, 2e-3)])


def test_only_splits_between_base_visits_are_seams():
    plan = _split_line()
    assert len(SM.seams(plan)) == 1
    one = E.single_base_plan(plan.poses)
    assert SM.seams(one) == []


# ---------------------------------------------------------------------------- simulation
@pytest.fixture(scope="module")
def wave_split_plan():
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=60, depth=wave)
    # a horizontal and a diagonal stroke, each split at x = 0 between two base visits
    poses = E.poses_on(wall, E.line_strokes([((-0.06, 0.013), (0.06, 0.013)), ((-0.03, -0.04), (0.03, 0.03))]))
    return E.split_plan(poses, [(-0.12, -0.72, np.pi / 2), (0.12, -0.72, np.pi / 2)], split_x=0.0)


@pytest.fixture(scope="module")
def split_runs(wave_split_plan):
    from ssk_cli.sim.run import simulate

    return {(err, loc): simulate(wave_split_plan, base_error=err, localize=loc, seed=0)
            for err, loc in (((0.0, 0.0), False), ((0.0, 0.0), True), ((0.03, 2.0), False), ((0.03, 2.0), True))}


def test_localisation_without_base_error_leaves_the_run_as_it_was(split_runs):
    off, on = split_runs[(0.0, 0.0), False], split_runs[(0.0, 0.0), True]
    assert on.localized and not off.localized
    # the scans register each visit where the base stands, within the registration's residual ...
    found = np.abs(on.base_registered - on.base_true)
    assert found[:, :2].max() < 3e-4 and found[:, 2].max() < np.radians(0.02)
    assert on.localize_residual_max < 1.5e-3
    # ... and the drawing is the run without localisation
    assert np.array_equal(on.base_believed, off.base_believed)
    assert np.array_equal(on.ink, off.ink) and on.ink_error_p95 == off.ink_error_p95
    assert on.seam_error_max == off.seam_error_max
    assert off.seam_error_max < 5e-4 and len(off.seam_errors) == 2
    assert off.base_registered is None and on.base_registered is not None


def test_seams_meet_with_localisation_and_miss_without(split_runs, wave_split_plan):
    blind, seen = split_runs[(0.03, 2.0), False], split_runs[(0.03, 2.0), True]
    assert np.abs(blind.base_true - wave_split_plan.base_pose)[:, :2].max() > 0.01   # the base really was off
    assert blind.seam_error_max > 0.01
    assert seen.seam_error_max < 1e-3
    assert seen.ink_error_p95 < 1e-3 < blind.ink_error_p95
    assert seen.localize_residual_max < 1.5e-3 and seen.localize_unconstrained == 0
    # the ink itself: both halves of the diagonal stroke lie on its planned line, from both visits
    on = {name: wave_split_plan.poses.stroke[r.ink_point] == 1 for name, r in (("seen", seen), ("blind", blind))}
    assert seen.ink_error[on["seen"]].max() < 1.5e-3 < blind.ink_error[on["blind"]].max()


def test_base_error_and_localisation_reach_the_worker_processes(split_runs, wave_split_plan):
    """Each piece stands its base where the visit really is and draws from its registered pose in
    whichever process runs it: the run with two workers is the in-process run, ink for ink."""
    from ssk_cli.sim.run import simulate

    one = split_runs[(0.03, 2.0), True]
    two = simulate(wave_split_plan, base_error=(0.03, 2.0), localize=True, seed=0, workers=2)
    assert np.array_equal(two.base_true, one.base_true) and np.array_equal(two.base_registered, one.base_registered)
    assert np.array_equal(two.ink, one.ink) and two.seam_error_max == one.seam_error_max < 1e-3


def test_the_run_artifact_keeps_the_seam_report(split_runs, tmp_path):
    run = split_runs[(0.03, 2.0), True]
    A.save(run, tmp_path / "r.h5")
    back = A.load(tmp_path / "r.h5")
    assert back.seam_error_max == pytest.approx(run.seam_error_max)
    assert back.base_error_xy == 0.03 and back.base_error_yaw == 2.0 and back.localized
    assert np.allclose(back.base_true, run.base_true) and len(back.seam_errors) == 2


def test_seams_meet_on_a_flat_wall_whose_end_is_in_view():
    """A flat wall fixes no slide by its shape; 40 cm from its end, the end does (sim/constraints),
    so a stroke split between two visits meets at σ 3 cm / 2° of base error."""
    from ssk_cli.sim.run import simulate

    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=30)
    poses = E.poses_on(wall, E.line_strokes([((1.04, 0.013), (1.16, 0.013)), ((1.07, -0.04), (1.13, 0.03))]))
    plan = E.split_plan(poses, [(0.98, -0.72, np.pi / 2), (1.22, -0.72, np.pi / 2)], split_x=1.1)
    blind = simulate(plan, base_error=(0.03, 2.0), localize=False, seed=0)
    seen = simulate(plan, base_error=(0.03, 2.0), localize=True, seed=0)
    assert seen.localize_unconstrained == 0 and len(seen.seam_errors) == 2
    assert np.abs(seen.base_believed - seen.base_true)[:, :2].max() < 1e-3
    assert seen.seam_error_max < 1e-3 and blind.seam_error_max > 0.01
