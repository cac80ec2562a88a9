"""The on-disk cache of ssk: reach maps and generated URDF variants.

Location: ``$SSK_CACHE`` if set, else ``~/.cache/ssk``. A cache is read and written with the
care of any input and output, because whatever is in it is used as if ssk had computed it:

* **Whose folder.** The cache folder and its ``reach/``, ``robots/`` sub-folders must be owned
  by the user (new ones are made 0700; one of the user's that others may write is made 0700,
  a shared sticky one like /tmp is refused); sub-folders may not be links. A folder that fails
  this is not used: reach maps are computed and not stored (the summary says why), URDF
  variants are refused.
* **No links.** Entries are opened with ``O_NOFOLLOW`` relative to the checked folder and must
  be regular files of the user; they are written as a new temporary file renamed over the
  entry's *name* (a link planted there is replaced, never its target).
* **The key** covers everything the map depends on: the robot's URDF bytes, the tip, every map
  option, the algorithm tag, ssk's version and a digest of the source of the modules that
  compute reachability (an edited solver never reads an old map).
* **Contents checked.** Each reach entry has a sidecar ``.mac``: an HMAC-SHA256 over the key
  and the entry's bytes with a per-user secret (``secret``, 32 random bytes, mode 0600, in the
  cache folder). An entry is used only when its MAC matches, it reads as a valid reach map
  and its provenance names the same key. Why an HMAC and not re-verifying a sample of cells by
  IK: it rejects *every* entry this user's ssk did not write (planted, copied from another
  machine or user, edited), exactly and at no cost, where an IK sample costs time on every hit
  and misses a crafted map that changes few cells or only a derived value (the coverage
  radius); a process that can read the 0600 secret can already write as the user.

A rejected entry is ignored with a warning and recomputed; a cache that cannot be written
only costs the recomputation (and the summary says it was not stored, and why).
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import hmac
import json
import os
import secrets
import stat
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .. import artifacts as A
from .. import files
from .. import tolerances
from ..errors import SskError, SskWarning

#: bump when the layout of entries or the key changes
CACHE_FORMAT = "ssk-cache/2"
SECRET_NAME = "secret"
SECRET_BYTES = 32
#: the modules whose source decides a reach map: their digest is part of every key
KEY_MODULES = ("ik.py", "model.py", "reach.py", "reach_table.py", "lift.py")


def cache_dir() -> Path:
    """The cache folder (not created)."""
    env = os.environ.get("SSK_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "ssk"


@dataclass(frozen=True, eq=False)
class Lookup:
    """What a cache lookup did: ``hit`` (the entry was used), ``stored`` (a computed map was
    written), ``note`` (why not, for the summary; '' when all went well). False when not a hit,
    so ``reach, hit = cached_reach(...)`` reads as before."""

    hit: bool
    stored: bool = False
    note: str = ""

    def __bool__(self) -> bool:
        return self.hit

    def __eq__(self, other) -> bool:         # compares with a bool as the hit it stands for
        if isinstance(other, bool):
            return self.hit == other
        if isinstance(other, Lookup):
            return (self.hit, self.stored, self.note) == (other.hit, other.stored, other.note)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self.hit)

    def summary(self) -> str:
        """'hit', 'miss, now stored' or 'miss, not stored (why)'."""
        if self.hit:
            return "hit"
        if self.stored:
            return "miss, now stored" + (f" ({self.note})" if self.note else "")
        return f"miss, not stored ({self.note or 'the cache is off'})"


class UnsafeCache(SskError):
    """The cache folder is not safe to use (not the user's, writable by others, a link)."""


# ---- the folder ---------------------------------------------------------------------------
def _check_dir(fd: int, where: Path) -> None:
    """The folder open as ``fd`` must be the user's; one of the user's that group or others may
    write (made by an earlier ssk under umask 002) is made 0700 — it holds nothing of theirs
    that is trusted, entries being the user's own files with a matching MAC — unless it is a
    shared sticky folder like /tmp, which is refused."""
    st = os.fstat(fd)
    if not stat.S_ISDIR(st.st_mode):
        raise UnsafeCache(f"{files.shown(where)} is not a folder")
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise UnsafeCache(f"{files.shown(where)} belongs to another user (uid {st.st_uid})")
    if st.st_mode & 0o022:
        if st.st_mode & stat.S_ISVTX:
            raise UnsafeCache(f"{files.shown(where)} is a shared folder others may write (mode "
                              f"{stat.S_IMODE(st.st_mode):04o})")
        try:
            os.fchmod(fd, 0o700)
        except OSError:
            raise UnsafeCache(f"{files.shown(where)} is writable by group or others (mode "
                              f"{stat.S_IMODE(st.st_mode):04o}) and cannot be made private: chmod go-w it") from None


def _open_dir(sub: str, create: bool) -> int:
    """A file descriptor of the checked folder ``cache_dir()/sub`` (created 0700 when
    ``create``); raises :class:`UnsafeCache` or OSError."""
    root = cache_dir()
    if create:
        os.makedirs(root, mode=0o700, exist_ok=True)
    rfd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0))
    try:
        _check_dir(rfd, root)
        if create:
            try:
                os.mkdir(sub, 0o700, dir_fd=rfd)
            except FileExistsError:
                pass
        try:
            fd = os.open(sub, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0),
                         dir_fd=rfd)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                raise UnsafeCache(f"{files.shown(root / sub)} is a link or not a folder") from None
            raise
    finally:
        os.close(rfd)
    try:
        _check_dir(fd, root / sub)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _read(dfd: int, name: str, limit: int = tolerances.MAX_INPUT_BYTES) -> bytes | None:
    """Bytes of the entry ``name`` in the folder ``dfd`` (None when absent); refuses a link,
    anything but a regular file of the user, more than ``limit`` bytes (UnsafeCache)."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), dir_fd=dfd)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise UnsafeCache(f"the cache entry {name} is a symbolic link") from None
        raise
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise UnsafeCache(f"the cache entry {name} is not a regular file")
        if hasattr(os, "getuid") and st.st_uid != os.getuid():
            raise UnsafeCache(f"the cache entry {name} belongs to another user")
        if st.st_size > limit:
            raise UnsafeCache(f"the cache entry {name} is larger than {limit} bytes")
        chunks, size = [], 0
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            size += len(chunk)
            if size > limit:
                raise UnsafeCache(f"the cache entry {name} is larger than {limit} bytes")
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _write(dfd: int, name: str, data: bytes, mode: int = 0o644) -> None:
    """Replace the entry ``name`` in the folder ``dfd`` atomically: a new file (O_EXCL, no
    links followed) renamed over the *name*, so a link planted there is replaced, not its
    target; every byte written and synced, or OSError."""
    tmp = f".{name}.ssk{os.getpid()}-{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0),
                 0o600, dir_fd=dfd)
    try:
        try:
            files.write_all(fd, data)
            os.fsync(fd)
            os.fchmod(fd, mode)
        finally:
            os.close(fd)
        os.replace(tmp, name, src_dir_fd=dfd, dst_dir_fd=dfd)
    except BaseException:
        try:
            os.unlink(tmp, dir_fd=dfd)
        except OSError:
            pass
        raise


def _secret(create: bool) -> bytes | None:
    """The user's cache secret (made on first use when ``create``); None if absent and not
    made. Refuses (UnsafeCache) a secret others can read, a link, one of another user."""
    dfd = _open_dir(".", create)
    try:
        data = _read(dfd, SECRET_NAME, limit=4096)
        if data is None:
            if not create:
                return None
            # written whole under a temporary name, then linked to its name (which fails if
            # another ssk made it meanwhile: then that one is used) — never seen half-written
            tmp = f".{SECRET_NAME}.ssk{os.getpid()}-{secrets.token_hex(4)}.tmp"
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600, dir_fd=dfd)
            try:
                try:
                    files.write_all(fd, secrets.token_bytes(SECRET_BYTES))
                    os.fsync(fd)
                finally:
                    os.close(fd)
                try:
                    os.link(tmp, SECRET_NAME, src_dir_fd=dfd, dst_dir_fd=dfd, follow_symlinks=False)
                except FileExistsError:
                    pass
            finally:
                os.unlink(tmp, dir_fd=dfd)
            data = _read(dfd, SECRET_NAME, limit=4096)
        st = os.stat(SECRET_NAME, dir_fd=dfd, follow_symlinks=False)
        if stat.S_IMODE(st.st_mode) & 0o077:
            raise UnsafeCache(f"the cache secret {files.shown(cache_dir() / SECRET_NAME)} is readable by others "
                              f"(mode {stat.S_IMODE(st.st_mode):04o}): delete it (a new one is made) or chmod 600 it")
        if data is None or len(data) != SECRET_BYTES:
            raise UnsafeCache(f"the cache secret {files.shown(cache_dir() / SECRET_NAME)} is not {SECRET_BYTES} "
                              f"bytes: delete it (a new one is made)")
        return data
    finally:
        os.close(dfd)


def _mac(secret: bytes, key: str, data: bytes) -> str:
    return hmac.new(secret, key.encode() + b"\0" + data, hashlib.sha256).hexdigest()


# ---- URDF variants ----------------------------------------------------------------------------
def store_text(relative: str, text: str) -> Path:
    """Write ``text`` to ``cache_dir()/relative`` unless it already holds exactly that; return
    the path. ``relative`` is ``folder/name``; the folder is checked, links are not followed."""
    sub, name = relative.rsplit("/", 1) if "/" in relative else (".", relative)
    path = cache_dir() / relative
    data = text.encode()
    try:
        dfd = _open_dir(sub, create=True)
        try:
            try:
                same = _read(dfd, name) == data
            except UnsafeCache:
                same = False                     # a link or a stranger's file: replaced below
            if not same:
                _write(dfd, name, data)
        finally:
            os.close(dfd)
    except UnsafeCache as exc:
        raise SskError(f"cannot use the cache folder: {exc}; set SSK_CACHE to a folder of yours") from None
    except OSError as exc:
        raise SskError(f"cannot write the cache file {files.shown(path)} ({exc.strerror}); set SSK_CACHE to a "
                       f"writable folder") from None
    return path


# ---- reach maps -------------------------------------------------------------------------------
def code_digest() -> str:
    """SHA-256 (hex, 16) of ssk's version and the source of :data:`KEY_MODULES`."""
    from .. import __version__

    h = hashlib.sha256(f"{CACHE_FORMAT}\0{__version__}".encode())
    here = Path(__file__).resolve().parent
    for name in KEY_MODULES:
        try:
            h.update(b"\0" + name.encode() + b"\0" + (here / name).read_bytes())
        except OSError:
            h.update(b"\0" + name.encode() + b"\0?")
    return h.hexdigest()[:16]


