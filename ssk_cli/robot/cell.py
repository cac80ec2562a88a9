"""Robot cells: a URDF plus what a URDF cannot say, read from a small TOML file (``--robot``).

A *cell* is the robot ssk plans for and simulates: the URDF (meshes allowed), the pen-tip link,
the holonomic base joints (or a fixed mount), the lift joint and its travel, the base footprint
(circle B), speed limits, postures and the wall scanner's mount. ``--robot`` takes either

* a cell file (``*.toml``, format below; its paths are relative to the file), or
* a URDF with ``--tip LINK``: everything else is taken from the URDF (base joints named
  ``base_x, base_y, base_yaw``, footprint from the base link's collision geometry, speeds from
  the joints' ``velocity`` limits).

The built-in robot (KUKA LBR iiwa 7 R800 on a Ridgeback-sized base) is one such cell,
``assets/robots/iiwa7_ridgeback.toml``; its facts live there and in its URDF only.

Cell file (TOML; every key optional except ``tip`` and one of ``urdf`` / ``[compose]``)::

    name = "panda on a cart"
    urdf = "panda_cart.urdf"          # the whole robot, relative to this file
    tip = "pen_tip"                   # its z axis is the pen, pointing out of the tip
    [base]
    joints = ["base_x", "base_y", "base_yaw"]   # or "fixed": the URDF's root stands at the base pose
    link = "base_link"                # footprint from its collision geometry (box, cylinder, sphere, mesh)
    footprint_radius = 0.45           # m, instead of the geometry (circle B before --safety)
    speed = 1.0                       # m/s (default: base_x's velocity limit)
    yaw_speed = 1.5                   # rad/s (default: base_yaw's velocity limit)
    [arm]
    rest = [0.0, ...]                 # rad, drawing posture (default: mid-range, 0 where allowed)
    tuck = [0.0, ...]                 # rad, posture for base moves (default: rest)
    velocity = { joint1 = 2.0 }       # rad/s per joint, replacing the URDF's
    [lift]
    joint = "arm_lift"                # a prismatic joint under the arm, held still while drawing
    speed = 0.05                      # m/s
    [scanner]
    pose = [-0.3, 0.0, 1.6, 0.0, 0.35, 0.0]   # x, y, z m, roll, pitch, yaw rad, base frame
    [compose]                         # instead of `urdf`: an arm URDF mounted on a generated base
    arm = "pybullet_data:xarm/xarm6_robot.urdf"  # or a path relative to this file
    arm_root = "link_base"            # default: the arm URDF's root (a fixed 'world' link skipped)
    flange = "link6"                  # the pen mounts on this link, along its z
    base_size = [0.7, 0.6, 0.3]       # m, the base body box (x, y, height of its top)
    base_mass = 60.0                  # kg
    mount = [0.0, 0.0, 0.75]          # m, the arm root in the base frame (a column carries it)
    mount_rpy = [0.0, 0.0, 0.0]
    pen_length = 0.2                  # m, flange to pen tip
    base_speed = 1.0                  # m/s
    yaw_speed = 1.5                   # rad/s

Checks (each an ``InputError`` of one line): the tip link exists, its z axis points along the
pen (from the last joint toward the tip, within ``tolerances.CELL_PEN_AXIS_DEG``), the URDF is a
tree (no link with two parents, no cycle), the chain has a movable joint, and every limit is
sane (lower <= upper, finite, velocity > 0).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import tolerances
from ..errors import InputError

ROOT = Path(__file__).resolve().parents[2]
#: the built-in robot's cell file (its only description besides its URDF)
BUILTIN_CELL = ROOT / "assets" / "robots" / "iiwa7_ridgeback.toml"
#: the name the built-in robot's artifacts record (older artifacts say the same)
BUILTIN_NAME = "iiwa7_r800_ridgeback"
HOLONOMIC_JOINTS = ("base_x", "base_y", "base_yaw")
#: the keys a cell file may hold
CELL_KEYS = frozenset({"name", "urdf", "tip", "base", "arm", "lift", "scanner", "compose"})
#: recorded robot path -> the Cell ``robot.embedded.use`` built from an artifact's checked copy:
#: :func:`cached` returns it, reading no file the artifact names
_EMBEDDED: dict[str, "Cell"] = {}
DEFAULT_LIFT_JOINT = "arm_lift"


@dataclass(frozen=True)
class Cell:
    """A resolved robot cell. Lengths m, angles rad, speeds m/s or rad/s.

    ``urdf`` is the file pybullet and the kinematics load (for a composed cell, the generated
    URDF in the cache). ``arm_joints`` are the movable joints from the base to ``tip`` (base and
    lift joints excluded), in chain order; ``velocity`` (n,) their speed limits. ``footprint_radius``
    is circle B's radius before the safety margin. ``rest``/``tuck`` (n,) postures or None.
    """

    name: str
    source: str                          # the cell file or URDF given, or BUILTIN_NAME
    urdf: Path
    tip: str
    base_joints: tuple[str, ...]         # HOLONOMIC_JOINTS or () for a fixed mount
    base_link: str
    footprint_radius: float
    base_speed: float
    yaw_speed: float
    arm_joints: tuple[str, ...]
    velocity: np.ndarray = field(repr=False)
    effort: np.ndarray = field(repr=False)
    rest: np.ndarray | None = field(default=None, repr=False)
    tuck: np.ndarray | None = field(default=None, repr=False)
    lift_joint: str = DEFAULT_LIFT_JOINT
    lift_speed: float = tolerances.CELL_LIFT_SPEED
    scanner_pose: tuple[float, ...] = tolerances.CELL_SCANNER_POSE
    builtin: bool = False
    footprint_size: tuple[float, float] = (0.0, 0.0)   # m, the base body's length (x) and width (y) for pictures
    home: np.ndarray | None = field(default=None, repr=False)   # (n,) rad: rest, else 0 within the limits
    embedded_cell: str | None = field(default=None, repr=False)  # built from an artifact's copy: its cell text

    @property
    def dof(self) -> int:
        return len(self.arm_joints)

    def record(self) -> str:
        """What artifacts record as ``robot``: the built-in name, or the cell/URDF path."""
        return BUILTIN_NAME if self.builtin else self.source


# ----------------------------------------------------------------------------------------
def resolve(robot: str | os.PathLike | None = None, tip: str | None = None) -> Cell:
    """The cell for ``--robot`` (None = built-in; a ``.toml`` cell file; a URDF) and ``--tip``."""
    if robot is None or str(robot) == BUILTIN_NAME:
        return load_cell(BUILTIN_CELL, tip, builtin=True)
    path = Path(robot)
    if not path.is_file():
        raise InputError(f"robot {path}: no such file; give a cell file (.toml) or a URDF (.urdf with --tip)")
    if path.suffix.lower() == ".toml":
        return load_cell(path, tip)
    return _cell_from_urdf(path.resolve(), tip or "pen_tip", {}, source=str(path.resolve()),
                           name=path.stem, here=path.resolve().parent)


def cached(robot=None, tip: str | None = "pen_tip") -> Cell:
    """:func:`resolve`, remembered per (path, tip, file time); the default tip ``pen_tip`` yields to
    a cell file's own tip. A robot an artifact carries (``robot.embedded.use``) comes from its copy."""
    if robot is not None and str(robot) in _EMBEDDED:
        return _EMBEDDED[str(robot)]
    key = None if robot is None else (str(Path(robot).resolve()) if Path(str(robot)).exists() else str(robot))
    is_cell = key is None or key == BUILTIN_NAME or key.lower().endswith(".toml")
    try:
        mtime = os.stat(key).st_mtime_ns if key and key != BUILTIN_NAME else 0
    except OSError:
        mtime = 0
    return _cached(key, None if (is_cell and tip in (None, "pen_tip")) else tip, mtime)


