"""Shared geometry kernel: small pure numpy functions on triangles, normals and rotations.

Conventions: a mesh is ``vertices (V, 3) float`` in metres and ``faces (F, 3) int``; a face's
*winding normal* follows the right-hand rule on (v0, v1, v2). Quaternions are ``(x, y, z, w)``
as pybullet (and scipy) use them. Every function is vectorised over leading axes where stated
and has no side effects; every module that needs one of these uses this one.
"""

from __future__ import annotations

import numpy as np


# ----------------------------------------------------------------------------------------
# triangles
def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products (N, 3) of ``a``, ``b`` (N, 3): the same operations as
    ``np.cross`` (so the same bits), without its generic axis handling (about twice as fast)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    np.subtract(a1 * b2, a2 * b1, out=out[:, 0])
    np.subtract(a2 * b0, a0 * b2, out=out[:, 1])
    np.subtract(a0 * b1, a1 * b0, out=out[:, 2])
    return out


def face_cross(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) cross products (v1 - v0) x (v2 - v0): winding normals of length 2 x area (m²)."""
    v = np.asarray(vertices)[np.asarray(faces)]
    return cross3(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])


def triangle_areas(triangles: np.ndarray) -> np.ndarray:
    """(F,) areas (m²) of triangles given by their corners (F, 3, 3)."""
    t = np.asarray(triangles)
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F,) triangle areas (m²) of a mesh (V, 3), (F, 3)."""
    return 0.5 * np.linalg.norm(face_cross(vertices, faces), axis=1)


def surface_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Total area (m²) of a mesh (V, 3), (F, 3)."""
    return float(face_areas(vertices, faces).sum())


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) unit winding normals; degenerate (zero-area) faces get zero rows."""
    cross = face_cross(vertices, faces)
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return np.divide(cross, length, out=np.zeros_like(cross, dtype=float), where=length > 0)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray, toward: np.ndarray | None = None) -> np.ndarray:
    """(V, 3) unit area-weighted vertex normals following the face winding.

    With ``toward`` (V, 3) each face's normal is first flipped where it disagrees with the sum
    of ``toward`` at its corners (so a mesh of mixed winding gets normals on one side).
    Vertices used by no face (or only by degenerate faces) get zero rows.
    """
    vertices = np.asarray(vertices)
    faces = np.asarray(faces)
    cross = face_cross(vertices, faces)
    if toward is not None:
        toward = np.asarray(toward)
        cross *= np.where(np.einsum("ij,ij->i", cross, toward[faces].sum(axis=1)) < 0, -1.0, 1.0)[:, None]
    corners = faces.ravel()                        # face f's corners at 3f, 3f + 1, 3f + 2
    normals = np.column_stack([np.bincount(corners, weights=np.repeat(cross[:, j], 3), minlength=len(vertices))
                               for j in range(3)]) if len(faces) else np.zeros_like(vertices, dtype=float)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def orient_faces(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(F, 3) faces re-wound so that each winding normal agrees with its corners' ``normals`` (V, 3)."""
    wanted = np.asarray(normals)[faces].sum(axis=1)
    flip = np.einsum("ij,ij->i", face_cross(vertices, faces), wanted) < 0
    out = np.array(faces, copy=True)
    out[flip] = out[flip][:, ::-1]
    return out


def smallest_eigenvectors(matrices: np.ndarray) -> np.ndarray:
    """Unit eigenvectors (N, 3), sign arbitrary, of the smallest eigenvalue of symmetric 3x3
    ``matrices`` (N, 3, 3) — a covariance's least-variance direction, a point set's normal.

    Closed form, several times faster than a LAPACK call per matrix: the eigenvalue from the
    trigonometric solution of the characteristic cubic (with B = (A - q I) / p, q = tr A / 3,
    p² = tr (A - q I)² / 6: λ = q + 2 p cos(acos(det B / 2) / 3 + 2π/3)), the vector as the
    longest cross product of two rows of A - λ I (they span the plane it is normal to). Where
    the smallest eigenvalue is (nearly) double, any unit vector of its eigenspace is as right;
    a multiple of the identity gives +z.
    """
    a = np.asarray(matrices, dtype=float)
    a00, a01, a02, a11, a12, a22 = a[:, 0, 0], a[:, 0, 1], a[:, 0, 2], a[:, 1, 1], a[:, 1, 2], a[:, 2, 2]
    q = (a00 + a11 + a22) / 3.0
    d0, d1, d2 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) / 6.0)
    det = d0 * (d1 * d2 - a12 * a12) - a01 * (a01 * d2 - a12 * a02) + a02 * (a01 * a12 - d1 * a02)
    half = np.divide(det, 2.0 * p ** 3, out=np.zeros_like(p), where=p > 0)
    smallest = q + 2.0 * p * np.cos(np.arccos(np.clip(half, -1.0, 1.0)) / 3.0 + 2.0 * np.pi / 3.0)
    r = np.stack([a00 - smallest, a01, a02, a01, a11 - smallest, a12, a02, a12, a22 - smallest])
    rows = r.reshape(3, 3, -1)                                             # row i, column j, matrix
    crosses = np.stack([np.cross(rows[i], rows[j], axis=0) for i, j in ((0, 1), (0, 2), (1, 2))])
    lengths = np.einsum("kjn,kjn->kn", crosses, crosses)                   # (3 pairs, N)
    best = np.argmax(lengths, axis=0)
    column = np.arange(len(a))
    vector = crosses[best, :, column]                                      # (N, 3)
    length = np.sqrt(lengths[best, column])
    out = np.divide(vector, length[:, None], out=np.zeros_like(vector), where=length[:, None] > 0)
    out[length <= 0] = (0.0, 0.0, 1.0)
    return out


