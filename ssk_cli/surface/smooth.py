"""Denoising a scanned sheet before it is meshed: moving-least-squares (MLS) quadric fits.

Why: a scanner's noise along the normal (σ ≈ 1-3 mm for an RGB-D camera) crumples a mesh
whose vertices are the raw points at the scale of the point spacing h: the triangles tilt by
about σ/h at random, the mesh's area exceeds the wall's, and the local scale of a conformal
map (LSCM) fluctuates with those tilts and integrates into drift across Ω. Denser scans are
worse, since h shrinks while σ does not. The wall's shape of interest (bumps of centimetres
over tens of centimetres) is smooth at a scale far above both, so a local fit over a radius of
a few spacings removes the noise and keeps the shape.

Pipeline (:func:`smooth_cloud`): (1) a leave-one-out pass fits a quadric to each point's 16
nearest others; its residuals give the noise σ (median, χ²-corrected), the neighbourhood radii
give the density ρ, and a point farther from its neighbours' quadric than 6σ plus half a
spacing is a stray (a flying pixel just in front of the wall, which statistical outlier
removal keeps) and is dropped. (2) Each point p is replaced by the centre value of a weighted
least-squares quadric height field z = a + b x + c y + d x² + e xy + f y² fitted to its k
nearest neighbours (Wendland weights, zero at the farthest) in the frame of their weighted PCA
(x, y along the tangent plane, z along its normal n): p' = p + a n, and the normal becomes the
quadric's, (n - b t1 - c t2) / |...|. A quadric has no curvature bias (a plane fit over radius
R sinks by κR²/4); only the shape's fourth-order variation over R leaks in. Where the
neighbourhood is lopsided (the scan's rim, where a quadric extrapolates wildly) the fit blends
into a plane fit. Large fits run on the centroids of cubes of side R/3, weighted by their
counts: the same weighted sums to within the cube size, several times fewer terms.

Choice of k (documented rule, :func:`neighbour_count`): over a uniform disk of k points a
quadric fit's centre value has variance 4σ²/k (the intercept's Schur complement against the
r² term), so the residual height noise is σ_r = 2σ/√k, correlated over the fit's radius
R = h √(k/π) with h = 1/√ρ the mean spacing; the leftover tilt is therefore about
σ_r / R = 2√π σ / (h k). Asking that tilt to be at most ``TILT_TARGET`` (area excess ≈ tilt²/2)
gives ``k = 2√π σ / (h · TILT_TARGET)``, clamped to [``MIN_NEIGHBOURS``, ``MAX_POINTS_PER_FIT``]:
for 2 mm noise, 44 points (R ≈ 6 cm) on a 20k-point scan of a 2.6 x 2 m wall, 126 (R ≈ 3.5 cm)
on a 172k-point one. A clean scan (σ ≈ 0) gets the smallest fits, which reproduce any smooth
shape (error ~ R⁴ · 4th derivative). The price of the quadric is height noise: at the same k a
plane fit's centre value is 2x less noisy, but it sinks on curved walls and rims.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: largest leftover random tilt of the smoothed sheet, radians (area excess ≈ tilt² / 2)
TILT_TARGET = 0.01
#: the fewest points of a fit (6 unknowns) and the most (a fit's radius stays local)
MIN_NEIGHBOURS = 16
MAX_POINTS_PER_FIT = 2000
#: the most neighbours (points or cube centroids) queried per fit: memory and time
MAX_NEIGHBOURS = 96
#: neighbours of the small fits that estimate the noise
NOISE_NEIGHBOURS = 16
#: a neighbourhood whose weighted centroid is this many reaches off its centre starts to
#: blend from the quadric into a plane fit (fully a plane at twice this)
LOPSIDED_START = 0.12
#: a point this many σ (plus this many mean spacings) off its neighbours' quadric is a stray
STRAY_SIGMAS = 6.0
STRAY_SPACINGS = 0.5
#: cube side of the centroid cloud used by large fits, as a fraction of the fit's radius
CUBES_PER_RADIUS = 3.0
#: points per vectorised block (bounds the (block, k, 6) design arrays)
BLOCK = 16384


@dataclass
class SmoothReport:
    """What the smoothing did: estimated noise σ (m), strays dropped, points per fit, median
    fit radius (m)."""

    noise: float = 0.0
    strays: int = 0
    neighbours: int = 0
    radius: float = 0.0


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (N, 3) each, orthogonal to the unit ``normals`` (N, 3) and each other."""
    helper = np.where((np.abs(normals[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t1 = np.cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(normals, t1)


def _quadric_fits(centres, normals, neighbours, counts=None, weighted: bool = True,
                  residuals: bool = False):
    """Fit the quadric height field of every centre's neighbourhood (see the module docstring).

    centres : (n, 3); normals : (n, 3) unit, the fits' height axes, or None to take the
    neighbours' weighted PCA normals (sign arbitrary); neighbours : (n, k, 3) positions;
    counts : (n, k) points each neighbour stands for (a cube centroid's count) or None.
    Returns (heights a (n,), slopes (n, 2) = (b, c) along (t1, t2), residual mean squares
    (n,) with k - 6 degrees of freedom (with ``residuals``, else None), t1, t2, n (n, 3)).
    For lopsided neighbourhoods (a scan's rim, where a quadric extrapolates) height and slopes
    blend into those of a plane fit.
    """
    rel = neighbours - centres[:, None, :]                               # (n, k, 3)
    if normals is None:
        r2 = np.einsum("nkj,nkj->nk", rel, rel)
        pca_weight = (1.0 - r2 / (1.0201 * np.max(r2, axis=1, keepdims=True) + 1e-300)) ** 2
        if counts is not None:
            pca_weight = pca_weight * counts
        total = np.maximum(pca_weight.sum(axis=1), 1e-300)
        mean = np.matmul(pca_weight[:, None, :], rel)[:, 0] / total[:, None]
        spread = rel - mean[:, None, :]
        cov = np.matmul((spread * pca_weight[:, :, None]).transpose(0, 2, 1), spread)  # (n, 3, 3)
        normals = np.linalg.eigh(cov)[1][:, :, 0]
    t1, t2 = tangent_frames(normals)
    frame = np.stack([t1, t2, normals], axis=2)                          # (n, 3, 3) columns
    local = np.matmul(rel, frame)                                        # (n, k, 3)
    x, y, z = local[:, :, 0], local[:, :, 1], local[:, :, 2]
    # coordinates in units of the neighbourhood's reach: conditioning of the 6x6 systems
    size = np.sqrt(np.max(x * x + y * y, axis=1, keepdims=True)) * 1.01
    size = np.where(size > 0, size, 1.0)
    x, y = x / size, y / size
    # Wendland-like weights, 1 at the centre, 0 just beyond the farthest neighbour
    weight = (1.0 - (x * x + y * y)) ** 2 if weighted else np.ones_like(x)
    if counts is not None:
        weight = weight * counts
    basis = [np.ones_like(x), x, y, x * x, x * y, y * y]
    wb = [weight * b for b in basis]
    normal_matrix = np.empty((len(x), 6, 6))
    for i in range(6):
        for j in range(i, 6):
            normal_matrix[:, i, j] = normal_matrix[:, j, i] = np.einsum("nk,nk->n", wb[i], basis[j])
    rhs = np.stack([np.einsum("nk,nk->n", w, z) for w in wb], axis=1)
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
        residual = z - sum(coef[:, i, None] * basis[i] for i in range(6))
        k = x.shape[1]
        mean_square = np.sum(weight * residual * residual, axis=1) / total * k / max(k - 6, 1)
    return fit[:, 0], fit[:, 1:3] / size, mean_square, t1, t2, normals


def noise_and_strays(points: np.ndarray, tree) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(σ, ρ, stray, normals): leave-one-out quadric fits, each point's ``NOISE_NEIGHBOURS``
    nearest others in the frame of their weighted PCA. σ (metres) is the median residual of
    those fits, χ²-corrected; ρ the points per m² of the sheet from the neighbourhoods' radii;
    ``stray`` (N,) bool marks points farther from their neighbours' quadric than
    ``STRAY_SIGMAS`` σ plus ``STRAY_SPACINGS`` mean spacings (so a clean scan keeps its sharp-ish
    features): flying pixels that statistical outlier removal keeps because they float just in
    front of the wall; ``normals`` (N, 3) are the plain PCA normals of each point's k nearest,
    itself included (sign arbitrary)."""
    k = int(min(NOISE_NEIGHBOURS, len(points) - 1))
    stray = np.zeros(len(points), dtype=bool)
    heights = np.zeros(len(points))
    mean_squares = np.zeros(len(points))
    reach = np.zeros(len(points))
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    if k < 8:
        return 0.0, 0.0, stray, normals
    for start in range(0, len(points), BLOCK):
        rows = np.arange(start, min(start + BLOCK, len(points)))
        dist, idx = tree.query(points[rows], k=k + 1, workers=-1)
        height, _, mean_square, *_ = _quadric_fits(points[rows], None, points[idx[:, 1:]],
                                                   weighted=False, residuals=True)
        heights[rows], mean_squares[rows], reach[rows] = height, mean_square, dist[:, -1]
        # and the plain PCA normals of the k nearest, the point itself included (as
        # pca_normals), for the chart and the meshing's edge allowance
        near = points[idx[:, :k]]
        centred = near - near.mean(axis=1, keepdims=True)
        normals[rows] = np.linalg.eigh(np.matmul(centred.transpose(0, 2, 1), centred))[1][:, :, 0]
    median_reach = float(np.median(reach))
    density = (k + 0.5) / (np.pi * median_reach ** 2) if median_reach > 0 else 0.0
    # the median of chi2(dof) / dof is about (1 - 2 / (9 dof))^3 (Wilson-Hilferty)
    dof = k - 6
    noise = float(np.sqrt(np.median(mean_squares) / (1.0 - 2.0 / (9.0 * dof)) ** 3))
    if density > 0:
        stray = np.abs(heights) > STRAY_SIGMAS * noise + STRAY_SPACINGS / np.sqrt(density)
    return noise, density, stray, normals


def neighbour_count(noise: float, spacing: float) -> int:
    """Points per fit for noise σ and mean point spacing h = 1/√ρ (metres):
    k = 2√π σ / (h · TILT_TARGET), clamped to [MIN_NEIGHBOURS, MAX_POINTS_PER_FIT] (the module
    docstring derives it)."""
    if not (spacing > 0 and np.isfinite(noise)):
        return MIN_NEIGHBOURS
    k = 2.0 * np.sqrt(np.pi) * noise / (spacing * TILT_TARGET)
    return int(np.clip(np.ceil(k), MIN_NEIGHBOURS, MAX_POINTS_PER_FIT))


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
    _, vecs = np.linalg.eigh(cov)                      # ascending eigenvalues
    normals = vecs[:, :, 0]
    if project:
        offset = np.einsum("ni,ni->n", points - centroid, normals)
        points = points - offset[:, None] * normals
    return normals, points


def smooth_cloud(points: np.ndarray, *, tree=None,
                 radius: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, SmoothReport]:
    """MLS-quadric denoise of a sheet-like cloud.

    points : (N, 3) metres.
    ``radius`` R (metres): fit over the points within about R; None chooses it from the
    estimated noise (:func:`neighbour_count`, R = √(k / πρ)). Large fits use the centroids
    of cubes of side R / ``CUBES_PER_RADIUS`` weighted by their counts instead of the points
    themselves (same weighted sums up to the cube size, far fewer terms). Strays (see
    :func:`noise_and_strays`) are dropped first. Returns (keep (N,) bool, the kept points
    smoothed (M, 3), their unit normals (M, 3) from the fitted quadrics (sign arbitrary), the
    plain PCA normals (M, 3) of their 16 nearest (sign arbitrary), :class:`SmoothReport`).
    """
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    tree = cKDTree(points) if tree is None else tree
    noise, density, stray, normals = noise_and_strays(points, tree)
    report = SmoothReport(noise=noise, strays=int(stray.sum()))
    keep = ~stray
    if not density > 0 or keep.sum() < MIN_NEIGHBOURS:
        pca = pca_normals(points, tree=tree)[0]
        return np.ones(len(points), dtype=bool), points, pca, pca, report
    sheet_normals = normals[keep]
    if report.strays:
        points, normals = points[keep], normals[keep]
        tree = cKDTree(points)
    spacing = 1.0 / np.sqrt(density)
    if radius is None:
        k = neighbour_count(noise, spacing)
        radius = float(np.sqrt(k / (np.pi * density)))
    else:
        radius = float(radius)
        k = int(np.ceil(np.pi * radius * radius * density))
    cube = radius / CUBES_PER_RADIUS
    if cube > 1.5 * spacing:
        source, counts, _ = voxel_centroids(points, cube)
        source_tree = cKDTree(source)
        k_source = int(np.ceil(k * len(source) / len(points)))
    else:
        source, counts, source_tree, k_source = points, None, tree, k
    if len(source) < MIN_NEIGHBOURS:  # one fit would span the whole scan (and flatten it)
        from ..errors import UsageError

        raise UsageError(f"--smooth-radius {radius:g} m spans the whole scan ({len(points)} points, spacing "
                         f"{spacing * 1000:.3g} mm): give a radius of a few spacings, or omit it")
    k_source = int(min(max(k_source, MIN_NEIGHBOURS), MAX_NEIGHBOURS, len(source)))
    new_points = np.empty_like(points)
    new_normals = np.empty_like(normals)
    reach = np.empty(len(points))
    for start in range(0, len(points), BLOCK):
        rows = np.arange(start, min(start + BLOCK, len(points)))
        # the point itself stays in (as a point or in its cube's centroid): every query position
        # sees the same data, so close points land on the same smooth surface
        dist, idx = source_tree.query(points[rows], k=k_source, workers=-1)
        neighbours, weights = source[idx], None if counts is None else counts[idx]
        # the frame from the fit's own (large) neighbourhood, not the noisy 16-point normal:
        # moving points along noisy normals (sideways by height x tilt) measurably spoils
        # LSCM (a 1 m grid on a 172k-point scan: up to 0.13 m off instead of 2 mm)
        height, slopes, _, t1, t2, n_dir = _quadric_fits(points[rows], None, neighbours, weights)
        new_points[rows] = points[rows] + height[:, None] * n_dir
        tilted = n_dir - slopes[:, :1] * t1 - slopes[:, 1:] * t2
        new_normals[rows] = tilted / np.linalg.norm(tilted, axis=1, keepdims=True)
        reach[rows] = dist[:, -1]
    report.neighbours = int(k_source if counts is None else round(k_source * len(points) / len(source)))
    report.radius = float(np.median(reach))
    return keep, new_points, new_normals, sheet_normals, report
