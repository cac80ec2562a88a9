"""The paper's test walls: sizes (Table IV), placement, orientation, topology, scans."""

from __future__ import annotations

import io

import numpy as np
import pytest

from ssk_cli.errors import UsageError
from ssk_cli.surface import mesh as M
from ssk_cli.surface.canvas import make_canvas, scan_viewpoint, to_ply_bytes
from ssk_cli.surface.load import mesh_to_surface

TABLE_IV = {  # Table IV: dimension (cm) and the vertex / face counts of the paper's models
    "column": ((2.60, 0.30, 2.00), (49, 2), 98, 96),
    "wave": ((2.90, 0.20, 1.70), (97, 2), 194, 192),
    "curved": ((2.60, 0.15, 1.80), (376, 2), 752, 750),
}


def arc_radius(width, depth):
    return (width ** 2 / 4 + depth ** 2) / (2 * depth)


def n_boundary_loops(faces):
    return M.boundary_loop_labels(M.edge_table(faces).boundary)[1]


@pytest.mark.parametrize("kind", list(TABLE_IV))
def test_table_iv_sizes_and_counts(kind):
    size, grid, n_vertices, n_faces = TABLE_IV[kind]
    vertices, faces = make_canvas(kind, grid=grid)
    assert len(vertices) == n_vertices and len(faces) == n_faces
    np.testing.assert_allclose(np.ptp(vertices, axis=0), size, atol=2e-6)
    # standing on the floor, centred on x = 0, front face on y = 0
    np.testing.assert_allclose(vertices.min(axis=0), [-size[0] / 2, 0.0, 0.0], atol=1e-9)
    fine, _ = make_canvas(kind)          # the default tessellation has the same box
    np.testing.assert_allclose(np.ptp(fine, axis=0), size, atol=2e-6)


@pytest.mark.parametrize("kind", ["plane", "column", "wave", "curved", "hemisphere"])
def test_every_wall_is_a_disk_facing_the_robot(kind):
    vertices, faces = make_canvas(kind)
    surface = mesh_to_surface(vertices, faces)
    assert len(surface.vertices) == len(vertices)      # nothing merged or dropped
    assert M.euler_characteristic(len(surface.vertices), surface.faces) == 1
    assert n_boundary_loops(surface.faces) == 1
    # the face winding alone (no viewpoint) already points to the robot at -y
    face_normal = np.cross(*(vertices[faces[:, k]] - vertices[faces[:, 0]] for k in (1, 2)))
    assert np.all(face_normal[:, 1] < 0)
    assert np.all(surface.vertex_normals[:, 1] <= 1e-12)


def test_column_lies_on_its_cylinder_and_has_its_area():
    w, d, h = 2.6, 0.3, 2.0
    r = arc_radius(w, d)
    vertices, faces = make_canvas("column")
    distance = np.abs(np.hypot(vertices[:, 0], vertices[:, 1] - r) - r)
    assert distance.max() < 1e-9
    # analytic lateral area: radius * opening angle * height; chords make the mesh slightly smaller
    exact = r * 2 * np.arcsin(w / (2 * r)) * h
    area = M.face_areas(vertices, faces).sum()
    assert exact * (1 - 1e-4) < area < exact


def test_curved_is_concave_and_wave_follows_its_sine():
    w, d, _h = 2.6, 0.15, 1.8
    r = arc_radius(w, d)
    v, _ = make_canvas("curved")
    assert np.abs(np.hypot(v[:, 0], v[:, 1] - (d - r)) - r).max() < 1e-9
    assert v[np.argmin(np.abs(v[:, 0])), 1] == pytest.approx(d, abs=1e-5)   # centre is the far point
    v, _ = make_canvas("wave")
    t = v[:, 0] / 2.9 + 0.5
    np.testing.assert_allclose(v[:, 1], 0.1 * (1 - np.cos(3 * np.pi * t)), atol=1e-12)


