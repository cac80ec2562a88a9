"""unwrap: LSCM / projection / ARAP parameterizations against analytic surfaces."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import GeometryError, UsageError
from ssk_cli.surface import unwrap as U


# ---- analytic test surfaces (shared with test_place) -----------------------------------------
def grid_faces(nu: int, nv: int) -> np.ndarray:
    """Triangles of an nu × nv vertex grid (vertex id = i * nv + j), counter-clockwise in (i, j)."""
    i, j = np.meshgrid(np.arange(nu - 1), np.arange(nv - 1), indexing="ij")
    a = (i * nv + j).ravel()
    return np.r_[np.c_[a, a + nv, a + nv + 1], np.c_[a, a + nv + 1, a + 1]].astype(np.int64)


def cylinder_section(radius=1.3, half_angle=0.6, height=2.0, nu=121, nv=81, bumps=0.0) -> A.Surface:
    """A vertical cylinder section centred on the z axis, its convex side facing −y (a column
    seen by a robot at −y); angle φ from −y toward +x. ``bumps``: radial bump amplitude, m."""
    phi, z = np.meshgrid(np.linspace(-half_angle, half_angle, nu), np.linspace(0.0, height, nv), indexing="ij")
    r = radius + bumps * np.sin(6 * phi) * np.sin(2 * np.pi * z / height)
    vertices = np.stack([r * np.sin(phi), -r * np.cos(phi), z], axis=-1).reshape(-1, 3)
    # normals of the (bumpy) surface: cross of the parameter derivatives, toward the outside
    dr_dphi = bumps * 6 * np.cos(6 * phi) * np.sin(2 * np.pi * z / height)
    dr_dz = bumps * (2 * np.pi / height) * np.sin(6 * phi) * np.cos(2 * np.pi * z / height)
    x_phi = np.stack([dr_dphi * np.sin(phi) + r * np.cos(phi), -dr_dphi * np.cos(phi) + r * np.sin(phi),
                      np.zeros_like(phi)], axis=-1)
    x_z = np.stack([dr_dz * np.sin(phi), -dr_dz * np.cos(phi), np.ones_like(z)], axis=-1)
    normals = np.cross(x_phi, x_z).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    faces = grid_faces(nu, nv)
    return A.Surface(vertices=vertices, faces=faces, vertex_normals=normals,
                     area=float(U.face_geometry(vertices, faces)[3].sum()), source="mesh")


def vertical_plane(width=2.0, height=1.5, nu=21, nv=16, y=0.0) -> A.Surface:
    """A vertical plane y = const, x in [−w/2, w/2], z in [0, h], normals toward −y."""
    x, z = np.meshgrid(np.linspace(-width / 2, width / 2, nu), np.linspace(0.0, height, nv), indexing="ij")
    vertices = np.stack([x, np.full_like(x, y), z], axis=-1).reshape(-1, 3)
    normals = np.tile([0.0, -1.0, 0.0], (len(vertices), 1))
    return A.Surface(vertices=vertices, faces=grid_faces(nu, nv), vertex_normals=normals,
                     area=width * height, source="mesh")


def spherical_cap(radius=1.0, cap_angle=1.0, n=50) -> A.Surface:
    """A spherical cap (the hemisphere of Fig. 13 when cap_angle = π/2) facing −y, centre (0,0,2)."""
    from scipy.spatial import Delaunay

    x, z = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    disk = np.c_[x.ravel(), z.ravel()]
    disk = disk[np.hypot(*disk.T) <= 1.0]
    faces = Delaunay(disk).simplices.astype(np.int64)
    polar = np.hypot(*disk.T) * cap_angle
    azim = np.arctan2(disk[:, 1], disk[:, 0])
    normals = np.c_[np.sin(polar) * np.cos(azim), -np.cos(polar), np.sin(polar) * np.sin(azim)]
    vertices = radius * normals + [0.0, 0.0, 2.0]
    return A.Surface(vertices=vertices, faces=faces, vertex_normals=normals,
                     area=float(U.face_geometry(vertices, faces)[3].sum()))


def rigid_motion(surface: A.Surface, yaw: float, shift) -> tuple[A.Surface, np.ndarray]:
    """The surface turned by ``yaw`` (rad) about world z and shifted; and the rotation matrix."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    moved = surface.replace(vertices=surface.vertices @ rot.T + np.asarray(shift),
                            vertex_normals=surface.vertex_normals @ rot.T)
    return moved, rot


# ---- LSCM on a developable wall: exact up to discretisation -------------------------------------
@pytest.fixture(scope="module")
def column():
    return cylinder_section()