@functools.lru_cache(maxsize=32)
def _cached(key, tip, mtime) -> Cell:
    return resolve(key, tip)


def load_cell(path: str | os.PathLike, tip: str | None = None, *, builtin: bool = False) -> Cell:
    """Read a cell file (TOML) into a :class:`Cell`; ``tip`` overrides the file's ``tip``."""
    path = Path(path).resolve()
    data = _read_toml(path)
    here = path.parent
    unknown = set(data) - CELL_KEYS
    if unknown:
        raise InputError(f"cell {path}: unknown key(s) {', '.join(sorted(unknown))}; the keys are name, urdf, tip, "
                         "[base], [arm], [lift], [scanner], [compose] (docs/robot.md)")
    tip = tip or data.get("tip")
    if not tip:
        raise InputError(f"cell {path} names no tip link; add `tip = \"LINK\"` (the pen-tip link, z along the pen)")
    if ("urdf" in data) == ("compose" in data):
        raise InputError(f"cell {path}: give exactly one of `urdf = \"FILE\"` or a [compose] table")
    if "urdf" in data:
        urdf = (here / str(data["urdf"])).resolve()
        if not urdf.is_file():
            raise InputError(f"cell {path}: its URDF {urdf} does not exist; `urdf` is relative to the cell file")
    else:
        urdf = compose_urdf(data["compose"], here, str(tip), where=str(path))
    return _cell_from_urdf(urdf, str(tip), data, source=str(path), name=str(data.get("name", path.stem)),
                           here=here, builtin=builtin)


def _read_toml(path: Path) -> dict:
    return _parse_toml(_read_toml_text(path), str(path))


def _read_toml_text(path: Path) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the cell file {path} ({getattr(exc, 'strerror', None) or exc})") from None


