"""``ssk simulate``: draw a plan in pybullet under Cartesian impedance control (paper §VII)."""

from __future__ import annotations

import os
import signal
import time
import warnings
from typing import Optional

import numpy as np
import typer

from .. import progress
from ..errors import SskWarning
from ..robot.options import RobotOptions
from ..sim.options import SimOptions
from .common import SEED, app, echo_err, finish, options_into, output_option, read_artifact, trusted_robot


@app.command()
@options_into(SimOptions, "options")
@options_into(RobotOptions, "robot_options")
def simulate(
    plan: str = typer.Argument(..., help="coverage plan (ssk.plan/1, .h5, from 'ssk cover') or '-' for stdin"),
    output: Optional[str] = output_option("output run (ssk.run/1); '-' or omitted = stdout when piped"),
    options: SimOptions = None,
    true_surface: Optional[str] = typer.Option(None, "--true-surface", metavar="SCAN",
                                               help="draw on this wall instead of the model: a mesh or scan "
                                                    "(.ply .obj .stl .off .glb, .xyz .npy) or an ssk.surface/1 "
                                                    "artifact; default: the plan's own surface"),
    robot_options: RobotOptions = None,
    seed: int = SEED,
):
    """Drive the base and draw every pen-down run under impedance control; record the ink (ssk.run/1)."""
    from .. import artifacts as A
    from ..sim.run import SimulationInterrupted, simulate as run_simulation
    from ..sim.scan import Sensor

    started = time.perf_counter()
    plan_art, plan_in = read_artifact(plan, A.Plan)
    trusted_robot(plan_art.reach, robot_options.robot, "the plan")
    cell = robot_options.cell(plan_art.reach.robot, plan_art.reach.tip_link)
    urdf = None if cell.builtin else cell.source
    inputs = [plan_in]
    wall = None
    if true_surface is not None:
        wall, wall_in = _read_wall(true_surface)
        inputs.append(wall_in)
    interrupted = None
    with progress.task("simulate", total=100, unit="% of the pen-down path") as task:
        try:
            run = run_simulation(plan_art, options, true_surface=wall, seed=seed, urdf=urdf,
                                 sensor=options.sensor(Sensor(pose=tuple(cell.scanner_pose))),
                                 progress=lambda fraction: task.update(int(100 * fraction)))
        except SimulationInterrupted as exc:
            run, interrupted = exc.run, exc.signum
    parameters = {**options.parameters(), "speed": options.draw_speed(plan_art), "true_surface": true_surface,
                  "sensor_pose": list(options.sensor(Sensor(pose=tuple(cell.scanner_pose))).pose),
                  "robot": cell.record(), "tip": cell.tip}
    if interrupted is not None:
        _write_partial(run, output, interrupted, inputs=inputs, parameters=parameters, seed=seed)
    if not (len(run.ink) and np.isfinite(run.ink_error_mean)):
        hint = (" (the position controller does not press toward a wall that is off its model: try "
                "--controller impedance)" if options.controller == "position" else "")
        warnings.warn(f"the pen never touched the wall while drawing: the run left no ink{hint}", SskWarning)
    finish(run, output, run_summary(run), inputs=inputs, parameters=parameters, seed=seed,
           started=started)


def _write_partial(run, output, signum: int, **provenance) -> None:
    """An interrupted run: the runs finished so far go to ``NAME.partial.h5`` beside ``-o NAME.h5``
    (:func:`common.partial_output`), never over ``NAME.h5`` (it may hold an earlier complete run);
    one line says where and the row to resume from; exit 128 + the signal."""
    from .common import partial_output

    word = "terminated" if signum == signal.SIGTERM else "interrupted"
    resume = f"resume with --from-run {run.next_run}"
    where = partial_output(output) if run.next_run > run.first_run else None
    if where is None:
        why = ("before any run was finished" if run.next_run <= run.first_run else
               "(the runs drawn so far are kept only with -o FILE)")
        echo_err(f"ssk: error: {word} {why}; no output was written; {resume}")
        raise typer.Exit(128 + signum)
    finish(run, where, "", quiet=True, **provenance)
    kept = f"; {output} is untouched" if os.path.lexists(output) else ""
    echo_err(f"ssk: error: {word}: runs {run.first_run}..{run.next_run - 1} drawn (complete = false) and written "
             f"to {where}{kept}; {resume}")
    raise typer.Exit(128 + signum)


def run_summary(run) -> str:
    """The one-line report of a run: contact, force, ink gap and error, speed."""
    mm = 1000.0
    if len(run.ink) and np.isfinite(run.ink_error_mean):
        ink_text = f"ink error {run.ink_error_mean * mm:.2f}/{run.ink_error_p95 * mm:.2f} mm mean/p95"
    else:
        ink_text = "no ink, so no ink error"
    return (f"{run.controller} run: contact {run.contact_ratio:.1%}, force {run.force_mean:.2f} ± "
            f"{run.force_std:.2f} N (max {run.force_max:.1f}), longest ink gap {run.ink_gap_max * mm:.1f} mm, "
            f"{ink_text}, wall deviation {run.surface_deviation * mm:.1f} mm, {run.real_time_factor:.1f}x real time"
            f"{_seam_summary(run)}")


def _seam_summary(run) -> str:
    """', seam error 0.21 mm (2 seams), localised: residual 0.8 mm, 0.3 s' or '' for a run without seams or localisation."""
    words = ""
    if run.seam_errors is not None and len(run.seam_errors):
        measured = int(np.isfinite(run.seam_errors).sum())
        total = len(run.seam_errors)
        if measured == 0:
            words += f", seam error not measured ({total} seams, no half inked near its split: see the ink gap)"
        else:
            unmeasured = f", {total - measured} not inked near the split" if measured < total else ""
            words += f", seam error {run.seam_error_max * 1000:.2f} mm ({total} seams{unmeasured})"
    if run.localized and run.localize_time_max > 0:
        words += (f", localised: residual {run.localize_residual_max * 1000:.2f} mm, "
                  f"{run.localize_time_max:.2f} s per visit")
        if run.localize_unconstrained:
            words += f", {run.localize_unconstrained} visits partly unconstrained"
    return words


def _read_wall(path: str):
    """(Surface, (name, bytes)) of --true-surface: an ssk surface artifact or a mesh/scan file."""
    from .. import artifacts as A
    from .common import read_input

    name, data = read_input(path)
    if data.startswith(A.HDF5_SIGNATURE):
        return A.read_artifact(path, A.Surface, data=data), (name, data)
    from ..surface.load import load_surface

    return load_surface(name, data), (name, data)
