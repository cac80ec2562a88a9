"""Point clouds (RGB-D / range scans of a wall) to a disk-topology triangle mesh.

Why a 2-D chart plus Delaunay, and not Poisson or ball pivoting: a wall scan is one sheet seen
from one side, so it is the graph of a function over a plane (a flat or gently curved wall)
or over a cylinder (a column seen over a wide arc). Triangulating the points in that chart
gives, by construction, a planar — hence manifold, oriented, hole-free — triangulation whose
vertices are the measured points themselves, denoised along their normals (no resampling, no
spurious closed surface to cut open). Only the convex hull is wrong: its long, thin triangles
bridge concave parts of the scan's outline, so they are peeled from the boundary inwards
(never from the inside, so no hole can open inside the scanned region). The choice of chart is
checked, not assumed: the chart that leaves fewest points seen edge-on (normal nearly
perpendicular to the chart's projection direction) wins.

Before meshing, the noise along the normal is removed by moving-least-squares quadric fits
sized from the cloud's own noise estimate (:mod:`ssk_cli.surface.smooth`): raw noisy points
give a mesh crumpled at the scale of the point spacing, whose excess area and random tilts
make LSCM's scale drift (a 1 m grid on a 172k-point column scan with 2 mm noise landed 0.33 m
off without it, 2 mm with it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import progress, tolerances
from ..errors import EmptyInputError, GeometryError, InputError
from ..geometry import face_cross, morton_order
from . import delaunay as D
from . import mesh as mesh_mod
from . import smooth as S
from .smooth import pca_normals  # noqa: F401  (re-exported: C.pca_normals)

#: a point whose normal is within this cosine of perpendicular to the chart's projection
#: direction is "seen edge-on" (about 76 degrees from the direction)
GRAZING_COSINE = 0.25
#: the plane chart is kept while at most this fraction of points is seen edge-on
PLANE_GRAZING_FRACTION = 0.01
#: smallest |cos| used to stretch the edge limit on slanted parts (at most 5x)
MIN_FACING = 0.2
#: largest RMS radial misfit of the cylinder chart, as a fraction of its radius
CYLINDER_MISFIT = 0.05
#: default longest edge / circumradius of a boundary triangle, in median point spacings
MAX_EDGE_SPACINGS = 5.0


@dataclass
class CloudReport:
    """What the cloud pipeline did, for the CLI summary."""

    n_input: int = 0
    n_outliers: int = 0
    n_cropped: int = 0
    n_after_voxel: int = 0
    n_seen_through: int = 0      # points of one station another station saw through (surface/merge.py)
    thinned_voxel: float = 0.0   # the cube side a big cloud was thinned to before meshing (0: not thinned)
    chart: str = ""
    spacing: float = 0.0
    max_edge: float = 0.0
    peeled_faces: int = 0
    noise: float = 0.0
    smooth_neighbors: int = 0
    smooth_radius: float = 0.0
    side: object = None          # the SideReport of surface/side.py, filled in by load.cloud_to_surface_report


def finite_points(points: np.ndarray) -> np.ndarray:
    """Check ``points : (N, 3)`` is finite; raise :class:`InputError` naming the bad rows."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputError(f"a point cloud must be an (N, 3) array of x y z, got shape {points.shape}")
    bad = ~np.all(np.isfinite(points), axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise InputError(f"the point cloud has {int(bad.sum())} of {len(points)} points with NaN or infinite "
                         f"coordinates (first at row {first}); remove them from the scan")
    return points


def remove_outliers(points: np.ndarray, neighbors: int = 16, std_ratio: float = 2.0,
                    tree=None, dist: np.ndarray | None = None) -> np.ndarray:
    """Statistical outlier removal: keep points whose mean distance to their ``neighbors``
    nearest points is at most mean + ``std_ratio`` x std over the cloud. ``dist`` (N, >=
    neighbors + 1): each point's sorted neighbour distances (itself first) when already
    queried. Returns a (N,) mask."""
    from scipy.spatial import cKDTree

    if neighbors <= 0 or len(points) <= neighbors:
        return np.ones(len(points), dtype=bool)
    if dist is None:
        tree = cKDTree(points) if tree is None else tree
        dist, _ = tree.query(points, k=neighbors + 1, workers=-1)
    mean_dist = dist[:, 1:neighbors + 1].mean(axis=1)
    return mean_dist <= mean_dist.mean() + std_ratio * mean_dist.std()


def voxel_downsample(points: np.ndarray, voxel: float, chunk: int = 2_000_000) -> np.ndarray:
    """Centroid of the points (N, 3) in each cube of side ``voxel`` metres, (M, 3), cubes in
    lexicographic order of their (i, j, k) index from the points' minimum corner.

    Streamed: ``chunk`` points at a time are reduced to their cubes' (key, sum, count), then
    the partial sums are reduced once more, so the work memory is about one chunk's plus the
    occupied cubes' (a scan is stored in scan-line order: each chunk holds few cubes)."""
    lo = points.min(axis=0)
    shape = np.floor(np.ptp(points, axis=0) / voxel).astype(np.int64) + 1
    if np.prod(shape.astype(float)) >= 2.0 ** 62:
        raise InputError(f"`voxel` {voxel:g} m is too small for a cloud {np.ptp(points, axis=0).max():.4g} m "
                         f"across; give a larger `voxel`")
    keys, sums, counts = [], [], []
    for start in range(0, len(points), chunk):
        part = points[start:start + chunk]
        cell = np.minimum(np.floor((part - lo) / voxel).astype(np.int64), shape - 1)
        key = (cell[:, 0] * shape[1] + cell[:, 1]) * shape[2] + cell[:, 2]
        unique, label = np.unique(key, return_inverse=True)
        keys.append(unique)
        counts.append(np.bincount(label, minlength=len(unique)))
        sums.append(np.column_stack([np.bincount(label, weights=part[:, k], minlength=len(unique))
                                     for k in range(3)]))
    if len(keys) == 1:
        return sums[0] / counts[0][:, None]
    unique, label = np.unique(np.concatenate(keys), return_inverse=True)
    total = np.bincount(label, weights=np.concatenate(counts), minlength=len(unique))
    summed = np.concatenate(sums)
    return np.column_stack([np.bincount(label, weights=summed[:, k], minlength=len(unique))
                            for k in range(3)]) / total[:, None]


def occupied_cubes(points: np.ndarray, voxel: float, chunk: int = 2_000_000) -> int:
    """How many cubes of side ``voxel`` metres the points (N, 3) occupy (streamed as
    :func:`voxel_downsample`)."""
    lo = points.min(axis=0)
    shape = np.floor(np.ptp(points, axis=0) / voxel).astype(np.int64) + 1
    keys = []
    for start in range(0, len(points), chunk):
        cell = np.minimum(np.floor((points[start:start + chunk] - lo) / voxel).astype(np.int64), shape - 1)
        keys.append(np.unique((cell[:, 0] * shape[1] + cell[:, 1]) * shape[2] + cell[:, 2]))
    return len(np.unique(np.concatenate(keys)))


def thinning_voxel(points: np.ndarray, target: int, *, sample: int = 200_000, seed: int = 0) -> float:
    """The cube side (metres) whose centroids leave about ``target`` of the points (N, 3) of
    a sheet: its area is measured as the cubes a random ``sample`` of the points occupies
    times their area, at a side holding about 16 sample points per cube (boundary cubes count
    whole: the area is over-estimated by about a cube's width along the outline, so fewer than
    ``target`` points are left), then side = sqrt(area / target)."""
    pick = points if len(points) <= sample else \
        points[np.random.default_rng(seed).choice(len(points), sample, replace=False)]
    extent = np.sort(np.ptp(pick, axis=0))[::-1]
    side = float(np.sqrt(max(extent[0] * extent[1], 1e-12) * 16.0 / len(pick)))
    for _ in range(2):             # the bounding box over-estimates a curved or ragged sheet's area
        side = float(np.sqrt(occupied_cubes(pick, side) * side * side * 16.0 / len(pick)))
    area = occupied_cubes(pick, side) * side * side
    return float(np.sqrt(area / target))


def _plane_chart(points: np.ndarray):
    centre = points.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((points - centre).T))
    axis_u, axis_v, normal = vecs[:, 2], vecs[:, 1], vecs[:, 0]
    local = points - centre
    return np.column_stack([local @ axis_u, local @ axis_v]), normal


