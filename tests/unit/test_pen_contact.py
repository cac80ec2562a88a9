"""The pen's one contact spring (World.press_pen) and pen-up travel bowed clear of the wall."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli.sim import experiments as E
from ssk_cli.sim import execution as R
from ssk_cli.sim import world as W
from ssk_cli.surface.frames import pen_frames

BASE = (0.0, -0.75, np.pi / 2)


@pytest.fixture(scope="module")
def world():
    wall = E.grid_surface(1.0, 1.0, cells=4)             # vertices every 0.25 m, one at (0, 0, 1)
    w = W.create_world(wall.vertices, wall.faces, wall.vertex_normals)
    yield w
    w.close()


def _press_at(w, x, z, depth):
    """The tip placed about ``depth`` m behind the wall plane y = 0 at (x, z), at rest:
    (force, point, the tip's depth as pybullet's forward kinematics puts it)."""
    import pybullet as p

    quat = pen_frames(np.array([[0.0, -1.0, 0.0]]))[0]
    W.reset_state(w, BASE, w.rest)
    q, err, _ = W.solve_ik(w, np.array([x, depth, z]), quat)
    assert err < 1e-5
    W.reset_state(w, BASE, q)
    tip = p.getLinkState(w.body, w.tip, computeForwardKinematics=1, physicsClientId=w.client)[4]
    w.press_pen()
    return w.pen_force, w.pen_point, tip[1]


@pytest.mark.parametrize("depth", [2e-4, 1.25e-3])
def test_one_spring_whatever_the_triangles_under_the_tip(world, depth):
    """Hooke's law of the pen's spring, f = k d at rest, the same on a face, on an edge and on a
    vertex where six triangles meet (pybullet's soft contact adds a spring per triangle)."""
    for x, z in ((0.1, 1.1), (0.125, 1.125), (0.0, 1.0)):    # inside a face, on a diagonal edge, a vertex
        f, point, sunk = _press_at(world, x, z, depth)
        assert sunk == pytest.approx(depth, abs=2e-5)
        assert f == pytest.approx(W.PEN_CONTACT_STIFFNESS * sunk, rel=1e-3)
        assert np.allclose(point, [x, 0.0, z], atol=2e-5)


def test_no_force_off_the_wall(world):
    f, point, _ = _press_at(world, 0.1, 1.1, -0.002)
    assert f == 0.0 and point is None


def test_travel_bowed_to_the_clearance_over_a_plane():
    """A straight pen-up move 1 cm in front of a flat wall, asked to keep 3 cm: bowed along the
    wall's normal by at least 2 cm in the middle, ends untouched; at 5 cm off it is left alone."""
    wall = E.grid_surface(1.0, 1.0, cells=8)
    t = np.linspace(0.0, 1.0, 501)[:, None]
    path = np.array([-0.2, -0.01, 1.0]) + t * np.array([0.4, 0.0, 0.1])
    off, step = R.travel_bow(path, wall.vertices, wall.faces, wall.vertex_normals, 0.03)
    bowed = path + off
    assert np.allclose(off[[0, -1]], 0.0)
    assert -bowed[250, 1] >= 0.03 - 1e-9                        # the middle keeps the clearance
    assert np.all(-bowed[50:451, 1] >= 0.03 - 1e-9)             # everywhere the bow's shape is sizeable
    assert np.allclose(off[:, [0, 2]], 0.0, atol=1e-12)         # along the normal only
    assert np.allclose(np.cumsum(step, axis=0), off)
    far = path + np.array([0.0, -0.04, 0.0])
    assert R.travel_bow(far, wall.vertices, wall.faces, wall.vertex_normals, 0.03) is None