def _parse_toml(text: str, where: str) -> dict:
    """A cell file's TOML ``text`` as a dict (InputError naming ``where`` if it is not TOML)."""
    try:
        import tomllib
    except ModuleNotFoundError:          # Python 3.10
        import tomli as tomllib
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"cell {where} is not valid TOML ({exc})") from None


def _numbers(value, count: int | None, what: str, where: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"cell {where}: `{what}` must be numbers, got {value!r}") from None
    if count is not None and arr.size != count:
        raise InputError(f"cell {where}: `{what}` wants {count} numbers, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"cell {where}: `{what}` must be finite numbers")
    return arr


def _positive(value, what: str, where: str) -> float:
    v = float(_numbers(value, 1, what, where)[0])
    if not v > 0:
        raise InputError(f"cell {where}: `{what}` must be positive, got {v:g}")
    return v


@functools.lru_cache(maxsize=32)
def _urdf_facts(text: str, where: str):
    """(joints by name, joint list in file order, links element by name) of a URDF text, with
    the tree checks (one parent per link, no cycle, sane limits)."""
    from .chain import urdf_tree

    root = urdf_tree(text, where)       # the one parse of the text, shared with robot.chain
    links = {link.get("name"): link for link in root.findall("link")}
    parent_of = {}
    joints = {}
    for j in root.findall("joint"):
        name, kind = j.get("name"), j.get("type")
        child, parent = j.find("child"), j.find("parent")
        if child is None or parent is None:
            raise InputError(f"{where}: joint '{name}' lacks its parent or child link")
        c, p = child.get("link"), parent.get("link")
        if c in parent_of:
            raise InputError(f"{where}: link '{c}' is the child of two joints ('{parent_of[c][1]}' and '{name}'): "
                             "a kinematic loop; a URDF must be a tree (close loops with constraints, not joints)")
        parent_of[c] = (p, name)
        lim = j.find("limit")
        values = {}
        if lim is not None:
            for key in ("lower", "upper", "velocity", "effort"):
                if lim.get(key) is not None:
                    try:
                        values[key] = float(lim.get(key))
                    except ValueError:
                        raise InputError(f"{where}: joint '{name}' has a non-numeric {key} '{lim.get(key)}'") from None
        joints[name] = {"kind": kind, "parent": p, "child": c, **values}
    for start in parent_of:                         # a cycle has no root: walking up never ends
        seen, link = set(), start
        while link in parent_of:
            if link in seen:
                raise InputError(f"{where}: the joints form a loop through link '{link}'; a URDF must be a tree")
            seen.add(link)
            link = parent_of[link][0]
    return joints, parent_of, links


def _check_limits(name: str, j: dict, where: str) -> None:
    kind = j["kind"]
    if kind not in ("revolute", "prismatic", "continuous"):
        return
    for key in ("lower", "upper", "velocity", "effort"):
        if key in j and not math.isfinite(j[key]):
            raise InputError(f"{where}: joint '{name}' has a non-finite {key}; give finite limits")
    if kind != "continuous":
        lo, hi = j.get("lower", 0.0), j.get("upper", 0.0)
        if lo > hi:
            raise InputError(f"{where}: joint '{name}' has lower limit {lo:g} above its upper limit {hi:g}; "
                             "swap them")
        if lo == hi:
            raise InputError(f"{where}: joint '{name}' has no range (lower = upper = {lo:g}); give its limits "
                             "or make it fixed")
    if not j.get("velocity", 0.0) > 0:
        raise InputError(f"{where}: joint '{name}' has velocity limit {j.get('velocity', 0.0):g}; a movable joint "
                         "needs a positive velocity limit (rad/s or m/s) in <limit velocity=...>")


def _cell_from_urdf(urdf: Path, tip: str, data: dict, *, source: str, name: str, here: Path,
                    builtin: bool = False) -> Cell:
    """The :class:`Cell` of a URDF file and a cell file's tables ``data`` ({} for a bare URDF):
    the chain from the root to ``tip`` checked, then each fact read from ``data`` or the URDF."""
    from . import chain as CH

    where = str(urdf)
    text = _read_text(urdf)
    joints, parent_of, links = _urdf_facts(text, where)
    _check_tip(tip, links, where)
    base, arm, lift, scanner = (data.get(key, {}) or {} for key in ("base", "arm", "lift", "scanner"))
    lift_joint = str(lift.get("joint", DEFAULT_LIFT_JOINT))
    chain_names, root = CH.walk_to_tip(parent_of, tip, where)     # the chain's own walk, root -> tip
    for jn in chain_names:
        _check_limits(jn, joints[jn], where)
    base_joints = _base_joints(base.get("joints", "auto"), chain_names, joints, source)
    chain = CH.chain_from_text(text, tip, where, lift_joint)
    movable = chain.names
    base_link = _base_link(base, base_joints, joints, links, root, source, where)
    group = [(links[name], frame) for name, frame in _rigid_group(text, base_link) if name in links]
    radius = _footprint(base, group, base_link, bool(base_joints), urdf.parent, source, where)
    size = _box_size(links[base_link]) or (2.0 * radius, 2.0 * radius)
    velocity, effort = _arm_limits(joints, movable, arm, source)
    rest = _posture(arm["rest"], chain, "rest", source) if "rest" in arm else None
    tuck = _posture(arm["tuck"], chain, "tuck", source) if "tuck" in arm else None
    base_speed, yaw_speed, lift_speed = _speeds(base, lift, joints, lift_joint, source)
    pose = tuple(float(v) for v in _numbers(scanner["pose"], 6, "scanner pose", source)) if "pose" in scanner \
        else tolerances.CELL_SCANNER_POSE
    _check_pen_axis(chain, tip, where)
    return Cell(name=name, source=source, urdf=urdf, tip=tip, base_joints=base_joints, base_link=base_link,
                footprint_radius=radius, base_speed=base_speed, yaw_speed=yaw_speed, arm_joints=movable,
                velocity=velocity, effort=effort, rest=rest, tuck=tuck, lift_joint=lift_joint,
                lift_speed=lift_speed, scanner_pose=pose, builtin=builtin, footprint_size=size,
                home=rest if rest is not None else chain.default_home())


def _check_tip(tip: str, links: dict, where: str) -> None:
    """InputError unless ``tip`` is one of the URDF's ``links`` (a few of them named)."""
    if tip not in links:
        raise InputError(f"the robot {where} has no link named '{tip}'; name the pen-tip link with --tip "
                         f"(links: {', '.join(sorted(links)[:8])}{' ...' if len(links) > 8 else ''})")


def _base_joints(spec, chain_names: list[str], joints: dict, source: str) -> tuple[str, ...]:
    """The base joints for [base] ``joints`` (``spec``): "fixed" -> (); "auto" -> the holonomic
    joints if all three move on the way to the tip, else (); a list -> they must be present."""
    present = [n for n in HOLONOMIC_JOINTS if n in chain_names and joints[n]["kind"] != "fixed"]
    if spec == "fixed":
        return ()
    if spec == "auto":
        return HOLONOMIC_JOINTS if len(present) == 3 else ()
    if list(spec) != list(HOLONOMIC_JOINTS):
        raise InputError(f"cell {source}: [base] joints must be {list(HOLONOMIC_JOINTS)} or \"fixed\"")
    if len(present) != 3:
        raise InputError(f"cell {source}: the URDF lacks the movable base joints {', '.join(HOLONOMIC_JOINTS)} "
                         "on the way to the tip; add them or say joints = \"fixed\"")
    return HOLONOMIC_JOINTS


def _base_link(base: dict, base_joints: tuple[str, ...], joints: dict, links: dict, root: str, source: str,
               where: str) -> str:
    """The base link: [base] ``link``, else the link the last base joint moves, else (a fixed
    mount) the URDF's ``root``, where the chain walk from the tip ended."""
    if "link" in base:
        base_link = str(base["link"])
        if base_link not in links:
            raise InputError(f"cell {source}: [base] link '{base_link}' is not a link of {where}")
        return base_link
    if base_joints:
        return joints[base_joints[-1]]["child"]
    return root


def _footprint(base: dict, group, base_link: str, mobile: bool, folder: Path, source: str, where: str) -> float:
    """Circle B's radius (m) before the safety margin: [base] ``footprint_radius``, else from the
    collision geometry of the base link and every link rigidly attached to it (``group``: (link
    element, (4, 4) base link -> link) pairs, :func:`_rigid_group`; a mobile base without any: 0,
    with a warning)."""
    if "footprint_radius" in base:
        return _positive(base["footprint_radius"], "footprint_radius", source)
    radius = max([footprint_radius(link, folder, where, frame) for link, frame in group] + [0.0])
    if radius <= 0 and mobile:
        import warnings

        from ..errors import SskWarning

        warnings.warn(f"{where}: the base link '{base_link}' has no collision geometry, so circle B is only "
                      "--safety; give [base] footprint_radius = R (metres) in a cell file", SskWarning)
    return radius


def _arm_limits(joints: dict, movable: tuple[str, ...], arm: dict, source: str) -> tuple[np.ndarray, np.ndarray]:
    """(velocity (n,) rad/s or m/s, effort (n,)) of the ``movable`` joints: the URDF's limits,
    velocities replaced by [arm] ``velocity`` where it names a joint."""
    velocity = np.array([joints[n].get("velocity", 0.0) for n in movable], dtype=float)
    effort = np.array([joints[n].get("effort", 0.0) for n in movable], dtype=float)
    for jn, v in (arm.get("velocity", {}) or {}).items():
        if jn not in movable:
            raise InputError(f"cell {source}: [arm] velocity names '{jn}', which is not an arm joint "
                             f"({', '.join(movable)})")
        velocity[movable.index(jn)] = _positive(v, f"velocity.{jn}", source)
    return velocity, effort


def _speeds(base: dict, lift: dict, joints: dict, lift_joint: str, source: str) -> tuple[float, float, float]:
    """(base speed m/s, yaw speed rad/s, lift speed m/s): the cell file's, else the velocity
    limits of ``base_x``, ``base_yaw`` and the lift joint, else the defaults in tolerances."""
    base_speed = _positive(base["speed"], "speed", source) if "speed" in base else \
        float(joints.get("base_x", {}).get("velocity", tolerances.CELL_BASE_SPEED))
    yaw_speed = _positive(base["yaw_speed"], "yaw_speed", source) if "yaw_speed" in base else \
        float(joints.get("base_yaw", {}).get("velocity", tolerances.CELL_YAW_SPEED))
    lift_speed = _positive(lift["speed"], "lift speed", source) if "speed" in lift else \
        float(joints.get(lift_joint, {}).get("velocity", tolerances.CELL_LIFT_SPEED))
    return base_speed, yaw_speed, lift_speed


def _posture(values, chain, what: str, where: str) -> np.ndarray:
    q = _numbers(values, chain.dof, f"arm {what}", where)
    if np.any(q < chain.lower - 1e-9) or np.any(q > chain.upper + 1e-9):
        raise InputError(f"cell {where}: the {what} posture lies outside the joint limits")
    return q


def _check_pen_axis(chain, tip: str, where: str) -> None:
    """The tip frame's z must be the pen: pointing from the last movable joint toward the tip."""
    post = chain.post
    offset = post[:3, 3]
    length = float(np.linalg.norm(offset))
    if length < tolerances.CELL_MIN_PEN_OFFSET:
        raise InputError(f"{where}: the tip link '{tip}' sits on the last joint ({length * 1000:.0f} mm from it): "
                         "mount a pen and name the link at its tip (z along the pen, out of the tip)")
    angle = math.degrees(math.acos(float(np.clip(post[:3, 2] @ offset / length, -1.0, 1.0))))
    if angle > tolerances.CELL_PEN_AXIS_DEG:
        raise InputError(f"{where}: the tip link '{tip}' has its z axis {angle:.0f} deg away from the pen (the line "
                         "from the last joint to the tip); its z must point along the pen, out of the tip: "
                         "rotate the tip frame (the fixed joint's rpy)")


def _read_text(path: Path) -> str:
    try:
        return Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the robot URDF {path} ({getattr(exc, 'strerror', None) or exc})") from None


# ----------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _rigid_group(text: str, start: str) -> tuple:
    """((link name, (4, 4) ``start`` frame -> link frame), ...): link ``start`` and every link
    hanging from it through fixed joints only (depth first, ``start`` first) — the rigid body
    whose collision geometry is the base (a URDF with its base joints frozen, or an arm on a
    fixed mount, has the base body below the root link). Text parsed by :func:`_urdf_facts`."""
    from .chain import origin_matrix

    root = ET.fromstring(text)
    below = {}
    for j in root.findall("joint"):
        if j.get("type") == "fixed":
            below.setdefault(j.find("parent").get("link"), []).append((j.find("child").get("link"),
                                                                       origin_matrix(j.find("origin"))))
    out, todo, seen = [], [(start, np.eye(4))], set()
    while todo:
        name, frame = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        out.append((name, frame))
        todo.extend((child, frame @ T) for child, T in reversed(below.get(name, [])))
    return tuple(out)


def footprint_radius(link, folder: Path, where: str, frame: np.ndarray | None = None) -> float:
    """Radius (m) of the smallest circle about the base frame's vertical axis holding the link's
    collision geometry seen from above (box corners, cylinder/sphere rims, mesh vertices; an
    ``origin`` rpy is applied; ``frame`` (4, 4) the link's pose in the base frame, default the
    identity). A link without collision geometry: 0."""
    from .chain import origin_matrix

    best = -1.0
    for coll in link.findall("collision"):
        T = (np.eye(4) if frame is None else np.asarray(frame)) @ origin_matrix(coll.find("origin"))
        geom = coll.find("geometry")
        if geom is None or len(geom) == 0:
            continue
        shape = geom[0]
        if shape.tag == "box":
            sx, sy, sz = (float(v) for v in shape.get("size").split())
            corners = np.array([[a, b, c] for a in (-sx / 2, sx / 2) for b in (-sy / 2, sy / 2) for c in (-sz / 2, sz / 2)])
            pts = corners @ T[:3, :3].T + T[:3, 3]
            best = max(best, float(np.max(np.hypot(pts[:, 0], pts[:, 1]))))
        elif shape.tag in ("cylinder", "sphere"):
            r = float(shape.get("radius"))
            best = max(best, float(np.hypot(T[0, 3], T[1, 3])) + r)
        elif shape.tag == "mesh":
            pts = _mesh_points(shape, folder, where)
            pts = pts @ T[:3, :3].T + T[:3, 3]
            best = max(best, float(np.max(np.hypot(pts[:, 0], pts[:, 1]))))
    return max(best, 0.0)


def _box_size(link) -> tuple[float, float] | None:
    """(length, width) m of a link's first collision box, or None."""
    box = link.find("collision/geometry/box")
    if box is None:
        return None
    sx, sy, _ = (float(v) for v in box.get("size").split())
    return float(sx), float(sy)


def _mesh_points(shape, folder: Path, where: str) -> np.ndarray:
    import trimesh

    path = resolve_mesh(shape.get("filename", ""), folder)
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:      # trimesh raises many kinds for a bad file
        raise InputError(f"{where}: cannot read the base mesh {path} ({exc})") from None
    scale = np.array([float(v) for v in shape.get("scale", "1 1 1").split()])
    return np.asarray(mesh.vertices, dtype=float) * scale


def resolve_mesh(filename: str, folder: Path) -> Path:
    """A URDF mesh filename (``package://pkg/rel``, ``file://``, relative) as a file path: tried
    relative to the URDF's folder with and without the package name, and up the folder tree."""
    name = filename
    for prefix in ("file://",):
        if name.startswith(prefix):
            name = name[len(prefix):]
    if name.startswith("package://"):
        rest = name[len("package://"):]
        candidates = [rest, rest.split("/", 1)[1] if "/" in rest else rest]
        for base in [folder, *folder.parents][:4]:
            for c in candidates:
                if (base / c).is_file():
                    return (base / c).resolve()
        return folder / candidates[-1]
    path = Path(name)
    return path if path.is_absolute() else (folder / path)


def pybullet_data_path() -> Path:
    try:
        import pybullet_data
    except ModuleNotFoundError:
        raise InputError("the cell names a `pybullet_data:` URDF but pybullet_data is not installed") from None
    return Path(pybullet_data.getDataPath())


# ----------------------------------------------------------------------------------------
def _f(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.atleast_1d(v))


def _box_inertia(m, a, b, c) -> str:
    return f'<inertia ixx="{m * (b * b + c * c) / 12:.6g}" ixy="0" ixz="0" iyy="{m * (a * a + c * c) / 12:.6g}" ' \
           f'iyz="0" izz="{m * (a * a + b * b) / 12:.6g}"/>'


_TINY = '<inertial><mass value="0.01"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'


def _base_urdf(name, where, arm_path, size, mass, mount, mount_rpy, speed, yaw_speed, arm_root) -> list[str]:
    """The URDF lines of a composed cell up to the arm: the robot element, the holonomic base
    joints, the body box, the column to ``mount`` and the fixed joint onto ``arm_root``."""
    f, box_inertia, tiny = _f, _box_inertia, _TINY
    col_h = float(mount[2] - size[2])
    col = 0.12
    out = ['<?xml version="1.0"?>\n',
           f'<!-- generated by ssk from the cell {where}: arm {arm_path} on a holonomic base -->\n',
           f'<robot name="{name}_on_base">\n', '  <link name="world"/>\n']
    out += [f'  <link name="base_x_link">{tiny}</link>\n', f'  <link name="base_y_link">{tiny}</link>\n']
    for name, parent, child, axis, kind, v in (("base_x", "world", "base_x_link", "1 0 0", "prismatic", speed),
                                               ("base_y", "base_x_link", "base_y_link", "0 1 0", "prismatic", speed),
                                               ("base_yaw", "base_y_link", "base_link", "0 0 1", "continuous",
                                                yaw_speed)):
        lim = 'lower="-100" upper="100" ' if kind == "prismatic" else ""
        out.append(f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                   f'<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="{axis}"/>'
                   f'<limit {lim}effort="2000" velocity="{v:.9g}"/></joint>\n')
    body = f'<origin xyz="0 0 {size[2] / 2:.9g}" rpy="0 0 0"/><geometry><box size="{f(size)}"/></geometry>'
    out.append(f'  <link name="base_link"><inertial><origin xyz="0 0 {size[2] / 2:.9g}"/><mass value="{mass:.9g}"/>'
               f'{box_inertia(mass, *size)}</inertial><visual>{body}</visual><collision>{body}</collision></link>\n')
    if col_h > 1e-3:
        cbox = f'<origin xyz="0 0 {col_h / 2:.9g}"/><geometry><box size="{col} {col} {col_h:.9g}"/></geometry>'
        out.append(f'  <link name="ssk_column"><inertial><origin xyz="0 0 {col_h / 2:.9g}"/><mass value="5"/>'
                   f'{box_inertia(5.0, col, col, col_h)}</inertial><visual>{cbox}</visual><collision>{cbox}</collision>'
                   '</link>\n')
    else:
        out.append(f'  <link name="ssk_column">{tiny}</link>\n')
    out.append(f'  <joint name="ssk_column_mount" type="fixed"><parent link="base_link"/><child link="ssk_column"/>'
               f'<origin xyz="{f(mount[0])} {f(mount[1])} {size[2]:.9g}" rpy="0 0 0"/></joint>\n')
    out.append(f'  <joint name="ssk_arm_mount" type="fixed"><parent link="ssk_column"/><child link="{arm_root}"/>'
               f'<origin xyz="0 0 {col_h:.9g}" rpy="{f(mount_rpy)}"/></joint>\n')
    return out


@dataclass(frozen=True)
class _Mounting:
    """A [compose] table's numbers: the base box ``size`` (3,) m (x, y, height of its top), the
    arm ``mount`` (3,) m and ``mount_rpy`` (3,) rad in the base frame, the pen's length m and
    ``pen_rpy`` (3,) rad on the flange, the base mass kg, its speed m/s and yaw speed rad/s."""

    size: np.ndarray
    mount: np.ndarray
    mount_rpy: np.ndarray
    pen: float
    pen_rpy: np.ndarray
    mass: float
    speed: float
    yaw_speed: float


def compose_urdf(spec: dict, here: Path, tip: str, *, where: str) -> Path:
    """A whole-robot URDF from a cell's [compose] table: a holonomic base (``base_x``, ``base_y``,
    ``base_yaw``, a box body), a column to ``mount``, the arm URDF's links and joints from
    ``arm_root`` (meshes as absolute paths), and a pen of ``pen_length`` on ``flange`` whose
    tip link is ``tip``. Written to the cache (``robots/cell-HASH.urdf``); returns its path."""
    from . import cache

    arm_path = _compose_arm_path(spec, here, where)
    root, links, children, has_parent = _arm_tree(arm_path)
    arm_root = _compose_arm_root(spec, links, children, has_parent, arm_path, where)
    flange = str(spec.get("flange", ""))
    if flange not in links:
        raise InputError(f"cell {where}: [compose] flange '{flange}' is not a link of {arm_path}; name the link the "
                         "pen mounts on")
    m = _mounting(spec, where)
    keep, arm_joints = _arm_subtree(arm_root, children)
    _check_name_clashes(keep, arm_joints, tip, where)
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(resolve_mesh(mesh.get("filename", ""), arm_path.parent)))

    out = _base_urdf(root.get("name", "arm"), where, arm_path, m.size, m.mass, m.mount, m.mount_rpy, m.speed,
                     m.yaw_speed, arm_root)
    for link in root.findall("link"):
        if link.get("name") in keep:
            out.append("  " + ET.tostring(link, encoding="unicode").strip() + "\n")
    for j in arm_joints:
        out.append("  " + ET.tostring(j, encoding="unicode").strip() + "\n")
    out += _pen_urdf(flange, tip, m.pen, m.pen_rpy)
    out.append("</robot>\n")
    text = "".join(out)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return cache.store_text(f"robots/cell-{digest}.urdf", text)


