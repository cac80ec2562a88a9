"""Benchmark section `cover3d` (issue 13): `ssk cover` with its defaults, slab against 3-D
coverage, with and without a lift, on the paper's walls (Table IV: a 5 cm line on each bundled
wall, universe = the whole wall) and drawings (Table II panoramas on the 4 m curved wall) and on
the tall mural (examples/: a 6.4 x 2.0 m skyline on a 10 m wave wall). Figures: distinct base
poses, wall and CPU time of the command (best of ``runs``, max beside it), runs the motion check
split."""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINE = (b'<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="10mm" viewBox="0 0 50 10">'
        b'<path d="M0 5 H50" stroke="#000"/></svg>')


def _ssk(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ssk_cli", *args], capture_output=True, text=True, cwd=cwd,
                          check=False)


def _inputs(tmp: Path) -> dict:
    """name -> (poses path, universe) for every benchmark input, made with the CLI."""
    (tmp / "line.svg").write_bytes(LINE)
    out = {}
    for wall in ("column_table4", "wave", "curved"):
        path = tmp / f"{wall}.poses.h5"
        _ssk("map", str(ROOT / "assets" / "walls" / f"{wall}.ply"), str(tmp / "line.svg"), "-o", str(path), "-q")
        out[f"Table IV {wall}.ply"] = (path, "surface")
    _ssk("canvas", "curved", "--width", "4", "-o", str(tmp / "curved4.ply"), "-q")
    for name in ("panorama_2000x500.svg", "panorama_1187x500.svg"):
        path = tmp / f"{name}.poses.h5"
        _ssk("map", str(tmp / "curved4.ply"), str(ROOT / "assets" / "drawings" / name), "-o", str(path), "-q")
        out[f"Table II {name[9:-4]} mm"] = (path, "drawing")
    _ssk("canvas", "wave", "--width", "10", "--height", "2.6", "-o", str(tmp / "mural-wall.ply"), "-q")
    subprocess.run([sys.executable, str(ROOT / "examples" / "skyline.py"), "6.4", "2.0", str(tmp / "skyline.svg")],
                   check=True, capture_output=True)
    _ssk("map", str(tmp / "mural-wall.ply"), str(tmp / "skyline.svg"), "--center", "0,0.2", "-o",
         str(tmp / "mural.poses.h5"), "-q")
    out["tall mural 6.4 x 2.0 m"] = (tmp / "mural.poses.h5", "drawing")
    return {k: v for k, v in out.items() if v[0].exists()}


def _cover(poses: Path, universe: str, extra: list, runs: int, out: Path) -> tuple:
    """(min wall s, max wall s, min CPU s, plan or None, last stderr line) of `ssk cover`."""
    from ssk_cli import artifacts as A

    walls, cpus, last, ok = [], [], "", False
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = _ssk("cover", str(poses), "--universe", universe, *extra, "-o", str(out))
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        last = (done.stderr.strip().splitlines() or [""])[-1]
        ok = done.returncode == 0
    return min(walls), max(walls), min(cpus), (A.load(out) if ok else None), last


def bench_cover3d(table, runs: int = 2):

    rows = table.section("Coverage in 3-D: slab vs 3-D, lift, motion check (issue 13; `ssk cover` defaults)")
    with tempfile.TemporaryDirectory(prefix="ssk-bench-cover3d-") as tmp:
        tmp = Path(tmp)
        for name, (poses, universe) in _inputs(tmp).items():
            tall = "mural" in name
            setups = ([("3d + lift 0,1", ["--lift", "0,1"])] if tall else
                      [("slab", ["--coverage", "slab"]), ("3d", []), ("3d + lift 0,1", ["--lift", "0,1"])])
            for label, extra in setups:
                wall_s, wall_max, cpu, plan, last = _cover(poses, universe, extra, 1 if tall else runs,
                                                           tmp / "plan.h5")
                if plan is None:
                    rows.append((f"{name}: {label}", "refused", "—", last[:160]))
                    continue
                bases = plan.distinct_bases()
                lift = "" if plan.base_lift is None else f", lift {plan.base_lift.min():.2f}..{plan.base_lift.max():.2f} m"
                rows.append((f"{name}: {label}", f"{bases} base poses, {wall_s:.1f} s (max {wall_max:.1f}), CPU {cpu:.1f} s",
                             "—", f"{len(plan.base_pose)} visits, reachable {100 * plan.reachable_fraction:.0f} %, "
                                  f"motion check split {plan.motion_splits} runs, seams {plan.seams}{lift}"))
            if not tall:
                continue
            _, _, _, plan, last = _cover(poses, universe, ["--coverage", "slab"], 1, tmp / "plan.h5")
            rows.append((f"{name}: slab", "refused" if plan is None else "planned", "—", last[:160]))
            _, _, _, plan, last = _cover(poses, universe, [], 1, tmp / "plan.h5")
            rows.append((f"{name}: 3d, no lift", "refused" if plan is None else "planned", "—", last[:160]))
