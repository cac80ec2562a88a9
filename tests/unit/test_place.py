"""place and pen frames: drawings carried onto analytic walls, checked against the geometry."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ssk_cli import artifacts as A
from ssk_cli.errors import EmptyInputError, GeometryError, UsageError
from ssk_cli.surface import frames
from ssk_cli.surface.place import place
from ssk_cli.surface.unwrap import unwrap
from tests.unit.test_unwrap import cylinder_section, rigid_motion, vertical_plane

R = 1.3


def points_artifact(polylines, layers=None) -> A.Points:
    """A Points artifact from a list of (n_i, 2) paper-space polylines (one stroke each)."""
    xy = np.concatenate(polylines)
    xy = xy - xy.min(axis=0)  # the page is [0, width] × [0, height]
    stroke = np.concatenate([np.full(len(p), k) for k, p in enumerate(polylines)])
    layers = np.zeros(len(polylines), dtype=int) if layers is None else np.asarray(layers)
    colors = ["#000000", "#ff0000", "#0000ff"][: int(layers.max()) + 1]
    size = xy.max(axis=0) - xy.min(axis=0)
    return A.Points(xy=xy, stroke=stroke, pressure=np.linspace(0.2, 1.0, len(xy)), stroke_layer=layers,
                    layer_color=colors, tolerance=1e-4, max_spacing=2e-3, width=float(size[0]),
                    height=float(size[1]))


def grid_lines(width, height, cells=4, step=2e-3):
    """A (cells × cells) grid: cells+1 horizontal lines, then cells+1 vertical ones, sampled at ``step``."""
    lines = []
    for y in np.linspace(0.0, height, cells + 1):
        x = np.linspace(0.0, width, int(round(width / step)) + 1)
        lines.append(np.c_[x, np.full_like(x, y)])
    for x in np.linspace(0.0, width, cells + 1):
        y = np.linspace(0.0, height, int(round(height / step)) + 1)
        lines.append(np.c_[np.full_like(y, x), y])
    return lines


def cell_side_errors(poses: A.Poses, cells: int, side_lengths, scale: float = 1.0) -> np.ndarray:
    """Relative error (3-D length on the wall / (``scale`` × drawn length) − 1) of every grid
    cell side; 3-D lengths are sums of the mapped polyline's segments between the grid nodes."""
    errors = []
    for k in range(len(poses.stroke_layer)):
        sel = poses.stroke == k
        xy, pos = poses.xy[sel], poses.position[sel]
        paper = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
        wall = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))]
        side = side_lengths[0] if k <= cells else side_lengths[1]
        nodes = np.interp(np.arange(cells + 1) * side, paper, wall)
        errors.append(np.diff(nodes) / (scale * side) - 1.0)
    return np.concatenate(errors)


@pytest.fixture(scope="module")
def column():
    return cylinder_section(radius=R, half_angle=0.6, height=2.0, nu=121, nv=81)


@pytest.fixture(scope="module")
def column_uv(column):
    return unwrap(column)


@pytest.fixture(scope="module")
def grid_poses(column_uv):
    return place(points_artifact(grid_lines(1.2, 1.6)), column_uv)


# ---- the drawing keeps its lengths and directions on a curved wall ---------------------------
def test_grid_sides_keep_their_lengths(grid_poses):
    errors = cell_side_errors(grid_poses, 4, (0.3, 0.4))
    assert np.max(np.abs(errors)) < 0.005
    assert grid_poses.width == pytest.approx(1.2) and grid_poses.height == pytest.approx(1.6)


def test_grid_lines_stay_horizontal_and_vertical(grid_poses):
    p = grid_poses
    for k in range(5):  # horizontal lines: constant height, at the drawn height (Ω centre = z 1)
        z = p.position[p.stroke == k, 2]
        assert np.ptp(z) < 1e-6
        assert z.mean() == pytest.approx(1.0 - 0.8 + 0.4 * k, abs=1e-6)
    for k in range(5, 10):  # vertical lines: constant angle around the column, = arc / R
        pos = p.position[p.stroke == k]
        angle = np.arctan2(pos[:, 0], -pos[:, 1])
        assert np.ptp(angle) < 1e-6
        assert angle.mean() == pytest.approx((-0.6 + 0.3 * (k - 5)) / R, abs=1e-5)


