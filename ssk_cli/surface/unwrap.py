"""Parameterization Ω of a disk-topology surface: LSCM, orthographic projection, ARAP.

Paper §V: the drawing is placed in a 2-D domain Ω and carried onto the wall by the inverse
of the map surface → Ω. Whatever the method, Ω is normalised the same way (SPEC):

* not mirrored — seen from the drawing side (the side the vertex normals point to), +u runs
  to the right and +v up, i.e. UV triangles keep the orientation of the 3-D faces as seen
  from that side;
* upright — the area-weighted image of world up (+z, projected on each face) maps to +v;
* scaled so that Ω's area equals the surface's (for LSCM/ARAP this fixes the free scale);
* translated so that Ω's bounding-box centre is at (0, 0).

Distortion is measured per face from the Jacobian J (2×2) of the 3-D → 2-D map in a local
orthonormal frame of the face: ``face_conformal = σ1/σ2`` (1 = conformal) and
``face_area_ratio = det J`` = UV area / 3-D area, negative on flipped triangles.
"""

from __future__ import annotations

import warnings

import numpy as np

from .. import progress, tolerances
from ..artifacts import UV, Surface
from ..errors import GeometryError, SskWarning, UsageError
from ..geometry import cross3, face_areas, face_cross
from .options import UNWRAP_METHODS, UnwrapOptions

METHODS = UNWRAP_METHODS
#: σ1/σ2 reported for UV triangles collapsed to a segment or a point (σ2 = 0)
CONFORMAL_CAP = 1e6
ARAP_ITERATIONS = 30
WORLD_UP = np.array([0.0, 0.0, 1.0])


