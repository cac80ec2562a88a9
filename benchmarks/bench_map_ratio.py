"""`ssk map` as a user runs it against a bare igl.lscm of the same mesh (issue 10).

The whole command — ``ssk map wall.ply drawing.svg -o poses.h5`` with its defaults, in its own
process (start-up, imports, reading, cleaning and denoising the mesh, LSCM, placing, writing) —
is timed ``repeats`` times by the wall clock and by its CPU time (the process and its
threads); beside it, ``igl.lscm`` of the same vertices and faces, timed inside a fresh process
around the solve alone (the pins two boundary vertices, as any caller would choose them). The
wall is the issue's 2.62 × 2.00 m column mesh, 174k vertices, clean and with 1 mm of noise
along its normals (then the denoising is part of the command's time); the drawing a 131k-point
Hilbert curve 1.8 m square.

    python benchmarks/run.py --only map_ratio
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.measure import run_measured

ROOT = Path(__file__).resolve().parents[1]
GOALS = {0.0: 1.5, 0.001: 2.5}            # the goals: clean ≤ 1.5×, noisy ≤ 2.5×

_BARE_LSCM = """
import json, sys, time
import numpy as np, igl
data = np.load(sys.argv[1])
v, f = np.ascontiguousarray(data["v"]), np.ascontiguousarray(data["f"])
cpu, wall = time.process_time(), time.perf_counter()
loop = igl.boundary_loop(f)
pins = np.array([loop[0], loop[len(loop) // 2]])
uv = igl.lscm(v, f, pins, np.array([[0.0, 0.0], [1.0, 0.0]]))
print(json.dumps({"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}))
"""


def _timed_runs(command: list[str], repeats: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wall seconds, CPU seconds, peak resident MiB), each (repeats,), of ``command`` run to
    completion ``repeats`` times in its own process."""
    return tuple(np.array(column) for column in zip(*(run_measured(command) for _ in range(repeats))))


def _bare_lscm(mesh: Path, repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """(wall, CPU) seconds (repeats,) of igl.lscm alone, each in a fresh process."""
    walls, cpus = [], []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", _BARE_LSCM, str(mesh)], check=True, capture_output=True,
                             text=True).stdout
        result = json.loads(out.strip().splitlines()[-1])
        walls.append(result["wall"])
        cpus.append(result["cpu"])
    return np.array(walls), np.array(cpus)


def _spread(seconds: np.ndarray) -> str:
    return f"median {np.median(seconds):.2f} s, p95 {np.percentile(seconds, 95):.2f}, max {seconds.max():.2f}"


def map_ratio_rows(sigma: float, repeats: int = 5) -> list[tuple[str, str, str, str]]:
    """The table rows for one wall: ``sigma`` metres of noise along the normals (0: clean)."""
    from benchmarks.noisy_mesh import noisy
    from ssk_cli import artifacts as A
    from ssk_cli.drawing.patterns import make_pattern
    from ssk_cli.surface.canvas import make_canvas, to_ply_bytes

    v, f = make_canvas("column", grid=(435, 400), bumps=0.005, seed=1)     # 2.6 x 2 m, 174k vertices
    if sigma > 0:
        v = noisy(v, f, sigma)
    ssk = str(Path(sys.executable).with_name("ssk"))
    what = "clean" if sigma == 0 else f"{sigma * 1000:g} mm noise"
    with tempfile.TemporaryDirectory(prefix="ssk-bench-ratio-") as tmp:
        wall, drawing, out, arrays = (Path(tmp, n) for n in ("wall.ply", "hilbert.svg", "poses.h5", "wall.npz"))
        wall.write_bytes(to_ply_bytes(v, f))
        np.savez(arrays, v=v, f=f.astype(np.int64))
        drawing.write_text(make_pattern("hilbert", size=(1.8, 1.8), order=8))   # 131,071 points
        map_wall, map_cpu, map_memory = _timed_runs([ssk, "map", str(wall), str(drawing), "-o", str(out)], repeats)
        poses = A.read_artifact(str(out), (A.Poses,))
        lscm_wall, lscm_cpu = _bare_lscm(arrays, repeats)
    omega = f"{np.ptp(poses.surface.uv[:, 0]):.3f} x {np.ptp(poses.surface.uv[:, 1]):.3f} m"
    ratio = np.median(map_wall) / np.median(lscm_wall)
    return [
        (f"`ssk map` CLI, defaults: {len(v):,}-vertex column mesh ({what}) + {len(poses.xy):,}-point Hilbert "
         f"drawing", _spread(map_wall), "Table III 300–635 s",
         f"CPU {_spread(map_cpu)}; peak memory median {np.median(map_memory):.0f} MiB, max "
         f"{map_memory.max():.0f}; {len(poses.position):,} poses; Ω {omega}; denoised: "
         f"{poses.surface.smooth_radius > 0}; {repeats} runs"),
        (f"bare igl.lscm of that mesh ({what}), in a fresh process", _spread(lscm_wall), "—",
         f"CPU {_spread(lscm_cpu)}; the solve alone"),
        (f"`ssk map` / bare igl.lscm ({what})", f"{ratio:.2f}× (medians)", f"goal ≤ {GOALS.get(sigma, 2.5)}×",
         f"p95/p95 {np.percentile(map_wall, 95) / np.percentile(lscm_wall, 95):.2f}×, max/max "
         f"{map_wall.max() / lscm_wall.max():.2f}×; CPU medians {np.median(map_cpu):.2f} / "
         f"{np.median(lscm_cpu):.2f} s = {np.median(map_cpu) / np.median(lscm_cpu):.2f}×"),
    ]


def bench_map_ratio(table, repeats: int = 5) -> None:
    """The section of benchmarks/run.py: clean and noisy walls (a wall that fails is reported
    in its row, not fatal)."""
    import traceback

    rows = table.section("`ssk map` against a bare igl.lscm, as a user runs it (issue 10)")
    for sigma in (0.0, 0.001):
        try:
            rows.extend(map_ratio_rows(sigma, repeats))
        except Exception as exc:  # noqa: BLE001 — reported in the table
            rows.append((f"ssk map / igl.lscm, noise {sigma:g} m", "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
            traceback.print_exc()