def test_poses_lie_on_the_wall_and_face_the_robot(grid_poses):
    p = grid_poses
    radial = np.hypot(p.position[:, 0], p.position[:, 1])
    assert np.max(np.abs(radial - R)) < 3e-5  # the mesh's chords sag at most R·Δφ²/8 = 1.6e-5 m
    phi = np.arctan2(p.position[:, 0], -p.position[:, 1])
    analytic = np.c_[np.sin(phi), -np.cos(phi), np.zeros_like(phi)]
    assert np.min(np.sum(p.normal * analytic, axis=1)) > 0.99999
    assert np.all(p.normal[:, 1] < 0)  # toward the robot at −y
    assert p.validate() is p


def test_upright_and_not_mirrored(grid_poses):
    p = grid_poses
    # drawing x → world +x (right, seen from −y); drawing y → world +z (up)
    assert np.corrcoef(p.xy[:, 0], p.position[:, 0])[0, 1] > 0.99
    assert np.corrcoef(p.xy[:, 1], p.position[:, 2])[0, 1] > 0.9999


def test_pen_frames_point_into_the_wall_with_x_horizontal_to_the_right(grid_poses):
    p = grid_poses
    m = Rotation.from_quat(p.quaternion).as_matrix()
    assert np.allclose(m[:, :, 2], -p.normal, atol=1e-12)
    assert np.allclose(np.linalg.det(m), 1.0)
    assert np.max(np.abs(m[:, 2, 0])) < 1e-12  # x axis horizontal
    phi = np.arctan2(p.position[:, 0], -p.position[:, 1])
    right = np.c_[np.cos(phi), np.sin(phi), np.zeros_like(phi)]  # the wall's rightward tangent
    assert np.min(np.sum(m[:, :, 0] * right, axis=1)) > 0.99999


def test_carried_datasets(grid_poses):
    p = grid_poses
    assert np.all(np.diff(p.stroke) >= 0) and len(p.stroke_layer) == 10
    assert p.surface.method == "lscm" and p.face.max() < len(p.surface.faces)
    assert np.all((p.pressure >= 0.2) & (p.pressure <= 1.0))
    # the uv of each pose is the placed drawing point: drawing centre (0.6, 0.8) → Ω centre (0, 0)
    assert np.allclose(p.uv, p.xy - [0.6, 0.8], atol=1e-12)


def test_projection_stretches_the_grid_where_lscm_does_not():
    """The paper's Fig. 11: a flat projection distorts a grid on a wide column by more than 20 %."""
    wide = cylinder_section(radius=R, half_angle=1.3, height=2.0, nu=161, nv=41)
    drawing = points_artifact(grid_lines(2.4, 1.6, cells=8, step=4e-3))
    errors = {}
    for method in ("lscm", "projection"):
        poses = place(drawing, unwrap(wide, method=method))
        errors[method] = np.max(np.abs(cell_side_errors(poses, 8, (0.3, 0.2))))
    assert errors["lscm"] < 0.005
    assert errors["projection"] > 0.20


def test_plane_mapping_is_exact():
    plane = vertical_plane(width=2.0, height=1.5, y=0.25)
    drawing = points_artifact([np.c_[np.linspace(0, 1, 11), np.linspace(0, 0.5, 11)],
                               np.c_[np.linspace(0.2, 0.9, 5), np.full(5, 0.3)]])
    for method in ("lscm", "projection"):
        p = place(drawing, unwrap(plane, method=method), center=(0.1, -0.2))
        expected = np.c_[p.xy[:, 0] - 0.5 + 0.1, np.full(len(p.xy), 0.25), p.xy[:, 1] - 0.25 - 0.2 + 0.75]
        assert np.max(np.abs(p.position - expected)) < 1e-9, method
        assert np.allclose(p.normal, [0.0, -1.0, 0.0])


def test_rigid_motion_moves_the_poses_with_the_wall(column, grid_poses):
    moved, rot = rigid_motion(column, np.deg2rad(-50.0), [2.0, 0.7, 0.3])
    p = place(points_artifact(grid_lines(1.2, 1.6)), unwrap(moved))
    assert np.allclose(p.position, grid_poses.position @ rot.T + [2.0, 0.7, 0.3], atol=1e-7)
    assert np.allclose(p.normal, grid_poses.normal @ rot.T, atol=1e-7)
    before = Rotation.from_quat(grid_poses.quaternion).as_matrix()
    after = Rotation.from_quat(p.quaternion).as_matrix()
    assert np.allclose(after, rot @ before, atol=1e-6)