# ----------------------------------------------------------------------------------------
# per-face geometry
def face_geometry(vertices: np.ndarray, faces: np.ndarray):
    """Local orthonormal frames of the faces.

    Returns ``(t1, t2, normal, area, local)``: tangent axes t1, t2 and winding normal (F,3
    each, unit; t1 along edge 0→1), 3-D areas (F,) m², and ``local`` (F,2,2) whose columns
    are the edges 0→1, 0→2 in (t1, t2) coordinates (metres).
    """
    p0, p1, p2 = (vertices[faces[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    cross = cross3(e1, e2)
    double_area = np.linalg.norm(cross, axis=1)
    len1 = np.linalg.norm(e1, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t1 = e1 / np.where(len1 > 0, len1, 1.0)[:, None]
        normal = cross / np.where(double_area > 0, double_area, 1.0)[:, None]
    t2 = cross3(normal, t1)
    local = np.zeros((len(faces), 2, 2))
    local[:, 0, 0] = len1
    local[:, 0, 1] = np.sum(e2 * t1, axis=1)
    local[:, 1, 1] = np.sum(e2 * t2, axis=1)
    return t1, t2, normal, 0.5 * double_area, local


def face_jacobians(local: np.ndarray, area: np.ndarray, faces: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Jacobians (F,2,2) of the map from each face's local (t1, t2) frame to UV.

    ``J = B A⁻¹`` with A = ``local`` edges and B the UV edges; NaN on 3-D-degenerate faces.
    """
    q0 = uv[faces[:, 0]]
    uv_edges = np.stack([uv[faces[:, 1]] - q0, uv[faces[:, 2]] - q0], axis=2)  # (F,2,2) columns
    a, b, d = local[:, 0, 0], local[:, 0, 1], local[:, 1, 1]
    ok = area > tolerances.DEGENERATE_AREA
    inv = np.full_like(local, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv[ok, 0, 0] = 1.0 / a[ok]
        inv[ok, 0, 1] = -b[ok] / (a[ok] * d[ok])
        inv[ok, 1, 0] = 0.0
        inv[ok, 1, 1] = 1.0 / d[ok]
    return uv_edges @ inv


def singular_values_2x2(jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form singular values σ1 ≥ σ2 ≥ 0 of a stack of 2×2 matrices (F,2,2)."""
    a, b, c, d = jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 0], jac[:, 1, 1]
    q = np.hypot(0.5 * (a + d), 0.5 * (c - b))
    r = np.hypot(0.5 * (a - d), 0.5 * (c + b))
    return q + r, np.abs(q - r)


def face_uv_tangents(vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """3-D images (F,3) of the UV directions +u and +v per face: ∂X/∂u, ∂X/∂v (m per m).

    Zero on faces whose UV triangle is degenerate.
    """
    p0 = vertices[faces[:, 0]]
    edges3 = np.stack([vertices[faces[:, 1]] - p0, vertices[faces[:, 2]] - p0], axis=2)  # (F,3,2)
    q0 = uv[faces[:, 0]]
    du1, dv1 = (uv[faces[:, 1]] - q0).T
    du2, dv2 = (uv[faces[:, 2]] - q0).T
    det = du1 * dv2 - du2 * dv1
    ok = np.abs(det) > tolerances.DEGENERATE_AREA
    inv = np.zeros((len(faces), 2, 2))
    safe = np.where(ok, det, 1.0)
    inv[:, 0, 0], inv[:, 0, 1] = dv2 / safe, -du2 / safe
    inv[:, 1, 0], inv[:, 1, 1] = -dv1 / safe, du1 / safe
    inv[~ok] = 0.0
    grad = edges3 @ inv  # (F,3,2)
    return grad[:, :, 0], grad[:, :, 1]


def weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    """The ``q``-quantile (0..1) of ``values`` weighted by ``weights`` (e.g. face areas)."""
    return weighted_quantiles(values, weights, (q,))[0]


def weighted_quantiles(values: np.ndarray, weights: np.ndarray, qs) -> tuple[float, ...]:
    """:func:`weighted_quantile` of ``values`` (N,) weighted by ``weights`` (N,) at each of
    ``qs`` (0..1), from one sort."""
    if len(values) == 0:
        return tuple(1.0 for _ in qs)
    order = np.argsort(values)
    cum = np.cumsum(weights[order])
    if cum[-1] <= 0:
        return tuple(float(np.quantile(values, q)) for q in qs)
    ranked = values[order]
    return tuple(float(ranked[min(np.searchsorted(cum, q * cum[-1]), len(values) - 1)]) for q in qs)


# ----------------------------------------------------------------------------------------
# checks
def _check_disk(surface: Surface) -> tuple[np.ndarray, np.ndarray]:
    """The boundary vertex ids (B,) and boundary half-edges (E, 2), in face order, of a
    single-piece open surface (:func:`_disk_topology` without its edge table)."""
    return _disk_topology(surface)[:2]


def _disk_topology(surface: Surface):
    """``(boundary, boundary_edges, table)``: the boundary vertex ids (B,), the boundary
    half-edges (E, 2) in face order and the mesh's :class:`~ssk_cli.surface.mesh.EdgeTable`, of
    a single-piece open surface; GeometryError otherwise. One integer sort of the edges
    (:func:`ssk_cli.surface.mesh.edge_table`, reused by LSCM's assembly) and a scipy component
    count over the unique edges: cheaper than igl.boundary_loop + igl.facet_components."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from .mesh import edge_table

    faces = surface.faces
    n = len(surface.vertices)
    if len(faces) == 0 or n < 3:
        raise GeometryError("the surface has no triangles: give a surface mesh with faces")
    used = np.zeros(n, dtype=bool)
    used[faces.ravel()] = True
    if not used.all():
        raise GeometryError(f"the surface has {int((~used).sum())} vertices that no triangle uses: "
                            "clean it with 'ssk surface' first")
    del used
    table = edge_table(faces)
    graph = coo_matrix((np.ones(len(table.edges), dtype=np.int8), (table.edges[:, 0], table.edges[:, 1])),
                       shape=(n, n))
    n_comp, _ = connected_components(graph, directed=False)
    del graph
    if n_comp > 1:
        raise GeometryError(f"the surface has {n_comp} separate pieces; unwrap needs one disk: "
                            "keep the largest piece with 'ssk surface'")
    boundary_edges = table.boundary
    boundary = np.unique(boundary_edges)
    if len(boundary) < 3:
        raise GeometryError("the surface is closed (it has no boundary), so it cannot be unwrapped "
                            "into a plane: cut it open or crop it to the part to draw on")
    return boundary, boundary_edges, table


def _far_apart_pins(vertices: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """Two boundary vertices (of ids ``boundary``) far apart: the one farthest from the boundary's
    centroid and the one farthest from that (a rigid-motion invariant choice)."""
    p = vertices[boundary]
    first = int(np.argmax(np.linalg.norm(p - p.mean(axis=0), axis=1)))
    second = int(np.argmax(np.linalg.norm(p - p[first], axis=1)))
    return boundary[[first, second]]


# ----------------------------------------------------------------------------------------
# the three maps (raw: orientation and scale are normalised afterwards)
def lscm_matrix(vertices: np.ndarray, faces: np.ndarray, boundary_edges: np.ndarray):
    """The LSCM energy's matrix Q (2V, 2V), sparse symmetric, in x = (u_0..u_V-1, v_0..v_V-1):
    E(x) = ½ xᵀ Q x = Dirichlet energy − UV area (Lévy et al. 2002 as Mullen et al. 2008 write
    it), the cotangent Laplacian twice minus twice the area form of the ``boundary_edges``
    (E, 2) half-edges, in face order (Ω's area is ½ Σ u_i v_j − u_j v_i over them)."""
    import igl
    from scipy import sparse

    n = len(vertices)
    laplacian = -igl.cotmatrix(vertices, faces)                       # positive semi-definite
    i, j = boundary_edges[:, 0], boundary_edges[:, 1]
    half = np.full(len(i), 0.5)
    # the area form xᵀ A x with A[u_i, v_j] = ½, A[u_j, v_i] = -½, symmetrised
    area = sparse.coo_matrix((np.r_[half, -half], (np.r_[i, j], np.r_[j + n, i + n])), shape=(2 * n, 2 * n))
    area = area + area.T
    return (sparse.block_diag([laplacian, laplacian]) - area).tocsr()


def half_cotangents(vertices: np.ndarray, faces: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
    """(F, 3) ½ cot of each face's angle at corner k, the weight of the edge opposite it
    (between corners k+1 and k+2) in the cotangent Laplacian; computed ``chunk`` faces at a
    time so that no (F, 3, 3) array is made. Exact to rounding, as igl.cotmatrix's entries."""
    out = np.empty((len(faces), 3))
    for start in range(0, len(faces), chunk):
        tri = vertices[faces[start:start + chunk]]                      # (c, 3, 3)
        for k in range(3):
            e1 = tri[:, (k + 1) % 3] - tri[:, k]
            e2 = tri[:, (k + 2) % 3] - tri[:, k]
            with np.errstate(invalid="ignore", divide="ignore"):
                out[start:start + chunk, k] = 0.5 * np.einsum("ij,ij->i", e1, e2) / np.linalg.norm(
                    cross3(e1, e2), axis=1)
    return out


def cotangent_edges(vertices: np.ndarray, faces: np.ndarray, table=None):
    """The cotangent Laplacian of a mesh (V vertices, F faces) as its undirected edges: (lo, hi)
    (E',) vertex indices (lo < hi), their summed ½-cotangent weights (E',) and the diagonal (V,)
    (the weights' sums per vertex). The faces' half-edges are sorted once by
    :func:`ssk_cli.surface.mesh.edge_table` (``table``: that table if already made). An edge of
    weight exactly 0 (the diagonal of a right-angled grid cell) is left out, as igl.cotmatrix's
    matrix leaves it: it would only add fill to a factor."""
    from .mesh import edge_table

    n = len(vertices)
    table = edge_table(faces) if table is None else table
    weights = half_cotangents(vertices, faces)
    # half-edge rows f, F+f, 2F+f are the edges (0,1), (1,2), (2,0): opposite corners 2, 0, 1
    per_half = np.concatenate([weights[:, 2], weights[:, 0], weights[:, 1]])
    del weights
    edge_weight = np.bincount(table.half_to_edge, per_half, minlength=len(table.edges))
    del per_half
    lo, hi = table.edges[:, 0], table.edges[:, 1]
    del table
    diagonal = np.bincount(lo, edge_weight, minlength=n) + np.bincount(hi, edge_weight, minlength=n)
    weighted = edge_weight != 0
    return lo[weighted], hi[weighted], edge_weight[weighted], diagonal


def lscm_triplets(vertices: np.ndarray, faces: np.ndarray, boundary_edges: np.ndarray, table=None):
    """The lower triangle of :func:`lscm_matrix` as triplets (rows, cols, values), (K,) each,
    built without the (2V, 2V) matrix: per undirected edge the summed ½-cotangent weights
    (faces' half-edges sorted once by :func:`ssk_cli.surface.mesh.edge_table`; edges of weight
    exactly 0 left out), the diagonal, and the boundary's area form. About 2·(E + V) + 2B entries, E edges, B boundary edges.
    ``table``: the faces' edge table if already made (:func:`_disk_topology`)."""
    n = len(vertices)
    lo, hi, edge_weight, diagonal = cotangent_edges(vertices, faces, table)
    del table                   # this frame's reference: the table is not needed past the weights
    i, j = boundary_edges[:, 0], boundary_edges[:, 1]
    every = np.arange(n, dtype=np.int64)
    # Q[v_j, u_i] = -1/2 and Q[v_i, u_j] = +1/2 for each boundary half-edge (i, j): v rows come last
    rows = np.concatenate([hi, every, hi + n, every + n, j + n, i + n])
    cols = np.concatenate([lo, every, lo + n, every + n, i, j])
    values = np.concatenate([-edge_weight, diagonal, -edge_weight, diagonal, np.full(len(i), -0.5),
                             np.full(len(i), 0.5)])
    return rows, cols, values


def _lscm(vertices: np.ndarray, faces: np.ndarray, boundary: np.ndarray, boundary_edges: np.ndarray,
          table=None) -> np.ndarray:
    """LSCM with two far-apart boundary vertices pinned at (0, 0) and (span, 0): Q's free block
    (symmetric positive definite once two points are pinned) solved by a supernodal sparse
    Cholesky — CHOLMOD with an AMD ordering and OpenBLAS, as cvxopt ships it. The same system
    as igl.lscm; on the 174k-vertex bench wall the solve takes 1.3 s against 5.4 s for CHOLMOD
    on a reference BLAS (cholespy) and 6.2 s for igl's simplicial factorisation. The free
    block's lower triangle is assembled as triplets (:func:`lscm_triplets`), never as the whole
    (2V, 2V) matrix and its slices: on a 2.4 M-vertex facade that saves about 2 GB. Returns
    the raw layout (V, 2) metres. (:func:`_lscm_owned` is the same, freeing its inputs.)"""
    return _lscm_owned({"vertices": vertices, "table": table}, faces, boundary, boundary_edges)


def _lscm_owned(given: dict, faces: np.ndarray, boundary: np.ndarray, boundary_edges: np.ndarray) -> np.ndarray:
    """:func:`_lscm` of ``given["vertices"]`` (V, 3) with ``given["table"]`` (the faces' edge
    table, or None), which it takes out of ``given``: they, and every other array but the
    factor's input, are freed before the factorisation, whose peak is the run's."""
    vertices, table = given.pop("vertices"), given.pop("table", None)
    n = len(vertices)
    pins = _far_apart_pins(vertices, boundary)
    span = float(np.linalg.norm(vertices[pins[1]] - vertices[pins[0]]))
    rows, cols, values = lscm_triplets(vertices, faces, boundary_edges, table)
    del vertices, table
    fixed = np.r_[pins, pins + n]
    free = np.ones(2 * n, dtype=bool)
    free[fixed] = False
    # the right-hand side -Q[free, fixed] @ known; only u of the second pin is non-zero (span)
    rhs = np.zeros(2 * n)
    at = cols == pins[1]
    np.add.at(rhs, rows[at], -span * values[at])
    at = (rows == pins[1]) & (cols != pins[1])
    np.add.at(rhs, cols[at], -span * values[at])
    del at
    rhs = rhs[free]
    keep = free[rows] & free[cols]
    index = np.cumsum(free) - 1
    rows, cols, values = index[rows[keep]], index[cols[keep]], values[keep]
    del keep, index
    system = cholmod_lower(rows, cols, values, 2 * n - 4)
    del rows, cols, values                    # the factorisation's peak holds only cvxopt's copy
    solution = cholmod_solve(system, rhs)
    del system, rhs
    x = np.zeros(2 * n)
    x[free], x[fixed] = solution, [0.0, span, 0.0, 0.0]
    return x.reshape(2, n).T


def return_freed_memory() -> None:
    """Hand the C heap's free pages back to the system (glibc's ``malloc_trim``) before a big
    allocation, so that the peak resident memory does not carry earlier temporaries that the
    allocator kept; nothing where the C library is not glibc."""
    import ctypes

    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def spd_solve(matrix, rhs: np.ndarray) -> np.ndarray:
    """x (N,) with ``matrix`` x = ``rhs`` for a sparse symmetric positive definite (N, N)
    ``matrix`` (only its lower triangle is read), by CHOLMOD's supernodal Cholesky
    (:func:`spd_solve_triplets`)."""
    from scipy import sparse

    lower = sparse.tril(matrix, format="coo")
    return spd_solve_triplets(lower.row, lower.col, lower.data, matrix.shape[0], rhs)


def spd_solve_triplets(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, size: int,
                       rhs: np.ndarray) -> np.ndarray:
    """x (N,) with A x = ``rhs`` (N,) for the sparse symmetric positive definite (N, N) A whose
    lower triangle the triplets ``rows``, ``cols``, ``values`` (K,) hold (duplicates summed),
    by CHOLMOD's supernodal Cholesky (AMD ordering) through cvxopt. The triplets are copied
    into cvxopt's matrix and may be freed by the caller meanwhile.

    Raises GeometryError when the factorisation fails (the matrix is not positive definite:
    for LSCM, a surface that is not one clean disk)."""
    return cholmod_solve(cholmod_lower(rows, cols, values, size), rhs)


def cholmod_lower(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, size: int):
    """cvxopt's sparse (size, size) matrix of the triplets (K,) each (duplicates summed)."""
    import cvxopt

    return cvxopt.spmatrix(np.asarray(values, dtype=float), np.asarray(rows, dtype=np.int64),
                           np.asarray(cols, dtype=np.int64), size=(size, size))


def cholmod_solve(system, rhs: np.ndarray) -> np.ndarray:
    """x (N,) with ``system`` x = ``rhs`` (N,), ``system`` a cvxopt sparse symmetric positive
    definite matrix of which the lower triangle is read (:func:`spd_solve_triplets`)."""
    import cvxopt
    import cvxopt.cholmod

    solution = cvxopt.matrix(np.ascontiguousarray(rhs, dtype=float).reshape(-1, 1))
    try:
        return_freed_memory()
        progress.note(f"ordering {system.size[0]:,} unknowns (AMD)")
        factor = cvxopt.cholmod.symbolic(system)
        progress.note("factorising (supernodal Cholesky)")
        cvxopt.cholmod.numeric(system, factor)
        progress.note("solving")
        cvxopt.cholmod.solve(factor, solution)
        del factor
    except (ArithmeticError, ValueError) as exc:
        raise GeometryError(f"LSCM failed on this surface (the system is not positive definite: {exc}); "
                            "check it is a clean disk mesh (run it through 'ssk surface')") from None
    return np.array(solution, dtype=float).ravel()


def _projection(vertices: np.ndarray, faces: np.ndarray, drawing_normal: np.ndarray) -> np.ndarray:
    """Orthographic projection onto the plane of the mean drawing-side normal (paper baseline)."""
    from .frames import tangent_x_axes

    e_u = tangent_x_axes(drawing_normal[None, :], np.array([1.0, 0.0, 0.0]))[0]
    e_v = np.cross(drawing_normal, e_u)
    return np.stack([vertices @ e_u, vertices @ e_v], axis=1)


def _arap(vertices: np.ndarray, faces: np.ndarray, start: np.ndarray) -> np.ndarray:
    """libigl ARAP (local/global, Liu et al. 2008) in 2-D from ``start`` (V,2); no pins, the
    dynamic term regularises the free solve. (Its spoke energies crash in libigl 2.6 with
    dim = 2, so the default per-element energy is used.)"""
    import igl

    data = igl.ARAPData()
    data.with_dynamics = True
    data.max_iter = ARAP_ITERATIONS
    try:
        igl.arap_precomputation(vertices, faces, 2, np.zeros(0, dtype=np.int32), data)
        uv = igl.arap_solve(np.zeros((0, 2)), data, np.ascontiguousarray(start))
    except (RuntimeError, ValueError) as exc:
        raise GeometryError(f"ARAP failed on this surface ({exc}); try `method` lscm") from None
    return np.asarray(uv, dtype=float)


# ----------------------------------------------------------------------------------------
def _normalise(uv: np.ndarray, faces: np.ndarray, geometry, side: float, *, rotate: bool) -> np.ndarray:
    """Unmirror, turn upright, scale to the surface's area and centre a raw UV layout."""
    return _normalised(uv, faces, geometry, side, rotate=rotate)[0]


def _normalised(uv: np.ndarray, faces: np.ndarray, geometry, side: float, *, rotate: bool):
    """:func:`_normalise`'s layout (V, 2) and, when ``rotate``, its faces' Jacobians (F, 2, 2)
    (:func:`face_jacobians` of the new layout, carried through the rotation and scale from the
    ones the rotation was chosen with: equal to rounding); None when not rotating."""
    t1, t2, _, area, local = geometry
    signed = 0.5 * _cross2(uv[faces[:, 1]] - uv[faces[:, 0]], uv[faces[:, 2]] - uv[faces[:, 0]])
    if np.sum(side * signed) < 0:  # orientation reversed as seen from the drawing side
        uv = uv * np.array([-1.0, 1.0])
    jac = None
    if rotate:
        jac = face_jacobians(local, area, faces, uv)
        ok = np.all(np.isfinite(jac), axis=(1, 2))
        up_local = np.stack([t1 @ WORLD_UP, t2 @ WORLD_UP], axis=1)  # (F,2): up's tangent part
        up_uv = np.einsum("fij,fj->fi", jac[ok], up_local[ok])
        direction = np.sum(area[ok, None] * up_uv, axis=0)
        if np.linalg.norm(direction) < 1e-9 * max(np.sum(area), 1e-300):
            # a horizontal surface: no "up" on it; use world +y as up instead
            side_y = np.stack([t1[:, 1], t2[:, 1]], axis=1)
            direction = np.sum(area[ok, None] * np.einsum("fij,fj->fi", jac[ok], side_y[ok]), axis=0)
        del ok, up_local, up_uv
        angle = np.pi / 2 - np.arctan2(direction[1], direction[0])
        c, s = np.cos(angle), np.sin(angle)
        rotation = np.array([[c, s], [-s, c]])
        uv = uv @ rotation
        jac = np.matmul(rotation.T, jac, out=jac)   # row-vector uv @ R: the Jacobian becomes Rᵀ J
    signed = 0.5 * _cross2(uv[faces[:, 1]] - uv[faces[:, 0]], uv[faces[:, 2]] - uv[faces[:, 0]])
    uv_area = float(np.sum(np.abs(signed)))
    if not np.isfinite(uv_area) or uv_area <= 0:
        raise GeometryError("the parameterization collapsed to zero area: the mesh is degenerate; "
                            "clean it with 'ssk surface'")
    scale = np.sqrt(np.sum(area) / uv_area)
    uv = uv * scale
    if jac is not None:
        jac *= scale
    centre = 0.5 * (uv.min(axis=0) + uv.max(axis=0))
    return uv - centre, jac


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def winding_side(vertices: np.ndarray, faces: np.ndarray, vertex_normals: np.ndarray,
                 chunk: int = 1 << 20) -> float:
    """:func:`drawing_side` from the mesh itself (V, 3), (F, 3), (V, 3), ``chunk`` faces at a
    time: the sign of Σ (e1 × e2) · Σ vertex normals over the faces, twice the area-weighted sum
    drawing_side takes."""
    return _side_and_area(vertices, faces, vertex_normals, chunk)[0]


def _side_and_area(vertices: np.ndarray, faces: np.ndarray, vertex_normals: np.ndarray,
                   chunk: int = 1 << 20) -> tuple[float, float]:
    """(:func:`winding_side`, the faces' total area m²) from one pass over the faces."""
    total = area = 0.0
    for start in range(0, len(faces), chunk):
        part = faces[start:start + chunk]
        cross = face_cross(vertices, part)
        total += float(np.sum(cross * vertex_normals[part].sum(axis=1)))
        area += 0.5 * float(np.sum(np.linalg.norm(cross, axis=1)))
    return (1.0 if total >= 0 else -1.0), area


def _face_geometry_with_area(vertices: np.ndarray, faces: np.ndarray):
    """:func:`face_geometry`, refusing a surface of zero area (GeometryError)."""
    geometry = face_geometry(vertices, faces)
    if np.sum(geometry[3]) <= 0:
        raise GeometryError("the surface has zero area: all its triangles are degenerate")
    return geometry


def drawing_side(normal: np.ndarray, area: np.ndarray, faces: np.ndarray, vertex_normals: np.ndarray) -> float:
    """+1 if the faces' winding normals point to the drawing side (the vertex normals'), else −1."""
    face_vn = vertex_normals[faces].sum(axis=1)
    return 1.0 if np.sum(area * np.sum(normal * face_vn, axis=1)) >= 0 else -1.0


def distortion(vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, side: float = 1.0, geometry=None,
               jacobians=None):
    """Per-face ``(face_conformal, face_area_ratio, flipped)`` of a UV layout.

    ``side`` = ±1 as from :func:`drawing_side`; ``face_area_ratio`` is negative where the
    UV triangle is reversed as seen from the drawing side; ``flipped`` (F,) bool marks those
    and UV-degenerate triangles. 3-D-degenerate faces get σ1/σ2 = 1, ratio 0, not flipped.
    ``jacobians``: the layout's :func:`face_jacobians` (F, 2, 2) if already known.
    """
    geometry = face_geometry(vertices, faces) if geometry is None else geometry
    _, _, _, area, local = geometry
    jac = face_jacobians(local, area, faces, uv) if jacobians is None else jacobians
    ok = area > tolerances.DEGENERATE_AREA
    s1, s2 = singular_values_2x2(np.where(ok[:, None, None], jac, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        conformal = np.where(s2 > s1 / CONFORMAL_CAP, s1 / np.where(s2 > 0, s2, 1.0), CONFORMAL_CAP)
    det = side * (jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0])
    det = np.where(ok, det, 0.0)
    conformal = np.where(ok, conformal, 1.0)
    uv_area = np.abs(det) * area
    flipped = ok & ((det <= 0) | (uv_area < tolerances.DEGENERATE_AREA))
    return conformal, det, flipped


@progress.timed("unwrap")
def unwrap(surface: Surface, options: UnwrapOptions | None = None, **overrides) -> UV:
    """Parameterize ``surface`` (V vertices, F faces, metres) into Ω; return the ``UV`` artifact,
    cropped to ``crop_polygon`` (:func:`crop_uv`) when the options give one.

    options : :class:`~ssk_cli.surface.options.UnwrapOptions` (default: its defaults);
    ``overrides`` replace single fields (``unwrap(surface, method="projection")``).
    """
    o = UnwrapOptions.of(options, **overrides)
    uv = flatten(surface, o.method)
    return uv if o.crop_polygon is None else crop_uv(uv, o.crop_polygon)


def flatten(surface: Surface, method: str = "lscm") -> UV:
    """The whole of ``surface`` parameterized into Ω by ``method`` (:func:`unwrap`'s work).

    ``method``: ``"lscm"`` (igl.lscm, two far-apart boundary vertices pinned), ``"projection"``
    (orthographic onto the plane of the area-weighted mean drawing-side normal, the paper's
    baseline) or ``"arap"`` (libigl ARAP started from LSCM). ``uv`` is (V,2) metres, upright,
    not mirrored, with Ω's area equal to the surface's.

    LSCM lets the scale drift where the mesh is crumpled by noise (random triangle tilts at the
    point spacing): on a 172k-point column scan with 2 mm noise, meshed with only a one-step
    plane projection of each point, a 1 m grid landed up to 0.17-0.33 m off the exact mesh's. ``ssk surface`` therefore denoises clouds
    (:mod:`ssk_cli.surface.smooth`); on its meshes the same grid lands within about 2 mm.
    """
    if method not in METHODS:
        raise UsageError(f"unknown unwrap method '{method}': use one of {', '.join(METHODS)}")
    boundary, boundary_edges, table = _disk_topology(surface)
    centre = 0.5 * (surface.vertices.min(axis=0) + surface.vertices.max(axis=0))
    vertices = np.ascontiguousarray(surface.vertices - centre)  # conditioning: far-off meshes
    faces = np.ascontiguousarray(surface.faces, dtype=np.int64)
    side, total_area = _side_and_area(vertices, faces, surface.vertex_normals)
    if method == "projection":
        del table
        geometry = _face_geometry_with_area(vertices, faces)
        _, _, normal, area, _ = geometry
        mean_normal = side * np.sum(area[:, None] * np.nan_to_num(normal), axis=0)
        length = np.linalg.norm(mean_normal)
        if length < 1e-12 * np.sum(area):
            raise GeometryError("the surface's normals cancel out (it wraps around), so it has no "
                                "projection plane: use `method` lscm")
        raw = _projection(vertices, faces, mean_normal / length)
    else:
        if not total_area > 0:
            raise GeometryError("the surface has zero area: all its triangles are degenerate")
        progress.note(f"solving {method.upper()} on {len(faces):,} faces")
        # the centred copy and the edge table go to the solve, which frees them before factorising
        given = {"vertices": vertices, "table": table}
        del vertices, table
        raw = _lscm_owned(given, faces, boundary, boundary_edges)
        del boundary, boundary_edges
        vertices = np.ascontiguousarray(surface.vertices - centre)
        # the faces' frames (14 floats a face) only now, after the factorisation's peak
        geometry = _face_geometry_with_area(vertices, faces)
        area = geometry[3]
    if not np.all(np.isfinite(raw)):
        raise GeometryError(f"{method.upper()} gave non-finite coordinates: the mesh has degenerate "
                            "(zero-area) or badly shaped triangles; clean it with 'ssk surface' "
                            "or remesh it")
    uv, jac = _normalised(raw, faces, geometry, side, rotate=method != "projection")
    del raw
    if method == "arap":
        uv = _arap(vertices, faces, uv)
        if not np.all(np.isfinite(uv)):
            raise GeometryError("ARAP gave non-finite coordinates: try `method` lscm")
        uv, jac = _normalised(uv, faces, geometry, side, rotate=True)

    progress.note("measuring distortion")
    conformal, ratio, flipped = distortion(vertices, faces, uv, side, geometry, jacobians=jac)
    del jac
    ok = area > tolerances.DEGENERATE_AREA
    if flipped.any():
        share = float(area[flipped].sum() / area.sum())
        other = "`method` lscm" if method != "lscm" else "`method` arap"
        warnings.warn(f"{method} flips {int(flipped.sum())} of {len(faces)} faces ({100 * share:.0f} % of the area): "
                      f"Ω folds over itself there and a drawing landing there is refused; try {other}, or "
                      f"`crop` the surface to the part drawn on", SskWarning, stacklevel=2)
    conformal_median, conformal_p95 = weighted_quantiles(conformal[ok], area[ok], (0.5, 0.95))
    area_ratio_p05, area_ratio_p95 = weighted_quantiles(ratio[ok], area[ok], (0.05, 0.95))
    return UV(
        vertices=surface.vertices, faces=surface.faces, vertex_normals=surface.vertex_normals,
        area=float(surface.area), source=surface.source, noise=surface.noise,
        smooth_radius=surface.smooth_radius, side=surface.side, side_agreement=surface.side_agreement,
        site_origin=surface.site_origin,
        uv=uv, face_conformal=conformal, face_area_ratio=ratio, method=method,
        conformal_median=conformal_median, conformal_p95=conformal_p95,
        area_ratio_p05=area_ratio_p05, area_ratio_p95=area_ratio_p95,
        flipped_faces=int(flipped.sum()),
    )


def crop_uv(uv: UV, polygon) -> UV:
    """The part of ``uv``'s mesh inside ``polygon`` ((P, 2) vertices, Ω metres, P >= 3, closed
    implicitly; a hole-free simple polygon): the faces whose UV centroid lies inside it, their
    vertices compacted. Ω's coordinates are kept as they are (the polygon and a drawing placed
    later speak of the same Ω), the area, distortion quantiles and flipped count are those of
    the kept faces. The cut follows the triangles, so the kept area differs from the polygon ∩ Ω
    area by at most about the polygon's perimeter inside Ω times half a triangle's size.

    Raises UsageError for a polygon that is not simple or has no area, GeometryError when no
    face of Ω lies inside it."""
    import shapely

    points = np.asarray(polygon, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3 or not np.all(np.isfinite(points)):
        raise UsageError("`crop_polygon` needs at least 3 finite U,V vertices, metres in Ω")
    shape = shapely.Polygon(points)
    if not shape.is_valid or not shape.area > 0:
        raise UsageError(f"`crop_polygon` is not a simple polygon with an area ({shapely.is_valid_reason(shape)}): "
                         f"list its vertices in order around it, without crossing edges")
    centroids = uv.uv[uv.faces].mean(axis=1)
    inside = shapely.contains_xy(shape, centroids[:, 0], centroids[:, 1])
    if not inside.any():
        lo, hi = uv.uv.min(axis=0), uv.uv.max(axis=0)
        raise GeometryError(f"no face of Ω lies inside `crop_polygon` (Ω spans u {lo[0]:.3f}..{hi[0]:.3f}, "
                            f"v {lo[1]:.3f}..{hi[1]:.3f} m): give its vertices in Ω metres, as 'ssk info' of the uv shows")
    from .mesh import compact

    vertices, faces, used = compact(uv.vertices, uv.faces[inside])
    conformal, ratio = uv.face_conformal[inside], uv.face_area_ratio[inside]
    area = face_areas(vertices, faces)
    ok = area > tolerances.DEGENERATE_AREA
    return UV(
        vertices=vertices, faces=faces, vertex_normals=uv.vertex_normals[used], area=float(area.sum()),
        source=uv.source, noise=uv.noise, smooth_radius=uv.smooth_radius, side=uv.side,
        side_agreement=uv.side_agreement, site_origin=uv.site_origin, uv=uv.uv[used], face_conformal=conformal,
        face_area_ratio=ratio, method=uv.method,
        conformal_median=weighted_quantile(conformal[ok], area[ok], 0.5),
        conformal_p95=weighted_quantile(conformal[ok], area[ok], 0.95),
        area_ratio_p05=weighted_quantile(ratio[ok], area[ok], 0.05),
        area_ratio_p95=weighted_quantile(ratio[ok], area[ok], 0.95),
        flipped_faces=int(np.count_nonzero(ok & ((ratio <= 0) | (np.abs(ratio) * area < tolerances.DEGENERATE_AREA)))),
    )
