"""Benchmark section `robots` (issue 22's note figures): every shipped robot cell on the paper's
walls, through the CLI as a user runs it.

For the built-in iiwa 7 R800 cell and the two public arms of assets/robots/cells (a Franka
Panda, 7 axes; a UFACTORY xArm 6, 6 axes), each on a holonomic cart:

* `ssk reach --z-range 0.75,1.25` with a fresh cache (the slab map and the 3-D reach table, the
  Table IV reach map of examples/Makefile): CPU seconds of the command and its workers (the
  fair figure on a shared machine; wall-clock beside it), against the built-in robot's;
* `ssk cover --universe surface --solver ilp` of a 5 cm tick on each Table IV wall
  (`ssk canvas column|wave|curved --grid 49x2|97x2|376x2`, the paper's vertex counts) with that
  map: base poses and the margin distribution (plan.pose_margin, ±model error where absent);
* `ssk cover --universe drawing --solver ilp` of the Table II panoramas (2000 × 500 and
  1187 × 500 mm on `ssk canvas curved --width 4`) with a reach map of the drawings' heights:
  base poses, visits and the margin distribution;
* `ssk simulate` of a small drawing (a 0.12 × 0.08 m order-1 grid on a plane 1.2 × 1.6 m, reach
  `--z-range 0.75,1.05`): contact, force mean ± sd and max, ink error mean/p95, pen-up contact.

A stage that fails is reported in its row (the rest go on).
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CELLS = {"built-in iiwa 7": None,
         "Panda (7 axes)": ROOT / "assets" / "robots" / "cells" / "panda_cart.toml",
         "xArm 6 (6 axes)": ROOT / "assets" / "robots" / "cells" / "xarm6_cart.toml"}
TABLE4 = {"column": "49x2", "wave": "97x2", "curved": "376x2"}
TABLE2 = ("panorama_2000x500.svg", "panorama_1187x500.svg")
TICK = ('<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="10mm" viewBox="0 0 50 10">'
        '<path d="M0 5 H50" stroke="#000"/></svg>')
#: the paper's figures for the iiwa (Table IV: greedy circles over the whole wall; Table II: base poses)
PAPER = {"Table IV column": "98 V (greedy time 2.674 s)", "Table IV wave": "194 V (8.677 s)",
         "Table IV curved": "752 V (378.241 s)", "Table II 2000x500 mm": "5", "Table II 1187x500 mm": "3"}
FORCE_BOUND = 2.0          # x the target force: the peak the simulation should stay under


def _ssk(args, cwd: Path, cache: Path):
    """(wall s, CPU s of the command and its children, stderr's last line or '') of one `ssk` run;
    raises RuntimeError with that line when it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ssk_cli", *map(str, args), "-q"], cwd=cwd, capture_output=True,
                          env={"SSK_CACHE": str(cache), "PATH": "/usr/bin:/bin", "HOME": str(cwd)})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    last = (proc.stderr.decode(errors="replace").strip().splitlines() or [""])[-1]
    if proc.returncode != 0:
        raise RuntimeError(f"ssk {args[0]}: {last}")
    return wall, cpu, last


def _margins(plan) -> str:
    """The plan's margin distribution: '±50 mm at all N poses' or min/p05/median and how many hold less."""
    n = len(plan.poses.position)
    if plan.pose_margin is None:
        return f"±{1000 * plan.model_error:.0f} mm at all {n:,} poses"
    m = np.asarray(plan.pose_margin)
    below = int(np.count_nonzero(m < plan.model_error - 1e-9))
    if not below:
        return f"±{1000 * plan.model_error:.0f} mm at all {n:,} poses"
    return (f"target ±{1000 * plan.model_error:.0f} mm; {below:,} of {n:,} poses less: min {1000 * m.min():.1f}, "
            f"p05 {1000 * np.percentile(m, 5):.1f}, median {1000 * np.median(m):.1f} mm")


def _walls(tmp: Path, cache: Path) -> dict:
    """The robot-independent inputs: tick poses on the Table IV walls, the Table II poses and their
    height range, the small drawing's poses on a plane. {label: (poses path, z range or None)}."""
    (tmp / "tick.svg").write_text(TICK)
    out = {}
    for wall, grid in TABLE4.items():
        _ssk(["canvas", wall, "--grid", grid, "-o", f"t4-{wall}.ply"], tmp, cache)
        _ssk(["map", f"t4-{wall}.ply", "tick.svg", "-o", f"t4-{wall}.poses.h5"], tmp, cache)
        out[f"Table IV {wall}"] = tmp / f"t4-{wall}.poses.h5"
    _ssk(["canvas", "curved", "--width", "4.0", "-o", "curved.ply"], tmp, cache)
    for name in TABLE2:
        _ssk(["map", "curved.ply", ROOT / "assets" / "drawings" / name, "-o", f"{name[9:-4]}.poses.h5"], tmp, cache)
        out[f"Table II {name[9:-4]} mm"] = tmp / f"{name[9:-4]}.poses.h5"
    _ssk(["canvas", "plane", "--width", "1.2", "--height", "1.6", "-o", "plane.ply"], tmp, cache)
    _ssk(["pattern", "grid", "--size", "0.12,0.08", "--order", "1", "-o", "grid.svg"], tmp, cache)
    _ssk(["map", "plane.ply", "grid.svg", "--width", "0.12", "-o", "grid.poses.h5"], tmp, cache)
    return out


