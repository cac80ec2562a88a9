"""Shared plumbing of the typer layer: the app, common options, error reporting, I/O.

Commands only parse options, read inputs, call the core, write the output and report.
"""

from __future__ import annotations

import os
import signal
import sys
import time
import traceback
import warnings
from typing import Any, Iterable

import typer

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - older typer
    from click import exceptions as click_exceptions
from typer.core import TyperGroup

from .. import artifacts as A
from .. import files
from ..errors import SskError, SskWarning, UsageError

_NO_ARGS_HELP = getattr(click_exceptions, "NoArgsIsHelpError", ())
STATE = {"debug": bool(os.environ.get("SSK_DEBUG"))}


def _error_line(message: str) -> None:
    _HELD.clear()
    text = " ".join(str(message).split())  # always one line
    print(f"ssk: error: {text}", file=sys.stderr)


#: SskWarnings of the running command: printed once it succeeds (before its summary line),
#: dropped when it fails, so that a failing command prints its one error line only
_HELD: list[str] = []


def flush_warnings() -> None:
    """Print the held ``ssk: warning:`` lines."""
    while _HELD:
        print(f"ssk: warning: {_HELD.pop(0)}", file=sys.stderr)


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
        return signal.signal(signal.SIGTERM, on_sigterm)
    except ValueError:  # not the main thread
        return None


class SskGroup(TyperGroup):
    """Click group that turns every failure into one ``ssk: error:`` line and exit 2."""

    def invoke(self, ctx):  # noqa: D401 - click API
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            raise _Interrupted(isinstance(exc, _Terminated)) from None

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
        try:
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
QUIET = typer.Option(False, "-q", "--quiet", help="no summary line on stderr")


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


def progress_enabled() -> bool:
    return sys.stderr.isatty()


def echo_err(text: str) -> None:
    print(text, file=sys.stderr)


def params(**kwargs: Any) -> dict:
    return {k: v for k, v in kwargs.items() if k not in ("debug", "quiet", "output")}
