"""Real walls (issue 10): --units scaling and the size warning, the distortion measured where
the drawing lies (against the analytic stretch of an orthographic projection of a cylinder),
the flipped-face guard, and the LSCM solve against igl.lscm (a second solver of the same
system)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import GeometryError, SskWarning, UsageError
from ssk_cli.surface import unwrap as U
from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
from ssk_cli.surface.load import load_surface, load_surface_report, mesh_to_surface, size_warning
from ssk_cli.surface.place import place


def square(size=0.2, per_side=41, page=None) -> A.Points:
    t = np.linspace(0.0, size, per_side)
    xy = np.concatenate([np.c_[t, 0 * t], np.c_[0 * t + size, t], np.c_[t[::-1], 0 * t + size],
                         np.c_[0 * t, t[::-1]]])
    return A.Points(xy=xy, stroke=np.zeros(len(xy), int), pressure=np.ones(len(xy)),
                    stroke_layer=np.zeros(1, int), layer_color=["#000000"], tolerance=1e-4, max_spacing=0.01,
                    width=page or size, height=page or size)


def test_units_scale_the_coordinates_exactly():
    v, f = make_canvas("plane", grid=(27, 21))
    ply_cm = to_ply_bytes(v * 100.0, f)
    surface = load_surface("w.ply", ply_cm, units="cm")
    assert np.allclose(surface.vertices, v, atol=1e-12)
    inches = load_surface("w.ply", to_ply_bytes(v / 0.0254, f), units="in")
    assert np.allclose(inches.vertices, v, atol=1e-12)
    with pytest.raises(UsageError, match="`units`"):
        load_surface("w.ply", ply_cm, units="ft")


def test_implausible_sizes_warn_naming_units():
    v, f = make_canvas("plane", grid=(27, 21))        # 2.6 x 2 m
    assert size_warning(v) is None
    message = size_warning(v * 100.0)                   # the same wall read as centimetres
    assert "`units` cm" in message and "260 x" in message
    assert "`units`" in size_warning(v * 0.01)          # 2.6 cm across
    with pytest.warns(SskWarning, match="`units`"):
        load_surface_report("w.ply", to_ply_bytes(v * 1000.0, f))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SskWarning)
        load_surface_report("w.ply", to_ply_bytes(v * 1000.0, f), units="mm")


def test_face_obj_warns_about_units(shared_data):
    path = shared_data / "mesh" / "libigl" / "face.obj"
    with pytest.warns(SskWarning, match="`units`"):
        surface = load_surface(path.name, path.read_bytes())
    assert np.ptp(surface.vertices, axis=0).max() > 30


def test_distortion_where_the_drawing_lies_is_the_projections_analytic_stretch():
    """Orthographic projection of a cylinder of radius R: at arc length s from the middle the
    surface is foreshortened by cos(s / R) across and kept along the axis, so a face's area
    ratio is c·cos(s/R) and its σ1/σ2 is 1/cos(s/R) (c: Ω's overall rescale to the surface's
    area). A drawing at the middle sees nearly c; one off to the side the stronger stretch."""
    radius, width = 1.0, 1.4
    depth = radius - np.sqrt(radius ** 2 - (width / 2) ** 2)          # the arc's sagitta
    v, f = make_canvas("column", width=width, depth=depth, height=1.0, grid=(281, 101))
    surface = mesh_to_surface(v, f)
    uv = U.unwrap(surface, method="projection")
    centre = place(square(0.1), uv, chord_tol=1.0)
    assert centre.drawing_conformal_p95 < 1.01
    scale = centre.drawing_area_ratio_p95
    side = place(square(0.1), uv, center=(0.42, 0.0), chord_tol=1.0)
    # where it lies: arc positions of its poses
    x_centre = 0.5 * (v[:, 0].min() + v[:, 0].max())
    arc = radius * np.arcsin(np.clip((side.position[:, 0] - x_centre) / radius, -1, 1))
    cos = np.cos(arc / radius)
    assert side.drawing_conformal_p95 == pytest.approx(1.0 / cos.min(), rel=0.02)
    assert side.drawing_area_ratio_p05 == pytest.approx(scale * cos.min(), rel=0.02)
    assert side.drawing_area_ratio_p95 == pytest.approx(scale * cos.max(), rel=0.02)


def test_visible_distortion_warns_naming_the_ways_out():
    v, f = make_canvas("column", depth=0.6, grid=(131, 101))     # radius 1.7 m: projection stretches 1/0.83
    surface = mesh_to_surface(v, f)
    with pytest.warns(SskWarning, match="`method` arap.*`smooth_radius`.*`crop`"):
        place(square(1.8), U.unwrap(surface, method="projection"), chord_tol=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SskWarning)
        poses = place(square(1.8), U.unwrap(surface), chord_tol=1.0)       # a cylinder unrolls exactly
    assert 0.99 < poses.drawing_area_ratio_p05 <= poses.drawing_area_ratio_p95 < 1.01


def test_flipped_faces_warn_in_unwrap_and_refuse_a_drawing_on_them(shared_data):
    path = shared_data / "mesh" / "libigl" / "camelhead.off"
    surface = load_surface(path.name, path.read_bytes())
    with pytest.warns(SskWarning, match="flips .* faces"):
        uv = U.unwrap(surface, method="projection")
    assert uv.flipped_faces > 10000
    with pytest.raises(GeometryError, match="flipped"):
        place(square(0.2), uv, chord_tol=1.0)


@pytest.mark.parametrize("kind", ["column", "hemisphere", "wave"])
def test_lscm_solve_matches_igl_lscm(kind):
    import igl

    surface = mesh_to_surface(*make_canvas(kind))
    v, f = np.ascontiguousarray(surface.vertices), np.ascontiguousarray(surface.faces, dtype=np.int64)
    boundary, edges = U._check_disk(surface)
    ours = U._lscm(v, f, boundary, edges)
    pins = U._far_apart_pins(v, boundary)
    span = np.linalg.norm(v[pins[1]] - v[pins[0]])
    reference, _ = igl.lscm(v, f, pins, np.array([[0.0, 0.0], [span, 0.0]]))
    assert np.abs(ours - reference).max() < 1e-7 * span


def test_spd_solve_matches_scipy_and_refuses_an_indefinite_matrix():
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    rng = np.random.default_rng(3)
    n = 400
    # a grid Laplacian plus a small diagonal: sparse, symmetric positive definite
    grid = sparse.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(20, 20))
    laplacian = sparse.kronsum(grid, grid) + 1e-3 * sparse.eye(n)
    rhs = rng.normal(size=n)
    ours = U.spd_solve(laplacian.tocsr(), rhs)
    assert np.allclose(ours, spsolve(laplacian.tocsc(), rhs), rtol=1e-10, atol=1e-12)
    with pytest.raises(GeometryError, match="not positive definite"):
        U.spd_solve((laplacian - 5.0 * sparse.eye(n)).tocsr(), rhs)
