"""The CLI's inputs and outputs: an input read and remembered (so no output replaces it), an
output written (a file atomically, or stdout when it is no terminal), an artifact's provenance
attached and its one summary line printed. Part of the CLI's plumbing (``cli.common`` re-exports it)."""

from __future__ import annotations

import os
import sys
import time
from typing import Iterable

from .. import artifacts as A
from .. import files
from ..errors import UsageError
from .invocation import current, flush_warnings, shown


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
    """Write ``data`` to ``output`` (a path, ``-`` or None = stdout when it is not a terminal),
    never over an input of the command; returns a short name of where it went. The CLI's rule of
    terminals: binary data is not written to one, and without ``-o`` a terminal gets nothing."""
    if output is None or str(output) == "-":
        from .. import files

        stream = sys.stdout
        if stream is not None and binary and stream.isatty():
            raise UsageError("refusing to write a binary artifact to the terminal: give -o FILE or pipe it")
        if stream is not None and output is None and stream.isatty():
            raise UsageError("no output given: use -o FILE")
        files.write_stdout(data)     # every byte, or one error (full, read-only, closed, /dev/full)
        return "stdout"
    A.write_atomic(output, data, protect=frozenset(current().input_ids))
    return str(output)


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
    where = write_output(A.to_bytes(art), output)      # validated and encoded, then written
    flush_warnings()
    if not (current().quiet if quiet is None else quiet):
        took = f" in {time.perf_counter() - started:.2f} s" if started is not None else ""
        print(shown(f"ssk: {summary} -> {where}{took}"), file=sys.stderr)
