"""``ssk simulate``: draw a plan in pybullet under Cartesian impedance control (paper §VII)."""

from __future__ import annotations

import sys
import time
import warnings
from typing import Optional

import numpy as np
import typer

from ..errors import SskWarning
from .common import DEBUG, QUIET, SEED, app, finish, output_option, params, progress_enabled, read_artifact


@app.command()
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
    speed: float = typer.Option(0.05, "--speed", metavar="M/S",
                                help="pen speed along the path, m/s; default 0.05"),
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
    seed: int = SEED,
    rate: float = typer.Option(1000.0, "--rate", metavar="HZ",
                               help="physics and control rate, Hz, 400..10000; default 1000 (measured: "
                                    "below 400 Hz the pen bounces off; 500 Hz is twice as fast and holds a "
                                    "flat wall but loses contact on a 5 cm-bumpy one)"),
    gui: bool = typer.Option(False, "--gui", help="show the pybullet GUI when a display exists (else DIRECT)"),
    no_check: bool = typer.Option(False, "--no-check",
                                  help="skip the IK check of every pose before simulating"),
    quiet: bool = QUIET,
    debug: bool = DEBUG,
):
    """Drive the base and draw every pen-down run under impedance control; record the ink (ssk.run/1)."""
    from .. import artifacts as A
    from ..errors import UsageError
    from ..sim.run import CONTROLLERS, simulate as run_simulation

    started = time.perf_counter()
    controller = controller.lower()
    if controller not in CONTROLLERS:
        raise UsageError(f"--controller must be impedance or position, got '{controller}'")
    if not perturb >= 0:
        raise UsageError(f"--perturb must be a length >= 0 in metres, got {perturb:g}")
    if not force > 0 or force > 50:
        raise UsageError(f"--force must be above 0 and at most 50 N, got {force:g}")
    if not 0 < speed <= 0.5:
        raise UsageError(f"--speed must be above 0 and at most 0.5 m/s, got {speed:g}")
    if not 0 < offset <= 0.5:
        raise UsageError(f"--offset must be above 0 and at most 0.5 m, got {offset:g}")
    if not 400 <= rate <= 10000:
        raise UsageError(f"--rate must be between 400 and 10000 Hz (the pen bounces off the wall at lower "
                         f"rates), got {rate:g}")
    if perturb > 0 and true_surface is not None:
        raise UsageError("give either --perturb or --true-surface, not both")
    plan_art, plan_in = read_artifact(plan, A.Plan)
    inputs = [plan_in]
    wall = None
    if true_surface is not None:
        wall, wall_in = _read_wall(true_surface)
        inputs.append(wall_in)
    progress = _print_progress if progress_enabled() and not quiet else None

    run = run_simulation(plan_art, controller=controller, force=force, speed=speed, perturb=perturb,
                         true_surface=wall, seed=seed, rate=rate, gui=gui, progress=progress, offset=offset,
                         check=not no_check, force_feedback=force_feedback)
    if progress is not None:
        print("\r", end="", file=sys.stderr)
    mm = 1000.0
    if len(run.ink) and np.isfinite(run.ink_error_mean):
        ink_text = f"ink error {run.ink_error_mean * mm:.2f}/{run.ink_error_p95 * mm:.2f} mm mean/p95"
    else:
        ink_text = "no ink, so no ink error"
        hint = (" (the position controller does not press toward a wall that is off its model: try "
                "--controller impedance)" if controller == "position" else "")
        warnings.warn(f"the pen never touched the wall while drawing: the run left no ink{hint}", SskWarning)
    summary = (f"{controller} run: contact {run.contact_ratio:.1%}, force {run.force_mean:.2f} ± "
               f"{run.force_std:.2f} N (max {run.force_max:.1f}), {ink_text}, wall deviation "
               f"{run.surface_deviation * mm:.1f} mm, {run.real_time_factor:.1f}x real time")
    finish(run, output, summary, inputs=inputs,
           parameters=params(controller=controller, force=force, speed=speed, offset=offset, perturb=perturb,
                             true_surface=true_surface, rate=rate, force_feedback=force_feedback),
           seed=seed, quiet=quiet, started=started)


def _print_progress(fraction: float) -> None:
    print(f"\rssk: simulating {fraction:6.1%}", end="", file=sys.stderr, flush=True)


def _read_wall(path: str):
    """(Surface, (name, bytes)) of --true-surface: an ssk surface artifact or a mesh/scan file."""
    from .. import artifacts as A
    from .common import read_input

    name, data = read_input(path)
    if data.startswith(A.HDF5_SIGNATURE):
        return A.read_artifact(path, A.Surface, data=data), (name, data)
    from ..surface.load import load_surface

    return load_surface(name, data), (name, data)
