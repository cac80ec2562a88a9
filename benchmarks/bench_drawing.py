"""Drawing input through the CLI as a user runs it (issues 24 and 27).

Sections (``benchmarks/run.py --only SECTION``):

* ``drawing_hostile`` — ``ssk strokes`` on generated worst cases of fills: one jagged 20,000-vertex
  polygon with ``--fills hatch``, a 48,000-vertex one with ``--crosshatch``, 5,200 overlapping
  white-filled circles with ``--occlude``; wall, CPU and peak memory (median and max of the
  runs; each run its own process, measured by :mod:`benchmarks.measure`).
* ``vpype_speed`` — ``ssk strokes`` + ``ssk sample`` against ``vpype read`` on the line art of
  ``../shared/data/svg/lineart``, both through their command lines, side by side (skipped when
  vpype is not installed: it is not an ssk dependency; ``pip install vpype`` to run it, or name its
  executable in ``$SSK_VPYPE``). Wall and CPU (user+sys), median and max; the runs interleave ssk and
  vpype so both see the same load of a shared machine. ssk's bytecode is compiled first (as an
  installed package has it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.measure import run_measured  # noqa: E402


def jagged_polygon(n: int, seed: int = 0) -> str:
    """An SVG of one filled polygon of ``n`` vertices whose boundary is a wave with ±3 px of
    noise per vertex (a boundary far finer than the hatch, self-intersecting)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 80 + 15 * np.sin(37 * t) + np.random.default_rng(seed).uniform(-3, 3, n)
    pts = " ".join(f"{a:.3f},{b:.3f}" for a, b in zip(100 + r * np.cos(t), 100 + r * np.sin(t)))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="200mm" viewBox="0 0 200 200">'
            f'<polygon points="{pts}" fill="black"/></svg>')


def circles(n: int, seed: int = 1) -> str:
    """An SVG of ``n`` overlapping white-filled, black-stroked circles on a 400 mm page."""
    rng = np.random.default_rng(seed)
    parts = []
    for i in range(n):
        cx, cy = rng.uniform(0, 400, 2)
        parts.append(f'<circle cx="{cx:.3f}" cy="{cy:.3f}" r="{rng.uniform(5, 40):.3f}" fill="#ffffff" '
                     f'stroke="#000000" stroke-width="0.5" id="c{i}"/>\n')
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="400mm" height="400mm" viewBox="0 0 400 400">'
            + "".join(parts) + "</svg>")


def _ssk() -> str:
    return shutil.which("ssk") or str(Path(sys.executable).with_name("ssk"))


def _spread(values) -> str:
    values = np.asarray(values)
    return f"{np.median(values):.2f} (max {values.max():.2f})"


def bench_drawing_hostile(table, repeats: int = 2) -> None:
    rows = table.section("Drawing: hostile fills through `ssk strokes` (issue 27)")
    cases = [("20,000-vertex polygon, --fills hatch", lambda: jagged_polygon(20_000), ["--fills", "hatch"]),
             ("48,000-vertex polygon, --fills hatch --crosshatch", lambda: jagged_polygon(48_000),
              ["--fills", "hatch", "--crosshatch"]),
             ("5,200 overlapping circles, --occlude", lambda: circles(5_200), ["--occlude"])]
    with tempfile.TemporaryDirectory() as tmp:
        for label, make, options in cases:
            path = Path(tmp, "in.svg")
            path.write_text(make())
            runs = [run_measured([_ssk(), "strokes", str(path), *options, "-o", str(Path(tmp, "s.h5")), "-q"])
                    for _ in range(repeats)]
            wall, cpu, peak = zip(*runs)
            rows.append((label, f"{_spread(wall)} s wall, {_spread(cpu)} s CPU", "—",
                         f"{path.stat().st_size / 1e3:.0f} KB; peak {max(peak):.0f} MiB; {repeats} runs"))


def bench_vpype_speed(table, repeats: int = 3) -> None:
    rows = table.section("Drawing: ssk strokes + sample vs vpype read, through their CLIs (issue 24)")
    vpype = (os.environ.get("SSK_VPYPE") or shutil.which("vpype") or str(Path(sys.executable).with_name("vpype")))
    if not Path(vpype).exists():
        rows.append(("vpype", "skipped", "", "vpype not installed (pip install vpype)"))
        return
    from benchmarks.run import SHARED

    files = sorted((SHARED / "svg" / "lineart").glob("*.svg"))
    if not files:
        rows.append(("line art", "skipped", "", "../shared/data absent"))
        return
    # ssk's bytecode compiled first, as `pip install` leaves an installed package (vpype's is): an
    # editable checkout run with PYTHONDONTWRITEBYTECODE=1 would otherwise compile ~0.15 s CPU of
    # ssk's own sources in every process
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "ssk_cli")], check=True,
                   capture_output=True)
    with tempfile.TemporaryDirectory() as tmp:
        for path in files:
            s_h5, p_h5 = Path(tmp, "s.h5"), Path(tmp, "p.h5")
            ssk_wall, ssk_cpu, vp_wall, vp_cpu = [], [], [], []
            for _ in range(repeats):
                a = run_measured([_ssk(), "strokes", str(path), "-o", str(s_h5), "-q"])
                b = run_measured([_ssk(), "sample", str(s_h5), "-o", str(p_h5), "-q"])
                ssk_wall.append(a[0] + b[0])
                ssk_cpu.append(a[1] + b[1])
                v = run_measured([vpype, "read", str(path)])
                vp_wall.append(v[0])
                vp_cpu.append(v[1])
            ratio = np.median(ssk_wall) / np.median(vp_wall)
            cpu_ratio = np.median(ssk_cpu) / np.median(vp_cpu)
            rows.append((path.name, f"{_spread(ssk_wall)} s wall, {_spread(ssk_cpu)} s CPU",
                         f"vpype {_spread(vp_wall)} s wall, {_spread(vp_cpu)} s CPU",
                         f"ssk/vpype {ratio:.2f}x wall, {cpu_ratio:.2f}x CPU"))
