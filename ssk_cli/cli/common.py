"""Shared plumbing of the typer layer: the app, common options, error reporting, I/O.

Commands only parse options, read inputs, call the core, write the output and report.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import time
import traceback
import warnings
from typing import Any, Iterable, Optional

import typer

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - older typer
    from click import exceptions as click_exceptions
from typer.core import TyperGroup

from .. import artifacts as A
from .. import files
from .. import progress
from ..errors import SskError, SskWarning, UsageError, name_options

_NO_ARGS_HELP = getattr(click_exceptions, "NoArgsIsHelpError", ())
STATE = {"debug": bool(os.environ.get("SSK_DEBUG"))}


def _flags_of(command) -> dict[str, str]:
    """keyword → flag of a click command's options (``no_<name>`` → a boolean's ``--no-…``)."""
    flags = {}
    for param in getattr(command, "params", []):
        long = [o for o in param.opts if o.startswith("--")] or list(param.opts)
        if param.name and long:
            flags[param.name] = long[0]
        secondary = [o for o in getattr(param, "secondary_opts", []) if o.startswith("--")]
        if param.name and secondary:
            flags["no_" + param.name] = secondary[0]
    return flags


def _error_line(message: str) -> None:
    _HELD.clear()
    text = " ".join(name_options(message, STATE.get("flags")).split())  # always one line
    print(f"ssk: error: {text}", file=sys.stderr)


#: SskWarnings of the running command: printed once it succeeds (before its summary line),
#: dropped when it fails, so that a failing command prints its one error line only
_HELD: list[str] = []


def flush_warnings() -> None:
    """Print the held ``ssk: warning:`` lines."""
    while _HELD:
        print(f"ssk: warning: {name_options(_HELD.pop(0), STATE.get('flags'))}", file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, SskWarning):
        _HELD.append(str(message))
    elif STATE["debug"]:
        print(f"ssk: warning: {category.__name__}: {message} ({filename}:{lineno})", file=sys.stderr)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that ``finally`` blocks, atomic writes and worker pools
    clean up (the default SIGTERM kills at once: temporary files and pool workers would stay)."""


class _Interrupted(Exception):
    """A KeyboardInterrupt/SIGTERM inside a command, carried past typer (which would turn a
    KeyboardInterrupt into a silent exit 130) to :meth:`SskGroup.main`."""

    def __init__(self, terminated: bool):
        super().__init__("terminated" if terminated else "interrupted")
        self.exit_code = 128 + (signal.SIGTERM if terminated else signal.SIGINT)


def _install_sigterm():
    """Turn SIGTERM into :class:`_Terminated` in this process (not in forked workers, which die
    as before); returns the previous handler, or None when handlers cannot be set here."""
    main_pid = os.getpid()

    def on_sigterm(signum, frame):
        if os.getpid() != main_pid:  # a forked worker inherited this handler: die the default way
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        raise _Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, on_sigterm)
    except ValueError:  # not the main thread
        return None
    if not STATE.get("fork_hook"):
        # a forked pool worker gets the default SIGTERM at once: with the inherited Python-level
        # handler a SIGTERM landing just before the worker blocks on its task queue's lock is
        # only flagged, the worker never wakes, and Pool.terminate waits for it forever
        os.register_at_fork(after_in_child=_default_sigterm)
        STATE["fork_hook"] = True
    return previous


def _default_sigterm():
    try:
        if signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN, None):
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
    except ValueError:  # forked from a thread that is not the main one: nothing to reset here
        pass


