"""Inverse kinematics of the pen: position + pen axis (roll about the axis free), many targets at once.

The kinematics come from the URDF itself (:func:`arm_chain` parses its joints' origins and
axes); forward kinematics is numpy, vectorised over targets, and is cross-checked against
pybullet's ``getLinkState`` in the tests. The solver is damped least squares on the 5-D task
(3 position + the 2 rotations that tilt the pen axis), with a null-space pull toward a posture,
joint limits enforced by clamping every step, then several restarts for what is still unsolved.
A solution counts only when FK puts the tip within ``tolerances.IK_POSITION_TOLERANCE`` and the
pen axis within ``tolerances.IK_ANGLE_TOLERANCE_DEG`` with every joint inside its limits.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import tolerances
from ..errors import InputError, UsageError
from . import model
from .chain import HOLONOMIC_JOINTS, ArmChain, chain_from_text, origin_matrix  # noqa: F401  (re-exported)

#: the default pen-tip link name (a cell file names its own)
TIP = "pen_tip"


def arm_chain(urdf: str | os.PathLike | None = None, pen_length: float | None = None,
              tip: str | None = TIP) -> ArmChain:
    """The arm's kinematic chain (base frame → tip) of a robot: ``urdf`` None = the built-in cell,
    a cell file (``.toml``, whose tip wins unless ``tip`` names another link) or a URDF; the
    chain's ``home`` is the cell's rest posture."""
    from . import cell as C

    cell = robot_cell(urdf, tip)
    if pen_length is not None:
        if not cell.builtin:
            raise UsageError("`pen_length` applies only to the built-in robot; put the pen in your URDF and name "
                             "its tip link with `tip`")
        text, where = model.urdf_text(pen_length), C.BUILTIN_NAME
    else:
        text, where = _read(cell.urdf), (C.BUILTIN_NAME if cell.builtin else str(cell.urdf))
    chain = chain_from_text(text, cell.tip, where, cell.lift_joint)
    if cell.rest is not None and chain.home is None:
        chain = _with_home(chain, cell.rest)
    return chain


_BY_CHAIN: dict = {}     # (id(chain), what) -> (chain, value): chains are cached, so their ids are stable


def _memo(chain: ArmChain, what, make):
    key = (id(chain), what)
    hit = _BY_CHAIN.get(key)
    if hit is None or hit[0] is not chain:
        hit = _BY_CHAIN[key] = (chain, make())
    return hit[1]


def _with_home(chain: ArmChain, home: np.ndarray) -> ArmChain:
    import dataclasses

    home = np.asarray(home, dtype=float)
    return _memo(chain, ("home", home.tobytes()), lambda: dataclasses.replace(chain, home=home.copy()))


def robot_cell(urdf=None, tip: str | None = TIP):
    """The :class:`robot.cell.Cell` of ``urdf`` (None = built-in, a ``.toml`` cell, a URDF) and ``tip``
    (the default ``pen_tip`` yields to a cell file's own tip); :func:`robot.cell.cached`."""
    from . import cell as C

    return C.cached(urdf, tip)


def _read(path: Path) -> str:
    try:
        return Path(path).read_bytes().decode("utf-8")
    except OSError as exc:
        raise InputError(f"cannot read the robot URDF {path} ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"the robot URDF {path} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None


# ----------------------------------------------------------------------------------------
# the chain's own prefilter: the reach shell of a point on the pen line
@dataclass(frozen=True)
class Shell:
    """Necessary condition for a pen target: the point ``W = tip − offset · axis`` on the pen
    line (fixed in the last link) lies at a distance in [``inner``, ``outer``] m from
    ``shoulder`` (3,), the first arm joint's origin in the base frame (fixed by the chain).

    ``outer`` is the smaller of the triangle inequality over the chain's joint origins (a bound)
    and the largest distance over ``samples`` random postures within the limits plus
    ``tolerances.CELL_SHELL_MARGIN``; ``inner`` the smallest sampled distance less that margin
    (sampled bounds: the tests check that FK-made targets always pass). ``shoulder`` (a fixed
    point on the first joint's axis) and ``offset`` (a last joint's origin projected on the pen
    line) are the candidates with the narrowest shell."""

    shoulder: np.ndarray
    offset: float
    inner: float
    outer: float

    def ok(self, positions: np.ndarray, axes: np.ndarray) -> np.ndarray:
        """(N,) bool for targets ``positions`` (N, 3) m, unit ``axes`` (N, 3), base frame."""
        w = positions - self.offset * axes
        d = np.linalg.norm(w - self.shoulder, axis=1)
        return (d <= self.outer + 1e-3) & (d >= self.inner - 1e-3)


def chain_shell(chain: ArmChain, samples: int = 8000) -> Shell:
    """The :class:`Shell` of ``chain`` (deterministic: fixed sampling seed), computed once per chain."""
    return _memo(chain, ("shell", samples), lambda: _shell(chain, samples))


def _shell(chain: ArmChain, samples: int) -> Shell:
    rng = np.random.default_rng(12345)
    q = chain.lower + (chain.upper - chain.lower) * rng.uniform(size=(samples, chain.dof))
    q = np.vstack([q, _home(chain)[None, :]])
    T, origins, axes = chain.fk(q)
    tip, z = T[:, :3, 3], T[:, :3, 2]
    T0, o0, a0 = chain.fk(_home(chain)[None, :])
    # shoulder candidates: fixed points on the first joint's axis (its origin, the second joint's
    # origin projected on it); wrist candidates: the last joints' origins projected on the pen line
    first, axis1 = o0[0, 0], a0[0, 0]
    shoulders = [first]
    if chain.dof > 1 and chain.kinds[0] != "prismatic":
        shoulders.append(first + axis1 * float(axis1 @ (o0[0, 1] - first)))
    offsets = sorted({round(float(T0[0, :3, 2] @ (T0[0, :3, 3] - o0[0, k])), 9)
                      for k in range(max(0, chain.dof - 3), chain.dof)} | {0.0})
    lengths = [float(np.linalg.norm(chain.pre[k][:3, 3])) for k in range(chain.dof)]
    best = None
    for sh in shoulders:
        for off in offsets:
            if off < 0:
                continue
            d = np.linalg.norm(tip - off * z - sh, axis=1)
            # triangle inequality: shoulder -> joint 2's origin -> ... -> last joint -> W
            w_last = chain.post @ np.array([0.0, 0.0, -off, 1.0])
            tri = (float(np.linalg.norm(o0[0, 1] - sh)) if chain.dof > 1 else 0.0) + sum(lengths[2:]) \
                + float(np.linalg.norm(w_last[:3]))
            outer = min(tri, float(d.max()) + tolerances.CELL_SHELL_MARGIN)
            inner = max(0.0, float(d.min()) - tolerances.CELL_SHELL_MARGIN)
            if best is None or outer - inner < best[0]:
                best = (outer - inner, sh, off, tri, d)
    _, sh, off, tri, d = best
    # the sampled extremes of the narrowest candidate pushed to the true ones by local search
    lo = _refine_extreme(chain, q[np.argsort(d)[:8]], sh, off, -1.0)
    hi = _refine_extreme(chain, q[np.argsort(d)[-8:]], sh, off, 1.0)
    outer = min(tri, max(hi, float(d.max())) + tolerances.CELL_SHELL_MARGIN)
    inner = max(0.0, min(lo, float(d.min())) - tolerances.CELL_SHELL_MARGIN)
    return Shell(shoulder=np.array(sh), offset=off, inner=inner, outer=outer)


def _refine_extreme(chain: ArmChain, q: np.ndarray, shoulder: np.ndarray, offset: float, sign: float,
                    iterations: int = 40) -> float:
    """The sampled extreme of |W − shoulder| pushed further by projected gradient steps within
    the joint limits from the postures ``q`` (k, n): ``sign`` +1 the largest distance, −1 the
    smallest (m). Finite-difference gradients, step halved whenever no posture improves."""
    q = np.array(q, dtype=float)

    def dist(qq):
        T, _, _ = chain.fk(qq)
        return np.linalg.norm(T[:, :3, 3] - offset * T[:, :3, 2] - shoulder, axis=1)

    value = dist(q)
    step, h = 0.2, 1e-5
    n, k = chain.dof, len(q)
    for _ in range(iterations):
        probe = (q[:, None, :] + h * np.eye(n)[None]).reshape(-1, n)        # all finite differences at once
        grad = (dist(probe).reshape(k, n) - value[:, None]) / h
        norm = np.linalg.norm(grad, axis=1, keepdims=True)
        trial = np.clip(q + sign * step * grad / np.maximum(norm, 1e-12), chain.lower, chain.upper)
        new = dist(trial)
        better = sign * (new - value) > 0
        q[better], value[better] = trial[better], new[better]
        if not better.any():
            step *= 0.5
            if step < 1e-4:
                break
    return float(value.max() if sign > 0 else value.min())


def facing_start(chain: ArmChain, targets: np.ndarray) -> np.ndarray:
    """(N, n) start postures: the home posture with the first joint turned so that the tip's
    bearing about it faces each target (when the first joint's axis is vertical; else home)."""
    home = _home(chain)
    q = np.broadcast_to(home, (len(targets), chain.dof)).copy()
    T, origins, axes = chain.fk(home[None, :])
    a = axes[0, 0]
    if chain.kinds[0] == "prismatic" or abs(a[2]) < 0.99:
        return q
    s = origins[0, 0]
    rest = math.atan2(T[0, 1, 3] - s[1], T[0, 0, 3] - s[0])
    bearing = np.arctan2(targets[:, 1] - s[1], targets[:, 0] - s[0])
    turn = np.angle(np.exp(1j * (bearing - rest)))
    q[:, 0] = np.clip(home[0] + np.sign(a[2]) * turn, chain.lower[0], chain.upper[0])
    return q


# ----------------------------------------------------------------------------------------
@dataclass
class IKResult:
    """Per-target IK outcome: ``ok`` (N,) bool, ``q`` (N, n) rad, ``position_error`` (N,) m,
    ``axis_error`` (N,) rad (FK-verified; NaN-free; failed rows hold the best attempt)."""

    ok: np.ndarray
    q: np.ndarray
    position_error: np.ndarray
    axis_error: np.ndarray


def _errors(chain: ArmChain, q, target_pos, target_axis):
    T, _, _ = chain.fk(q)
    pos_err = np.linalg.norm(target_pos - T[:, :3, 3], axis=1)
    cosang = np.clip(np.einsum("ij,ij->i", T[:, :3, 2], target_axis), -1.0, 1.0)
    return pos_err, np.arccos(cosang)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis (size 3), broadcast: np.cross without its per-call overhead."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _dls(chain: ArmChain, target_pos, target_axis, q0, q_home, *, iterations: int = 120,
         rotation_weight: float = 0.3, damping: float = 0.03, posture_gain: float = 0.05,
         stop_position: float = 1e-4, stop_angle: float = 1e-3):
    """Damped least squares for (N,) targets from q0 (N, n); returns the final q (N, n)."""
    q = np.array(q0, dtype=float)
    lower, upper = chain.lower + 1e-6, chain.upper - 1e-6
    active = np.arange(len(q))
    eye_n = np.eye(chain.dof)
    lam2 = damping**2 * np.eye(6)
    for _ in range(iterations):
        if active.size == 0:
            break
        qa = q[active]
        T, origins, axes = chain.fk(qa)
        tip = T[:, :3, 3]
        z = T[:, :3, 2]
        e_pos = target_pos[active] - tip
        e_rot = _cross(z, target_axis[active])            # rotation that tilts z onto the target axis
        done = (np.linalg.norm(e_pos, axis=1) < stop_position) & (np.linalg.norm(e_rot, axis=1) < stop_angle) \
            & (np.einsum("ij,ij->i", z, target_axis[active]) > 0)
        # a pen pointing backwards (angle > 90 deg) has a tiny cross product: push it sideways
        backwards = np.einsum("ij,ij->i", z, target_axis[active]) < 0
        if np.any(backwards):
            side = np.cross(z[backwards], [0.0, 0.0, 1.0])
            side[np.linalg.norm(side, axis=1) < 1e-6] = [1.0, 0.0, 0.0]
            e_rot[backwards] = side / np.linalg.norm(side, axis=1, keepdims=True)
        revolute = np.array([k != "prismatic" for k in chain.kinds])
        lever = tip[:, None, :] - origins
        J_pos = np.where(revolute[None, :, None], _cross(axes, lever), axes)          # (m, n, 3)
        J_rot = np.where(revolute[None, :, None], axes, 0.0)
        # only the rotations perpendicular to the pen axis matter (roll is free)
        J_rot = J_rot - np.einsum("mnk,mk->mn", J_rot, z)[:, :, None] * z[:, None, :]
        J = np.concatenate([J_pos, rotation_weight * J_rot], axis=2).transpose(0, 2, 1)   # (m, 6, n)
        e = np.concatenate([e_pos, rotation_weight * e_rot], axis=1)                      # (m, 6)
        # damping fades as the error shrinks (Levenberg-Marquardt-like), so the last steps are
        # Gauss-Newton and the posture pull (leaking through the damped projector) vanishes
        err = np.linalg.norm(e, axis=1)
        fade = np.clip(err / 0.02, 0.05, 1.0)
        JJt = J @ J.transpose(0, 2, 1) + (fade**2)[:, None, None] * lam2
        J_pinv = J.transpose(0, 2, 1) @ np.linalg.inv(JJt)                               # (m, n, 6)
        dq = np.einsum("mnk,mk->mn", J_pinv, e)
        null = eye_n - J_pinv @ J
        dq += np.einsum("mij,mj->mi", null, (posture_gain * fade)[:, None] * (q_home - qa))
        step = np.linalg.norm(dq, axis=1, keepdims=True)
        dq *= np.minimum(1.0, 0.4 / np.maximum(step, 1e-12))
        q_new = np.clip(qa + dq, lower, upper)
        q_new[done] = qa[done]
        q[active] = q_new
        active = active[~done]
    return q


def wrist_shell_ok(positions_base: np.ndarray, axes_base: np.ndarray, chain: "ArmChain | float | None" = None) -> np.ndarray:
    """Cheap necessary test for targets (N, 3) m with unit pen axes (N, 3), base frame: the
    chain's :class:`Shell`. ``chain``: an :class:`ArmChain`, or None / a pen length (m) for the
    built-in robot. (N,) bool."""
    if not isinstance(chain, ArmChain):
        chain = arm_chain(None, chain)
    return chain_shell(chain).ok(positions_base, axes_base)


def restart_postures(chain: ArmChain, restarts: int, seed: int) -> np.ndarray:
    """(restarts, n) random postures within 80 % of the joint ranges, from ``seed`` only."""
    rng = np.random.default_rng(seed)
    mid = (chain.lower + chain.upper) / 2
    half = (chain.upper - chain.lower) / 2 * 0.8
    return mid + half * rng.uniform(-1.0, 1.0, size=(restarts, chain.dof))


def solve_in_base(chain: ArmChain, positions: np.ndarray, pen_axes: np.ndarray, *, q_start=None,
                  restarts: int = 8, seed: int = 0, warm_start: bool = True, prefilter=None) -> IKResult:
    """IK for targets in the base frame. ``positions`` (N, 3) m, ``pen_axes`` (N, 3) unit.

    Attempts: from ``q_start`` (n,) or (N, n); then (``warm_start``) from the nearest earlier
    solved target's solution; then ``restarts`` random postures (the same for every target,
    so a target's outcome does not depend on the others). ``prefilter`` (N,) bool marks targets
    worth trying; the rest fail without work.
    """
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    axes = np.asarray(pen_axes, dtype=float).reshape(-1, 3)
    n = len(positions)
    norms = np.linalg.norm(axes, axis=1)
    if np.any(norms < 1e-9) or not np.all(np.isfinite(positions)) or not np.all(np.isfinite(axes)):
        raise UsageError("IK targets must be finite positions with non-zero pen axes")
    axes = axes / norms[:, None]
    home = _home(chain)
    if q_start is None:
        q_start = home
    q_start = np.broadcast_to(np.clip(np.asarray(q_start, dtype=float), chain.lower, chain.upper),
                              (n, chain.dof)).copy()
    q = q_start.copy()
    pos_err = np.full(n, np.inf)
    ang_err = np.full(n, np.pi)
    ok = np.zeros(n, dtype=bool)
    todo = np.arange(n) if prefilter is None else np.flatnonzero(prefilter)

    def attempt(idx, q_init, iterations=100):
        if idx.size == 0:
            return
        q_try = _dls(chain, positions[idx], axes[idx], q_init, home, iterations=iterations)
        pe, ae = _errors(chain, q_try, positions[idx], axes[idx])
        better = (pe + 0.1 * ae) < (pos_err[idx] + 0.1 * ang_err[idx])
        sel = idx[better]
        q[sel], pos_err[sel], ang_err[sel] = q_try[better], pe[better], ae[better]
        ok[idx] = _accept(chain, q[idx], pos_err[idx], ang_err[idx])

    attempt(todo, q_start[todo])
    if warm_start and n > 1:
        for _ in range(2):
            failed = todo[~ok[todo]]
            solved = np.flatnonzero(ok)
            if failed.size == 0 or solved.size == 0:
                break
            # nearest solved target in drawing order (previous one preferred)
            pos = np.searchsorted(solved, failed)
            prev = solved[np.clip(pos - 1, 0, solved.size - 1)]
            nxt = solved[np.clip(pos, 0, solved.size - 1)]
            use = np.where(np.abs(prev - failed) <= np.abs(nxt - failed), prev, nxt)
            attempt(failed, q[use])
    seeds = restart_postures(chain, restarts, seed)
    for r in range(restarts):
        failed = todo[~ok[todo]]
        if failed.size == 0:
            break
        attempt(failed, np.broadcast_to(seeds[r], (failed.size, chain.dof)), iterations=60)
    untried = ~np.isfinite(pos_err)
    if np.any(untried):
        pos_err[untried], ang_err[untried] = _errors(chain, q[untried], positions[untried], axes[untried])
    return IKResult(ok=ok, q=q, position_error=pos_err, axis_error=ang_err)


def _accept(chain: ArmChain, q, pos_err, ang_err) -> np.ndarray:
    inside = np.all((q >= chain.lower - 1e-9) & (q <= chain.upper + 1e-9), axis=1)
    return inside & (pos_err < tolerances.IK_POSITION_TOLERANCE) & \
        (ang_err < math.radians(tolerances.IK_ANGLE_TOLERANCE_DEG))


def _home(chain: ArmChain) -> np.ndarray:
    """The cell's rest posture, else 0 clipped into the limits (n,) rad."""
    if chain.home is not None:
        return np.array(chain.home, dtype=float)
    return chain.default_home()


def home_posture(chain: ArmChain) -> np.ndarray:
    """The chain's drawing posture (n,) rad (the cell's ``rest``, else 0 within the limits)."""
    return _home(chain)


def solve_pen_poses(base_pose, positions, pen_axes, *, urdf=None, pen_length=None, tip: str | None = TIP,
                    q_start=None, restarts: int = 8, seed: int = 0, client=None) -> IKResult:
    """IK for pen-tip ``positions`` (N, 3) m with pen ``pen_axes`` (N, 3) (z of the pen frame,
    into the wall), both in the world, from the base at ``base_pose`` = (x, y, yaw).

    Roll about the pen axis is free. Consecutive targets warm-start from the previous solution.
    ``q_start`` (n,) seeds the first attempt (default: the cell's rest posture). ``client`` is
    accepted for API symmetry with the pybullet helpers and not needed: the solver is numpy on
    the URDF's own kinematics.
    """
    chain = arm_chain(urdf, pen_length, tip)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    pen_axes = np.asarray(pen_axes, dtype=float).reshape(-1, 3)
    if len(positions) != len(pen_axes):
        raise UsageError(f"{len(positions)} positions but {len(pen_axes)} pen axes")
    if len(positions) == 0:
        return IKResult(ok=np.zeros(0, bool), q=np.zeros((0, chain.dof)), position_error=np.zeros(0),
                        axis_error=np.zeros(0))
    norms = np.linalg.norm(pen_axes, axis=1)
    if np.any(~(norms > 1e-9)) or not np.all(np.isfinite(positions)):
        raise UsageError("IK targets must be finite positions with non-zero pen axes")
    W = chain.base_transform(base_pose)
    R, t = W[:3, :3], W[:3, 3]
    pos_b = (positions - t) @ R
    axes_b = pen_axes @ R
    prefilter = wrist_shell_ok(pos_b, axes_b / norms[:, None], chain)
    return solve_in_base(chain, pos_b, axes_b, q_start=q_start, restarts=restarts, seed=seed,
                         warm_start=True, prefilter=prefilter)


def robot_of_reach(reach) -> dict:
    """Keyword options (urdf, pen_length, tip) of :func:`solve_pen_poses` for the robot a reach
    map (an ``artifacts.Reach``) was made for: URDF path (None = default robot), pen length, tip."""

    robot = reach.robot or ""
    custom = robot.lower().endswith((".urdf", ".toml"))     # else a name: the built-in robot
    return {"urdf": robot if custom else None,
            "pen_length": reach.pen_length if (reach.pen_length > 0 and not custom) else None,
            "tip": reach.tip_link or TIP}


def forward_kinematics(q, base_pose=(0.0, 0.0, 0.0), *, urdf=None, pen_length=None, tip: str | None = TIP):
    """World pen-tip positions (N, 3) m and pen axes (N, 3) for arm joints ``q`` (N, n) rad."""
    chain = arm_chain(urdf, pen_length, tip)
    T, _, _ = chain.fk(q)
    W = chain.base_transform(base_pose)
    T = W @ T
    return T[:, :3, 3], T[:, :3, 2]
