"""Benchmark section: re-localisation per wall kind, and seam errors over base errors (issue 16).

Per wall kind, scans from the default mast scanner at base poses off the plan by σ 3 cm / 2°:
what the registration fixes (by the wall's shape, by its end, or not: kept from odometry), or
why it refuses; the registration time (wall clock and CPU, p95 and max) and residual. Then seam
misalignment of strokes split between two base visits, with and without localisation, over
σ 1 cm / 1°, 3 cm / 2° and 5 cm / 3°, on a wave wall and on a flat wall near its end.
"""

from __future__ import annotations

import re
import time
import warnings

import numpy as np

SCANS = 5
SEEDS = (0, 1)
ERRORS = ((0.01, 1.0), (0.03, 2.0), (0.05, 3.0))
FACING = np.array([0.0, -0.80, np.pi / 2])      # a base 80 cm before a wall at y ≈ 0, facing it


def _walls():
    """(name, vertices, faces, planned base pose) of each wall kind."""
    from ssk_cli.sim import experiments as E
    from ssk_cli.surface.canvas import KINDS, make_canvas

    def grid(width, depth=None, cells=60):
        w = E.grid_surface(width, 2.0, centre=(0.0, 0.0, 1.0), cells=cells, depth=depth)
        return w.vertices, w.faces

    wave = grid(3.0, lambda X, Z: 0.08 * np.cos(2 * np.pi * X / 1.2))
    half = grid(3.0, lambda X, Z: 0.6 - np.sqrt(np.maximum(0.36 - X ** 2, 0.0)))
    dome = grid(3.0, lambda X, Z: np.sqrt(np.maximum(6.25 - X ** 2 - (Z - 1.0) ** 2, 0.0)) - 2.5)
    return [("wave (8 cm deep, 1.2 m period)", *wave, FACING),
            ("half column (r 0.6 m) in a flat wall", *half, FACING),
            ("free-standing round column (r 0.4 m)", *E.round_column(), FACING),
            ("concave dome (r 2.5 m), 3 × 2 m patch", *dome, FACING),
            ("plane, its end 40 cm beside the base", *grid(3.0, cells=30), np.array([1.1, -0.80, np.pi / 2])),
            ("plane 8 m wide, ends out of view", *grid(8.0, cells=40), FACING),
            ("corrugated sheet, 5 cm period, 1 cm deep", *E.corrugated_wall(period=0.05), FACING)] + [
            (f"`ssk canvas {kind}` (Table IV size), 75 cm before it", *make_canvas(kind), np.array([0.0, -0.75, np.pi / 2]))
            for kind in KINDS]


def _outcome(loc) -> str:
    by_edge = loc.fixed_by.count("edge")
    words = f"{int(loc.constrained.sum())}/3 fixed" + (f" ({by_edge} by the wall's end)" if by_edge else "")
    if not loc.constrained.all():           # the axis to 0.1 m: one outcome, not one per scan
        free = re.sub(r"[+-]\d+\.\d+", lambda m: f"{round(float(m.group()), 1) + 0.0:+.1f}", loc.describe_unconstrained())
        words += f"; {free} kept from odometry"
    return words


def _refusal(message: str) -> str:
    if "equally well" in message:
        return "refused: matches two poses equally (" + message.split("poses ")[1].split(" (residual")[0] + ")"
    return "refused: " + message.split(":")[0]


def _scan_rows(rows):
    from ssk_cli.errors import LocalizationError
    from ssk_cli.sim import localize as L

    for name, V, F, planned in _walls():
        model = L.WallModel(V, F)
        rng = np.random.default_rng(5)
        walls, cpus, residuals, errors, outcomes = [], [], [], [], []
        with L.Scanner(V, F) as scanner:
            for _ in range(SCANS):
                true = planned + np.r_[rng.normal(0, 0.03, 2), np.radians(rng.normal(0, 2.0))]
                points = scanner.scan(true, L.Sensor(), rng)
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    loc = L.register(points, model, planned, odometry=(0.03, 2.0))
                except LocalizationError as exc:
                    outcomes.append(_refusal(str(exc)))
                    continue
                finally:
                    walls.append(time.perf_counter() - t0)
                    cpus.append(time.process_time() - c0)
                outcomes.append(_outcome(loc))
                residuals.append(loc.residual_rms)
                fixed = loc.constrained.all()
                errors.append(float(np.hypot(*(loc.pose[:2] - true[:2]))) if fixed else np.nan)
        kinds = sorted(set(outcomes), key=lambda k: -outcomes.count(k))
        err = [e for e in errors if np.isfinite(e)]
        note = (" / ".join(f"{outcomes.count(k)}×: {k}" for k in kinds)
                + (f"; pose error max {1000 * max(err):.2f} mm where fixed" if err else "")
                + (f"; residual max {1000 * max(residuals):.2f} mm" if residuals else ""))
        rows.append((f"registration, {name}", f"p95 {np.percentile(walls, 95):.2f} s, max {max(walls):.2f} s "
                     f"(CPU p95 {np.percentile(cpus, 95):.2f} s)", "goal < 1 s", note))


