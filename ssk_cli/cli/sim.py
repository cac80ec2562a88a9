"""``ssk simulate``: draw a plan in pybullet under Cartesian impedance control (paper §VII)."""

from __future__ import annotations

import time
import warnings
from typing import Optional

import numpy as np
import typer

from .. import progress
from ..errors import SskWarning
from ..robot.options import RobotOptions
from .common import (DEBUG, QUIET, SEED, SENSOR_POSE, app, echo_err, finish, options_into, output_option, params,
                     parse_floats,
                     parse_sensor_pose, read_artifact)


@app.command()
@options_into(RobotOptions, "robot_options")
def simulate(
    plan: str = typer.Argument(..., help="coverage plan (ssk.plan/1, .h5, from 'ssk cover') or '-' for stdin"),
    output: Optional[str] = output_option("output run (ssk.run/1); '-' or omitted = stdout when piped"),
    controller: str = typer.Option("impedance", "--controller", metavar="impedance|position",
                                   help="impedance: Cartesian impedance in torque mode (paper §VII); position: "
                                        "the naive baseline (IK joint targets pressed into the model wall); "
                                        "default impedance"),
    force_feedback: bool = typer.Option(True, "--force-feedback/--no-force-feedback",
                                        help="impedance: also track the target force with an integral term on "
                                             "the measured contact force, so model error does not change it "
                                             "(beyond the paper); --no-force-feedback = Eq. 7 alone; default on"),
    force: float = typer.Option(2.5, "--force", metavar="N",
                                help="target pen force, newtons (= k_z * gamma_z, Eq. 7); default 2.5"),
    speed: Optional[float] = typer.Option(None, "--speed", metavar="M/S",
                                          help="pen speed along the path, m/s; default: the plan's drawing "
                                               "speed ('ssk cover --speed', 0.05 for older plans)"),
    offset: float = typer.Option(0.08, "--offset", metavar="M",
                                 help="gamma_z: depth of the virtual target beyond the modelled surface, metres "
                                      "(Eq. 7); larger tolerates larger model error; default 0.08"),
    perturb: float = typer.Option(0.0, "--perturb", metavar="M",
                                  help="draw on the model moved along its normals by a smooth random field of "
                                       "this largest amplitude, metres (seeded by --seed); default 0 = the model"),
    true_surface: Optional[str] = typer.Option(None, "--true-surface", metavar="SCAN",
                                               help="draw on this wall instead of the model: a mesh or scan "
                                                    "(.ply .obj .stl .off .glb, .xyz .npy) or an ssk.surface/1 "
                                                    "artifact; default: the plan's own surface"),
    base_error: Optional[str] = typer.Option(None, "--base-error", metavar="XY,YAW",
                                             help="stop each base visit off its plan as odometry would: standard "
                                                  "deviations of the error in x and y (metres) and yaw (degrees), "
                                                  "drawn per visit from --seed; default none"),
    localize: bool = typer.Option(True, "--localize/--no-localize",
                                  help="at each base visit re-register the base against the wall model from a "
                                       "simulated scan (sensor on the robot, see docs/real-robot.md) and draw from "
                                       "that pose; --no-localize = trust odometry; default on"),
    sensor_pose: Optional[str] = SENSOR_POSE,
    robot_options: RobotOptions = None,
    seed: int = SEED,
    rate: float = typer.Option(1000.0, "--rate", metavar="HZ",
                               help="physics and control rate, Hz, 400..10000; default 1000 (measured: "
                                    "below 400 Hz the pen bounces off; 500 Hz is twice as fast and holds a "
                                    "flat wall but loses contact on a 5 cm-bumpy one)"),
    gui: bool = typer.Option(False, "--gui", help="show the pybullet GUI when a display exists (else DIRECT)"),
    from_run: int = typer.Option(0, "--from-run", metavar="N", min=0,
                                 help="resume at row N of the plan's sequence (0-based; an interrupted run "
                                      "names its row); default 0"),
    workers: int = typer.Option(2, "--workers", metavar="N", min=1, max=64,
                                help="processes drawing base visits in parallel (the run is the same for any "
                                     "number); default 2"),
    no_check: bool = typer.Option(False, "--no-check",
                                  help="skip the IK check of every pose before simulating"),
    quiet: bool = QUIET,
    debug: bool = DEBUG,
):
    """Drive the base and draw every pen-down run under impedance control; record the ink (ssk.run/1)."""
    from .. import artifacts as A
    from ..errors import UsageError
    from ..sim.scan import Sensor
    from ..sim.run import SimulationInterrupted, check_simulate_options, simulate as run_simulation

    started = time.perf_counter()
    controller = controller.lower()
    check_simulate_options(controller=controller, force=force, speed=0.05 if speed is None else speed,
                           offset=offset, perturb=perturb, rate=rate, true_surface=true_surface)
    errors = parse_floats(base_error, 2, "--base-error") or (0.0, 0.0)
    if errors[0] < 0 or errors[1] < 0:
        raise UsageError(f"--base-error wants standard deviations >= 0 (metres, degrees), got '{base_error}'")
    plan_art, plan_in = read_artifact(plan, A.Plan)
    cell = robot_options.cell(plan_art.reach.robot, plan_art.reach.tip_link)
    urdf = None if not robot_options.given() or cell.builtin else cell.source
    mount = parse_sensor_pose(sensor_pose, cell.scanner_pose)
    if speed is None:
        speed = float(plan_art.draw_speed) if plan_art.draw_speed > 0 else 0.05
    inputs = [plan_in]
    wall = None
    if true_surface is not None:
        wall, wall_in = _read_wall(true_surface)
        inputs.append(wall_in)
    interrupted = None
    with progress.task("simulate", total=100, unit="% of the pen-down path") as task:
        try:
            run = run_simulation(plan_art, controller=controller, force=force, speed=speed, perturb=perturb,
                                 true_surface=wall, seed=seed, rate=rate, gui=gui, progress=lambda fraction: task.update(int(100 * fraction)), offset=offset,
                                 check=not no_check, force_feedback=force_feedback, from_run=from_run,
                                 workers=workers, base_error=errors, localize=localize,
                                 sensor=Sensor(pose=mount), urdf=urdf)
        except SimulationInterrupted as exc:
            run, interrupted = exc.run, exc.signum
    parameters = params(controller=controller, force=force, speed=speed, offset=offset, perturb=perturb,
                        true_surface=true_surface, rate=rate, force_feedback=force_feedback, from_run=from_run,
                        base_error=list(errors), localize=localize, sensor_pose=list(mount), robot=cell.record(),
                        tip=cell.tip)
    if interrupted is not None:
        if output is None or output == "-":
            echo_err(f"ssk: error: interrupted; no output was written (the runs drawn so far are kept only "
                     f"with -o FILE); resume with --from-run {run.next_run}")
            raise typer.Exit(128 + interrupted)
        finish(run, output, f"interrupted: runs {run.first_run}..{run.next_run - 1} drawn (complete = false); "
               f"resume with --from-run {run.next_run}", inputs=inputs, parameters=parameters, seed=seed,
               quiet=False, started=started)
        raise typer.Exit(128 + interrupted)
    if not (len(run.ink) and np.isfinite(run.ink_error_mean)):
        hint = (" (the position controller does not press toward a wall that is off its model: try "
                "--controller impedance)" if controller == "position" else "")
        warnings.warn(f"the pen never touched the wall while drawing: the run left no ink{hint}", SskWarning)
    finish(run, output, run_summary(run), inputs=inputs, parameters=parameters, seed=seed, quiet=quiet,
           started=started)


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
