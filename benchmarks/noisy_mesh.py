"""Noisy wall meshes against the exact wall (issue 10): the column mesh of the issue's table
with noise along its normals, mapped with the ``ssk map`` CLI as a user runs it.

    python benchmarks/noisy_mesh.py [--sigmas 0,0.0005,0.001,0.002] [--grid 435x400] [--extra ARGS]

For each noise σ: Ω's size and area-ratio spread (from the CLI's summary), whether a
2.1 x 1.05 m drawing maps, and the worst error of the sides of a 1 m grid (lines 0.25 m apart)
measured on the exact wall (the poses snapped onto it along its normals) — the truth is the
noise-free mesh the noisy ones were made from.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SSK = str(Path(sys.executable).with_name("ssk"))


def grid_svg(size: float = 1.0, step: float = 0.25) -> bytes:
    """An SVG page ``size`` metres square with lines every ``step`` metres (millimetre units)."""
    mm = size * 1000
    lines = [f'<line x1="0" y1="{y}" x2="{mm}" y2="{y}"/>' for y in np.arange(0, mm + 1e-6, step * 1000)]
    lines += [f'<line x1="{x}" y1="0" x2="{x}" y2="{mm}"/>' for x in np.arange(0, mm + 1e-6, step * 1000)]
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{mm}mm" height="{mm}mm" viewBox="0 0 {mm} {mm}">'
            f'<g stroke="black" fill="none">{"".join(lines)}</g></svg>').encode()


def rect_svg(width: float, height: float) -> bytes:
    w, h = width * 1000, height * 1000
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}mm" height="{h}mm" viewBox="0 0 {w} {h}">'
            f'<rect x="0" y="0" width="{w}" height="{h}" stroke="black" fill="none"/></svg>').encode()


def noisy(vertices, faces, sigma: float, seed: int = 0) -> np.ndarray:
    """``vertices`` moved along their unit normals by N(0, σ²) metres."""
    from ssk_cli.geometry import vertex_normals

    rng = np.random.default_rng(seed)
    return vertices + rng.normal(0.0, sigma, len(vertices))[:, None] * vertex_normals(vertices, faces)


def side_errors(poses_path: str, truth) -> float:
    """Worst |length on the exact wall / length on paper − 1| over the grid's lines."""
    from ssk_cli import artifacts as A
    from ssk_cli.surface.measure import stroke_length_error

    return stroke_length_error(A.read_artifact(poses_path, (A.Poses,)), truth)


def run(cmd):
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    return proc, time.perf_counter() - t0


HEADER = ("| noise σ | Ω | area ratio p05–p95 | 2.1 x 1.05 m map | 1 m grid: worst side error | unwrap time "
          "| warnings |\n|---|---|---|---|---|---|---|")


def table_rows(sigmas=(0.0, 0.0005, 0.001, 0.002), grid=(435, 400), kind: str = "column", extra=()):
    """One row (7 strings, as HEADER) per noise σ (metres): the column's mesh with that noise
    along its normals, unwrapped and mapped by the CLI with its defaults (plus ``extra``)."""
    from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
    from ssk_cli.surface.load import mesh_to_surface

    v, f = make_canvas(kind, grid=tuple(grid))
    truth = mesh_to_surface(v, f)
    tmp = Path(tempfile.mkdtemp(prefix="ssk-noisy-"))
    (tmp / "grid.svg").write_bytes(grid_svg())
    (tmp / "big.svg").write_bytes(rect_svg(2.1, 1.05))
    out = []
    for sigma in sigmas:
        wall = tmp / f"wall_{sigma:g}.ply"
        wall.write_bytes(to_ply_bytes(noisy(v, f, sigma) if sigma > 0 else v, f))
        proc, seconds = run([SSK, "unwrap", str(wall), "-o", str(tmp / "uv.h5")] + list(extra))
        omega = re.search(r"Ω (\S+) x (\S+) m", proc.stderr)
        ratio = re.search(r"area ratio p05-p95 (\S+)-(\S+?),", proc.stderr)
        grid_run, _ = run([SSK, "map", str(tmp / "uv.h5"), str(tmp / "grid.svg"), "-o", str(tmp / "g.h5"), "-q"])
        side = f"{100 * side_errors(str(tmp / 'g.h5'), truth):.2f} %" if grid_run.returncode == 0 else \
            "refused: " + grid_run.stderr.strip().splitlines()[-1][12:60]
        big, _ = run([SSK, "map", str(tmp / "uv.h5"), str(tmp / "big.svg"), "-o", str(tmp / "b.h5"), "-q"])
        big_text = "ok" if big.returncode == 0 else "refused: " + big.stderr.strip().splitlines()[-1][12:60]
        warned = "; ".join(ln[5:] for ln in proc.stderr.splitlines() if "warning" in ln)[:200]
        out.append((f"{sigma * 1000:g} mm", f"{omega.group(1)} x {omega.group(2)} m" if omega else "—",
                    f"{ratio.group(1)}–{ratio.group(2)}" if ratio else "—", big_text, side, f"{seconds:.1f} s",
                    warned or "—"))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sigmas", default="0,0.0005,0.001,0.002")
    parser.add_argument("--grid", default="435x400")
    parser.add_argument("--kind", default="column")
    parser.add_argument("--extra", default="", help="extra options for ssk map")
    args = parser.parse_args()
    cols, rows = (int(v) for v in args.grid.split("x"))
    print(f"{args.kind} {cols}x{rows}: {cols * rows} vertices, spacing ~{1000 * 2.6 / cols:.1f} x "
          f"{1000 * 2.0 / rows:.1f} mm\n")
    print(HEADER)
    for row in table_rows([float(s) for s in args.sigmas.split(",")], (cols, rows), args.kind, args.extra.split()):
        print("| " + " | ".join(row) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