@pytest.fixture(scope="module")
def column_uv(column):
    return U.unwrap(column)


def test_lscm_of_a_cylinder_is_an_isometry(column, column_uv):
    uv = column_uv
    assert uv.method == "lscm" and uv.flipped_faces == 0
    assert uv.conformal_p95 < 1.0005
    assert 0.999 < uv.area_ratio_p05 <= uv.area_ratio_p95 < 1.001
    # Ω has the surface's area and, for a cylinder, its unrolled size: arc length × height
    e1, e2 = uv.uv[uv.faces[:, 1]] - uv.uv[uv.faces[:, 0]], uv.uv[uv.faces[:, 2]] - uv.uv[uv.faces[:, 0]]
    signed = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    assert np.sum(signed) == pytest.approx(column.area, rel=1e-9)
    assert np.ptp(uv.uv[:, 0]) == pytest.approx(1.2 * 1.3, rel=2e-4)  # arc 2·0.6 rad × 1.3 m
    assert np.ptp(uv.uv[:, 1]) == pytest.approx(2.0, rel=2e-4)


def test_lscm_is_upright_and_not_mirrored(column, column_uv):
    uv = column_uv.uv.reshape(121, 81, 2)  # [angle index, height index]
    # upright: mesh lines of constant height map to constant v, v grows with z
    assert np.max(np.std(uv[:, :, 1], axis=0)) < 1e-6
    assert np.all(np.diff(uv[0, :, 1]) > 0)
    # not mirrored: seen from −y, +u runs to the right = toward +x (growing angle)
    assert np.max(np.std(uv[:, :, 0], axis=1)) < 1e-6
    assert np.all(np.diff(uv[:, 0, 0]) > 0)
    # the map scales lengths 1:1: the unrolled arc of each column is R·Δφ
    assert np.allclose(np.diff(uv[:, 0, 0]), 1.3 * 1.2 / 120, rtol=1e-4)


def test_orientation_does_not_depend_on_face_winding(column, column_uv):
    reversed_winding = column.replace(faces=column.faces[:, ::-1].copy())
    uv = U.unwrap(reversed_winding)
    assert uv.flipped_faces == 0
    assert np.allclose(uv.uv, column_uv.uv, atol=1e-7)


def test_normals_decide_the_drawing_side(column, column_uv):
    """Drawing on the inside of the column (normals toward +y): seen from there, right is −x."""
    inside = column.replace(vertex_normals=-column.vertex_normals)
    uv = U.unwrap(inside).uv.reshape(121, 81, 2)
    assert np.all(np.diff(uv[:, 0, 0]) < 0)
    assert np.all(np.diff(uv[0, :, 1]) > 0)


@pytest.mark.parametrize("method", ["lscm", "projection", "arap"])
def test_plane_is_unwrapped_exactly(method):
    plane = vertical_plane()
    uv = U.unwrap(plane, method=method)
    # a plane facing −y: u = x, v = z − 0.75 (Ω centred on its bounding box)
    expected = np.c_[plane.vertices[:, 0], plane.vertices[:, 2] - 0.75]
    assert np.max(np.abs(uv.uv - expected)) < 1e-8
    assert uv.conformal_p95 == pytest.approx(1.0, abs=1e-8)
    assert uv.flipped_faces == 0


def test_tilted_plane_keeps_world_up_as_v():
    """A plane leaning back by 30° (normal toward −y and up): its steepest ascent maps to +v."""
    plane = vertical_plane()
    tilt = np.deg2rad(30.0)
    rot = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    leaning = plane.replace(vertices=plane.vertices @ rot.T, vertex_normals=plane.vertex_normals @ rot.T)
    for method in ("lscm", "projection"):
        uv = U.unwrap(leaning, method=method)
        # plane coordinates (x, along-slope) are exactly u, v
        expected = np.c_[plane.vertices[:, 0], plane.vertices[:, 2] - 0.75]
        assert np.max(np.abs(uv.uv - expected)) < 1e-8, method


def test_projection_stretches_a_wide_arc(column_uv):
    wide = cylinder_section(half_angle=1.3, nu=161)
    lscm, proj = U.unwrap(wide), U.unwrap(wide, method="projection")
    assert lscm.conformal_p95 < 1.001
    # the flat projection squeezes the arc's sides: dx = R cos(φ) dφ, so at |φ| = 1.3 rad the
    # horizontal scale falls to cos(1.3) = 0.27 of the centre's (σ1/σ2 = 1/cos φ at the
    # outermost faces' mid-angle φ = 1.3 − Δφ/2)
    assert proj.conformal_p95 > 2.0
    assert proj.area_ratio_p95 / proj.area_ratio_p05 > 2.0
    assert np.max(proj.face_conformal) == pytest.approx(1.0 / np.cos(1.3 - 1.3 / 160), rel=1e-3)


