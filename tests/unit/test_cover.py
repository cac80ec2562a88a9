"""plan_cover (paper §VI, Algorithm 1 + IK verification) on synthetic extruded walls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import ReachError


# ----------------------------------------------------------------------------------------
# synthetic walls, drawings and reach maps (also used by the other plan tests)
def profile_curve(kind: str, length: float, samples: int = 161):
    """(m, 2) points of a wall profile in the floor plane; the drawing side is −y."""
    x = np.linspace(0.0, length, samples)
    if kind == "plane":
        y = np.zeros_like(x)
    elif kind == "wave":
        y = 0.15 * np.sin(2 * math.pi * x / 1.6)
    elif kind == "arc":  # concave toward the robot: a circle of radius 3 m around (L/2, -2.5)
        y = -2.5 + np.sqrt(9.0 - (x - length / 2) ** 2)
    else:
        raise ValueError(kind)
    return np.column_stack([x, y])


def make_wall(kind: str = "wave", length: float = 4.0, height: float = 2.0, rows: int = 21,
              samples: int = 161, shift=(0.0, 0.0)) -> A.UV:
    """An extruded wall (uv artifact) from z = 0 to ``height``; normals toward −y."""
    prof = profile_curve(kind, length, samples) + np.asarray(shift)
    tang = np.gradient(prof, axis=0)
    nrm2 = np.column_stack([tang[:, 1], -tang[:, 0]])
    nrm2 /= np.linalg.norm(nrm2, axis=1, keepdims=True)
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(prof, axis=0), axis=1))]
    z = np.linspace(0.0, height, rows)
    m = len(prof)
    verts = np.column_stack([np.tile(prof, (rows, 1)), np.repeat(z, m)])
    normals = np.column_stack([np.tile(nrm2, (rows, 1)), np.zeros(rows * m)])
    uv = np.column_stack([np.tile(arc, rows), np.repeat(z, m)])
    i, j = np.meshgrid(np.arange(m - 1), np.arange(rows - 1))
    a = (j * m + i).ravel()
    faces = np.vstack([np.column_stack([a, a + 1, a + m + 1]), np.column_stack([a, a + m + 1, a + m])])
    nf = len(faces)
    return A.UV(vertices=verts, faces=faces, vertex_normals=normals, area=float(arc[-1] * height),
                uv=uv, face_conformal=np.ones(nf), face_area_ratio=np.ones(nf))


def pen_quaternions(normals: np.ndarray) -> np.ndarray:
    """(n, 4) xyzw quaternions of pen frames whose z axis is −normal and x axis is world up."""
    from scipy.spatial.transform import Rotation

    zax = -normals
    up = np.array([0.0, 0.0, 1.0])
    xax = up - (zax @ up)[:, None] * zax
    xax /= np.linalg.norm(xax, axis=1, keepdims=True)
    yax = np.cross(zax, xax)
    return Rotation.from_matrix(np.stack([xax, yax, zax], axis=2)).as_quat()


def make_poses(wall: A.UV, strokes_uv: list[np.ndarray]) -> A.Poses:
    """Poses on an extruded wall from strokes given in (arc length u, height v), metres."""
    rows = len(np.unique(wall.vertices[:, 2]))
    m = len(wall.vertices) // rows
    arc = wall.uv[:m, 0]
    prof = wall.vertices[:m, :2]
    nrm = wall.vertex_normals[:m, :2]
    uv = np.vstack(strokes_uv)
    stroke = np.concatenate([np.full(len(s), k) for k, s in enumerate(strokes_uv)])
    x = np.interp(uv[:, 0], arc, prof[:, 0])
    y = np.interp(uv[:, 0], arc, prof[:, 1])
    n2 = np.column_stack([np.interp(uv[:, 0], arc, nrm[:, 0]), np.interp(uv[:, 0], arc, nrm[:, 1])])
    n2 /= np.linalg.norm(n2, axis=1, keepdims=True)
    normals = np.column_stack([n2, np.zeros(len(uv))])
    col = np.clip(np.searchsorted(arc, uv[:, 0]) - 1, 0, m - 2)
    zs = np.unique(wall.vertices[:, 2])
    row = np.clip(np.searchsorted(zs, uv[:, 1]) - 1, 0, rows - 2)
    face = row * (m - 1) + col
    return A.Poses(position=np.column_stack([x, y, uv[:, 1]]), normal=normals,
                   quaternion=pen_quaternions(normals), stroke=stroke, xy=uv, pressure=np.ones(len(uv)),
                   stroke_layer=np.zeros(len(strokes_uv), dtype=int), layer_color=["#000000"], uv=uv,
                   face=face, surface=wall)


def polyline(points, spacing: float = 0.005) -> np.ndarray:
    """Points every ``spacing`` m along a polyline (k, 2)."""
    pts = np.asarray(points, dtype=float)
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(int(math.ceil(np.linalg.norm(b - a) / spacing)), 1)
        t = np.linspace(0, 1, k + 1)[1:, None]
        out.append(a * (1 - t) + b * t)
    return np.vstack(out)


def grid_drawing(u0=0.3, u1=3.5, v0=0.5, v1=1.4, cols=9, rows=4, spacing=0.01, seed=0):
    """Short strokes scattered over a rectangle in (u, v), in a shuffled input order."""
    rng = np.random.default_rng(seed)
    strokes = []
    for cu in np.linspace(u0, u1 - 0.2, cols):
        for cv in np.linspace(v0, v1 - 0.15, rows):
            strokes.append(polyline([(cu, cv), (cu + 0.2, cv), (cu + 0.2, cv + 0.15)], spacing))
    order = rng.permutation(len(strokes))
    return [strokes[k] for k in order]


def make_reach(z_min=0.3, z_max=1.6, radius=0.45, offset=0.75, base_radius=0.67) -> A.Reach:
    """A synthetic reach map: a ring of cells around the coverage circle."""
    ang = np.linspace(-0.6, 0.6, 13)
    cells = np.array([[offset + r * math.cos(a), r * math.sin(a), z]
                      for r in (0.2, 0.4) for a in ang for z in (z_min, z_max)])
    return A.Reach(cells=cells, resolution=0.05, cone_deg=20.0, z_min=z_min, z_max=z_max,
                   coverage_radius=radius, coverage_offset=offset, base_radius=base_radius, robot="synthetic")


# ----------------------------------------------------------------------------------------
from ssk_cli.plan.assign import assign_strokes  # noqa: E402
from ssk_cli.plan.cover import plan_cover  # noqa: E402
from ssk_cli.plan.slab import covered_mask, surface_samples  # noqa: E402

REAL_ROBOT_REACH = dict(radius=0.45, offset=0.30, base_radius=0.6716, z_min=0.5, z_max=1.5)


def real_reach() -> A.Reach:
    """The circles `ssk reach` computes for the default robot (0.1 m grid, slab 0.5..1.5 m)."""
    r = make_reach(**REAL_ROBOT_REACH)
    return r.replace(robot="iiwa7_r800_ridgeback", pen_length=0.12, tip_link="pen_tip")


def run_ranges(plan):
    """Sorted pose indices drawn by the sequence, each index once per run."""
    return np.concatenate([np.arange(f, l + 1) for _, f, l, _ in plan.sequence])


@pytest.fixture(scope="module")
def wave_plan():
    poses = make_poses(make_wall("wave"), grid_drawing())
    plan, report = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=4)
    return poses, plan, report


def test_every_pose_is_assigned_and_drawn_once(wave_plan):
    poses, plan, _ = wave_plan
    n = len(poses.position)
    assert plan.covered_fraction == 1.0
    assert np.all(plan.point_base >= 0)
    drawn = run_ranges(plan)
    assert np.array_equal(np.unique(drawn), np.arange(n))  # every pose is drawn
    shared = np.flatnonzero(np.bincount(drawn, minlength=n) > 1)
    assert len(shared) <= plan.seams  # only the pose at a seam is in two runs
    for b, f, l, _ in plan.sequence:
        assert np.all(poses.stroke[f:l + 1] == poses.stroke[f])
        own = plan.point_base[f:l + 1] == b  # a run is drawn by the base its poses belong to,
        assert own[1:-1].all() and (own[0] or f in shared) and (own[-1] or l in shared)  # but a seam pose
    # bases appear in execution order: the runs of base 0, then of base 1, ...
    assert np.all(np.diff(plan.sequence[:, 0]) >= 0)


def test_the_step_across_a_seam_is_drawn(wave_plan):
    poses, plan, _ = wave_plan
    assert plan.seams > 0
    drawn_steps = np.zeros(len(poses.position) - 1, dtype=bool)
    for _, f, l, _ in plan.sequence:
        drawn_steps[f:l] = True
    stroke_steps = np.diff(poses.stroke) == 0
    assert np.array_equal(drawn_steps, stroke_steps)  # every step of every stroke, none between strokes
    steps = np.linalg.norm(np.diff(poses.position, axis=0), axis=1)
    assert plan.pen_down_length == pytest.approx(steps[stroke_steps].sum())


def test_each_pose_is_in_its_base_coverage_circle_and_faces_it(wave_plan):
    poses, plan, _ = wave_plan
    reach = plan.reach
    base = plan.base_pose[plan.point_base]
    heading = np.column_stack([np.cos(base[:, 2]), np.sin(base[:, 2])])
    centre = base[:, :2] + reach.coverage_offset * heading
    xy = poses.position[:, :2]
    assert np.all(np.linalg.norm(xy - centre, axis=1) <= reach.coverage_radius + 1e-9)
    assert np.all(np.linalg.norm(xy - base[:, :2], axis=1) >= reach.base_radius - 1e-9)
    # the base stands on the drawing side: in front of the wall, along the normal
    assert np.all(np.einsum("ij,ij->i", base[:, :2] - xy, poses.normal[:, :2]) > 0)


def test_no_base_circle_overlaps_the_wall(wave_plan):
    poses, plan, _ = wave_plan
    wall = poses.surface.vertices[:, :2]
    dist = np.linalg.norm(wall[:, None] - plan.base_pose[None, :, :2], axis=2)
    assert dist.min() >= plan.reach.base_radius
    # nor along the edges between vertices, nor on the way between base poses
    from scipy.spatial import cKDTree

    dense, _ = surface_samples(poses.surface, 0.01)
    path = plan.base_path
    steps = np.vstack([np.linspace(a[:2], b[:2], 40) for a, b in zip(path[:-1], path[1:])])
    assert cKDTree(steps).query(dense[:, :2])[0].min() >= plan.reach.base_radius - 1e-6


def test_split_strokes_could_not_be_drawn_by_one_base(wave_plan):
    poses, plan, _ = wave_plan
    reach = plan.reach
    heading = np.column_stack([np.cos(plan.base_pose[:, 2]), np.sin(plan.base_pose[:, 2])])
    centres = plan.base_pose[:, :2] + reach.coverage_offset * heading
    nxy = poses.normal[:, :2] / np.linalg.norm(poses.normal[:, :2], axis=1, keepdims=True)
    split = [s for s in np.unique(poses.stroke) if len(np.unique(plan.point_base[poses.stroke == s])) > 1]
    assert plan.seams >= len(split)
    for s in split:
        mask = poses.stroke == s
        for b in range(len(plan.base_pose)):
            assert not covered_mask(poses.position[mask, :2], nxy[mask], plan.base_pose[b], centres[b],
                                    reach).all()


def test_short_strokes_are_never_split():
    # 4 cm strokes, 0.6 m apart: a base's coverage chord (~0.8 m) always holds a whole stroke
    strokes = [polyline([(u, 1.0), (u + 0.04, 1.0)]) for u in np.arange(0.3, 3.6, 0.6)]
    poses = make_poses(make_wall("wave"), strokes)
    plan, _ = plan_cover(poses, make_reach(), coverage="slab", universe="drawing", verify_ik=False)
    assert plan.seams == 0
    for s in range(len(strokes)):
        assert len(np.unique(plan.point_base[poses.stroke == s])) == 1


def test_assign_strokes_keeps_whole_strokes_and_cuts_the_fewest_pieces():
    drawable = np.zeros((10, 3), dtype=bool)
    drawable[0:4, 0] = True          # stroke 0 = poses 0..3: base 0 covers all, base 1 part
    drawable[0:2, 1] = True
    drawable[4:8, 1] = True          # stroke 1 = poses 4..9: base 1 covers 4..7, base 2 6..9
    drawable[6:10, 2] = True
    margin = np.ones((10, 3))
    pieces, seams = assign_strokes(np.array([[0, 3], [4, 9]]), drawable, margin)
    assert pieces.tolist() == [[0, 0, 3], [1, 4, 7], [2, 8, 9]]
    assert seams == 1


def test_pen_up_travel_is_shorter_than_in_input_order(wave_plan):
    poses, plan, _ = wave_plan
    assert plan.pen_up_length < plan.pen_up_length_input
    # recompute the ordered travel from the sequence
    seq = plan.sequence
    pos = poses.position
    entry = np.where(seq[:, 3][:, None] == 1, pos[seq[:, 2]], pos[seq[:, 1]])
    exit_ = np.where(seq[:, 3][:, None] == 1, pos[seq[:, 1]], pos[seq[:, 2]])
    same_base = seq[1:, 0] == seq[:-1, 0]
    travel = np.linalg.norm(entry[1:] - exit_[:-1], axis=1)[same_base].sum()
    assert plan.pen_up_length == pytest.approx(travel)


def test_ilp_uses_no_more_bases_than_greedy_on_random_walls():
    for seed in range(3):
        rng = np.random.default_rng(seed)
        wall = make_wall("wave", length=rng.uniform(2.5, 4.0), samples=81, rows=11)
        wall = wall.replace(vertices=wall.vertices * np.array([1.0, rng.uniform(0.3, 1.5), 1.0]))
        poses = make_poses(wall, grid_drawing(u1=2.3, cols=5, rows=2))
        sizes = {}
        for solver in ("greedy", "ilp"):
            _, report = plan_cover(poses, make_reach(), coverage="slab", solver=solver, verify_ik=False, seed=seed, candidates=600,
                                   time_limit=10)
            sizes[solver] = report["cover_size"]
        assert sizes["ilp"] <= sizes["greedy"]


def test_a_straight_wall_needs_the_analytic_number_of_bases():
    """A straight wall of length L: a base's coverage circle (radius r) meets the wall's line
    in a chord of length at most 2r, so at least ceil(L / 2r) bases are needed."""
    length = 3.0
    poses = make_poses(make_wall("plane", length=length), grid_drawing(u0=0.1, u1=2.9, cols=6, rows=2))
    reach = make_reach()
    plan, report = plan_cover(poses, reach, coverage="slab", solver="ilp", verify_ik=False, candidates=3000, time_limit=20)
    bound = math.ceil(length / (2 * reach.coverage_radius))
    assert bound <= report["cover_size"] <= bound + 1
    assert plan.lower_bound <= report["cover_size"]


def test_same_seed_same_plan():
    poses = make_poses(make_wall("arc", length=3.0), grid_drawing(u1=2.8, cols=5, rows=2))
    a, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=11, candidates=500)
    b, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=11, candidates=500)
    for name in ("base_pose", "point_base", "sequence", "base_path"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert a.estimated_time == b.estimated_time


def test_a_drawing_above_the_reach_slab_is_refused_with_the_height_range():
    strokes = [polyline([(0.5, 1.7), (0.9, 1.9)])]
    poses = make_poses(make_wall("plane", height=2.5), strokes)
    with pytest.raises(ReachError, match=r"1\.700\.\.1\.900 m .* 0\.300\.\.1\.600 m.*`z_range`"):
        plan_cover(poses, make_reach(), coverage="slab", verify_ik=False)


def test_universe_drawing_covers_only_the_drawing():
    poses = make_poses(make_wall("wave"), [polyline([(0.4, 1.0), (0.8, 1.0)])])
    plan, report = plan_cover(poses, make_reach(), coverage="slab", universe="drawing", verify_ik=False)
    assert len(plan.base_pose) == 1 and report["cover_size"] == 1
    assert plan.universe == "drawing"


# ----------------------------------------------------------------------------------------
# with the real IK of the default robot
def _ik():
    return pytest.importorskip("ssk_cli.robot.ik", reason="ssk_cli.robot.ik (the robot's IK) is missing")


def assert_runs_ik_reachable(plan, ik):
    """Every pose a base's runs draw (seam poses included) has an FK-checked IK solution."""
    poses = plan.poses
    for j, base in enumerate(plan.base_pose):
        idx = np.unique(np.concatenate([np.arange(f, l + 1) for b, f, l, _ in plan.sequence if b == j]))
        res = ik.solve_pen_poses(base, poses.position[idx], -poses.normal[idx], pen_length=0.12)
        assert res.ok.all()
        tip, axis = ik.forward_kinematics(res.q, base, pen_length=0.12)
        assert np.abs(tip - poses.position[idx]).max() < 2e-3
        assert np.all(np.einsum("ij,ij->i", axis, -poses.normal[idx]) > math.cos(math.radians(2.0)))