def _compose_arm_path(spec: dict, here: Path, where: str) -> Path:
    """The arm URDF [compose] ``arm`` names (``pybullet_data:REL`` or relative to ``here``); it must exist."""
    arm = str(spec.get("arm", ""))
    if arm.startswith("pybullet_data:"):
        arm_path = pybullet_data_path() / arm[len("pybullet_data:"):]
    else:
        arm_path = (here / arm).resolve()
    if not arm or not arm_path.is_file():
        raise InputError(f"cell {where}: [compose] arm {arm_path} does not exist; give `arm = \"FILE.urdf\"` "
                         "relative to the cell file or `pybullet_data:DIR/FILE.urdf`")
    return arm_path


def _arm_tree(arm_path: Path):
    """The arm URDF parsed and tree-checked: (its root element, links element by name, the
    joint elements under each parent link name, the names of the links that have a parent)."""
    arm_text = _read_text(arm_path)
    try:
        root = ET.fromstring(arm_text)
    except ET.ParseError as exc:
        raise InputError(f"{arm_path} is not valid URDF XML ({exc})") from None
    _urdf_facts(arm_text, str(arm_path))       # the arm's own tree checks
    links = {link.get("name"): link for link in root.findall("link")}
    children = {}
    has_parent = set()
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
        has_parent.add(j.find("child").get("link"))
    return root, links, children, has_parent


