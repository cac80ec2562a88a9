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
import dataclasses
from typing import Any, Iterable, List, Optional

import typer

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as click_exceptions
    from typer._click import globals as click_globals
except ImportError:  # pragma: no cover - older typer
    from click import exceptions as click_exceptions
    from click import globals as click_globals
import typer.main
from typer.core import TyperGroup

from .. import artifacts as A
from .. import files
from .. import progress
from ..errors import SskError, SskWarning, UsageError, name_options

_NO_ARGS_HELP = getattr(click_exceptions, "NoArgsIsHelpError", ())


@dataclasses.dataclass
class Invocation:
    """The state of one ``ssk`` command line, made by :meth:`SskGroup.main` and carried by click's
    context (``ctx.obj``): whether to show tracebacks and to be quiet, the flags core messages'
    `` `keywords` `` are printed as, the SskWarnings held until the command succeeds, and the
    (device, inode) of every input read (its outputs may not replace them)."""

    debug: bool = False
    quiet: bool = False
    flags: dict = dataclasses.field(default_factory=dict)
    held: list = dataclasses.field(default_factory=list)
    input_ids: set = dataclasses.field(default_factory=set)

    def show_warning(self, message, category, filename, lineno, file=None, line=None):
        """``warnings.showwarning`` while the command runs: SskWarnings held, others only with --debug."""
        if issubclass(category, SskWarning):
            self.held.append(str(message))
        elif self.debug:
            print(f"ssk: warning: {category.__name__}: {message} ({filename}:{lineno})", file=sys.stderr)

    def flush_warnings(self) -> None:
        """Print the held ``ssk: warning:`` lines."""
        while self.held:
            print(f"ssk: warning: {shown(name_options(self.held.pop(0), self.flags))}", file=sys.stderr)

    def error_line(self, message: str) -> None:
        """The one ``ssk: error:`` line of a failed command (its held warnings dropped)."""
        self.held.clear()
        text = " ".join(shown(name_options(message, self.flags)).split())  # always one line
        print(f"ssk: error: {text}", file=sys.stderr)


def current() -> Invocation:
    """The running command's :class:`Invocation` (a fresh one outside a command line, e.g. when a
    test calls a helper of this module directly)."""
    ctx = click_globals.get_current_context(silent=True)
    obj = ctx.find_root().obj if ctx is not None else None
    return obj if isinstance(obj, Invocation) else Invocation(debug=bool(os.environ.get("SSK_DEBUG")))


def quiet() -> bool:
    """Whether the running command was given ``-q``/``--quiet``."""
    return current().quiet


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


def flush_warnings() -> None:
    """Print the running command's held ``ssk: warning:`` lines (SskWarnings are held until the
    command succeeds, before its summary line, and dropped when it fails: a failing command
    prints its one error line only)."""
    current().flush_warnings()


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that ``finally`` blocks, atomic writes and worker pools
    clean up (the default SIGTERM kills at once: temporary files and pool workers would stay)."""


class _Interrupted(Exception):
    """A KeyboardInterrupt/SIGTERM inside a command, carried past typer (which would turn a
    KeyboardInterrupt into a silent exit 130) to :meth:`SskGroup.main`."""

    def __init__(self, terminated: bool):
        super().__init__("terminated" if terminated else "interrupted")
        self.exit_code = 128 + (signal.SIGTERM if terminated else signal.SIGINT)


class _ClosedPipe(Exception):
    """A BrokenPipeError of a command's printing, carried past click (which exits 1 on it) to
    :meth:`SskGroup.main` (exit 141 = 128 + SIGPIPE, as for an artifact's cut pipe)."""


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
    global _FORK_HOOK
    if not _FORK_HOOK:
        # a forked pool worker gets the default SIGTERM at once: with the inherited Python-level
        # handler a SIGTERM landing just before the worker blocks on its task queue's lock is
        # only flagged, the worker never wakes, and Pool.terminate waits for it forever
        os.register_at_fork(after_in_child=_default_sigterm)
        _FORK_HOOK = True
    return previous


#: whether this process has registered :func:`_default_sigterm` for its forks (once per process)
_FORK_HOOK = False


def _default_sigterm():
    try:
        if signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN, None):
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
    except ValueError:  # forked from a thread that is not the main one: nothing to reset here
        pass


