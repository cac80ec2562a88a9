"""Point clouds to disk meshes: cleaning, normals, charts, boundary peeling, real scans."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from ssk_cli.errors import InputError, SskWarning
from ssk_cli.surface import cloud as C
from ssk_cli.surface import mesh as M
from ssk_cli.surface.canvas import make_canvas, scan_viewpoint, to_ply_bytes
from ssk_cli.surface.load import cloud_to_surface, cloud_to_surface_report, load_surface


def is_disk(surface):
    faces = surface.faces
    loops = M.boundary_loop_labels(M.edge_table(faces).boundary)[1]
    return M.euler_characteristic(len(surface.vertices), faces) == 1 and loops == 1


def test_nan_rows_are_refused_with_their_count():
    p = np.random.default_rng(0).uniform(size=(100, 3))
    p[[3, 7, 9]] = np.nan
    with pytest.raises(InputError, match="3 of 100 points"):
        C.finite_points(p)


def test_statistical_outlier_removal_drops_far_points_only():
    rng = np.random.default_rng(1)
    x, z = np.meshgrid(np.linspace(0, 1, 80), np.linspace(0, 1, 80))
    wall = np.column_stack([x.ravel(), rng.normal(0, 1e-4, x.size), z.ravel()])
    far = np.column_stack([rng.uniform(0, 1, 30), rng.uniform(-0.5, -0.1, 30), rng.uniform(0, 1, 30)])
    keep = C.remove_outliers(np.vstack([wall, far]), neighbors=16, std_ratio=2.0)
    assert not keep[len(wall):].any()
    assert keep[:len(wall)].mean() > 0.97


def test_voxel_centroids():
    p = np.array([[0.01, 0.01, 0.01], [0.03, 0.03, 0.03], [0.15, 0.01, 0.01], [0.17, 0.05, 0.01]])
    out = C.voxel_downsample(p, 0.1)
    expected = np.array([[0.02, 0.02, 0.02], [0.16, 0.03, 0.01]])
    np.testing.assert_allclose(out[np.argsort(out[:, 0])], expected)


def test_pca_normals_on_a_sphere_are_radial():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(4000, 3))
    p = d / np.linalg.norm(d, axis=1, keepdims=True)
    normals, _ = C.pca_normals(p, 16)
    assert np.abs(np.einsum("ij,ij->i", normals, p)).min() > 0.99


def test_peeling_recovers_a_concave_outline():
    """An L-shaped sheet: the convex hull's triangles across the notch are peeled, the L kept."""
    g = np.linspace(0, 1, 41)
    x, z = np.meshgrid(g, g)
    keep = ~((x > 0.5 + 1e-9) & (z > 0.5 + 1e-9))
    p = np.column_stack([x[keep], np.zeros(keep.sum()), z[keep]])
    p += np.random.default_rng(3).normal(0, 1e-4, p.shape) * [1, 0, 1]
    s = cloud_to_surface(p, viewpoint=(0.5, -1.0, 0.5), outlier_neighbors=0, smooth=False)
    assert is_disk(s)
    assert s.area == pytest.approx(0.75, rel=0.01)        # the L, not its convex hull (0.875)
    assert np.all(s.vertex_normals[:, 1] < -0.99)


