"""The simulated wall is cut to the drawing's neighbourhood, within pybullet's mesh limits."""

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import SimulationError
from ssk_cli.robot import bullet
from ssk_cli.surface.canvas import make_canvas
from ssk_cli.surface.load import mesh_to_surface


def test_wall_near_keeps_the_faces_around_the_points_only():
    v, f = make_canvas("plane", width=2.0, height=2.0, grid=(101, 101))
    wall = mesh_to_surface(v, f)
    points = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.1]])
    near = bullet.wall_near(wall, points, margin=0.3)
    assert isinstance(near, A.Surface)
    near.validate()
    lo, hi = near.vertices.min(axis=0), near.vertices.max(axis=0)
    # within the margin box, grown by at most one grid cell (faces straddling the box edge)
    cell = 2.0 / 100
    assert lo[0] >= -0.3 - cell - 1e-9 and hi[0] <= 0.5 + cell + 1e-9
    assert lo[2] >= 0.7 - cell - 1e-9 and hi[2] <= 1.4 + cell + 1e-9
    assert lo[0] <= -0.3 + 1e-9 and hi[2] >= 1.4 - 1e-9
    assert len(near.vertices) < len(wall.vertices) / 4


def test_wall_near_refuses_a_neighbourhood_pybullet_cannot_hold(monkeypatch):
    v, f = make_canvas("plane", width=1.0, height=1.0, grid=(30, 30))
    wall = mesh_to_surface(v, f)
    monkeypatch.setattr(bullet, "PYBULLET_MAX_VERTICES", 500)     # where wall_near reads it
    with pytest.raises(SimulationError, match="`voxel`"):
        bullet.wall_near(wall, wall.vertices, margin=0.1)


def _overlap_by_linear_program(tri: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """A second method: the triangle meets the box iff some convex combination w (w >= 0,
    sum w = 1) of its vertices lies in [lo, hi], a linear feasibility problem."""
    from scipy.optimize import linprog

    a_ub = np.vstack([tri.T, -tri.T])
    b_ub = np.concatenate([hi, -lo])
    res = linprog(np.zeros(3), A_ub=a_ub, b_ub=b_ub, A_eq=np.ones((1, 3)), b_eq=[1.0], bounds=[(0, None)] * 3)
    return res.status == 0


def test_triangle_box_overlap_agrees_with_a_linear_program():
    from ssk_cli.robot.wallcut import triangles_box_overlap

    rng = np.random.default_rng(3)
    lo, hi = np.array([-0.2, -0.1, 0.0]), np.array([0.3, 0.2, 0.4])
    tris = rng.uniform(-1.0, 1.0, size=(400, 3, 3)) * rng.uniform(0.05, 1.0, size=(400, 1, 1)) + \
        rng.uniform(-0.6, 0.6, size=(400, 1, 3))
    got = triangles_box_overlap(tris, lo, hi)
    want = np.array([_overlap_by_linear_program(t, lo, hi) for t in tris])
    assert got.sum() > 50 and (~got).sum() > 50          # both outcomes are exercised
    np.testing.assert_array_equal(got, want)


def test_triangle_box_overlap_keeps_a_large_triangle_through_the_box_and_drops_one_beside_a_corner():
    from ssk_cli.robot.wallcut import triangles_box_overlap

    lo, hi = np.zeros(3), np.ones(3)
    through = np.array([[-5.0, 0.5, -5.0], [5.0, 0.5, -5.0], [0.0, 0.5, 10.0]])       # no vertex near the box
    # the plane x + y + z = 3.2 passes beside the corner (1, 1, 1); the triangle's bounding box
    # contains the whole unit box, so only the normal axis separates them
    beside = np.array([[3.2, 0.0, 0.0], [0.0, 3.2, 0.0], [0.0, 0.0, 3.2]])
    touching = beside * (3.0 / 3.2)                                                     # through the corner
    got = triangles_box_overlap(np.stack([through, beside, touching]), lo, hi)
    assert got.tolist() == [True, False, True]


def test_wall_near_keeps_the_tall_faces_of_the_table4_column(assets):
    """assets/walls/column_table4.ply has vertices only at z = 0 and 2 m: every face crosses a
    drawing at 1 m although none of its vertices is near it."""
    from ssk_cli.surface.load import load_surface

    path = assets / "walls" / "column_table4.ply"
    wall = load_surface(path.name, path.read_bytes())
    assert set(np.round(wall.vertices[:, 2], 6)) <= {0.0, 2.0}
    front = wall.vertices[np.argmax(wall.vertices[:, 1])]
    points = np.array([[front[0] - 0.05, front[1], 1.0], [front[0] + 0.05, front[1], 1.05]])
    near = bullet.wall_near(wall, points, margin=0.3)
    near.validate()
    # the kept faces are exactly those crossing the 0.7..1.35 m band near x = front x
    tri = near.vertices[near.faces]
    assert len(near.faces) >= 2
    assert np.all(tri[:, :, 0].max(axis=1) >= front[0] - 0.35) and np.all(tri[:, :, 0].min(axis=1) <= front[0] + 0.35)
    with pytest.raises(SimulationError, match="no part of the wall"):
        bullet.wall_near(wall, points + [0.0, 0.0, 5.0], margin=0.3)
