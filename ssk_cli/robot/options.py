"""The robot options every robot-using command shares (``reach``, ``cover``, ``simulate``,
``localize``, ``export``), declared once: ``--robot PATH`` (a cell file or a URDF) and
``--tip LINK``. A reach map or plan records its robot, so later stages need neither."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import UsageError
from ..options import Options, option


@dataclass(frozen=True)
class RobotOptions(Options):
    """Which robot: ``robot`` None = the one the input artifact records (else the built-in)."""

    robot: str | None = option(
        None, "the robot: a cell file (.toml: URDF, tip, base, lift, speeds, scanner; docs/robot.md) or a URDF "
        "(with --tip; base joints base_x, base_y, base_yaw); default: the robot the input reach map or plan "
        "records, else the built-in iiwa 7 R800 on a Ridgeback-sized base", flag="--robot", metavar="PATH")
    tip: str | None = option(
        None, "the pen-tip link of a URDF (its z axis the pen, pointing out of the tip); default: the cell's "
        "tip, else pen_tip", flag="--tip", metavar="LINK")

    def check_together(self) -> None:
        if self.tip is not None and not self.tip.strip():
            raise UsageError("`tip` must name a link")

    def given(self) -> bool:
        return self.robot is not None or self.tip is not None

    def cell(self, recorded: str | None = None, recorded_tip: str | None = None):
        """The :class:`robot.cell.Cell` these options name, else the recorded robot (an artifact's
        ``robot`` attribute), else the built-in."""
        from .ik import robot_cell

        robot = self.robot if self.robot is not None else (recorded or None)
        tip = self.tip if self.tip is not None else (recorded_tip if self.robot is None else None)
        return robot_cell(robot, tip)
