"""``ssk localize``: the base's true pose at one visit, from a wall scan registered to the plan's wall."""

from __future__ import annotations

import json
import sys
import time
from typing import Optional

import typer

from ..robot.options import RobotOptions
from ..sim.options import LocalizeOptions
from .common import (app, flush_warnings, options_into, quiet, read_artifact, read_input, shown, trusted_robot,
                     write_output)


@app.command()
@options_into(RobotOptions, "robot_options")
@options_into(LocalizeOptions, "registration")
def localize(
    scan: str = typer.Argument(..., metavar="SCAN",
                               help="the scan taken at the base visit: a point cloud (.ply .xyz .npy) in the "
                                    "sensor frame (x forward, y left, z up), metres"),
    plan: str = typer.Argument(..., metavar="PLAN", help="the coverage plan (ssk.plan/1) the cell is executing"),
    base: int = typer.Option(..., "--base", metavar="J", help="the base visit (row of base_pose, 0-based) the scan was taken at"),
    registration: LocalizeOptions = None,
    output: Optional[str] = typer.Option(None, "-o", "--output", metavar="PATH",
                                         help="output JSON: corrected pose, residual, constrained directions; "
                                              "'-' or omitted = stdout"),
    robot_options: RobotOptions = None,
):
    """Register a wall scan to the plan's wall model: the base's corrected pose (x, y, yaw) and the residual."""
    import warnings

    import numpy as np

    from .. import artifacts as A
    from ..errors import SskWarning
    from ..sim.registration import localize_scan
    from ..surface.load import read_geometry

    started = time.perf_counter()
    plan_art, _ = read_artifact(plan, A.Plan)
    trusted_robot(plan_art.reach, robot_options.robot, "the plan")
    cell = robot_options.cell(plan_art.reach.robot, plan_art.reach.tip_link)     # the scanner's mount
    mount = registration.mount(cell.scanner_pose)
    name, data = read_input(scan)
    points, _faces = read_geometry(name, data)
    loc = localize_scan(points, plan_art, base, registration, scanner_pose=mount)
    for note in loc.notes:
        warnings.warn(note, SskWarning)
    if not loc.constrained.all():
        warnings.warn(f"the scan does not constrain {loc.describe_unconstrained()}: the pose keeps the plan's "
                      "value along it (listed under 'unconstrained' in the output); scan curvature or the "
                      "wall's end (with the floor past it) to fix it", SskWarning)
    report = {"robot": cell.record(), "base": int(base), "planned": [float(v) for v in plan_art.base_pose[base]],
              "sensor_pose": [float(v) for v in mount], "base_error": [float(v) for v in registration.base_error], **loc.as_dict()}
    where = write_output((json.dumps(report, indent=2) + "\n").encode(), output if output is not None else "-",
                         binary=False)
    flush_warnings()
    if not quiet():
        x, y, yaw = loc.pose
        d = loc.pose - loc.prior
        by_edge = " (1 by the wall's edge)" if "edge" in loc.fixed_by else ""
        print(shown(f"ssk: base {base} at x={x:.4f} y={y:.4f} yaw={yaw:.4f} (moved {np.hypot(d[0], d[1]) * 1000:.1f} mm, "
              f"{np.degrees(d[2]):.2f} deg from the plan), residual {loc.residual_rms * 1000:.2f} mm over "
              f"{loc.inliers} points, {int(loc.constrained.sum())}/3 directions constrained{by_edge} -> {where} in "
              f"{time.perf_counter() - started:.2f} s"), file=sys.stderr)
