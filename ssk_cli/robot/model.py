"""The default robot: a KUKA LBR iiwa 7 R800 on a Ridgeback-sized holonomic base, with a pen.

The URDF is generated here (:func:`urdf_text`) and shipped as ``assets/robots/iiwa7_ridgeback.urdf``.
Sources of every number: ``docs/robot.md`` and ``assets/robots/README.md``.

Frames
------
* world: z up, floor at z = 0.
* base frame (child of ``base_yaw``): origin at the base centre on the floor, x forward, z up; its
  pose in the world is ``(x, y, yaw)`` = the values of the joints ``base_x``, ``base_y``,
  ``base_yaw``. Heights in the base frame equal world heights.
* pen frame (link ``pen_tip``): origin at the pen tip, z axis along the pen, pointing out of
  the tip (into the wall, = -surface normal). Quaternions are (x, y, z, w).

Other arms: ``urdf=PATH, tip=LINK``. Their arm joints are the movable joints that are not the
base joints (``base_x``, ``base_y``, ``base_yaw``), in URDF order along the chain to ``tip``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import tolerances
from ..errors import InputError, UsageError

ROOT = Path(__file__).resolve().parents[2]
ROBOTS_DIR = ROOT / "assets" / "robots"
DEFAULT_URDF: Path = ROBOTS_DIR / "iiwa7_ridgeback.urdf"
ROBOT_NAME = "iiwa7_r800_ridgeback"

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
ARM_JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
TIP_LINK = "pen_tip"
FLANGE_LINK = "iiwa_link_ee"
BASE_LINK = "base_link"
#: the optional prismatic lift under the arm (robot.lift); absent from the stock URDF
LIFT_JOINT = "arm_lift"
LIFT_VELOCITY = 0.05                  # m/s, electric column lifts travel 0.02-0.1 m/s

# --- KUKA LBR iiwa 7 R800 (KUKA "LBR iiwa" brochure / specification, axis data table) -------
_DEG = math.pi / 180.0
JOINT_LIMITS_DEG = np.array([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0])
JOINT_UPPER: np.ndarray = JOINT_LIMITS_DEG * _DEG                       # rad, (7,)
JOINT_LOWER: np.ndarray = -JOINT_UPPER                                  # rad, (7,)
JOINT_VELOCITY_LIMITS: np.ndarray = np.array([98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0]) * _DEG  # rad/s
JOINT_TORQUE_LIMITS: np.ndarray = np.array([176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0])       # N m
ARM_MASS = 23.9                       # kg, published weight of the 7 R800
ARM_AXES = ((0, 0, 1), (0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1))
# joint origin offsets along the arm's z at q = 0 (m): base->J1, J1->J2, J2->J3, J3->J4, J4->J5,
# J5->J6, J6->J7, J7->flange. Published: base->J2 0.340, J2->J4 0.400, J4->J6 0.400, J6->flange 0.126.
ARM_OFFSETS = (0.150, 0.190, 0.210, 0.190, 0.210, 0.190, 0.081, 0.045)
# approximate link radii (m) for the collision/visual cylinders and the mass split; link_0..link_7
ARM_RADII = (0.100, 0.070, 0.070, 0.062, 0.062, 0.055, 0.050, 0.040)
# collision cylinders are the visual ones trimmed at (bottom, top) by these lengths (m), so that
# links meeting at a joint, and the wrist bending up to +-120 deg at J6, do not touch
ARM_COLLISION_TRIM = ((0.0, 0.005), (0.005, 0.005), (0.005, 0.005), (0.005, 0.005), (0.005, 0.005),
                      (0.005, 0.095), (0.005, 0.005), (0.005, 0.002))
SHOULDER_TO_ELBOW = 0.400
ELBOW_TO_WRIST = 0.400
WRIST_TO_FLANGE = 0.126

# --- base (Clearpath Ridgeback: 960 x 793 x 296 mm, 135 kg) and the arm's riser ---------------
BASE_FOOTPRINT = (0.96, 0.79)         # m, length (x) x width (y)
BASE_CLEARANCE = 0.02                 # m, body box bottom above the floor (wheels not modelled)
BASE_TOP = 0.30                       # m, top of the body
BASE_MASS = 135.0                     # kg
RISER_SIZE = 0.24                     # m, square riser side
RISER_MASS = 8.0                      # kg
MOUNT_XY = (0.0, 0.0)                 # m, arm mount in the base frame (see docs/robot.md)
MOUNT_HEIGHT = 0.66                   # m, top of the riser = iiwa link_0 bottom; shoulder at 1.00 m
BASE_VELOCITY = 1.1                   # m/s, Ridgeback max. speed
BASE_YAW_VELOCITY = 2.0               # rad/s

# --- pen holder and pen ------------------------------------------------------------------
HOLDER_LENGTH = 0.05                  # m along the flange z
HOLDER_RADIUS = 0.025
HOLDER_MASS = 0.15
PEN_RADIUS = 0.005
PEN_MASS = 0.02
TIP_RADIUS = 0.003                    # m, collision sphere; its front point is the pen tip

# the wall scanner (re-localisation, sim/localize): a 3-D laser scanner on a mast behind the arm
SENSOR_POSE = (-0.30, 0.0, 1.60, 0.0, 0.35, 0.0)   # x, y, z m, roll, pitch, yaw rad in the base frame (pitch > 0 looks down)
SENSOR_FOV_DEG = (90.0, 60.0)         # horizontal, vertical field of view
SENSOR_RAYS = (180, 120)              # readings across, up
SENSOR_RANGE = (0.2, 6.0)             # m, nearest and farthest reading

#: a comfortable drawing posture: pen horizontal, pointing forward (+x), tip near (0.80, 0, 1.00) m
REST_POSTURE: np.ndarray = np.array([0.0, 0.764, 0.0, -1.613, 0.0, -0.806, 0.0])
#: arm folded back for base moves: pen horizontal and forward, tip about 0.42 m ahead of the
#: base centre and 1.38 m high (iiwa on the default riser), clear of a wall 0.6 m away
TUCK_POSTURE: np.ndarray = np.array([0.0, -0.6, 0.0, -2.05, 0.0, 0.1, 0.0])


# ----------------------------------------------------------------------------------------
def _f(x: float) -> str:
    """Deterministic number formatting for the URDF text."""
    x = float(x)
    if x == 0.0:
        return "0"
    return f"{x:.9g}"


def _vec(v) -> str:
    return " ".join(_f(c) for c in v)


def _cyl_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Solid cylinder about its centre, axis z: (ixx, iyy, izz), kg m^2."""
    ixx = mass * (3.0 * radius**2 + length**2) / 12.0
    return ixx, ixx, mass * radius**2 / 2.0