def _set_debug(ctx: typer.Context, value: bool):
    if value:
        ctx.find_root().obj.debug = True
    return value


def _set_quiet(ctx: typer.Context, value: bool):
    if value:
        ctx.find_root().obj.quiet = True
        progress.set_reporter(None)
    return value


def common_options() -> list:
    """``--debug`` and ``-q``/``--quiet``, declared once: the group has them (``ssk --debug CMD``)
    and adds them to every command (``ssk CMD ... --debug``); they set the :class:`Invocation`
    and reach no command as a parameter (new objects at each call: click keeps state on them)."""
    probe = typer.Typer()

    @probe.command()
    def _common(debug: bool = typer.Option(False, "--debug", help="show the full traceback on error",
                                           callback=_set_debug, is_eager=True, expose_value=False),
                quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress and no summary line on stderr",
                                           callback=_set_quiet, is_eager=True, expose_value=False)):
        """(never called: its options are the product)"""

    return [p for p in typer.main.get_command(probe).params if p.name in ("debug", "quiet")]


class SskGroup(TyperGroup):
    """Click group that turns every failure into one ``ssk: error:`` line and exit 2, and gives
    every command the options of :func:`common_options`."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.params += common_options()
        for command in self.commands.values():
            self._add_common_options(command)

    def add_command(self, cmd, name=None):  # noqa: D401 - click API
        super().add_command(cmd, name)
        self._add_common_options(cmd)

    @staticmethod
    def _add_common_options(command) -> None:
        have = {name for p in command.params for name in p.opts}
        # before a command's --help (the last option click lists), as each command declared them
        command.params += [o for o in common_options() if not set(o.opts) & have]

    def resolve_command(self, ctx, args):  # noqa: D401 - click API
        name, command, rest = super().resolve_command(ctx, args)
        # core messages name `parameters`: shown as this command's flags, else another command's
        flags = {}
        for other in reversed(list(self.commands.values())):
            flags.update(_flags_of(other))
        flags.update(_flags_of(command))
        ctx.find_root().obj.flags = flags
        return name, command, rest

    def invoke(self, ctx):  # noqa: D401 - click API
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            from ..workers import signal_of       # a worker killed by SIGTERM counts as one

            raise _Interrupted(signal_of(exc) == signal.SIGTERM) from None
        except BrokenPipeError:     # past click, whose own handler exits 1 on EPIPE
            raise _ClosedPipe() from None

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
        if sys.stderr is None:      # started with '2>&-': print(file=None) would write to stdout
            sys.stderr = open(os.devnull, "w")
        if sys.stdout is None:      # started with '>&-': printing is an error, not silence
            sys.stdout = files.ClosedStdout()
        run = extra.setdefault("obj", Invocation(debug=bool(os.environ.get("SSK_DEBUG"))))
        progress.set_reporter(progress_reporter())
        with warnings.catch_warnings():          # the command's warnings go to it, and only while it runs
            warnings.showwarning = run.show_warning
            warnings.simplefilter("default", SskWarning)
            try:
                polish_help(self)
                rv = super().main(args=args, prog_name=prog_name or "ssk", **extra)
            except BaseException as exc:
                self._fail(run, exc)
            finally:
                progress.set_reporter(None)
            run.flush_warnings()
        _flush_stdout()
        sys.exit(rv if isinstance(rv, int) else 0)

    @staticmethod
    def _fail(run: Invocation, exc: BaseException) -> None:
        """Exit for ``exc``: the one ``ssk: error:`` line and the exit code it calls for."""
        try:
            raise exc
        except typer.Exit as exc:
            sys.exit(exc.exit_code)
        except typer.Abort:
            run.error_line("aborted")
            sys.exit(130)
        except _NO_ARGS_HELP as exc:
            print(exc.format_message() if hasattr(exc, "format_message") else exc, file=sys.stderr)
            sys.exit(2)
        except click_exceptions.ClickException as exc:
            if run.debug:
                traceback.print_exc()
            cmd = getattr(getattr(exc, "ctx", None), "command_path", "ssk")
            run.error_line(f"{exc.format_message()} (see '{cmd} --help')")
            sys.exit(2)
        except SskError as exc:
            if run.debug:
                traceback.print_exc()
            run.error_line(str(exc))
            if isinstance(exc, files.ClosedPipeError):
                _quiet_stdout()
            sys.exit(exc.exit_code)
        except _Interrupted as exc:
            run.error_line(f"{exc}; no output was written")
            sys.exit(exc.exit_code)
        except KeyboardInterrupt:
            run.error_line("interrupted; no output was written")
            sys.exit(130)
        except (BrokenPipeError, _ClosedPipe):    # text for a reader that stopped (`ssk info x | head -1`)
            _quiet_stdout()
            sys.exit(files.ClosedPipeError.exit_code)
        except OSError as exc:
            if exc.errno not in _WRITE_ERRNOS:
                raise
            run.error_line(f"cannot write ({exc.strerror}); free some space or choose another output")
            sys.exit(2)
        except MemoryError:
            run.error_line("out of memory; try a coarser resolution or a smaller input")
            sys.exit(2)
        except SystemExit:
            raise
        except Exception as exc:  # an ssk bug: still one line unless --debug
            if run.debug:
                traceback.print_exc()
            run.error_line(f"internal error ({type(exc).__name__}: {exc}); rerun with --debug and report it")
            sys.exit(2)


#: errno values of a write the file system refused (full, over quota, too large, read-only, I/O)
_WRITE_ERRNOS = {getattr(__import__("errno"), name) for name in ("ENOSPC", "EDQUOT", "EFBIG", "EROFS", "EIO")}


def _quiet_stdout() -> None:
    """After a closed pipe: point fd 1 at /dev/null, so that Python's flush at exit does not
    print a second complaint."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _flush_stdout() -> None:
    """Flush what the command printed (``info``'s text) now, while a refusal can still be one
    ``ssk: error:`` line and exit 2 (141 for a closed pipe) rather than Python's exit-time
    complaint with status 120."""
    if sys.stdout is None or getattr(sys.stdout, "ssk_closed", False):
        return
    try:
        sys.stdout.flush()
        try:
            fd = sys.stdout.fileno()
        except (OSError, ValueError, AttributeError):  # an in-memory stream (tests' CliRunner)
            return
        files._sync(fd)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(files.ClosedPipeError.exit_code)
    except (OSError, ValueError) as exc:
        current().error_line(f"cannot write stdout: {getattr(exc, 'strerror', None) or exc}; the printed text is cut")
        _quiet_stdout()
        sys.exit(2)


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