def _compose_arm_root(spec: dict, links: dict, children: dict, has_parent: set, arm_path: Path, where: str) -> str:
    """[compose] ``arm_root``, else the arm URDF's first root link (past a fixed 'world' link
    with a single child); it must be a link of the arm."""
    roots = [n for n in links if n not in has_parent]
    arm_root = spec.get("arm_root")
    if arm_root is None:
        arm_root = roots[0] if roots else None
        if arm_root == "world" and len(children.get("world", [])) == 1:
            arm_root = children["world"][0].find("child").get("link")
    if arm_root not in links:
        raise InputError(f"cell {where}: [compose] arm_root '{arm_root}' is not a link of {arm_path}")
    return arm_root


def _mounting(spec: dict, where: str) -> _Mounting:
    """A [compose] table's numbers with their defaults, checked (positive sizes, mass and speeds;
    the mount no lower than the base top)."""
    size = _numbers(spec.get("base_size", [0.7, 0.6, 0.3]), 3, "base_size", where)
    if np.any(size <= 0):
        raise InputError(f"cell {where}: `base_size` must be positive lengths")
    mount = _numbers(spec.get("mount", [0.0, 0.0, float(size[2])]), 3, "mount", where)
    mount_rpy = _numbers(spec.get("mount_rpy", [0.0, 0.0, 0.0]), 3, "mount_rpy", where)
    pen = _positive(spec.get("pen_length", 0.15), "pen_length", where)
    pen_rpy = _numbers(spec.get("pen_rpy", [0.0, 0.0, 0.0]), 3, "pen_rpy", where)
    mass = _positive(spec.get("base_mass", 60.0), "base_mass", where)
    speed = _positive(spec.get("base_speed", tolerances.CELL_BASE_SPEED), "base_speed", where)
    yaw_speed = _positive(spec.get("yaw_speed", tolerances.CELL_YAW_SPEED), "yaw_speed", where)
    if mount[2] < size[2]:
        raise InputError(f"cell {where}: the arm mount height {mount[2]:g} m is below the base top {size[2]:g} m")
    return _Mounting(size=size, mount=mount, mount_rpy=mount_rpy, pen=pen, pen_rpy=pen_rpy, mass=mass, speed=speed,
                     yaw_speed=yaw_speed)


