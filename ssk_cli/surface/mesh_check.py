"""Checks of mesh files against what their headers declare, before a parser allocates
anything: a truncated body, a header claiming more (or fewer) elements than the file holds,
and face indices that point nowhere are refused with one clear line.

Counts the files declare: PLY ``element NAME COUNT`` lines, OFF's ``V F E`` line; OBJ faces
count vertices from 1 (negative: from the end), so an index 0 marks a 0-based file.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError

_PLY_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
              "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}
_HEADER_LIMIT = 1 << 20
_ROW_RE = re.compile(rb"^[ \t\r\f\v]*[^\s]", re.M)


def check_mesh_file(name: str, data: bytes, kind: str) -> dict[str, int]:
    """Refuse a PLY, OFF or OBJ whose body does not match its declared counts; return the
    declared counts ({"vertex": V, "face": F, ...}, empty for other kinds)."""
    if kind == "ply":
        return _check_ply(name, data)
    if kind == "off":
        return _check_off(name, data)
    if kind == "obj":
        return _check_obj(name, data)
    return {}


def _ply_header(name: str, data: bytes) -> tuple[str, list[tuple[str, int, list]], int]:
    """(format, [(element, count, [property sizes; None for a list: (count size, item size)])],
    offset of the body)."""
    match = re.search(rb"end_header[ \t]*\r?\n", data[:_HEADER_LIMIT])
    if match is None:
        raise InputError(f"{name}: the PLY header has no 'end_header' line; the file is truncated or not a PLY")
    fmt, elements = "", []
    for raw in data[:match.start()].decode("ascii", "replace").splitlines()[1:]:
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            if not words[2].isdigit():
                raise InputError(f"{name}: the PLY element '{words[1][:20]}' has a count that is not a "
                                 f"whole number")
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            if len(words) >= 5 and words[1] == "list":
                elements[-1][2].append((_PLY_SIZES.get(words[2], 1), _PLY_SIZES.get(words[3], 1)))
            elif len(words) >= 3:
                elements[-1][2].append(_PLY_SIZES.get(words[1], 1))
    return fmt, elements, match.end()


def _check_ply(name: str, data: bytes) -> dict[str, int]:
    fmt, elements, start = _ply_header(name, data)
    counts = {el: n for el, n, _ in elements}
    body = data[start:]
    if fmt == "ascii":
        rows = sum(1 for _ in _ROW_RE.finditer(body))  # non-blank lines, without a list of them
        declared = sum(n for _, n, _ in elements)
        if rows != declared:
            detail = ", ".join(f"{n:,} {el}" for el, n, _ in elements)
            raise InputError(f"{name}: the PLY header declares {declared:,} rows ({detail}) but the file holds "
                             f"{rows:,}: it is truncated or its header is wrong; re-export it")
        return counts
    least = 0
    for el, n, props in elements:
        row = sum(p[0] if isinstance(p, tuple) else p for p in props)  # a list holds at least its count
        least += n * row
        if least > len(body):
            raise InputError(f"{name}: the PLY header declares {n:,} {el} elements, more than its "
                             f"{len(body):,} bytes can hold: it is truncated or its header is wrong; re-export it")
    return counts


def _off_lines(data: bytes) -> list[bytes]:
    lines = (ln.split(b"#", 1)[0].strip() for ln in data.splitlines())
    return [ln for ln in lines if ln]


def _check_off(name: str, data: bytes) -> dict[str, int]:
    lines = _off_lines(data)
    if not lines or not lines[0].split()[0].endswith(b"OFF"):
        raise InputError(f"{name} does not start with 'OFF'; check the file")
    head = lines[0].split()[1:]
    rest = lines[1:]
    if not head:
        head, rest = (rest[0].split() if rest else []), rest[1:]
    if len(head) < 2 or not all(h.isdigit() for h in head[:3]):
        raise InputError(f"{name}: the OFF counts line must be 'VERTICES FACES EDGES'")
    n_v, n_f = int(head[0]), int(head[1])
    if len(rest) != n_v + n_f:
        raise InputError(f"{name}: the OFF header declares {n_v:,} vertices and {n_f:,} faces ({n_v + n_f:,} "
                         f"rows) but the file holds {len(rest):,}: it is truncated or its header is wrong")
    for row in rest[n_v:]:
        words = row.split()
        try:
            k = int(words[0])
            idx = [int(w) for w in words[1:1 + k]]
        except ValueError:
            raise InputError(f"{name}: an OFF face row is not 'N i1 ... iN' whole numbers") from None
        if len(idx) != k or any(i < 0 or i >= n_v for i in idx):
            raise InputError(f"{name}: an OFF face refers to a vertex outside 0..{n_v - 1}; the file is damaged")
    return {"vertex": n_v, "face": n_f}


def _check_obj(name: str, data: bytes) -> dict[str, int]:
    n_v, highest = 0, 0
    for line in data.splitlines():
        line = line.strip()
        if line.startswith((b"v ", b"v\t")):
            n_v += 1
        elif line.startswith((b"f ", b"f\t")):
            try:
                idx = np.array([int(w.split(b"/")[0]) for w in line.split()[1:]], dtype=np.int64)
            except (ValueError, OverflowError):
                raise InputError(f"{name}: an OBJ face line is not vertex numbers ('f 1 2 3')") from None
            if idx.size == 0:
                continue
            if (idx == 0).any():
                raise InputError(f"{name}: an OBJ face refers to vertex 0, but OBJ counts vertices from 1; the "
                                 f"file is 0-based: add 1 to its face indices (or re-export it)")
            if (n_v + idx[idx < 0] + 1 < 1).any():  # negative: counted back from the vertices so far
                raise InputError(f"{name}: an OBJ face counts back past the first vertex; the file is damaged")
            highest = max(highest, int(idx.max()))
    if highest > n_v:
        raise InputError(f"{name}: an OBJ face refers to vertex {highest:,}, but the file has {n_v:,}; it is "
                         f"truncated or damaged")
    return {"vertex": n_v}
