"""The distortion report of every mesh in ../shared/data/mesh (issue 10): each is loaded as
``ssk map --fill-holes`` loads it, unwrapped with LSCM, and a square drawing a third of Ω's
smaller side is placed at Ω's centre; printed: the load's warnings (units, denoising), Ω, the
distortion over all of Ω and where the drawing lies, flipped faces, and the guard's verdict.

    python benchmarks/distortion_report.py [--method lscm]
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SHARED = Path(os.environ.get("SSK_SHARED", ROOT.parent / "shared")) / "data" / "mesh"


def square(size: float, per_side: int = 101):
    from ssk_cli import artifacts as A

    t = np.linspace(0.0, size, per_side)
    xy = np.concatenate([np.c_[t, 0 * t], np.c_[0 * t + size, t], np.c_[t[::-1], 0 * t + size], np.c_[0 * t, t[::-1]]])
    return A.Points(xy=xy, stroke=np.zeros(len(xy), int), pressure=np.ones(len(xy)), stroke_layer=np.zeros(1, int),
                    layer_color=["#000000"], tolerance=1e-4, max_spacing=0.01, width=size, height=size)


def short(message: str) -> str:
    return message.split(":")[0][:70]


HEADER = ("| mesh | load | Ω (m) | σ1/σ2 p95 all | area ratio p05–p95 all | flipped | where the drawing lies: "
          "σ1/σ2 p95, area ratio p05–p95 | guard |\n|---|---|---|---|---|---|---|---|")


def _one(path: Path, method: str) -> tuple[str, ...]:
    """The report's row (8 strings, as HEADER) of one mesh file."""
    from ssk_cli.errors import SskError
    from ssk_cli.surface.load import load_surface
    from ssk_cli.surface.place import place
    from ssk_cli.surface.unwrap import unwrap

    uv, where, verdict = None, "—", "ok"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            surface = load_surface(path.name, path.read_bytes(), fill_holes=True)
            uv = unwrap(surface, method=method)
            side = float(np.min(np.ptp(uv.uv, axis=0))) / 3.0
            poses = place(square(side), uv, chord_tol=1.0)
            where = (f"{poses.drawing_conformal_p95:.3f}, {poses.drawing_area_ratio_p05:.3f}–"
                     f"{poses.drawing_area_ratio_p95:.3f} ({side:.3g} m square)")
        except SskError as exc:
            verdict = "exit 2: " + str(exc)[:90]
    notes = [str(w.message) for w in caught]
    load = "; ".join(short(n) for n in notes if "distorted" not in n and "flips" not in n) or "—"
    guard = [n for n in notes if "distorted" in n or "flips" in n]
    if uv is not None:
        omega = f"{np.ptp(uv.uv[:, 0]):.3g} x {np.ptp(uv.uv[:, 1]):.3g}"
        stats = (f"{uv.conformal_p95:.3f}", f"{uv.area_ratio_p05:.3f}–{uv.area_ratio_p95:.3f}", f"{uv.flipped_faces}")
    else:
        omega, stats = "—", ("—", "—", "—")
    if verdict == "ok" and guard:
        verdict = "warns: " + "; ".join(g.split("(")[0].strip() for g in guard)
    return (f"{path.parent.name}/{path.name}", load, omega, *stats, where, verdict)


def table_rows(method: str = "lscm", folder: Path = SHARED) -> list[tuple[str, ...]]:
    """One row per mesh file under ``folder`` (its subfolders), sorted by path."""
    return [_one(path, method) for path in sorted(folder.glob("*/*"))
            if path.suffix.lower() in (".ply", ".obj", ".off", ".stl", ".glb", ".xyz")]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--method", default="lscm")
    args = parser.parse_args()
    print(HEADER)
    for row in table_rows(args.method):
        print("| " + " | ".join(row) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
