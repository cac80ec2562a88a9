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


# ---- issue 27: ordinary input that crashed or gave garbage -------------------------------
def tap_pen_json() -> bytes:
    """A pen recording with a tap (a one-point stroke, documented as supported) and a line."""
    import json

    return json.dumps({"units": "mm", "strokes": [[[10, 10, 0.5, 0.0]],
                                                  [[20, 20, 0.5, 0.0], [40, 30, 0.5, 0.1], [60, 20, 0.5, 0.2]]]}).encode()


def long_integer_pen_json(digits: int = 400) -> bytes:
    """A pen recording whose first x is an integer of ``digits`` digits."""
    return ('{"units": "mm", "strokes": [[[' + "1" * digits + ', 10, 0.5, 0], [20, 20, 0.5, 0.1]]]}').encode()


_URDF = ('<robot name="NAME"><link name="base"/><link name="l1"/><link name="pen_tip"/>'
         '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="AXIS"/>'
         '<limit lower="LOW" upper="1" effort="1" velocity="1"/></joint>'
         '<joint name="j2" type="fixed"><parent link="l1"/>CHILD</joint></robot>')


def malformed_urdfs() -> dict[str, bytes]:
    """name -> URDF bytes, each broken one way (the one-line error must name it)."""
    def make(name="r", axis="0 0 1", low="-1", child='<child link="pen_tip"/>'):
        return _URDF.replace("NAME", name).replace("AXIS", axis).replace("LOW", low).replace("CHILD", child)

    return {"axis": make(axis="0 0 x").encode(), "limit": make(low="abc").encode(),
            "child": make(child="").encode(), "latin1": make(name="r\xe9").encode("latin-1"),
            "origin": make().replace('<axis xyz="0 0 1"/>', '<origin xyz="0 0"/><axis xyz="0 0 1"/>').encode()}


def mathtext_layers_svg() -> bytes:
    """Two layers whose names matplotlib would parse as (broken) mathtext."""
    return (b'<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
            b'width="100mm" height="100mm" viewBox="0 0 100 100">'
            b'<g id="$\\frac{a}{" inkscape:label="$\\x^{$" inkscape:groupmode="layer">'
            b'<path d="M10 10 L 90 90" stroke="#f00"/></g>'
            b'<g id="b$_$"><path d="M10 90 L 90 10" stroke="#00f"/></g></svg>')


def one_triangle_ply() -> bytes:
    """A wall of one right triangle (its Ω's bounding-box centre lies on the hypotenuse)."""
    return (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 0 1\n3 0 1 2\n")


def many_layers_svg(n: int = 30000) -> bytes:
    """``n`` layers of one short line each (a page of one trace per layer never loads)."""
    paths = "".join(f'<g id="L{k}"><path d="M {k % 100} 1 L {k % 100} 9" stroke="#{k % 256:02x}{(k // 256) % 256:02x}00"/></g>'
                    for k in range(n))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 10">{paths}'
            f'</svg>').encode()


def kilometre_wall_ply(size: float = 1000.0, cells: int = 20) -> bytes:
    """A flat wall ``size`` metres square in the plane y = 0, (cells x cells) squares."""
    import numpy as np

    n = cells + 1
    xs, zs = np.linspace(-size / 2, size / 2, n), np.linspace(0, size, n)
    verts = [(x, 0.0, z) for z in zs for x in xs]
    faces = [(r * n + c, r * n + c + 1, (r + 1) * n + c + 1) for r in range(cells) for c in range(cells)]
    faces += [(r * n + c, (r + 1) * n + c + 1, (r + 1) * n + c) for r in range(cells) for c in range(cells)]
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(verts)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    return (head + "".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in verts)
            + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)).encode()


#: issue 27's ordinary inputs: (name, argv as in :data:`WORST` plus {t} = the tap plan's folder,
#: the fragment the one-line error must hold, or None: exit 0 expected)
ORDINARY = [
    ("strokes 400-digit pen JSON", ["strokes", "{d}/long.json", "-o", "{d}/o.h5"], "finite number"),
    ("place --fit on one triangle", ["place", "{g}/points.h5", "{d}/tri.uv.h5", "--fit", "--margin", "0",
                                     "-o", "{d}/o.h5"], "--center"),
    ("place --max-points 1", ["place", "{g}/points.h5", "{g}/uv.h5", "--max-points", "1", "-o", "{d}/o.h5"],
     "--max-points"),
    ("canvas --bumps 1e308", ["canvas", "wave", "--bumps", "1e308", "-o", "{d}/o.ply"], "--bumps"),
    ("canvas --noise 1e308", ["canvas", "plane", "--points", "2000", "--noise", "1e308", "-o", "{d}/o.ply"],
     "--noise"),
    ("pattern --size 1e308,1e308", ["pattern", "grid", "--size", "1e308,1e308", "-o", "{d}/o.svg"], "size"),
    ("simulate --sensor-pose 1e300", ["simulate", "{g}/plan.h5", "--sensor-pose", "1e300,0,1,0,0,0",
                                      "--base-error", "0.01,1", "-o", "{d}/o.h5"], "--sensor-pose"),
    ("simulate --base-error 1e308", ["simulate", "{g}/plan.h5", "--base-error", "1e308,1e308", "-o", "{d}/o.h5"],
     "--base-error"),
    ("render mathtext layer names", ["render", "{d}/math.strokes.h5", "-o", "{d}/o.png"], None),
    # found by test_option_props
    ("sample --max-spacing 5e-324", ["sample", "{g}/strokes.h5", "--max-spacing", "5e-324", "-o", "{d}/o.h5"],
     "--max-spacing"),
    ("surface --smooth-radius 1e308", ["surface", "{g}/wall.ply", "--smooth-radius", "1e308", "-o", "{d}/o.h5"],
     "--smooth-radius"),
] + [(f"reach URDF {name}", ["reach", "--robot", f"{{d}}/{name}.urdf", "--no-cache", "--resolution", "0.2",
                             "-o", "{d}/o.h5"], "urdf") for name in ("axis", "limit", "child", "latin1", "origin")]


def write_ordinary(folder: Path, ssk) -> None:
    """Write every input :data:`ORDINARY` names into ``folder`` (``ssk`` runs the stages that
    make the derived artifacts)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "long.json").write_bytes(long_integer_pen_json())
    (folder / "tri.ply").write_bytes(one_triangle_ply())
    (folder / "math.svg").write_bytes(mathtext_layers_svg())
    for name, data in malformed_urdfs().items():
        (folder / f"{name}.urdf").write_bytes(data)
    for argv in (["surface", folder / "tri.ply", "-o", folder / "tri.s.h5"],
                 ["unwrap", folder / "tri.s.h5", "-o", folder / "tri.uv.h5"],
                 ["strokes", folder / "math.svg", "-o", folder / "math.strokes.h5"]):
        proc = ssk(*argv)
        assert proc.returncode == 0, proc.stderr.decode()