def _box_inertia(mass: float, size) -> tuple[float, float, float]:
    a, b, c = size
    return mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0


def _inertial(mass: float, com, inertia) -> str:
    ixx, iyy, izz = inertia
    return (f'    <inertial>\n      <origin xyz="{_vec(com)}" rpy="0 0 0"/>\n      <mass value="{_f(mass)}"/>\n'
            f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
            f'    </inertial>\n')


def _shape(kind: str, geometry: str, origin, material: str | None = None) -> str:
    mat = f'      <material name="{material}"/>\n' if material and kind == "visual" else ""
    return (f'    <{kind}>\n      <origin xyz="{_vec(origin)}" rpy="0 0 0"/>\n'
            f'      <geometry>{geometry}</geometry>\n{mat}    </{kind}>\n')


def _link(name: str, *, mass: float | None = None, com=(0, 0, 0), inertia=(0, 0, 0),
          geometry: str | None = None, origin=(0, 0, 0), material: str | None = None,
          collision: str | None = None, collision_origin=None) -> str:
    out = f'  <link name="{name}">\n'
    if mass is not None:
        out += _inertial(mass, com, inertia)
    if geometry is not None:
        out += _shape("visual", geometry, origin, material)
        out += _shape("collision", collision or geometry,
                      origin if collision_origin is None else collision_origin)
    return out + "  </link>\n"


