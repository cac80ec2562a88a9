"""``ssk reach``: the arm's coverage map and its circles C and B (paper §VI-B)."""

from __future__ import annotations

import time
from typing import Optional

import typer

from ..robot.options import ReachOptions
from .common import SEED, app, finish, options_into, output_option, quiet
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


def _with_robot_copy(art, cell):
    """The reach map holding its robot file's copy (``robot.embedded``: later stages need no
    --robot; the robot's own mesh files travel in ``robot_meshes``); the built-in robot's map
    unchanged, and a robot that cannot be copied (a file its URDF names is no mesh, cannot be
    read, or its meshes exceed the cap) gets no copy (a warning says why and that the next stages
    need --robot)."""
    import dataclasses
    import warnings

    from ..errors import SskWarning
    from ..robot import embedded

    if cell.builtin:
        return art
    try:
        copy = embedded.robot_copy(cell)
    except embedded.NotEmbedded as why:
        warnings.warn(f"the robot {cell.source} is not copied into the map: {why}; pass --robot {cell.source} "
                      "to cover, simulate, export and localize, or simplify its meshes", SskWarning)
        return art
    return dataclasses.replace(art, robot_embedded=[copy.text], robot_digest=embedded.digest(copy.text),
                               robot_meshes=embedded.pack(copy.meshes))


@app.command("reach")
@options_into(ReachOptions, "options")
@options_into(RobotOptions, "robot_options")
def reach_command(
    output: Optional[str] = output_option("output reach map (ssk.reach/1); '-' or omitted = stdout when piped"),
    options: ReachOptions = None,
    robot_options: RobotOptions = None,
    pen_length: Optional[float] = typer.Option(None, "--pen-length", metavar="M",
                                               help="flange to pen tip, metres, built-in robot only; "
                                                    "default 0.12"),
    seed: int = SEED,
):
    """Compute the reachability map of the arm in its base frame for a height slab (ssk.reach/1)."""
    from ..robot.reach import cached_reach

    started = time.perf_counter()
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

    art, hit = cached_reach(options, urdf=robot, pen_length=pen_length, tip=tip, seed=seed)
    art = _with_table(art, robot, pen_length, tip, seed, options.safety, quiet())
    art = _with_robot_copy(art, cell)
    n_tested = len(art.tested_cells) if art.tested_cells is not None else 0
    summary = (f"reach {len(art.cells)}/{n_tested} cells reachable, C radius {art.coverage_radius:.3f} m at "
               f"{art.coverage_offset:.3f} m, B radius {art.base_radius:.3f} m, "
               f"slab {art.z_min:.2f}..{art.z_max:.2f} m, "
               + ("cache miss, not stored (--no-cache)" if not options.use_cache else
                  f"cache {hit.summary()} in {cache_dir()} (SSK_CACHE moves it)"))
    finish(art, output, summary, inputs=inputs,
           parameters={**options.parameters(), "robot": cell.record(), "tip": tip, "pen_length": pen_length},
           seed=seed, started=started)
