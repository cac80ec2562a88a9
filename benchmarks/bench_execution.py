"""Benchmark section `execution` (issue 12): a plan's execution in `simulate` on every example.

* time: the motion model's estimate (plan/motion.py, at the run's speed, γz and pen lift)
  beside the executed (simulated) time, goal within 10 %;
* quality: contact, force mean ± std and max, longest ink gap, ink p95, goals contact ≥ 99.5 %,
  std ≤ 0.5 N, max ≤ 10 N, gap ≤ 5 mm;
* margin: a 200 × 120 mm grid planned by `ssk cover` (default --model-error 0.05) on a small
  wave wall, simulated on walls 0-5 cm off the model (`--perturb`);
* speed: the demo's `ssk simulate` with the default --workers and with --workers 1: wall-clock
  real-time factor, and simulated seconds per CPU second of the command and its workers.

The examples: the Fig. 13 hemisphere (examples/hemisphere.py), the scanned column (`make demo`),
the flat-model grid on a wall 5 cm off it (§VIII-D) and the wave-wall grid.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOALS = "goals: contact ≥ 99.5 %, std ≤ 0.5 N, max ≤ 10 N, gap ≤ 5 mm"


def estimate(plan, run, speed: float) -> float:
    """The motion model's time (s) for ``plan`` executed as ``run`` was (at ``speed`` m/s, its
    γz and the deviation that sets a lift-less plan's pen lift), from the run's first row."""
    from ssk_cli.plan import motion as M
    from ssk_cli.robot.ik import robot_of_reach
    from ssk_cli.sim.execution import execution_motion

    m = execution_motion(plan, speed=speed, offset=run.pen_offset, deviation=run.surface_deviation)
    q = M.travel_configs(plan, m, run.first_run, seed=int(plan.seed), **robot_of_reach(plan.reach))
    return M.plan_timeline(plan, m, q, run.first_run).total


def quality(run) -> str:
    return (f"contact {100 * run.contact_ratio:.2f} %, force {run.force_mean:.2f} ± {run.force_std:.3f} N "
            f"(max {run.force_max:.2f} N), longest ink gap {1000 * run.ink_gap_max:.1f} mm, "
            f"ink p95 {1000 * run.ink_error_p95:.2f} mm")


def passes(run) -> bool:
    return (run.contact_ratio >= 0.995 and run.force_std <= 0.5 and run.force_max <= 10.0
            and run.ink_gap_max <= 0.005)


def _ssk(*args, cwd: Path) -> float:
    """Run `ssk ARGS` in ``cwd``; CPU seconds of it and its workers."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "ssk_cli", *args, "-q"], check=True, cwd=cwd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def wave_grid_plan(out: Path) -> Path:
    """The issue's failing case as a user makes it: a 200 × 120 mm grid (`ssk pattern grid
    --order 2`) on a small wave wall (1.2 × 1.6 m, 10 cm deep), `ssk cover` with its default
    --model-error; returns the plan's path."""
    _ssk("canvas", "wave", "--width", "1.2", "--height", "1.6", "--depth", "0.1", "-o", "wave.ply", cwd=out)
    _ssk("pattern", "grid", "--size", "0.2,0.12", "--order", "2", "-o", "grid.svg", cwd=out)
    _ssk("map", "wave.ply", "grid.svg", "--width", "0.2", "-o", "poses.h5", cwd=out)
    _ssk("reach", "--z-range", "0.5,1.5", "-o", "reach.h5", cwd=out)
    _ssk("cover", "poses.h5", "--reach", "reach.h5", "--seed", "0", "-o", "plan.h5", cwd=out)
    return out / "plan.h5"


def margin_rows(rows, out: Path, amplitudes=(0.0, 0.01, 0.02, 0.03, 0.04, 0.05)) -> None:
    from ssk_cli import artifacts as A

    plan_path = wave_grid_plan(out)
    plan = A.load(plan_path)
    for a in amplitudes:
        name = f"wave{int(round(100 * a))}.run.h5"
        t0 = time.perf_counter()
        try:
            _ssk("simulate", plan_path.name, "--perturb", f"{a:g}", "--seed", "0", "-o", name, cwd=out)
        except subprocess.CalledProcessError as exc:
            rows.append((f"wave grid, wall {100 * a:.0f} cm off (plan margin ±{100 * plan.model_error:.0f} cm)",
                         f"FAIL (exit {exc.returncode})", "up to 5 cm (§VIII-D)", ""))
            continue
        run = A.load(out / name)
        rows.append((f"wave grid, wall {100 * a:.0f} cm off (plan margin ±{100 * plan.model_error:.0f} cm)",
                     quality(run), "up to 5 cm (§VIII-D)",
                     f"{'pass' if passes(run) else 'FAIL'}; simulated {run.sim_time:.0f} s, estimate "
                     f"{estimate(plan, run, 0.05):.0f} s; {time.perf_counter() - t0:.0f} s wall"))