def _joint(name: str, kind: str, parent: str, child: str, origin, axis=None, *, lower=None,
           upper=None, effort=None, velocity=None, damping: float | None = None) -> str:
    out = (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
           f'    <child link="{child}"/>\n    <origin xyz="{_vec(origin)}" rpy="0 0 0"/>\n')
    if axis is not None:
        out += f'    <axis xyz="{_vec(axis)}"/>\n'
    if kind in ("revolute", "prismatic", "continuous"):
        lim = ""
        if lower is not None:
            lim += f' lower="{_f(lower)}" upper="{_f(upper)}"'
        out += f'    <limit{lim} effort="{_f(effort)}" velocity="{_f(velocity)}"/>\n'
        if damping is not None:
            out += f'    <dynamics damping="{_f(damping)}" friction="0"/>\n'
    return out + "  </joint>\n"


def arm_link_masses() -> np.ndarray:
    """Masses of iiwa_link_0..iiwa_link_7 (kg, (8,)): the published 23.9 kg split by cylinder volume."""
    volumes = np.array([r * r * h for r, h in zip(ARM_RADII, ARM_OFFSETS)])
    return ARM_MASS * volumes / volumes.sum()


def urdf_text(pen_length: float | None = None, *, mount_height: float = MOUNT_HEIGHT,
              mount_xy: tuple[float, float] = MOUNT_XY, lift: tuple[float, float] | None = None) -> str:
    """The URDF of the iiwa 7 R800 on the holonomic base with a pen of ``pen_length`` (m);
    ``lift`` = (ZMIN, ZMAX) m puts the arm on a prismatic joint ``arm_lift`` with that travel
    above the stock mount (robot.lift)."""
    pen_length = tolerances.PEN_LENGTH if pen_length is None else float(pen_length)
    if not (HOLDER_LENGTH + 2 * TIP_RADIUS < pen_length <= 0.5):
        raise UsageError(f"pen length {pen_length} m is out of range: give a value in "
                         f"({HOLDER_LENGTH + 2 * TIP_RADIUS:.3f}, 0.5] m")
    out = ['<?xml version="1.0"?>\n',
           f'<!-- KUKA LBR iiwa 7 R800 on a Clearpath-Ridgeback-sized holonomic base, pen length '
           f'{_f(pen_length)} m.\n     Generated by ssk_cli.robot.model.urdf_text(); sources in '
           f'assets/robots/README.md. Do not edit by hand. -->\n',
           f'<robot name="{ROBOT_NAME}">\n',
           '  <material name="base_grey"><color rgba="0.25 0.25 0.28 1"/></material>\n',
           '  <material name="riser_grey"><color rgba="0.55 0.55 0.58 1"/></material>\n',
           '  <material name="kuka_orange"><color rgba="1.0 0.42 0.0 1"/></material>\n',
           '  <material name="kuka_white"><color rgba="0.92 0.92 0.92 1"/></material>\n',
           '  <material name="pen_black"><color rgba="0.05 0.05 0.05 1"/></material>\n',
           '  <link name="world"/>\n']
    out += _base_links(mount_height, mount_xy, lift)
    out += _arm_links()
    out += _pen_links(pen_length)
    out.append("</robot>\n")
    return "".join(out)


