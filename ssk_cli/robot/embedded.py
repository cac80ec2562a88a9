"""A robot carried inside an artifact (issue 22): ``ssk reach`` of a robot file (a cell file, or a
URDF with ``--tip``) stores the robot's text in the reach map (``robot_embedded``, with
``robot_digest``, its SHA-256 hex), ``cover`` carries the map (and so the copy) into the plan,
and every later stage builds the robot from that copy, reading no file the artifact names (#27).

The copy is one JSON text ``{"cell": TOML text or "", "urdf": URDF text, "tip": LINK, "name":
NAME}``: for a cell file its own text and the URDF it resolves to (a ``[compose]`` cell: the
composed URDF), for a bare URDF its text. The mesh and texture files the URDF names inside
pybullet_data or ssk's own assets stay references (``pybullet_data:REL``, ``ssk_assets:REL``).
The robot's own mesh files (STL, OBJ, DAE: what pybullet's URDF importer reads) travel with the
copy: the URDF names them ``ssk_mesh:K`` (K = 0, 1, ... in the order the URDF first names them,
one per distinct file), the JSON gains ``"meshes": [{"suffix": ".stl", "bytes": N, "sha256":
HEX}, ...]`` and their bytes go to the map's ``robot_meshes`` (:func:`pack`). ``robot_digest``
covers the JSON and so, through each mesh's SHA-256, the mesh bytes. At most
``tolerances.EMBED_MESH_MAX_BYTES`` (64 MB) of meshes are carried; a robot over it, or naming a
file that is no mesh or cannot be read, is not embedded (:func:`robot_copy` raises
:class:`NotEmbedded` saying why; the next stages ask for ``--robot`` as before).

A copy is rebuilt (:func:`cell_of`) into the cache (``robots/embedded-HASH.urdf``, under the
cache's folder rules) after checking that every file its URDF names lies inside pybullet_data or
ssk's assets. A copy with meshes is rebuilt into a private temporary folder instead (``mkdtemp``,
mode 0700): the meshes, checked against their sizes and SHA-256, are written there as
``mesh-K.SUFFIX`` (names ssk chooses: nothing in the artifact becomes a path), the URDF as
``robot.urdf`` naming them; the folder is removed when the command's process exits.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import json
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import tolerances
from ..errors import InputError
from . import cell as C

#: a ``filename="..."`` attribute of a URDF element (mesh, texture), with its quote
_FILENAME = re.compile(r'(\bfilename\s*=\s*)(["\'])(.*?)\2', re.S)
#: the keys of the JSON copy, each a text (a copy with meshes adds MESHES_KEY)
KEYS = ("cell", "urdf", "tip", "name")
MESHES_KEY = "meshes"
#: the keys of one entry of the copy's ``meshes`` list
MESH_KEYS = ("suffix", "bytes", "sha256")
#: the mesh formats pybullet's URDF importer reads (pybullet_data's arms: STL and OBJ)
MESH_SUFFIXES = (".stl", ".obj", ".dae")
#: how a copy's URDF names its mesh K
MESH_REF = "ssk_mesh:"
_MESH_REF = re.compile(r"ssk_mesh:(0|[1-9][0-9]{0,5})")


class NotEmbedded(Exception):
    """A robot file ssk cannot copy into a reach map; the message says why (one clause)."""


@dataclass(frozen=True)
class Copy:
    """A robot's copy: ``text`` the JSON (``robot_embedded[0]``), ``meshes`` its own mesh files'
    bytes concatenated (b"" when it names none)."""

    text: str
    meshes: bytes = b""


def digest(text: str) -> str:
    """SHA-256 hex (64 characters) of an embedded copy's UTF-8 bytes."""
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def pack(data: bytes) -> np.ndarray | None:
    """``data`` as the ``robot_meshes`` dataset: (ceil(len / 8),) little-endian int64, the last
    value zero-padded; None for no bytes."""
    if not data:
        return None
    return np.frombuffer(data + b"\0" * (-len(data) % 8), dtype="<i8").astype(np.int64)


def unpack(values) -> bytes:
    """The bytes :func:`pack` packed (padding included: the copy's sizes say where they end)."""
    if values is None:
        return b""
    return np.ascontiguousarray(values, dtype="<i8").tobytes()


def _roots() -> dict[str, Path]:
    """The folders an embedded URDF may name files in, by their reference prefix."""
    roots = {"ssk_assets:": (C.ROOT / "assets").resolve()}
    try:
        roots["pybullet_data:"] = C.pybullet_data_path().resolve()
    except InputError:            # pybullet_data not installed: its references cannot be rebuilt
        pass
    return roots