def reach_key(urdf_text: str | bytes, parameters: dict) -> str:
    """Hex key of a reach map: SHA-256 over the cache format, ssk's version and solver source
    (:func:`code_digest`), the URDF's bytes and the JSON of the parameters (tip and every
    option)."""
    h = hashlib.sha256()
    h.update(CACHE_FORMAT.encode() + b"\0" + code_digest().encode() + b"\0")
    h.update(urdf_text if isinstance(urdf_text, bytes) else urdf_text.encode())
    h.update(b"\0")
    h.update(json.dumps(parameters, sort_keys=True, default=str).encode())
    return h.hexdigest()[:32]


def reach_path(key: str) -> Path:
    return cache_dir() / "reach" / f"reach-{key}.h5"


def _load_entry(key: str) -> tuple[A.Reach | None, str]:
    """(the checked map or None, why it was not used — '' for plainly absent)."""
    name = reach_path(key).name
    try:
        secret = _secret(create=False)
        dfd = _open_dir("reach", create=False)
    except FileNotFoundError:
        return None, ""
    except UnsafeCache as exc:
        return None, str(exc)
    except OSError as exc:
        return None, f"the cache cannot be read ({exc.strerror})"
    try:
        data = _read(dfd, name)
        if data is None:
            return None, ""
        mac = _read(dfd, name + ".mac", limit=256)
    except UnsafeCache as exc:
        return None, str(exc)
    except OSError as exc:
        return None, f"the cache entry {name} cannot be read ({exc.strerror})"
    finally:
        os.close(dfd)
    if secret is None or mac is None or not hmac.compare_digest(mac.strip(), _mac(secret, key, data).encode()):
        return None, f"the cache entry {name} was not written by this user's ssk (its HMAC does not match)"
    try:
        art = A.read_artifact(reach_path(key), A.Reach, data=data)
    except SskError as exc:
        return None, f"the cache entry {name} is not a valid reach map ({exc})"
    recorded = ((art.provenance or {}).get("parameters") or {}).get("cache_key")
    if recorded != key:
        return None, f"the cache entry {name} records another key ({recorded})"
    return art, ""