def _base_links(mount_height: float, mount_xy, lift) -> list[str]:
    """URDF of the holonomic base (two prismatic joints and a yaw joint, tiny carriages between
    them), its riser up to ``mount_height`` m at ``mount_xy``, and the arm's mount (fixed, or the
    ``lift`` prismatic joint)."""
    out = []
    length, width = BASE_FOOTPRINT
    tiny = (1e-4, 1e-4, 1e-4)
    out.append(_link("base_x_link", mass=0.01, inertia=tiny))
    out.append(_link("base_y_link", mass=0.01, inertia=tiny))
    out.append(_joint("base_x", "prismatic", "world", "base_x_link", (0, 0, 0), (1, 0, 0),
                      lower=-100.0, upper=100.0, effort=2000.0, velocity=BASE_VELOCITY))
    out.append(_joint("base_y", "prismatic", "base_x_link", "base_y_link", (0, 0, 0), (0, 1, 0),
                      lower=-100.0, upper=100.0, effort=2000.0, velocity=BASE_VELOCITY))
    body_h = BASE_TOP - BASE_CLEARANCE
    body_centre = (0.0, 0.0, BASE_CLEARANCE + body_h / 2.0)
    body_size = (length, width, body_h)
    out.append(_link(BASE_LINK, mass=BASE_MASS, com=body_centre, inertia=_box_inertia(BASE_MASS, body_size),
                     geometry=f'<box size="{_vec(body_size)}"/>', origin=body_centre, material="base_grey"))
    out.append(_joint("base_yaw", "continuous", "base_y_link", BASE_LINK, (0, 0, 0), (0, 0, 1),
                      effort=2000.0, velocity=BASE_YAW_VELOCITY))
    riser_h = mount_height - BASE_TOP
    if riser_h < 0.0:
        raise UsageError(f"mount height {mount_height} m is below the base top {BASE_TOP} m")
    riser_size = (RISER_SIZE, RISER_SIZE, max(riser_h, 1e-3))
    riser_centre = (0.0, 0.0, riser_h / 2.0)
    out.append(_link("arm_riser", mass=RISER_MASS, com=riser_centre, inertia=_box_inertia(RISER_MASS, riser_size),
                     geometry=f'<box size="{_vec(riser_size)}"/>', origin=riser_centre, material="riser_grey"))
    out.append(_joint("riser_mount", "fixed", BASE_LINK, "arm_riser", (mount_xy[0], mount_xy[1], BASE_TOP)))
    if lift is None:
        out.append(_joint("arm_mount", "fixed", "arm_riser", "iiwa_link_0", (0, 0, riser_h)))
    else:
        out.append(_joint(LIFT_JOINT, "prismatic", "arm_riser", "iiwa_link_0", (0, 0, riser_h), (0, 0, 1),
                          lower=lift[0], upper=lift[1], effort=5000.0, velocity=LIFT_VELOCITY))
    return out


def _arm_links() -> list[str]:
    """URDF of the iiwa's links and joints up to the flange."""
    out = []
    # the arm: link_i spans from joint i's frame to joint i+1's frame along z (at q = 0)
    masses = arm_link_masses()
    for i in range(8):
        h, r, m = ARM_OFFSETS[i], ARM_RADII[i], masses[i]
        centre = (0.0, 0.0, h / 2.0)
        mat = "kuka_white" if i in (0, 7) else "kuka_orange"
        name = f"iiwa_link_{i}"
        bottom, top = ARM_COLLISION_TRIM[i]
        out.append(_link(name, mass=m, com=centre, inertia=_cyl_inertia(m, r, h),
                         geometry=f'<cylinder radius="{_f(r)}" length="{_f(h)}"/>', origin=centre,
                         material=mat, collision=f'<cylinder radius="{_f(r)}" length="{_f(h - bottom - top)}"/>',
                         collision_origin=(0.0, 0.0, bottom + (h - bottom - top) / 2.0)))
        if i < 7:
            out.append(_joint(ARM_JOINTS[i], "revolute", name, f"iiwa_link_{i + 1}", (0, 0, h), ARM_AXES[i],
                              lower=JOINT_LOWER[i], upper=JOINT_UPPER[i], effort=JOINT_TORQUE_LIMITS[i],
                              velocity=JOINT_VELOCITY_LIMITS[i], damping=0.5))
    out.append(_link(FLANGE_LINK, mass=1e-3, inertia=(1e-7, 1e-7, 1e-7)))
    out.append(_joint("iiwa_joint_ee", "fixed", "iiwa_link_7", FLANGE_LINK, (0, 0, ARM_OFFSETS[7])))
    return out