def morton_order(points: np.ndarray) -> np.ndarray:
    """A permutation (N,) of ``points`` (N, 3) along the Z-order (Morton) curve of their
    bounding cube cut into 2^21 steps per axis: points close in space end up close in the
    array, so neighbour queries and the gathers that follow them stay in the CPU's cache (a
    k-d tree query of a 156k-point scan in random order took 1.8x as long). Deterministic; ties
    keep their input order."""
    points = np.asarray(points, dtype=float)
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    low = points.min(axis=0)
    span = float(np.max(points.max(axis=0) - low))
    steps = (1 << 21) - 1
    grid = np.zeros(points.shape, dtype=np.uint64) if not span > 0 else \
        np.clip((points - low) * (steps / span), 0, steps).astype(np.uint64)
    code = np.zeros(len(points), dtype=np.uint64)
    for axis in range(3):
        x = grid[:, axis]
        for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                            (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
            x = (x | (x << np.uint64(shift))) & np.uint64(mask)   # spread the bits 3 apart
        code |= x << np.uint64(axis)
    return np.argsort(code, kind="stable")


# ----------------------------------------------------------------------------------------
# barycentric coordinates (2-D)
def barycentric(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (N, 3) of points (N, 2) in their own triangles (N, 3, 2), clipped
    to >= 0 and renormalised (the points are meant to lie in, or on the edge of, the triangle).
    A degenerate triangle gives (1/3, 1/3, 1/3)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    safe = np.where(np.abs(det) > 0, det, 1.0)
    w1 = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / safe
    w2 = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / safe
    w = np.clip(np.stack([1.0 - w1 - w2, w1, w2], axis=1), 0.0, None)
    w[np.abs(det) == 0] = 1.0 / 3.0
    return w / w.sum(axis=1, keepdims=True)


def interpolate(weights: np.ndarray, corners: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Barycentric interpolation: (N, D) = sum_k weights[n, k] * values[corners[n, k]].

    weights (N, 3); corners (N, 3) int vertex indices; values (V, D)."""
    return np.einsum("nk,nkd->nd", weights, np.asarray(values)[corners])


# ----------------------------------------------------------------------------------------
# rotations
def quat_to_matrix(q: np.ndarray, *, normalize: bool = True) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) = (x, y, z, w).

    ``normalize=False`` skips dividing by |q| (for quaternions known to be unit, e.g. from
    pybullet, in a control loop); a single (4,) quaternion takes a fast scalar path."""
    q = np.asarray(q, float)
    if normalize:
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    if q.ndim == 1:
        x, y, z, w = q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) = (x, y, z, w) of rotation matrices (..., 3, 3).

    Markley's method: build the quaternion from the largest of trace and diagonal (no
    cancellation), then normalise; for a nearly orthonormal matrix it is the closest rotation's
    quaternion to first order. The sign is the one the chosen branch gives (q and -q are the
    same rotation)."""
    R = np.asarray(R, float)
    shape = R.shape[:-2]
    m = R.reshape(-1, 3, 3)
    n = len(m)
    diag = np.einsum("nii->ni", m)
    trace = diag.sum(axis=1)
    choice = np.argmax(np.column_stack([diag, trace]), axis=1)
    q = np.empty((n, 4))
    rows = np.arange(n)
    t = choice == 3
    q[t, 0] = m[t, 2, 1] - m[t, 1, 2]
    q[t, 1] = m[t, 0, 2] - m[t, 2, 0]
    q[t, 2] = m[t, 1, 0] - m[t, 0, 1]
    q[t, 3] = 1.0 + trace[t]
    s = rows[~t]
    i = choice[s]
    j, k = (i + 1) % 3, (i + 2) % 3
    q[s, i] = 1.0 - trace[s] + 2.0 * m[s, i, i]
    q[s, j] = m[s, j, i] + m[s, i, j]
    q[s, k] = m[s, k, i] + m[s, i, k]
    q[s, 3] = m[s, k, j] - m[s, j, k]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q.reshape(shape + (4,))


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a * b (..., 4) of quaternions (..., 4) = (x, y, z, w): rotate by b, then a."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def axis_angle_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) = (x, y, z, w) turning ``angle`` (...,) rad about unit ``axis`` (..., 3)."""
    axis = np.asarray(axis, float)
    half = 0.5 * np.asarray(angle, float)[..., None]
    return np.concatenate([axis * np.sin(half), np.cos(half)], axis=-1)