def test_wide_arc_takes_the_cylinder_chart_and_stays_a_disk():
    rng = np.random.default_rng(4)
    n = 20000
    angle = rng.uniform(-1.9, 1.9, n)            # +-109 degrees: a plane chart would fold
    z = rng.uniform(0, 1.0, n)
    p = np.column_stack([0.5 * np.sin(angle), 0.5 - 0.5 * np.cos(angle), z])
    s, report = cloud_to_surface_report(p, viewpoint=(0, -3, 0.5))
    assert report.chart.startswith("cylinder")
    assert is_disk(s)
    exact = 0.5 * 3.8 * 1.0       # a random sample's ragged outline loses a few spacings' width
    assert exact * 0.93 < s.area < exact
    # normals point outward (toward the robot side), i.e. away from the axis
    radial = s.vertices.copy()
    radial[:, 1] -= 0.5
    radial[:, 2] = 0
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", s.vertex_normals, radial).min() > 0.9
    plane = np.column_stack([rng.uniform(0, 1, 3000), np.zeros(3000), rng.uniform(0, 1, 3000)])
    assert C.choose_chart(plane, np.tile([0, -1.0, 0], (3000, 1)))[1] == "plane"


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_noisy_column_scan_gives_the_column_within_the_noise():
    w, d, h = 2.6, 0.3, 2.0
    r = (w ** 2 / 4 + d ** 2) / (2 * d)
    sigma = 0.002
    p = make_canvas("column", points=40000, noise=sigma, seed=5)
    data = to_ply_bytes(p, comments=("ssk_viewpoint 0 -2 1",))
    s = load_surface("scan.ply", data)
    assert s.source == "cloud" and is_disk(s)
    again = load_surface("scan.ply", data)                    # deterministic
    np.testing.assert_array_equal(again.vertices, s.vertices)
    np.testing.assert_array_equal(again.faces, s.faces)
    distance = np.abs(np.hypot(s.vertices[:, 0], s.vertices[:, 1] - r) - r)
    assert np.sqrt(np.mean(distance ** 2)) < sigma          # smoothing beats the raw noise
    assert distance.max() < 6 * sigma                        # every flying pixel is gone
    assert len(s.vertices) < len(p) - 0.004 * 40000
    # normals: unit, toward the camera / robot, close to the true column normals
    true_normal = np.column_stack([s.vertices[:, 0], s.vertices[:, 1] - r, np.zeros(len(s.vertices))])
    true_normal /= np.linalg.norm(true_normal, axis=1, keepdims=True)
    cosine = np.einsum("ij,ij->i", s.vertex_normals, true_normal)
    assert np.median(cosine) > 0.995 and cosine.min() > 0
    exact = r * 2 * np.arcsin(w / (2 * r)) * h
    assert s.area == pytest.approx(exact, rel=0.05)


def test_viewpoint_decides_the_side():
    grid, _ = make_canvas("plane", grid=(40, 30))
    p = grid + np.random.default_rng(0).normal(0, 1e-3, grid.shape) * [1, 0, 1]
    front = cloud_to_surface(p, viewpoint=scan_viewpoint("plane"))
    back = cloud_to_surface(p, viewpoint=(0, 2, 1))
    assert np.all(front.vertex_normals[:, 1] < -0.99)
    assert np.all(back.vertex_normals[:, 1] > 0.99)
    tri = front.vertices[front.faces]
    face_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(face_normal[:, 1] < 0)                     # faces re-wound to agree


def test_voxel_option_reduces_the_cloud():
    p = make_canvas("plane", width=1.0, height=1.0, points=20000, seed=0)
    s, report = cloud_to_surface_report(p, voxel=0.02, viewpoint=(0, -2, 0.5))
    assert report.n_after_voxel == pytest.approx(2500, rel=0.1)
    assert is_disk(s) and s.area == pytest.approx(1.0, rel=0.06)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_stanford_range_scan_meshes_as_a_disk(shared_data):
    path = shared_data / "mesh" / "scans" / "bun000.ply"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = load_surface(path.name, path.read_bytes())
    assert s.source == "cloud" and is_disk(s)
    assert len(s.vertices) > 0.8 * 40256
    np.testing.assert_allclose(np.linalg.norm(s.vertex_normals, axis=1), 1.0, atol=1e-9)


def test_dome_scan_keeps_its_slanted_rim():
    """Seen from the camera the dome's rim is nearly edge-on; it must not be peeled away."""
    p = make_canvas("hemisphere", points=15000, noise=0.001, seed=2)
    s, report = cloud_to_surface_report(p, viewpoint=scan_viewpoint("hemisphere"))
    assert report.chart == "plane" and is_disk(s)
    # the camera 2.3 m from the centre sees the cap cos(theta) > 0.3 / 2.3
    visible = 2 * np.pi * 0.3 ** 2 * (1 - 0.3 / 2.3)
    assert s.area == pytest.approx(visible, rel=0.03)
    centre = np.array([0.0, 0.3, 0.3])
    outward = np.einsum("ij,ij->i", s.vertex_normals, (s.vertices - centre) / 0.3)
    assert np.median(outward) > 0.99 and outward.min() > 0


