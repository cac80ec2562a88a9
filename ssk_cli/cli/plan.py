"""``ssk cover``: mobile-base poses that draw the whole drawing (paper §VI, beyond)."""

from __future__ import annotations

import time
from typing import Optional

import numpy as np
import typer

from .. import tolerances
from .common import (DEBUG, QUIET, ROBOT_FILE, SEED, app, finish, output_option, params, parse_floats, read_artifact,
                     trusted_robot)


def _reach_for(poses_art, reach: str | None, coverage: str, inputs: list, quiet: bool, robot: str | None = None):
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

    if reach is not None:
        reach_art, reach_in = read_artifact(reach, A.Reach)
        inputs.append(reach_in)
        trusted_robot(reach_art, robot)
        if coverage == "3d" and reach_table.from_reach(reach_art) is None:
            if reach_art.robot.endswith(".urdf"):
                urdf, pen = reach_art.robot, None
            else:
                urdf, pen = None, (reach_art.pen_length or None)
            table_art, _ = reach_table.cached_table_reach(urdf=urdf, pen_length=pen, tip=reach_art.tip_link,
                                                          safety=reach_art.safety, on_miss=notice)
            reach_art = reach_table.attach(reach_art, reach_table.from_reach(table_art))
        return reach_art
    if robot is not None:
        from ..errors import UsageError

        raise UsageError("--robot needs --reach: the map made for it by 'ssk reach --robot URDF'")
    z = poses_art.position[:, 2]
    z_lo, z_hi = float(z.min()), float(z.max())
    if coverage == "3d":
        table_art, _ = reach_table.cached_table_reach(on_miss=notice)
        return dataclasses.replace(table_art, z_min=z_lo, z_max=z_hi).validate()
    from ..robot.reach import cached_reach

    if z_hi - z_lo < 0.05:
        z_lo, z_hi = z_lo - 0.025, z_hi + 0.025
    return cached_reach(z_range=(z_lo, z_hi))[0]


