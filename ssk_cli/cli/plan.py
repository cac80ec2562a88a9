"""``ssk cover``: mobile-base poses that draw the whole drawing (paper §VI, beyond)."""

from __future__ import annotations

import time
from typing import Optional

import numpy as np
import typer

from .. import tolerances

from .common import DEBUG, QUIET, SEED, app, finish, output_option, params, read_artifact


@app.command()
def cover(
    poses: str = typer.Argument(..., help="drawing poses (ssk.poses/1, .h5) or '-' for stdin"),
    reach: Optional[str] = typer.Option(
        None, "--reach", metavar="REACH",
        help="reach map (ssk.reach/1, from 'ssk reach'); default: computed for the poses' height "
             "range with the default robot (cached)"),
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
    pen_change_time: float = typer.Option(60.0, "--pen-change-time", min=0.0, metavar="S",
                                          help="seconds an operator needs to change the pen, priced against "
                                               "base moves when choosing one visit per base (all its colours) "
                                               "or one pass per colour; default 60"),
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
    if reach is not None:
        reach_art, reach_in = read_artifact(reach, A.Reach)
        inputs.append(reach_in)
    else:
        from ..robot.reach import cached_reach

        if len(poses_art.position) == 0:
            raise UsageError("the poses artifact holds no poses: nothing to plan; place a drawing first")
        z = poses_art.position[:, 2]
        z_lo, z_hi = float(z.min()), float(z.max())
        if z_hi - z_lo < 0.05:
            z_lo, z_hi = z_lo - 0.025, z_hi + 0.025
        reach_art, _ = cached_reach(z_range=(z_lo, z_hi))
    plan, report = plan_cover(poses_art, reach_art, solver=solver, universe=universe, candidates=candidates, seed=seed,
                      time_limit=time_limit, verify_ik=not no_ik, speed_fraction=speed_fraction,
                      base_speed=base_speed, clearance=clearance, pen_change_time=pen_change_time)
    if solver == "ilp":
        proof = "optimal" if report.optimal else f"gap {plan.optimality_gap:.0%}, bound {plan.lower_bound}"
        cover_text = f"ilp cover {report.cover_size} ({proof}; greedy {report.greedy_size})"
    else:
        cover_text = f"greedy cover {report.cover_size} (bound {plan.lower_bound})"
    reach_text = "IK not checked" if no_ik else f"reachable {plan.reachable_fraction:.0%}"
    j = len(plan.base_pose)
    distinct = len(np.unique(np.round(plan.base_pose, 9), axis=0))
    visits = f" ({j} visits, {plan.color_mode})" if distinct != j else ""
    n_colours = len(np.unique(plan.runs_layer()))
    colours = (f", {n_colours} colours, {plan.pen_changes} pen change{'s' * (plan.pen_changes != 1)}"
               if n_colours > 1 else "")
    summary = (f"{distinct} base pose{'s' * (distinct != 1)}{visits}, {cover_text}, covered {plan.covered_fraction:.0%}, "
               f"{reach_text}, {plan.seams} seam{'s' * (plan.seams != 1)}, pen-up {plan.pen_up_length_input:.2f} -> "
               f"{plan.pen_up_length:.2f} m{colours}, about {plan.estimated_time / 60:.1f} min")
    finish(plan, output, summary, inputs=inputs,
           parameters=params(solver=solver, universe=universe, candidates=candidates, time_limit=time_limit,
                             verify_ik=not no_ik, speed_fraction=speed_fraction, base_speed=base_speed,
                             clearance=clearance, reach=reach, pen_change_time=pen_change_time),
           seed=seed, quiet=quiet, started=started)
