"""Oracle for the SVG reader: ssk's centrelines against a browser-grade reference rendering.

The resvg test suite (RazrFalcon/resvg-test-suite, MIT; copied to
``../shared/data/svg/conformance/resvg_suite``, see its README) gives for every test an SVG and
resvg's reference PNG. For each test this script reads the SVG with ssk's own reader (defaults:
``--fills outline --clip page --text hershey``), samples the strokes densely (< ½ px apart) and
marks the pixels the centrelines cross on the reference's pixel grid (the page's px scaled to the
PNG size). Against the reference's painted pixels (alpha > 0.25):

* ``stray`` — the share of ssk's ink pixels farther than ``TOL_PX`` from any painted pixel
  ("ink where the reference shows nothing");
* ``missed`` — the share of the reference's edge pixels (painted pixels with an unpainted
  4-neighbour, and colour edges: a jump of more than 25 % between neighbours) farther than
  ``TOL_PX`` from ssk's ink ("reference edges missed").

A pen draws centrelines, so for ``missed`` the tolerance grows to half the widest
``stroke-width`` written in the file (plus 1.5 px): the two edges of a thick stroke are found by
its centreline. A test ssk refuses
scores stray 0, missed 1 (unless the reference is empty). Share of tests "with ink where nothing
shows": stray > ``STRAY_BAD``; "with edges missed": missed > ``MISSED_BAD``.

Run: ``python benchmarks/bench_svg_oracle.py [--categories structure masking shapes] [--json out]``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SSK_SHARED", ROOT.parent / "shared")) / "data"
SUITE = SHARED / "svg" / "conformance" / "resvg_suite"
sys.path.insert(0, str(ROOT))

TOL_PX = 3.0
STRAY_BAD = 0.05
MISSED_BAD = 0.20
ALPHA = 0.25


def reference_masks(png: Path) -> tuple[np.ndarray, np.ndarray]:
    """(painted, edges): boolean (H, W) masks of the reference PNG."""
    from PIL import Image

    im = np.asarray(Image.open(png).convert("RGBA"), dtype=float) / 255.0
    alpha = im[..., 3]
    painted = alpha > ALPHA
    # premultiplied colour on white: what a viewer shows
    rgb = im[..., :3] * alpha[..., None] + (1.0 - alpha[..., None])
    edges = np.zeros_like(painted)
    for axis in (0, 1):
        for shift in (1, -1):
            other_p = np.roll(painted, shift, axis=axis)
            other_c = np.roll(rgb, shift, axis=axis)
            jump = np.abs(rgb - other_c).max(axis=-1) > 0.25
            edges |= painted & (~other_p | jump)
    edges[0, :] = edges[-1, :] = edges[:, 0] = edges[:, -1] = False   # roll wrap-around
    edges |= painted & False
    return painted, edges


def ink_mask(strokes, shape: tuple[int, int]) -> np.ndarray:
    """Pixels (H, W) crossed by the strokes' centrelines, on the page scaled to ``shape``."""
    from ssk_cli.drawing.sample import evaluate

    h_px, w_px = shape
    sx, sy = w_px / strokes.width, h_px / strokes.height
    seg = strokes.segments
    ink = np.zeros(shape, dtype=bool)
    if not len(seg):
        return ink
    poly = np.linalg.norm(np.diff(seg, axis=1) * [sx, sy], axis=2).sum(axis=1)
    n = np.clip(np.ceil(poly * 2.0).astype(np.int64) + 1, 2, 20000)
    owner = np.repeat(np.arange(len(seg)), n)
    start = np.repeat(np.cumsum(n) - n, n)
    t = (np.arange(int(n.sum())) - start) / np.repeat(n - 1, n)
    pts = evaluate(seg[owner], t[:, None])[:, 0]
    col = np.floor(pts[:, 0] * sx).astype(np.int64)
    row = np.floor((strokes.height - pts[:, 1]) * sy).astype(np.int64)
    ok = (col >= 0) & (col < w_px) & (row >= 0) & (row < h_px)
    ink[row[ok], col[ok]] = True
    return ink


