"""Generators of the hostile inputs (small files that ask for a lot), shared by the tests and
by ``python -m tests.hostile.measure``, which measures each command's peak memory."""

from __future__ import annotations

from pathlib import Path

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def huge_width_svg() -> bytes:
    """142 bytes: a two-point path on a page declared 100 km wide."""
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="1e8mm" height="1e8mm" viewBox="0 0 10 10">'
            '<path d="M1 1 L9 9" stroke="#000"/></svg>').encode()


def use_fanout_svg(levels: int = 6, fan: int = 10) -> bytes:
    """A few KB: each level draws the previous one ``fan`` times (fan**levels copies)."""
    parts = [f'<svg {NS} width="100mm" height="100mm" viewBox="0 0 100 100"><defs>',
             '<path id="u0" d="M 0 0 C 1 2 3 4 5 5 S 8 9 9 9 Q 3 3 1 8 Z" stroke="#000" fill="none"/>']
    for level in range(1, levels + 1):
        uses = "".join(f'<use xlink:href="#u{level - 1}" x="{k * 0.01:g}"/>' for k in range(fan))
        parts.append(f'<g id="u{level}">{uses}</g>')
    parts.append(f'</defs><use xlink:href="#u{levels}"/></svg>')
    return "".join(parts).encode()


def css_rules_svg(n: int = 5500) -> bytes:
    """About 330 KB: ``n`` class rules and ``n`` paths each matched by one of them."""
    rules = "".join(f".c{k}{{stroke:#{k % 256:02x}0000}}" for k in range(n))
    paths = "".join(f'<path class="c{k}" d="M {k % 97} 1 L {k % 89} 9"/>' for k in range(n))
    return (f'<svg {NS} width="100mm" height="100mm" viewBox="0 0 100 100"><style>{rules}</style>'
            f'{paths}</svg>').encode()


def big_header_ply(count: int = 1 << 40) -> bytes:
    """A PLY header claiming ``count`` vertices, followed by three vertices and one face."""
    return (f"ply\nformat ascii 1.0\nelement vertex {count}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
            f"0 0 0\n1 0 0\n0 0 1\n3 0 1 2\n").encode()


def truncated_ply(keep_faces: int = 300) -> bytes:
    """The golden wall as ASCII PLY, cut after ``keep_faces`` face lines."""
    import trimesh

    mesh = trimesh.load(GOLDEN / "wall.ply", process=False)
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(mesh.vertices)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(mesh.faces)}\nproperty list uchar int vertex_indices\n"
            f"end_header\n")
    verts = "".join(f"{x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in mesh.vertices)
    faces = "".join(f"3 {a} {b} {c}\n" for a, b, c in mesh.faces[:keep_faces])
    return (head + verts + faces).encode()


def obj_zero_based() -> bytes:
    """A square of two triangles whose faces count vertices from 0 (OBJ counts from 1)."""
    return b"v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nf 0 1 2\nf 0 2 3\n"


#: (name, argv with {d} = folder holding the inputs written by :func:`write_inputs`, the
#: fragment its one-line error must hold)
WORST = [
    ("map 1e8mm svg", ["map", "{g}/wall.ply", "{d}/huge_width.svg", "-o", "{d}/o.h5"], "beyond"),
    ("info 80Mx4x2", ["info", "{d}/huge_shape.h5"], "declares more than"),
    ("strokes <use> fan-out", ["strokes", "{d}/fanout.svg", "-o", "{d}/o.h5"], "<use>"),
    ("strokes css 330KB", ["strokes", "{d}/css.svg", "-o", "{d}/o.h5"], None),
    ("surface --smooth-radius 100", ["surface", "{d}/cloud.ply", "--smooth-radius", "100", "-o", "{d}/o.h5"],
     "--smooth-radius"),
    ("place --chord-tol 1e-20", ["place", "{g}/points.h5", "{g}/uv.h5", "--chord-tol", "1e-20", "-o", "{d}/o.h5"],
     "--max-points"),
    ("sample --max-spacing 1e-7", ["sample", "{g}/strokes.h5", "--max-spacing", "1e-7", "-o", "{d}/o.h5"],
     "--max-points"),
    ("canvas --points 1e9", ["canvas", "plane", "--points", "1000000000", "-o", "{d}/o.ply"], "--points"),
    ("cover --candidates 1e8", ["cover", "{g}/poses.h5", "--reach", "{g}/reach.h5", "--candidates", "100000000",
                                "--no-ik", "-o", "{d}/o.h5"], "--candidates"),
    ("surface 2^40 PLY header", ["surface", "{d}/big_header.ply", "-o", "{d}/o.h5"], "vertex"),
]


def write_inputs(folder: Path) -> None:
    """Write every input :data:`WORST` names into ``folder``."""
    import shutil

    import h5py

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "huge_width.svg").write_bytes(huge_width_svg())
    (folder / "fanout.svg").write_bytes(use_fanout_svg())
    (folder / "css.svg").write_bytes(css_rules_svg())
    (folder / "big_header.ply").write_bytes(big_header_ply())
    shutil.copy(GOLDEN / "strokes.h5", folder / "huge_shape.h5")
    with h5py.File(folder / "huge_shape.h5", "r+") as h5:
        for name in ("segments", "segment_stroke", "segment_pressure"):
            del h5[name]
        h5.create_dataset("segments", shape=(80_000_000, 4, 2), dtype="f8", chunks=(4096, 4, 2), compression="gzip")
        h5.create_dataset("segment_stroke", shape=(80_000_000,), dtype="i8", chunks=(65536,), compression="gzip")
        h5.create_dataset("segment_pressure", shape=(80_000_000, 2), dtype="f8", chunks=(4096, 2),
                          compression="gzip")
    from ssk_cli.surface.canvas import make_canvas, to_ply_bytes

    cloud = make_canvas("plane", width=1.0, height=1.0, depth=None, grid=None, bumps=0.0, points=20000,
                        noise=0.001, seed=0)
    (folder / "cloud.ply").write_bytes(to_ply_bytes(cloud))
