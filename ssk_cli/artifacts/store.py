"""Artifacts as files: read one (a path or ``-`` = stdin) checking its kind, write one atomically.

The safe file plumbing lives in :mod:`ssk_cli.files`; writing to stdout (and what a terminal
may receive) is the CLI's rule (:func:`ssk_cli.cli.common.write_output`).
"""

from __future__ import annotations

import os
from typing import Iterable

from .. import files
from ..errors import ArtifactError
from .hdf5 import from_bytes, to_bytes
from .schema import Artifact


def read_bytes(path: str | os.PathLike) -> bytes:
    """Bytes of a file, or of stdin for ``-``."""
    return files.read_bytes(path)


def read_artifact(path: str | os.PathLike, kinds: type[Artifact] | tuple[type[Artifact], ...] | None = None,
                  data: bytes | None = None) -> Artifact:
    """Read an artifact file (``-`` = stdin) and check it is one of ``kinds``.

    A subclass counts as its parent (a ``uv`` is accepted where a ``surface`` is wanted).
    """
    where = "stdin" if str(path) == "-" else files.shown(path)
    art = from_bytes(read_bytes(path) if data is None else data, where)
    if kinds is not None:
        kinds_t = kinds if isinstance(kinds, tuple) else (kinds,)
        if not isinstance(art, kinds_t):
            wanted = " or ".join(f"ssk.{k.kind}/{k.major}" for k in kinds_t)
            raise ArtifactError(f"{where} is {art.schema}, but this stage needs {wanted}")
    return art


def write_atomic(path: str | os.PathLike, data: bytes, protect: Iterable[tuple[int, int]] = ()) -> None:
    """Write bytes to what ``path`` names: a regular file atomically (temporary file and
    rename), a FIFO or device streamed; never onto a ``protect``ed input (see ssk_cli.files)."""
    files.write_file(path, data, protect)


def save(art: Artifact, path: str | os.PathLike) -> None:
    """Python API: write an artifact to a file."""
    write_atomic(path, to_bytes(art))


def load(path: str | os.PathLike, kinds=None) -> Artifact:
    """Python API: read an artifact file."""
    return read_artifact(path, kinds)