def score(svg: Path, *, options: dict | None = None) -> dict:
    """stray and missed shares of one test (see the module doc), and what ssk said."""
    from scipy.ndimage import distance_transform_edt

    from ssk_cli.drawing.load import load_drawing
    from ssk_cli.errors import SskError

    painted, edges = reference_masks(svg.with_suffix(".png"))
    out = {"test": str(svg.relative_to(SUITE)), "error": None, "warnings": []}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            strokes = load_drawing(svg.name, svg.read_bytes(), **(options or {}))
        out["warnings"] = [str(w.message)[:200] for w in caught]
        ink = ink_mask(strokes, painted.shape)
    except SskError as exc:
        out["error"] = str(exc)[:200]
        ink = np.zeros_like(painted)
    except Exception as exc:            # a crash is a finding too: report, do not stop
        out["error"] = f"CRASH {type(exc).__name__}: {exc}"[:200]
        ink = np.zeros_like(painted)
    n_ink, n_edge = int(ink.sum()), int(edges.sum())
    if n_ink:
        far = distance_transform_edt(~painted) > TOL_PX if painted.any() else np.ones_like(ink)
        out["stray"] = float((ink & far).sum() / n_ink)
    else:
        out["stray"] = 0.0
    if n_edge:
        far = distance_transform_edt(~ink) > max(TOL_PX, 0.5 * _widest_stroke(svg) * painted.shape[1] / 200.0 + 1.5) if n_ink else np.ones_like(ink)
        out["missed"] = float((edges & far).sum() / n_edge)
    else:
        out["missed"] = 0.0
    return out


_WIDTH_RE = re.compile(r"stroke-width\s*[:=]\s*[\"']?\s*([0-9.]+)")


def _widest_stroke(svg: Path) -> float:
    """Widest stroke-width written in the file, user units (most suite files are 200 units
    wide on a 200 px reference)."""
    widths = [float(w) for w in _WIDTH_RE.findall(svg.read_text(errors="replace")) if w.count(".") <= 1 and w != "."]
    return max(widths, default=1.0)


def tests(categories: list[str]) -> list[Path]:
    out = []
    for c in categories:
        out += sorted(p for p in (SUITE / c).rglob("*.svg") if p.with_suffix(".png").exists())
    return out


def summarise(results: list[dict]) -> dict:
    stray = np.array([r["stray"] for r in results])
    missed = np.array([r["missed"] for r in results])
    return {"tests": len(results), "with_stray": float((stray > STRAY_BAD).mean()),
            "with_missed": float((missed > MISSED_BAD).mean()),
            "median_stray": float(np.median(stray)), "median_missed": float(np.median(missed)),
            "mean_stray": float(stray.mean()), "mean_missed": float(missed.mean()),
            "refused": sum(r["error"] is not None and not r["error"].startswith("CRASH") for r in results),
            "crashed": sum(r["error"] is not None and r["error"].startswith("CRASH") for r in results)}


def bench_svg_oracle(table) -> None:
    """benchmarks/run.py section ``svg_oracle``."""
    rows = table.section("SVG oracle: ssk centrelines vs resvg reference renderings (issue 24)")
    if not SUITE.exists():
        rows.append(("resvg suite", "skipped", "", f"{SUITE} absent"))
        return
    for cats in (["structure"], ["masking"], ["shapes"], ["structure", "masking", "shapes"],
                 ["painting"], ["text"]):
        s = summarise([score(p) for p in tests(cats)])
        rows.append((f"{'+'.join(cats)} ({s['tests']} tests)",
                     f"{s['with_stray']:.1%} with ink where nothing shows, {s['with_missed']:.1%} "
                     f"with edges missed", "—",
                     f"medians {s['median_stray']:.1%} / {s['median_missed']:.1%}; "
                     f"{s['refused']} refused, {s['crashed']} crashed; tolerance {TOL_PX:g} px"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--categories", nargs="*", default=["structure", "masking", "shapes"])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--worst", type=int, default=15)
    args = ap.parse_args()
    if not SUITE.exists():
        sys.exit(f"{SUITE} absent")
    results = [score(p) for p in tests(args.categories)]
    for cat in sorted({r["test"].split("/")[0] + "/" + r["test"].split("/")[1] for r in results}):
        mine = [r for r in results if r["test"].startswith(cat + "/")]
        s = summarise(mine)
        print(f"{cat:34s} {s['tests']:4d}  stray>{STRAY_BAD:.0%}: {s['with_stray']:6.1%}  "
              f"missed>{MISSED_BAD:.0%}: {s['with_missed']:6.1%}  refused {s['refused']} crashed {s['crashed']}")
    s = summarise(results)
    print(json.dumps(s, indent=1))
    worst = sorted(results, key=lambda r: -(r["stray"] + r["missed"]))[:args.worst]
    for r in worst:
        print(f"  {r['stray']:5.1%} {r['missed']:5.1%} {r['test']}  {r['error'] or ''}")
    if args.json:
        args.json.write_text(json.dumps({"summary": s, "results": results}, indent=1))


if __name__ == "__main__":
    main()