# ---- placement options --------------------------------------------------------------------
def test_width_rescales_and_keeps_the_aspect(column_uv):
    p = place(points_artifact(grid_lines(1.2, 1.6)), column_uv, width=0.6)
    assert p.width == pytest.approx(0.6) and p.height == pytest.approx(0.8)
    assert np.max(np.abs(cell_side_errors(p, 4, (0.3, 0.4), scale=0.5))) < 0.005


def test_rotation_turns_horizontal_lines_vertical(column_uv):
    line = np.c_[np.linspace(0.0, 1.0, 501), np.zeros(501)]
    p = place(points_artifact([line]), column_uv, rotate_deg=90.0)
    angle = np.arctan2(p.position[:, 0], -p.position[:, 1])
    assert np.ptp(angle) < 1e-6
    assert np.ptp(p.position[:, 2]) == pytest.approx(1.0, rel=1e-6)
    assert p.position[-1, 2] > p.position[0, 2]  # counter-clockwise: +x turns to +y (up)


def test_fit_with_margin_fills_the_wall(column_uv):
    drawing = points_artifact(grid_lines(3.0, 1.2, step=5e-3))
    p = place(drawing, column_uv, fit=True, margin=0.05)
    # Ω is 1.56 m wide: the width binds, leaving 5 cm either side
    assert p.width == pytest.approx(1.56 - 0.10, abs=1e-3)
    half_u, half_v = 0.5 * np.ptp(column_uv.uv, axis=0)
    assert np.max(np.abs(p.uv[:, 0])) <= half_u - 0.05 + 1e-6
    assert np.max(np.abs(p.uv[:, 1])) <= half_v - 0.05 + 1e-6


def test_drawing_bigger_than_the_wall_is_refused(column_uv):
    drawing = points_artifact(grid_lines(3.0, 1.2, step=5e-3))
    with pytest.raises(GeometryError) as info:
        place(drawing, column_uv)
    message = str(info.value)
    half_u = 0.5 * np.ptp(column_uv.uv[:, 0])  # 0.78 m less the chords' shortfall, 3 µm
    n_out = int(np.sum(np.abs(drawing.xy[:, 0] - 1.5) > half_u + 1e-9))
    assert f"{n_out} of {len(drawing.xy)} drawing points" in message
    assert "720.0 mm outside" in message  # 1.5 − 0.78 m beyond Ω's edge
    assert "`fit`" in message and "`outside` clip" in message


def test_clip_splits_strokes_at_the_edge(column_uv):
    drawing = points_artifact(grid_lines(3.0, 1.2, step=5e-3), layers=[0, 0, 1, 1, 1, 0, 1, 0, 1, 0])
    p = place(drawing, column_uv, outside="clip")
    # 5 horizontal lines survive cut at both ends; of the verticals at u = −1.5 … 1.5 only the
    # three with |u| ≤ 0.78 do
    assert len(p.stroke_layer) == 8
    assert list(p.stroke_layer) == [0, 0, 1, 1, 1, 1, 0, 1]
    assert np.all(np.diff(p.stroke) >= 0)
    half_u = 0.5 * np.ptp(column_uv.uv[:, 0])
    for k in range(5):
        u = p.uv[p.stroke == k, 0]
        assert u.min() == pytest.approx(-half_u, abs=1e-9) and u.max() == pytest.approx(half_u, abs=1e-9)
    radial = np.hypot(p.position[:, 0], p.position[:, 1])
    assert np.max(np.abs(radial - R)) < 3e-5


def test_clip_splits_a_stroke_that_leaves_and_comes_back(column_uv):
    t = np.linspace(0.0, 1.0, 1201)
    wave = np.c_[0.1 * np.sin(2 * np.pi * 3 * t), t - 0.5]  # crosses u = 0.78 six times
    p = place(points_artifact([wave]), column_uv, center=(0.74, 0.0), outside="clip")
    assert len(p.stroke_layer) == 4
    half_u = 0.5 * np.ptp(column_uv.uv[:, 0])
    assert np.max(p.uv[:, 0]) <= half_u + 1e-9
    inner_ends = [p.uv[p.stroke == k][[0, -1], 0] for k in range(4)]
    assert np.allclose(np.concatenate(inner_ends)[1:-1], half_u, atol=1e-9)


