"""A robot's serial kinematic chain read from its URDF text (base frame → tip), batched numpy FK.

:func:`chain_from_text` parses the joints' origins, axes and limits along the path from the
root to the tip link; the holonomic base joints (``base_x``, ``base_y``, ``base_yaw``) and the
lift joint are split off. Shared by ``robot.cell`` (the cell checks) and ``robot.ik``.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

HOLONOMIC_JOINTS = ("base_x", "base_y", "base_yaw")


# ----------------------------------------------------------------------------------------
# kinematic chain from the URDF
def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _numbers(text: str, count: int, what: str, where: str) -> list[float]:
    """``count`` finite numbers of a URDF attribute ("0 0 1"); InputError naming it otherwise."""
    try:
        values = [float(v) for v in str(text).split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        shown = repr(str(text)[:40])
        raise InputError(f"{where}: {what} must be {count} finite number{'s' * (count != 1)}, got {shown}; "
                         f"check the URDF")
    return values


def origin_matrix(elem, where: str = "the URDF") -> np.ndarray:
    T = np.eye(4)
    if elem is not None:
        T[:3, 3] = _numbers(elem.get("xyz", "0 0 0"), 3, "an <origin> xyz", where)
        T[:3, :3] = _rpy_matrix(_numbers(elem.get("rpy", "0 0 0"), 3, "an <origin> rpy", where))
    return T


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str              # 'revolute', 'continuous', 'prismatic', 'fixed'
    origin: np.ndarray     # (4, 4) parent link frame -> joint frame
    axis: np.ndarray       # (3,) unit, in the joint frame
    lower: float
    upper: float


@dataclass(frozen=True)
class ArmChain:
    """Serial chain from the base frame to the tip link, as read from a URDF.

    ``pre[k]`` (4, 4) is the constant transform from the previous movable joint's frame (or the
    base frame) to arm joint k's frame; ``post`` from the last arm joint's frame to the tip.
    """

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    pre: np.ndarray            # (n, 4, 4)
    axes: np.ndarray           # (n, 3)
    post: np.ndarray           # (4, 4)
    lower: np.ndarray          # (n,) rad or m
    upper: np.ndarray          # (n,)
    base_joints: tuple[_Joint, ...]
    root_to_base: np.ndarray   # (4, 4) fixed part before the base joints (identity for the default)
    base_post: np.ndarray      # (4, 4) from the last base joint's frame to the arm chain's start
    tip: str
    home: np.ndarray | None = None   # (n,) rad: the cell's drawing posture (None: mid-range, 0 where allowed)

    @property
    def dof(self) -> int:
        return len(self.names)

    def default_home(self) -> np.ndarray:
        """(n,) rad: 0 clipped into the joint limits (the posture of a cell that names none)."""
        return np.clip(np.zeros(self.dof), self.lower, self.upper)

    def fk(self, q: np.ndarray):
        """Batched FK in the base frame. ``q`` (N, n) → tip transforms (N, 4, 4), joint origins
        (N, n, 3) and joint axes (N, n, 3) (both in the base frame). Each product with a
        constant matrix is one (4N, 4) × (4, 4) BLAS product on the stacked transforms (the
        same values, bit for bit, as the batched product, in about half the time)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n_targets = len(q)
        T = np.broadcast_to(np.eye(4), (n_targets, 4, 4)).copy()
        origins = np.empty((n_targets, self.dof, 3))
        axes = np.empty((n_targets, self.dof, 3))
        for k in range(self.dof):
            T = (T.reshape(-1, 4) @ self.pre[k]).reshape(n_targets, 4, 4)
            origins[:, k] = T[:, :3, 3]
            axes[:, k] = (T[:, :3, :3].reshape(-1, 3) @ self.axes[k]).reshape(n_targets, 3)
            T = T @ _joint_motion(self.kinds[k], self.axes[k], q[:, k])
        return (T.reshape(-1, 4) @ self.post).reshape(n_targets, 4, 4), origins, axes

    def base_transform(self, base_pose) -> np.ndarray:
        """(4, 4) world ← base frame for a base pose (x, y, yaw)."""
        x, y, yaw = (float(v) for v in base_pose)
        if len(self.base_joints) != 3:
            T = np.eye(4)
            T[:3, :3] = _rpy_matrix((0.0, 0.0, yaw))
            T[:3, 3] = (x, y, 0.0)
            return T @ self.root_to_base
        T = self.root_to_base.copy()
        for joint, value in zip(self.base_joints, (x, y, yaw)):
            T = T @ joint.origin @ _joint_motion(joint.kind, joint.axis, np.array([value]))[0]
        return T @ self.base_post


