"""``ssk info``, ``ssk render`` and ``ssk export``: look at and hand on any artifact."""

from __future__ import annotations

import builtins
import json
from pathlib import Path
from typing import Optional

import typer

from ..robot.options import RobotOptions
from .common import (app, echo_err, options_into, quiet, read_artifact, shown, text_option, trusted_robot, write_file,
                     write_output)


@app.command()
def info(
    artifact: str = typer.Argument(..., help="artifact file (.h5) or '-' for stdin"),
    as_json: bool = typer.Option(False, "--json", help="print attributes and dataset shapes as JSON"),
):
    """Print an artifact's kind, attributes, dataset shapes and provenance."""
    art, _ = read_artifact(artifact)
    summary = art.summary()
    if as_json:
        print(json.dumps(_json_safe(summary), indent=2, sort_keys=False, default=str, allow_nan=False))
        return
    _print_summary(summary, indent="")


def _json_safe(value):
    """``value`` with every NaN or infinite float as None (JSON has no NaN: ``null`` = not measured)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not abs(value) < float("inf"):
        return None
    return value


def _print_summary(summary: dict, indent: str) -> None:
    """Print ``summary`` (of ``Artifact.summary()``); every string from the file through ``shown``."""
    def print(text: str) -> None:  # noqa: A001 - every line escaped
        builtins.print(shown(text))

    print(f"{indent}{summary['kind']}")
    for key, value in summary["attributes"].items():
        if isinstance(value, float):
            value = f"{value:.6g}"
        print(f"{indent}  {key} = {value}")
    for key, shape in summary["datasets"].items():
        print(f"{indent}  {key}: {'x'.join(str(s) for s in shape)}")
    for key, sub in summary.get("groups", {}).items():
        print(f"{indent}  {key}/")
        _print_summary(sub, indent + "    ")
    prov = summary.get("provenance")
    if prov and not indent:
        print("  provenance:")
        command = prov.get("command", [])
        print(f"    command: {' '.join(map(str, command if isinstance(command, list) else [command]))}")
        inputs = prov.get("inputs", [])
        for item in inputs if isinstance(inputs, list) else []:
            item = item if isinstance(item, dict) else {}
            print(f"    input: {item.get('name', '?')} sha256={str(item.get('sha256', ''))[:16]}…")
        if prov.get("seed") is not None:
            print(f"    seed: {prov['seed']}")
        if prov.get("ssk_version"):
            print(f"    ssk version: {prov['ssk_version']}")
        parameters = prov.get("parameters") or {}
        if isinstance(parameters, dict) and parameters:
            print("    parameters:")
            for key, value in parameters.items():
                print(f"      {key} = {json.dumps(_json_safe(value), default=str)}")


def _view_help() -> str:
    from ..render import VIEWS

    kinds = "; ".join(f"{kind}: {', '.join(views)}" for kind, views in VIEWS.items())
    return f"what to draw, by artifact kind (the first is the default) — {kinds}"


_VIEW_HELP = _view_help()


@app.command()
def render(
    artifact: str = typer.Argument(..., help="any artifact (.h5) or '-' for stdin"),
    output: str = typer.Option(..., "-o", "--output", help="PNG file to write", metavar="PATH"),
    view: Optional[str] = typer.Option(None, "--view", metavar="VIEW", help=_VIEW_HELP),
    pen_up: bool = typer.Option(False, "--pen-up", help="draw pen-up moves dashed (default: not drawn)"),
    raw: bool = typer.Option(False, "--raw", help="run --view force: the force at every control step instead of "
                                                  "its median and p5-p95 band"),
    dpi: int = typer.Option(150, "--dpi", min=20, max=1200, metavar="DPI",
                            help="picture resolution, dots per inch, 20..1200"),
    title: Optional[str] = typer.Option(None, "--title", metavar="TEXT",
                                        help="picture title (default: the artifact's kind and a summary of it)"),
):
    """Draw a PNG picture of any artifact (strokes, points, surface, uv, poses, reach, plan, run)."""
    from .. import render as R

    from ..errors import UsageError

    if output != "-" and Path(output).suffix.lower() != ".png":
        raise UsageError(f"render writes PNG pictures: give an output ending in .png, not '{output}'")
    art, _ = read_artifact(artifact)
    options = {"view": view, "pen_up": pen_up, "raw": raw}
    if title is not None:  # plain text: a '$' is a dollar sign, not matplotlib math
        options["title"] = text_option(title).replace("$", r"\$")
    data = R.png_bytes(art, dpi=dpi, **options)
    where = write_output(data, output)
    if not quiet():
        echo_err(f"ssk: rendered {art.schema} -> {where}")


@app.command()
@options_into(RobotOptions, "robot_options")
def export(
    artifact: str = typer.Argument(..., help="poses, plan or run artifact (.h5) or '-'"),
    output: str = typer.Option(..., "-o", "--output", metavar="PATH",
                               help="output file (.csv .json .ply) or, for a plan, a folder"),
    fmt: Optional[str] = typer.Option(None, "--format", metavar="csv|json|ply|rosbag|joints",
                                      help="csv, json, ply, rosbag (a plan as a ROS 2 bag folder), or joints (a plan's or "
                                           "a run's joint trajectory as one CSV: time, then the robot's joint "
                                           "names) (default: "
                                           "from the output's suffix; a plan without a suffix: a folder)"),
    from_run: Optional[int] = typer.Option(None, "--from-run", metavar="N",
                                           help="plans: start at row N of the plan's sequence (0-based), as "
                                                "'ssk simulate --from-run N' does; times count from there; "
                                                "default: the whole plan"),
    session: Optional[int] = typer.Option(None, "--session", metavar="K", min=0,
                                          help="plans made with 'ssk cover --shift': export only work session K "
                                               "(0-based), its times from the session's start; default the whole plan"),
    robot_options: RobotOptions = None,
):
    """Export poses, a plan (per-base trajectories) or a run (ink) for other tools and real robots."""
    from .. import artifacts as A
    from ..errors import UsageError
    from .exporters import export as do_export

    art, _ = read_artifact(artifact)
    if isinstance(art, A.Plan):
        trusted_robot(art.reach, robot_options.robot, "the plan")
    if session is not None:
        from ..plan.sessions import session_plan

        if art.kind != "plan":
            raise UsageError(f"`--session` takes a plan (made with 'ssk cover --shift'), not a {art.kind}")
        art = session_plan(art, session).validate()
    if robot_options.given() and getattr(art, "reach", None) is not None:
        # a plan's joints for another robot than the one it records (the IK decides if it can)
        import dataclasses

        cell = robot_options.cell(art.reach.robot, art.reach.tip_link)
        art = dataclasses.replace(art, reach=dataclasses.replace(art.reach, robot=cell.record(), tip_link=cell.tip,
                                                                 robot_embedded=None, robot_digest=None,
                                                                 robot_meshes=None,
                                                                 pen_length=art.reach.pen_length if cell.builtin
                                                                 else 0.0))
    out = Path(output)
    fmt = (fmt or out.suffix.lstrip(".") or "dir").lower()
    files = do_export(art, fmt, from_run=from_run)
    if list(files) == [""]:
        write_output(files[""], output, binary=False)
        written = [output]
    else:
        if out.suffix and not out.is_dir():
            raise UsageError(f"a {art.kind} exports to a folder of files, not to '{out.name}': give -o DIR "
                             f"(no suffix) and --format csv|json to choose the files' format")
        if out.exists() and not out.is_dir():
            raise UsageError(f"{out} exists and is not a folder; exporting a {art.kind} writes a folder")
        written = [str(out / name) for name in files]
        if out.exists():  # the user's folder: each file atomically
            for name, data in files.items():
                write_file(out / name, data)
        else:  # a new folder appears whole or not at all, every byte checked
            from .. import files as file_io

            file_io.write_new_folder(out, files)
    if not quiet():
        echo_err(f"ssk: exported {art.schema} -> {len(written)} file(s) in {output}")