def _arm_subtree(arm_root: str, children: dict) -> tuple[set, list]:
    """(the link names from ``arm_root`` down, the joint elements among them, in walk order)."""
    keep, stack, arm_joints = set(), [arm_root], []
    while stack:
        name = stack.pop()
        keep.add(name)
        for j in children.get(name, []):
            arm_joints.append(j)
            stack.append(j.find("child").get("link"))
    return keep, arm_joints


def _check_name_clashes(keep: set, arm_joints: list, tip: str, where: str) -> None:
    """InputError if the arm's kept links or joints use a name the composed cell adds."""
    names = {n for n in keep} | {j.get("name") for j in arm_joints}
    for clash in ("world", "base_x_link", "base_y_link", "base_link", "ssk_column", tip, "ssk_pen",
                  "base_x", "base_y", "base_yaw", "ssk_column_mount", "ssk_arm_mount", "ssk_pen_mount",
                  "ssk_tip_joint"):
        if clash in names:
            raise InputError(f"cell {where}: the arm already has a link or joint named '{clash}'; rename the tip")


def _pen_urdf(flange: str, tip: str, pen: float, pen_rpy) -> list[str]:
    """The URDF lines of the pen: a shaft of ``pen`` m fixed on ``flange`` at ``pen_rpy`` rad, and
    the ``tip`` link at its end (z along the pen)."""
    r = 0.006
    shaft = f'<origin xyz="0 0 {pen / 2:.9g}"/><geometry><cylinder radius="{r}" length="{pen - 0.01:.9g}"/></geometry>'
    return [f'  <link name="ssk_pen"><inertial><origin xyz="0 0 {pen / 2:.9g}"/><mass value="0.05"/>'
            f'<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-6"/></inertial>'
            f'<visual>{shaft}</visual><collision>{shaft}</collision></link>\n',
            f'  <joint name="ssk_pen_mount" type="fixed"><parent link="{flange}"/><child link="ssk_pen"/>'
            f'<origin xyz="0 0 0" rpy="{_f(pen_rpy)}"/></joint>\n',
            f'  <link name="{tip}"><inertial><origin xyz="0 0 -0.003"/><mass value="0.001"/>'
            '<inertia ixx="1e-8" ixy="0" ixz="0" iyy="1e-8" iyz="0" izz="1e-8"/></inertial>'
            '<visual><origin xyz="0 0 -0.003"/><geometry><sphere radius="0.003"/></geometry></visual>'
            '<collision><origin xyz="0 0 -0.003"/><geometry><sphere radius="0.003"/></geometry></collision></link>\n',
            f'  <joint name="ssk_tip_joint" type="fixed"><parent link="ssk_pen"/><child link="{tip}"/>'
            f'<origin xyz="0 0 {pen:.9g}" rpy="0 0 0"/></joint>\n']