class SskGroup(TyperGroup):
    """Click group that turns every failure into one ``ssk: error:`` line and exit 2."""

    def resolve_command(self, ctx, args):  # noqa: D401 - click API
        name, command, rest = super().resolve_command(ctx, args)
        # core messages name `parameters`: shown as this command's flags, else another command's
        flags = {}
        for other in reversed(list(self.commands.values())):
            flags.update(_flags_of(other))
        flags.update(_flags_of(command))
        STATE["flags"] = flags
        return name, command, rest

    def invoke(self, ctx):  # noqa: D401 - click API
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            raise _Interrupted(isinstance(exc, _Terminated)) from None

    def format_commands(self, ctx, formatter):  # noqa: D401 - click API
        """The command list with each command's whole first sentence (click cuts it at ~45 characters)."""
        rows = []
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, first_sentence(cmd.help or "")))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def main(self, args=None, prog_name=None, **extra):  # noqa: D401 - click API
        previous = _install_sigterm()
        try:
            self._main(args, prog_name, extra)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

    def _main(self, args, prog_name, extra):
        extra["standalone_mode"] = False
        STATE["debug"] = bool(os.environ.get("SSK_DEBUG"))
        warnings.showwarning = _show_warning
        warnings.simplefilter("default", SskWarning)
        _HELD.clear()
        _INPUT_IDS.clear()
        progress.set_reporter(progress_reporter())
        try:
            polish_help(self)
            rv = super().main(args=args, prog_name=prog_name or "ssk", **extra)
        except typer.Exit as exc:
            sys.exit(exc.exit_code)
        except typer.Abort:
            _error_line("aborted")
            sys.exit(130)
        except _NO_ARGS_HELP as exc:
            print(exc.format_message() if hasattr(exc, "format_message") else exc, file=sys.stderr)
            sys.exit(2)
        except click_exceptions.ClickException as exc:
            if STATE["debug"]:
                traceback.print_exc()
            cmd = getattr(getattr(exc, "ctx", None), "command_path", "ssk")
            _error_line(f"{exc.format_message()} (see '{cmd} --help')")
            sys.exit(2)
        except SskError as exc:
            if STATE["debug"]:
                traceback.print_exc()
            _error_line(str(exc))
            sys.exit(exc.exit_code)
        except _Interrupted as exc:
            _error_line(f"{exc}; no output was written")
            sys.exit(exc.exit_code)
        except KeyboardInterrupt:
            _error_line("interrupted; no output was written")
            sys.exit(130)
        except BrokenPipeError:
            sys.exit(1)
        except MemoryError:
            _error_line("out of memory; try a coarser resolution or a smaller input")
            sys.exit(2)
        except Exception as exc:  # an ssk bug: still one line unless --debug
            if STATE["debug"]:
                traceback.print_exc()
            _error_line(f"internal error ({type(exc).__name__}: {exc}); rerun with --debug and report it")
            sys.exit(2)
        finally:
            progress.set_reporter(None)
        flush_warnings()
        sys.exit(rv if isinstance(rv, int) else 0)


app = typer.Typer(
    cls=SskGroup,
    name="ssk",
    help="Robotic pen art on large, non-planar walls. Each stage reads and writes HDF5 artifacts "
         "(see docs/formats.md); lengths in metres, angles in radians unless an option says DEG.",
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)


#: a sentence ends at '. ' before a capital, not after an abbreviation ('Figs. 10', 'e.g. X')
_SENTENCE_END = re.compile(r"(?<!\bFigs)(?<!\bFig)(?<!\bEq)(?<!\be\.g)(?<!\bi\.e)(?<!\bvs)\.\s+(?=[A-Z(])")


def first_sentence(text: str) -> str:
    """The first sentence of a docstring, on one line."""
    text = " ".join(text.split())
    end = _SENTENCE_END.search(text)
    return text[: end.start() + 1] if end else text


def polish_help(group) -> None:
    """Make every command's --help alike: arguments named in capitals, and no default printed
    twice (an option whose help text already states its default does not get '[default: …]')."""
    for cmd in group.commands.values():
        for param in cmd.params:
            if param.param_type_name == "argument" and not param.metavar:
                param.metavar = (param.name or "").upper()
            elif param.param_type_name == "option" and "default" in (getattr(param, "help", "") or "").lower():
                param.show_default = False