def _floor_row(rows):
    """The mount 1 cm lower and 1° more pitched than declared; the base 1.5 m from a wave wall."""
    from ssk_cli.sim import experiments as E
    from ssk_cli.sim import localize as L

    w = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=60, depth=lambda X, Z: 0.08 * np.cos(2 * np.pi * X / 1.2))
    planned = np.array([0.0, -1.5, np.pi / 2])
    true = planned + [0.031, -0.022, np.radians(2.0)]
    real = L.Sensor(pose=(-0.30, 0.0, 1.59, 0.0, 0.35 + np.radians(1.0), 0.0))
    out = {}
    for floor in (True, False):
        with L.Scanner(w.vertices, w.faces, floor=floor) as scanner:
            loc = L.register(scanner.scan(true, real, np.random.default_rng(0)), L.WallModel(w.vertices, w.faces), planned)
        out[floor] = 1000 * float(np.hypot(*(loc.pose[:2] - true[:2])))
    rows.append(("mount 1 cm low and 1° more pitched than declared: pose error with / without the floor in view",
                 f"{out[True]:.2f} / {out[False]:.2f} mm", "—", "the floor gives the sensor's height and tilt"))


def _mm(metres: float, digits: int) -> str:
    """'0.36 mm', or why there is no figure: a seam whose halves are not both inked near the split."""
    return f"{1000 * metres:.{digits}f} mm" if np.isfinite(metres) else "not measured (a half not inked near the split)"


def _seam_rows(rows):
    from ssk_cli.sim import experiments as E
    from ssk_cli.sim.run import simulate

    wave = E.grid_surface(3.0, 2.0, centre=(0, 0, 1.0), cells=60, depth=lambda X, Z: 0.08 * np.cos(2 * np.pi * X / 1.2))
    flat = E.grid_surface(3.0, 2.0, centre=(0, 0, 1.0), cells=30)
    plans = {"wave": E.split_plan(E.poses_on(wave, E.line_strokes([((-0.06, 0.013), (0.06, 0.013)),
                                                                   ((-0.03, -0.04), (0.03, 0.03))])),
                                  [(-0.12, -0.72, np.pi / 2), (0.12, -0.72, np.pi / 2)], split_x=0.0),
             "flat, 40 cm from its end": E.split_plan(
                 E.poses_on(flat, E.line_strokes([((1.04, 0.013), (1.16, 0.013)), ((1.07, -0.04), (1.13, 0.03))])),
                 [(0.98, -0.72, np.pi / 2), (1.22, -0.72, np.pi / 2)], split_x=1.1)}
    warnings.simplefilter("ignore")
    for name, plan in plans.items():
        for sxy, syaw in ERRORS:
            worst, times = {}, []
            for loc in (False, True):
                runs = [simulate(plan, base_error=(sxy, syaw), localize=loc, seed=s) for s in SEEDS]
                errs = np.array([r.seam_error_max for r in runs])
                worst[loc] = float(np.nanmax(errs)) if np.isfinite(errs).any() else float("nan")
                if loc:
                    times = [r.localize_time_max for r in runs]
                    resid = max(r.localize_residual_max for r in runs)
                    free = sum(r.localize_unconstrained for r in runs)
            rows.append((f"seam error, {name} wall, σ {100 * sxy:.0f} cm / {syaw:.0f}°",
                         f"{_mm(worst[True], 2)} with, {_mm(worst[False], 1)} without localisation",
                         "goal < 1 mm with (σ 3 cm / 2°)",
                         f"max over seeds {SEEDS[0]}-{SEEDS[-1]}, 2 visits, 2 seams; registration max "
                         f"{max(times):.2f} s (wall clock), residual max {1000 * resid:.2f} mm, {free} visits partly unconstrained"))


def bench_localize_walls(table):
    """The section's rows (see the module docstring)."""
    rows = table.section("Re-localisation per wall kind; seams over base errors (issue 16)")
    for part in (_scan_rows, _floor_row, _seam_rows):
        try:
            part(rows)
        except Exception as exc:  # a failing part is reported, not fatal
            rows.append((part.__name__.strip("_"), "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