def _cylinder_chart(points: np.ndarray, normals: np.ndarray):
    """Unroll onto the least-squares cylinder: (radius * angle, height) and radial directions."""
    # a cylinder's normals are all perpendicular to its axis
    _, vecs = np.linalg.eigh(normals.T @ normals)
    axis = vecs[:, 0]
    b1, b2 = vecs[:, 2], vecs[:, 1]
    x, y, h = points @ b1, points @ b2, points @ axis
    # algebraic (Kasa) circle fit: x^2 + y^2 = 2 cx x + 2 cy y + c
    design = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    (cx, cy, c), *_ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    radius = float(np.sqrt(max(c + cx * cx + cy * cy, 0.0)))
    dx, dy = x - cx, y - cy
    angle = np.arctan2(dy, dx)
    mean_angle = np.arctan2(np.sin(angle).mean(), np.cos(angle).mean())
    angle = np.angle(np.exp(1j * (angle - mean_angle)))
    rho = np.hypot(dx, dy)
    radial = (np.outer(dx, b1) + np.outer(dy, b2)) / np.maximum(rho, 1e-300)[:, None]
    misfit = float(np.sqrt(np.mean((rho - radius) ** 2))) / max(radius, 1e-300)
    return np.column_stack([radius * angle, h]), radial, radius, misfit


