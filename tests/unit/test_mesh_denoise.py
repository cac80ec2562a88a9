"""Noisy wall meshes (issue 10): the noise estimate recovers the noise put in, clean meshes are
left byte for byte, noisy ones are denoised so that Ω and a 1 m grid keep the exact wall's
size, and a mesh that is all noise is refused. The truth is the exact mesh the noise was
added to (noise along its own vertex normals)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ssk_cli import artifacts as A
from ssk_cli.errors import GeometryError
from ssk_cli.surface import smooth as S
from ssk_cli.surface.canvas import make_canvas
from ssk_cli.surface.load import mesh_to_surface, read_geometry
from ssk_cli.surface.measure import stroke_length_error
from ssk_cli.geometry import vertex_normals
from ssk_cli.surface.place import place
from ssk_cli.surface.unwrap import unwrap

WALL = dict(width=1.6, height=1.2, depth=0.25, bumps=0.005, seed=2)
GRID = (321, 241)                       # 5 mm spacing, 77k vertices


def with_noise(vertices, faces, sigma, seed=0):
    rng = np.random.default_rng(seed)
    return vertices + rng.normal(0.0, sigma, len(vertices))[:, None] * vertex_normals(vertices, faces)


def grid_lines(size=1.0, step=0.25, per_line=101) -> A.Points:
    ticks = np.arange(0.0, size + 1e-9, step)
    run = np.linspace(0.0, size, per_line)
    lines = [np.column_stack([run, np.full(per_line, t)]) for t in ticks]
    lines += [np.column_stack([np.full(per_line, t), run]) for t in ticks]
    xy = np.concatenate(lines)
    return A.Points(xy=xy, stroke=np.repeat(np.arange(len(lines)), per_line), pressure=np.ones(len(xy)),
                    stroke_layer=np.zeros(len(lines), int), layer_color=["#000000"], tolerance=1e-4,
                    max_spacing=0.05, width=size, height=size)


@pytest.fixture(scope="module")
def exact():
    v, f = make_canvas("column", grid=GRID, **WALL)
    surface = mesh_to_surface(v, f)
    return v, f, surface, unwrap(surface)


@pytest.mark.parametrize("sigma", [0.0005, 0.002])
def test_noise_estimate_recovers_the_noise_put_in(exact, sigma):
    v, f, _, _ = exact
    report = S.mesh_noise(with_noise(v, f, sigma))
    assert report.noise == pytest.approx(sigma, rel=0.05)
    assert report.spacing == pytest.approx(0.005, rel=0.1)
    assert report.growth < S.NOISE_GROWTH and S.is_noisy(report)


def test_clean_wall_mesh_is_left_byte_for_byte(exact):
    v, f, surface, uv = exact
    raw = mesh_to_surface(v, f, smooth=False)
    assert surface.vertices.tobytes() == raw.vertices.tobytes()
    assert surface.smooth_radius == 0.0 and surface.noise < 1e-6
    # and the exact wall maps a 1 m grid within 0.1 %
    assert stroke_length_error(place(grid_lines(), uv, chord_tol=1.0), surface) < 0.001


@pytest.mark.parametrize("sigma", [0.0005, 0.002])
def test_noisy_mesh_keeps_the_exact_walls_size(exact, sigma):
    v, f, truth, truth_uv = exact
    raw = mesh_to_surface(with_noise(v, f, sigma), f, smooth=False)
    surface = mesh_to_surface(with_noise(v, f, sigma), f)
    assert surface.smooth_radius > 0 and surface.noise == pytest.approx(sigma, rel=0.05)
    # the denoised vertices sit on the exact wall well within the noise: a fit of k >= 16 points
    # leaves 2σ/√k (smooth.py's rule)
    _, near = cKDTree(truth.vertices).query(surface.vertices)
    offset = np.einsum("ij,ij->i", surface.vertices - truth.vertices[near], truth.vertex_normals[near])
    assert np.sqrt(np.mean(offset ** 2)) < 0.5 * sigma
    uv = unwrap(surface)
    size, true_size = np.ptp(uv.uv, axis=0), np.ptp(truth_uv.uv, axis=0)
    assert np.all(np.abs(size / true_size - 1.0) < 0.03), (size, true_size)
    assert stroke_length_error(place(grid_lines(), uv, chord_tol=1.0), truth) < 0.01
    # without the denoising the same mesh's area (and so Ω) is visibly too large
    assert raw.area > (1.0 + 0.5 * (sigma / 0.005) ** 2) * truth.area > surface.area * 0.999


def test_smooth_radius_forces_and_no_smooth_skips(exact):
    v, f, _, _ = exact
    forced = mesh_to_surface(v, f, smooth=0.02)
    assert forced.smooth_radius > 0 and not np.array_equal(forced.vertices, v)
    noisy = with_noise(v, f, 0.001)
    assert np.array_equal(mesh_to_surface(noisy, f, smooth=False).vertices, noisy)


def test_a_mesh_that_is_all_noise_is_refused(exact):
    v, f, _, _ = exact
    with pytest.raises(GeometryError, match="looks like noise"):
        mesh_to_surface(with_noise(v, f, 0.004), f)


def test_shared_meshes_left_alone_and_the_bunny_scan_denoised(shared_data):
    """The clean meshes of ../shared/data/mesh (sculpted and CAD shapes) are not touched; the
    Stanford bunny range scan, which carries scanner noise, is — and stays within its noise."""
    for path in sorted((shared_data / "mesh" / "libigl").glob("*")) + [shared_data / "mesh" / "scans" /
                                                                       "bunny000_meshlab.ply"]:
        if path.suffix not in (".off", ".obj", ".ply"):
            continue
        v, f = read_geometry(path.name, path.read_bytes())
        report = S.mesh_noise(v)
        if path.name.startswith("bunny"):
            assert S.is_noisy(report)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                surface = mesh_to_surface(v, f, fill_holes=True)
            _, near = cKDTree(v).query(surface.vertices)
            assert surface.smooth_radius > 0
            assert np.median(np.linalg.norm(surface.vertices - v[near], axis=1)) < 3 * report.noise
        else:
            assert not S.is_noisy(report), path.name
