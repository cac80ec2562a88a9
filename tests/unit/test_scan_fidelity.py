"""Simulated RGB-D scans against the exact wall: the meshed surface lies within the noise of
the true one, keeps its area, and a drawing placed on the scan's LSCM Ω lands within a few mm
of the same drawing placed on the noise-free mesh (issue 3: "a simulated scan with noise
gives a surface within the noise of the true one, and the same drawing within a few mm")."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ssk_cli import artifacts as A
from ssk_cli.errors import InputError
from ssk_cli.surface import cloud as C
from ssk_cli.surface import smooth as S
from ssk_cli.surface.canvas import make_canvas, scan_viewpoint
from ssk_cli.surface.load import cloud_to_surface, cloud_to_surface_report, mesh_to_surface
from ssk_cli.surface.place import place
from ssk_cli.surface.unwrap import unwrap

SIGMA = 0.002            # the scanner noise along the normal, metres
BUMPS = 0.01             # the paper's bumpy column (Figs. 10-11): 1 cm bumps
SEED = 3
VIEW = scan_viewpoint("column")


def grid_drawing(width=1.0, height=0.6, step=0.1, per_line=21) -> A.Points:
    """A width x height grid of lines ``step`` apart, ``per_line`` points per line (metres)."""
    lines = [np.column_stack([np.linspace(0, width, per_line), np.full(per_line, y)])
             for y in np.arange(0, height + 1e-9, step)]
    lines += [np.column_stack([np.full(per_line, x), np.linspace(0, height, per_line)])
              for x in np.arange(0, width + 1e-9, step)]
    xy = np.concatenate(lines)
    stroke = np.repeat(np.arange(len(lines)), per_line)
    return A.Points(xy=xy, stroke=stroke, pressure=np.ones(len(xy)), stroke_layer=np.zeros(len(lines), int),
                    layer_color=["#000000"], tolerance=1e-4, max_spacing=0.05, width=width, height=height)


@pytest.fixture(scope="module")
def truth():
    """The noise-free bumpy column as a 1 cm grid mesh (chord sagitta 4 µm) and its LSCM Ω."""
    surface = mesh_to_surface(*make_canvas("column", bumps=BUMPS, seed=SEED, grid=(271, 201)))
    return surface, unwrap(surface)


@pytest.fixture(scope="module")
def noisy_scan():
    scan = make_canvas("column", bumps=BUMPS, seed=SEED, points=40000, noise=SIGMA)
    return cloud_to_surface_report(scan, viewpoint=VIEW)


def normal_offsets(vertices, truth_surface):
    """Signed distance (V,) of ``vertices`` from the true wall along its normal, metres."""
    _, nearest = cKDTree(truth_surface.vertices).query(vertices)
    return np.einsum("ij,ij->i", vertices - truth_surface.vertices[nearest], truth_surface.vertex_normals[nearest])


def on_truth_area(surface, truth_surface) -> float:
    """Area of the scan's triangles with their vertices moved onto the true wall: the area the
    scan covers, without what its crumpling adds."""
    snapped = surface.vertices - normal_offsets(surface.vertices, truth_surface)[:, None] * \
        truth_surface.vertex_normals[cKDTree(truth_surface.vertices).query(surface.vertices)[1]]
    tri = snapped[surface.faces]
    return float(0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum())


def uv_of_point(uv: A.UV, point) -> np.ndarray:
    """The Ω coordinates (2,) of the surface point nearest the 3-D ``point``."""
    import trimesh

    mesh = trimesh.Trimesh(uv.vertices, uv.faces, process=False)
    closest, _, face = trimesh.proximity.closest_point(mesh, np.asarray(point, float)[None])
    bary = trimesh.triangles.points_to_barycentric(uv.vertices[uv.faces[face]], closest)
    return (bary @ uv.uv[uv.faces[face[0]]])[0]


def placed_grid(uv: A.UV, anchor) -> np.ndarray:
    """Pose positions (N, 3) of the grid drawing centred on the Ω point of the 3-D ``anchor``
    (the same wall point for every Ω, whatever its bounding box), no densification."""
    return place(grid_drawing(), uv, center=uv_of_point(uv, anchor), chord_tol=1.0).position


def test_noisy_scan_lies_within_the_noise_of_the_wall(truth, noisy_scan):
    surface, report = noisy_scan
    offset = normal_offsets(surface.vertices, truth[0])
    rms, p95 = np.sqrt(np.mean(offset ** 2)), np.percentile(np.abs(offset), 95)
    # measured about 0.6 / 1.2 mm with 2 mm noise: the smoothing removes most of it, and keeps
    # the 1 cm bumps (a flattened bump would leave offsets of its height)
    assert rms < 0.4 * SIGMA and p95 < 0.75 * SIGMA
    assert np.abs(offset).max() < 2.5 * SIGMA
    assert report.noise == pytest.approx(SIGMA, rel=0.1)          # the noise estimate
    _, nearest = cKDTree(truth[0].vertices).query(surface.vertices)
    cosine = np.einsum("ij,ij->i", surface.vertex_normals, truth[0].vertex_normals[nearest])
    assert np.percentile(cosine, 5) > np.cos(np.radians(3.0))       # normals: p95 within 3 degrees


def test_noisy_scan_keeps_the_walls_area(truth, noisy_scan):
    surface, _ = noisy_scan
    covered = on_truth_area(surface, truth[0])
    assert surface.area == pytest.approx(covered, rel=0.005)
    # and it covers nearly all of the wall (the rest is the ragged rim of random samples)
    assert 0.98 * truth[0].area < covered <= truth[0].area


def test_grid_on_the_noisy_scan_lands_where_it_lands_on_the_exact_wall(truth, noisy_scan):
    surface, _ = noisy_scan
    anchor = truth[0].vertices[np.argmin(np.hypot(truth[0].vertices[:, 0], truth[0].vertices[:, 2] - 1.0))]
    exact = placed_grid(truth[1], anchor)
    scanned = placed_grid(unwrap(surface), anchor)
    error = np.linalg.norm(scanned - exact, axis=1)
    assert error.max() < 0.005              # measured about 2 mm at 40k points, 2 mm noise


def test_grid_on_a_scan_as_dense_as_the_papers():
    """The paper's column scan had 172,000 points on 2.6 x 2 m; a 1.4 x 1 m patch with 45,000
    points has that density (the fits then run on cube centroids). Denser is harder: the raw
    triangles tilt by about σ / spacing."""
    size = dict(width=1.4, height=1.0, depth=0.15)
    exact = mesh_to_surface(*make_canvas("column", bumps=BUMPS, seed=SEED, grid=(141, 101), **size))
    scan = make_canvas("column", bumps=BUMPS, seed=SEED, points=45000, noise=SIGMA, **size)
    surface, report = cloud_to_surface_report(scan, viewpoint=scan_viewpoint("column", **size))
    assert report.smooth_neighbors > 100                  # the rule asks for large fits here
    anchor = exact.vertices[np.argmin(np.hypot(exact.vertices[:, 0], exact.vertices[:, 2] - 0.5))]
    error = np.linalg.norm(placed_grid(unwrap(surface), anchor) - placed_grid(unwrap(exact), anchor), axis=1)
    assert error.max() < 0.005              # measured 1.2 mm
    assert np.sqrt(np.mean(normal_offsets(surface.vertices, exact) ** 2)) < 0.3 * SIGMA


def test_the_unsmoothed_scan_is_crumpled(truth):
    """The failure the smoothing fixes, measured: without it a dense noisy scan's mesh has
    more area than the wall it covers, by the random tilts of its triangles."""
    scan = make_canvas("column", bumps=BUMPS, seed=SEED, points=30000, noise=SIGMA)
    raw = cloud_to_surface(scan, viewpoint=VIEW, smooth=False)
    smoothed = cloud_to_surface(scan, viewpoint=VIEW)
    raw_excess = raw.area / on_truth_area(raw, truth[0]) - 1.0
    smooth_excess = smoothed.area / on_truth_area(smoothed, truth[0]) - 1.0
    assert raw_excess > 0.01 and abs(smooth_excess) < 0.002


def test_clean_scan_is_not_harmed(truth):
    scan = make_canvas("column", bumps=BUMPS, seed=SEED, points=20000, noise=0.0)
    surface, report = cloud_to_surface_report(scan, viewpoint=VIEW)
    assert report.noise < 1e-4 and report.smooth_neighbors == S.MIN_NEIGHBORS
    assert np.abs(normal_offsets(surface.vertices, truth[0])).max() < 0.0005


def test_analytic_cylinder_scan_within_the_noise():
    """No bumps: the truth is the analytic column, radius (c²/4 + s²) / 2s about (0, R)."""
    sigma = 0.003
    width, sagitta = 2.6, 0.3
    radius = (width ** 2 / 4 + sagitta ** 2) / (2 * sagitta)
    scan = make_canvas("column", seed=1, points=25000, noise=sigma)
    surface, report = cloud_to_surface_report(scan, viewpoint=VIEW)
    distance = radius - np.hypot(surface.vertices[:, 0], surface.vertices[:, 1] - radius)
    assert np.sqrt(np.mean(distance ** 2)) < 0.4 * sigma
    assert np.percentile(np.abs(distance), 95) < 0.8 * sigma
    assert abs(np.mean(distance)) < 0.1 * sigma                     # no curvature bias
    assert report.noise == pytest.approx(sigma, rel=0.1)


def test_a_flying_pixel_just_in_front_of_the_wall_is_dropped():
    rng = np.random.default_rng(0)
    wall = np.column_stack([rng.uniform(-1, 1, 8000), np.zeros(8000), rng.uniform(0, 2, 8000)])
    stray = np.array([[0.1, -0.02, 1.0]])        # 2 cm in front: too close for the statistics
    points = np.vstack([wall, stray])
    statistical = C.remove_outliers(points)
    assert statistical[-1]                          # statistical outlier removal keeps it
    surface, report = cloud_to_surface_report(points, viewpoint=(0, -2, 1))
    assert report.n_outliers == int((~statistical).sum()) + 1
    assert np.abs(surface.vertices[:, 1]).max() < 1e-9


def test_noise_estimate_and_fit_size_follow_the_rule():
    from scipy.spatial import cKDTree as Tree

    rng = np.random.default_rng(4)
    n = 20000
    for sigma in (0.0, 0.001, 0.004):
        points = np.column_stack([rng.uniform(0, 2, n), rng.normal(0, sigma, n), rng.uniform(0, 2, n)])
        noise, density, stray, normals = S.noise_and_strays(points, Tree(points))
        assert noise == pytest.approx(sigma, rel=0.08, abs=1e-9)
        assert density == pytest.approx(n / 4.0, rel=0.15)
        assert stray.sum() == 0
        if sigma == 0:
            assert np.abs(normals[:, 1]).min() > 1 - 1e-9     # the neighbourhoods' PCA normals
    # k = 2 sqrt(pi) sigma / (h tilt): twice the noise, twice the points; clamped at both ends
    h = 0.005
    assert S.neighbor_count(0.004, h) == pytest.approx(2 * S.neighbor_count(0.002, h), abs=1)
    assert S.neighbor_count(0.002, h) == int(np.ceil(2 * np.sqrt(np.pi) * 0.002 / (h * S.TILT_TARGET)))
    assert S.neighbor_count(0.0, h) == S.MIN_NEIGHBORS
    assert S.neighbor_count(1.0, h) == S.MAX_POINTS_PER_FIT


def test_smoothing_radius_option():
    scan = make_canvas("plane", points=8000, noise=0.002, seed=2)
    _, small = cloud_to_surface_report(scan, viewpoint=(0, -2, 1), smooth=0.06)
    _, large = cloud_to_surface_report(scan, viewpoint=(0, -2, 1), smooth=0.12)
    assert small.smooth_radius == pytest.approx(0.06, rel=0.25)
    assert large.smooth_radius == pytest.approx(0.12, rel=0.25)
    assert large.smooth_neighbors == pytest.approx(4 * small.smooth_neighbors, rel=0.25)
    _, off = cloud_to_surface_report(scan, viewpoint=(0, -2, 1), smooth=False)
    assert off.smooth_neighbors == 0
    for bad in (-0.01, 0.0, float("nan")):
        with pytest.raises(InputError, match="smoothing radius"):
            cloud_to_surface(scan, viewpoint=(0, -2, 1), smooth=bad)


def test_blended_site_fits_lie_on_the_sphere_and_agree_with_one_fit_per_point():
    """Large fits are made once per cube centroid and blended at each point: on a noisy unit
    sphere cap the points land on the sphere within the fits' noise 2σ/√k, as close as with one
    fit per point (the second method, within 0.15 σ of it at p95), and the normals
    are radial within about what one fit per point gives (measured: p95 2.9° against 2.4°; a
    quadric's slope is least noisy at its own centre)."""
    rng = np.random.default_rng(11)
    n = 60000
    # a cap of the unit sphere (polar angle ≤ 0.5 rad), uniform over its area, 2 mm radial noise
    z = rng.uniform(np.cos(0.5), 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(1 - z * z)
    exact = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    noisy = exact * (1.0 + SIGMA * rng.standard_normal(n))[:, None]
    tree = cKDTree(noisy)
    noise, density = S.estimate_noise(noisy, tree)
    k = S.neighbor_count(noise, 1 / np.sqrt(density))
    radius = np.sqrt(k / (np.pi * density))
    assert radius / S.CUBES_PER_RADIUS > 1.5 / np.sqrt(density)         # the blended path is the one taken
    moved, normals, _, _ = S.mls_project(noisy, noise, density, tree=tree)
    per_point, per_point_normals, _ = S._fit_each_point(noisy, tree, k)
    inner = np.linalg.norm(exact[:, :2], axis=1) < np.sin(0.5) - 2 * radius     # away from the rim

    def off_sphere(p):
        return np.abs(np.linalg.norm(p, axis=1) - 1.0)[inner]

    def tilt_deg(p, normal):
        radial = p / np.linalg.norm(p, axis=1, keepdims=True)
        return np.degrees(np.arccos(np.clip(np.abs(np.sum(normal * radial, axis=1)), 0, 1)))[inner]

    off, off_per_point = off_sphere(moved), off_sphere(per_point)
    assert np.sqrt(np.mean(off ** 2)) < 1.5 * 2 * SIGMA / np.sqrt(k)
    assert np.sqrt(np.mean(off ** 2)) <= 1.05 * np.sqrt(np.mean(off_per_point ** 2))
    assert np.percentile(off, 99) <= 1.05 * np.percentile(off_per_point, 99)
    assert np.percentile(np.linalg.norm(moved - per_point, axis=1)[inner], 95) < 0.15 * SIGMA
    tilt, tilt_per_point = tilt_deg(moved, normals), tilt_deg(per_point, per_point_normals)
    assert np.percentile(tilt, 95) < 1.3 * np.percentile(tilt_per_point, 95) < 4.0


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
def test_strays_from_the_suspects_are_those_of_fitting_every_point():
    """Only suspects (off their neighbours' plane, or with far neighbours) get the leave-one-out
    quadric test; fitting every point (the second method) finds the same strays: on the bench's
    dense pillar scan with its flying pixels 5-50 cm out, and with 300 more 1-3 cm in front of
    the wall that statistical outlier removal keeps."""
    rng = np.random.default_rng(5)
    scan = make_canvas("column", bumps=BUMPS, seed=SEED, points=172_000, noise=SIGMA, width=0.7, depth=0.35,
                       height=2.0)
    near = scan[rng.choice(len(scan), 300, replace=False)]
    outward = near * np.array([1.0, 1.0, 0.0])
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    near = near + rng.uniform(0.01, 0.03, (300, 1)) * outward
    for points in (np.vstack([scan, near]), np.vstack([scan, near])[C.remove_outliers(np.vstack([scan, near]))]):
        tree = cKDTree(points)
        knn = tree.query(points, k=S.NOISE_NEIGHBORS + 1)
        noise, density, stray, _ = S.noise_and_strays(points, tree, knn=knn)
        heights = S._leave_one_out(points, tree, np.arange(len(points)), S.NOISE_NEIGHBORS, knn=knn)[0]
        every = np.abs(heights) > S.STRAY_SIGMAS * noise + S.STRAY_SPACINGS / np.sqrt(density)
        assert every.sum() >= 20
        assert np.array_equal(stray, every)
        assert noise == pytest.approx(SIGMA, rel=0.1)
