"""The state of one ``ssk`` command line (:class:`Invocation`: --debug, -q, the flags core messages
are printed as, the held warnings, the inputs read) and the text safety of every line printed
(:func:`shown`, :func:`echo_err`). Part of the CLI's plumbing (``cli.common`` re-exports it)."""

from __future__ import annotations

import dataclasses
import os
import re
import sys
from typing import Any

try:  # typer >= 0.20 vendors click
    from typer._click import globals as click_globals
except ImportError:  # pragma: no cover - older typer
    from click import globals as click_globals

from ..errors import SskWarning, name_options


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


def echo_err(text: str) -> None:
    """Print one line on stderr, control characters escaped (:func:`shown`)."""
    print(shown(text), file=sys.stderr)