def test_every_pose_is_ik_reachable_from_its_base():
    ik = _ik()
    poses = make_poses(make_wall("wave", length=2.5), grid_drawing(u0=0.3, u1=2.2, v0=0.6, v1=1.4, cols=4, rows=2))
    plan, report = plan_cover(poses, real_reach(), coverage="slab", seed=1)
    assert plan.reachable_fraction == 1.0
    assert_runs_ik_reachable(plan, ik)
    assert plan.estimated_time > 0


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_an_optimistic_reach_map_is_repaired_by_ik():
    """Coverage circles reaching 1.25 m ahead of the base, past the arm: IK (with the default
    5 cm model-error margin) rejects a good part of the poses on the first pass, and the plan
    reassigns them or adds bases until every pose is verified. (1.3 m ahead leaves poses that
    no base reaches with the margin: the planner then refuses, naming the margin it can meet.)"""
    ik = _ik()
    poses = make_poses(make_wall("plane", length=2.0), grid_drawing(u0=0.2, u1=1.8, v0=0.6, v1=1.4, cols=3, rows=2))
    reach = real_reach().replace(coverage_offset=0.7, coverage_radius=0.55)
    plan, report = plan_cover(poses, reach, coverage="slab", seed=0)
    assert report["ik_first_pass"] < 0.9
    assert plan.reachable_fraction == 1.0
    assert_runs_ik_reachable(plan, ik)