def example_rows(rows) -> None:
    from ssk_cli.sim.experiments import hemisphere_grid_experiment, surface_deviation_experiment

    for label, speed, make in (("hemisphere 7×7 grid, 3.5 % perturbation (Fig. 13)", 0.08,
                                lambda: hemisphere_grid_experiment()["run"]),
                               ("flat-model grid, wall 5 cm off (§VIII-D)", 0.05,
                                lambda: surface_deviation_experiment(0.05))):
        t0 = time.process_time()
        run = make()
        cpu = time.process_time() - t0
        est = estimate(run.plan, run, speed)
        rows.append((label, quality(run), GOALS, f"{'pass' if passes(run) else 'FAIL'}"))
        rows.append((f"{label}: estimate vs simulated", f"{est:.1f} s vs {run.sim_time:.1f} s "
                     f"({100 * (est / run.sim_time - 1):+.1f} %)", "—",
                     f"goal within 10 %; {run.sim_time / cpu:.1f}× per core ({cpu:.0f} CPU s)"))


def demo_rows(rows, out: Path, repeats: int = 2) -> None:
    """The demo (`make demo`: its plan and its simulate command line) and the speed."""
    from ssk_cli import artifacts as A

    subprocess.run([sys.executable, str(ROOT / "examples" / "demo.py"), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    plan = A.load(out / "plan.h5")
    command = ("simulate", "plan.h5", "--perturb", "0.02", "--seed", "0", "--speed", "0.06")
    run = A.load(out / "run.h5")
    est = estimate(plan, run, 0.06)
    rows.append(("scanned column (`make demo`), wall 2 cm off", quality(run), GOALS,
                 f"{'pass' if passes(run) else 'FAIL'}"))
    rows.append(("scanned column: estimate vs simulated", f"{est:.1f} s vs {run.sim_time:.1f} s "
                 f"({100 * (est / run.sim_time - 1):+.1f} %)", "—", "goal within 10 %"))
    for workers in (None, 1):
        walls, cores, steps = [], [], 0
        for k in range(repeats):
            extra = () if workers is None else ("--workers", str(workers))
            name = f"speed{workers}_{k}.run.h5"
            t0 = time.perf_counter()
            cpu = _ssk(*command, *extra, "-o", name, cwd=out)
            wall = time.perf_counter() - t0
            r = A.load(out / name)
            walls.append(r.sim_time / wall)
            cores.append(r.sim_time / cpu)
            steps = r.sim_time * 1000.0
        label = "default --workers" if workers is None else "--workers 1"
        rows.append((f"demo `ssk simulate`, {label}: real-time factor (wall clock)",
                     f"{min(walls):.1f}–{max(walls):.1f}×", "—",
                     f"{repeats} runs of {r.sim_time:.0f} s simulated ({steps:,.0f} steps); goal ≥ 10× (default)"))
        rows.append((f"demo `ssk simulate`, {label}: per core", f"{min(cores):.1f}–{max(cores):.1f}× "
                     f"({1 / max(cores):.3f}–{1 / min(cores):.3f} CPU s per simulated s)", "—",
                     f"{max(cores) * 1000:,.0f} steps per CPU s at best"))


def bench_execution(table) -> None:
    """The section's rows into ``table`` (benchmarks/run.py's Table)."""
    rows = table.section("Execution: time model, force quality, model-error margin and speed (issue 12)")
    for part, fn in (("examples", lambda: example_rows(rows)),
                     ("margin", lambda: margin_rows(rows, Path(tempfile.mkdtemp(prefix="ssk-bench-wave-")))),
                     ("demo", lambda: demo_rows(rows, Path(tempfile.mkdtemp(prefix="ssk-bench-exec-"))))):
        try:
            fn()
        except Exception as exc:                      # one failing part does not stop the others
            rows.append((f"{part}: could not run", f"{type(exc).__name__}: {exc}"[:200], "—", ""))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run import Table

    t = Table()
    bench_execution(t)
    print(t.markdown())