def test_rigid_motion_leaves_omega_unchanged(column, column_uv):
    moved, _ = rigid_motion(column, np.deg2rad(37.0), [3.0, -1.5, 0.4])
    assert np.allclose(U.unwrap(moved).uv, column_uv.uv, atol=1e-7)
    assert np.allclose(U.unwrap(moved, method="projection").uv,
                       U.unwrap(column, method="projection").uv, atol=1e-9)


def test_bumpy_column_stays_conformal():
    bumpy = cylinder_section(bumps=0.03, nu=121, nv=81)
    uv = U.unwrap(bumpy)
    assert uv.flipped_faces == 0
    assert uv.conformal_p95 < 1.01
    assert uv.area_ratio_p95 / uv.area_ratio_p05 > 1.001  # not developable: area does vary


def test_arap_evens_out_area_on_a_spherical_cap():
    cap = spherical_cap(cap_angle=1.2, n=50)
    lscm, arap = U.unwrap(cap), U.unwrap(cap, method="arap")
    assert lscm.flipped_faces == 0 and arap.flipped_faces == 0
    assert arap.method == "arap"
    spread = lambda uv: uv.area_ratio_p95 / uv.area_ratio_p05  # noqa: E731
    assert spread(arap) < 0.8 * spread(lscm)
    assert arap.conformal_p95 > lscm.conformal_p95  # the price: less conformal


def test_distortion_of_known_affine_maps():
    plane = vertical_plane(nu=5, nv=4)
    x, z = plane.vertices[:, 0], plane.vertices[:, 2]
    geometry = U.face_geometry(plane.vertices, plane.faces)
    side = U.drawing_side(geometry[2], geometry[3], plane.faces, plane.vertex_normals)
    stretched = np.c_[2.0 * x, z]  # σ = (2, 1)
    conformal, ratio, flipped = U.distortion(plane.vertices, plane.faces, stretched, side)
    assert np.allclose(conformal, 2.0) and np.allclose(ratio, 2.0) and not flipped.any()
    mirrored = np.c_[-x, z]
    conformal, ratio, flipped = U.distortion(plane.vertices, plane.faces, mirrored, side)
    assert np.allclose(conformal, 1.0) and np.allclose(ratio, -1.0) and flipped.all()


def test_carried_jacobians_equal_the_ones_of_the_final_layout():
    # unwrap carries the Jacobians it chose "up" with through the rotation and scale instead of
    # recomputing them from the final layout: both ways agree, and so do the quantiles from one sort
    bumpy = cylinder_section(nu=41, nv=31, bumps=0.02)
    vertices = bumpy.vertices - bumpy.vertices.mean(axis=0)
    boundary, edges = U._check_disk(bumpy)
    raw = U._lscm(vertices, bumpy.faces, boundary, edges)
    geometry = U.face_geometry(vertices, bumpy.faces)
    side = U.drawing_side(geometry[2], geometry[3], bumpy.faces, bumpy.vertex_normals)
    for layout in (raw, raw * [-1.0, 1.0]):          # as LSCM gave it, and mirrored
        uv, carried = U._normalised(layout, bumpy.faces, geometry, side, rotate=True)
        direct = U.face_jacobians(geometry[4], geometry[3], bumpy.faces, uv)
        assert np.abs(carried - direct).max() < 1e-12 * np.abs(direct).max()
        assert np.array_equal(uv, U._normalise(layout, bumpy.faces, geometry, side, rotate=True))
    values, weights = np.random.default_rng(4).normal(size=(2, 500))
    weights = np.abs(weights)
    qs = (0.05, 0.5, 0.95)
    assert U.weighted_quantiles(values, weights, qs) == tuple(U.weighted_quantile(values, weights, q) for q in qs)
    a, b = np.random.default_rng(5).normal(size=(2, 300, 3))
    assert np.array_equal(U.cross3(a, b), np.cross(a, b))      # the same bits as numpy's