class _Meshes:
    """The robot's own mesh files as :func:`robot_copy` gathers them: one index per distinct file."""

    def __init__(self):
        self.index, self.entries, self.data, self.total = {}, [], [], 0

    def ref(self, path: Path, named: str) -> str:
        """``ssk_mesh:K`` for the file ``path`` (as the URDF names it: ``named``), read once."""
        real = path.resolve()
        if real not in self.index:
            suffix = real.suffix.lower()
            if suffix not in MESH_SUFFIXES:
                raise NotEmbedded(f"its URDF names the file {named!r}, which is neither a mesh pybullet reads "
                                  "(STL, OBJ, DAE) nor inside pybullet_data or ssk's assets")
            try:
                size = real.stat().st_size if real.is_file() else -1
                if size < 0:
                    raise NotEmbedded(f"its URDF names the mesh {named!r}, which is no file")
                if self.total + size > tolerances.EMBED_MESH_MAX_BYTES:
                    raise NotEmbedded(f"its own mesh files come to more than the "
                                      f"{tolerances.EMBED_MESH_MAX_BYTES / 1e6:g} MB a reach map carries")
                data = real.read_bytes()
            except OSError as exc:
                raise NotEmbedded(f"its mesh {named!r} cannot be read ({exc.strerror})") from None
            self.index[real] = len(self.entries)
            self.entries.append({"suffix": suffix, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()})
            self.data.append(data)
            self.total += len(data)
        return f"{MESH_REF}{self.index[real]}"


def robot_copy(cell: C.Cell) -> Copy:
    """The copy of ``cell`` (a robot file's cell) for its reach map; :class:`NotEmbedded` when it
    cannot travel (the built-in robot has none: its maps name it)."""
    if cell.builtin:
        raise NotEmbedded("the built-in robot is named, not copied")
    urdf = Path(cell.urdf)
    roots = _roots()
    meshes = _Meshes()

    def portable(match) -> str:
        path = C.resolve_mesh(match.group(3), urdf.parent).resolve()
        for prefix, root in roots.items():
            if path.is_relative_to(root):
                return f"{match.group(1)}{match.group(2)}{prefix}{path.relative_to(root).as_posix()}{match.group(2)}"
        return f"{match.group(1)}{match.group(2)}{meshes.ref(path, match.group(3))}{match.group(2)}"

    urdf_text = _FILENAME.sub(portable, C._read_text(urdf))
    source = str(cell.source)
    cell_text = C._read_toml_text(Path(source)) if source.lower().endswith(".toml") else ""
    spec = {"cell": cell_text, "urdf": urdf_text, "tip": cell.tip, "name": cell.name}
    if meshes.entries:
        spec[MESHES_KEY] = meshes.entries
    return Copy(json.dumps(spec, sort_keys=True), b"".join(meshes.data))


def embedding(cell: C.Cell) -> str | None:
    """The JSON copy of ``cell`` (:func:`robot_copy`'s text; None when it gets none)."""
    try:
        return robot_copy(cell).text
    except NotEmbedded:
        return None


def _spec(text: str, where: str) -> dict:
    """The JSON copy as a dict of its four texts and maybe its meshes (InputError naming ``where``
    otherwise)."""
    try:
        spec = json.loads(text)
    except ValueError:
        spec = None
    if (not isinstance(spec, dict) or set(spec) - {MESHES_KEY} != set(KEYS)
            or not all(isinstance(spec[k], str) for k in KEYS)):
        raise InputError(f"{where}: its embedded robot is not the JSON ssk writes ({', '.join(KEYS)}); "
                         "rerun ssk reach, or pass --robot PATH")
    return spec


def _entry_ok(entry) -> bool:
    return (isinstance(entry, dict) and set(entry) == set(MESH_KEYS) and entry["suffix"] in MESH_SUFFIXES
            and type(entry["bytes"]) is int and 0 <= entry["bytes"] <= tolerances.EMBED_MESH_MAX_BYTES
            and isinstance(entry["sha256"], str) and re.fullmatch(r"[0-9a-f]{64}", entry["sha256"]) is not None)


