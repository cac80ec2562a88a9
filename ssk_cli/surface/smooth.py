"""Denoising a scanned sheet before it is meshed: moving-least-squares (MLS) quadric fits.

Why: a scanner's noise along the normal (σ ≈ 1-3 mm for an RGB-D camera) crumples a mesh
whose vertices are the raw points at the scale of the point spacing h: the triangles tilt by
about σ/h at random, the mesh's area exceeds the wall's, and the local scale of a conformal
map (LSCM) fluctuates with those tilts and integrates into drift across Ω. Denser scans are
worse, since h shrinks while σ does not. The wall's shape of interest (bumps of centimetres
over tens of centimetres) is smooth at a scale far above both, so a local fit over a radius of
a few spacings removes the noise and keeps the shape.

Pipeline (:func:`smooth_cloud`): (1) leave-one-out quadric fits to a point's 16 nearest
others, at ``NOISE_SAMPLE`` points spread through the cloud, give the noise σ (the median
residual, χ²-corrected) and the neighbourhood radii the density ρ; a point farther from its
neighbours' quadric than 6σ plus half a spacing is a stray (a flying pixel just in front of
the wall, which statistical outlier removal keeps) and is dropped (the fit is made for the
suspects only: points off their neighbours' plane, or with far neighbours). (2) Each point p
is replaced by the centre value of a weighted least-squares quadric height field
z = a + b x + c y + d x² + e xy + f y² fitted to its k nearest neighbours (Wendland weights,
zero at the farthest) in the frame of their weighted PCA (x, y along the tangent plane, z
along its normal n): p' = p + a n, and the normal becomes the quadric's,
(n - b t1 - c t2) / |...|. A quadric has no curvature bias (a plane fit over radius
R sinks by κR²/4); only the shape's fourth-order variation over R leaks in. Where the
neighbourhood is lopsided (the scan's rim, where a quadric extrapolates wildly) the fit blends
into a plane fit. Large fits run on the centroids of cubes of side R/3, weighted by their
counts: the same weighted sums to within the cube size, several times fewer terms; they are
fitted once per centroid, and each point takes the partition-of-unity blend of its
``BLEND_SITES`` nearest centroids' quadrics instead of a fit of its own.

Meshes (:func:`denoise_mesh`): a scanned or photogrammetry mesh is the same crumpled sheet
with its triangles given. Its vertices get the same noise estimate, from ``NOISE_SAMPLE``
vertices spread through the array, twice: over 16 and over 48 nearest. Measurement noise is
white, so its estimate does not depend on the fit's size (ratio 1.00-1.01 on ssk's walls with
0.5-2 mm of noise); a clean mesh's residual is its shape's fourth-order variation, which grows
with the fit's radius (ratio 1.3-8 on the meshes of ../shared/data/mesh; 2.3 at the least on
the clean ones of sculpted or CAD shapes, 1.33 on the Stanford bunny range scan, which is
noisy). A mesh is denoised when σ exceeds ``NOISE_SPACINGS`` vertex spacings and the ratio
stays under ``NOISE_GROWTH``; a clean mesh is left as it is, byte for byte. Its vertices then
move onto their MLS quadrics (:func:`mls_project`, the step 2 above); the triangles are kept.
A mesh whose noise is as large as ``ALL_NOISE_SPACINGS`` spacings has no surface to speak of.

Choice of k (documented rule, :func:`neighbor_count`): over a uniform disk of k points a
quadric fit's centre value has variance 4σ²/k (the intercept's Schur complement against the
r² term), so the residual height noise is σ_r = 2σ/√k, correlated over the fit's radius
R = h √(k/π) with h = 1/√ρ the mean spacing; the leftover tilt is therefore about
σ_r / R = 2√π σ / (h k). Asking that tilt to be at most ``TILT_TARGET`` (area excess ≈ tilt²/2)
gives ``k = 2√π σ / (h · TILT_TARGET)``, clamped to [``MIN_NEIGHBORS``, ``MAX_POINTS_PER_FIT``]:
for 2 mm noise, 44 points (R ≈ 6 cm) on a 20k-point scan of a 2.6 x 2 m wall, 126 (R ≈ 3.5 cm)
on a 172k-point one. A clean scan (σ ≈ 0) gets the smallest fits, which reproduce any smooth
shape (error ~ R⁴ · 4th derivative). The price of the quadric is height noise: at the same k a
plane fit's centre value is 2x less noisy, but it sinks on curved walls and rims.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .. import progress
from ..geometry import smallest_eigenvectors

#: largest leftover random tilt of the smoothed sheet, radians (area excess ≈ tilt² / 2)
TILT_TARGET = 0.01
#: the fewest points of a fit (6 unknowns) and the most (a fit's radius stays local)
MIN_NEIGHBORS = 16
MAX_POINTS_PER_FIT = 2000
#: the most neighbours (points or cube centroids) queried per fit: memory and time
MAX_NEIGHBORS = 96
#: neighbours of the small fits that estimate the noise
NOISE_NEIGHBORS = 16
#: a neighbourhood whose weighted centroid is this many reaches off its centre starts to
#: blend from the quadric into a plane fit (fully a plane at twice this)
LOPSIDED_START = 0.12
#: a point this many σ (plus this many mean spacings) off its neighbours' quadric is a stray
STRAY_SIGMAS = 6.0
STRAY_SPACINGS = 0.5
#: a point this far (as a fraction of the stray limit) off the plane of its nearest others is
#: a suspect, and gets the leave-one-out quadric fit that decides
SUSPECT_FRACTION = 0.5
#: ... and so is a point whose k-th neighbour is this many times as far as the median point's
SUSPECT_REACH = 2.0
#: cube side of the centroid cloud used by large fits, as a fraction of the fit's radius
CUBES_PER_RADIUS = 3.0
#: sites (cube centroids) whose quadrics are blended at each point by large fits
BLEND_SITES = 8
#: points per neighbour query (the k-d tree's threads share a block)
BLOCK = 16384
#: points per vectorised fit: the (chunk, k) work arrays stay in the CPU's cache (a chunk of
#: 1024 fits twice as fast as one of 16384)
FIT_CHUNK = 1024
#: the most threads that share the fits
MAX_THREADS = 8
#: points whose leave-one-out fits estimate a mesh's noise (:func:`estimate_noise`)
NOISE_SAMPLE = 4096
#: a mesh is denoised when its noise σ exceeds this many vertex spacings (0.5 mm at 8 mm
#: is 0.06; the clean walls of ``ssk canvas`` measure under 0.001) ...
NOISE_SPACINGS = 0.02
#: ... and its estimate over 48 neighbours is at most this times the one over 16 (white noise: 1)
NOISE_GROWTH = 1.5
#: the larger fits of that test
NOISE_NEIGHBORS_WIDE = 48
#: noise this many spacings or more: the triangles tilt by ~45 degrees, there is no sheet
ALL_NOISE_SPACINGS = 0.5


@dataclass
class SmoothReport:
    """What the smoothing did: estimated noise σ (m), strays dropped, points per fit, median
    fit radius (m)."""

    noise: float = 0.0
    strays: int = 0
    neighbors: int = 0
    radius: float = 0.0
    #: meshes: mean vertex spacing (m), the noise estimate's growth from 16 to 48 neighbours,
    #: and whether the vertices were moved
    spacing: float = 0.0
    growth: float = 0.0
    smoothed: bool = False


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (N, 3) each, orthogonal to the unit ``normals`` (N, 3) and each other."""
    helper = np.where((np.abs(normals[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t1 = np.cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(normals, t1)


def _weighted_normals(rel: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Unit normals (n, 3), sign arbitrary: the least-variance direction of the points ``rel``
    (n, k, 3) with weights ``weight`` (n, k) (their weighted covariance's smallest eigenvector)."""
    comps = [rel[:, :, j] for j in range(3)]
    weighted = [weight * c for c in comps]
    total = np.maximum(weight.sum(axis=1), 1e-300)
    sums = np.stack([w.sum(axis=1) for w in weighted], axis=1)
    cov = np.empty((len(rel), 3, 3))
    for i in range(3):
        for j in range(i, 3):
            cov[:, i, j] = cov[:, j, i] = np.einsum("nk,nk->n", weighted[i], comps[j])
    cov -= sums[:, :, None] * sums[:, None, :] / total[:, None, None]
    return smallest_eigenvectors(cov)


def _quadric_fits(centres, normals, neighbors, counts=None, weighted: bool = True,
                  residuals: bool = False):
    """Fit the quadric height field of every centre's neighbourhood (see the module docstring).

    centres : (n, 3); normals : (n, 3) unit, the fits' height axes, or None to take the
    neighbours' weighted PCA normals (sign arbitrary); neighbours : (n, k, 3) positions;
    counts : (n, k) points each neighbour stands for (a cube centroid's count) or None.
    Returns (heights a (n,), slopes (n, 2) = (b, c) along (t1, t2), residual mean squares
    (n,) with k - 6 degrees of freedom (with ``residuals``, else None), t1, t2, n (n, 3),
    curvature terms (n, 3) = (d, e, f), 1/m). For lopsided neighbourhoods (a scan's rim, where
    a quadric extrapolates) the fit blends into a plane fit: height and slopes into the plane's,
    the curvature terms toward zero.
    """
    rel = neighbors - centres[:, None, :]                               # (n, k, 3)
    if normals is None:
        r2 = np.einsum("nkj,nkj->nk", rel, rel)
        pca_weight = (1.0 - r2 / (1.0201 * np.max(r2, axis=1, keepdims=True) + 1e-300)) ** 2
        normals = _weighted_normals(rel, pca_weight if counts is None else pca_weight * counts)
    t1, t2 = tangent_frames(normals)
    local = np.matmul(rel, np.stack([t1, t2, normals], axis=2))           # (n, k, 3)
    x, y, z = local[:, :, 0], local[:, :, 1], local[:, :, 2]
    xx, yy = x * x, y * y
    # coordinates in units of the neighbourhood's reach: conditioning of the 6x6 systems
    reach2 = np.max(xx + yy, axis=1, keepdims=True) * 1.0201
    size = np.where(reach2 > 0, np.sqrt(reach2), 1.0)
    scale = 1.0 / size
    x, y = x * scale, y * scale
    scale2 = scale * scale
    xx, yy = xx * scale2, yy * scale2
    xy = x * y
    # Wendland-like weights, 1 at the centre, 0 just beyond the farthest neighbour
    weight = (1.0 - (xx + yy)) ** 2 if weighted else np.ones_like(x)
    if counts is not None:
        weight = weight * counts
    normal_matrix, rhs = _moment_system(weight, x, y, xx, xy, yy, z)
    # a tiny ridge keeps collinear or too-small neighbourhoods solvable
    ridge = 1e-9 * np.trace(normal_matrix, axis1=1, axis2=2)[:, None, None] * np.eye(6)
    coef = np.linalg.solve(normal_matrix + ridge, rhs[:, :, None])[:, :, 0]
    plane = np.linalg.solve(normal_matrix[:, :3, :3] + ridge[:, :3, :3], rhs[:, :3, None])[:, :, 0]
    total = np.maximum(normal_matrix[:, 0, 0], 1e-300)
    # how far the neighbourhood's weighted centroid sits off the centre, in reaches: ~0
    # inside, about 0.4 on a straight rim
    lopsided = np.hypot(normal_matrix[:, 0, 1], normal_matrix[:, 0, 2]) / total
    blend = np.clip((lopsided - LOPSIDED_START) / LOPSIDED_START, 0.0, 1.0)[:, None]
    fit = (1.0 - blend) * coef[:, :3] + blend * plane
    mean_square = None
    if residuals:
        residual = z - coef[:, 0, None]
        for c, b in zip(coef.T[1:], (x, y, xx, xy, yy)):
            residual -= c[:, None] * b
        k = x.shape[1]
        mean_square = np.einsum("nk,nk->n", weight * residual, residual) / total * k / max(k - 6, 1)
    curvature = (1.0 - blend) * coef[:, 3:] * scale2
    return fit[:, 0], fit[:, 1:3] * scale, mean_square, t1, t2, normals, curvature


def _moment_system(weight, x, y, xx, xy, yy, z):
    """The weighted least-squares system of the quadric z = a + b x + c y + d x² + e xy + f y²
    over (n, k) samples: its normal matrices (n, 6, 6) and right-hand sides (n, 6), from the
    15 moments Σ w x^p y^q (p + q ≤ 4) instead of 21 products of the basis."""
    dot = lambda a, b: np.einsum("nk,nk->n", a, b)  # noqa: E731
    w1 = [weight, weight * x, weight * y, weight * xx, weight * xy, weight * yy]   # w·basis
    m = {(0, 0): w1[0].sum(axis=1), (1, 0): w1[1].sum(axis=1), (0, 1): w1[2].sum(axis=1),
         (2, 0): w1[3].sum(axis=1), (1, 1): w1[4].sum(axis=1), (0, 2): w1[5].sum(axis=1),
         (3, 0): dot(w1[3], x), (2, 1): dot(w1[3], y), (1, 2): dot(w1[5], x), (0, 3): dot(w1[5], y),
         (4, 0): dot(w1[3], xx), (3, 1): dot(w1[3], xy), (2, 2): dot(w1[3], yy), (1, 3): dot(w1[5], xy),
         (0, 4): dot(w1[5], yy)}
    powers = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    normal_matrix = np.empty((len(weight), 6, 6))
    for i, (pi, qi) in enumerate(powers):
        for j in range(i, 6):
            pj, qj = powers[j]
            normal_matrix[:, i, j] = normal_matrix[:, j, i] = m[pi + pj, qi + qj]
    rhs = np.stack([dot(w, z) for w in w1], axis=1)
    return normal_matrix, rhs


def _leave_one_out(points: np.ndarray, tree, rows: np.ndarray, k: int, knn=None):
    """Leave-one-out quadric fits of the points ``rows`` (n,) to their ``k`` nearest others:
    (heights (n,), residual mean squares (n,), distance to the k-th (n,)). ``knn``: the rows'
    neighbour lists (distances, indices (n, >= k + 1), the point itself first) when already
    queried."""
    heights, mean_squares, reach = np.zeros(len(rows)), np.zeros(len(rows)), np.zeros(len(rows))
    for start in range(0, len(rows), BLOCK):
        part = slice(start, min(start + BLOCK, len(rows)))
        if knn is None:
            dist, idx = tree.query(points[rows[part]], k=k + 1, workers=-1)
        else:
            dist, idx = knn[0][part, :k + 1], knn[1][part, :k + 1]
        reach[part] = dist[:, -1]

        def fit(sub, start=start, idx=idx):
            near = idx[sub.start - start:sub.stop - start]
            query = points[rows[sub]]
            height, _, mean_square, *_ = _quadric_fits(query, None, points[near[:, 1:]], weighted=False,
                                                       residuals=True)
            heights[sub], mean_squares[sub] = height, mean_square
        each_chunk(fit, part.start, part.stop)
    return heights, mean_squares, reach


def each_chunk(work, start: int, stop: int, chunk: int = FIT_CHUNK) -> None:
    """``work(rows)`` for the slices of ``chunk`` rows covering [start, stop), spread over the
    machine's cores: numpy lets go of the interpreter lock inside the arithmetic on the work
    arrays, so threads overlap. Each call must write its own rows only (then the result is
    the same as in one thread)."""
    pieces = [slice(c, min(c + chunk, stop)) for c in range(start, stop, chunk)]
    workers = min(os.cpu_count() or 1, len(pieces), MAX_THREADS)
    if workers <= 1:
        for piece in pieces:
            work(piece)
        return
    from .. import workers as threads               # Ctrl-C: queued pieces cancelled

    threads.thread_map(work, pieces, workers)       # re-raises the first error


def drop_from_neighbors(keep: np.ndarray, dist: np.ndarray, idx: np.ndarray, tree) -> tuple[np.ndarray, np.ndarray]:
    """The neighbour lists (dist, idx (N, k), each point itself first) of a cloud, restricted
    to the points ``keep`` (N,) bool: (dist, idx (M, k)) over the kept points, indexed as in
    ``tree`` (the k-d tree of the kept points). A list that held a dropped point is queried
    again; the others are already right (the k nearest of a subset that contains them)."""
    new_index = np.cumsum(keep) - 1
    new_index[~keep] = -1
    dist, idx = dist[keep], new_index[idx[keep]]
    redo = np.flatnonzero((idx < 0).any(axis=1))
    if len(redo):
        dist[redo], idx[redo] = tree.query(tree.data[redo], k=idx.shape[1], workers=-1)
    return dist, idx


def _noise_density(mean_squares: np.ndarray, reach: np.ndarray, k: int) -> tuple[float, float]:
    """σ (metres, the median residual χ²-corrected) and ρ (points per m²) from leave-one-out fits."""
    median_reach = float(np.median(reach))
    density = (k + 0.5) / (np.pi * median_reach ** 2) if median_reach > 0 else 0.0
    # the median of chi2(dof) / dof is about (1 - 2 / (9 dof))^3 (Wilson-Hilferty)
    dof = k - 6
    return float(np.sqrt(np.median(mean_squares) / (1.0 - 2.0 / (9.0 * dof)) ** 3)), density


def noise_and_strays(points: np.ndarray, tree, knn=None) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(σ, ρ, stray, normals) of a sheet of points (N, 3), metres.

    σ (metres) and ρ (points per m²) come from the leave-one-out quadric fits of
    :func:`estimate_noise` (each sampled point's ``NOISE_NEIGHBORS`` nearest others, in the
    frame of their weighted PCA: the median residual, χ²-corrected, and the neighbourhoods'
    radii). ``stray`` (N,) bool marks points farther from their neighbours' quadric than
    ``STRAY_SIGMAS`` σ plus ``STRAY_SPACINGS`` mean spacings (so a clean scan keeps its
    sharp-ish features): flying pixels that statistical outlier removal keeps because they
    float just in front of the wall. Only suspects get that quadric fit: the points farther
    than ``SUSPECT_FRACTION`` of the limit from the least-squares plane of their nearest others
    (a plane and a quadric over 16 neighbours differ by the wall's sag over them, far below
    the limit), and the points whose neighbours reach ``SUSPECT_REACH`` times as far as the
    median point's (an isolated flying pixel, whose others' plane can pass through it: on the
    bench's 172k-point scan 60 of its 600 strays are suspects by this test alone; the two
    together hold every stray that fitting every point finds). ``normals`` (N, 3) are the
    plain PCA normals of each point's k nearest, itself included (sign arbitrary). ``knn``:
    every point's neighbour lists (distances, indices (N, >= NOISE_NEIGHBORS + 1), itself
    first) when already queried."""
    k = int(min(NOISE_NEIGHBORS, len(points) - 1))
    stray = np.zeros(len(points), dtype=bool)
    if k < 8:
        return 0.0, 0.0, stray, np.tile([0.0, 0.0, 1.0], (len(points), 1))
    if knn is None:
        knn = tree.query(points, k=k + 1, workers=-1)

    noise, density = estimate_noise(points, tree, knn=knn)
    normals, plane_distance = _neighbour_planes(points, knn[1][:, :k + 1])
    if density > 0:
        limit = STRAY_SIGMAS * noise + STRAY_SPACINGS / np.sqrt(density)
        wide = knn[0][:, k] > SUSPECT_REACH * np.median(knn[0][:, k])
        suspects = np.flatnonzero((plane_distance > SUSPECT_FRACTION * limit) | wide)
        if len(suspects):
            heights = _leave_one_out(points, tree, suspects, k, knn=(knn[0][suspects], knn[1][suspects]))[0]
            stray[suspects] = np.abs(heights) > limit
    return noise, density, stray, normals


def _neighbour_planes(points: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From each point's neighbour list ``idx`` (N, k + 1), itself first: (the unit PCA normals
    (N, 3), sign arbitrary, of the point and its k - 1 nearest others; the distance (N,),
    metres, of the point from the least-squares plane of its k nearest others). One pass of
    moment sums relative to the point, where the point itself adds nothing."""
    normals, distance = np.empty((len(points), 3)), np.empty(len(points))
    k = idx.shape[1] - 1
    for start in range(0, len(points), BLOCK):
        rows = slice(start, min(start + BLOCK, len(points)))
        rel = points[idx[rows, 1:]] - points[rows, None, :]              # (n, k, 3): the others
        first = rel.sum(axis=1)
        second = np.matmul(rel.transpose(0, 2, 1), rel)                  # (n, 3, 3)
        others = second / k - first[:, :, None] * first[:, None, :] / (k * k)
        plane = smallest_eigenvectors(others)
        distance[rows] = np.abs(np.einsum("ni,ni->n", first, plane)) / k
        # the point itself (at the origin) and its k - 1 nearest others: drop the k-th
        last = rel[:, -1, :]
        first, second = first - last, second - last[:, :, None] * last[:, None, :]
        normals[rows] = smallest_eigenvectors(second / k - first[:, :, None] * first[:, None, :] / (k * k))
    return normals, distance


def estimate_noise(points: np.ndarray, tree=None, sample: int = NOISE_SAMPLE,
                   neighbors: int = NOISE_NEIGHBORS, knn=None) -> tuple[float, float]:
    """(σ metres, ρ points per m²) of a sheet of points (N, 3): the median residual of
    leave-one-out quadric fits (to ``neighbours`` nearest others, in the frame of their
    weighted PCA), χ²-corrected, and the neighbourhoods' radii, at ``sample`` points spread
    evenly through the array (every ⌈N / sample⌉-th: deterministic, and a median over
    thousands of fits is already stable). ``knn``: every point's neighbour lists (distances,
    indices (N, >= neighbours + 1), itself first) when already queried."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    k = int(min(neighbors, len(points) - 1))
    if k < 8:
        return 0.0, 0.0
    rows = np.arange(0, len(points), max(1, -(-len(points) // sample)))
    if knn is None:
        tree = cKDTree(points) if tree is None else tree
    else:
        knn = knn[0][rows], knn[1][rows]
    _, mean_squares, reach = _leave_one_out(points, tree, rows, k, knn=knn)
    return _noise_density(mean_squares, reach, k)


def mesh_noise(vertices: np.ndarray, tree=None) -> SmoothReport:
    """The noise test of a mesh's vertices (V, 3), metres (module docstring, "Meshes"): σ,
    spacing and growth filled in, ``smoothed`` False."""
    from scipy.spatial import cKDTree

    tree = cKDTree(vertices) if tree is None else tree
    noise, density = estimate_noise(vertices, tree)
    report = SmoothReport(noise=noise)
    if density > 0:
        report.spacing = float(1.0 / np.sqrt(density))
        wide = estimate_noise(vertices, tree, neighbors=NOISE_NEIGHBORS_WIDE)[0] if noise > 0 else 0.0
        report.growth = float(wide / noise) if noise > 0 else 0.0
    return report


def is_noisy(report: SmoothReport) -> bool:
    """Whether a mesh with this :func:`mesh_noise` report carries measurement noise worth removing."""
    return (report.spacing > 0 and report.noise > NOISE_SPACINGS * report.spacing
            and report.growth < NOISE_GROWTH)


def denoise_mesh(vertices: np.ndarray, smooth: bool | float = True) -> tuple[np.ndarray, SmoothReport]:
    """A mesh's vertices (V, 3), metres, denoised: moved onto their MLS quadrics when
    :func:`is_noisy` (``smooth`` True), always with ``smooth`` = a fit radius in metres, never
    with False. Returns (vertices — the very array given when left alone, :class:`SmoothReport`)."""
    from scipy.spatial import cKDTree

    from ..errors import GeometryError

    if smooth is False or smooth is None or len(vertices) <= NOISE_NEIGHBORS:
        return vertices, SmoothReport()
    tree = cKDTree(vertices)
    report = mesh_noise(vertices, tree)
    if report.spacing > 0 and report.noise >= ALL_NOISE_SPACINGS * report.spacing:
        raise GeometryError(
            f"the mesh looks like noise, not a wall: its vertices scatter {report.noise * 1000:.3g} mm off any "
            f"smooth sheet at a spacing of {report.spacing * 1000:.3g} mm; check the scan or re-export it")
    if smooth is True and not is_noisy(report):
        return vertices, report
    if not report.spacing > 0:
        return vertices, report
    radius = None if smooth is True else float(smooth)
    density = 1.0 / report.spacing ** 2
    moved, _, report.neighbors, report.radius = mls_project(vertices, report.noise, density, tree=tree,
                                                             radius=radius)
    report.smoothed = True
    return moved, report


def neighbor_count(noise: float, spacing: float) -> int:
    """Points per fit for noise σ and mean point spacing h = 1/√ρ (metres):
    k = 2√π σ / (h · TILT_TARGET), clamped to [MIN_NEIGHBORS, MAX_POINTS_PER_FIT] (the module
    docstring derives it)."""
    if not (spacing > 0 and np.isfinite(noise)):
        return MIN_NEIGHBORS
    k = 2.0 * np.sqrt(np.pi) * noise / (spacing * TILT_TARGET)
    return int(np.clip(np.ceil(k), MIN_NEIGHBORS, MAX_POINTS_PER_FIT))


def voxel_centroids(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (M, 3) of the points in each cube of side ``size`` metres, their counts (M,)
    and each point's cube (N,)."""
    cell = np.floor((points - points.min(axis=0)) / size).astype(np.int64)
    extent = cell.max(axis=0) + 1
    key = (cell[:, 0] * extent[1] + cell[:, 1]) * extent[2] + cell[:, 2]
    _, label = np.unique(key, return_inverse=True)
    counts = np.bincount(label)
    sums = np.column_stack([np.bincount(label, weights=points[:, k]) for k in range(3)])
    return sums / counts[:, None], counts.astype(float), label


def pca_normals(points: np.ndarray, neighbors: int = 16, tree=None,
                project: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (N, 3) from the k-NN covariance (smallest eigenvector; sign arbitrary).

    With ``project`` the points are also moved onto their neighbourhood's least-squares plane
    (a one-step moving-least-squares denoise: the noise along the normal shrinks by about
    sqrt(k), while the bias on a surface of radius R is only about r^2 / 2R). Returns
    (normals, points).
    """
    from scipy.spatial import cKDTree

    k = int(min(max(neighbors, 3), len(points)))
    tree = cKDTree(points) if tree is None else tree
    _, idx = tree.query(points, k=k, workers=-1)
    nb = points[idx]                                   # (N, k, 3)
    centroid = nb.mean(axis=1)
    centred = nb - centroid[:, None, :]
    cov = np.matmul(centred.transpose(0, 2, 1), centred) / k
    normals = smallest_eigenvectors(cov)
    if project:
        offset = np.einsum("ni,ni->n", points - centroid, normals)
        points = points - offset[:, None] * normals
    return normals, points


def smooth_cloud(points: np.ndarray, *, tree=None, radius: float | None = None,
                 knn=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, SmoothReport]:
    """MLS-quadric denoise of a sheet-like cloud.

    points : (N, 3) metres.
    ``radius`` R (metres): fit over the points within about R; None chooses it from the
    estimated noise (:func:`neighbor_count`, R = √(k / πρ)). Strays (see
    :func:`noise_and_strays`) are dropped first; the rest is :func:`mls_project`. Returns
    (keep (N,) bool, the kept points smoothed (M, 3), their unit normals (M, 3) from the fitted
    quadrics (sign arbitrary), the plain PCA normals (M, 3) of their 16 nearest (sign
    arbitrary), :class:`SmoothReport`). ``knn``: the points' neighbour lists when already
    queried (as :func:`noise_and_strays` takes them).
    """
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    tree = cKDTree(points) if tree is None and knn is None else tree
    noise, density, stray, normals = noise_and_strays(points, tree, knn=knn)
    report = SmoothReport(noise=noise, strays=int(stray.sum()))
    keep = ~stray
    if not density > 0 or keep.sum() < MIN_NEIGHBORS:
        pca = pca_normals(points, tree=tree)[0]
        return np.ones(len(points), dtype=bool), points, pca, pca, report
    sheet_normals = normals[keep]
    if report.strays:
        points = points[keep]
        tree = None                     # mls_project builds one if it needs it
    new_points, new_normals, report.neighbors, report.radius = mls_project(points, noise, density, tree=tree,
                                                                            radius=radius)
    return keep, new_points, new_normals, sheet_normals, report


def mls_project(points: np.ndarray, noise: float, density: float, *, tree=None,
                radius: float | None = None) -> tuple[np.ndarray, np.ndarray, int, float]:
    """Move every point (N, 3), metres, onto the quadric fitted to its neighbourhood (the
    module docstring's step 2); none is dropped.

    ``noise`` σ (m) and ``density`` ρ (points per m²) as from :func:`estimate_noise`; ``radius``
    R (m) or None to choose it from them (:func:`neighbor_count`, R = √(k / πρ)). Large fits
    use the centroids of cubes of side R / ``CUBES_PER_RADIUS`` weighted by their counts
    instead of the points themselves (same weighted sums up to the cube size, far fewer terms),
    and are fitted once per cube rather than once per point (:func:`_blend_site_fits`).
    Returns (points (N, 3), unit normals (N, 3) of the fitted quadrics, sign arbitrary, points
    per fit, median fit radius (m)).
    """
    from scipy.spatial import cKDTree

    spacing = 1.0 / np.sqrt(density)
    if radius is None:
        k = neighbor_count(noise, spacing)
        radius = float(np.sqrt(k / (np.pi * density)))
    else:
        radius = float(radius)
        k = int(min(np.ceil(np.pi * radius * radius * density), len(points) + 1))  # inf for radius 1e308
    cube = radius / CUBES_PER_RADIUS
    if cube > 1.5 * spacing:
        source, counts, _ = voxel_centroids(points, cube)
        source_tree = cKDTree(source)
        k_source = int(np.ceil(k * len(source) / len(points)))
    else:
        source, counts, k_source = points, None, k
        source_tree = cKDTree(points) if tree is None else tree
    if len(source) < MIN_NEIGHBORS:  # one fit would span the whole scan (and flatten it)
        from ..errors import UsageError

        raise UsageError(f"`smooth_radius` {radius:g} m spans the whole scan ({len(points)} points, spacing "
                         f"{spacing * 1000:.3g} mm): give a radius of a few spacings, or omit it")
    k_source = int(min(max(k_source, MIN_NEIGHBORS), MAX_NEIGHBORS, len(source)))
    if counts is None:
        new_points, new_normals, reach = _fit_each_point(points, source_tree, k_source)
        neighbors = k_source
    else:
        site_fits, reach = _site_fits(source, counts, source_tree, k_source)
        new_points, new_normals = _blend_site_fits(points, source, source_tree, site_fits)
        neighbors = int(round(k_source * len(points) / len(source)))
    return new_points, new_normals, neighbors, float(np.median(reach))


def _fit_each_point(points: np.ndarray, tree, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each point (N, 3) moved along its own fit's normal onto the quadric of its ``k`` nearest
    points (the point itself included: every query position sees the same data, so close
    points land on the same smooth surface). Returns (points (N, 3), unit normals (N, 3), sign
    arbitrary, distance to the k-th neighbour (N,), metres)."""
    new_points, new_normals = np.empty_like(points), np.empty_like(points)
    reach = np.empty(len(points))
    for start in progress.iterate(range(0, len(points), BLOCK), "smooth the cloud", unit="blocks"):
        stop = min(start + BLOCK, len(points))
        dist, idx = tree.query(points[start:stop], k=k, workers=-1)
        reach[start:stop] = dist[:, -1]

        def fit(rows, start=start, idx=idx):
            near = idx[rows.start - start:rows.stop - start]
            # the frame from the fit's own (large) neighbourhood, not the noisy 16-point normal:
            # moving points along noisy normals (sideways by height x tilt) measurably spoils
            # LSCM (a 1 m grid on a 172k-point scan: up to 0.13 m off instead of 2 mm)
            height, slopes, _, t1, t2, n_dir, _ = _quadric_fits(points[rows], None, points[near])
            new_points[rows] = points[rows] + height[:, None] * n_dir
            tilted = n_dir - slopes[:, :1] * t1 - slopes[:, 1:] * t2
            new_normals[rows] = tilted / np.linalg.norm(tilted, axis=1, keepdims=True)
        each_chunk(fit, start, stop)
    return new_points, new_normals, reach


def _site_fits(sites: np.ndarray, counts: np.ndarray, tree, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The quadric of each site's (M, 3) ``k`` nearest sites (``tree`` over them; each weighted
    by its ``counts`` (M,)), centred on the site: (M, 15) rows packed as
    [a, b, c, d, e, f, t1 (3), t2 (3), n (3)] with the height
    field z = a + b x + c y + d x² + e xy + f y² in metres along (t1, t2, n); and the distance
    to the k-th site (M,), metres."""
    packed = np.empty((len(sites), 15))
    reach = np.empty(len(sites))
    for start in range(0, len(sites), BLOCK):
        stop = min(start + BLOCK, len(sites))
        dist, idx = tree.query(sites[start:stop], k=k, workers=-1)
        reach[start:stop] = dist[:, -1]

        def fit(rows, start=start, idx=idx):
            near = idx[rows.start - start:rows.stop - start]
            height, slopes, _, t1, t2, n_dir, curvature = _quadric_fits(sites[rows], None, sites[near], counts[near])
            packed[rows] = np.column_stack([height, slopes, curvature, t1, t2, n_dir])
        each_chunk(fit, start, stop)
    return packed, reach


def _blend_site_fits(points: np.ndarray, sites: np.ndarray, tree, fits: np.ndarray,
                     blend: int = BLEND_SITES) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) moved onto a partition-of-unity blend of the site quadrics ``fits`` (M, 15)
    from :func:`_site_fits` at ``sites`` (M, 3) (``tree`` over them): each point is projected
    along each of its ``blend`` nearest sites' normals onto that site's quadric, and the
    projections are averaged with weights (1 - (d / d_far)²)², zero at the farthest, so a point
    moves continuously as sites enter and leave its set. The normal is the blend of the
    quadrics' normals at the projections. Returns (points (N, 3), unit normals (N, 3), sign
    arbitrary)."""
    new_points, new_normals = np.empty_like(points), np.empty_like(points)
    for start in progress.iterate(range(0, len(points), BLOCK), "smooth the cloud", unit="blocks"):
        stop = min(start + BLOCK, len(points))
        dist, idx = tree.query(points[start:stop], k=min(blend, len(sites)), workers=-1)
        dist, idx = dist.reshape(stop - start, -1), idx.reshape(stop - start, -1)

        def project(rows, start=start, dist=dist, idx=idx):
            near, d = idx[rows.start - start:rows.stop - start], dist[rows.start - start:rows.stop - start]
            fit = fits[near]                                                   # (n, b, 15)
            a, b, c, dd, e, f = (fit[..., i] for i in range(6))
            t1, t2, normal = fit[..., 6:9], fit[..., 9:12], fit[..., 12:15]
            rel = points[rows, None, :] - sites[near]
            x, y = np.einsum("nbj,nbj->nb", rel, t1), np.einsum("nbj,nbj->nb", rel, t2)
            z = a + b * x + c * y + dd * x * x + e * x * y + f * y * y
            on_quadric = sites[near] + x[..., None] * t1 + y[..., None] * t2 + z[..., None] * normal
            tilted = normal - (b + 2 * dd * x + e * y)[..., None] * t1 - (c + e * x + 2 * f * y)[..., None] * t2
            tilted /= np.linalg.norm(tilted, axis=2, keepdims=True)
            weight = (1.0 - (d / (1.0201 * d[:, -1:] + 1e-300)) ** 2) ** 2
            weight /= weight.sum(axis=1, keepdims=True)
            new_points[rows] = np.einsum("nb,nbj->nj", weight, on_quadric)
            # the sites' normals have arbitrary signs: turn them to the nearest one's side
            side = np.where(np.einsum("nbj,nj->nb", tilted, tilted[:, 0]) < 0, -1.0, 1.0)
            normal_sum = np.einsum("nb,nbj->nj", weight * side, tilted)
            new_normals[rows] = normal_sum / np.linalg.norm(normal_sum, axis=1, keepdims=True)
        each_chunk(project, start, stop)
    return new_points, new_normals
