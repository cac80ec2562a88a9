"""Reading input files and writing output files safely (no artifact encoding here).

Outputs go where their path points: a regular file (or a symlink to one) is replaced
atomically through a hidden temporary file ``.NAME.ssk<pid>-XXXX.tmp`` in the target's folder
and a rename; a FIFO, character or block device is opened and streamed into (it cannot be
renamed over). An output that is the same file as one of the command's inputs is refused. A new
file's permissions follow the umask; an existing file keeps its own. Temporary files of
ssk's own naming that a killed process left behind are removed on the next write there.

Every write is checked to the last byte (:func:`write_all`): a short write — a file system
filling up mid-write, ``/dev/full``, a closed pipe, a stdout the process was started without —
is one :class:`~ssk_cli.errors.UsageError` saying how much was written (exit 2; a closed pipe
exits 141 = 128 + SIGPIPE, as a writer killed by it would), never a cut file and exit 0. A new
folder (:func:`write_new_folder`) appears whole or not at all; scratch folders under $TMPDIR
(:func:`scratch_folder`) carry the pid, so those of a killed process are removed by the next.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import signal
import stat
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from . import tolerances
from .errors import InputError, UsageError

#: a temporary file of ours older than this is stale even when its writer's pid is alive again
STALE_TMP_AGE = 24 * 3600.0
_TMP_RE = re.compile(r"^\.(?P<name>.+)\.ssk(?P<pid>\d+)-[A-Za-z0-9_]+\.tmp$")
#: a new folder of :func:`write_new_folder` being written (renamed to NAME when complete)
_TMP_DIR_RE = re.compile(r"^\.(?P<name>.+)\.ssk(?P<pid>\d+)-[A-Za-z0-9_]+\.tmpdir$")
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


class ClosedPipeError(UsageError):
    """The reader of a pipe ssk writes into closed it before all was written: the output is cut.
    Exit status 141 = 128 + SIGPIPE, what a shell shows for a writer killed by a closed pipe
    (as coreutils' are), so ``set -o pipefail`` scripts see the usual status; with one line."""

    exit_code = 128 + signal.SIGPIPE


def write_all(fd: int, data: bytes) -> int:
    """Write all of ``data`` to the file descriptor ``fd`` with ``os.write`` until every byte
    is taken (a short write — a file system filling up takes part of a write and refuses the
    rest — is continued, so the refusal is seen); return the bytes written. Raises OSError, with
    ``written`` set on it to the bytes taken before it (0 bytes taken is ENOSPC)."""
    view = memoryview(data).cast("B")
    written = 0
    while written < len(view):
        try:
            n = os.write(fd, view[written:written + (1 << 30)])
        except InterruptedError:
            continue
        except OSError as exc:
            exc.written = written
            raise
        if not n:
            exc = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            exc.written = written
            raise exc
        written += n
    return written


def _part(exc: OSError, total: int) -> str:
    """' (12,288 of 18,780 bytes written)' from :func:`write_all`'s error, else ''."""
    done = getattr(exc, "written", None)
    return f" ({done:,} of {total:,} bytes written)" if done is not None else ""


class ClosedStdout:
    """Stands for a standard output the process was started without (``>&-``): any write is the
    one-line error (``print`` to ``None`` would drop the text silently)."""

    ssk_closed = True

    def write(self, text):
        raise UsageError("cannot write stdout: it is closed (started with '>&-'); give -o FILE or redirect it")

    def flush(self):
        pass

    def isatty(self):
        return False


def write_stdout(data: bytes) -> None:
    """Write ``data`` to standard output (fd 1), all of it or one clear error: a closed stdout
    (``>&-``), a full or read-only file system, ``/dev/full``, a closed pipe
    (:class:`ClosedPipeError`) are each a :class:`UsageError` saying how much was written."""
    stream = sys.stdout
    # fd 1 closed at start: never write to fd 1, a file opened since may hold that number
    if stream is None or getattr(stream, "ssk_closed", False):
        raise UsageError("cannot write stdout: it is closed (started with '>&-'); give -o FILE or redirect it")
    try:
        stream.flush()                                  # text printed before goes first
    except OSError as exc:
        raise _stdout_problem(exc, len(data)) from None
    try:
        fd = stream.fileno()
    except (OSError, ValueError, AttributeError):      # an in-memory stream (tests' CliRunner)
        n = stream.buffer.write(data)
        stream.buffer.flush()
        if n is not None and n != len(data):
            raise UsageError(f"cannot write stdout: {n:,} of {len(data):,} bytes written") from None
        return
    try:
        write_all(fd, data)
        _sync(fd)
    except OSError as exc:
        raise _stdout_problem(exc, len(data)) from None


def _sync(fd: int) -> None:
    """fsync a regular file (a delayed write error shows here, e.g. on NFS or past a quota);
    pipes, terminals and devices have nothing to sync."""
    if stat.S_ISREG(os.fstat(fd).st_mode):
        os.fsync(fd)


def _stdout_problem(exc: OSError, total: int) -> UsageError:
    part = _part(exc, total)
    if exc.errno == errno.EPIPE:
        return ClosedPipeError(f"cannot write stdout: the reading end of the pipe was closed{part}; the output "
                               f"is cut")
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        return UsageError(f"cannot write stdout: no space left on the device{part}; free some or give -o FILE")
    if exc.errno == errno.EROFS:
        return UsageError(f"cannot write stdout: the file system is read-only{part}; give -o FILE elsewhere")
    return UsageError(f"cannot write stdout: {exc.strerror}{part}; give -o FILE")


def _stream(p: Path, data: bytes) -> None:
    """Write into a FIFO, device or socket-like node without replacing it."""
    try:
        fd = os.open(p, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise UsageError(f"cannot write {shown(p)}: {exc.strerror}") from None
    try:
        write_all(fd, data)
    except OSError as exc:
        part = _part(exc, len(data))
        if exc.errno == errno.EPIPE:
            raise ClosedPipeError(f"cannot write {shown(p)}: the reader closed it{part}") from None
        raise UsageError(f"cannot write {shown(p)}: {exc.strerror}{part}") from None
    finally:
        os.close(fd)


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
        try:
            write_all(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        if os.stat(tmp).st_size != len(data):        # never rename a short file over an output
            raise OSError(errno.EIO, f"the file holds {os.stat(tmp).st_size} of {len(data)} bytes")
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
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        return f"cannot write {shown(display)}: no space left on the device; free some or choose another -o"
    return f"cannot write {shown(display)}: {exc.strerror}"


def _new_file_mode() -> int:
    """0666 minus the process umask: the mode ``open()`` would give a new file."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def clean_stale_tmp(folder: Path, name: str, now: float | None = None) -> list[Path]:
    """Remove ``.NAME.ssk<pid>-XXXX.tmp`` files (and ``.tmpdir`` folders of the user's, of
    :func:`write_new_folder`) in ``folder`` whose writer is gone (its pid is not running) or
    that are older than a day, and ``.NAME.XXXXXXXX.tmp`` ones (the naming of earlier ssk
    versions) older than an hour; return what was removed. Other files are never touched."""
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP_RE.match(entry.name) or _TMP_DIR_RE.match(entry.name)
        legacy = None if m else _LEGACY_TMP_RE.match(entry.name)
        if not (m or legacy) or (m or legacy)["name"] != name or (m and int(m["pid"]) == os.getpid()):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            folder = m is not None and m.re is _TMP_DIR_RE
            if not (stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() if folder else stat.S_ISREG(st.st_mode)):
                continue
            age = now - st.st_mtime
            if (m and _pid_alive(int(m["pid"])) and age < STALE_TMP_AGE) or (legacy and age < LEGACY_TMP_AGE):
                continue
            if folder:                    # a new folder of write_new_folder, its writer killed
                import shutil

                shutil.rmtree(entry.path)
            else:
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


# ---- folders -------------------------------------------------------------------------------
def write_new_folder(out: str | os.PathLike, contents: dict[str, bytes]) -> None:
    """Write a new folder ``out`` holding ``contents`` (file name → bytes) so that it appears
    whole or not at all: the files go into ``.NAME.ssk<pid>-XXXX.tmpdir`` beside it (every byte
    written and synced, or a :class:`UsageError`), which is then renamed to ``out``; a killed
    writer's folder is removed by the next write there (:func:`clean_stale_tmp`)."""
    out = Path(out)
    parent = out.parent
    if not parent.is_dir():
        raise UsageError(f"cannot write {shown(out)}: the folder {shown(parent)} does not exist; create it first")
    clean_stale_tmp(parent, out.name)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.ssk{os.getpid()}-", suffix=".tmpdir", dir=parent))
    except OSError as exc:
        raise UsageError(_write_problem(out, parent, exc)) from None
    current = out
    try:
        for name, data in contents.items():
            current = out / name
            if not name or "/" in name or name in (".", ".."):
                raise UsageError(f"cannot write {shown(out)}: {name!r} is not a file name")
            fd = os.open(tmp / name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
                         | getattr(os, "O_CLOEXEC", 0), 0o666)
            try:
                write_all(fd, data)
                os.fsync(fd)
            finally:
                os.close(fd)
        os.chmod(tmp, 0o777 & ~_umask())
        os.replace(tmp, out)
    except BaseException as exc:
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise UsageError(_write_problem(current, parent, exc)) from None
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: prefix of the scratch folders ssk makes under $TMPDIR (``ssk-<what>-<pid>-XXXX``)
SCRATCH_RE = re.compile(r"^ssk-(?P<what>[a-z]+)-(?P<pid>\d+)-[A-Za-z0-9_]+$")


@contextmanager
def scratch_folder(what: str) -> Iterator[Path]:
    """A private scratch folder ``$TMPDIR/ssk-WHAT-<pid>-XXXX`` (mode 0700), removed on the way
    out (an exception and Ctrl-C included); the folders of killed ssk processes (their pid no
    longer runs) are removed first. A folder that cannot be made or written is a UsageError
    naming TMPDIR."""
    base = Path(tempfile.gettempdir())
    clean_stale_scratch(base, what)
    try:
        folder = Path(tempfile.mkdtemp(prefix=f"ssk-{what}-{os.getpid()}-", dir=base))
    except OSError as exc:
        raise UsageError(scratch_problem(base, exc)) from None
    try:
        yield folder
    finally:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)


def scratch_problem(base: Path, exc: BaseException) -> str:
    """The message of a scratch folder that could not be written (full, read-only)."""
    why = getattr(exc, "strerror", None) or str(exc)
    return (f"cannot write the temporary folder in {shown(base)} ({why}); free some space there or set TMPDIR "
            f"to a folder with room")


def clean_stale_scratch(base: Path, what: str) -> list[Path]:
    """Remove ``ssk-WHAT-<pid>-XXXX`` folders in ``base`` whose process no longer runs (left by
    a SIGKILL) or older than a day; only our own folders (owned by us, not links)."""
    import shutil

    removed = []
    try:
        entries = list(os.scandir(base))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        m = SCRATCH_RE.match(entry.name)
        if not m or m["what"] != what or int(m["pid"]) == os.getpid():
            continue
        try:
            st = entry.stat(follow_symlinks=False)
            if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
                continue
            if _pid_alive(int(m["pid"])) and now - st.st_mtime < STALE_TMP_AGE:
                continue
            shutil.rmtree(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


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
