"""Base visits with odometry error, and their re-localisation for ``simulate``.

A base stops a few centimetres and a degree or two from where it was sent
(:func:`draw_base_errors`). :func:`plan_visits` gives each visit's true pose and the pose the
robot believes — the plan's (odometry), or the registration (:mod:`.registration`) of a
simulated scan (:mod:`.scan`) of the wall — from which each visit's arm targets are
re-expressed (:func:`correction`, :func:`move_poses`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import tolerances as T
from ..errors import LocalizationError
from .registration import WallModel, register
from .scan import Scanner, Sensor, base_matrix, wall_in_range


# ----------------------------------------------------------------------------------------
# base error and the correction of a visit's targets
def draw_base_errors(visits: int, sigma_xy: float, sigma_yaw_deg: float, seed: int) -> np.ndarray:
    """Odometry errors (visits, 3) = (dx m, dy m, dyaw rad), independent normal per visit, from ``seed``."""
    rng = np.random.default_rng([int(seed), 16])
    out = np.zeros((visits, 3))
    out[:, :2] = rng.normal(0.0, float(sigma_xy), (visits, 2))
    out[:, 2] = np.radians(rng.normal(0.0, float(sigma_yaw_deg), visits))
    return out


def correction(true_pose, believed_pose) -> np.ndarray:
    """4×4 world transform T(true)·T(believed)⁻¹: where a target the robot computes from where it
    believes it is ends up in the world when it really stands at ``true_pose``."""
    return base_matrix(true_pose) @ np.linalg.inv(base_matrix(believed_pose))


def move_poses(C: np.ndarray, position: np.ndarray, normal: np.ndarray, quaternion: np.ndarray):
    """Positions (n, 3), normals (n, 3) and pen quaternions (n, 4) moved by the 4×4 rigid transform C."""
    from ..geometry import matrix_to_quat, quat_multiply

    R = C[:3, :3]
    q = matrix_to_quat(R)
    return position @ R.T + C[:3, 3], normal @ R.T, quat_multiply(q, quaternion)


@dataclass
class Visits:
    """Where the base really stands at each visit and where the robot believes it stands:
    ``true`` (J, 3) and ``believed`` (J, 3) = (x, y, yaw); ``results`` the registration of each
    visit that draws (None where it was not localised), ``registered`` its pose (the plan's where none)."""

    true: np.ndarray
    believed: np.ndarray
    results: list
    registered: np.ndarray | None = None     # (J, 3) what each visit's scan registered to (the plan's pose: none)

    def correction(self, j: int) -> np.ndarray:
        """4×4 world transform applied to visit j's planned targets (identity without error)."""
        return correction(self.true[j], self.believed[j])


def plan_visits(plan, wall, *, base_error=(0.0, 0.0), localize: bool = True, seed: int = 0,
                sensor: Sensor | None = None, warn=None) -> Visits:
    """Each visit's true base pose (the plan's, off by ``base_error`` = (σ_xy m, σ_yaw deg) drawn
    per visit from ``seed``) and the pose the robot believes: the plan's (odometry) without
    ``localize``, else the registration of a simulated scan of ``wall`` (an ssk Surface: the wall
    as it really is) to the plan's model wall. ``warn(message)`` is told of unconstrained
    directions; a refused scan raises LocalizationError. Without base error (the base stands
    exactly on its plan) the registration still runs and is reported (``registered``), but the
    robot keeps the plan's pose: there is nothing to correct, and on a wall that differs from its
    model (``--perturb``) the registration is biased by the difference (millimetres for
    centimetres of smooth model error), which would move the drawing for nothing. A refusal
    there is only warned about, an unconstrained direction only counted.""" 
    sensor = sensor or Sensor()
    planned = np.asarray(plan.base_pose, float)
    true = planned + draw_base_errors(len(planned), base_error[0], base_error[1], seed)
    believed = planned.copy()
    registered = planned.copy()
    results = [None] * len(planned)
    draws = [j for j in range(len(planned)) if len(plan.runs_of_base(j))]
    exact = not (base_error[0] > 0 or base_error[1] > 0)
    if not localize or not draws:
        return Visits(true=true, believed=believed, results=results)
    reach = float(sensor.range[1]) + float(np.linalg.norm(sensor.pose[:2]))
    V, F = wall_in_range(np.asarray(wall.vertices, float), np.asarray(wall.faces, np.int64),
                          true[draws, :2], reach)
    from ..robot.bullet import PYBULLET_MAX_INDICES, PYBULLET_MAX_VERTICES

    if len(V) > PYBULLET_MAX_VERTICES or F.size > PYBULLET_MAX_INDICES:
        if exact:        # nothing to correct: the report is skipped, the run is the same
            if warn is not None:
                warn(f"the wall in the sensor's range has {len(V):,} vertices, more than pybullet's ray caster "
                     "holds: the base visits were not re-registered (there is no base error to correct)")
            return Visits(true=true, believed=believed, results=results)
        from ..errors import SimulationError

        raise SimulationError(f"the wall in the sensor's range has {len(V):,} vertices and {len(F):,} faces, more "
                              f"than pybullet's ray caster holds ({PYBULLET_MAX_VERTICES:,} vertices): make the "
                              "surface coarser (e.g. 'ssk surface SCAN --voxel 0.01') or simulate with "
                              "`no_localize`")
    model = WallModel(plan.poses.surface.vertices, plan.poses.surface.faces)
    rng = np.random.default_rng([int(seed), 17])
    with Scanner(V, F) as scanner:
        for j in draws:
            points = scanner.scan(true[j], sensor, rng)
            try:
                loc = register(points, model, planned[j], sensor.pose,
                               odometry=T.LOCALIZE_ODOMETRY if exact else tuple(base_error))
            except LocalizationError as exc:
                if exact:
                    if warn is not None:
                        warn(f"base visit {j} not localised: {exc}")
                    continue
                raise LocalizationError(f"base visit {j}: {exc}; or simulate with `no_localize`") from None
            if not loc.constrained.all() and warn is not None and not exact:
                warn(f"base visit {j}: the scan does not constrain {loc.describe_unconstrained()}; the base pose "
                     "keeps odometry's value there (uncorrected)")
            for note in loc.notes if warn is not None and not exact else ():
                warn(f"base visit {j}: {note}")
            registered[j], results[j] = loc.pose, loc
            if not exact:
                believed[j] = loc.pose
    return Visits(true=true, believed=believed, results=results, registered=registered)