@pytest.mark.parametrize("spread", [1, 40_000])
def test_edge_table_equals_numpy_unique_on_small_and_huge_vertex_ids(spread):
    # spread 40 000: vertex ids up to ~4e7, whose pair keys and half-edge index do not fit one
    # 62-bit sort, so edge_table takes its two-sort path; both must give np.unique's table
    from ssk_cli.surface.mesh import edge_table, half_edges

    rng = np.random.default_rng(7)
    faces = rng.choice(1000, size=(1500, 3)) * spread
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    table = edge_table(faces)
    halves = half_edges(faces)
    lo, hi = halves.min(axis=1), halves.max(axis=1)
    keys, inverse, counts = np.unique(lo * (hi.max() + 1) + hi, return_inverse=True, return_counts=True)
    assert np.array_equal(table.half_to_edge, inverse.ravel()) and np.array_equal(table.counts, counts)
    assert np.array_equal(table.edges, np.c_[keys // (hi.max() + 1), keys % (hi.max() + 1)])
    assert np.array_equal(table.by_edge, np.lexsort((np.arange(len(lo)), hi, lo)))


def test_closed_surface_is_refused():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    normals = vertices - vertices.mean(axis=0)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    closed = A.Surface(vertices=vertices, faces=faces, vertex_normals=normals, area=1.0)
    with pytest.raises(GeometryError, match="closed"):
        U.unwrap(closed)


def test_two_pieces_are_refused():
    a, b = vertical_plane(nu=4, nv=4), vertical_plane(nu=4, nv=4, y=1.0)
    both = A.Surface(vertices=np.r_[a.vertices, b.vertices], faces=np.r_[a.faces, b.faces + len(a.vertices)],
                     vertex_normals=np.r_[a.vertex_normals, b.vertex_normals], area=2 * a.area)
    with pytest.raises(GeometryError, match="2 separate pieces"):
        U.unwrap(both)


def test_unknown_method_is_a_usage_error(column):
    with pytest.raises(UsageError, match="lscm"):
        U.unwrap(column, method="magic")


# ---- real meshes ----------------------------------------------------------------------------
def _trimesh_surface(path) -> A.Surface:
    import trimesh

    mesh = trimesh.load(path, process=False, force="mesh")
    normals = np.array(mesh.vertex_normals, dtype=float)
    length = np.linalg.norm(normals, axis=1)
    normals[length < 0.5] = [0.0, 0.0, 1.0]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return A.Surface(vertices=np.asarray(mesh.vertices, float), faces=np.asarray(mesh.faces, np.int64),
                     vertex_normals=normals, area=float(mesh.area))


@pytest.mark.parametrize("name", ["libigl/camelhead.off", "libigl/face.obj", "libigl/lion.off"])
def test_real_meshes_unwrap_without_flips(shared_data, name):
    surface = _trimesh_surface(shared_data / "mesh" / name)
    uv = U.unwrap(surface)
    assert uv.flipped_faces == 0
    assert np.all(uv.face_area_ratio > 0)
    assert 1.0 <= uv.conformal_median < 1.1
    assert uv.validate() is uv


def test_degenerate_capsule_gives_a_clear_error(shared_data):
    surface = _trimesh_surface(shared_data / "mesh" / "trimesh" / "capsule.obj")
    with pytest.raises(GeometryError, match="non-finite"):
        U.unwrap(surface)


def test_uv_carries_the_surfaces_side_and_site_origin_on():
    """A wall in site coordinates oriented by --viewpoint: its Ω keeps how the side was decided
    and the site offset (through the artifact's bytes too), so later stages can report them."""
    import warnings as _warnings

    from ssk_cli import artifacts as A
    from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
    from ssk_cli.surface.load import load_surface_report

    v, f = make_canvas("wave")
    site = np.array([5e5, 5e6, 100.0])
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore")
        surface, _ = load_surface_report("w.ply", to_ply_bytes(v + site, f), viewpoint=tuple(site + [0, -3, 1]))
    uv = A.from_bytes(A.to_bytes(U.unwrap(surface)))
    assert surface.side == uv.side == "viewpoint" and uv.side_agreement == surface.side_agreement == 1.0
    np.testing.assert_array_equal(uv.site_origin, surface.site_origin)
    assert uv.site_origin[0] == 5e5
    plain = U.unwrap(load_surface_report("w.ply", to_ply_bytes(v, f))[0])
    assert plain.side is None and plain.site_origin is None


def plane_disk(radius: float = 1.0, spacing: float = 0.02):
    """A disk of ``radius`` m in the vertical plane y = 0 facing -y, Delaunay-triangulated rings
    ``spacing`` m apart: (vertices (V, 3), faces (F, 3))."""
    from scipy.spatial import Delaunay

    points = [np.zeros((1, 2))]
    for r in np.arange(spacing, radius + 1e-9, spacing):
        a = np.linspace(0, 2 * np.pi, max(6, int(2 * np.pi * r / spacing)), endpoint=False)
        points.append(np.column_stack([r * np.cos(a), r * np.sin(a)]))
    xy = np.vstack(points)
    faces = Delaunay(xy).simplices
    vertices = np.column_stack([xy[:, 0], np.zeros(len(xy)), xy[:, 1] + 1.5])
    normal = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    faces[normal[:, 1] > 0] = faces[normal[:, 1] > 0][:, ::-1]          # wound toward -y
    return vertices, faces


@pytest.mark.parametrize("polygon", [
    [(0.2, -1.5), (1.5, -1.5), (1.5, 0.7), (0.2, 0.7)],                   # a box over the edge
    [(-0.9, -0.2), (0.0, 0.9), (0.6, 0.1), (0.1, -0.3), (0.4, -0.95)],     # a concave pentagon
])
def test_crop_polygon_keeps_the_area_of_the_polygon_within_the_disk(polygon):
    """On a plane disk Ω is the disk itself (centred, upright): the cropped wall's area (3-D and
    Ω) is shapely's area of polygon ∩ disk within the perimeter × a triangle's size."""
    import shapely

    from ssk_cli.surface.load import mesh_to_surface

    spacing = 0.02
    surface = mesh_to_surface(*plane_disk(spacing=spacing), viewpoint=(0.0, -3.0, 1.5))
    uv = U.unwrap(surface)
    cropped = U.crop_uv(uv, polygon)
    disk = shapely.Point(0.0, 0.0).buffer(1.0, quad_segs=512)
    truth = shapely.Polygon(polygon).intersection(disk)
    cut_length = shapely.Polygon(polygon).boundary.intersection(disk).length
    assert abs(cropped.area - truth.area) <= cut_length * spacing
    assert abs(cropped.area - truth.area) < 0.02 * truth.area
    e1 = cropped.uv[cropped.faces[:, 1]] - cropped.uv[cropped.faces[:, 0]]
    e2 = cropped.uv[cropped.faces[:, 2]] - cropped.uv[cropped.faces[:, 0]]
    uv_area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    assert abs(uv_area - cropped.area) < 1e-6 * cropped.area
    kept = np.isin(uv.uv, cropped.uv).all(axis=1).sum()
    assert kept == len(cropped.vertices) and len(cropped.faces) < len(uv.faces)
    assert cropped.flipped_faces == 0 and cropped.side == uv.side
    cropped.validate()


def test_crop_polygon_refuses_a_polygon_off_omega_or_without_area():
    from ssk_cli.errors import GeometryError, UsageError

    uv = U.unwrap(vertical_plane())
    with pytest.raises(GeometryError, match="no face of Ω lies inside"):
        U.crop_uv(uv, [(50, 50), (51, 50), (51, 51)])
    with pytest.raises(UsageError, match="not a simple polygon"):
        U.crop_uv(uv, [(0, 0), (1, 1), (1, 0), (0, 1)])                  # a bow tie
    with pytest.raises(UsageError, match="at least 3"):
        U.crop_uv(uv, [(0, 0), (1, 1)])


def test_unwrap_options_carry_the_method_and_the_polygon_to_the_core():
    """UnwrapOptions: the polygon's text parses to its (u, v) vertices, unwrap(crop_polygon=...)
    is crop_uv of the whole Ω (the same arrays), and bad values are refused naming the option."""
    from ssk_cli.errors import UsageError
    from ssk_cli.surface.options import UnwrapOptions

    options = UnwrapOptions(crop_polygon="-0.3,-0.3; 0.4,-0.3;0.4,0.2 ;-0.3,0.2").check()
    assert options.crop_polygon == ((-0.3, -0.3), (0.4, -0.3), (0.4, 0.2), (-0.3, 0.2))
    assert options.parameters()["crop_polygon"] == [(-0.3, -0.3), (0.4, -0.3), (0.4, 0.2), (-0.3, 0.2)]
    surface = vertical_plane()
    whole = U.unwrap(surface)
    cropped = U.unwrap(surface, options)
    by_hand = U.crop_uv(whole, options.crop_polygon)
    assert np.array_equal(cropped.uv, by_hand.uv) and np.array_equal(cropped.faces, by_hand.faces)
    assert len(cropped.faces) < len(whole.faces)
    assert U.unwrap(surface, method="projection").method == "projection"
    with pytest.raises(UsageError, match="`crop_polygon` expects 2"):
        UnwrapOptions(crop_polygon="0,0;1,0,3;1,1").check()
    with pytest.raises(UsageError, match="at least 3"):
        UnwrapOptions(crop_polygon="0,0;1,1").check()
    with pytest.raises(UsageError, match="finite"):
        UnwrapOptions(crop_polygon=((0, 0), (1, float("nan")), (1, 1))).check()
    with pytest.raises(UsageError, match="`method` must be lscm, projection or arap"):
        UnwrapOptions(method="conformal").check()
