"""Big registered scans (issue 23): `ssk surface` of facade clouds up to 10 M points, and the
scanner formats' readers.

``cloud_big``: a 30 x 8 m facade (0.3 m bow, 5 cm pilasters, 15 cm window recesses, 1 mm
noise) in UTM-like site coordinates, written as binary PLY (float64) of 1 M, 3 M and 10 M
points; ``ssk surface facade.ply --viewpoint ... -o surface.h5`` with its defaults (a cloud
over ``CLOUD_MESH_POINTS`` is thinned, streamed, to cubes leaving about that many points, then
meshed as any cloud) is timed each in its own process through ``benchmarks/measure.py``'s
launcher: wall clock, CPU of the process and its threads, peak resident memory. The 10 M
case runs ``repeats`` times (median and max), the growth rows once.

``scan_formats``: reading 1 M points (three stations) written by each format's own library —
pye57, laspy (LAS, and LAZ through lazrs), pypcd4, and a binary PLY — with ssk's reader
(``surface.load.read_scan_file``), in this process, median of 3.

    python benchmarks/run.py --only cloud_big scan_formats
"""

from __future__ import annotations

import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.measure import run_measured

GOAL_SECONDS = 30.0
GOAL_MIB = 4096.0
SITE = np.array([500_000.0, 5_000_000.0, 100.0])
ROBOT = "500015,4999990,104"


