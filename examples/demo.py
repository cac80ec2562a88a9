"""`make demo`: the whole ssk pipeline on the bundled assets, artifacts and pictures in out/.

A simulated RGB-D scan of the bumpy column (the paper's Figs. 10–11), the project's own line
drawing and its pen recording go through strokes → sample → surface → unwrap → place → reach →
cover → simulate, each stage as the real `ssk` command, and a summary table is printed at the end.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "assets"


class Demo:
    def __init__(self, out: Path, quick: bool):
        self.out = out
        self.quick = quick
        self.times: dict[str, float] = {}

    def ssk(self, label: str, *args: str) -> None:
        cmd = [sys.executable, "-m", "ssk_cli", *map(str, args)]
        print(f"$ ssk {' '.join(shlex.quote(str(a)) for a in args)}", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT)
        self.times[label] = self.times.get(label, 0.0) + time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"demo: '{label}' failed (exit {proc.returncode}); see the message above")

    def path(self, name: str) -> Path:
        return self.out / name

    def render(self, artifact: str, png: str, *extra: str) -> None:
        self.ssk("render", "render", self.path(artifact), "-o", self.path(png), "-q", *extra)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out", help="output folder (default: out)")
    parser.add_argument("--quick", action="store_true", help="smaller scan and faster simulation")
    args = parser.parse_args()
    out = (ROOT / args.out) if not Path(args.out).is_absolute() else Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    d = Demo(out, args.quick)
    t_start = time.perf_counter()

    drawing = ASSETS / "drawings" / "ssk_line_drawing.svg"
    recording = ASSETS / "drawings" / "pen_flower.json"
    scan_points = "40000" if args.quick else "120000"

    # 1. the wall: a simulated RGB-D scan of the bumpy circular column (Figs. 10-11)
    d.ssk("canvas", "canvas", "column", "--bumps", "0.01", "--points", scan_points, "--noise", "0.002",
          "--seed", "1", "-o", d.path("column_scan.ply"))
    d.ssk("surface", "surface", d.path("column_scan.ply"), "-o", d.path("column.surface.h5"))
    d.render("column.surface.h5", "1_surface.png")
    d.ssk("unwrap", "unwrap", d.path("column.surface.h5"), "-o", d.path("column.uv.h5"))
    d.render("column.uv.h5", "2_uv_distortion.png")

    # 2. the drawings: the line drawing (SVG) and the tablet pen recording (JSON)
    d.ssk("strokes", "strokes", drawing, "--width", "0.9", "-o", d.path("drawing.strokes.h5"))
    d.render("drawing.strokes.h5", "3_strokes.png", "--pen-up")
    d.ssk("sample", "sample", d.path("drawing.strokes.h5"), "-o", d.path("drawing.points.h5"))
    d.render("drawing.points.h5", "4_points.png")
    d.ssk("strokes", "strokes", recording, "-o", d.path("pen.strokes.h5"))
    d.render("pen.strokes.h5", "3b_pen_strokes.png")
    d.ssk("sample", "sample", d.path("pen.strokes.h5"), "-o", d.path("pen.points.h5"))

    # 3. place both on the wall: the line drawing (scaled to 0.9 m at `strokes`) 1:1, the pen drawing via `ssk map`
    d.ssk("place", "place", d.path("drawing.points.h5"), d.path("column.uv.h5"), "-o", d.path("drawing.poses.h5"))
    d.render("drawing.poses.h5", "5_poses_3d.png")
    d.render("drawing.poses.h5", "5b_poses_uv.png", "--view", "uv")
    d.ssk("map", "map", d.path("column_scan.ply"), recording, "--width", "0.3", "-o", d.path("pen.poses.h5"))

    # 4. reachability and mobile-base coverage
    d.ssk("reach", "reach", "--z-range", _z_range(d.path("drawing.poses.h5")), "-o", d.path("reach.h5"))
    d.render("reach.h5", "6_reach.png")
    d.ssk("cover", "cover", d.path("drawing.poses.h5"), "--reach", d.path("reach.h5"), "--solver", "ilp",
          "--seed", "0", "-o", d.path("plan.h5"))
    d.render("plan.h5", "7_plan.png")
    d.ssk("export", "export", d.path("plan.h5"), "-o", d.path("plan_export"))

    # 5. draw it in simulation on a wall 2 cm off its model
    d.ssk("simulate", "simulate", d.path("plan.h5"), "--perturb", "0.02", "--seed", "0",
          "--speed", "0.1" if args.quick else "0.06", "-o", d.path("run.h5"))
    d.render("run.h5", "8_run_ink.png")
    d.render("run.h5", "8b_run_force.png", "--view", "force")
    d.ssk("export", "export", d.path("run.h5"), "-o", d.path("ink.ply"))

    summary(d, time.perf_counter() - t_start)
    return 0


def _z_range(poses_path: Path) -> str:
    from ssk_cli import artifacts as A

    poses = A.load(poses_path)
    z = poses.position[:, 2]
    return f"{max(z.min() - 0.05, 0.0):.2f},{z.max() + 0.05:.2f}"


def _visits(plan) -> str:
    """'3 visits, ' when colour-major passes return to the same base poses, else ''."""
    return f"{len(plan.base_pose)} visits, " if len(plan.base_pose) != plan.distinct_bases() else ""


def summary(d: Demo, total: float) -> None:
    from ssk_cli import artifacts as A

    uv = A.load(d.path("column.uv.h5"))
    poses = A.load(d.path("drawing.poses.h5"))
    plan = A.load(d.path("plan.h5"))
    run = A.load(d.path("run.h5"))
    rows = [
        ("wall (simulated scan → disk mesh)", f"{len(uv.vertices):,} vertices, {len(uv.faces):,} faces, {uv.area:.2f} m²"),
        ("conformal distortion σ1/σ2", f"median {uv.conformal_median:.5f}, p95 {uv.conformal_p95:.5f}, {uv.flipped_faces} flipped"),
        ("drawing poses", f"{len(poses.position):,} poses in {len(poses.stroke_layer)} strokes, "
                          f"{1000 * poses.width:.0f} × {1000 * poses.height:.0f} mm"),
        ("base poses", f"{plan.distinct_bases()} draw{'s' * (plan.distinct_bases() == 1)} the drawing "
                       f"({_visits(plan)}reachable {100 * plan.reachable_fraction:.1f} %, seams {plan.seams}); "
                       f"the wall's cover has {plan.cover_size} ({plan.solver}, gap {plan.optimality_gap:.3f})"),
        ("pen travel", f"down {plan.pen_down_length:.2f} m, up {plan.pen_up_length:.2f} m "
                       f"(input order {plan.pen_up_length_input:.2f} m), est. {plan.estimated_time / 60:.1f} min at 20 %"),
        ("simulation contact", f"{100 * run.contact_ratio:.1f} % of the pen-down path "
                               f"on a wall {1000 * run.surface_deviation:.0f} mm off its model"),
        ("pen force", f"{run.force_mean:.2f} ± {run.force_std:.2f} N (max {run.force_max:.1f} N; target 2.5 N)"),
        ("ink error", f"mean {1000 * run.ink_error_mean:.2f} mm, p95 {1000 * run.ink_error_p95:.2f} mm"),
        ("simulation speed", f"{run.real_time_factor:.1f}× real time ({run.sim_time:.0f} s simulated in {run.wall_time:.0f} s)"),
    ]
    rows += [(f"time: {k}", f"{v:.1f} s") for k, v in d.times.items()]
    rows.append(("time: total", f"{total:.0f} s"))
    width = max(len(k) for k, _ in rows)
    print("\nssk demo summary (artifacts and pictures in %s/)" % d.out)
    print("-" * (width + 60))
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    print("-" * (width + 60))


if __name__ == "__main__":
    raise SystemExit(main())