def _pen_links(pen_length: float) -> list[str]:
    """URDF of the pen holder on the flange and the pen; the tip link's frame at the pen tip."""
    out = []
    holder_c = (0.0, 0.0, HOLDER_LENGTH / 2.0)
    out.append(_link("pen_holder", mass=HOLDER_MASS, com=holder_c,
                     inertia=_cyl_inertia(HOLDER_MASS, HOLDER_RADIUS, HOLDER_LENGTH),
                     geometry=f'<cylinder radius="{_f(HOLDER_RADIUS)}" length="{_f(HOLDER_LENGTH)}"/>',
                     origin=holder_c, material="kuka_white",
                     collision=f'<cylinder radius="{_f(HOLDER_RADIUS)}" length="{_f(HOLDER_LENGTH - 0.003)}"/>',
                     collision_origin=(0.0, 0.0, 0.003 + (HOLDER_LENGTH - 0.003) / 2.0)))
    out.append(_joint("pen_holder_mount", "fixed", FLANGE_LINK, "pen_holder", (0, 0, 0)))
    pen_body = pen_length - HOLDER_LENGTH - 2.0 * TIP_RADIUS     # pen shaft clear of the tip sphere
    pen_c = (0.0, 0.0, HOLDER_LENGTH + pen_body / 2.0)
    out.append(_link("pen", mass=PEN_MASS, com=pen_c, inertia=_cyl_inertia(PEN_MASS, PEN_RADIUS, pen_body),
                     geometry=f'<cylinder radius="{_f(PEN_RADIUS)}" length="{_f(pen_body)}"/>', origin=pen_c,
                     material="pen_black"))
    out.append(_joint("pen_mount", "fixed", "pen_holder", "pen", (0, 0, 0)))
    tip_c = (0.0, 0.0, -TIP_RADIUS)     # sphere behind the tip point: its front touches first
    out.append(_link(TIP_LINK, mass=1e-3, com=tip_c, inertia=(1e-8, 1e-8, 1e-8),
                     geometry=f'<sphere radius="{_f(TIP_RADIUS)}"/>', origin=tip_c, material="pen_black"))
    out.append(_joint("pen_tip_joint", "fixed", "pen", TIP_LINK, (0, 0, pen_length)))
    return out


def urdf_path(pen_length: float | None = None, urdf: str | os.PathLike | None = None) -> Path:
    """The URDF file to load: ``urdf`` if given, the shipped default, or a cached pen-length variant."""
    if urdf is not None and str(urdf) != ROBOT_NAME:
        from . import cell as C

        if str(urdf) in C._EMBEDDED:                # an artifact's copy of its robot (robot.embedded)
            return C.cached(urdf).urdf
        path = Path(urdf)
        if not path.is_file():
            raise InputError(f"robot {path} does not exist; give a cell file (.toml) or a URDF (.urdf)")
        if path.suffix.lower() == ".toml":          # a cell file: the URDF it names (robot.cell)
            from .cell import resolve

            path = resolve(path).urdf
        if pen_length is not None:
            raise UsageError("`pen_length` applies only to the built-in robot; put the pen in your URDF "
                             "and name its tip link with `tip`")
        return path
    if pen_length is None or abs(float(pen_length) - tolerances.PEN_LENGTH) < 1e-12:
        return DEFAULT_URDF
    text = urdf_text(pen_length)
    from . import cache

    return cache.store_text(f"robots/iiwa7_ridgeback_pen{float(pen_length) * 1000:.3f}mm.urdf", text)


def robot_name(urdf: str | os.PathLike | None = None) -> str:
    """What artifacts record as ``robot``: the built-in name, else the cell file's or URDF's path."""
    return ROBOT_NAME if urdf is None or str(urdf) == ROBOT_NAME else str(Path(urdf).resolve())


# ----------------------------------------------------------------------------------------
# pybullet helpers
@dataclass
class RobotHandle:
    """A robot loaded in a pybullet client (indices are pybullet joint/link indices)."""

    body: int
    arm_joints: tuple[int, ...]
    base_joints: tuple[int, ...]
    tip_link: int
    lower: np.ndarray              # rad, arm joint lower limits
    upper: np.ndarray              # rad
    velocity_limits: np.ndarray    # rad/s
    torque_limits: np.ndarray      # N m
    urdf: Path
    joint_names: tuple[str, ...] = ()
    lift_joint: int = -1           # pybullet index of the lift joint (robot.lift); -1 = no lift
    rest: np.ndarray | None = None  # (n,) rad, the cell's drawing posture
    tuck: np.ndarray | None = None  # (n,) rad, the cell's posture for base moves (its rest if none)


