"""Print the paper-style tables from the artifacts the examples Makefile made.

Usage: python report.py table2|table3|table4 OUT_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ssk_cli import artifacts as A  # noqa: E402
from ssk_cli.surface.measure import straight_stroke_stretch  # noqa: E402


def grid_side_error(poses: A.Poses) -> float:
    """Worst stretch of a grid side (27 mm windows, 4 grid cells) on the wall."""
    return straight_stroke_stretch(poses, window=0.027)


def table3(out: Path) -> None:
    paper = {"grid": (95, 6930, "384 x 216"), "arrowhead": (12, 2360, "432 x 216"), "snowflake": (12, 4128, "384 x 192")}
    print("Table III (fractal curves on the bumpy pillar scan, radius 0.35 m; paper's mapping time 635 / 308 / 523 s)")
    print(f"{'drawing':<10} {'size mm':>10} {'strokes':>8} {'points':>8} {'poses':>7}  "
          f"{'worst side error: conformal':>28} {'projection':>11}")
    for kind, (p_strokes, p_points, p_size) in paper.items():
        pts = A.load(out / f"{kind}.points.h5")
        conformal = A.load(out / f"{kind}.pillar.poses.h5")
        projection = A.load(out / f"{kind}.pillar-projection.poses.h5")
        size = f"{1000 * pts.width:.0f} x {1000 * pts.height:.0f}"
        if kind == "grid":   # only the grid has straight sides to measure
            errors = f"{100 * grid_side_error(conformal):27.2f}% {100 * grid_side_error(projection):10.2f}%"
        else:
            errors = f"{'n/a':>28} {'n/a':>11}"
        print(f"{kind:<10} {size:>10} {len(pts.stroke_layer):>8} {len(pts.xy):>8} {len(conformal.position):>7}  "
              f"{errors}")
        print(f"{'  paper':<10} {p_size:>10} {p_strokes:>8} {p_points:>8}")
    for method in ("", ".projection"):
        uv = A.load(out / f"pillar{method}.uv.h5")
        print(f"pillar{method or '.lscm'} Ω: σ1/σ2 median {uv.conformal_median:.5f} p95 {uv.conformal_p95:.5f}, "
              f"area ratio p05–p95 {uv.area_ratio_p05:.3f}–{uv.area_ratio_p95:.3f}")
    print("(paper: projection mapping lengthens the grid sides by more than 20 % in the worst case; "
          "n/a: the curve has no straight sides to measure)")


def table2(out: Path) -> None:
    print("Table II (large drawings on the curved wall)")
    print(f"{'drawing':<22} {'ILP base poses':>15} {'greedy':>7} {'paper':>6} {'pen-down m':>11} {'est. min':>9}")
    for name, paper in (("wide2000", 5), ("wide1187", 3)):
        ilp = A.load(out / f"{name}.curved.plan.h5")
        greedy = A.load(out / f"{name}.curved.greedy.plan.h5")
        size = f"{1000 * ilp.poses.width:.0f} x {1000 * ilp.poses.height:.0f} mm"
        print(f"{size:<22} {ilp.distinct_bases():>15} {greedy.distinct_bases():>7} {paper:>6} "
              f"{ilp.pen_down_length:>11.2f} {ilp.estimated_time / 60:>9.1f}")
    reach = ilp.reach
    print(f"(the counts follow this robot model's coverage circle C, radius {reach.coverage_radius:.2f} m at "
          f"{reach.coverage_offset:.2f} m from the base, from its reach map; the paper bounds only the first rows "
          f"of its map (Fig. 6) and does not give its C's radius, so its 5 and 3 need not match)")


def table4(out: Path) -> None:
    paper = {"column": (98, 96, 2.674), "wave": (194, 192, 8.677), "curved": (752, 750, 378.241)}
    print("Table IV (set cover of the whole surface inside the reach slab)")
    print(f"{'surface':<8} {'V':>5} {'F':>5} {'greedy':>7} {'ILP':>5} {'gap':>6} {'lower bound':>12}  paper greedy time")
    for name, (pv, pf, pt) in paper.items():
        g = A.load(out / f"t4-{name}.greedy.h5")
        i = A.load(out / f"t4-{name}.ilp.h5")
        surf = g.poses.surface
        print(f"{name:<8} {len(surf.vertices):>5} {len(surf.faces):>5} {g.cover_size:>7} {i.cover_size:>5} "
              f"{i.optimality_gap:>6.3f} {i.lower_bound:>12}  {pt:.3f} s (paper V={pv}, F={pf})")
    print("(greedy/ILP = base poses covering the whole wall inside the slab; set-cover times are in benchmarks/RESULTS.md)")


if __name__ == "__main__":
    which, out = sys.argv[1], Path(sys.argv[2] if len(sys.argv) > 2 else "out")
    {"table2": table2, "table3": table3, "table4": table4}[which](out)
