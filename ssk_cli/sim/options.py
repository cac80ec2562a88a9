"""The options of ``ssk simulate`` (:func:`ssk_cli.sim.run.simulate`), declared once.

Each field is one option: its default (from :mod:`ssk_cli.tolerances`), unit, help text and
check; the CLI's ``simulate`` command is generated from it and the run's provenance records it
(see :mod:`ssk_cli.options`). What is not a knob but an input — the true wall, the robot's
URDF, gains overrides, a full :class:`~ssk_cli.sim.scan.Sensor` — stays a keyword of
``simulate``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import tolerances as T
from ..options import Options, option, parse_numbers, parse_pair
from ..robot.model import SENSOR_POSE

def check_odometry(base_error, name: str = "base_error") -> None:
    """UsageError unless ``base_error`` (σ_xy m, σ_yaw deg) is odometry's: at most
    BASE_ERROR_MAX_XY m and BASE_ERROR_MAX_YAW degrees (``simulate`` and ``localize`` share it;
    ``name`` is the option's, for the message)."""
    from ..errors import UsageError

    xy, yaw = base_error
    if xy > T.BASE_ERROR_MAX_XY or yaw > T.BASE_ERROR_MAX_YAW:
        raise UsageError(f"`{name}` {xy:g},{yaw:g}: odometry errors are at most {T.BASE_ERROR_MAX_XY:g} m and "
                         f"{T.BASE_ERROR_MAX_YAW:g} degrees (standard deviations); a base that far off its plan "
                         "needs a new plan")


def check_sensor_pose(sensor_pose) -> None:
    """UsageError unless ``sensor_pose`` (x, y, z m, roll, pitch, yaw rad; None passes) is a sensor
    on the robot: offsets within SENSOR_POSE_MAX_OFFSET m, angles within SENSOR_POSE_MAX_ANGLE rad
    (``simulate`` and ``localize`` share it)."""
    from ..errors import UsageError

    if sensor_pose is None:
        return
    offset, angle = max(abs(v) for v in sensor_pose[:3]), max(abs(v) for v in sensor_pose[3:])
    if offset > T.SENSOR_POSE_MAX_OFFSET:
        raise UsageError(f"`sensor_pose` puts the sensor {offset:g} m from the base; a sensor on the robot is "
                         f"within {T.SENSOR_POSE_MAX_OFFSET:g} m (x,y,z in metres)")
    if angle > T.SENSOR_POSE_MAX_ANGLE:
        raise UsageError(f"`sensor_pose` angles are radians within ±{T.SENSOR_POSE_MAX_ANGLE:g}, got {angle:g}")


#: the controllers ``simulate`` runs
CONTROLLERS = ("impedance", "position")


@dataclass(frozen=True)
class SimOptions(Options):
    """How ``ssk simulate`` draws a plan: controller, force, speed, the wall's error, localisation, rate."""

    controller: str = option(
        "impedance", "impedance: Cartesian impedance in torque mode (paper §VII); position: the naive baseline (IK "
        "joint targets pressed into the model wall); default impedance", flag="--controller",
        metavar="impedance|position", choices=CONTROLLERS)
    force_feedback: bool = option(
        True, "impedance: also track the target force with an integral term on the measured contact force, so "
        "model error does not change it (beyond the paper); --no-force-feedback = Eq. 7 alone; default on",
        flag="--force-feedback/--no-force-feedback")
    force: float = option(
        T.PEN_FORCE, f"target pen force, newtons (= k_z * gamma_z, Eq. 7), at most {T.SIM_MAX_FORCE:g}; default "
        f"{T.PEN_FORCE:g}", flag="--force", metavar="N", low=T.SIM_MIN_FORCE, high=T.SIM_MAX_FORCE)
    speed: float | None = option(
        None, f"pen speed along the path, m/s, at most {T.SIM_MAX_SPEED:g}; default: the plan's drawing speed "
        f"('ssk cover --speed', {T.DRAW_SPEED:g} for older plans)", flag="--speed", metavar="M/S",
        low=T.SIM_MIN_SPEED, high=T.SIM_MAX_SPEED)
    offset: float = option(
        T.SIM_OFFSET, "gamma_z: depth of the virtual target beyond the modelled surface, metres (Eq. 7); larger "
        f"tolerates larger model error; default {T.SIM_OFFSET:g}", flag="--offset", metavar="M",
        low=T.SIM_MIN_OFFSET, high=T.SIM_MAX_OFFSET)
    perturb: float = option(
        0.0, "draw on the model moved along its normals by a smooth random field of this largest amplitude, "
        "metres (seeded by --seed); default 0 = the model", flag="--perturb", metavar="M", low=0.0)
    base_error: tuple[float, float] = option(
        (0.0, 0.0), "stop each base visit off its plan as odometry would: standard deviations of the error in x "
        "and y (metres) and yaw (degrees), drawn per visit from --seed; default 0,0 = none", flag="--base-error",
        metavar="XY,YAW", low=0.0, parse=parse_pair("base_error", "XY,YAW"))
    localize: bool = option(
        True, "at each base visit re-register the base against the wall model from a simulated scan (sensor on "
        "the robot, see docs/real-robot.md) and draw from that pose; --no-localize = trust odometry; default on",
        flag="--localize/--no-localize")
    sensor_pose: tuple[float, float, float, float, float, float] | None = option(
        None, "the wall scanner's pose in the base frame, metres and radians (R = Rz(yaw) Ry(pitch) Rx(roll), "
        "pitch > 0 looks down); default the robot model's mast scanner ("
        + ",".join(f"{v:g}" for v in SENSOR_POSE) + ")", flag="--sensor-pose", metavar="X,Y,Z,ROLL,PITCH,YAW",
        parse=parse_numbers("sensor_pose", 6, "X,Y,Z,ROLL,PITCH,YAW"))
    rate: float = option(
        T.SIM_RATE, f"physics and control rate, Hz, {T.SIM_RATE_RANGE[0]:g}..{T.SIM_RATE_RANGE[1]:g}; default "
        f"{T.SIM_RATE:g} (measured: below 400 Hz the pen bounces off; 500 Hz is twice as fast and holds a flat "
        "wall but loses contact on a 5 cm-bumpy one)", flag="--rate", metavar="HZ",
        low=T.SIM_RATE_RANGE[0], high=T.SIM_RATE_RANGE[1])
    gui: bool = option(False, "show the pybullet GUI when a display exists (else DIRECT)", flag="--gui")
    from_run: int = option(
        0, "resume at row N of the plan's sequence (0-based; an interrupted run names its row); default 0",
        flag="--from-run", metavar="N", low=0)
    workers: int = option(
        T.SIM_WORKERS, "processes drawing base visits in parallel (the run is the same for any number); default "
        f"{T.SIM_WORKERS}", flag="--workers", metavar="N", low=1, high=64)
    cluster: str | None = option(
        None, "draw the base visits on the Dask distributed cluster whose scheduler is at ADDRESS "
        "(tcp://host:8786); the run is the same as on the local cores; default: local cores (--workers)",
        flag="--cluster", metavar="ADDRESS")
    session: int | None = option(
        None, "draw only work session K of a plan made with 'ssk cover --shift' (0-based); its first visit starts "
        "from a base driven back to the wall: for K >= 1 it stands off its plan by --repark-error and is "
        "re-localised from a scan before drawing (with --localize); default the whole plan", flag="--session",
        metavar="K", low=0, high=1e6)
    repark_error: tuple[float, float] = option(
        T.REPARK_ERROR, "how far off its plan a base parked at the wall again after a shift boundary stands "
        "(the first visit of every session after the first): standard deviations in x and y (metres) and yaw "
        f"(degrees), drawn from --seed, re-localised before drawing; default {T.REPARK_ERROR[0]:g},"
        f"{T.REPARK_ERROR[1]:g} (an operator parking on floor marks); 0,0 = back exactly on the plan",
        flag="--repark-error", metavar="XY,YAW", low=0.0, parse=parse_pair("repark_error", "XY,YAW"))
    verify_ik: bool = option(
        True, "IK-check every pose before simulating (--no-check skips it); default on", flag="--check/--no-check")
    # the Python API's own knob (no flag)
    clearance: float | None = option(
        None, "pen-up distance above the model, m; default: the plan's pen_lift (a plan without one gets the "
        "standoff + the wall's deviation from the model)", low=0.0, low_open=True, high=T.SIM_MAX_OFFSET)

    def check_together(self) -> None:
        """Odometry errors and a sensor mount a robot can have (beyond them a run is meaningless)."""
        check_odometry(self.base_error)
        check_odometry(self.repark_error, "repark_error")
        check_sensor_pose(self.sensor_pose)

    def sensor(self, sensor=None):
        """The scanner to localise with: ``sensor`` (default: the robot model's) with ``sensor_pose``
        as its mount when given."""
        from dataclasses import replace

        from .scan import Sensor

        sensor = sensor if sensor is not None else Sensor()
        return sensor if self.sensor_pose is None else replace(sensor, pose=tuple(self.sensor_pose))

    def draw_speed(self, plan) -> float:
        """The drawing speed, m/s: ``speed``, else the plan's ``draw_speed`` (DRAW_SPEED for a plan without one)."""
        if self.speed is not None:
            return float(self.speed)
        return float(plan.draw_speed) if plan.draw_speed > 0 else T.DRAW_SPEED


@dataclass(frozen=True)
class LocalizeOptions(Options):
    """How ``ssk localize`` registers a scan: the scanner's mount and how far odometry may have left the base."""

    sensor_pose: tuple[float, float, float, float, float, float] | None = option(
        None, "the wall scanner's pose in the base frame, metres and radians (R = Rz(yaw) Ry(pitch) Rx(roll), "
        "pitch > 0 looks down); default the robot cell's [scanner] pose (docs/robot.md)", flag="--sensor-pose",
        metavar="X,Y,Z,ROLL,PITCH,YAW", parse=parse_numbers("sensor_pose", 6, "X,Y,Z,ROLL,PITCH,YAW"))
    base_error: tuple[float, float] = option(
        T.LOCALIZE_ODOMETRY, "how far odometry may have left the base from its plan: standard deviations in x and "
        "y (metres) and yaw (degrees); the scan is refused if it matches the wall equally well elsewhere within "
        "twice that; default " + ",".join(f"{v:g}" for v in T.LOCALIZE_ODOMETRY), flag="--base-error",
        metavar="XY,YAW", low=0.0, low_open=True, parse=parse_pair("base_error", "XY,YAW"))

    def check_together(self) -> None:
        """The same bounds as ``simulate``'s (:func:`check_odometry`, :func:`check_sensor_pose`)."""
        check_odometry(self.base_error)
        check_sensor_pose(self.sensor_pose)

    def mount(self, scanner_pose) -> tuple[float, ...]:
        """The sensor's mount: ``sensor_pose``, else ``scanner_pose`` (the robot cell's)."""
        return tuple(float(v) for v in (self.sensor_pose if self.sensor_pose is not None else scanner_pose))