def _store_entry(key: str, parameters: dict, reach: A.Reach) -> str:
    """Write the map and its MAC; '' on success, else why not."""
    name = reach_path(key).name
    stored = dataclasses.replace(reach)          # a copy: the provenance is the cache's own
    stored.provenance = A.make_provenance((), {"cache_key": key, "cache_parameters": parameters}, None,
                                          command=["ssk-cache"])
    try:
        data = A.to_bytes(stored)
        secret = _secret(create=True)
        dfd = _open_dir("reach", create=True)
        try:
            _write(dfd, name, data)
            _write(dfd, name + ".mac", _mac(secret, key, data).encode() + b"\n")
        finally:
            os.close(dfd)
    except UnsafeCache as exc:
        return str(exc)
    except OSError as exc:
        return f"{files.shown(cache_dir())} is not writable: {exc.strerror}"
    except SskError as exc:
        return str(exc)
    return ""


def cached_reach(urdf_text: str, parameters: dict, compute: Callable[[], A.Reach], *,
                 use_cache: bool = True) -> tuple[A.Reach, Lookup]:
    """The reach map for (URDF, parameters): from the cache when its entry passes every check
    (module doc), else ``compute()`` and store it. Returns ``(reach, lookup)``; ``lookup`` is
    false unless the cache was hit and says whether the computed map was stored."""
    if not use_cache:
        return compute(), Lookup(False, False, "--no-cache")
    key = reach_key(urdf_text, parameters)
    art, why = _load_entry(key)
    if art is not None:
        return art, Lookup(True)
    if why:
        warnings.warn(f"{why}: not used; the reach map is recomputed", SskWarning)
    reach = compute()
    problem = _store_entry(key, parameters, reach)
    return reach, Lookup(False, not problem, problem)
