"""Option plumbing of the typer layer: the options every command spells the same (``-o``,
``--seed``, ``--max-points``), options declared once and put into a command (:class:`OptionGroup`,
:func:`options_into`: a stage's options class → typer options), small parsers, and the rule of
robot files an artifact names. Part of the CLI's plumbing (``cli.common`` re-exports it)."""

from __future__ import annotations

import os
from typing import Any, List, Optional

import typer

from ..errors import InputError, UsageError
from .invocation import shown
from .output import read_input


# ---- common options (the same spelling on every command, GDAL-style) ----
def output_option(help_text: str = "output artifact (HDF5); '-' or omitted = stdout when piped"):
    return typer.Option(None, "-o", "--output", help=help_text, metavar="PATH")


SEED = typer.Option(0, "--seed", metavar="S", help="random seed (integer 0 .. 2^63-1): same seed, same result",
                    min=0, max=2 ** 63 - 1)


def max_points_option():
    from .. import tolerances

    return typer.Option(tolerances.MAX_POINTS, "--max-points", min=1, metavar="N",
                        help=f"refuse to make more than N drawing points or poses (a guard against "
                             f"runaway densities) [default: {tolerances.MAX_POINTS}]", show_default=False)


def parse_floats(text: str | None, count: int, option: str) -> tuple[float, ...] | None:
    """Parse 'a,b,c' into ``count`` floats (:func:`ssk_cli.options.number_list`); None for None."""
    from ..options import number_list

    return None if text is None else number_list(text, count, option)


def positive_length(value: float | None, option: str) -> float | None:
    """``value`` unchanged (None passes); a clear error unless it is a finite length > 0."""
    if value is not None and not (value > 0 and _finite(value)):
        raise UsageError(f"{option} must be a positive length in metres, got {value}")
    return value


def _finite(x: float) -> bool:
    return x == x and abs(x) != float("inf")


def params(**kwargs: Any) -> dict:
    return {k: v for k, v in kwargs.items() if k not in ("debug", "quiet", "output")}


class OptionGroup:
    """Options several commands share, declared once — name, type, flag, help — so that every
    command spells them the same (as GDAL's tools do) and no command lists them again.

    ``OptionGroup(keyword=(type, typer.Option(...)), ...)``; ``@GROUP.into("name")`` under
    ``@app.command()`` puts the group's options where the command has its parameter ``name``
    (that is where --help lists them) and calls the command with ``name`` = {keyword: value}
    (the plumbing in a decorator, as vpype's ``@layer_processor``).
    """

    def __init__(self, **declared: tuple[Any, Any]):
        self.declared = declared

    def __iter__(self):
        return iter(self.declared)

    def into(self, argument: str):
        import functools
        import inspect

        def decorate(command):
            signature = inspect.signature(command)
            if argument not in signature.parameters:
                raise TypeError(f"{command.__name__} has no parameter {argument!r} for its options")
            parameters = []
            for parameter in signature.parameters.values():
                if parameter.name != argument:
                    parameters.append(parameter)
                    continue
                parameters += [inspect.Parameter(keyword, parameter.kind, default=option, annotation=kind)
                               for keyword, (kind, option) in self.declared.items()]

            @functools.wraps(command)
            def run(*args, **kwargs):
                kwargs[argument] = {keyword: kwargs.pop(keyword) for keyword in self.declared}
                return command(*args, **kwargs)

            run.__signature__ = signature.replace(parameters=parameters)
            hints = {k: v for k, v in command.__annotations__.items() if k != argument}
            run.__annotations__ = {**hints, **{keyword: kind for keyword, (kind, _) in self.declared.items()}}
            return run
        return decorate



def options_into(options_class, argument: str, prepare=None):
    """``@options_into(CoverOptions, "options")`` under ``@app.command()``: the command's typer options
    generated from a stage's options dataclass (:mod:`ssk_cli.options`: flag, metavar, help and
    default declared once there), put where the command has its parameter ``argument``; the
    command is called with ``argument`` = the checked options object (an ``ssk: error`` line
    naming the flag when a value is refused). Fields without a flag stay at their defaults.
    ``prepare(values)`` (the raw flag values, a dict) returns them changed before the object is
    made: where the CLI reads a file an option names (``--scanner stations.csv``)."""
    import functools

    from ..options import base_type, spec_of

    hints = options_class.types()
    declared = {}
    for field in options_class.fields():
        spec = spec_of(field)
        if spec.flag is None:
            continue
        kind, optional = base_type(hints[field.name])
        if spec.multiple:       # a repeated flag: typer hands its texts as a list
            kind, default = Optional[List[str]], None
        elif spec.parse is not None or kind is tuple:
            kind, default = Optional[str], (None if field.default is None else
                                            ",".join(f"{v:g}" for v in field.default))
        else:
            default = field.default
            kind = Optional[kind] if optional else kind
        declared[field.name] = (kind, typer.Option(default, spec.flag, metavar=spec.metavar, help=spec.help))
    group = OptionGroup(**declared)

    def decorate(command):
        @functools.wraps(command)
        def with_object(*args, **kwargs):
            values = kwargs[argument] if prepare is None else prepare(dict(kwargs[argument]))
            kwargs[argument] = options_class(**values).check()
            return command(*args, **kwargs)

        return group.into(argument)(with_object)
    return decorate


