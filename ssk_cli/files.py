"""Reading input files and writing output files safely (no artifact encoding here).

Outputs go where their path points: a regular file (or a symlink to one) is replaced
atomically through a hidden temporary file ``.NAME.ssk<pid>-XXXX.tmp`` in the target's folder
and a rename; a FIFO, character or block device is opened and streamed into (it cannot be
renamed over). An output that is the same file as one of the command's inputs is refused. A new
file's permissions follow the umask; an existing file keeps its own. Temporary files of
ssk's own naming that a killed process left behind are removed on the next write there.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterable

from . import tolerances
from .errors import InputError, UsageError

#: a temporary file of ours older than this is stale even when its writer's pid is alive again
STALE_TMP_AGE = 24 * 3600.0
_TMP_RE = re.compile(r"^\.(?P<name>.+)\.ssk(?P<pid>\d+)-[A-Za-z0-9_]+\.tmp$")
#: the naming of ssk before the pid was part of it (tempfile's 8 characters): stale after an hour
_LEGACY_TMP_RE = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp$")
LEGACY_TMP_AGE = 3600.0


# ---- inputs ------------------------------------------------------------------------------
def file_id(path: str | os.PathLike) -> tuple[int, int] | None:
    """(device, inode) of what ``path`` names (symlinks followed), or None if it is absent."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


def read_bytes(path: str | os.PathLike, limit: int = tolerances.MAX_INPUT_BYTES) -> bytes:
    """Bytes of a file, or of stdin for ``-``; refuses more than ``limit`` bytes."""
    if str(path) == "-":
        if sys.stdin is None or sys.stdin.isatty():
            raise InputError("input '-' means stdin, but nothing is piped in: pipe an artifact or give a path")
        return _read_capped(sys.stdin.buffer, "stdin", limit)
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{shown(p)}: no such file; check the path") from None
    except PermissionError:
        raise InputError(f"{shown(p)}: permission denied (a folder on the way cannot be entered); "
                         f"check its permissions") from None
    except OSError as exc:
        raise InputError(f"{shown(p)}: cannot read ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{shown(p)} is a directory; give a file")
    try:
        with open(p, "rb") as fh:
            return _read_capped(fh, shown(p), limit)
    except OSError as exc:
        raise InputError(f"{shown(p)}: cannot read ({exc.strerror}); check its permissions") from None


def _read_capped(fh, where: str, limit: int) -> bytes:
    data = fh.read(limit + 1)
    if len(data) > limit:
        raise InputError(f"{where} is larger than {limit / 1e9:.3g} GB, the most ssk reads; "
                         f"crop or decimate it first")
    return data


def shown(p: str | os.PathLike) -> str:
    """A path for a message: long names cut in the middle."""
    text = str(p)
    return text if len(text) <= 160 else text[:70] + "…" + text[-70:]


# ---- outputs -----------------------------------------------------------------------------
def write_file(path: str | os.PathLike, data: bytes, protect: Iterable[tuple[int, int]] = ()) -> None:
    """Write ``data`` to what ``path`` names (see the module doc); never onto a ``protect``ed
    (device, inode), i.e. one of the command's inputs."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise UsageError(_write_problem(p, p.parent, exc)) from None
    if st is not None:
        if (st.st_dev, st.st_ino) in set(protect):
            raise UsageError(f"refusing to write {shown(p)}: it is one of this command's inputs and would be "
                             f"destroyed; give another -o")
        if stat.S_ISDIR(st.st_mode):
            raise UsageError(f"cannot write {shown(p)}: it is a directory; give a file name")
        if not stat.S_ISREG(st.st_mode):
            _stream(p, data)
            return
    target = Path(os.path.realpath(p))
    _replace_atomically(target, data, None if st is None else stat.S_IMODE(st.st_mode), display=p)


def _stream(p: Path, data: bytes) -> None:
    """Write into a FIFO, device or socket-like node without replacing it."""
    try:
        with open(p, "wb", buffering=0) as fh:
            view = memoryview(data)
            while view:
                view = view[fh.write(view):]
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            raise UsageError(f"cannot write {shown(p)}: the reader closed it") from None
        raise UsageError(f"cannot write {shown(p)}: {exc.strerror}") from None


def _replace_atomically(target: Path, data: bytes, mode: int | None, display: Path) -> None:
    parent = target.parent
    if not parent.is_dir():
        raise UsageError(f"cannot write {shown(display)}: the folder {shown(parent)} does not exist; create it first")
    clean_stale_tmp(parent, target.name)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.ssk{os.getpid()}-", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise UsageError(_write_problem(display, parent, exc)) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _new_file_mode() if mode is None else mode)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise UsageError(_write_problem(display, parent, exc)) from None
        raise


def _write_problem(display: Path, parent: Path, exc: OSError) -> str:
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return f"cannot write {shown(display)}: the folder {shown(parent)} is not writable; choose another -o"
    if exc.errno == errno.ENAMETOOLONG:
        return f"cannot write {shown(display)}: the file name is too long for the file system; choose a shorter -o"
    if exc.errno == errno.ENOSPC:
        return f"cannot write {shown(display)}: no space left on the device; free some or choose another -o"
    return f"cannot write {shown(display)}: {exc.strerror}"


def _new_file_mode() -> int:
    """0666 minus the process umask: the mode ``open()`` would give a new file."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def clean_stale_tmp(folder: Path, name: str, now: float | None = None) -> list[Path]:
    """Remove ``.NAME.ssk<pid>-XXXX.tmp`` files in ``folder`` whose writer is gone (its pid is
    not running) or that are older than a day, and ``.NAME.XXXXXXXX.tmp`` ones (the naming of
    earlier ssk versions) older than an hour; return what was removed. Other files are never
    touched."""
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP_RE.match(entry.name)
        legacy = None if m else _LEGACY_TMP_RE.match(entry.name)
        if not (m or legacy) or (m or legacy)["name"] != name or (m and int(m["pid"]) == os.getpid()):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(st.st_mode):
                continue
            age = now - st.st_mtime
            if (m and _pid_alive(int(m["pid"])) and age < STALE_TMP_AGE) or (legacy and age < LEGACY_TMP_AGE):
                continue
            os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError, ValueError):
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def silenced(fd: int):
    """File descriptor ``fd`` (1 = stdout, 2 = stderr) sent to /dev/null inside the block, so
    that C code printing there (pybullet's and HiGHS's banners) cannot corrupt an artifact piped
    to stdout or the CLI's one stderr line. Python's buffer of that stream is flushed first;
    without a real descriptor (an embedded interpreter) the block runs as it is."""
    stream = {1: sys.stdout, 2: sys.stderr}.get(fd)
    try:
        if stream is not None:
            stream.flush()
        saved = os.dup(fd)
    except (OSError, ValueError):
        saved = None
    if saved is None:
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)
