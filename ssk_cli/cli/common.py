"""Shared plumbing of the typer layer: the app and its group (one ``ssk: error`` line and the exit
code of every failure, signals, stdout), and — re-exported from the modules that hold them —
the invocation state (:mod:`.invocation`), input and output (:mod:`.output`), option plumbing
(:mod:`.plumbing`) and progress display (:mod:`.progress_bar`), so a command imports all it
needs from ``cli.common``.

Commands only parse options, read inputs, call the core, write the output and report.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import traceback
import warnings

import typer

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - older typer
    from click import exceptions as click_exceptions
import typer.main
from typer.core import TyperGroup

from .. import files
from .. import progress
from ..errors import SskError, SskWarning
from .invocation import Invocation, _flags_of, current, echo_err, flush_warnings, quiet, shown  # noqa: F401
from .output import finish, partial_output, read_artifact, read_input, write_file, write_output  # noqa: F401
from .plumbing import (SEED, OptionGroup, max_points_option, options_into, output_option, params,  # noqa: F401
                       parse_floats, polygon_file, positive_length, station_files, text_option, trusted_robot)
from .progress_bar import progress_reporter

_NO_ARGS_HELP = getattr(click_exceptions, "NoArgsIsHelpError", ())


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
                quiet: bool = typer.Option(False, "-q", "--quiet", help="no progress and no summary line on stderr",  # noqa: F811 (the flag, not cli.quiet())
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