def test_render_shows_two_circles_and_a_footprint_per_base(wave_plan):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from ssk_cli.render.plan import footprint_corners, render_plan

    _, plan, _ = wave_plan
    fig = render_plan(plan)
    circles = [p for p in fig.axes[0].patches if isinstance(p, Circle)]
    unused = 0 if plan.cover_pose is None else sum(
        not np.any(np.all(np.isclose(plan.base_pose, c, atol=1e-9), axis=1)) for c in plan.cover_pose)
    assert len(circles) == 2 * (len(plan.base_pose) + unused)
    radii = sorted({round(c.radius, 6) for c in circles})
    assert radii == sorted({round(plan.reach.coverage_radius, 6), round(plan.reach.base_radius, 6)})
    plt.close(fig)
    # the footprint rectangle: 0.96 m along the heading, 0.79 m across
    corners = footprint_corners(np.array([1.0, 2.0, math.pi / 2]), (0.96, 0.79))
    assert np.allclose(corners[0], [1.0 - 0.395, 2.0 + 0.48])
    for view in ("3d", "uv"):
        plt.close(render_plan(plan, view=view, pen_up=True))


def test_time_estimate_is_the_motion_models_timeline():
    """estimated_time is plan/motion.py's timeline of the plan; its pen-down part is the
    planned length at the drawing speed plus each run's speed ramps, and halving the joint-speed share adds exactly the
    joint moves' time again (they scale with 1/fraction, nothing else does: not their settle or
    move-in times)."""
    from ssk_cli.plan import motion as M

    _ik()
    poses = make_poses(make_wall("plane", length=2.0), grid_drawing(u0=0.2, u1=1.8, v0=0.6, v1=1.4, cols=3, rows=2))
    a, _ = plan_cover(poses, real_reach(), coverage="slab", seed=2, speed_fraction=0.2, base_speed=0.4, speed=0.04)
    b, _ = plan_cover(poses, real_reach(), coverage="slab", seed=2, speed_fraction=0.1, base_speed=0.4, speed=0.04)
    assert np.array_equal(a.base_path, b.base_path) and np.array_equal(a.sequence, b.sequence)
    m = M.Motion(joint_fraction=0.2, base_speed=0.4).with_plan(a)
    q = M.travel_configs(a, m, seed=2)
    parts = M.plan_timeline(a, m, q).by_kind()
    assert a.estimated_time == pytest.approx(parts["total"])
    # each run's speed ramps from and to rest (draw_ramp / 2 s per ramp; the runs are longer than v draw_ramp)
    assert parts["draw"] == pytest.approx(a.pen_down_length / 0.04 + len(a.sequence) * m.ramp_time, rel=1e-6)
    assert a.draw_speed == 0.04 and a.pen_lift == pytest.approx(a.model_error + 0.02)
    joint = sum(parts[k] for k in ("move", "tuck"))
    kinds = M.plan_timeline(a, m, q).kind
    settle = (m.settle_time * sum(1 for k in kinds if k in ("move", "tuck"))    # fixed times within them
              + m.move_in_time * kinds.count("move"))
    assert b.estimated_time - a.estimated_time == pytest.approx(joint - settle, rel=1e-6)
