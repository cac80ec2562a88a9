"""The options of ``ssk reach`` (:class:`ReachOptions`: the knobs of the reach map) and the robot
options every robot-using command shares (:class:`RobotOptions`: ``--robot PATH``, a cell file
or a URDF, and ``--tip LINK``; ``reach``, ``cover``, ``simulate``, ``localize``, ``export``),
each declared once (see :mod:`ssk_cli.options`).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import tolerances as T
from ..errors import UsageError
from ..options import Options, option, parse_pair

#: the tallest height slab (m) a reach map covers: an arm reaches a few metres
MAX_SLAB = 100.0


@dataclass(frozen=True)
class ReachOptions(Options):
    """How ``ssk reach`` grids the arm's workspace and judges a cell reachable."""

    resolution: float = option(
        T.REACH_RESOLUTION, f"grid step of the workspace cells, metres, 0.005..0.5; default {T.REACH_RESOLUTION:g} "
        "(paper VI-B)", flag="--resolution", metavar="M", low=0.005, high=0.5)
    cone_deg: float = option(
        T.REACH_CONE_DEG, "half-angle of the pen-axis cone about horizontal-forward that every cell must reach, "
        f"degrees, 0 to below 90; default {T.REACH_CONE_DEG:g}", flag="--cone", metavar="DEG",
        low=0.0, high=90.0, high_open=True)
    z_range: tuple[float, float] = option(
        T.REACH_Z_RANGE, "height slab of the canvas (world z), metres; default "
        + ",".join(f"{v:g}" for v in T.REACH_Z_RANGE), flag="--z-range", metavar="ZMIN,ZMAX",
        parse=parse_pair("z_range", "ZMIN,ZMAX"))
    safety: float = option(
        T.REACH_SAFETY, f"margin added to the base bounding circle B, metres; default {T.REACH_SAFETY:g}",
        flag="--safety", metavar="M", low=0.0)
    use_cache: bool = option(
        True, "read and store the map in the cache ($SSK_CACHE, else ~/.cache/ssk; set SSK_CACHE to move it); "
        "--no-cache recomputes and does not store; default on", flag="--cache/--no-cache")
    workers: int = option(
        T.REACH_WORKERS, f"worker processes; the result does not depend on it; default {T.REACH_WORKERS}",
        flag="--workers", metavar="N", low=1, high=64)

    def check_together(self) -> None:
        z_min, z_max = self.z_range
        if z_min > z_max:
            raise UsageError(f"`z_range` wants ZMIN,ZMAX with ZMIN <= ZMAX, got {z_min:g},{z_max:g}")
        if z_max - z_min > MAX_SLAB:     # the grid of cells spans the slab: a robot reaches metres, not more
            raise UsageError(f"`z_range` spans {z_max - z_min:.3g} m; a reach map covers a height slab of at most "
                             f"{MAX_SLAB:g} m (an arm reaches a few metres): give the wall's height range")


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

        # a recorded name that is no file (the built-in robot's, or an older map's) is the built-in robot,
        # as robot_of_reach reads it
        named_file = bool(recorded) and str(recorded).lower().endswith((".urdf", ".toml"))
        robot = self.robot if self.robot is not None else (recorded if named_file else None)
        tip = self.tip if self.tip is not None else (recorded_tip if self.robot is None else None)
        return robot_cell(robot, tip)