def test_densify_keeps_straight_moves_on_a_tight_curve():
    small = cylinder_section(radius=0.25, half_angle=1.0, height=0.5, nu=201, nv=11)
    line = np.array([[0.0, 0.0], [0.4, 0.0]])  # 0.4 m across a 0.25 m radius: 1.6 rad of arc
    p = place(points_artifact([line]), unwrap(small), chord_tol=5e-4)
    mids = 0.5 * (p.position[1:] + p.position[:-1])
    sag = 0.25 - np.hypot(mids[:, 0], mids[:, 1])
    assert np.max(sag) <= 5e-4 * 1.02
    # a chord of angle Δφ sags R(1 − cos Δφ/2): 1.6 rad needs ≥ 13 chords; halving gives 16
    assert 14 <= len(p.position) <= 33
    assert np.all(np.diff(p.xy[:, 0]) > 0)  # inserted points are in drawing order


def test_dense_drawing_maps_onto_the_surface(column_uv):
    rng = np.random.default_rng(3)
    walk = np.cumsum(rng.normal(scale=1e-3, size=(100_000, 2)), axis=0)
    walk = 0.5 * walk / np.max(np.abs(walk - walk.mean(axis=0)))
    p = place(points_artifact([walk]), column_uv)
    assert len(p.position) >= 100_000
    assert np.max(np.abs(np.hypot(p.position[:, 0], p.position[:, 1]) - R)) < 3e-5


def test_bad_requests(column_uv):
    drawing = points_artifact(grid_lines(0.5, 0.5, step=0.05))
    with pytest.raises(UsageError, match="`outside`"):
        place(drawing, column_uv, outside="wrap")
    with pytest.raises(UsageError, match="`fit`"):
        place(drawing, column_uv, fit=True, width=0.3)
    with pytest.raises(UsageError, match="`width`"):
        place(drawing, column_uv, width=-1.0)
    with pytest.raises(UsageError, match="`chord_tol`"):
        place(drawing, column_uv, chord_tol=0.0)
    empty = drawing.replace(xy=np.zeros((0, 2)), stroke=np.zeros(0, int), pressure=np.zeros(0),
                            stroke_layer=np.zeros(0, int))
    with pytest.raises(EmptyInputError):
        place(empty, column_uv)


def test_points_on_flipped_triangles_are_refused(column_uv):
    drawing = points_artifact(grid_lines(0.5, 0.5, step=0.01))
    ratio = column_uv.face_area_ratio.copy()
    ratio[:] = -1.0  # pretend the whole map is reversed
    with pytest.raises(GeometryError, match="flipped"):
        place(drawing, column_uv.replace(face_area_ratio=ratio))


def _wide_arc(degrees=300.0, radius=0.35, height=1.0, columns=151, rows=41):
    """A column seen over ``degrees`` of arc, wound toward its outside (the robot at -y):
    projected onto the plane of its mean normal, the part beyond ±90° comes out mirrored."""
    from ssk_cli.surface.load import mesh_to_surface

    theta = np.radians(np.linspace(-degrees / 2, degrees / 2, columns))
    z = np.linspace(0.0, height, rows)
    T, Z = np.meshgrid(theta, z)
    v = np.c_[radius * np.sin(T).ravel(), -radius * np.cos(T).ravel(), Z.ravel()]
    k = np.arange(columns * rows).reshape(rows, columns)[:-1, :-1].ravel()
    f = np.r_[np.c_[k, k + 1, k + columns + 1], np.c_[k, k + columns + 1, k + columns]]
    return mesh_to_surface(v, f, viewpoint=(0.0, -3.0, 0.5))


