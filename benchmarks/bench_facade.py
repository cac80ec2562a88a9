"""Benchmark section `facade` (issue 25): `ssk cover` of a building-sized mural, timed as the CLI
runs (its own process: wall clock, CPU of the command and its worker processes, peak resident
memory through benchmarks/measure.py).

The job, made with the CLI: a 30 x 8 m wave wall (`ssk canvas wave --width 30 --height 8 --grid
301x81`), the skyline of examples/skyline.py scaled to the pose count asked (28 x 7 m for the
full facade, smaller drawings of the same density below it; 1 M poses = the full facade sampled
denser) placed with `ssk map --max-spacing 0.0024`, planned with `ssk cover --lift 0,6` and its
DEFAULTS (exact IK of every pose and its margin tips on --workers 2, motion check). Rows: the
growth of the cover from 10k to 1M poses, ``REPEATS`` runs each below ``ONCE_FROM`` poses, one
above (median and max of wall and CPU, the larger peak), the `--no-ik` planner beside it where ``NO_IK`` asks; then the full facade with
`--shift 8h --pen-capacity 150`: its sessions and pen swaps.

Run alone: ``python benchmarks/run.py --only facade`` (tens of minutes; the 1 M-pose row needs ~4 GB).
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.measure import run_measured  # noqa: E402

#: pose counts of the growth table (approximate: the drawing is scaled to them)
SIZES = (10_000, 30_000, 100_000, 300_000, 600_000, 1_000_000)
#: runs of each size (median and max quoted)
REPEATS = 2
#: sizes from this many poses up are run once (each is minutes of CPU and GBs on a shared machine)
ONCE_FROM = 300_000
#: sizes also planned with --no-ik (the planner without the IK check, for comparison)
NO_IK = (600_000,)
#: poses of the full 28 x 7 m skyline at --max-spacing 0.0024 (measured)
FULL = 600_000


def _ssk(*args) -> list[str]:
    return [sys.executable, "-m", "ssk_cli", *args]


def make_job(tmp: Path, poses: int) -> Path:
    """The poses file of a skyline of about ``poses`` poses on the 30 x 8 m wall (CLI-made)."""
    wall = tmp / "facade.ply"
    if not wall.exists():
        subprocess.run(_ssk("canvas", "wave", "--width", "30", "--height", "8", "--grid", "301x81", "-o", str(wall),
                            "-q"), check=True)
    scale = min(1.0, math.sqrt(poses / FULL))
    spacing = 0.0024 * min(1.0, FULL / poses)
    svg, out = tmp / f"sky{poses}.svg", tmp / f"poses{poses}.h5"
    subprocess.run([sys.executable, str(ROOT / "examples" / "skyline.py"), f"{28 * scale:.3f}", f"{7 * scale:.3f}",
                    str(svg)], check=True)
    subprocess.run(_ssk("map", str(wall), str(svg), "--max-spacing", f"{spacing:.5f}", "-o", str(out), "-q"),
                   check=True)
    return out


def _plan_row(label: str, poses: Path, extra: list, tmp: Path, repeats: int = 1):
    from statistics import median

    from ssk_cli import artifacts as A

    out = tmp / "plan.h5"
    walls, cpus, peaks = [], [], []
    for _ in range(repeats):
        try:
            wall, cpu, peak = run_measured(_ssk("cover", str(poses), "--lift", "0,6", *extra, "-o", str(out)))
        except subprocess.CalledProcessError as exc:
            last = (exc.stderr or "").strip().splitlines()[-1][:200] if exc.stderr else "failed"
            return (label, "failed", "—", last), None
        walls.append(wall)
        cpus.append(cpu)
        peaks.append(peak)
    timing = (f"{median(walls):.1f} s wall (max {max(walls):.1f}), {median(cpus):.1f} s CPU (max {max(cpus):.1f}), "
              f"{max(peaks):.0f} MiB peak, {repeats} run{'s' * (repeats != 1)}")
    try:
        plan = A.load(out)
    except A.ArtifactError as exc:
        return (label, timing, "—", f"plan unreadable: {exc}"), None
    n = len(plan.poses.position)
    return (label, timing, "—", f"{n:,} poses, {plan.distinct_bases()} base poses draw, the wall's cover "
                                f"{plan.cover_size} (LP bound {plan.lower_bound}, gap at most "
                                f"{100 * plan.optimality_gap:.0f} %), reachable "
                                f"{100 * plan.reachable_fraction:.0f} %, drawing about "
                                f"{plan.estimated_time / 3600:.1f} h"), plan


def bench_facade(table, sizes=SIZES, repeats=REPEATS):
    rows = table.section("Facade scale: `ssk cover` of a 30 x 8 m mural, lift 0..6 m (issue 25)")
    with tempfile.TemporaryDirectory(prefix="ssk-bench-facade-") as tmp:
        tmp = Path(tmp)
        for size in sizes:
            poses = make_job(tmp, size)
            rows.append(_plan_row(f"{size // 1000}k poses, defaults (exact IK + motion check, 2 workers)", poses,
                                  [], tmp, repeats if size < ONCE_FROM else 1)[0])
            print("[facade]", rows[-1], file=sys.stderr, flush=True)
            if size in NO_IK:
                rows.append(_plan_row(f"{size // 1000}k poses, --no-ik", poses, ["--no-ik"], tmp)[0])
                print("[facade]", rows[-1], file=sys.stderr, flush=True)
        poses = make_job(tmp, FULL)
        row, plan = _plan_row("full facade, --shift 8h --pen-capacity 150", poses,
                              ["--shift", "8h", "--pen-capacity", "150"], tmp)
        rows.append(row)
        print("[facade]", row, file=sys.stderr, flush=True)
        if plan is not None and plan.session_time is not None:
            hours = ", ".join(f"{t / 3600:.1f}" for t in plan.session_time)
            rows.append(("sessions of the full facade (8 h shifts)", f"{len(plan.session_time)} sessions", "—",
                         f"hours each: {hours}; {plan.pen_swaps} pen swaps (150 m a pen)"))
            print("[facade]", rows[-1], file=sys.stderr, flush=True)