def _print_version(value: bool):
    if value:
        from .. import __version__

        print(f"ssk {__version__}")
        raise typer.Exit()
    return value


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                       help="print the version of ssk and exit")):
    """Robotic pen art on large, non-planar walls."""


def _set_debug(value: bool):
    if value:
        STATE["debug"] = True
    return value


# ---- common options (the same spelling on every command, GDAL-style) ----
def output_option(help_text: str = "output artifact (HDF5); '-' or omitted = stdout when piped"):
    return typer.Option(None, "-o", "--output", help=help_text, metavar="PATH")


DEBUG = typer.Option(False, "--debug", help="show the full traceback on error", callback=_set_debug,
                     is_eager=True)
SEED = typer.Option(0, "--seed", metavar="S", help="random seed (integer 0 .. 2^63-1): same seed, same result",
                    min=0, max=2 ** 63 - 1)


def _set_quiet(value: bool):
    if value:
        progress.set_reporter(None)
    return value


QUIET = typer.Option(False, "-q", "--quiet", help="no progress and no summary line on stderr", callback=_set_quiet,
                     is_eager=True)


def max_points_option():
    from .. import tolerances

    return typer.Option(tolerances.MAX_POINTS, "--max-points", min=1, metavar="N",
                        help=f"refuse to make more than N drawing points or poses (a guard against "
                             f"runaway densities) [default: {tolerances.MAX_POINTS}]", show_default=False)


#: (device, inode) of every file the running command read: its outputs may not replace them
_INPUT_IDS: set[tuple[int, int]] = set()


def read_input(path: str) -> tuple[str, bytes]:
    """(display name, bytes) of an input path or '-'; the file is remembered as an input."""
    name = "stdin" if path == "-" else str(path)
    data = A.read_bytes(path)
    if path != "-":
        ident = files.file_id(path)
        if ident is not None:
            _INPUT_IDS.add(ident)
    return name, data


def write_output(data: bytes, output: str | None, *, binary: bool = True) -> str:
    """:func:`ssk_cli.artifacts.write_output`, refusing to overwrite any input of the command."""
    return A.write_output(data, output, binary=binary, protect=frozenset(_INPUT_IDS))


def write_file(path, data: bytes) -> None:
    """Write one file of a folder output, refusing to overwrite any input of the command."""
    A.write_atomic(path, data, protect=frozenset(_INPUT_IDS))


def read_artifact(path: str, kinds=None) -> tuple[A.Artifact, tuple[str, bytes]]:
    """The artifact at ``path`` (checked against ``kinds``) and its (name, bytes) for provenance."""
    name, data = read_input(path)
    return A.read_artifact(path, kinds, data=data), (name, data)


def finish(art: A.Artifact, output: str | None, summary: str, *, inputs: Iterable[tuple[str, bytes]] = (),
           parameters: dict | None = None, seed: int | None = None, quiet: bool = False,
           started: float | None = None) -> None:
    """Attach provenance, write the artifact atomically, print the one-line summary."""
    art.provenance = A.make_provenance(inputs, parameters, seed)
    where = A.write_artifact(art, output, protect=frozenset(_INPUT_IDS))
    flush_warnings()
    if not quiet:
        took = f" in {time.perf_counter() - started:.2f} s" if started is not None else ""
        print(f"ssk: {summary} -> {where}{took}", file=sys.stderr)


def parse_floats(text: str | None, count: int, option: str) -> tuple[float, ...] | None:
    """Parse 'a,b,c' into ``count`` floats; a clear error otherwise."""
    if text is None:
        return None
    parts = [p for p in text.replace(" ", "").split(",") if p != ""]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise UsageError(f"{option} expects {count} comma-separated numbers, got '{text}'") from None
    if len(values) != count:
        raise UsageError(f"{option} expects {count} comma-separated numbers, got {len(values)} in '{text}'")
    if not all(map(_finite, values)):
        raise UsageError(f"{option} values must be finite, got '{text}'")
    return values


