"""The golden pipeline: one small input per stage, each stage run by the real `ssk` command.

`make golden` (tests/golden/make_golden.py) runs every step on the golden inputs and stores the
outputs here; tests/cli/test_golden.py reruns each step *from the stored golden input of that
step* (so stages are checked one by one) and compares the result with the stored output within
the tolerances below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).resolve().parent

# (name, ssk arguments with {in:NAME} for golden inputs/outputs and {out} for the result, output file)
STEPS = [
    ("strokes_svg", ["strokes", "{in:inputs/golden.svg}", "-o", "{out}"], "strokes.h5"),
    ("strokes_pen", ["strokes", "{in:inputs/golden_pen.json}", "-o", "{out}"], "pen.strokes.h5"),
    ("sample", ["sample", "{in:strokes.h5}", "-o", "{out}"], "points.h5"),
    ("sample_pen", ["sample", "{in:pen.strokes.h5}", "-o", "{out}"], "pen.points.h5"),
    ("canvas", ["canvas", "column", "--grid", "40x20", "--bumps", "0.01", "--seed", "3", "-o", "{out}"], "wall.ply"),
    ("surface", ["surface", "{in:wall.ply}", "-o", "{out}"], "surface.h5"),
    ("unwrap", ["unwrap", "{in:surface.h5}", "-o", "{out}"], "uv.h5"),
    ("unwrap_projection", ["unwrap", "{in:surface.h5}", "--method", "projection", "-o", "{out}"], "uv_projection.h5"),
    ("place", ["place", "{in:points.h5}", "{in:uv.h5}", "-o", "{out}"], "poses.h5"),
    ("reach", ["reach", "--resolution", "0.1", "--z-range", "0.9,1.1", "--no-cache", "-o", "{out}"], "reach.h5"),
    ("cover", ["cover", "{in:poses.h5}", "--reach", "{in:reach.h5}", "--solver", "ilp", "--universe", "drawing",
               "--coverage", "slab", "--seed", "0", "-o", "{out}"], "plan.h5"),
    ("simulate", ["simulate", "{in:plan.h5}", "--seed", "0", "--speed", "0.08", "-o", "{out}"], "run.h5"),
]

# per-kind tolerances: (rtol, atol) for float datasets/attributes
TOLERANCE = {
    "strokes": (1e-9, 1e-12), "points": (1e-9, 1e-12), "surface": (1e-7, 1e-9), "uv": (1e-6, 1e-7),
    "poses": (1e-6, 1e-7), "reach": (1e-9, 1e-9), "plan": (1e-6, 1e-6),
}
# a physics run is compared by its metrics (pybullet's contact solver is not bit-stable across builds)
RUN_METRICS = {"contact_ratio": 0.03, "force_mean": 0.3, "force_std": 0.3, "ink_error_mean": 5e-4,
               "ink_error_p95": 1e-3, "surface_deviation": 1e-6}


def argv(step_args: list[str], out: Path, root: Path = GOLDEN) -> list[str]:
    result = []
    for a in step_args:
        if a == "{out}":
            result.append(str(out))
        elif a.startswith("{in:"):
            result.append(str(root / a[4:-1]))
        else:
            result.append(a)
    return result


def compare(kind_golden, kind_new, where: str = "") -> list[str]:
    """Differences between two artifacts beyond the kind's tolerances (empty = equal)."""
    from ssk_cli import artifacts as A

    g, n = kind_golden, kind_new
    problems: list[str] = []
    if g.schema != n.schema:
        return [f"{where}kind {n.schema} != golden {g.schema}"]
    if g.kind == "run":
        for name, tol in RUN_METRICS.items():
            if abs(getattr(g, name) - getattr(n, name)) > tol:
                problems.append(f"{where}{name} {getattr(n, name):.6g} vs golden {getattr(g, name):.6g} (tol {tol})")
        return problems
    rtol, atol = TOLERANCE.get(g.kind, (1e-9, 1e-12))
    for f in g.fields_by_role("dataset"):
        a, b = getattr(g, f.name), getattr(n, f.name)
        if a is None or b is None:
            if (a is None) != (b is None):
                problems.append(f"{where}{f.name}: present in one only")
            continue
        if f.metadata["dtype"] == "f":
            if a.shape != b.shape or not np.allclose(a, b, rtol=rtol, atol=atol):
                diff = np.abs(a - b).max() if a.shape == b.shape else "shape"
                problems.append(f"{where}{f.name}: differs (max {diff}, {a.shape} vs {b.shape})")
        elif f.metadata["dtype"] == "str":
            if list(a) != list(b):
                problems.append(f"{where}{f.name}: {b} != {a}")
        elif a.shape != b.shape or not np.array_equal(a, b):
            problems.append(f"{where}{f.name}: integer data differs ({a.shape} vs {b.shape})")
    for f in g.fields_by_role("attribute"):
        a, b = getattr(g, f.name), getattr(n, f.name)
        if isinstance(a, float):
            if not np.isclose(a, b, rtol=max(rtol, 1e-6), atol=max(atol, 1e-9)):
                problems.append(f"{where}@{f.name}: {b} vs golden {a}")
        elif a != b:
            problems.append(f"{where}@{f.name}: {b!r} vs golden {a!r}")
    for f in g.fields_by_role("group"):
        a, b = getattr(g, f.name), getattr(n, f.name)
        if a is not None and b is not None:
            problems += compare(a, b, where=f"{where}{f.name}/")
    assert isinstance(g, A.Artifact)
    return problems