def _mesh_files(spec: dict, packed: bytes, where: str) -> list[tuple[str, bytes]]:
    """[(suffix, bytes)] of the copy's own meshes, each checked against its size and SHA-256 in
    ``spec`` (``packed``: the map's ``robot_meshes`` as :func:`unpack` gives them); InputError
    for anything but what :func:`robot_copy` writes."""
    entries = spec.get(MESHES_KEY, [])
    if not isinstance(entries, list) or MESHES_KEY in spec and not entries or not all(map(_entry_ok, entries)):
        raise InputError(f"{where}: its embedded robot's mesh list is not what ssk writes (a suffix of "
                         f"{', '.join(MESH_SUFFIXES)}, a byte count and a SHA-256 each); rerun ssk reach")
    total = sum(e["bytes"] for e in entries)
    if total > tolerances.EMBED_MESH_MAX_BYTES:
        raise InputError(f"{where}: its embedded robot's meshes come to {total / 1e6:,.1f} MB, more than the "
                         f"{tolerances.EMBED_MESH_MAX_BYTES / 1e6:g} MB ssk reads; rerun ssk reach, or pass "
                         "--robot PATH")
    if len(packed) != total + (-total % 8) or any(packed[total:]):
        raise InputError(f"{where}: its robot_meshes hold {len(packed):,} bytes where its embedded robot lists "
                         f"{total:,}: the meshes were altered after ssk reach wrote them; rerun ssk reach, or "
                         "pass --robot PATH")
    files, start = [], 0
    for k, e in enumerate(entries):
        data = packed[start:start + e["bytes"]]
        start += e["bytes"]
        if hashlib.sha256(data).hexdigest() != e["sha256"]:
            raise InputError(f"{where}: its embedded mesh {k} does not match its SHA-256: the meshes were altered "
                             "after ssk reach wrote them; rerun ssk reach, or pass --robot PATH")
        files.append((e["suffix"], data))
    return files


