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
def draw_base_errors(visits: int, sigma_xy, sigma_yaw_deg, seed: int) -> np.ndarray:
    """Odometry errors (visits, 3) = (dx m, dy m, dyaw rad), independent normal per visit, from
    ``seed``; ``sigma_xy`` m and ``sigma_yaw_deg`` deg are scalars or (visits,) per visit (the same
    draws scaled: a visit's error does not depend on the others' sigmas)."""
    rng = np.random.default_rng([int(seed), 16])
    out = np.zeros((visits, 3))
    sxy = np.broadcast_to(np.asarray(sigma_xy, float), (visits,))
    syaw = np.broadcast_to(np.asarray(sigma_yaw_deg, float), (visits,))
    out[:, :2] = rng.standard_normal((visits, 2)) * sxy[:, None]
    out[:, 2] = np.radians(rng.standard_normal(visits) * syaw)
    return out


def resumed_visits(plan) -> np.ndarray:
    """(R,) the visits that open a work session after a shift boundary (``cover --shift``): the
    base was driven away overnight and parked at the wall again before them. A one-session plan
    (``session_plan``, ``plan.session`` = K) has it at its first visit when K >= 1; a whole plan
    with ``visit_session`` at the first visit of each session but the first; else none."""
    session = getattr(plan, "session", -1)
    if session is not None and session >= 1:
        return np.array([0], dtype=np.int64)
    vs = getattr(plan, "visit_session", None)
    if vs is None or len(vs) < 2:
        return np.zeros(0, dtype=np.int64)
    vs = np.asarray(vs)
    return (np.flatnonzero(vs[1:] != vs[:-1]) + 1).astype(np.int64)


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
                sensor: Sensor | None = None, warn=None, resumed=(), repark_error=(0.0, 0.0)) -> Visits:
    """Each visit's true base pose (the plan's, off by ``base_error`` = (σ_xy m, σ_yaw deg) drawn
    per visit from ``seed``) and the pose the robot believes: the plan's (odometry) without
    ``localize``, else the registration of a simulated scan of ``wall`` (an ssk Surface: the wall
    as it really is) to the plan's model wall. ``warn(message)`` is told of unconstrained
    directions; a refused scan raises LocalizationError. Without base error (the base stands
    exactly on its plan) the registration still runs and is reported (``registered``), but the
    robot keeps the plan's pose: there is nothing to correct, and on a wall that differs from its
    model (``--perturb``) the registration is biased by the difference (millimetres for
    centimetres of smooth model error), which would move the drawing for nothing. A refusal
    there is only warned about, an unconstrained direction only counted. The visits ``resumed``
    (:func:`resumed_visits`: a session's first after the base was driven away) stand off their plan
    by ``repark_error`` (σ_xy m, σ_yaw deg) where that is larger than ``base_error``, and are
    re-localised from it like any visit with base error."""
    sensor = sensor or Sensor()
    planned = np.asarray(plan.base_pose, float)
    sigma = np.tile(np.asarray(base_error, float), (len(planned), 1))
    resumed = np.asarray(resumed, dtype=np.int64)
    if resumed.size:
        sigma[resumed] = np.maximum(sigma[resumed], np.asarray(repark_error, float))
    true = planned + draw_base_errors(len(planned), sigma[:, 0], sigma[:, 1], seed)
    believed = planned.copy()
    registered = planned.copy()
    results = [None] * len(planned)
    draws = [j for j in range(len(planned)) if len(plan.runs_of_base(j))]
    if not localize or not draws:
        return Visits(true=true, believed=believed, results=results)
    reach = float(sensor.range[1]) + float(np.linalg.norm(sensor.pose[:2]))
    V, F = wall_in_range(np.asarray(wall.vertices, float), np.asarray(wall.faces, np.int64),
                          true[draws, :2], reach)
    from ..robot.bullet import fit_to_pybullet

    V, F = fit_to_pybullet(V, F)      # a wall over pybullet's caps is decimated for the ray caster
    model = WallModel(plan.poses.surface.vertices, plan.poses.surface.faces)
    rng = np.random.default_rng([int(seed), 17])
    with Scanner(V, F) as scanner:
        for j in draws:
            exact = not (sigma[j, 0] > 0 or sigma[j, 1] > 0)
            points = scanner.scan(true[j], sensor, rng)
            try:
                loc = register(points, model, planned[j], sensor.pose,
                               odometry=T.LOCALIZE_ODOMETRY if exact else tuple(sigma[j]))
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
