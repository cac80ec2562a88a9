"""ssk benchmarks: timings and quality figures beside the paper's (writes benchmarks/RESULTS.md).

Run with ``make bench``. Each section is independent; a section that cannot run (missing
../shared data, a stage failing) prints its reason in the table instead of stopping the rest.
Sections: drawing (strokes+sample), mapping (Table III, the 172k scan, conformal vs
projection), map_ratio (the whole `ssk map` against a bare igl.lscm), noisy_walls (noisy-mesh
table and the distortion report on ../shared/data/mesh), cloud_cli (the whole `ssk surface` of
the 172k-point scan), coverage (Table IV, Table II, reach
map, ordering), cover3d (slab vs 3-D vs lift, motion-check splits), simulation (force/contact/ink
for 0/2/5 cm model error, the Fig. 13 hemisphere), execution (estimate vs simulated, the 0-5 cm
margin table, force per example, the demo's wall-clock and per-core real-time factors),
localize and localize_walls (registration time, what each wall fixes, seam errors with and
without re-localisation), seeing (ssk view / ssk render).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SSK_SHARED", ROOT.parent / "shared")) / "data"
sys.path.insert(0, str(ROOT))

from ssk_cli import artifacts as A  # noqa: E402
from benchmarks.bench_map_ratio import bench_map_ratio  # noqa: E402
from benchmarks.bench_noisy_walls import bench_noisy_walls  # noqa: E402


class Table:
    def __init__(self):
        self.sections: list[tuple[str, list[tuple[str, str, str, str]]]] = []

    def section(self, title: str):
        rows: list[tuple[str, str, str, str]] = []
        self.sections.append((title, rows))
        return rows

    def markdown(self) -> str:
        out = []
        for title, rows in self.sections:
            out += [f"## {title}", "", "| quantity | ssk | paper | note |", "|---|---|---|---|"]
            out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
            out.append("")
        return "\n".join(out)


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - t0


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import scipy

    return (f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")


def guarded(rows, label):
    def deco(fn):
        def run(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except Exception as exc:  # a failing section is reported, not fatal
                rows.append((label, "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
                traceback.print_exc()
        return run
    return deco


# ----------------------------------------------------------------------------------------
def bench_drawing(table: Table):
    rows = table.section("Drawing input: strokes + sample (issue 2)")
    from ssk_cli.drawing.load import load_drawing
    from ssk_cli.drawing.sample import sample_strokes

    for name in ("lineart/vpype_multi_skull.svg", "lineart/eggbot_rabbit_hatched.svg"):
        path = SHARED / "svg" / name
        if not path.exists():
            rows.append((name, "skipped", "", "../shared/data absent"))
            continue

        @guarded(rows, name)
        def one(path=path):                 # the loop variable bound here, not looked up late
            data = path.read_bytes()
            strokes, t_strokes = timed(load_drawing, path.name, data)
            points, t_sample = timed(sample_strokes, strokes)
            n = len(points.xy)
            rows.append((f"{path.name}: strokes", f"{t_strokes:.2f} s", "—",
                         f"{strokes.n_strokes} strokes, {len(strokes.segments)} segments"))
            rows.append((f"{path.name}: sample", f"{t_sample:.2f} s", "—",
                         f"{n} points, {n / max(t_strokes + t_sample, 1e-9):,.0f} points/s end to end"))
        one()


PILLAR = dict(width=0.7, depth=0.35, height=2.0)  # a column like Figs. 10-11: radius 0.35 m


def _scan_surface(points: int, *, noise=0.002, bumps=0.005, seed=1, **size):
    from ssk_cli.surface.canvas import make_canvas, scan_viewpoint
    from ssk_cli.surface.load import cloud_to_surface

    cloud = make_canvas("column", bumps=bumps, points=points, noise=noise, seed=seed, **size)
    return cloud_to_surface(cloud, viewpoint=scan_viewpoint("column"))


def _pattern_points(kind: str):
    from ssk_cli.drawing.load import load_drawing
    from ssk_cli.drawing.patterns import make_pattern
    from ssk_cli.drawing.sample import sample_strokes

    strokes = load_drawing(f"{kind}.svg", make_pattern(kind).encode())
    return strokes, sample_strokes(strokes)


def bench_mapping(table: Table):
    rows = table.section("Mapping: scan → surface → LSCM → place (issue 3, paper Table III)")
    from ssk_cli.surface.measure import straight_stroke_stretch
    from ssk_cli.surface.place import place
    from ssk_cli.surface.unwrap import unwrap

    paper = {"grid": "635 s", "arrowhead": "308 s", "snowflake": "523 s"}
    state = {}

    @guarded(rows, "Table III drawings on the column scan")
    def table3():
        surface, t_surface = timed(_scan_surface, 172_000, **PILLAR)
        rows.append(("column scan, 172k points (radius 0.35 m, 2 mm noise) → disk mesh", f"{t_surface:.2f} s", "—",
                     f"{len(surface.vertices):,} vertices, {len(surface.faces):,} faces"))
        uv, t_uv = timed(unwrap, surface, method="lscm")
        state["uv"], state["surface"] = uv, surface
        rows.append(("LSCM of that mesh (unwrap)", f"{t_uv:.2f} s", "—",
                     f"σ1/σ2 median {uv.conformal_median:.5f}, p95 {uv.conformal_p95:.5f}; "
                     f"area ratio p05–p95 {uv.area_ratio_p05:.3f}–{uv.area_ratio_p95:.3f}"))
        for kind in ("grid", "arrowhead", "snowflake"):
            (strokes, points), t_draw = timed(_pattern_points, kind)
            poses, t_place = timed(place, points, uv)
            total = t_surface + t_uv + t_draw + t_place
            rows.append((f"Table III {kind}: mapping time (scan→poses)", f"{total:.2f} s", paper[kind],
                         f"{strokes.n_strokes} strokes, {len(points.xy):,} points → {len(poses.position):,} poses "
                         f"(place {t_place:.2f} s)"))
    table3()

    @guarded(rows, "conformal vs projection")
    def distortion():
        if "surface" not in state:
            return
        _, points = _pattern_points("grid")
        for method in ("lscm", "projection"):
            uv = state["uv"] if method == "lscm" else unwrap(state["surface"], method=method)
            poses = place(points, uv)
            err = straight_stroke_stretch(poses, window=0.027)
            rows.append((f"worst grid-side stretch (27 mm windows), {method}", f"{100 * err:.1f} %",
                         "projection > 20 %" if method == "projection" else "conformal: ≈ 0",
                         f"σ1/σ2 p95 {uv.conformal_p95:.4f}"))
    distortion()


def bench_coverage(table: Table):
    rows = table.section("Coverage planning: reach map and set cover (issue 4, paper Tables II and IV)")
    from ssk_cli.plan.cover import plan_cover
    from ssk_cli.robot.reach import compute_reach

    state = {}

    @guarded(rows, "reach map")
    def reach():
        for z_range in ((0.75, 1.25), (0.5, 1.5)):
            r, t = timed(compute_reach, resolution=0.05, z_range=z_range)
            state.setdefault("reach", r)
            rows.append((f"reach map, 0.05 m grid, slab {z_range[0]}–{z_range[1]} m, 2 workers", f"{t:.1f} s",
                         "precomputed in the paper",
                         f"{len(r.cells):,} of {len(r.tested_cells):,} cells; C r={r.coverage_radius:.3f} m at "
                         f"{r.coverage_offset:.3f} m, B r={r.base_radius:.3f} m"))
    reach()
    if "reach" not in state:
        return

    paper = {"column": ("98", "2.674 s"), "wave": ("194", "8.677 s"), "curved": ("752", "378.241 s")}
    grids = {"column": (49, 2), "wave": (97, 2), "curved": (376, 2)}
    for kind in ("column", "wave", "curved"):
        @guarded(rows, f"Table IV {kind}")
        def one(kind=kind):
            poses = _tick_poses(kind, grid=grids[kind])
            (g, _), tg = timed(plan_cover, poses, state["reach"], solver="greedy", universe="surface", seed=0, verify_ik=False)
            (i, _), ti = timed(plan_cover, poses, state["reach"], solver="ilp", universe="surface", seed=0, verify_ik=False)
            v, f = len(poses.surface.vertices), len(poses.surface.faces)
            rows.append((f"Table IV {kind} (V={v}, F={f}): greedy", f"{tg:.2f} s, {g.cover_size} base poses",
                         paper[kind][1], "whole surface inside the slab"))
            rows.append((f"Table IV {kind}: ILP (HiGHS)", f"{ti:.2f} s, {i.cover_size} base poses", "—",
                         f"gap {i.optimality_gap:.3f}, lower bound {i.lower_bound}"))
        one()

    for width, paper_bases in ((2.0, 5), (1.187, 3)):
        @guarded(rows, f"Table II {width} m")
        def table2(width=width, paper_bases=paper_bases):
            from ssk_cli.drawing.load import load_drawing
            from ssk_cli.drawing.sample import sample_strokes
            from ssk_cli.surface.canvas import make_canvas
            from ssk_cli.surface.load import mesh_to_surface
            from ssk_cli.surface.place import place
            from ssk_cli.surface.unwrap import unwrap

            v, f = make_canvas("curved", width=4.0)
            uv = unwrap(mesh_to_surface(v, f))
            name = f"panorama_{1000 * width:.0f}x500.svg"
            drawing = (ROOT / "assets" / "drawings" / name).read_bytes()
            points = sample_strokes(load_drawing(name, drawing))
            poses = place(points, uv)
            z = poses.position[:, 2]
            reach_map = compute_reach(z_range=(round(z.min() - 0.02, 2), round(z.max() + 0.02, 2)))
            res = {}
            for solver in ("greedy", "ilp"):
                res[solver] = timed(plan_cover, poses, reach_map, solver=solver, universe="drawing", seed=0)
            ((g, _), tg), ((i, _), ti) = res["greedy"], res["ilp"]
            rows.append((f"Table II {1000 * width:.0f}×500 mm on the curved wall: base poses",
                         f"ILP {i.distinct_bases()} ({ti:.1f} s), greedy {g.distinct_bases()} ({tg:.1f} s)",
                         f"{paper_bases}", f"cover {i.cover_size} at model error {i.model_error:.2f} m; "
                                           f"{len(i.base_pose)} visits, {i.pen_changes} pen changes "
                                           f"({i.color_mode}); IK-verified {100 * i.reachable_fraction:.0f} %, seams {i.seams}, "
                                           f"est. {i.estimated_time / 60:.1f} min at 20 % joint speed"))
            rows.append((f"Table II {1000 * width:.0f}×500 mm: pen-up travel before/after ordering",
                         f"{i.pen_up_length_input:.2f} m → {i.pen_up_length:.2f} m", "—",
                         f"pen-down {i.pen_down_length:.2f} m"))
        table2()


def _tick_poses(kind, grid):
    """Poses of one short line on a test wall, to cover the whole surface (universe 'surface')."""
    from ssk_cli.drawing.load import load_drawing
    from ssk_cli.drawing.sample import sample_strokes
    from ssk_cli.surface.canvas import make_canvas
    from ssk_cli.surface.load import mesh_to_surface
    from ssk_cli.surface.place import place
    from ssk_cli.surface.unwrap import unwrap

    v, f = make_canvas(kind, grid=grid)
    uv = unwrap(mesh_to_surface(v, f))
    svg = b'<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="10mm" viewBox="0 0 50 10"><path d="M0 5 H50" stroke="#000"/></svg>'
    return place(sample_strokes(load_drawing("line.svg", svg)), uv)


def bench_simulation(table: Table):
    rows = table.section("Simulation: impedance-controlled drawing in pybullet (issue 5)")
    from ssk_cli.sim.experiments import hemisphere_grid_experiment, surface_deviation_experiment

    @guarded(rows, "model error sweep")
    def sweep():
        for amplitude in (0.0, 0.02, 0.05):
            for controller in ("impedance", "position"):
                run = surface_deviation_experiment(amplitude, controller=controller)
                rows.append((f"{controller}, wall {100 * amplitude:.0f} cm off its model",
                             f"contact {100 * run.contact_ratio:.1f} %, force {run.force_mean:.2f} ± {run.force_std:.2f} N "
                             f"(max {run.force_max:.1f} N), longest ink gap {1000 * run.ink_gap_max:.1f} mm, "
                             f"ink p95 {1000 * run.ink_error_p95:.2f} mm",
                             "up to 5 cm handled (§VIII-D)" if amplitude else "2.5 N target",
                             f"{run.real_time_factor:.1f}× real time, {run.steps_per_second:,.0f} steps/s"))
    sweep()

    @guarded(rows, "hemisphere grid")
    def hemisphere():
        result = hemisphere_grid_experiment()
        rows.append(("hemisphere 7×7 grid, 3.5 % perturbation: aspect-ratio deviation",
                     f"{100 * result['aspect_deviation']:.1f} %", "3.0 %",
                     f"{result['cells_measured']} cells, Hausdorff {100 * result['hausdorff_relative']:.1f} %"))
        rows.append(("hemisphere 7×7 grid: corner-angle deviation", f"{100 * result['angle_deviation']:.1f} %",
                     "4.4 %", f"contact {100 * result['run'].contact_ratio:.1f} %"))
        run = result["run"]
        rows.append(("hemisphere 7×7 grid: force, longest ink gap",
                     f"{run.force_mean:.2f} ± {run.force_std:.2f} N (max {run.force_max:.1f} N), "
                     f"{1000 * run.ink_gap_max:.1f} mm", "—", "goals: max ≤ 10 N, std ≤ 0.5 N, gap ≤ 5 mm"))
    hemisphere()


def _wave_split_plan():
    """Two base visits 24 cm apart before a wave wall (8 cm deep, 1.2 m period), a horizontal and
    a diagonal stroke each split between them (the seam test of tests/unit/test_localize.py)."""
    from ssk_cli.sim import experiments as E

    wall = E.grid_surface(3.0, 2.0, centre=(0, 0, 1.0), cells=60, depth=lambda X, Z: 0.08 * np.cos(2 * np.pi * X / 1.2))
    poses = E.poses_on(wall, E.line_strokes([((-0.06, 0.013), (0.06, 0.013)), ((-0.03, -0.04), (0.03, 0.03))]))
    return E.split_plan(poses, [(-0.12, -0.72, np.pi / 2), (0.12, -0.72, np.pi / 2)], split_x=0.0), wall


def bench_localize(table: Table):
    rows = table.section("Re-localisation and seams (issue 16)")
    import subprocess
    import tempfile
    import warnings

    from ssk_cli.sim import localize as L
    from ssk_cli.sim.run import simulate

    plan, wall = _wave_split_plan()

    @guarded(rows, "ssk localize")
    def cli():
        rng = np.random.default_rng(7)
        inner, outer, errors = [], [], []
        with tempfile.TemporaryDirectory() as tmp, L.Scanner(wall.vertices, wall.faces) as scanner:
            A.save(plan, Path(tmp) / "plan.h5")
            for k in range(10):
                true = plan.base_pose[k % 2] + np.r_[rng.normal(0, 0.03, 2), np.radians(rng.normal(0, 2.0))]
                np.savetxt(Path(tmp) / "scan.xyz", scanner.scan(true, L.Sensor(), rng))
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "ssk_cli", "localize", str(Path(tmp) / "scan.xyz"),
                                str(Path(tmp) / "plan.h5"), "--base", str(k % 2), "-o", str(Path(tmp) / "p.json"), "-q"],
                               check=True, cwd=ROOT)
                outer.append(time.perf_counter() - t0)
                import json

                out = json.loads((Path(tmp) / "p.json").read_text())
                inner.append(out["time"])
                errors.append(1000 * float(np.hypot(*(np.array(out["pose"][:2]) - true[:2]))))
        rows.append(("registration of one scan (ICP inside `ssk localize`)",
                     f"p95 {np.percentile(inner, 95):.2f} s, max {max(inner):.2f} s", "—",
                     "10 scans of 21,600 readings (thinned to 4,000), σ 3 cm / 2° start error"))
        rows.append(("`ssk localize SCAN PLAN --base J` (whole command)",
                     f"p95 {np.percentile(outer, 95):.2f} s, max {max(outer):.2f} s", "—", "with Python start-up"))
        rows.append(("registered base position error", f"p95 {np.percentile(errors, 95):.3f} mm, max {max(errors):.3f} mm",
                     "—", "wave wall, 1 mm range noise"))
    cli()

    @guarded(rows, "seams")
    def seams():
        warnings.simplefilter("ignore")
        for loc in (False, True):
            worst = [simulate(plan, base_error=(0.03, 2.0), localize=loc, seed=s).seam_error_max for s in (0, 1, 2)]
            rows.append((f"seam misalignment, base error σ 3 cm / 2°, {'with' if loc else 'without'} localisation",
                         f"max {1000 * max(worst):.2f} mm (seeds 0-2: {', '.join(f'{1000 * w:.2f}' for w in worst)})",
                         "goal < 1 mm with", "2 visits, 2 seams, wave wall"))
    seams()


def bench_seeing(table: Table, repeats: int = 5):
    """`ssk view` and `ssk render` as a user runs them (CLI, defaults) on the golden artifacts."""
    import subprocess
    import tempfile

    rows = table.section("Seeing: ssk view (interactive HTML) and ssk render (PNG) (issue 14)")
    golden = ROOT / "tests" / "golden"
    for kind in ("uv", "poses", "plan", "run"):
        @guarded(rows, f"view {kind}")
        def one(kind=kind):
            with tempfile.TemporaryDirectory() as tmp:
                for command, out in (("view", "x.html"), ("render", "x.png")):
                    times = []
                    for _ in range(repeats):
                        t0 = time.perf_counter()
                        subprocess.run([sys.executable, "-m", "ssk_cli", command, str(golden / f"{kind}.h5"), "-o",
                                        str(Path(tmp) / out), "-q"], check=True)
                        times.append(time.perf_counter() - t0)
                    size = (Path(tmp) / out).stat().st_size / 1e6
                    rows.append((f"ssk {command} {kind}.h5 (golden)",
                                 f"p95 {np.percentile(times, 95):.2f} s, max {max(times):.2f} s", "—",
                                 f"{repeats} runs, {size:.1f} MB"
                                 + (" (4.8 MB of it plotly.js)" if command == "view" else "")))
        one()


SECTIONS = {"drawing": bench_drawing, "mapping": bench_mapping, "coverage": bench_coverage,
            "simulation": bench_simulation, "localize": bench_localize, "seeing": bench_seeing}
SECTIONS["localize_walls"] = __import__("bench_localize_walls").bench_localize_walls   # issue 16, own module
from benchmarks.bench_cover3d import bench_cover3d  # noqa: E402
SECTIONS["cover3d"] = bench_cover3d
SECTIONS["map_ratio"] = bench_map_ratio
SECTIONS["noisy_walls"] = bench_noisy_walls
SECTIONS["cloud_cli"] = __import__("bench_cloud_cli").bench_cloud_cli              # issue 10: `ssk surface` of a scan
SECTIONS["execution"] = __import__("bench_execution").bench_execution        # issue 12: benchmarks/bench_execution.py
SECTIONS["raster"] = __import__("bench_raster").bench_raster                 # issue 26: raster images to strokes
SECTIONS["cloud_big"] = __import__("bench_cloud_big").bench_cloud_big              # issue 23: 10 M-point scans
SECTIONS["scan_formats"] = __import__("bench_cloud_big").bench_scan_formats        # issue 23: E57/LAS/LAZ/PCD readers
SECTIONS["drawing_hostile"] = __import__("bench_drawing").bench_drawing_hostile  # issue 27: hatch/occlude worst cases
SECTIONS["vpype_speed"] = __import__("bench_drawing").bench_vpype_speed          # issue 24: ssk vs vpype through CLIs
SECTIONS["svg_oracle"] = __import__("bench_svg_oracle").bench_svg_oracle        # issue 24: resvg suite reference PNGs
SECTIONS["facade"] = __import__("bench_facade").bench_facade                 # issue 25: benchmarks/bench_facade.py
SECTIONS["map_facade"] = __import__("bench_cloud_big").bench_map_facade            # issue 23: facade-sized ssk map
SECTIONS["robot"] = __import__("bench_robot").bench_robot                    # issue 22: benchmarks/bench_robot.py
SECTIONS["robots"] = __import__("bench_robots").bench_robots                 # issue 22: benchmarks/bench_robots.py (the note figures)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", default=str(ROOT / "benchmarks" / "RESULTS.md"))
    parser.add_argument("--only", nargs="*", choices=sorted(SECTIONS), help="run only these sections")
    args = parser.parse_args()
    table = Table()
    t0 = time.perf_counter()
    for name, fn in SECTIONS.items():
        if args.only and name not in args.only:
            continue
        print(f"[bench] {name} ...", file=sys.stderr)
        fn(table)
    text = (f"# ssk benchmark results\n\nMachine: {machine()}\n\n"
            f"Made by `make bench` ({time.perf_counter() - t0:.0f} s in all). The paper's figures are from "
            f"its Tables II–IV and §VIII (an Intel i7-10 laptop, 16 GB, and the physical robot).\n\n"
            + table.markdown())
    A.write_atomic(args.output, text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