def load_robot(client_id: int, *, urdf: str | os.PathLike | None = None, pen_length: float | None = None,
               tip: str | None = TIP_LINK, base_pose=(0.0, 0.0, 0.0), flags: int | None = None) -> RobotHandle:
    """Load the robot (fixed ``world`` root) into pybullet client ``client_id``; set its base pose."""
    import pybullet as p

    from .cell import cached

    path = urdf_path(pen_length, urdf)
    cell = cached(urdf, tip)
    tip = cell.tip
    chain_order = cell.arm_joints
    chain_names = set(chain_order)
    kwargs = {"useFixedBase": True, "physicsClientId": client_id}
    if flags is not None:
        kwargs["flags"] = flags
    try:
        body = p.loadURDF(str(path), **kwargs)
    except p.error as exc:
        raise InputError(f"pybullet cannot load the URDF {path} ({exc}); check that it is valid URDF") from None
    names, base, movable, tip_index = [], {}, [], None
    limits = []
    for j in range(p.getNumJoints(body, physicsClientId=client_id)):
        info = p.getJointInfo(body, j, physicsClientId=client_id)
        name, kind, link = info[1].decode(), info[2], info[12].decode()
        if link == tip:
            tip_index = j
        if kind == p.JOINT_FIXED:
            continue
        if name in BASE_JOINTS:
            base[name] = j
        elif name == cell.lift_joint:
            base[LIFT_JOINT] = j
        elif name in chain_names:         # off-chain joints (fingers, ...) stay where they are
            movable.append(j)
            names.append(name)
            limits.append((info[8], info[9], info[11], info[10]))
    if tip_index is None:
        raise InputError(f"the robot {path} has no link named '{tip}'; name the pen-tip link with `tip`")
    if not movable:
        raise InputError(f"the robot {path} has no movable arm joint")
    order = sorted(range(len(names)), key=lambda i: chain_order.index(names[i]))   # chain order
    movable, names, limits = [movable[i] for i in order], [names[i] for i in order], [limits[i] for i in order]
    lim = np.array(limits, dtype=float)
    lower, upper = lim[:, 0], lim[:, 1]
    unlimited = upper < lower                 # pybullet reports continuous joints as (0, -1)
    lower[unlimited], upper[unlimited] = -math.pi, math.pi
    handle = RobotHandle(body=body, arm_joints=tuple(movable),
                         base_joints=tuple(base[n] for n in BASE_JOINTS if n in base), tip_link=tip_index,
                         lower=lower, upper=upper, velocity_limits=lim[:, 2], torque_limits=lim[:, 3],
                         urdf=path, joint_names=tuple(names), lift_joint=base.get(LIFT_JOINT, -1))
    set_base(handle, client_id, base_pose)
    handle.rest = np.array(cell.home, dtype=float)
    handle.tuck = handle.rest.copy() if cell.tuck is None else np.array(cell.tuck, dtype=float)
    set_arm(handle, client_id, handle.rest)
    return handle


def set_base(handle: RobotHandle, client: int, base_pose) -> None:
    """Put the base at ``(x, y, yaw)`` (m, m, rad) in the world, by resetting the base joints."""
    import pybullet as p

    x, y, yaw = (float(v) for v in base_pose)
    if len(handle.base_joints) == 3:
        for j, v in zip(handle.base_joints, (x, y, yaw)):
            p.resetJointState(handle.body, j, v, 0.0, physicsClientId=client)
    else:
        quat = p.getQuaternionFromEuler([0.0, 0.0, yaw])
        p.resetBasePositionAndOrientation(handle.body, [x, y, 0.0], quat, physicsClientId=client)


def set_arm(handle: RobotHandle, client: int, q) -> None:
    """Reset the arm joints to ``q`` (rad, (n_arm,))."""
    import pybullet as p

    q = np.asarray(q, dtype=float).reshape(-1)
    if len(q) != len(handle.arm_joints):
        raise UsageError(f"the arm has {len(handle.arm_joints)} joints, got {len(q)} values")
    for j, v in zip(handle.arm_joints, q.tolist()):
        p.resetJointState(handle.body, j, v, 0.0, physicsClientId=client)


def tip_pose(handle: RobotHandle, client: int) -> tuple[np.ndarray, np.ndarray]:
    """World pose of the tip link frame: position (3,) m and quaternion (4,) (x, y, z, w)."""
    import pybullet as p

    state = p.getLinkState(handle.body, handle.tip_link, computeForwardKinematics=True,
                           physicsClientId=client)
    return np.array(state[4], dtype=float), np.array(state[5], dtype=float)
