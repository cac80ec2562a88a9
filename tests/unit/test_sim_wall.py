"""The simulated wall is cut to the drawing's neighbourhood, within pybullet's mesh limits."""

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import SimulationError
from ssk_cli.robot import bullet
from ssk_cli.sim import run as R
from ssk_cli.surface.canvas import make_canvas
from ssk_cli.surface.load import mesh_to_surface


def test_wall_near_keeps_the_faces_around_the_points_only():
    v, f = make_canvas("plane", width=2.0, height=2.0, grid=(101, 101))
    wall = mesh_to_surface(v, f)
    points = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.1]])
    near = R.wall_near(wall, points, margin=0.3)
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
    with pytest.raises(SimulationError, match="--voxel"):
        R.wall_near(wall, wall.vertices, margin=0.1)