@app.command()
def cover(
    poses: str = typer.Argument(..., help="drawing poses (ssk.poses/1, .h5) or '-' for stdin"),
    reach: Optional[str] = typer.Option(
        None, "--reach", metavar="REACH",
        help="reach map (ssk.reach/1, from 'ssk reach'); default: computed for the poses' height "
             "range with the default robot, cached in $SSK_CACHE or ~/.cache/ssk"),
    output: Optional[str] = output_option("output plan (ssk.plan/1); '-' or omitted = stdout when piped"),
    solver: str = typer.Option("greedy", "--solver", metavar="greedy|ilp",
                               help="set-cover solver: greedy (paper Algorithm 1) or ilp (exact, HiGHS, "
                                    "warm-started from greedy); default greedy"),
    universe: str = typer.Option("surface", "--universe", metavar="surface|drawing",
                                 help="points to cover: the whole wall inside the reach slab (paper) or "
                                      "only the drawing poses; default surface"),
    candidates: int = typer.Option(2000, "--candidates", min=1, max=tolerances.MAX_CANDIDATES, metavar="N",
                                   help="random candidate circles sampled before topping up; default 2000, "
                                        f"at most {tolerances.MAX_CANDIDATES}"),
    seed: int = SEED,
    time_limit: float = typer.Option(60.0, "--time-limit", min=0.1, metavar="S",
                                     help="ILP time limit in seconds; default 60"),
    no_ik: bool = typer.Option(False, "--no-ik", help="skip the IK check of every pose (faster; "
                                                      "reachable_fraction is then 0 = not verified)"),
    speed_fraction: float = typer.Option(0.2, "--speed-fraction", min=0.01, max=1.0, metavar="F",
                                         help="share of the arm's joint speed limits for the time "
                                              "estimate; default 0.2 (the paper's 20 %)"),
    base_speed: float = typer.Option(0.3, "--base-speed", min=0.01, max=5.0, metavar="M/S",
                                     help="mobile base driving speed, m/s; default 0.3"),
    clearance: float = typer.Option(0.25, "--clearance", min=0.0, max=5.0, metavar="M",
                                    help="how far the base backs off from the wall before driving, m; "
                                         "default 0.25"),
    speed: float = typer.Option(0.05, "--speed", metavar="M/S",
                                help="drawing speed along the path, m/s, for the time estimate (simulate draws "
                                     "at the plan's speed unless told otherwise); default 0.05"),
    model_error: float = typer.Option(0.05, "--model-error", metavar="M",
                                      help="the wall may lie anywhere within ±M metres of its model along its "
                                           "normals: every pose, approach and retreat is verified for it; default "
                                           "0.05 (the paper's 5 cm); 0 = trust the model"),
    pen_lift: Optional[float] = typer.Option(None, "--pen-lift", metavar="M",
                                             help="pen-up hop off the wall between runs, m (export and simulate "
                                                  "use it); default --model-error + 0.02"),
    pen_change_time: float = typer.Option(60.0, "--pen-change-time", min=0.0, metavar="S",
                                          help="seconds an operator needs to change the pen, priced against "
                                               "base moves when choosing one visit per base (all its colours) "
                                               "or one pass per colour; default 60"),
    coverage: str = typer.Option("3d", "--coverage", metavar="3d|slab",
                                 help="coverage model: 3d (each wall point tested at its own height and distance "
                                      "against the arm's reach table) or slab (the paper's circle C on one height "
                                      "slab); default 3d"),
    lift: Optional[str] = typer.Option(None, "--lift", metavar="ZMIN,ZMAX",
                                       help="a vertical lift under the arm with this travel, metres above the "
                                            "stock mount (0 = stock height), e.g. 0,1; cover picks its height per "
                                            "base pose (base_lift); 3d coverage only; default none"),
    robot: Optional[str] = ROBOT_FILE,
    quiet: bool = QUIET,
    debug: bool = DEBUG,
):
    """Choose base poses covering the wall (set cover), verify every pose by IK, split and order the drawing."""
    from .. import artifacts as A
    from ..errors import UsageError
    from ..plan.cover import plan_cover

    started = time.perf_counter()
    solver = solver.lower()
    universe = universe.lower()
    if solver not in ("greedy", "ilp"):
        raise UsageError(f"--solver must be greedy or ilp, got '{solver}'")
    if universe not in ("surface", "drawing"):
        raise UsageError(f"--universe must be surface or drawing, got '{universe}'")
    poses_art, poses_in = read_artifact(poses, A.Poses)
    inputs = [poses_in]
    coverage = coverage.lower()
    if coverage not in ("3d", "slab"):
        raise UsageError(f"--coverage must be 3d or slab, got '{coverage}'")
    lift_range = None
    if lift is not None:
        from ..robot.lift import check_lift

        lift_range = check_lift(parse_floats(lift, 2, "--lift"))
        if coverage != "3d":
            raise UsageError("--lift needs --coverage 3d: the slab model has a single height band")
    if len(poses_art.position) == 0:
        raise UsageError("the poses artifact holds no poses: nothing to plan; place a drawing first")
    reach_art = _reach_for(poses_art, reach, coverage, inputs, quiet, robot)
    plan, report = plan_cover(poses_art, reach_art, solver=solver, universe=universe, candidates=candidates,
                              seed=seed, time_limit=time_limit, verify_ik=not no_ik, speed_fraction=speed_fraction,
                              base_speed=base_speed, clearance=clearance, pen_change_time=pen_change_time,
                              speed=speed, model_error=model_error, pen_lift=pen_lift, coverage=coverage,
                              lift=lift_range)
    if solver == "ilp":
        proof = "optimal" if report.optimal else f"gap {plan.optimality_gap:.0%}, bound {plan.lower_bound}"
        cover_text = f"ilp cover {report.cover_size} ({proof}; greedy {report.greedy_size})"
    else:
        cover_text = f"greedy cover {report.cover_size} (bound {plan.lower_bound})"
    reach_text = "IK not checked" if no_ik else f"reachable {plan.reachable_fraction:.0%}"
    j = len(plan.base_pose)
    distinct = plan.distinct_bases()
    visits = f" ({j} visits, {plan.color_mode})" if distinct != j else ""
    n_colours = len(np.unique(plan.runs_layer()))
    colours = (f", {n_colours} colours, {plan.pen_changes} pen change{'s' * (plan.pen_changes != 1)}"
               if n_colours > 1 else "")
    motion = report.motion
    motion_text = "" if motion is None else \
        f" (motion check: {motion.splits} run{'s' * (motion.splits != 1)} split, {len(motion.collisions)} poses kept off the wall)"
    lift_text = "" if plan.base_lift is None else \
        f" (lift {plan.base_lift.min():.2f}..{plan.base_lift.max():.2f} m)"
    summary = (f"{distinct} base pose{'s' * (distinct != 1)}{visits}{lift_text}, {coverage}, {cover_text}, covered {plan.covered_fraction:.0%}, "
               f"{reach_text}, {plan.seams} seam{'s' * (plan.seams != 1)}{motion_text}, pen-up {plan.pen_up_length_input:.2f} -> "
               f"{plan.pen_up_length:.2f} m{colours}, margin ±{plan.model_error:.3f} m, pen lift {plan.pen_lift:.3f} m, "
               f"about {plan.estimated_time / 60:.1f} min")
    finish(plan, output, summary, inputs=inputs,
           parameters=params(solver=solver, universe=universe, candidates=candidates, time_limit=time_limit,
                             verify_ik=not no_ik, speed_fraction=speed_fraction, base_speed=base_speed,
                             clearance=clearance, reach=reach, pen_change_time=pen_change_time, speed=speed,
                             model_error=model_error, pen_lift=plan.pen_lift, coverage=coverage, lift=lift),
           seed=seed, quiet=quiet, started=started)