def _local_urdf(urdf_text: str, where: str, meshes: dict[int, Path] | None = None) -> str:
    """``urdf_text`` with its ``pybullet_data:``/``ssk_assets:`` references made absolute paths
    and its ``ssk_mesh:K`` ones the files ``meshes`` holds (K -> path), checked: every
    ``filename`` it names lies inside those folders or is one of those files (InputError
    otherwise)."""
    roots, meshes = _roots(), meshes or {}

    def local(match) -> str:
        value = match.group(3)
        for prefix, root in roots.items():
            if value.startswith(prefix):
                return f"{match.group(1)}{match.group(2)}{root / value[len(prefix):]}{match.group(2)}"
        ref = _MESH_REF.fullmatch(value)
        if ref is not None and int(ref.group(1)) in meshes:
            return f"{match.group(1)}{match.group(2)}{meshes[int(ref.group(1))]}{match.group(2)}"
        return match.group(0)

    text = _FILENAME.sub(local, urdf_text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{where}: its embedded robot URDF is not valid XML ({exc}); rerun ssk reach") from None
    own = {str(p) for p in meshes.values()}
    for element in root.iter():
        name = element.get("filename")
        if name is None or name in own:
            continue
        if name.startswith(MESH_REF):
            raise InputError(f"{where}: its embedded robot names the mesh {name!r}, which its copy does not hold; "
                             "rerun ssk reach, or pass --robot PATH")
        path = Path(name)
        inside = path.is_absolute() and any(path.resolve().is_relative_to(r) for r in roots.values())
        if not inside:
            raise InputError(f"{where}: its embedded robot names the file {name!r}, outside pybullet_data and ssk's "
                             "assets; ssk reads no other file an artifact names: pass --robot PATH if you trust it")
    return text


def _named_meshes(urdf_text: str) -> set[int]:
    """The K of every ``ssk_mesh:K`` a copy's URDF names."""
    return {int(m.group(1)) for m in (_MESH_REF.fullmatch(f.group(3)) for f in _FILENAME.finditer(urdf_text)) if m}


def _private_folder() -> Path:
    """A new folder only this user can enter (mode 0700), removed when this process exits (not
    by the worker processes it forks: they share it)."""
    folder = Path(tempfile.mkdtemp(prefix="ssk-robot-"))
    atexit.register(_remove, folder, os.getpid())
    return folder


def _remove(folder: Path, pid: int) -> None:
    if os.getpid() == pid:
        shutil.rmtree(folder, ignore_errors=True)


def _write_new(folder: Path, name: str, data: bytes) -> Path:
    """Write ``data`` to the new file ``folder/name`` (O_EXCL, O_NOFOLLOW: nothing there is
    replaced or followed); its path."""
    fd = os.open(folder / name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    return folder / name


def _with_meshes(spec: dict, files: list[tuple[str, bytes]], where: str) -> Path:
    """The copy's URDF and its meshes ``files`` written to a private folder, after checking that
    every file it names is a mesh of the copy (``ssk_mesh:K``, K < len(files)) or inside
    pybullet_data or ssk's assets, and that it names every mesh of the copy; the URDF's path."""
    _local_urdf(spec["urdf"], where, {k: Path(f"/{MESH_REF}{k}") for k in range(len(files))})  # before writing
    unnamed = set(range(len(files))) - _named_meshes(spec["urdf"])
    if unnamed:
        raise InputError(f"{where}: its embedded robot holds the mesh {min(unnamed)}, which its URDF does not name; "
                         "rerun ssk reach, or pass --robot PATH")
    folder = _private_folder()
    paths = {k: _write_new(folder, f"mesh-{k:03d}{suffix}", data) for k, (suffix, data) in enumerate(files)}
    return _write_new(folder, "robot.urdf", _local_urdf(spec["urdf"], where, paths).encode())


def cell_of(recorded: str, text: str, where: str = "the artifact", meshes: bytes = b"") -> C.Cell:
    """The :class:`robot.cell.Cell` of the JSON copy ``text`` (recorded as ``recorded``; ``meshes``
    its own meshes' bytes, :func:`unpack` of ``robot_meshes``), its URDF written to the cache (or,
    with meshes, a private folder); reads no file but pybullet_data's and ssk's own."""
    from .cache import cache_dir

    return _cell_of(recorded, text, where, str(cache_dir()), bytes(meshes))


@functools.lru_cache(maxsize=8)
def _cell_of(recorded: str, text: str, where: str, _cache: str, meshes: bytes) -> C.Cell:
    from . import cache

    spec = _spec(text, where)
    files = _mesh_files(spec, meshes, where)
    data = C._parse_toml(spec["cell"], f"{where} (embedded cell)") if spec["cell"] else {}
    unknown = set(data) - C.CELL_KEYS
    if unknown:
        raise InputError(f"{where}: its embedded cell has unknown key(s) {', '.join(sorted(unknown))}; rerun ssk reach")
    data = {k: v for k, v in data.items() if k not in ("urdf", "compose")}
    if files:
        path = _with_meshes(spec, files, where)
    else:
        urdf_text = _local_urdf(spec["urdf"], where)
        path = cache.store_text(f"robots/embedded-{digest(urdf_text)[:16]}.urdf", urdf_text)
    cell = C._cell_from_urdf(path, spec["tip"], data, source=recorded, name=spec["name"], here=path.parent)
    return replace(cell, embedded_cell=spec["cell"])


def check(reach, what: str) -> str | None:
    """The embedded copy of ``reach`` (an ``artifacts.Reach``), checked against its digest (None
    when it holds none); InputError if the copy does not match ``robot_digest`` (tampered)."""
    copies = getattr(reach, "robot_embedded", None)
    if not copies:
        return None
    text = copies[0]
    if reach.robot_digest != digest(text):
        raise InputError(f"{what}'s embedded robot does not match its robot_digest: the copy was altered after "
                         "ssk reach wrote it; rerun ssk reach, or pass --robot PATH naming the robot file")
    return text


def use(reach, what: str) -> bool:
    """Build the robot of ``reach`` from its embedded copy (checked; :func:`check`) and make every
    later lookup of its recorded robot (``robot.cell.cached``) use it; False if it holds none."""
    text = check(reach, what)
    if text is None:
        return False
    C._EMBEDDED[reach.robot] = cell_of(reach.robot, text, what, unpack(getattr(reach, "robot_meshes", None)))
    return True


def forget() -> None:
    """Drop every embedded robot :func:`use` registered (a new command starts clean)."""
    C._EMBEDDED.clear()


def of_reach(reach) -> C.Cell:
    """The cell a reach map (``artifacts.Reach``) records, for pictures: its embedded copy when it
    holds one, else the recorded file (the built-in for older maps, names, moved files)."""
    robot = reach.robot or ""
    if not robot.lower().endswith((".urdf", ".toml")):
        return C.cached(None)
    try:
        text = check(reach, "the reach map")
        if text is not None:            # the map's own copy of its robot: no file read
            return cell_of(robot, text, meshes=unpack(getattr(reach, "robot_meshes", None)))
        return C.cached(robot, reach.tip_link or None)
    except InputError:          # the recorded cell file moved: pictures fall back on the built-in
        return C.cached(None)