def facade_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) site coordinates of the facade scan."""
    rng = np.random.default_rng(seed)
    x, z = rng.uniform(0, 30, n), rng.uniform(0, 8, n)
    bay = np.mod(x, 5.0)
    y = 0.05 * (bay < 0.6) - 0.15 * ((bay > 1.5) & (bay < 3.5) & (np.mod(z, 4) > 1) & (np.mod(z, 4) < 3))
    y = y - 0.3 * np.sin(x / 30 * np.pi) + rng.normal(0, 0.001, n)
    return np.column_stack([x, y, z]) + SITE


def ply_bytes(points: np.ndarray) -> bytes:
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(points)}\nproperty double x\n"
            f"property double y\nproperty double z\nend_header\n").encode()
    return head + np.asarray(points, "<f8").tobytes()


def _spread(values, unit: str) -> str:
    values = np.asarray(values, float)
    return f"median {np.median(values):.1f}{unit}, max {values.max():.1f}"


def bench_cloud_big(table, repeats: int = 3) -> None:
    """The section of benchmarks/run.py."""
    from ssk_cli import artifacts as A

    rows = table.section("`ssk surface` of big facade scans (issue 23: 10 M points under 30 s and 4 GB)")
    ssk = str(Path(sys.executable).with_name("ssk"))
    with tempfile.TemporaryDirectory(prefix="ssk-bench-big-") as tmp:
        for n, times in ((1_000_000, 1), (3_000_000, 1), (10_000_000, repeats)):
            scan, out = Path(tmp, f"facade{n}.ply"), Path(tmp, "surface.h5")
            scan.write_bytes(ply_bytes(facade_points(n)))
            runs = np.array([run_measured([ssk, "surface", str(scan), "--viewpoint", ROBOT, "-o", str(out)])
                             for _ in range(times)])
            scan.unlink()
            surface = A.read_artifact(str(out), (A.Surface,))
            wall, cpu, memory = runs.T
            goal = ""
            if n == 10_000_000:
                met = np.max(wall) <= GOAL_SECONDS and np.max(memory) <= GOAL_MIB
                goal = f"goal ≤ {GOAL_SECONDS:g} s, ≤ 4 GB ({'met' if met else 'NOT met'})"
            rows.append((f"{n / 1e6:g} M points, 30 x 8 m facade, binary PLY ({n * 24 / 1e6:.0f} MB)",
                         _spread(wall, " s"), goal,
                         f"CPU {_spread(cpu, ' s')}; peak memory {_spread(memory, ' MiB')}; "
                         f"{len(surface.vertices):,} vertices; side {surface.side}; {times} run(s)"))


def bench_scan_formats(table, repeats: int = 3) -> None:
    """Reader times of each scanner format (1 M points, three stations)."""
    import laspy
    import pye57
    from pypcd4 import PointCloud

    from ssk_cli.surface.load import read_scan_file

    rows = table.section("Reading scanner formats: 1 M points written by each format's library (issue 23)")
    points = facade_points(1_000_000)
    owner = np.repeat(np.arange(3), -(-len(points) // 3))[: len(points)]
    stations = SITE + np.array([[5.0, -8.0, 1.5], [15.0, -8.0, 1.5], [25.0, -8.0, 1.5]])
    files = {}
    with tempfile.TemporaryDirectory(prefix="ssk-bench-formats-") as tmp:
        path = Path(tmp, "f.e57")
        e57 = pye57.E57(str(path), mode="w")
        for k, station in enumerate(stations):
            local = points[owner == k] - station
            e57.write_scan_raw({"cartesianX": local[:, 0].copy(), "cartesianY": local[:, 1].copy(),
                                "cartesianZ": local[:, 2].copy()}, rotation=np.array([1.0, 0, 0, 0]),
                               translation=station)
        e57.close()
        files["e57"] = path.read_bytes()
    for compress in (False, True):
        header = laspy.LasHeader(point_format=3, version="1.4")
        header.offsets, header.scales = np.floor(points.min(axis=0)), np.array([1e-4] * 3)
        las = laspy.LasData(header)
        las.x, las.y, las.z = points[:, 0], points[:, 1], points[:, 2]
        buffer = io.BytesIO()
        las.write(buffer, do_compress=compress)
        files["laz" if compress else "las"] = buffer.getvalue()
    cloud = PointCloud.from_points(points, ("x", "y", "z"), (np.float64,) * 3)
    buffer = io.BytesIO()
    cloud.save(buffer)
    files["pcd"] = buffer.getvalue()
    files["ply"] = ply_bytes(points)
    for kind, data in files.items():
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            vertices, _, _ = read_scan_file(f"f.{kind}", data)
            times.append(time.perf_counter() - start)
        assert len(vertices) == len(points)
        rows.append((f".{kind}, 1 M points ({len(data) / 1e6:.0f} MB)", _spread(times, " s"), "",
                     f"{len(points) / np.median(times) / 1e6:.1f} M points/s; {repeats} reads"))


def facade_drawing(width: float = 20.0, height: float = 6.0, lines: int = 50) -> bytes:
    """An SVG of ``lines`` horizontal lines across a ``width`` x ``height`` m drawing (about
    200k poses at the default 5 mm sampling), in millimetres."""
    w, h = width * 1000, height * 1000
    rows = "".join(f'<line x1="0" y1="{h * (k + 0.5) / lines:.1f}" x2="{w:.0f}" y2="{h * (k + 0.5) / lines:.1f}" '
                   f'stroke="black" stroke-width="1"/>' for k in range(lines))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}mm" height="{h:.0f}mm" '
            f'viewBox="0 0 {w:.0f} {h:.0f}">{rows}</svg>').encode()


def facade_mesh_ply(columns: int, rows: int) -> bytes:
    """A binary PLY of the 30 x 8 m facade as a ``columns`` x ``rows`` grid mesh (the bow and
    relief of :func:`facade_points`, smooth: the pilasters and recesses as 2 cm ramps), facing -y."""
    x, z = np.meshgrid(np.linspace(0, 30, columns), np.linspace(0, 8, rows), indexing="ij")
    bay = np.mod(x, 5.0)
    y = 0.05 * np.clip((0.6 - bay) / 0.02, 0, 1) - 0.3 * np.sin(x / 30 * np.pi)
    vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    i = np.arange(columns - 1)[:, None] * rows + np.arange(rows - 1)[None, :]
    i = i.ravel()
    faces = np.vstack([np.column_stack([i, i + rows, i + 1]), np.column_stack([i + 1, i + rows, i + rows + 1])])
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(vertices)}\nproperty double x\n"
            f"property double y\nproperty double z\nelement face {len(faces)}\n"
            f"property list uchar int vertex_indices\nend_header\n").encode()
    body = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    body["n"], body["v"] = 3, faces
    return head + vertices.astype("<f8").tobytes() + body.tobytes()


_BARE_LSCM = """
import json, resource, sys
import numpy as np, igl
data = np.load(sys.argv[1])
v, f = np.ascontiguousarray(data["v"]), np.ascontiguousarray(data["f"])
usage = resource.getrusage(resource.RUSAGE_SELF)
cpu = usage.ru_utime + usage.ru_stime
loop = igl.boundary_loop(f)
pins = np.array([loop[0], loop[len(loop) // 2]])
uv = igl.lscm(v, f, pins, np.array([[0.0, 0.0], [1.0, 0.0]]))
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"cpu": usage.ru_utime + usage.ru_stime - cpu}))
"""


def _bare_lscm_cpu(ply: Path, tmp: str) -> float:
    """CPU seconds of igl.lscm alone on the facade mesh ``ply`` (read back with ssk's PLY
    reader), in a fresh process."""
    import json
    import subprocess

    from ssk_cli.surface.ply import read_simple_ply

    vertices, faces = read_simple_ply(ply.read_bytes())
    arrays = Path(tmp, "facade.npz")
    np.savez(arrays, v=vertices, f=faces)
    del vertices, faces
    out = subprocess.run([sys.executable, "-c", _BARE_LSCM, str(arrays)], check=True, capture_output=True,
                         text=True).stdout
    arrays.unlink()
    return json.loads(out.strip().splitlines()[-1])["cpu"]


def bench_map_facade(table, sizes=(100_000, 300_000, 1_000_000, 2_400_000), repeats: int = 3,
                     bare_lscm_at: int = 1_000_000) -> None:
    """`ssk map` of a 30 x 8 m facade mesh (:func:`facade_mesh_ply`) at growing
    resolution with a 20 x 6 m line drawing: the growth table, wall clock and CPU (median and
    max of ``repeats`` runs up to 1 M vertices, one run above: a run at 2.4 M holds 5 GB) and
    peak memory; beside the ``bare_lscm_at`` case, igl.lscm of the same mesh alone (CPU)."""
    from ssk_cli import artifacts as A

    rows = table.section("`ssk map` of a 30 x 8 m facade mesh with a 20 x 6 m line drawing (issue 23: 2.4 M "
                         "vertices under 60 s and 4 GB)")
    ssk = str(Path(sys.executable).with_name("ssk"))
    with tempfile.TemporaryDirectory(prefix="ssk-bench-facade-") as tmp:
        drawing, out = Path(tmp, "lines.svg"), Path(tmp, "poses.h5")
        drawing.write_bytes(facade_drawing())
        for n in sizes:
            columns = int(round(np.sqrt(n * 30 / 8)))
            rows_ = int(round(n / columns))
            wall = Path(tmp, "facade.ply")
            wall.write_bytes(facade_mesh_ply(columns, rows_))
            times = repeats if n <= 1_000_000 else 1
            runs = np.array([run_measured([ssk, "map", str(wall), str(drawing), "--width", "20", "-o", str(out)])
                             for _ in range(times)])
            wall_clock, cpu, memory = runs.T
            poses = A.read_artifact(str(out), (A.Poses,))
            goal = ""
            if n == 2_400_000:
                met = wall_clock.max() <= 60.0 and memory.max() <= GOAL_MIB
                goal = f"goal ≤ 60 s, ≤ 4 GB ({'met' if met else 'NOT met'})"
            if n == bare_lscm_at:
                lscm = _bare_lscm_cpu(wall, tmp)
                goal = (f"bare igl.lscm {lscm:.1f} CPU s: map/lscm {np.median(cpu) / lscm:.2f}× "
                        f"(goal ≤ 1×, {'met' if np.median(cpu) <= lscm else 'NOT met'})")
            rows.append((f"{columns * rows_ / 1e6:.2g} M vertices ({columns} x {rows_})", _spread(wall_clock, " s"),
                         goal, f"CPU {_spread(cpu, ' s')}; peak memory {_spread(memory, ' MiB')}; "
                               f"{len(poses.position):,} poses; {times} run(s)"))
            print(rows[-1], flush=True)
            wall.unlink()
