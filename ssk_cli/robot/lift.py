"""A vertical lift under the arm: travel ZMIN..ZMAX metres above the stock mount (``--lift``).

The lift is a prismatic joint, ``arm_lift``, between the riser and the arm's first link; it
exists only when a lift is asked for (:func:`lift_urdf_text`). It is held still while the arm
draws, so for the kinematics it is a vertical shift of the arm: the IK of a pen target from a
base pose (x, y, yaw, lift) is the stock arm's IK of the target ``lift`` metres lower
(:func:`solve_lifted`); ``robot.ik`` reads the joint as fixed at 0.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import UsageError
from . import ik, model

LIFT_JOINT = model.LIFT_JOINT
#: m/s, the built-in lift's travel speed (a cell names its own: Cell.lift_speed)
LIFT_SPEED = model.LIFT_VELOCITY
#: m, the longest travel accepted (a facade lift: 6 m of travel draws an 8 m wall)
MAX_TRAVEL = 8.0


def check_lift(lift) -> tuple[float, float]:
    """(ZMIN, ZMAX) m as floats, or UsageError for an empty, negative or absurd travel."""
    lo, hi = (float(v) for v in lift)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise UsageError(f"`lift` {lo:g},{hi:g}: give finite metres ZMIN,ZMAX, e.g. `lift` 0,1")
    if lo < 0:
        raise UsageError(f"`lift` {lo:g},{hi:g}: the lift's travel is measured above the stock mount and cannot "
                         f"go below it; give 0 <= ZMIN < ZMAX, e.g. `lift` 0,{max(hi, 1.0):g}")
    if hi <= lo:
        raise UsageError(f"`lift` {lo:g},{hi:g}: the travel is empty (ZMAX must exceed ZMIN); give ZMIN < ZMAX, "
                         f"e.g. `lift` {lo:g},{lo + 1:g}")
    if hi > MAX_TRAVEL:
        raise UsageError(f"`lift` {lo:g},{hi:g}: a lift taller than {MAX_TRAVEL:g} m is not modelled; "
                         f"give ZMAX <= {MAX_TRAVEL:g}")
    return lo, hi


def solve_lifted(base, positions, pen_axes, **options) -> ik.IKResult:
    """:func:`robot.ik.solve_pen_poses` from a base pose (x, y, yaw) or (x, y, yaw, lift): the
    arm raised by ``lift`` m reaches a target as the stock arm reaches it ``lift`` m lower."""
    base = np.asarray(base, dtype=float).reshape(-1)
    lift = float(base[3]) if len(base) > 3 else 0.0
    positions = np.asarray(positions, dtype=float).reshape(-1, 3) - np.array([0.0, 0.0, lift])
    return ik.solve_pen_poses(base[:3], positions, pen_axes, **options)


def lift_urdf_text(lift: tuple[float, float], pen_length: float | None = None) -> str:
    """The default robot's URDF with the ``arm_lift`` prismatic joint of travel ``lift`` (m)."""
    lo, hi = check_lift(lift)
    return model.urdf_text(pen_length, lift=(lo, hi))


def lift_urdf_path(lift: tuple[float, float], pen_length: float | None = None):
    """The lift URDF, written to the cache (``robots/``); returns its path."""
    from . import cache

    lo, hi = check_lift(lift)
    pen = "" if pen_length is None else f"_pen{float(pen_length) * 1000:.3f}mm"
    name = f"robots/iiwa7_ridgeback_lift{lo * 1000:.0f}-{hi * 1000:.0f}mm{pen}.urdf"
    return cache.store_text(name, lift_urdf_text((lo, hi), pen_length))


def lifted_robot(lift: tuple[float, float], urdf=None, pen_length: float | None = None, tip=None) -> str:
    """The URDF (path) of the robot with its lift: the built-in robot's generated lift variant,
    or a cell's own URDF, which must then have the cell's lift joint (UsageError otherwise)."""
    cell = ik.robot_cell(urdf, tip)
    if cell.builtin:
        return str(lift_cell_path(lift, pen_length))
    import xml.etree.ElementTree as ET

    names = {j.get("name") for j in ET.parse(str(cell.urdf)).getroot().findall("joint")}
    if cell.lift_joint not in names:
        raise UsageError(f"`lift`: the robot {cell.source} has no lift joint '{cell.lift_joint}'; add a prismatic "
                         "joint under the arm and name it in the cell's [lift] joint")
    return str(cell.urdf)


def lift_cell_path(lift: tuple[float, float], pen_length: float | None = None):
    """A cell file for the built-in robot on its lift: the built-in cell (postures, scanner, lift
    speed) naming the lift URDF (:func:`lift_urdf_path`), both in the cache; returns its path."""
    import re

    from . import cache
    from .cell import BUILTIN_CELL

    urdf = lift_urdf_path(lift, pen_length)
    text = re.sub(r'(?m)^urdf = ".*"$', f'urdf = "{urdf.name}"', BUILTIN_CELL.read_text())
    return cache.store_text(f"robots/{urdf.stem}.toml", text)