def read_input(path: str) -> tuple[str, bytes]:
    """(display name, bytes) of an input path or '-'; the file is remembered as an input."""
    name = "stdin" if path == "-" else str(path)
    data = A.read_bytes(path)
    if path != "-":
        ident = files.file_id(path)
        if ident is not None:
            current().input_ids.add(ident)
    return name, data


def write_output(data: bytes, output: str | None, *, binary: bool = True) -> str:
    """:func:`ssk_cli.artifacts.write_output`, refusing to overwrite any input of the command."""
    return A.write_output(data, output, binary=binary, protect=frozenset(current().input_ids))


def write_file(path, data: bytes) -> None:
    """Write one file of a folder output, refusing to overwrite any input of the command."""
    A.write_atomic(path, data, protect=frozenset(current().input_ids))


def partial_output(output: str | None) -> str | None:
    """Where a command interrupted with ``-o output`` writes what it finished: beside it as
    ``NAME.partial.SUFFIX`` (``run.h5`` → ``run.partial.h5``), never over ``output``, which may
    hold an earlier complete result; ``NAME.partial.2.SUFFIX``, ... when that name holds
    something that is not an earlier partial (an incomplete ssk.run) of ours. None for stdout
    or an output that is not a regular file's path (a FIFO, a device)."""
    import stat as _stat
    from pathlib import Path

    if output is None or str(output) == "-":
        return None
    out = Path(output)
    try:
        if not _stat.S_ISREG(os.stat(out).st_mode):
            return None
    except FileNotFoundError:
        pass
    except OSError:
        return None
    suffix = out.suffix or ".h5"
    for k in range(1, 100):
        candidate = out.with_name(f"{out.stem if out.suffix else out.name}.partial{'' if k == 1 else f'.{k}'}{suffix}")
        if not os.path.lexists(candidate) or _is_partial_run(candidate):
            return str(candidate)
    return None


