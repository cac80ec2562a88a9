"""A fast path for the commonest PLY: binary, vertices with scalar properties (x, y, z among
them) and optionally triangles, nothing else — what scanners, MeshLab and ``ssk canvas``
write. It reads the body with one :func:`numpy.frombuffer` per element and spares the
import of trimesh (a quarter of a second, as long as reading a 174k-vertex mesh); any other
file (ASCII, polygons, extra elements, trailing bytes) is left to trimesh.
"""

from __future__ import annotations

import re

import numpy as np

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_END = re.compile(rb"end_header[ \t]*\r?\n")
_FACE_LISTS = ("vertex_indices", "vertex_index")


def _header(data: bytes):
    """(byte order '<' or '>', [(element, count, [(property, type) or (property, (count type,
    item type))])], body offset), or None when the file is not binary PLY."""
    match = _END.search(data[: 1 << 20])
    if match is None:
        return None
    order, elements = None, []
    for line in data[:match.start()].decode("ascii", "replace").splitlines()[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(words[1] if len(words) > 1 else "")
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements and len(words) == 5 and words[1] == "list":
            elements[-1][2].append((words[4], (words[2], words[3])))
        elif words[0] == "property" and elements and len(words) == 3:
            elements[-1][2].append((words[2], words[1]))
        else:
            return None
    return (order, elements, match.end()) if order else None


def _face_type(props, order: str) -> np.dtype | None:
    """The record of a face whose one list (``vertex_indices``) holds 3 indices, beside any
    scalar properties (MeshLab's ``flags``), or None for any other layout."""
    lists = [p for p in props if isinstance(p[1], tuple)]
    if len(lists) != 1 or lists[0][0] not in _FACE_LISTS:
        return None
    fields = []
    for name, kind in props:
        if isinstance(kind, tuple):
            count_t, item_t = kind
            if count_t not in _TYPES or item_t not in _TYPES or _TYPES[item_t][0] not in "iu":
                return None
            fields += [("_n", order + _TYPES[count_t]), ("_i", order + _TYPES[item_t], (3,))]
        elif kind in _TYPES:
            fields.append(("p_" + name, order + _TYPES[kind]))
        else:
            return None
    try:
        return np.dtype(fields)
    except (TypeError, ValueError):                 # the same property twice
        return None


def read_simple_ply(data: bytes) -> tuple[np.ndarray, np.ndarray | None] | None:
    """(vertices (V, 3) float64, faces (F, 3) int64 or None) of a simple binary PLY, or None
    when the file is anything else (then trimesh reads it)."""
    parsed = _header(data)
    if parsed is None:
        return None
    order, elements, offset = parsed
    names = [e[0] for e in elements]
    if names not in (["vertex"], ["vertex", "face"]):
        return None
    _, n_vertices, props = elements[0]
    if any(isinstance(t, tuple) or t not in _TYPES for _, t in props) or \
            not {"x", "y", "z"} <= {p for p, _ in props}:
        return None
    vertex_type = np.dtype([(p, order + _TYPES[t]) for p, t in props])
    faces_type = None
    if len(elements) == 2:
        _, n_faces, face_props = elements[1]
        faces_type = _face_type(face_props, order)
        if faces_type is None:
            return None
    end = offset + n_vertices * vertex_type.itemsize
    if len(data) != end + (n_faces * faces_type.itemsize if faces_type is not None else 0):
        return None                                 # polygons, trailing bytes or a short file
    table = np.frombuffer(data, dtype=vertex_type, count=n_vertices, offset=offset)
    vertices = np.column_stack([table[c].astype(np.float64) for c in "xyz"]) if n_vertices else np.zeros((0, 3))
    if faces_type is None:
        return vertices, None
    if n_faces == 0:
        return vertices, None                       # a PLY with vertices only is a cloud
    rows = np.frombuffer(data, dtype=faces_type, count=n_faces, offset=end)
    if not np.all(rows["_n"] == 3):
        return None
    faces = rows["_i"].astype(np.int64).reshape(-1, 3)
    if len(faces) and (faces.min() < 0 or faces.max() >= n_vertices):
        return None                                 # trimesh's message for damaged indices
    return vertices, faces