def choose_chart(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, str, np.ndarray]:
    """A 2-D chart (N, 2) of the cloud: the PCA plane, or the fitted cylinder when the plane
    sees more than 1 % of the points edge-on, the cylinder fits (RMS radial misfit under 5 %
    of its radius) and sees at most half as many edge-on. A dome keeps the plane: its
    orthographic projection along the axis is still one-to-one. Returns (chart, name,
    reference directions (N, 3)): the plane's normal or the cylinder's radial directions, which
    every normal of a sheet that the chart sees without folding is on the same side of."""
    uv, plane_normal = _plane_chart(points)
    plane_grazing = float(np.mean(np.abs(normals @ plane_normal) < GRAZING_COSINE))
    if plane_grazing <= PLANE_GRAZING_FRACTION:
        return uv, "plane", np.broadcast_to(plane_normal, points.shape)
    cyl_uv, radial, radius, misfit = _cylinder_chart(points, normals)
    cyl_grazing = float(np.mean(np.abs(np.einsum("ij,ij->i", normals, radial)) < GRAZING_COSINE))
    if (np.isfinite(radius) and radius > 0 and misfit < CYLINDER_MISFIT
            and cyl_grazing < 0.5 * plane_grazing):
        return cyl_uv, f"cylinder r={radius:.3g}", radial
    return uv, "plane", np.broadcast_to(plane_normal, points.shape)


def _long_or_thin(points: np.ndarray, faces: np.ndarray, limit) -> np.ndarray:
    """(F,) True where a triangle ``faces`` (F, 3) of ``points`` (N, 3) has an edge or
    circumradius (l0 l1 l2 / 4 area) longer than ``limit`` (F,). Coordinate by coordinate
    (the same arithmetic as norms of (F, 3, 3) corner arrays, bit for bit, at half the cost)."""
    xyz = [np.ascontiguousarray(points[:, k]) for k in range(3)]
    corner = [[c[faces[:, j]] for c in xyz] for j in range(3)]
    side = [[corner[(j + 1) % 3][k] - corner[j][k] for k in range(3)] for j in range(3)]
    lengths = [np.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) for s in side]
    u, v = side[0], [corner[2][k] - corner[0][k] for k in range(3)]
    cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    area = 0.5 * np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])
    circumradius = lengths[0] * lengths[1] * lengths[2] / np.maximum(4.0 * area, 1e-300)
    longest = np.maximum(np.maximum(lengths[0], lengths[1]), lengths[2])
    return (longest > limit) | (circumradius > limit)