def test_a_drawing_on_the_mirrored_part_of_a_projection_is_refused_and_lscm_maps_it():
    """Real flips, not a pretended ratio: the projection of a 300° arc mirrors the 120° beyond
    ±90° (their winding normals point away from the projection direction); a drawing across
    Ω's width lands on them and is refused in one message naming the way out; LSCM flips
    nothing and maps the same drawing."""
    surface = _wide_arc()
    flat = unwrap(surface, method="projection")
    outward = surface.vertex_normals[surface.faces].mean(axis=1)
    behind = outward[:, 1] > 0.05                         # the faces seen from behind along -y
    flipped = flat.face_area_ratio <= 0
    assert flipped[behind].mean() > 0.95 and not flipped[outward[:, 1] < -0.05].any()
    drawing = points_artifact(grid_lines(0.6, 0.6, step=0.005))
    with pytest.raises(GeometryError, match="flipped UV triangles.*`method` lscm"):
        place(drawing, flat)
    conformal = unwrap(surface, method="lscm")
    assert conformal.flipped_faces == 0
    assert len(place(drawing, conformal).position) > 0


# ---- pen frames -----------------------------------------------------------------------------
def test_pen_frames_are_right_handed_with_z_into_the_surface():
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    m = Rotation.from_quat(frames.pen_frames(normals)).as_matrix()
    assert np.allclose(m[:, :, 2], -normals)
    assert np.allclose(np.einsum("nij,nik->njk", m, m), np.eye(3), atol=1e-12)
    assert np.allclose(m[:, 2, 0], 0.0)  # x horizontal
    # x = up × n: right as seen from the side n points to
    assert np.allclose(np.cross(normals, m[:, :, 0]) @ [0, 0, 1], np.hypot(normals[:, 0], normals[:, 1]))


def test_vertical_normals_use_the_hint_then_world_x():
    up = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    hint = np.array([[1.0, 1.0, 5.0], [0.0, 2.0, 0.0]])
    m = frames.frame_matrices(up, hint)
    assert np.allclose(m[0, :, 0], [2 ** -0.5, 2 ** -0.5, 0.0])
    assert np.allclose(m[1, :, 0], [0.0, 1.0, 0.0])
    assert np.allclose(frames.frame_matrices(up)[:, :, 0], [1.0, 0.0, 0.0])


def test_rotating_and_tilting_the_pen():
    q = frames.pen_frames(np.array([[0.0, -1.0, 0.0]]))
    spun = frames.rotate_about_pen_axis(q, np.pi / 2)
    assert np.allclose(frames.pen_axes(spun), frames.pen_axes(q))
    m0, m1 = Rotation.from_quat(q).as_matrix()[0], Rotation.from_quat(spun).as_matrix()[0]
    assert np.allclose(m1[:, 0], m0[:, 1])  # x turned onto the old y
    tilted = frames.tilt_pen(q, np.deg2rad(20.0))
    cos = float(frames.pen_axes(tilted)[0] @ frames.pen_axes(q)[0])
    assert np.degrees(np.arccos(cos)) == pytest.approx(20.0)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_a_noisy_scan_gives_the_same_drawing_as_the_mesh():
    """A simulated RGB-D scan (0.5 mm noise) of the column maps a grid within a few mm of
    where the exact mesh puts it (needs the canvas and cloud stages)."""
    try:
        from ssk_cli.surface.canvas import make_canvas, scan_viewpoint
        from ssk_cli.surface.load import cloud_to_surface, mesh_to_surface
    except ImportError as exc:  # pragma: no cover - depends on the other stages being present
        pytest.skip(f"canvas/cloud stages not available: {exc}")
    drawing = points_artifact(grid_lines(1.0, 1.0, step=5e-3))
    vertices, faces = make_canvas("column")
    exact = place(drawing, unwrap(mesh_to_surface(vertices, faces)))
    cloud = make_canvas("column", points=20000, noise=5e-4, seed=1)
    scanned = place(drawing, unwrap(cloud_to_surface(cloud, viewpoint=scan_viewpoint("column"))))
    assert np.max(np.linalg.norm(scanned.position - exact.position, axis=1)) < 3e-3


def test_consecutive_quaternions_keep_one_sign():
    rng = np.random.default_rng(5)
    q = Rotation.random(200, random_state=7).as_quat()
    q[rng.random(200) < 0.5] *= -1.0
    fixed = frames.sign_continuous(q)
    # the same rotations, only signs changed, and neighbours on one hemisphere of each other
    assert np.allclose(Rotation.from_quat(fixed).as_matrix(), Rotation.from_quat(q).as_matrix())
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) >= 0)


