"""`ssk surface` of the 172k-point column scan as a user runs it (issue 10's goal: 4 s).

The scan is written by ``ssk canvas column --points 172000 --noise 0.002`` (a 0.7 m wide,
0.35 m deep, 2 m tall pillar like Figs. 10-11, 5 mm bumps, 0.5 % flying pixels); then
``ssk surface scan.ply -o surface.h5`` with its defaults (outlier removal, noise estimate, MLS
denoising, Delaunay meshing in the chart, peeling, disk checks, writing) is timed ``repeats``
times, each in its own process: wall clock, CPU (the process and its threads) and peak
resident memory of that process.

    python benchmarks/run.py --only cloud_cli
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.measure import run_measured

GOAL_SECONDS = 4.0


def _spread(values: np.ndarray, unit: str) -> str:
    return (f"median {np.median(values):.2f}{unit}, p95 {np.percentile(values, 95):.2f}, "
            f"max {values.max():.2f}")


def bench_cloud_cli(table, repeats: int = 5) -> None:
    """The section of benchmarks/run.py."""
    rows = table.section("`ssk surface` of a 172k-point scan, as a user runs it (issue 10)")
    ssk = str(Path(sys.executable).with_name("ssk"))
    with tempfile.TemporaryDirectory(prefix="ssk-bench-cloud-") as tmp:
        scan, out = Path(tmp, "scan.ply"), Path(tmp, "surface.h5")
        subprocess.run([ssk, "canvas", "column", "--width", "0.7", "--depth", "0.35", "--height", "2.0",
                        "--bumps", "0.005", "--points", "172000", "--noise", "0.002", "--seed", "1", "-o",
                        str(scan)], check=True, capture_output=True)
        runs = np.array([run_measured([ssk, "surface", str(scan), "-o", str(out)]) for _ in range(repeats)])
        from ssk_cli import artifacts as A

        surface = A.read_artifact(str(out), (A.Surface,))
    wall, cpu, memory = runs.T
    verdict = "met" if np.median(wall) <= GOAL_SECONDS else "NOT met"
    rows.append(("`ssk surface scan.ply -o surface.h5`, defaults: column scan, 172k points asked "
                 "(2 mm noise, flying pixels)", _spread(wall, " s"), f"goal ≤ {GOAL_SECONDS:g} s ({verdict})",
                 f"CPU {_spread(cpu, ' s')}; peak memory {_spread(memory, ' MiB')}; {len(surface.vertices):,} "
                 f"vertices, {len(surface.faces):,} faces; noise {surface.noise * 1000:.2f} mm, smoothed over "
                 f"{surface.smooth_radius * 1000:.0f} mm; {repeats} runs"))