def peel_from_hull(faces: np.ndarray, hull: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """(F,) True at the ``bad`` (F,) faces of a triangulation ``faces`` (F, 3) reachable from
    its boundary edges ``hull`` (H, 2) through bad faces sharing edges. Only the bad faces
    and their edges enter the graph (one node more: the outside, linked to the hull edges)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    which = np.flatnonzero(bad)
    peel = np.zeros(len(faces), dtype=bool)
    if len(which) == 0:
        return peel
    halves = mesh_mod.half_edges(faces[which])
    n = max(int(faces.max()), int(hull.max()) if len(hull) else 0) + 1
    edges, edge_of_half = np.unique(mesh_mod.edge_keys(halves, n), return_inverse=True)
    n_bad, outside = len(which), len(which) + len(edges)
    on_hull = np.flatnonzero(np.isin(edges, mesh_mod.edge_keys(hull, n)))
    rows = np.concatenate([np.tile(np.arange(n_bad), 3), n_bad + on_hull])
    cols = np.concatenate([n_bad + edge_of_half.ravel(), np.full(len(on_hull), outside)])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(outside + 1, outside + 1))
    _, label = connected_components(graph, directed=False)
    peel[which] = label[:n_bad] == label[outside]
    return peel


def triangulate_chart(uv: np.ndarray, points: np.ndarray, max_edge: float,
                      facing: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Delaunay triangulation of ``uv`` with long/thin triangles peeled from the boundary.

    A triangle is bad when its longest 3-D edge or its 3-D circumradius exceeds ``max_edge``
    (divided by the smallest ``facing`` = |cos| between its vertices' normals and the chart's
    projection direction, floored at MIN_FACING);
    the bad triangles reachable from the convex hull through bad triangles (sharing edges)
    are removed, so the remaining mesh has no new inner holes. Returns (faces (F, 3),
    counter-clockwise in the chart, peeled). Points that coincide in the chart: one is used.
    """
    faces, hull = D.delaunay(uv)
    limit = np.full(len(faces), float(max_edge))
    if facing is not None:
        # where the chart sees the sheet at a slant (a dome's rim) it compresses it by the
        # cosine, so honest triangles grow by 1 / cosine in 3-D; a depth jump between parts
        # that both face the chart (an ear in front of a body) gets no such allowance
        limit /= np.clip(facing[faces].min(axis=1), MIN_FACING, 1.0)
    peel = peel_from_hull(faces, hull, _long_or_thin(points, faces, limit))
    return faces[~peel], int(peel.sum())


def _clean_points(points: np.ndarray, report: CloudReport, outlier_neighbors: int, outlier_std: float,
                  voxel: float | None, lists: int):
    """Statistical outliers dropped and the optional voxel grid applied to ``points`` (N, 3),
    metres (counts into ``report``): (points (M, 3), their k-d tree, their neighbour lists
    (distances, indices (M, ``lists``), each point itself first)). One query serves the outlier
    test, the spacing and the noise fits; dropping outliers re-queries only the lists that held one."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    knn = tree.query(points, k=min(lists, len(points)), workers=-1)
    keep = remove_outliers(points, outlier_neighbors, outlier_std, dist=knn[0])
    report.n_outliers = int((~keep).sum())
    if report.n_outliers:
        points = points[keep]
        tree = cKDTree(points)
        knn = S.drop_from_neighbors(keep, *knn, tree)
    if voxel is not None:
        if not voxel > 0:
            raise InputError(f"`voxel` must be a positive size in metres, got {voxel}")
        points = voxel_downsample(points, voxel)
        tree = cKDTree(points)
        knn = tree.query(points, k=min(lists, len(points)), workers=-1)
    report.n_after_voxel = len(points)
    if len(points) < 3:
        raise EmptyInputError("fewer than 3 points are left after outlier removal; lower `voxel` or check the scan")
    return points, tree, knn


def _crop_and_thin(points: np.ndarray, report: CloudReport, crop, voxel: float | None):
    """``points`` (N, 3), metres, inside the ``crop`` box (x0 x1 y0 y1 z0 z1, metres) and, past
    :data:`~ssk_cli.tolerances.CLOUD_MESH_POINTS`, thinned to cube centroids (counts into
    ``report``): (points (M, 3), the ``voxel`` still to apply (None once thinned))."""
    if crop is not None:
        lo, hi = np.array(crop[0::2], float), np.array(crop[1::2], float)
        inside = np.all((points >= lo) & (points <= hi), axis=1)
        report.n_cropped = int((~inside).sum())
        points = points[inside]
    if len(points) < 3:
        raise EmptyInputError(f"the point cloud has {len(points)} points{' inside `crop`' if crop else ''}; "
                              f"a surface needs at least 3 (check the scan or the crop box)")
    if len(points) > tolerances.CLOUD_MESH_POINTS:
        # a big cloud is thinned first (its k-NN lists alone would take ~0.5 kB a point)
        report.thinned_voxel = float(voxel) if voxel is not None else \
            thinning_voxel(points, tolerances.CLOUD_MESH_POINTS)
        progress.note(f"thinning {len(points):,} points to {report.thinned_voxel * 1000:.3g} mm cubes")
        points, voxel = voxel_downsample(points, report.thinned_voxel), None
    return points, voxel


def _denoise(points: np.ndarray, tree, knn, report: CloudReport, smooth: bool | float, normal_neighbors: int):
    """The cleaned ``points`` (N, 3), metres, denoised as ``smooth`` asks (see
    :func:`mesh_cloud`; strays and the fit into ``report``), with their k-d ``tree`` and
    neighbour lists ``knn``: (points kept (M, 3), their denoised positions (M, 3), normals
    (M, 3), the sheet's PCA normals (M, 3))."""
    if smooth is False or smooth is None:
        normals, _ = pca_normals(points, normal_neighbors, tree=tree)
        return points, points, normals, normals
    radius = None if smooth is True else float(smooth)
    if radius is not None and not (radius > 0 and np.isfinite(radius)):
        raise InputError(f"the smoothing radius must be a positive length in metres, got {smooth}")
    keep, smoothed, normals, sheet_normals, smoothing = S.smooth_cloud(points, tree=tree, radius=radius, knn=knn)
    report.n_outliers += smoothing.strays
    report.noise, report.smooth_neighbors, report.smooth_radius = (
        smoothing.noise, smoothing.neighbors, smoothing.radius)
    return points[keep], smoothed, normals, sheet_normals


def _mesh_in_chart(smoothed: np.ndarray, normals: np.ndarray, sheet_normals: np.ndarray, report: CloudReport,
                   spacing: float):
    """The disk mesh of the denoised points ``smoothed`` (N, 3), metres, in the chart their
    ``sheet_normals`` (N, 3) choose (``report.max_edge`` metres peels the slivers; chart and
    peeled count into ``report``; ``spacing``: the median point spacing, metres, for the
    message): (vertices (V, 3), faces (F, 3), their ``normals`` (V, 3), the chart's reference
    directions (V, 3))."""
    # the chart of the denoised points: on slanted parts the noise would reorder them in the chart
    # chart and edge allowance from the plain 16-point PCA normals, as without smoothing: the
    # peeling of slivers is sensitive to them (with the fitted normals, better for the pen, it
    # cut a neck of the Stanford bunny scan and lost 8 % of the faces)
    progress.note("triangulating")
    uv, report.chart, reference = choose_chart(smoothed, sheet_normals)
    facing = np.abs(np.einsum("ij,ij->i", sheet_normals, reference))
    faces, report.peeled_faces = triangulate_chart(uv, smoothed, report.max_edge, facing)
    if len(faces) == 0:
        raise GeometryError(f"no triangle of the cloud is shorter than `max_edge` {report.max_edge:.4g} m; "
                            f"raise it (the median point spacing is {spacing:.4g} m)")
    faces = mesh_mod.keep_largest_component(faces, what="meshed cloud")
    faces = mesh_mod.remove_boundary_pinches(faces, len(smoothed))
    vertices, faces, used = mesh_mod.compact(smoothed, faces)
    normals = normals[used]
    reference = reference[used]
    vertices, faces, _ = mesh_mod.check_disk(vertices, faces, what="meshed cloud")
    return vertices, faces, normals, reference


def _orient(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, reference: np.ndarray, viewpoint):
    """One side for the mesh ``vertices`` (V, 3), ``faces`` (F, 3) and its ``normals`` (V, 3):
    normals and winding follow the chart's ``reference`` directions (V, 3), then the whole mesh
    turns toward ``viewpoint`` (3,), metres, or None (never per vertex). Returns (faces (F, 3),
    unit normals (V, 3))."""
    normals = normals * np.where(np.einsum("ij,ij->i", normals, reference) < 0, -1.0, 1.0)[:, None]
    cross = face_cross(vertices, faces)
    if np.sum(np.einsum("ij,ij->i", cross, normals[faces].sum(axis=1))) < 0:
        faces, cross = faces[:, ::-1].copy(), -cross
    if viewpoint is not None and mesh_mod.faces_away(vertices, faces, viewpoint, cross):
        faces, normals = faces[:, ::-1].copy(), -normals
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return faces, normals


@progress.timed("mesh the point cloud")
def mesh_cloud(points: np.ndarray, *, viewpoint=(0.0, 0.0, 0.0), voxel: float | None = None, crop=None,
               outlier_neighbors: int = 16, outlier_std: float = 2.0, max_edge: float | None = None,
               normal_neighbors: int = 16, smooth: bool | float = True):
    """Clean a cloud and mesh it as a disk.

    points : (N, 3) float, metres. A cloud of more than
    :data:`~ssk_cli.tolerances.CLOUD_MESH_POINTS` points is first thinned, streamed, to the
    centroids of cubes of side ``voxel`` or, without it, of the side :func:`thinning_voxel`
    chooses to leave about that many (``report.thinned_voxel``). ``smooth``: True denoises with a fit radius chosen from the
    estimated noise and spacing, a number R (metres) fits over about R, False keeps the raw
    points (:func:`ssk_cli.surface.smooth.smooth_cloud`; it also drops strays). Returns
    (vertices (V, 3), faces (F, 3), unit normals (V, 3) toward ``viewpoint``,
    :class:`CloudReport`). ``viewpoint`` None keeps the chart's orientation (the caller
    decides the side: :mod:`ssk_cli.surface.side`).
    """

    report = CloudReport()
    points = finite_points(points)
    report.n_input = len(points)
    points, voxel = _crop_and_thin(points, report, crop, voxel)
    points = points[morton_order(points)]      # neighbours close in memory: every pass below is faster
    points, tree, knn = _clean_points(points, report, outlier_neighbors, outlier_std, voxel,
                                      lists=max(outlier_neighbors, S.NOISE_NEIGHBORS) + 1)
    spacing = float(np.median(knn[0][:, 1]))
    if not spacing > 0:
        raise GeometryError("the cloud's points all coincide; it holds no surface")
    report.spacing = spacing
    points, smoothed, normals, sheet_normals = _denoise(points, tree, knn, report, smooth, normal_neighbors)
    del tree, knn                   # the neighbour lists (N x 33 pairs) are not needed past here
    report.max_edge = float(max_edge) if max_edge is not None else MAX_EDGE_SPACINGS * spacing
    if not report.max_edge > 0:
        raise InputError(f"`max_edge` must be a positive length in metres, got {max_edge}")
    vertices, faces, normals, reference = _mesh_in_chart(smoothed, normals, sheet_normals, report, spacing)
    faces, normals = _orient(vertices, faces, normals, reference, viewpoint)
    return vertices, faces, normals, report
