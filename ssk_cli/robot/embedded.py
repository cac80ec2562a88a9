"""A robot carried inside an artifact (issue 22): ``ssk reach`` of a robot file (a cell file, or a
URDF with ``--tip``) stores the robot's text in the reach map (``robot_embedded``, with
``robot_digest``, its SHA-256 hex), ``cover`` carries the map (and so the copy) into the plan,
and every later stage builds the robot from that copy, reading no file the artifact names (#27).

The copy is one JSON text ``{"cell": TOML text or "", "urdf": URDF text, "tip": LINK, "name":
NAME}``: for a cell file its own text and the URDF it resolves to (a ``[compose]`` cell: the
composed URDF), for a bare URDF its text. The mesh and texture files the URDF names are kept
only as references into pybullet_data (``pybullet_data:REL``) or ssk's own assets
(``ssk_assets:REL``); a URDF naming any other file is not embedded (:func:`embedding` returns
None, and the next stages ask for ``--robot`` as before). A copy is rebuilt (:func:`cell_of`)
into the cache (``robots/embedded-HASH.urdf``, under the cache's folder rules), after checking
that every file its URDF names lies inside one of those two folders.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

from ..errors import InputError
from . import cell as C

#: a ``filename="..."`` attribute of a URDF element (mesh, texture), with its quote
_FILENAME = re.compile(r'(\bfilename\s*=\s*)(["\'])(.*?)\2', re.S)
#: the keys of the JSON copy, each a text
KEYS = ("cell", "urdf", "tip", "name")


class _Unportable(Exception):
    """A URDF names a file outside pybullet_data and ssk's assets."""


def digest(text: str) -> str:
    """SHA-256 hex (64 characters) of an embedded copy's UTF-8 bytes."""
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def _roots() -> dict[str, Path]:
    """The folders an embedded URDF may name files in, by their reference prefix."""
    roots = {"ssk_assets:": (C.ROOT / "assets").resolve()}
    try:
        roots["pybullet_data:"] = C.pybullet_data_path().resolve()
    except InputError:            # pybullet_data not installed: its references cannot be rebuilt
        pass
    return roots


def embedding(cell: C.Cell) -> str | None:
    """The JSON copy of ``cell`` (a robot file's cell; None for the built-in robot, and None when
    its URDF names a mesh or texture file outside pybullet_data and ssk's assets)."""
    if cell.builtin:
        return None
    urdf = Path(cell.urdf)
    roots = _roots()

    def portable(match) -> str:
        path = C.resolve_mesh(match.group(3), urdf.parent).resolve()
        for prefix, root in roots.items():
            if path.is_relative_to(root):
                return f"{match.group(1)}{match.group(2)}{prefix}{path.relative_to(root).as_posix()}{match.group(2)}"
        raise _Unportable(match.group(3))

    try:
        urdf_text = _FILENAME.sub(portable, C._read_text(urdf))
    except _Unportable:
        return None
    source = str(cell.source)
    cell_text = C._read_toml_text(Path(source)) if source.lower().endswith(".toml") else ""
    return json.dumps({"cell": cell_text, "urdf": urdf_text, "tip": cell.tip, "name": cell.name}, sort_keys=True)


def _spec(text: str, where: str) -> dict:
    """The JSON copy as a dict of its four texts (InputError naming ``where`` otherwise)."""
    try:
        spec = json.loads(text)
    except ValueError:
        spec = None
    if not isinstance(spec, dict) or set(spec) != set(KEYS) or not all(isinstance(spec[k], str) for k in KEYS):
        raise InputError(f"{where}: its embedded robot is not the JSON ssk writes ({', '.join(KEYS)}); "
                         "rerun ssk reach, or pass --robot PATH")
    return spec


def _local_urdf(urdf_text: str, where: str) -> str:
    """``urdf_text`` with its ``pybullet_data:``/``ssk_assets:`` references made absolute paths,
    checked: every ``filename`` it names lies inside those folders (InputError otherwise)."""
    roots = _roots()

    def local(match) -> str:
        value = match.group(3)
        for prefix, root in roots.items():
            if value.startswith(prefix):
                return f"{match.group(1)}{match.group(2)}{root / value[len(prefix):]}{match.group(2)}"
        return match.group(0)

    text = _FILENAME.sub(local, urdf_text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{where}: its embedded robot URDF is not valid XML ({exc}); rerun ssk reach") from None
    for element in root.iter():
        name = element.get("filename")
        if name is None:
            continue
        path = Path(name)
        inside = path.is_absolute() and any(path.resolve().is_relative_to(r) for r in roots.values())
        if not inside:
            raise InputError(f"{where}: its embedded robot names the file {name!r}, outside pybullet_data and ssk's "
                             "assets; ssk reads no other file an artifact names: pass --robot PATH if you trust it")
    return text


def cell_of(recorded: str, text: str, where: str = "the artifact") -> C.Cell:
    """The :class:`robot.cell.Cell` of the JSON copy ``text`` (recorded as ``recorded``), its
    URDF written to the cache; reads no file but pybullet_data's and ssk's own."""
    from .cache import cache_dir

    return _cell_of(recorded, text, where, str(cache_dir()))


@functools.lru_cache(maxsize=8)
def _cell_of(recorded: str, text: str, where: str, _cache: str) -> C.Cell:
    from . import cache

    spec = _spec(text, where)
    urdf_text = _local_urdf(spec["urdf"], where)
    data = C._parse_toml(spec["cell"], f"{where} (embedded cell)") if spec["cell"] else {}
    unknown = set(data) - C.CELL_KEYS
    if unknown:
        raise InputError(f"{where}: its embedded cell has unknown key(s) {', '.join(sorted(unknown))}; rerun ssk reach")
    data = {k: v for k, v in data.items() if k not in ("urdf", "compose")}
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
    C._EMBEDDED[reach.robot] = cell_of(reach.robot, text, what)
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
            return cell_of(robot, text)
        return C.cached(robot, reach.tip_link or None)
    except InputError:          # the recorded cell file moved: pictures fall back on the built-in
        return C.cached(None)