SENSOR_POSE = typer.Option(None, "--sensor-pose", metavar="X,Y,Z,ROLL,PITCH,YAW",
                           help="the wall scanner's pose in the base frame, metres and radians (R = Rz(yaw) "
                                "Ry(pitch) Rx(roll), pitch > 0 looks down); default the robot cell's [scanner] "
                                "pose (docs/robot.md)")


def parse_sensor_pose(text: str | None, default=None) -> tuple[float, ...]:
    """--sensor-pose 'x,y,z,roll,pitch,yaw' -> six floats; None -> ``default`` (the robot cell's
    scanner mount), else the built-in cell's."""
    if default is None:
        from ..robot.ik import robot_cell

        default = robot_cell().scanner_pose
    return parse_floats(text, 6, "--sensor-pose") or tuple(default)


def parse_crop(text: str | None):
    """'xmin,xmax,ymin,ymax,zmin,zmax' -> six floats with min < max on each axis."""
    crop = parse_floats(text, 6, "--crop")
    if crop is not None and any(crop[2 * k] >= crop[2 * k + 1] for k in range(3)):
        raise UsageError(f"--crop wants xmin,xmax,ymin,ymax,zmin,zmax with each min below its max, got '{text}'")
    return crop


def positive_length(value: float | None, option: str) -> float | None:
    """``value`` unchanged (None passes); a clear error unless it is a finite length > 0."""
    if value is not None and not (value > 0 and _finite(value)):
        raise UsageError(f"{option} must be a positive length in metres, got {value}")
    return value


def _finite(x: float) -> bool:
    return x == x and abs(x) != float("inf")


def progress_reporter():
    """The reporter of long work: a bar on a terminal (rich), else plain lines at most every
    ``$SSK_PROGRESS_INTERVAL`` seconds (default 5) for work past that long."""
    if sys.stderr.isatty():
        return _BarReporter()
    try:
        every = float(os.environ.get("SSK_PROGRESS_INTERVAL", "5"))
    except ValueError:
        every = 5.0
    return progress.LineReporter(sys.stderr, delay=every, interval=every)


