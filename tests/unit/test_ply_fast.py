"""The fast binary-PLY path against trimesh, the reader it stands in for."""

from __future__ import annotations

import io

import numpy as np
import pytest

from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
from ssk_cli.surface.ply import read_simple_ply


def _trimesh(data: bytes):
    import trimesh

    loaded = trimesh.load(io.BytesIO(data), file_type="ply", process=False, maintain_order=True)
    faces = np.asarray(loaded.faces, dtype=np.int64) if hasattr(loaded, "faces") else None
    return np.asarray(loaded.vertices, dtype=float), faces


def _ply(vertices, faces, order="<", vertex_type="f8", extra=False):
    """A binary PLY written by hand (not by the code under test): optional colour columns."""
    fmt = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    fields = [("x", order + vertex_type), ("y", order + vertex_type), ("z", order + vertex_type)]
    names = {"f8": "double", "f4": "float"}
    header = [f"format {fmt} 1.0", f"element vertex {len(vertices)}"]
    header += [f"property {names[vertex_type]} {c}" for c in "xyz"]
    if extra:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
        header += ["property uchar red", "property uchar green", "property uchar blue"]
    table = np.zeros(len(vertices), dtype=fields)
    for k, c in enumerate("xyz"):
        table[c] = vertices[:, k]
    body = table.tobytes()
    if faces is not None:
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
        rows = np.zeros(len(faces), dtype=[("n", "u1"), ("i", order + "i4", (3,))])
        rows["n"], rows["i"] = 3, faces
        body += rows.tobytes()
    return ("ply\n" + "\n".join(header) + "\nend_header\n").encode() + body


@pytest.mark.parametrize("order,vertex_type,extra", [("<", "f8", False), (">", "f4", True), ("<", "f4", True)])
def test_fast_path_reads_what_trimesh_reads(order, vertex_type, extra):
    vertices, faces = make_canvas("wave", grid=(30, 20))
    data = _ply(vertices, faces, order, vertex_type, extra)
    got_v, got_f = read_simple_ply(data)
    want_v, want_f = _trimesh(data)
    assert np.array_equal(got_v, want_v) and np.array_equal(got_f, want_f)
    cloud = _ply(vertices, None, order, vertex_type, extra)
    got_v, got_f = read_simple_ply(cloud)
    assert got_f is None and np.array_equal(got_v, _trimesh(cloud)[0])


def test_ssk_canvas_files_take_the_fast_path():
    vertices, faces = make_canvas("column", grid=(40, 30))
    got_v, got_f = read_simple_ply(to_ply_bytes(vertices, faces))
    assert np.array_equal(got_v, vertices) and np.array_equal(got_f, faces)


def test_anything_else_is_left_to_trimesh():
    vertices, faces = make_canvas("plane", grid=(5, 4))
    binary = _ply(vertices, faces)
    ascii_ply = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"
    first_face = len(binary) - 13 * len(faces)
    quads = binary[:first_face] + b"\x04" + binary[first_face + 1:]
    assert read_simple_ply(ascii_ply) is None
    assert read_simple_ply(binary + b"\x00") is None                  # trailing bytes
    assert read_simple_ply(binary[:-1]) is None                       # short
    assert read_simple_ply(quads) is None                             # a polygon that is not a triangle
    extra_element = binary.replace(b"end_header", b"element edge 0\nproperty int vertex1\nend_header")
    assert read_simple_ply(extra_element) is None


def test_meshlab_scan_reads_as_trimesh_reads_it(shared_data):
    """MeshLab's export of a Stanford range scan: normals, flags on vertices and faces."""
    data = (shared_data / "mesh" / "scans" / "bunny000_meshlab.ply").read_bytes()
    got = read_simple_ply(data)
    assert got is not None
    want = _trimesh(data)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