# ---- files an artifact points at (issue 27): read only when the user names them ----


def trusted_robot(reach, named: str | None, what: str = "the reach map") -> None:
    """Refuse ``reach`` (an ``artifacts.Reach``) whose ``robot`` is a file (a cell file or a URDF)
    unless it carries its robot's copy (``robot_embedded``, checked against ``robot_digest``:
    the robot is then built from it, reading no file, ``robot.embedded``) or ``named`` (the
    command's ``--robot``, which overrides the copy) is that same file; a ``named`` file is read as
    an input. The built-in robot is recorded by name and needs nothing."""
    from ..robot import embedded
    from ..robot.cell import BUILTIN_NAME

    embedded.forget()
    recorded = reach.robot or ""
    is_file = recorded.lower().endswith((".urdf", ".toml")) or (recorded not in ("", BUILTIN_NAME)
                                                                 and os.sep in recorded)
    if named is None:
        if is_file and not embedded.use(reach, what):
            raise UsageError(f"{what} was made for the robot file {shown(recorded)} and carries no copy of it (ssk "
                             "reach could not copy it and warned why, or an older ssk wrote it); "
                             f"ssk reads a robot file only when you name it: pass --robot {shown(recorded)} if you "
                             "trust it")
        return
    if not is_file:
        raise UsageError(f"{what} was made for the built-in robot {shown(recorded)}, not for --robot "
                         f"{shown(named)}: rerun ssk reach --robot {shown(named)}")
    same = os.path.abspath(recorded) == os.path.abspath(named)
    if not same:
        try:
            same = os.path.samefile(recorded, named)
        except OSError:
            same = False
    if not same:
        raise UsageError(f"{what} was made for the robot file {shown(recorded)}, not for --robot {shown(named)}: "
                         f"name the file it was made for, or rerun ssk reach --robot {shown(named)}")
    read_input(named)


def text_option(text: str) -> str:
    """A free-text option (``--title``) as valid Unicode: bytes of the command line that are
    not UTF-8 (surrogate escapes) become U+FFFD, so every writer (PNG, HTML) can encode it."""
    try:
        data = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:  # a surrogate that no byte made
        data = text.encode("utf-8", "surrogatepass")
    return data.decode("utf-8", "replace")


def station_files(values: dict) -> dict:
    """``prepare`` of the loading options: each ``--scanner`` value naming a station file
    (.csv/.json, :func:`ssk_cli.surface.scanners.read_stations`) replaced by its stations in
    order, their scan ids put in ``scanner_scan`` (every station carries one or none does)."""
    from ..surface.scanners import STATION_FILE_SUFFIXES, read_stations

    texts = values.get("scanner") or ()
    if not any(t.lower().rsplit(".", 1)[-1] in STATION_FILE_SUFFIXES for t in texts):
        return values
    stations, ids = [], []
    for text in texts:
        if text.lower().rsplit(".", 1)[-1] in STATION_FILE_SUFFIXES:
            positions, scans = read_stations(*read_input(text))
            stations += [",".join(repr(float(c)) for c in p) for p in positions]
            ids += [None] * len(positions) if scans is None else [int(k) for k in scans]
        else:
            stations.append(text)
            ids.append(None)
    if any(k is not None for k in ids) and any(k is None for k in ids):
        raise UsageError("--scanner: some stations carry a scan id (from a station file) and some do not; give "
                         "the ids for every station or for none")
    values["scanner"] = stations or None
    values["scanner_scan"] = tuple(ids) if stations and ids[0] is not None else None
    return values


def polygon_file(values: dict) -> dict:
    """``prepare`` of the unwrap options: a ``--crop-polygon`` naming a .csv (U,V a line, ``#``
    comments) or .json (``[[U, V], ...]``) file replaced by its vertices, metres in Ω."""
    import json

    import numpy as np

    text = values.get("crop_polygon")
    if text is None or text.lower().rsplit(".", 1)[-1] not in ("csv", "json"):
        return values
    name, data = read_input(text)
    try:
        body = data.decode("utf-8")
        if name.lower().endswith(".json"):
            rows = json.loads(body)
        else:
            rows = [[float(c) for c in line.split("#")[0].split(",")] for line in body.splitlines()
                    if line.split("#")[0].strip()]
        points = np.asarray(rows, dtype=float)
    except (ValueError, TypeError, UnicodeDecodeError):
        points = None
    if points is None or points.ndim != 2 or points.shape[1] != 2:
        raise InputError(f"{name}: --crop-polygon's file must list U,V numbers, one vertex a line (.csv) or "
                         f"[[U, V], ...] (.json)")
    values["crop_polygon"] = tuple((float(u), float(v)) for u, v in points)
    return values