def test_a_column_without_station_or_viewpoint_faces_its_convex_side_wherever_the_origin_is():
    """The origin of the coordinates is no scanner: the column canvas (bulging toward the robot
    at -y) gets outward normals, silently, with the origin on the wall, in front or behind it."""
    p = make_canvas("column", points=8000, seed=3)          # world frame: the origin is on the wall
    for shift in (0.0, 5.0, -5.0):                            # origin on the wall, 5 m in front, 5 m behind
        with warnings.catch_warnings():
            warnings.simplefilter("error", SskWarning)
            s, report = cloud_to_surface_report(p + [0.0, shift, 0.0])
        assert np.all(s.vertex_normals[:, 1] < 0)
        assert (s.side, report.side.guess) == ("guess", "convex") and s.side_agreement > 0.95


def test_a_flat_cloud_without_station_or_viewpoint_warns_that_its_side_is_a_convention():
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(-1.3, 1.3, 6000), rng.normal(0, 0.001, 6000), rng.uniform(0, 2, 6000)])
    p[0] = 0.0                                              # the origin lies on the wall: toward -y
    with pytest.warns(SskWarning, match="convention"):
        s = cloud_to_surface(p)
    assert np.all(s.vertex_normals[:, 1] < 0) and s.side == "guess"
    with pytest.warns(SskWarning, match="origin 0,0,0"):
        s = cloud_to_surface(p + [0.0, -4.0, 0.0])          # the origin 4 m behind the wall
    assert np.all(s.vertex_normals[:, 1] > 0)


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_bumpy_column_scan_matches_the_bumpy_wall():
    """Figs. 10-11's bumpy column: the meshed noisy scan against the noise-free wall mesh."""
    from scipy.spatial import cKDTree

    from ssk_cli.surface.load import mesh_to_surface

    sigma = 0.002
    truth = mesh_to_surface(*make_canvas("column", bumps=0.02, seed=7, grid=(261, 201)))
    scan = make_canvas("column", bumps=0.02, seed=7, points=40000, noise=sigma)
    s = cloud_to_surface(scan, viewpoint=scan_viewpoint("column"))
    assert is_disk(s)
    _, nearest = cKDTree(truth.vertices).query(s.vertices)
    # distance along the true normal (the 1 cm grid's lateral offset adds < 0.02 mm here)
    offset = np.einsum("ij,ij->i", s.vertices - truth.vertices[nearest], truth.vertex_normals[nearest])
    assert np.sqrt(np.mean(offset ** 2)) < 0.5 * sigma
    assert np.abs(offset).max() < 5 * sigma
    cosine = np.einsum("ij,ij->i", s.vertex_normals, truth.vertex_normals[nearest])
    assert np.median(cosine) > 0.995 and cosine.min() > 0.5


@pytest.mark.parametrize("points, error, fragment", [
    (np.column_stack([np.linspace(0, 1, 50), np.full(50, 1.0), np.zeros(50)]), "GeometryError", "line"),
    (np.ones((50, 3)), "GeometryError", "coincide"),
    (np.ones((2, 3)), "EmptyInputError", "at least 3"),
    (np.zeros((0, 3)), "EmptyInputError", "at least 3"),
    (np.ones((5, 2)), "InputError", "(N, 3)"),
])
def test_degenerate_clouds(points, error, fragment):
    import ssk_cli.errors as E

    with pytest.raises(getattr(E, error), match=re.escape(fragment)):
        cloud_to_surface(points, viewpoint=(0, -2, 0))


def test_neighbour_lists_after_dropping_points_match_a_fresh_query():
    """Restricting a cloud's k-NN lists to the points kept equals querying the kept points anew."""
    from scipy.spatial import cKDTree

    from ssk_cli.surface import smooth as S

    rng = np.random.default_rng(5)
    points = rng.uniform(size=(4000, 3)) * [1.0, 1.0, 0.01]
    dist, idx = cKDTree(points).query(points, k=9)
    keep = rng.uniform(size=len(points)) > 0.05
    tree = cKDTree(points[keep])
    got_dist, got_idx = S.drop_from_neighbors(keep, dist, idx, tree)
    want_dist, want_idx = tree.query(points[keep], k=9)
    assert np.array_equal(got_idx, want_idx) and np.allclose(got_dist, want_dist)