class _BarReporter:
    """rich progress bars on stderr, one per open task (nested tasks indented)."""

    def __init__(self):
        self._bar = None
        self._ids: dict[int, Any] = {}

    def started(self, tasks):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        if self._bar is None:
            self._bar = Progress(TextColumn("ssk: {task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                 console=Console(stderr=True), transient=True)
            self._bar.start()
        inner = tasks[-1]
        label = "  " * (len(tasks) - 1) + inner.label
        self._ids[id(inner)] = self._bar.add_task(label, total=inner.total, completed=inner.done)

    def updated(self, tasks):
        inner = tasks[-1]
        if self._bar is not None and id(inner) in self._ids:
            label = "  " * (len(tasks) - 1) + inner.label + (f" [{inner.note}]" if inner.note else "")
            self._bar.update(self._ids[id(inner)], completed=inner.done, total=inner.total, description=label)

    def finished(self, tasks):
        inner = tasks[-1]
        if self._bar is not None and id(inner) in self._ids:
            self._bar.remove_task(self._ids.pop(id(inner)))
        if len(tasks) == 1 and self._bar is not None:
            self._bar.stop()
            self._bar = None


def echo_err(text: str) -> None:
    print(text, file=sys.stderr)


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



def options_into(options_class, argument: str):
    """``@options_into(CoverOptions, "options")`` under ``@app.command()``: the command's typer options
    generated from a stage's options dataclass (:mod:`ssk_cli.options`: flag, metavar, help and
    default declared once there), put where the command has its parameter ``argument``; the
    command is called with ``argument`` = the checked options object (an ``ssk: error`` line
    naming the flag when a value is refused). Fields without a flag stay at their defaults."""
    import functools

    from ..options import _base_type, spec_of

    hints = options_class.types()
    declared = {}
    for field in options_class.fields():
        spec = spec_of(field)
        if spec.flag is None:
            continue
        kind, optional = _base_type(hints[field.name])
        if spec.parse is not None or kind is tuple:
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
            kwargs[argument] = options_class(**kwargs[argument]).check()
            return command(*args, **kwargs)

        return group.into(argument)(with_object)
    return decorate

#: the options of reading a wall mesh or scan (``ssk surface``, passed on by ``ssk unwrap`` and
#: ``ssk map``)
LOADING = OptionGroup(
    viewpoint=(Optional[str], typer.Option(
        None, "--viewpoint", metavar="X,Y,Z",
        help="the robot's side: orient normals toward this point, metres, world frame; a mesh wound away from "
             "it is refused (see --flip-normals) (default: meshes keep their face winding; clouds use the "
             "PLY's ssk_viewpoint comment, else the scan origin 0,0,0, or far toward -y when the origin lies "
             "on the scan)")),
    voxel=(Optional[float], typer.Option(None, "--voxel", metavar="M",
                                         help="clouds: downsample to one point per cube of this side, metres "
                                              "(default: keep every point)")),
    crop=(Optional[str], typer.Option(None, "--crop", metavar="XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX",
                                      help="keep only the part inside this box, metres (default: everything)")),
    fill_holes=(bool, typer.Option(False, "--fill-holes", help="meshes: close inner holes with fans instead of "
                                                               "refusing (default: refuse)")),
    smooth=(bool, typer.Option(
        True, "--smooth/--no-smooth",
        help="denoise: move each point or mesh vertex onto a local quadric (moving least squares) fitted over a "
             "radius set from the estimated noise and spacing; clouds always, meshes when their estimated noise "
             "is measurement noise above 2 % of the vertex spacing (default: on)")),
    smooth_radius=(Optional[float], typer.Option(
        None, "--smooth-radius", metavar="M",
        help="fit radius of the denoising, metres; meshes are then always denoised (default: chosen from the "
             "estimated noise and spacing)")),
    units=(str, typer.Option("m", "--units", metavar="m|cm|mm|in",
                             help="length unit of the mesh's or scan's coordinates (default: m); a wall of "
                                  "implausible size warns")),
    flip_normals=(bool, typer.Option(
        False, "--flip-normals",
        help="meshes: reverse every face's winding, so the normals point the other way, for a mesh whose faces "
             "are wound away from the side the robot draws on (default: keep the file's winding)")),
)


def loading_parameters(options: dict) -> dict:
    """The :data:`LOADING` options' values as keyword arguments of ``load_surface_report``:
    parsed and checked (one ``ssk: error`` line when they are not)."""
    return {"viewpoint": parse_floats(options["viewpoint"], 3, "--viewpoint"),
            "voxel": positive_length(options["voxel"], "--voxel"), "crop": parse_crop(options["crop"]),
            "fill_holes": options["fill_holes"], "smooth": smoothing(options["smooth"], options["smooth_radius"]),
            "units": options["units"], "flip_normals": options["flip_normals"]}


def smoothing(smooth: bool, smooth_radius: float | None) -> bool | float:
    """The core's ``smooth`` argument from ``--smooth/--no-smooth`` and ``--smooth-radius``."""
    if positive_length(smooth_radius, "--smooth-radius") is None:
        return smooth
    if not smooth:
        raise UsageError("--smooth-radius and --no-smooth contradict each other: give one")
    return float(smooth_radius)


def smoothing_summary(report) -> str:
    """', noise 0.5 mm smoothed over 20 mm' for a mesh's smoothing report (or '' if none)."""
    if report is None or not report.noise and not report.smoothed:
        return ""
    if report.smoothed:
        return (f", noise {report.noise * 1000:.2g} mm smoothed over {report.radius * 1000:.0f} mm "
                f"({report.neighbours} neighbours)")
    if report.noise < 1e-6:
        return ""
    return (f", residual {report.noise * 1000:.2g} mm at {report.spacing * 1000:.2g} mm spacing left as it is "
            f"(shape, or under the denoising threshold; --smooth-radius forces it)")
