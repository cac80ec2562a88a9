"""Benchmark section `robot` (issue 22): `ssk reach` of each shipped robot cell on the same grid.

`ssk reach --robot CELL --z-range 0.9,1.4 --no-cache` (the slab map and the 3-D reach table,
fresh cache) for the built-in iiwa 7 R800 cell and the two public arms of
assets/robots/cells (a Franka Panda, 7 axes; a UFACTORY xArm 6, 6 axes), each on a holonomic
cart: wall-clock seconds (median of ``REPEATS`` and max) and CPU seconds of the command and its
workers (the fair figure on a shared machine), peak memory. Goal: each arm within 2x the
built-in robot's time.
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CELLS = {"built-in iiwa 7 R800": None,
         "Franka Panda (7 axes)": ROOT / "assets" / "robots" / "cells" / "panda_cart.toml",
         "xArm 6 (6 axes)": ROOT / "assets" / "robots" / "cells" / "xarm6_cart.toml"}
REPEATS = 1


def _reach(cell, cache: Path) -> tuple[float, float, float]:
    """(wall s, CPU s, peak RSS MiB of the children) of one `ssk reach` with a fresh cache."""
    args = [sys.executable, "-m", "ssk_cli", "reach", "--z-range", "0.9,1.4", "-o", str(cache / "reach.h5"), "-q"]
    if cell is not None:
        args += ["--robot", str(cell)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, cwd=ROOT, env={"SSK_CACHE": str(cache), "PATH": "/usr/bin:/bin"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, after.ru_maxrss / 1024.0


def bench_robot(table) -> None:
    rows = table.section("Robot cells: `ssk reach --z-range 0.9,1.4` (slab map + 3-D reach table), issue 22")
    base_cpu = None
    for name, cell in CELLS.items():
        walls, cpus, peak = [], [], 0.0
        for _ in range(REPEATS):
            with tempfile.TemporaryDirectory(prefix="ssk-bench-robot-") as tmp:
                wall, cpu, rss = _reach(cell, Path(tmp))
            walls.append(wall)
            cpus.append(cpu)
            peak = max(peak, rss)
        cpu = statistics.median(cpus)
        base_cpu = cpu if base_cpu is None else base_cpu
        rows.append((f"reach, {name}", f"{statistics.median(walls):.1f} s wall (max {max(walls):.1f}), "
                     f"{cpu:.1f} s CPU, {peak:.0f} MiB", "—",
                     f"{cpu / base_cpu:.2f}x the built-in robot's CPU time; goal <= 2x"))