def _z_range(paths) -> str:
    """ZMIN,ZMAX (m, 2 cm around the poses' heights) of the Table II drawings."""
    from ssk_cli import artifacts as A

    z = np.concatenate([A.load(p, A.Poses).position[:, 2] for p in paths])
    return f"{np.floor(100 * z.min() - 2) / 100:.2f},{np.ceil(100 * z.max() + 2) / 100:.2f}"


def _cover_row(rows, name, label, poses, reach, robot, tmp, cache, universe):
    from ssk_cli import artifacts as A
    from ssk_cli.words import plural

    stem = f"{label.replace(' ', '-')}-{cache.name}"
    try:
        wall, cpu, _ = _ssk(["cover", poses, "--reach", reach, "--universe", universe, "--solver", "ilp",
                             "--seed", "0", *robot, "-o", f"{stem}.plan.h5"], tmp, cache)
    except RuntimeError as exc:
        rows.append((f"{label}, {name}: cover", "refused", "", str(exc)))
        return
    plan = A.load(tmp / f"{stem}.plan.h5", A.Plan)
    if universe == "surface":          # Table IV: the cover of the whole wall inside the slab; the tick's bases draw
        drawing = plan.distinct_bases()
        what = f"{plural(plan.cover_size, 'base pose')} cover the wall ({drawing} draw{'s' if drawing == 1 else ''} the tick)"
    else:
        n = plan.distinct_bases()
        what = f"{plural(n, 'base pose')} draw{'s' if n == 1 else ''}, {plural(len(plan.base_pose), 'visit')}"
    rows.append((f"{label}, {name}: cover ({universe}, {plan.coverage})", f"{what}; {cpu:.1f} s CPU",
                 PAPER.get(label, "—"),
                 f"{_margins(plan)}; IK-verified {100 * plan.reachable_fraction:.0f} %, seams {plan.seams}"))


def _simulate_row(rows, name, robot, tmp, cache):
    from ssk_cli import artifacts as A

    stem = f"sim-{cache.name}"
    _ssk(["reach", "--z-range", "0.75,1.05", *robot, "-o", f"{stem}.reach.h5"], tmp, cache)
    _ssk(["cover", "grid.poses.h5", "--reach", f"{stem}.reach.h5", "--seed", "0", *robot, "-o", f"{stem}.plan.h5"],
         tmp, cache)
    wall, cpu, _ = _ssk(["simulate", f"{stem}.plan.h5", "--seed", "0", *robot, "-o", f"{stem}.run.h5"], tmp, cache)
    run = A.load(tmp / f"{stem}.run.h5", A.Run)
    bound = FORCE_BOUND * run.force_target
    rows.append((f"simulate 0.12 × 0.08 m grid on a plane, {name}",
                 f"contact {100 * run.contact_ratio:.1f} %, force {run.force_mean:.2f} ± {run.force_std:.2f} N "
                 f"(max {run.force_max:.1f} N), ink error {1000 * run.ink_error_mean:.2f}/{1000 * run.ink_error_p95:.2f} mm "
                 f"mean/p95", f"max ≤ {bound:.1f} N (2× target)",
                 f"pen-up contact {run.pen_up_contact_time:.2f} s; {run.sim_time:.0f} s simulated in {cpu:.0f} s CPU"))


def bench_robots(table) -> None:
    rows = table.section("Robot cells on the paper's walls (issue 22): reach time, Table II/IV covers, simulation")
    base_cpu = None
    with tempfile.TemporaryDirectory(prefix="ssk-bench-robots-") as name:
        tmp = Path(name)
        shared = tmp / "cache-inputs"
        inputs = _walls(tmp, shared)
        z2 = _z_range([p for label, p in inputs.items() if label.startswith("Table II")])
        for k, (cell_name, cell) in enumerate(CELLS.items()):
            robot = [] if cell is None else ["--robot", cell]
            cache = tmp / f"cache-{k}"                          # a fresh cache per robot
            reach4 = tmp / f"reach4-{cache.name}.h5"
            try:
                wall, cpu, _ = _ssk(["reach", "--z-range", "0.75,1.25", *robot, "-o", reach4], tmp, cache)
            except RuntimeError as exc:
                rows.append((f"reach, {cell_name}", "failed", "", str(exc)))
                continue
            base_cpu = cpu if base_cpu is None else base_cpu
            rows.append((f"reach --z-range 0.75,1.25 (fresh cache), {cell_name}", f"{cpu:.1f} s CPU ({wall:.1f} s wall)",
                         "—", f"{cpu / base_cpu:.2f}× the built-in robot's CPU time; goal ≤ 2×"))
            for label, poses in inputs.items():
                if label.startswith("Table IV"):
                    _cover_row(rows, cell_name, label, poses, reach4, robot, tmp, cache, "surface")
            reach2 = tmp / f"reach2-{cache.name}.h5"
            try:
                _ssk(["reach", "--z-range", z2, *robot, "-o", reach2], tmp, cache)
            except RuntimeError as exc:
                rows.append((f"Table II reach --z-range {z2}, {cell_name}", "failed", "", str(exc)))
            else:
                for label, poses in inputs.items():
                    if label.startswith("Table II"):
                        _cover_row(rows, cell_name, label, poses, reach2, robot, tmp, cache, "drawing")
            try:
                _simulate_row(rows, cell_name, robot, tmp, cache)
            except RuntimeError as exc:
                rows.append((f"simulate, {cell_name}", "failed", "", str(exc)))
