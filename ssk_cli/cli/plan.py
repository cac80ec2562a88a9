"""``ssk cover``: mobile-base poses that draw the whole drawing (paper §VI, beyond)."""

from __future__ import annotations

import time
from typing import Optional

import numpy as np
import typer

from ..plan.options import CoverOptions
from ..robot.options import RobotOptions
from .common import SEED, app, finish, options_into, output_option, quiet, read_artifact, trusted_robot


def _reach_for(poses_art, reach: str | None, coverage: str, inputs: list, quiet: bool, robot_options=None):
    """The reach map to plan with: the one given (with the 3-D table attached for 3d coverage
    when it lacks one), else for 3d the cached table with the drawing's height band as its slab,
    for slab the cached map of the poses' height range."""
    import dataclasses

    from .. import artifacts as A
    from ..robot import reach_table

    def notice():
        import sys

        if sys.stderr.isatty() and not quiet:        # a log gets the progress lines instead
            print("ssk: computing the 3-D reach table (about 30 s; cached afterwards) ...", file=sys.stderr)

    from ..robot.ik import robot_of_reach
    from ..robot.options import RobotOptions

    robot_options = robot_options or RobotOptions()
    if reach is not None:
        reach_art, reach_in = read_artifact(reach, A.Reach)
        inputs.append(reach_in)
        trusted_robot(reach_art, robot_options.robot)
        if coverage == "3d" and reach_table.from_reach(reach_art) is None:
            options = robot_of_reach(reach_art)
            table_art, _ = reach_table.cached_table_reach(urdf=options["urdf"], pen_length=options["pen_length"],
                                                          tip=options["tip"], safety=reach_art.safety,
                                                          on_miss=notice)
            reach_art = reach_table.attach(reach_art, reach_table.from_reach(table_art))
        return reach_art
    z = poses_art.position[:, 2]
    z_lo, z_hi = float(z.min()), float(z.max())
    cell = robot_options.cell()
    urdf = None if cell.builtin else cell.source
    if coverage == "3d":
        table_art, _ = reach_table.cached_table_reach(urdf=urdf, tip=cell.tip, on_miss=notice)
        return dataclasses.replace(table_art, z_min=z_lo, z_max=z_hi).validate()
    from ..robot.reach import cached_reach

    if z_hi - z_lo < 0.05:
        z_lo, z_hi = z_lo - 0.025, z_hi + 0.025
    return cached_reach(z_range=(z_lo, z_hi), urdf=urdf, tip=cell.tip)[0]


@app.command()
@options_into(CoverOptions, "options")
@options_into(RobotOptions, "robot_options")
def cover(
    poses: str = typer.Argument(..., help="drawing poses (ssk.poses/1, .h5) or '-' for stdin"),
    reach: Optional[str] = typer.Option(
        None, "--reach", metavar="REACH",
        help="reach map (ssk.reach/1, from 'ssk reach'); default: computed for the poses' height "
             "range with the default robot, cached in $SSK_CACHE or ~/.cache/ssk"),
    output: Optional[str] = output_option("output plan (ssk.plan/1); '-' or omitted = stdout when piped"),
    options: CoverOptions = None,
    robot_options: RobotOptions = None,
    seed: int = SEED,
):
    """Choose base poses covering the wall (set cover), verify every pose by IK, split and order the drawing."""
    from .. import artifacts as A
    from ..errors import UsageError
    from ..plan.cover import plan_cover

    started = time.perf_counter()
    poses_art, poses_in = read_artifact(poses, A.Poses)
    inputs = [poses_in]
    if len(poses_art.position) == 0:
        raise UsageError("the poses artifact holds no poses: nothing to plan; place a drawing first")
    reach_art = _reach_for(poses_art, reach, options.coverage, inputs, quiet(), robot_options)
    plan, report = plan_cover(poses_art, reach_art, options, seed=seed)
    finish(plan, output, cover_summary(plan, report, options), inputs=inputs,
           parameters={**options.parameters(), "reach": reach, "pen_lift": plan.pen_lift, "robot": reach_art.robot,
                       "tip": reach_art.tip_link},
           seed=seed, started=started)