def _is_partial_run(path) -> bool:
    try:
        art = A.load(path)
    except Exception:       # not an artifact of ours: never replaced
        return False
    return getattr(art, "kind", None) == "run" and not bool(getattr(art, "complete", True))


def read_artifact(path: str, kinds=None) -> tuple[A.Artifact, tuple[str, bytes]]:
    """The artifact at ``path`` (checked against ``kinds``) and its (name, bytes) for provenance."""
    name, data = read_input(path)
    return A.read_artifact(path, kinds, data=data), (name, data)


def finish(art: A.Artifact, output: str | None, summary: str, *, inputs: Iterable[tuple[str, bytes]] = (),
           parameters: dict | None = None, seed: int | None = None, quiet: bool | None = None,
           started: float | None = None) -> None:
    """Attach provenance, write the artifact atomically, print the one-line summary (not with
    ``quiet``; default: the command's ``-q``)."""
    art.provenance = A.make_provenance(inputs, parameters, seed)
    where = A.write_artifact(art, output, protect=frozenset(current().input_ids))
    flush_warnings()
    if not (current().quiet if quiet is None else quiet):
        took = f" in {time.perf_counter() - started:.2f} s" if started is not None else ""
        print(shown(f"ssk: {summary} -> {where}{took}"), file=sys.stderr)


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
    scanner mount), else the built-in cell's.
    A sensor on the robot: offsets within SENSOR_POSE_MAX_OFFSET m, angles within
    SENSOR_POSE_MAX_ANGLE rad (else one error line, not a scan of nothing)."""
    from .. import tolerances

    if default is None:
        from ..robot.ik import robot_cell

        default = robot_cell().scanner_pose
    pose = parse_floats(text, 6, "--sensor-pose") or tuple(default)
    if max(abs(v) for v in pose[:3]) > tolerances.SENSOR_POSE_MAX_OFFSET:
        raise UsageError(f"--sensor-pose puts the sensor {max(abs(v) for v in pose[:3]):g} m from the base; a sensor "
                         f"on the robot is within {tolerances.SENSOR_POSE_MAX_OFFSET:g} m (x,y,z in metres)")
    if max(abs(v) for v in pose[3:]) > tolerances.SENSOR_POSE_MAX_ANGLE:
        raise UsageError(f"--sensor-pose angles are radians within ±{tolerances.SENSOR_POSE_MAX_ANGLE:g}, got "
                         f"{max(abs(v) for v in pose[3:]):g}")
    return pose


def parse_base_error(text: str | None, default: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """--base-error 'XY,YAW' -> (metres, degrees): standard deviations >= 0 and at most
    BASE_ERROR_MAX_XY m, BASE_ERROR_MAX_YAW degrees; None -> ``default``."""
    from .. import tolerances

    errors = parse_floats(text, 2, "--base-error") or tuple(default)
    if errors[0] < 0 or errors[1] < 0:
        raise UsageError(f"--base-error wants standard deviations >= 0 (metres, degrees), got '{text}'")
    if errors[0] > tolerances.BASE_ERROR_MAX_XY or errors[1] > tolerances.BASE_ERROR_MAX_YAW:
        raise UsageError(f"--base-error {errors[0]:g},{errors[1]:g}: odometry errors are at most "
                         f"{tolerances.BASE_ERROR_MAX_XY:g} m and {tolerances.BASE_ERROR_MAX_YAW:g} degrees "
                         f"(standard deviations); a base that far off its plan needs a new plan")
    return errors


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
    """Print one line on stderr, control characters escaped (:func:`shown`)."""
    print(shown(text), file=sys.stderr)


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

    from ..options import base_type, spec_of

    hints = options_class.types()
    declared = {}
    for field in options_class.fields():
        spec = spec_of(field)
        if spec.flag is None:
            continue
        kind, optional = base_type(hints[field.name])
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
from .. import tolerances as _tolerances  # noqa: E402  (constants only)

#: the options of reading a wall mesh or scan (``ssk surface``, passed on by ``ssk unwrap`` and
#: ``ssk map``)
LOADING = OptionGroup(
    viewpoint=(Optional[str], typer.Option(
        None, "--viewpoint", metavar="X,Y,Z",
        help="the robot's side, metres, the file's frame: meshes are oriented toward it (one wound away from it is "
             "refused, see --flip-normals); clouds are oriented toward it where no station is known, and a cloud "
             "its stations saw from the other side is refused (default: meshes keep their face winding; clouds "
             "face the stations the file records (E57 scan poses, PCD VIEWPOINT, PLY ssk_viewpoint) or "
             "--scanner, else the shape's convex side, else the origin or -y, with a warning)")),
    voxel=(Optional[float], typer.Option(None, "--voxel", metavar="M",
                                         help="clouds: downsample to one point per cube of this side, metres "
                                              f"(default: keep every point of a cloud of up to "
                                              f"{_tolerances.CLOUD_MESH_POINTS:,}; a bigger one is thinned to cubes "
                                              f"leaving about that many)")),
    crop=(Optional[str], typer.Option(None, "--crop", metavar="XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX",
                                      help="keep only the part inside this box, metres (default: everything)")),
    crop_plane=(Optional[str], typer.Option(
        None, "--crop-plane", metavar="X,Y,Z,NX,NY,NZ,D",
        help="keep only the part within D metres of the plane through X,Y,Z (metres, the file's frame) with "
             "normal NX,NY,NZ: a facade's wall without what stands before or behind it (default: everything)")),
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
    scanner=(Optional[List[str]], typer.Option(
        None, "--scanner", metavar="X,Y,Z|FILE",
        help="clouds: a scanner station, metres, the file's frame, for files that record none (repeat it for "
             "several, or name a .csv/.json station file: one X,Y,Z or SCAN,X,Y,Z a line, SCAN the LAS "
             "point_source_id of the points that station saw; each point faces the nearest station that sees "
             "it, or the station its LAS point_source_id names) (default: the file's stations)")),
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
            "units": options["units"], "flip_normals": options["flip_normals"],
            **parse_scanners(options["scanner"]), "crop_plane": parse_crop_plane(options["crop_plane"])}


def parse_scanners(texts) -> dict:
    """``--scanner`` values -> {"scanner": [(x, y, z), ...] or None, "scanner_scan": ids or None}:
    each value X,Y,Z, or a station file (.csv/.json, ``surface.scanners.read_stations``: one
    station a line or entry, with an optional scan id) whose stations are added in order."""
    from ..surface.scanners import STATION_FILE_SUFFIXES, read_stations

    stations, ids = [], []
    for text in texts or ():
        if text.lower().rsplit(".", 1)[-1] in STATION_FILE_SUFFIXES:
            positions, scans = read_stations(*read_input(text))
            stations += [tuple(map(float, p)) for p in positions]
            ids += [None] * len(positions) if scans is None else [int(k) for k in scans]
        else:
            stations.append(parse_floats(text, 3, "--scanner"))
            ids.append(None)
    if any(k is not None for k in ids) and any(k is None for k in ids):
        raise UsageError("--scanner: some stations carry a scan id (from a station file) and some do not; give "
                         "the ids for every station or for none")
    return {"scanner": stations or None, "scanner_scan": ids if stations and ids[0] is not None else None}


def parse_crop_plane(text: str | None):
    """'x,y,z,nx,ny,nz,d' -> seven floats: a point, a non-zero normal and a distance > 0."""
    plane = parse_floats(text, 7, "--crop-plane")
    if plane is not None and (not any(plane[3:6]) or not plane[6] > 0):
        raise UsageError(f"--crop-plane wants X,Y,Z,NX,NY,NZ,D with a non-zero normal and a distance D > 0 metres, "
                         f"got '{text}'")
    return plane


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
                f"({report.neighbors} neighbours)")
    if report.noise < 1e-6:
        return ""
    return (f", residual {report.noise * 1000:.2g} mm at {report.spacing * 1000:.2g} mm spacing left as it is "
            f"(shape, or under the denoising threshold; --smooth-radius forces it)")


# ---- files an artifact points at (issue 27): read only when the user names them ----
ROBOT_FILE = typer.Option(
    None, "--robot", metavar="URDF",
    help="the robot URDF the reach map or plan was made for: an artifact that names a URDF file is read only "
         "when you name the same file here, so a crafted artifact cannot make ssk read a file you did not "
         "choose (default: the artifact's built-in robot)")


def trusted_robot(reach, named: str | None, what: str = "the reach map") -> None:
    """Refuse ``reach`` (an ``artifacts.Reach``) whose ``robot`` is a file (a cell file or a URDF)
    unless ``named`` (the command's ``--robot``) is that same file; a ``named`` file is read as
    an input. The built-in robot is recorded by name and needs nothing."""
    from ..robot.cell import BUILTIN_NAME

    recorded = reach.robot or ""
    is_file = recorded.lower().endswith((".urdf", ".toml")) or (recorded not in ("", BUILTIN_NAME)
                                                                 and os.sep in recorded)
    if named is None:
        if is_file:
            raise UsageError(f"{what} was made for the robot file {shown(recorded)}; ssk reads a robot file only "
                             f"when you name it: pass --robot {shown(recorded)} if you trust it")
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


_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def shown(text: Any) -> str:
    """``text`` safe to print on a terminal or in a one-line log: control characters (ESC, CR,
    newline, C1, bidirectional overrides) as ``\\xNN``/``\\uNNNN`` escapes, undecodable bytes
    (surrogate escapes of a file name) as ``\\xNN``; everything else as it is. Every summary
    and echo of a file name or a string from an artifact goes through it."""
    text = str(text)
    out = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}" if ord(m.group()) < 0x100 else f"\\u{ord(m.group()):04x}",
                       text)
    if any("\udc80" <= ch <= "\udcff" or "\ud800" <= ch <= "\udfff" for ch in out):
        out = "".join(f"\\x{ord(ch) - 0xdc00:02x}" if "\udc80" <= ch <= "\udcff" else
                      (f"\\u{ord(ch):04x}" if "\ud800" <= ch <= "\udfff" else ch) for ch in out)
    return out


def text_option(text: str) -> str:
    """A free-text option (``--title``) as valid Unicode: bytes of the command line that are
    not UTF-8 (surrogate escapes) become U+FFFD, so every writer (PNG, HTML) can encode it."""
    try:
        data = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:  # a surrogate that no byte made
        data = text.encode("utf-8", "surrogatepass")
    return data.decode("utf-8", "replace")