def _joint_motion(kind: str, axis: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(N, 4, 4) motion of a joint about/along its unit ``axis`` by ``values`` (N,)."""
    n = len(values)
    M = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    if kind == "prismatic":
        M[:, :3, 3] = values[:, None] * axis
        return M
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(values)[:, None, None], np.cos(values)[:, None, None]
    M[:, :3, :3] = np.eye(3) + s * K + (1.0 - c) * (K @ K)     # Rodrigues
    return M


@functools.lru_cache(maxsize=32)
def urdf_tree(text: str, where: str) -> ET.Element:
    """The root element of a URDF text, parsed once per text (``robot.cell``'s checks and the
    chain read the same tree; nobody modifies it); InputError for text that is no XML."""
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{where} is not valid URDF XML ({exc}); check the file") from None


def walk_to_tip(by_child: dict, tip: str, where: str) -> tuple[list, str]:
    """The one walk of a URDF tree from ``tip`` up to its root: (the joints' entries root → tip,
    the root link). ``by_child`` maps a child link to (its parent link, its joint's entry: the
    joint's name for ``robot.cell``, a parsed joint here); InputError on a loop."""
    path, link = [], tip
    while link in by_child:
        parent, joint = by_child[link]
        path.append(joint)
        link = parent
        if len(path) > len(by_child):
            raise InputError(f"{where}: the joints form a loop; a URDF must be a tree")
    path.reverse()                      # root -> tip
    return path, link


def _parse_joints(text: str, where: str) -> tuple[dict, set]:
    root = urdf_tree(text, where)
    links = {link.get("name") for link in root.findall("link")}
    by_child = {}
    for j in root.findall("joint"):
        axis_elem = j.find("axis")
        label = f"joint {str(j.get('name'))[:40]!r}"
        axis = np.array(_numbers(axis_elem.get("xyz", "1 0 0") if axis_elem is not None else "1 0 0", 3,
                                 f"the <axis> of {label}", where))
        norm = np.linalg.norm(axis)
        axis = axis / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
        lim = j.find("limit")
        kind = j.get("type")
        lower = _numbers(lim.get("lower", "0"), 1, f"the lower <limit> of {label}", where)[0] if lim is not None else 0.0
        upper = _numbers(lim.get("upper", "0"), 1, f"the upper <limit> of {label}", where)[0] if lim is not None else 0.0
        if kind == "continuous" or (kind == "revolute" and upper < lower):
            lower, upper = -math.pi, math.pi
        child, parent = j.find("child"), j.find("parent")
        if child is None or parent is None or not child.get("link") or not parent.get("link"):
            raise InputError(f"{where}: {label} lacks a <{'child' if child is None or not child.get('link') else 'parent'}"
                             f" link=...>; every URDF joint names its parent and child links")
        by_child[child.get("link")] = (parent.get("link"), _Joint(
            name=j.get("name"), kind=kind, origin=origin_matrix(j.find("origin"), where), axis=axis,
            lower=lower, upper=upper))
    return by_child, links


def chain_from_text(text: str, tip: str, where: str, lift_joint: str = "arm_lift") -> ArmChain:
    """The chain base frame → ``tip`` of a URDF text (cached); ``lift_joint`` is read as fixed at 0."""
    return _chain_from_text(text, tip, where, lift_joint)


@functools.lru_cache(maxsize=16)
def _chain_from_text(text: str, tip: str, where: str, lift_joint: str = "arm_lift") -> ArmChain:
    by_child, links = _parse_joints(text, where)
    if tip not in links:
        raise InputError(f"the robot {where} has no link named '{tip}'; name the pen-tip link with `tip`")
    path, _root = walk_to_tip(by_child, tip, where)
    for joint in path:
        if joint.kind not in ("fixed", "revolute", "continuous", "prismatic"):
            raise InputError(f"{where}: joint '{joint.name}' is of type '{joint.kind}', which ssk's IK "
                             "does not handle (use revolute, continuous, prismatic or fixed)")
    base_idx = [i for i, j in enumerate(path) if j.name in HOLONOMIC_JOINTS and j.kind != "fixed"]
    root_to_base = np.eye(4)
    start = 0
    base_joints = ()
    if len(base_idx) == 3:
        for joint in path[:base_idx[0]]:
            root_to_base = root_to_base @ joint.origin
        base_joints = tuple(path[i] for i in base_idx)
        start = base_idx[-1] + 1
    base_post = np.eye(4)
    pre, axes, names, kinds, lower, upper = [], [], [], [], [], []
    acc = np.eye(4)
    for joint in path[start:]:
        if joint.name in HOLONOMIC_JOINTS:
            raise InputError(f"{where}: base joints must come before the arm joints")
        acc = acc @ joint.origin
        if joint.kind == "fixed" or joint.name == lift_joint:    # the lift: at 0 (robot.lift)
            continue
        pre.append(acc)
        acc = np.eye(4)
        axes.append(joint.axis)
        names.append(joint.name)
        kinds.append(joint.kind)
        lower.append(joint.lower)
        upper.append(joint.upper)
    if not names:
        raise InputError(f"the robot {where} has no movable joint between its base and '{tip}'")
    return ArmChain(names=tuple(names), kinds=tuple(kinds), pre=np.array(pre), axes=np.array(axes), post=acc,
                    lower=np.array(lower), upper=np.array(upper), base_joints=base_joints,
                    root_to_base=root_to_base, base_post=base_post, tip=tip)