def test_hemisphere_is_a_dome_of_radius_0_3_facing_minus_y():
    v, f = make_canvas("hemisphere")
    centre = np.array([0.0, 0.3, 0.3])
    np.testing.assert_allclose(np.linalg.norm(v - centre, axis=1), 0.3, atol=1e-12)
    assert v[:, 1].max() <= 0.3 + 1e-12 and v[:, 1].min() == pytest.approx(0.0, abs=1e-12)
    assert v[:, 2].min() >= -1e-12
    area = M.face_areas(v, f).sum()
    assert area == pytest.approx(2 * np.pi * 0.3 ** 2, rel=0.01)
    s = mesh_to_surface(v, f)
    outward = np.einsum("ij,ij->i", s.vertex_normals, (v - centre) / 0.3)
    assert outward.min() > 0.95


def test_bumps_are_seeded_smooth_and_of_the_asked_height():
    w, d = 2.6, 0.3
    r = arc_radius(w, d)
    a, fa = make_canvas("column", bumps=0.02, seed=3)
    b, _ = make_canvas("column", bumps=0.02, seed=3)
    c, _ = make_canvas("column", bumps=0.02, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    offset = np.hypot(a[:, 0], a[:, 1] - r) - r      # signed distance from the smooth column
    assert np.abs(offset).max() == pytest.approx(0.02, rel=0.05)
    # smooth: neighbouring vertices (2 cm apart) differ by far less than the amplitude
    edges = M.edge_table(fa).edges
    assert np.abs(offset[edges[:, 0]] - offset[edges[:, 1]]).max() < 0.004
    s = mesh_to_surface(a, fa)
    assert M.euler_characteristic(len(s.vertices), s.faces) == 1


def test_simulated_scan_noise_outliers_and_viewpoint():
    w, d, _h = 2.6, 0.3, 2.0
    r = arc_radius(w, d)
    n, sigma = 40000, 0.002
    p = make_canvas("column", points=n, noise=sigma, seed=1)
    np.testing.assert_array_equal(p, make_canvas("column", points=n, noise=sigma, seed=1))
    distance = np.hypot(p[:, 0], p[:, 1] - r) - r
    on_wall = np.abs(distance) < 6 * sigma
    assert len(p) - on_wall.sum() == pytest.approx(0.005 * n, abs=20)    # the flying pixels
    assert distance[on_wall].std() == pytest.approx(sigma, rel=0.05)
    assert abs(distance[on_wall].mean()) < 1e-4
    # area-uniform: equal halves of the arc length hold equal numbers of points
    angle = np.arctan2(p[on_wall, 0], r - p[on_wall, 1])
    assert abs(np.mean(angle > 0) - 0.5) < 0.01
    assert scan_viewpoint("column") == (0.0, -2.0, 1.0)


def test_scan_of_the_dome_keeps_only_what_the_camera_sees():
    p = make_canvas("hemisphere", points=5000, noise=0.0, seed=0)
    centre = np.array([0.0, 0.3, 0.3])
    on = np.abs(np.linalg.norm(p - centre, axis=1) - 0.3) < 1e-9
    camera = np.array(scan_viewpoint("hemisphere"))
    facing = np.einsum("ij,ij->i", (p[on] - centre), camera - p[on])
    assert facing.min() > 0 and on.sum() < 5000


def test_ply_bytes_read_back_by_trimesh():
    import trimesh

    v, f = make_canvas("wave", grid=(97, 2))
    mesh = trimesh.load(io.BytesIO(to_ply_bytes(v, f, comments=("hello",))), file_type="ply", process=False)
    np.testing.assert_array_equal(mesh.vertices, v)
    np.testing.assert_array_equal(mesh.faces, f)
    cloud = trimesh.load(io.BytesIO(to_ply_bytes(v, normals=np.tile([0, -1.0, 0], (len(v), 1)))),
                         file_type="ply", process=False)
    assert isinstance(cloud, trimesh.PointCloud)
    np.testing.assert_array_equal(cloud.vertices, v)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"kind": "torus"}, "unknown canvas"),
    ({"kind": "column", "depth": 2.0}, "half circle"),
    ({"kind": "plane", "width": -1.0}, "positive"),
    ({"kind": "column", "grid": (1, 2)}, "at least 2"),
    ({"kind": "column", "bumps": -0.1}, "bumps"),
    ({"kind": "column", "points": 2}, "points"),
])
def test_bad_canvas_options(kwargs, fragment):
    kind = kwargs.pop("kind")
    with pytest.raises(UsageError, match=fragment):
        make_canvas(kind, **kwargs)