def cover_summary(plan, report, options: CoverOptions) -> str:
    """The one-line report of a plan: base poses, cover, reach, seams, pen-up, colours, margin, time."""
    cover_text = cover_wording(options.solver, report.cover_size, plan.lower_bound, report.optimal,
                               report.greedy_size, options.universe)
    reach_text = f"reachable {plan.reachable_fraction:.0%}" if options.verify_ik else "IK not checked"
    j = len(plan.base_pose)
    distinct = plan.distinct_bases()
    visits = f" ({j} visits, {plan.color_mode})" if distinct != j else ""
    n_colors = len(np.unique(plan.runs_layer()))
    colors = (f", {n_colors} colours, {plan.pen_changes} pen change{'s' * (plan.pen_changes != 1)}"
               if n_colors > 1 else "")
    motion = report.motion
    motion_text = "" if motion is None else \
        f" (motion check: {motion.splits} run{'s' * (motion.splits != 1)} split, {len(motion.collisions)} poses kept off the wall)"
    lift_text = "" if plan.base_lift is None else \
        f" (lift {plan.base_lift.min():.2f}..{plan.base_lift.max():.2f} m)"
    swaps_text = "" if not plan.pen_swaps else f"{plan.pen_swaps} pen swap{'s' * (plan.pen_swaps != 1)} " \
        f"(a pen draws {plan.pen_capacity:g} m), "
    sessions_text = ""
    if plan.session_time is not None:
        k = len(plan.session_time)
        sessions_text = (f" in {k} session{'s' * (k != 1)} of at most {_duration(plan.shift)} "
                         f"(longest {_duration(float(plan.session_time.max()))})")
    return (f"{distinct} base pose{'s' * (distinct != 1)} draw{'s' * (distinct == 1)} the drawing{visits}{lift_text}, {options.coverage}, {cover_text}, "
            f"covered {plan.covered_fraction:.0%}, {reach_text}, {plan.seams} seam{'s' * (plan.seams != 1)}"
            f"{motion_text}, pen-up {plan.pen_up_length_input:.2f} -> {plan.pen_up_length:.2f} m{colors}, "
            f"{swaps_text}{margin_text(plan, min(options.min_model_error, options.model_error))}, {tilt_text(plan)}"
            f"pen lift {plan.pen_lift:.3f} m, "
            f"about {_duration(plan.estimated_time)}{sessions_text}")


def cover_wording(solver: str, size: int, bound: int, optimal: bool, greedy: int, universe: str) -> str:
    """What the set cover found, each number saying what it counts: the base poses of the
    cover of the universe (the whole wall or the drawing), the lower bound any such cover
    needs (LP relaxation or the ILP's dual bound), and the gap between them."""
    what = "wall" if universe == "surface" else "drawing"
    if solver == "ilp" and optimal:
        return f"the {what}'s cover needs {size} base pose{'s' * (size != 1)} (ilp, optimal; greedy found {greedy})"
    source = "LP bound" if solver == "greedy" else "ilp bound"
    extra = f"; greedy found {greedy}" if solver == "ilp" else ""
    return (f"the {what}'s cover has {size} base pose{'s' * (size != 1)} ({solver}{extra}; any cover from the same candidates needs "
            f">= {bound}, {source}: at most {size - bound} too many)")


def _duration(seconds: float) -> str:
    """``12.5 min`` below two hours, else ``36.2 h``."""
    return f"{seconds / 60:.1f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


def margin_text(plan, floor: float) -> str:
    """'margin ±0.050 m', or with the poses that hold less: how many, their range, where."""
    text = f"margin ±{plan.model_error:.3f} m"
    pm = plan.pose_margin
    if pm is None or not len(pm):
        return text
    low = pm < plan.model_error - 1e-9
    if not low.any():
        return text
    z = plan.poses.position[low, 2]
    values, counts = np.unique(np.round(pm[low], 4), return_counts=True)
    spread = ", ".join(f"{c} at ±{v:.3f}" for v, c in zip(values[:3], counts[:3])) + (" ..." if len(values) > 3 else "")
    return (f"{text} for {int((~low).sum())} poses, less for {int(low.sum())} ({spread} m; heights "
            f"{z.min():.2f}..{z.max():.2f} m; floor --min-model-error {floor:.3f})")


def tilt_text(plan) -> str:
    """'' for a plan drawn with the pen along −normal, else 'pen tilted for 120 poses (max 15.0 deg,
    p95 10.0 deg; heights 1.62..1.68 m), ' (plan/tilt.py)."""
    from ..plan import tilt

    info = tilt.tilt_summary(plan.poses.normal, plan.pose_axis)
    if not info["tilted"]:
        return ""
    z = plan.poses.position[tilt.tilt_degrees(plan.poses.normal, plan.pose_axis) > 0.01, 2]
    return (f"pen tilted for {info['tilted']} poses (max {info['max']:.1f} deg, p95 {info['p95']:.1f} deg; heights "
            f"{z.min():.2f}..{z.max():.2f} m), ")