def test_a_horizontal_surface_uses_plus_y_as_up_and_u_for_the_pen_x_axis():
    """A table top (normals +z): world up is undefined on it, so +v = world +y; seen from
    above +u = +x, and the pen's x axis follows +u where the horizontal tangent is undefined."""
    wall = vertical_plane(width=1.0, height=1.0, nu=11, nv=11)
    top = wall.replace(vertices=np.c_[wall.vertices[:, 0], wall.vertices[:, 2], np.full(len(wall.vertices), 0.8)],
                       vertex_normals=np.tile([0.0, 0.0, 1.0], (len(wall.vertices), 1)))
    uv = unwrap(top)
    assert np.allclose(uv.uv, np.c_[top.vertices[:, 0], top.vertices[:, 1] - 0.5], atol=1e-9)
    p = place(points_artifact([np.c_[np.linspace(0, 0.4, 9), np.linspace(0, 0.2, 9)]]), uv)
    m = Rotation.from_quat(p.quaternion).as_matrix()
    assert np.allclose(m[:, :, 0], [1.0, 0.0, 0.0], atol=1e-9)
    assert np.allclose(m[:, :, 2], [0.0, 0.0, -1.0], atol=1e-12)


def test_drawing_where_omega_overlaps_itself_is_refused():
    """A helical ramp laid flat by hand: its UV annulus turns 420°, so the first 60° are covered
    twice. A drawing there is refused; one on the single-covered part maps."""
    from ssk_cli.surface import unwrap as U
    from tests.unit.test_unwrap import grid_faces

    turns = np.deg2rad(420.0)
    r, theta = np.meshgrid(np.linspace(1.0, 1.5, 6), np.linspace(0.0, turns, 85), indexing="ij")
    flat = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=-1).reshape(-1, 2)
    vertices = np.c_[flat, 0.3 * theta.reshape(-1)]  # lifted: a valid (non-overlapping) 3-D disk
    faces = grid_faces(6, 85)
    geometry = U.face_geometry(vertices, faces)
    up = np.tile([0.0, 0.0, 1.0], (len(vertices), 1))
    side = U.drawing_side(geometry[2], geometry[3], faces, up)
    conformal, ratio, flipped = U.distortion(vertices, faces, flat, side, geometry)
    if ratio.mean() < 0:  # make the hand-made map keep the drawing side's orientation
        up = -up
        conformal, ratio, flipped = U.distortion(vertices, faces, flat, -side, geometry)
    assert not flipped.any()
    surface_area = float(geometry[3].sum())
    ramp = A.UV(vertices=vertices, faces=faces, vertex_normals=up, area=surface_area, uv=flat,
                face_conformal=conformal, face_area_ratio=ratio, method="lscm")
    dot = np.c_[0.02 * np.cos(np.linspace(0, 2 * np.pi, 20)), 0.02 * np.sin(np.linspace(0, 2 * np.pi, 20))]
    with pytest.raises(GeometryError, match="overlaps itself"):
        place(points_artifact([dot]), ramp, center=(1.25 * np.cos(0.5), 1.25 * np.sin(0.5)))
    p = place(points_artifact([dot]), ramp, center=(1.25 * np.cos(3.0), 1.25 * np.sin(3.0)))
    assert np.allclose(p.position[:, 2], 0.3 * 3.0, atol=0.01)  # on the ramp's single turn


def test_the_page_not_the_ink_is_centred_and_scaled(column_uv):
    """Points on a 1 m page with ink only in its lower-left 0.2 m: the page centre goes to Ω's
    centre and --width scales the page (as ``ssk strokes --width`` does)."""
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2], [0.0, 0.0]])
    on_page = points_artifact([square]).replace(width=1.0, height=1.0)
    p = place(on_page, column_uv)
    assert np.allclose(p.uv, p.xy - 0.5, atol=1e-12)  # (points were added on the curved sides)
    assert (p.width, p.height) == (1.0, 1.0)
    half = place(on_page, column_uv, width=0.5)
    assert np.allclose(half.uv, 0.5 * (half.xy - 0.5), atol=1e-12) and half.height == pytest.approx(0.5)
    no_page = points_artifact([square]).replace(width=0.0, height=0.0)
    inked = place(no_page, column_uv)
    assert np.allclose(inked.uv, inked.xy - 0.1, atol=1e-12)  # the ink's centre
