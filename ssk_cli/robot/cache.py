"""The on-disk cache of ssk: reach maps and generated URDF variants.

Location: ``$SSK_CACHE`` if set, else ``~/.cache/ssk``. Reach maps are keyed by the SHA-256 of
the robot's URDF text and the map parameters; a cache file that cannot be read is ignored
(and overwritten by the recomputed map).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Callable

from .. import artifacts as A
from ..errors import SskError


def cache_dir() -> Path:
    """The cache folder (not created)."""
    env = os.environ.get("SSK_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "ssk"


def store_text(relative: str, text: str) -> Path:
    """Write ``text`` to ``cache_dir()/relative`` unless it already holds exactly that; return the path."""
    path = cache_dir() / relative
    try:
        if path.is_file() and path.read_text() == text:
            return path
        path.parent.mkdir(parents=True, exist_ok=True)
        A.write_atomic(path, text.encode())
    except (OSError, SskError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not writable"
        raise SskError(f"cannot write the cache file {path} ({why}); set SSK_CACHE to a writable folder") from None
    return path


def reach_key(urdf_text: str, parameters: dict) -> str:
    """Hex key of a reach map: SHA-256 over the URDF text and the JSON of the parameters."""
    h = hashlib.sha256()
    h.update(urdf_text.encode())
    h.update(b"\0")
    h.update(json.dumps(parameters, sort_keys=True, default=str).encode())
    return h.hexdigest()[:32]


def reach_path(key: str) -> Path:
    return cache_dir() / "reach" / f"reach-{key}.h5"


def cached_reach(urdf_text: str, parameters: dict, compute: Callable[[], A.Reach], *,
                 use_cache: bool = True) -> tuple[A.Reach, bool]:
    """The reach map for (URDF, parameters): from the cache when present and valid, else
    ``compute()`` and store it. Returns ``(reach, cache_hit)``."""
    path = reach_path(reach_key(urdf_text, parameters))
    if use_cache and path.is_file():
        try:
            return A.load(path, A.Reach), True
        except (SskError, OSError, ValueError, KeyError):
            pass                       # corrupt or stale cache file: recompute below
    reach = compute()
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            A.save(reach, path)
        except (OSError, SskError):
            pass                       # a read-only cache only costs the recomputation
    return reach, False
