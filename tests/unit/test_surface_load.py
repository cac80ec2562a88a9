"""Loading meshes: formats, cleaning, topology checks, repair and orientation."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest

from ssk_cli.errors import EmptyInputError, GeometryError, InputError, SskWarning
from ssk_cli.surface import mesh as M
from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
from ssk_cli.surface.load import load_surface, mesh_to_surface


def loops(faces):
    return M.boundary_loop_labels(M.edge_table(faces).boundary)[1]


def assert_disk(s):
    assert M.euler_characteristic(len(s.vertices), s.faces) == 1
    assert loops(s.faces) == 1
    assert not np.any(M.edge_table(s.faces).counts > 2)
    np.testing.assert_allclose(np.linalg.norm(s.vertex_normals, axis=1), 1.0, atol=1e-9)
    # face winding and vertex normals agree
    tri = s.vertices[s.faces]
    face_normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    agree = np.einsum("ij,ij->i", face_normal, s.vertex_normals[s.faces].sum(axis=1)) > 0
    assert agree.mean() > 0.99
    assert s.area == pytest.approx(M.face_areas(s.vertices, s.faces).sum())


def grid_mesh(n=6):
    v, f = make_canvas("plane", width=1.0, height=1.0, grid=(n, n))
    return v, f


def torus(n_u=16, n_v=8):
    u, v = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    a, b = 2 * np.pi * u / n_u, 2 * np.pi * v / n_v
    verts = np.column_stack([((2 + np.cos(b)) * np.cos(a)).ravel(), ((2 + np.cos(b)) * np.sin(a)).ravel(),
                             np.sin(b).ravel()])
    i = (u * n_v + v).ravel()
    i1 = (((u + 1) % n_u) * n_v + v).ravel()
    j1 = (u * n_v + (v + 1) % n_v).ravel()
    k = (((u + 1) % n_u) * n_v + (v + 1) % n_v).ravel()
    return verts, np.vstack([np.column_stack([i, i1, j1]), np.column_stack([i1, k, j1])])


# ----------------------------------------------------------------------------------------
# real meshes (Props from ../shared/data/SOURCES.md)
@pytest.mark.parametrize("name, n_vertices, n_faces", [
    ("camelhead.off", 11381, 22704),
    ("face.obj", 25905, 51712),
    ("lion.off", 8356, 16674),
    ("lilium.obj", 3389, 6590),
])
def test_real_disks_load_unchanged(shared_data, name, n_vertices, n_faces):
    path = shared_data / "mesh" / "libigl" / name
    s = load_surface(path.name, path.read_bytes())
    assert s.source == "mesh"
    assert (len(s.vertices), len(s.faces)) == (n_vertices, n_faces)
    assert_disk(s)


def test_closed_mesh_is_refused(shared_data):
    path = shared_data / "mesh" / "libigl" / "3holes.off"
    with pytest.raises(GeometryError, match="closed"):
        load_surface(path.name, path.read_bytes())


@pytest.mark.slow  # over 20 s (pytest --durations, 2 cores): make check leaves it out
@pytest.mark.parametrize("name, holes", [("halftunnel.off", 2), ("beetle.off", 10)])
def test_meshes_with_holes_are_refused_then_filled(shared_data, name, holes):
    path = shared_data / "mesh" / "libigl" / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SskWarning)
        with pytest.raises(GeometryError, match=rf"{holes} hole.*`fill_holes`"):
            load_surface(path.name, path.read_bytes())
        s = load_surface(path.name, path.read_bytes(), fill_holes=True)
    assert_disk(s)


def test_capsule_with_degenerate_poles_becomes_a_clean_disk(shared_data):
    path = shared_data / "mesh" / "trimesh" / "capsule.obj"
    with pytest.warns(SskWarning, match="kept apart"):
        s = load_surface(path.name, path.read_bytes())
    assert_disk(s)
    assert M.face_areas(s.vertices, s.faces).min() > 1e-12       # the 200 zero-area faces are gone
    assert len(s.faces) == 10200 - 200


def test_meshlab_bunny_keeps_its_largest_part(shared_data):
    path = shared_data / "mesh" / "scans" / "bunny000_meshlab.ply"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SskWarning)
        s = load_surface(path.name, path.read_bytes(), fill_holes=True)
    messages = " | ".join(str(w.message) for w in caught)
    assert "kept the largest (79308 faces), dropped 4 faces" in messages
    assert "boundary touched itself" in messages and "filled 2 hole" in messages
    assert_disk(s)
    assert len(s.vertices) > 40000


# ----------------------------------------------------------------------------------------
# synthetic checks with known answers
def test_triangle_soup_is_welded():
    import trimesh

    v, f = grid_mesh(8)
    soup = v[f].reshape(-1, 3)                       # every face with its own three vertices
    stl = trimesh.Trimesh(soup, np.arange(len(soup)).reshape(-1, 3), process=False).export(file_type="stl")
    s = load_surface("wall.stl", stl)
    assert len(s.vertices) == len(v) and len(s.faces) == len(f)
    assert s.area == pytest.approx(1.0)
    assert_disk(s)


def test_second_component_is_dropped_with_a_warning():
    v, f = grid_mesh(6)
    v2, f2 = grid_mesh(3)
    vertices = np.vstack([v, v2 + [5.0, 0, 0]])
    faces = np.vstack([f, f2 + len(v)])
    with pytest.warns(SskWarning, match=f"dropped {len(f2)} faces"):
        s = mesh_to_surface(vertices, faces)
    assert len(s.faces) == len(f) and s.vertices[:, 0].max() <= 0.5


def test_non_manifold_edge_is_counted():
    v, f = grid_mesh(3)
    extra = np.vstack([v, [[0.0, 0.5, 0.5]]])
    edge = f[0, 1:]                            # an interior edge (two faces already)
    faces = np.vstack([f, [[edge[0], edge[1], len(v)]]])
    with pytest.raises(GeometryError, match="1 non-manifold edge"):
        mesh_to_surface(extra, faces)


def test_handle_with_one_boundary_is_not_a_disk():
    v, f = torus()
    with pytest.raises(GeometryError, match="closed"):
        mesh_to_surface(v, f)
    with pytest.raises(GeometryError, match="Euler characteristic -1"):
        mesh_to_surface(v, f[1:])             # one face cut out: one loop, still a handle


def test_fill_holes_closes_an_inner_hole_with_the_right_area():
    v, f = grid_mesh(9)                        # 8 x 8 cells of 1/8 m
    centre = v[f].mean(axis=1)
    hole = (np.abs(centre[:, 0]) < 0.25) & (np.abs(centre[:, 2] - 0.5) < 0.25)
    with pytest.raises(GeometryError, match="1 hole"):
        mesh_to_surface(v, f[~hole])
    with pytest.warns(SskWarning, match="filled 1 hole"):
        s = mesh_to_surface(v, f[~hole], fill_holes=True)
    assert_disk(s)
    assert s.area == pytest.approx(1.0)        # a flat square hole is filled exactly
    assert np.all(s.vertex_normals[:, 1] < -0.999)


def test_crop_keeps_the_faces_inside():
    v, f = make_canvas("column")
    s = mesh_to_surface(v, f, crop=(-0.5, 0.5, -1, 1, 0.5, 1.5))
    assert s.vertices[:, 0].min() >= -0.5 and s.vertices[:, 0].max() <= 0.5
    assert s.vertices[:, 2].min() >= 0.5 and s.vertices[:, 2].max() <= 1.5
    assert_disk(s)
    with pytest.raises(GeometryError, match="no face"):
        mesh_to_surface(v, f, crop=(5, 6, 5, 6, 5, 6))


def test_a_mesh_wound_away_from_the_viewpoint_is_refused_and_flip_normals_turns_it():
    """ssk's walls are wound toward the robot at -y (their winding normals have y < 0): seen
    from +y every face faces away, which is a scan of the far side or a reversed winding."""
    v, f = make_canvas("wave")
    assert np.all(M.face_cross(v, f)[:, 1] < 0)               # the truth: every face faces -y
    with pytest.raises(GeometryError, match="face away from `viewpoint` 0,3,1.*`flip_normals`"):
        mesh_to_surface(v, f, viewpoint=(0, 3, 1))            # the robot behind the wall
    with pytest.raises(GeometryError, match="face away"):
        mesh_to_surface(v, f[:, ::-1], viewpoint=(0, -3, 1))  # the same wall, faces reversed
    s = mesh_to_surface(v, f, viewpoint=(0, 3, 1), flip_normals=True)
    assert np.all(s.vertex_normals[:, 1] >= -1e-12)
    np.testing.assert_array_equal(s.faces, f[:, ::-1])
    assert_disk(s)
    np.testing.assert_array_equal(mesh_to_surface(v, f, viewpoint=(0, -3, 1)).faces, f)
    np.testing.assert_array_equal(mesh_to_surface(v, f[:, ::-1], viewpoint=(0, -3, 1), flip_normals=True).faces, f)


def test_a_mixed_winding_is_oriented_toward_the_viewpoint_not_refused():
    """A file wound both ways says nothing about its side: the cleaning re-winds it and the
    viewpoint picks the side."""
    v, f = make_canvas("wave")
    mixed = f.copy()
    mixed[::2] = mixed[::2, ::-1]
    for view, sign in (((0, 3, 1), 1.0), ((0, -3, 1), -1.0)):
        s = mesh_to_surface(v, mixed, viewpoint=view)
        assert np.all(sign * s.vertex_normals[:, 1] >= -1e-12)
        assert_disk(s)


def test_inconsistent_winding_is_repaired():
    v, f = grid_mesh(6)
    bad = f.copy()
    bad[::3] = bad[::3, ::-1]
    s = mesh_to_surface(v, bad)
    assert_disk(s)
    assert np.abs(s.vertex_normals[:, 1]).min() > 0.999


def test_formats_agree():
    v, f = make_canvas("curved", grid=(20, 5))
    import trimesh

    mesh = trimesh.Trimesh(v, f, process=False)
    exported = {ext: mesh.export(file_type=ext) for ext in ("obj", "off", "glb", "stl")}
    results = [load_surface(f"w.{ext}", data if isinstance(data, bytes) else data.encode())
               for ext, data in exported.items()]
    results.append(load_surface("w.ply", to_ply_bytes(v, f)))
    for s in results:
        assert len(s.vertices) == len(v) and len(s.faces) == len(f)
        assert s.area == pytest.approx(results[-1].area, rel=1e-6)


def test_cloud_formats_agree():
    p, _ = make_canvas("plane", width=1.0, height=1.0, grid=(30, 30))
    p = p + np.random.default_rng(0).normal(0, 1e-3, p.shape) * [1, 0, 1]
    buf = io.BytesIO()
    np.save(buf, p)
    text = "# x y z r g b\n" + "\n".join(f"{a!r} {b!r} {c!r} 1 2 3" for a, b, c in p.tolist())
    areas = []
    for name, data in [("c.npy", buf.getvalue()), ("c.xyz", text.encode()), ("c.ply", to_ply_bytes(p))]:
        s = load_surface(name, data, viewpoint=(0, -2, 0.5))
        assert s.source == "cloud"
        areas.append(s.area)
    assert areas[0] == pytest.approx(areas[1]) and areas[0] == pytest.approx(areas[2])


def test_ply_viewpoint_comment_is_the_default_viewpoint():
    p, _ = make_canvas("plane", width=1.0, height=1.0, grid=(20, 20))
    p = p + np.random.default_rng(1).normal(0, 1e-3, p.shape) * [1, 0, 1]
    behind = load_surface("c.ply", to_ply_bytes(p, comments=("ssk_viewpoint 0 2.5 0.5",)))
    assert np.all(behind.vertex_normals[:, 1] > 0.99)
    front = load_surface("c.ply", to_ply_bytes(p, comments=("ssk_viewpoint 0 -2.5 0.5",)))
    assert np.all(front.vertex_normals[:, 1] < -0.99)


@pytest.mark.parametrize("name, data, error, fragment", [
    ("junk.ply", b"this is not a ply file at all", InputError, "not a PLY"),
    ("junk.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2", InputError, "truncated"),
    ("junk.obj", b"\x00\x01\x02garbage", EmptyInputError, "no triangles"),
    ("empty.off", b"", EmptyInputError, "empty"),
    ("wall.dwg", b"whatever", InputError, "unknown file type"),
    ("c.xyz", b"1 2 3\n4 5\n", InputError, "fewer than 3"),
    ("c.xyz", b"1 2 3\n4 five 6\n", InputError, "numbers"),
    ("c.xyz", b"1 2 3\nnan 5 6\n7 8 9\n", InputError, "NaN"),
    ("c.npy", b"\x93NUMPY garbage", InputError, "npy"),
])
def test_bad_files_raise_clear_errors(name, data, error, fragment):
    with pytest.raises(error, match=fragment):
        load_surface(name, data)


def test_npy_of_the_wrong_shape():
    buf = io.BytesIO()
    np.save(buf, np.zeros((10, 2)))
    with pytest.raises(InputError, match=r"\(N, 3\)"):
        load_surface("c.npy", buf.getvalue())
