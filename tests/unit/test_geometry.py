"""The shared geometry kernel against analytic truths and a second method (scipy's rotations)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ssk_cli import geometry as G


def _box_corner():
    """Right triangle legs 3 (x) and 4 (y) in z = 0, and its mirror: areas 6, normals ±z."""
    V = np.array([[0.0, 0, 0], [3, 0, 0], [0, 4, 0], [0, -4, 0]])
    F = np.array([[0, 1, 2], [0, 1, 3]])
    return V, F


def test_face_areas_and_normals_of_right_triangles():
    V, F = _box_corner()
    assert np.allclose(G.face_areas(V, F), [6.0, 6.0])
    assert G.surface_area(V, F) == pytest.approx(12.0)
    assert np.allclose(G.face_normals(V, F), [[0, 0, 1], [0, 0, -1]])
    assert np.allclose(G.triangle_areas(V[F]), [6.0, 6.0])
    assert np.allclose(np.linalg.norm(G.face_cross(V, F), axis=1), 12.0)   # 2 x area


def test_degenerate_face_has_zero_normal():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert np.allclose(G.face_normals(V, np.array([[0, 1, 2]])), 0.0)


def test_vertex_normals_of_a_sphere_point_outward():
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
    n = G.vertex_normals(s.vertices, s.faces)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.min(np.einsum("ij,ij->i", n, s.vertices / 2.0)) > 0.99       # radial, to 1 %
    # a mixed winding, oriented toward the radial direction, gives the same normals back
    mixed = s.faces.copy()
    mixed[::3] = mixed[::3, ::-1]
    assert np.allclose(G.vertex_normals(s.vertices, mixed, toward=s.vertices), n)
    # unreferenced vertices stay zero
    V = np.vstack([s.vertices, [[9.0, 9, 9]]])
    assert np.allclose(G.vertex_normals(V, s.faces)[-1], 0.0)


def test_orient_faces_follows_the_given_normals():
    V, F = _box_corner()
    up = np.tile([0.0, 0, 1], (4, 1))
    out = G.orient_faces(V, F, up)
    assert np.allclose(G.face_normals(V, out), [[0, 0, 1], [0, 0, 1]])
    assert (out[0] == F[0]).all()


def test_barycentric_reproduces_points_and_clips_outside():
    rng = np.random.default_rng(0)
    tri = rng.normal(size=(50, 3, 2))
    w = rng.dirichlet([1, 1, 1], size=50)
    points = np.einsum("nk,nkd->nd", w, tri)
    assert np.allclose(G.barycentric(tri, points), w)
    # a point beyond vertex 0 clips to that vertex
    t = np.array([[[0.0, 0], [1, 0], [0, 1]]])
    assert np.allclose(G.barycentric(t, np.array([[-1.0, -1.0]])), [[1, 0, 0]])
    # degenerate triangle: the centroid weights
    flat = np.array([[[0.0, 0], [1, 0], [2, 0]]])
    assert np.allclose(G.barycentric(flat, np.array([[0.5, 0.0]])), [[1 / 3] * 3])
    values = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0]])
    assert np.allclose(G.interpolate(np.array([[0.5, 0.25, 0.25]]), np.array([[0, 1, 2]]), values),
                       [[0.25, 0.5, 0.0]])


def test_quaternion_matrix_round_trip_matches_scipy():
    R = Rotation.random(200, random_state=4)
    q = R.as_quat()
    assert np.allclose(G.quat_to_matrix(q), R.as_matrix(), atol=1e-12)
    assert np.allclose(G.quat_to_matrix(q[3]), R[3].as_matrix(), atol=1e-12)
    assert np.allclose(G.quat_to_matrix(q[3], normalize=False), R[3].as_matrix(), atol=1e-12)
    assert np.allclose(G.quat_to_matrix(2.0 * q), R.as_matrix(), atol=1e-12)   # normalised
    back = G.matrix_to_quat(R.as_matrix())
    assert np.allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)      # same rotation (±q)
    assert back.shape == (200, 4)
    # every branch of the method: trace largest, and each diagonal element largest
    for m in (np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])):
        assert np.allclose(G.quat_to_matrix(G.matrix_to_quat(m)), m, atol=1e-12)
    assert np.allclose(G.matrix_to_quat(np.diag([1.0, -1, -1])), [1, 0, 0, 0])   # pi about x


def test_quat_multiply_and_axis_angle():
    a, b = Rotation.random(30, random_state=1), Rotation.random(30, random_state=2)
    prod = G.quat_multiply(a.as_quat(), b.as_quat())
    assert np.allclose(G.quat_to_matrix(prod), (a * b).as_matrix(), atol=1e-12)
    q = G.axis_angle_quat(np.array([0.0, 0, 1]), np.pi / 2)
    assert np.allclose(G.quat_to_matrix(q) @ [1.0, 0, 0], [0, 1, 0])


def test_smallest_eigenvectors_match_lapack():
    """The closed-form least-variance direction against numpy's LAPACK eigh, on covariances of
    every shape: sheets (one tiny eigenvalue), disks (two equal large ones), random spectra."""
    rng = np.random.default_rng(3)
    n = 3000
    rotations = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    spectra = np.sort(rng.uniform(0.0, 1.0, size=(n, 3)) ** 3, axis=1) * 1e-4
    spectra[: n // 3, 0] *= 1e-8                      # clean sheets
    spectra[n // 3: 2 * n // 3, 2] = spectra[n // 3: 2 * n // 3, 1]   # round neighbourhoods
    cov = np.einsum("nij,nj,nkj->nik", rotations, spectra, rotations)
    got = G.smallest_eigenvectors(cov)
    want = np.linalg.eigh(cov)[1][:, :, 0]
    assert np.allclose(np.linalg.norm(got, axis=1), 1.0)
    separated = (spectra[:, 1] - spectra[:, 0]) > 1e-3 * spectra[:, 2]
    assert separated.sum() > 0.9 * n
    angle = np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", got, want)), 0.0, 1.0))
    assert angle[separated].max() < 1e-6
    # a multiple of the identity has every direction; +z is returned, not NaN
    assert np.allclose(G.smallest_eigenvectors(np.stack([np.eye(3), np.zeros((3, 3))])), [[0, 0, 1], [0, 0, 1]])


def test_morton_order_interleaves_the_coordinate_bits():
    """Against bit-by-bit interleaving of integer coordinates (x in bit 0, y in 1, z in 2, ...)."""
    rng = np.random.default_rng(4)
    grid = rng.integers(0, 2 ** 21, size=(500, 3)).astype(float)
    grid[0], grid[1] = 0.0, 2 ** 21 - 1                 # the bounding cube is exactly 2^21 - 1 steps

    def interleaved(v):
        return sum(((int(v[d]) >> b) & 1) << (3 * b + d) for b in range(21) for d in range(3))
    expected = np.argsort([interleaved(v) for v in grid], kind="stable")
    assert np.array_equal(G.morton_order(grid), expected)
    assert np.array_equal(G.morton_order(np.zeros((4, 3))), np.arange(4))   # ties keep their order
