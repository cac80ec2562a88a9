"""straight_stroke_stretch against hand-made poses with a known stretch."""

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.surface.measure import straight_stroke_stretch


def poses_with(xy, xyz, stroke):
    n = len(xy)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1]], float)
    uv = A.UV(vertices=v, faces=[[0, 1, 2]], vertex_normals=[[0, -1, 0]] * 3, area=0.5, uv=v[:, [0, 2]],
              face_conformal=[1.0], face_area_ratio=[1.0])
    return A.Poses(position=xyz, normal=np.tile([0, -1, 0], (n, 1)), quaternion=np.tile([0, 0, 0, 1.0], (n, 1)),
                   stroke=stroke, xy=xy, pressure=np.ones(n), stroke_layer=np.zeros(stroke.max() + 1, int),
                   layer_color=["#000000"], uv=xy, face=np.zeros(n, int), surface=uv)


def test_exact_line_has_no_stretch_and_a_local_stretch_is_found():
    x = np.linspace(0, 0.2, 41)
    xy = np.column_stack([x, np.zeros_like(x)])
    exact = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    assert straight_stroke_stretch(poses_with(xy, exact, np.zeros(41, int)), window=0.03) == pytest.approx(0, abs=1e-12)
    # stretch the last 5 cm by 20 %: a 3 cm window inside it sees exactly 20 %
    warped = exact.copy()
    tail = x > 0.15
    warped[tail, 0] = 0.15 + 1.2 * (x[tail] - 0.15)
    assert straight_stroke_stretch(poses_with(xy, warped, np.zeros(41, int)), window=0.03) == pytest.approx(0.2, rel=1e-9)


def test_curved_strokes_are_ignored():
    t = np.linspace(0, np.pi, 50)
    xy = np.column_stack([np.cos(t), np.sin(t)]) * 0.1
    xyz = np.column_stack([xy[:, 0] * 2, np.zeros(50), xy[:, 1] * 2])  # doubled, but not a straight line
    assert straight_stroke_stretch(poses_with(xy, xyz, np.zeros(50, int))) == 0.0


def test_stroke_length_error_measures_on_the_reference_wall():
    """Poses 3 mm in front of the plane y = 0 snap back onto it; a line drawn 2 % long reads 2 %."""
    from ssk_cli.surface.measure import stroke_length_error

    wall = A.Surface(vertices=np.array([[x, 0.0, z] for x in (0.0, 0.5, 1.0) for z in (0.0, 0.5, 1.0)]),
                     faces=[[0, 1, 3]], vertex_normals=np.tile([0.0, -1.0, 0.0], (9, 1)), area=0.125)
    x = np.linspace(0.1, 0.6, 51)
    xy = np.column_stack([x, np.zeros_like(x)])
    stroke = np.r_[np.zeros(51, int), np.ones(51, int)]
    on = np.column_stack([x, np.full_like(x, -0.003), np.full_like(x, 0.3)])
    long = np.column_stack([0.1 + 1.02 * (x - 0.1), np.full_like(x, -0.003), np.full_like(x, 0.6)])
    poses = poses_with(np.r_[xy, xy], np.r_[on, long], stroke)
    assert stroke_length_error(poses, wall) == pytest.approx(0.02, abs=1e-12)
