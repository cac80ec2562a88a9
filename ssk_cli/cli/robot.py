"""``ssk reach``: the arm's coverage map and its circles C and B (paper §VI-B)."""

from __future__ import annotations

import time
from typing import Optional

import typer

from .common import DEBUG, QUIET, SEED, app, finish, options_into, output_option, params, parse_floats
from ..errors import UsageError
from ..robot.options import RobotOptions


def _with_table(art, robot, pen_length, tip, seed, safety, quiet: bool):
    """The reach map with the 3-D reach table attached (what ``cover --coverage 3d`` needs). The
    table does not depend on the slab's options, so it always comes from the cache (--no-cache
    recomputes the slab map)."""
    from ..robot import reach_table

    def notice():
        import sys

        if sys.stderr.isatty() and not quiet:        # a log gets the progress lines instead
            print("ssk: computing the 3-D reach table (about 30 s; cached afterwards) ...", file=sys.stderr)

    table_art, _ = reach_table.cached_table_reach(urdf=robot, pen_length=pen_length, tip=tip, seed=seed,
                                                  safety=safety, on_miss=notice)
    return reach_table.attach(art, reach_table.from_reach(table_art))


@app.command("reach")
@options_into(RobotOptions, "robot_options")
def reach_command(
    output: Optional[str] = output_option("output reach map (ssk.reach/1); '-' or omitted = stdout when piped"),
    resolution: float = typer.Option(0.05, "--resolution", metavar="M",
                                     help="grid step of the workspace cells, metres; default 0.05 (paper VI-B)"),
    cone: float = typer.Option(15.0, "--cone", metavar="DEG",
                               help="half-angle of the pen-axis cone about horizontal-forward that every cell "
                                    "must reach, degrees; default 15"),
    z_range: str = typer.Option("0.75,1.25", "--z-range", metavar="ZMIN,ZMAX",
                                help="height slab of the canvas (world z), metres; default 0.75,1.25"),
    robot_options: RobotOptions = None,
    pen_length: Optional[float] = typer.Option(None, "--pen-length", metavar="M",
                                               help="flange to pen tip, metres, built-in robot only; "
                                                    "default 0.12"),
    safety: float = typer.Option(0.05, "--safety", metavar="M",
                                 help="margin added to the base bounding circle B, metres; default 0.05"),
    no_cache: bool = typer.Option(False, "--no-cache",
                                  help="recompute and do not store (the cache is $SSK_CACHE, else "
                                       "~/.cache/ssk; set SSK_CACHE to move it)"),
    workers: int = typer.Option(2, "--workers", min=1, max=64, metavar="N",
                                help="worker processes; the result does not depend on it; default 2"),
    seed: int = SEED,
    quiet: bool = QUIET,
    debug: bool = DEBUG,
):
    """Compute the reachability map of the arm in its base frame for a height slab (ssk.reach/1)."""
    from ..robot.reach import cached_reach

    started = time.perf_counter()
    zr = parse_floats(z_range, 2, "--z-range")
    if zr[0] > zr[1]:
        raise UsageError(f"--z-range wants ZMIN,ZMAX with ZMIN <= ZMAX, got '{z_range}'")
    if zr[1] - zr[0] > 100.0:  # the grid of cells spans the slab: a robot reaches metres, not more
        raise UsageError(f"--z-range spans {zr[1] - zr[0]:.3g} m; a reach map covers a height slab of at most "
                         f"100 m (an arm reaches a few metres): give the wall's height range")
    if not 0.005 <= resolution <= 0.5:
        raise UsageError(f"--resolution must be between 0.005 and 0.5 m, got {resolution:g}")
    if not 0.0 <= cone < 90.0:
        raise UsageError(f"--cone must be at least 0 and below 90 degrees, got {cone:g}")
    if safety < 0:
        raise UsageError(f"--safety must not be negative, got {safety:g} m")
    cell = robot_options.cell()
    robot = None if cell.builtin else cell.source
    tip = cell.tip
    if pen_length is not None and robot is not None:
        raise UsageError("--pen-length applies only to the built-in robot; put the pen in your URDF and name "
                         "its tip link with --tip")
    inputs = []
    if robot is not None:
        from .common import read_input

        inputs.append(read_input(robot))
        if str(cell.urdf) != robot:
            inputs.append(read_input(str(cell.urdf)))
    from ..robot.cache import cache_dir

    art, hit = cached_reach(use_cache=not no_cache, resolution=resolution, cone_deg=cone, z_range=zr,
                            urdf=robot, pen_length=pen_length, tip=tip, safety=safety, seed=seed, workers=workers)
    art = _with_table(art, robot, pen_length, tip, seed, safety, quiet)
    n_tested = len(art.tested_cells) if art.tested_cells is not None else 0
    summary = (f"reach {len(art.cells)}/{n_tested} cells reachable, C radius {art.coverage_radius:.3f} m at "
               f"{art.coverage_offset:.3f} m, B radius {art.base_radius:.3f} m, "
               f"slab {art.z_min:.2f}..{art.z_max:.2f} m, "
               + ("cache miss, not stored (--no-cache)" if no_cache else
                  f"cache {'hit' if hit else 'miss, now stored'} in {cache_dir()} (SSK_CACHE moves it)"))
    finish(art, output, summary, inputs=inputs,
           parameters=params(resolution=resolution, cone_deg=cone, z_range=list(zr), robot=cell.record(), tip=tip,
                             pen_length=pen_length, safety=safety, workers=workers),
           seed=seed, quiet=quiet, started=started)
