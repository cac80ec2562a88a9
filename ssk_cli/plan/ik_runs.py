"""IK of a whole drawing's poses, run by run, in lock-step batches (facade scale).

A drawing is drawn along runs whose poses are millimetres apart, so each pose's IK is best
started from its predecessor's solution: it converges in a few iterations and stays on the
predecessor's branch (no jumps for the motion check to repair). Pose by pose that is one solver
call per pose; here every run advances together: the k-th anchor (every :data:`ANCHOR_STRIDE`-th
pose) of every run is one batch seeded from the run's previous anchor, then all the poses
between anchors are one batch seeded from the anchor before them. Each pose is still judged by
the robot's IK (:func:`ssk_cli.robot.ik.solve_in_base` and its tolerances): an exact
verification of every pose from its base, not an interpolation. Poses that fail from their seed
are solved again from the rest posture with the solver's random restarts, as alone. The tips
``offsets`` m along the normal (the model-error margin and the hop, :mod:`.margin`) are solved
from the pose's own solution, each judged the same way.
"""

from __future__ import annotations

import numpy as np

#: every this many poses of a run is an anchor, solved from the previous anchor's joints
ANCHOR_STRIDE = 8
#: batches of fewer poses are verified base by base as before (plans of that size stay as they were)
MIN_POSES = 20000


def _runs(todo: np.ndarray, point_base: np.ndarray, stroke: np.ndarray) -> list[np.ndarray]:
    """``todo`` (T,) sorted pose indices cut into runs of consecutive poses of one base and stroke."""
    if todo.size == 0:
        return []
    cut = np.flatnonzero((np.diff(todo) != 1) | (point_base[todo[1:]] != point_base[todo[:-1]])
                         | (stroke[todo[1:]] != stroke[todo[:-1]])) + 1
    return np.split(todo, cut)


def verify_runs(positions: np.ndarray, pen_axes: np.ndarray, stroke: np.ndarray, bases: np.ndarray,
                point_base: np.ndarray, todo: np.ndarray, *, offsets=(), seed: int = 0, urdf=None,
                pen_length=None, tip=None, restarts: int = 8, stride: int = ANCHOR_STRIDE):
    """IK of poses ``todo`` (T,) from their bases: positions (N, 3) m and pen axes (N, 3) unit
    (into the wall), world frame; ``bases`` (J, 3|4) (x, y, yaw[, lift m]); ``point_base`` (N,)
    each pose's base. A pose passes when it and its tips ``offsets`` m out along the normal
    (−pen axis) are reached. Returns (ok (T,) bool, q (T, n) the joints at each pose).
    Deterministic for a seed: the batches depend on the runs alone."""
    from ..robot import ik, model

    def ik_home(chain):
        return model.REST_POSTURE.copy() if chain.names == model.ARM_JOINTS else np.clip(
            np.zeros(chain.dof), chain.lower, chain.upper)

    positions, pen_axes = np.asarray(positions, float), np.asarray(pen_axes, float)
    todo = np.asarray(todo, dtype=np.int64)
    chain = ik.arm_chain(urdf, pen_length, tip or model.TIP_LINK)
    bases = np.asarray(bases, dtype=float)
    # every pose in its base's frame (the lift lowers the target by its height)
    pos_b = np.zeros((len(todo), 3))
    axes_b = np.zeros((len(todo), 3))
    for b in np.unique(point_base[todo]):
        sel = np.flatnonzero(point_base[todo] == b)
        W = chain.base_transform(bases[b, :3])
        R, t = W[:3, :3], W[:3, 3]
        lift = np.array([0.0, 0.0, bases[b, 3] if bases.shape[1] > 3 else 0.0])
        pos_b[sel] = (positions[todo[sel]] - lift - t) @ R
        axes_b[sel] = pen_axes[todo[sel]] @ R
    axes_b /= np.linalg.norm(axes_b, axis=1, keepdims=True)
    prefilter = ik.wrist_shell_ok(pos_b, axes_b, pen_length) if urdf is None else np.ones(len(todo), bool)
    q = np.zeros((len(todo), chain.dof))
    ok = np.zeros(len(todo), dtype=bool)
    where = {int(i): k for k, i in enumerate(todo)}

    home = ik_home(chain)[None]

    def solve(rows, start):
        """Solve rows (indices into todo) from ``start`` (len(rows), n) joints, no restarts."""
        if rows.size:
            res = ik.solve_in_base(chain, pos_b[rows], axes_b[rows], q_start=start, restarts=0, seed=seed,
                                   warm_start=False, prefilter=prefilter[rows])
            q[rows], ok[rows] = res.q, res.ok

    def seeded(rows, prev):
        good = ok[prev]
        solve(rows[good], q[prev[good]])
        solve(rows[~good], np.broadcast_to(home, (int((~good).sum()), chain.dof)))

    runs = [np.array([where[int(i)] for i in r]) for r in _runs(todo, point_base, np.asarray(stroke))]
    anchors = [np.unique(np.r_[np.arange(0, len(r), stride), len(r) - 1]) for r in runs]
    steps = max((len(a) for a in anchors), default=0)
    for k in range(steps):
        live = [i for i, a in enumerate(anchors) if len(a) > k]
        rows = np.array([runs[i][anchors[i][k]] for i in live], dtype=np.int64)
        if k == 0:
            solve(rows, np.broadcast_to(home, (len(rows), chain.dof)))
            continue
        seeded(rows, np.array([runs[i][anchors[i][k - 1]] for i in live], dtype=np.int64))
    rest, seed_of = [], []
    for r, a in zip(runs, anchors):
        mask = np.ones(len(r), bool)
        mask[a] = False
        idx = np.flatnonzero(mask)
        rest.append(r[idx])
        seed_of.append(r[a[np.searchsorted(a, idx) - 1]])
    if rest:
        seeded(np.concatenate(rest).astype(np.int64), np.concatenate(seed_of).astype(np.int64))
    # what failed from its seed: alone, as the solver would (rest posture, warm starts, restarts)
    failed = np.flatnonzero(~ok & prefilter)
    if failed.size:
        res = ik.solve_in_base(chain, pos_b[failed], axes_b[failed], restarts=restarts, seed=seed)
        q[failed], ok[failed] = res.q, res.ok
    for s in offsets:                       # the tips s m out along the normal, from the pose's joints
        rows = np.flatnonzero(ok)
        if not rows.size or s == 0:
            continue
        res = ik.solve_in_base(chain, pos_b[rows] - s * axes_b[rows], axes_b[rows], q_start=q[rows],
                               restarts=restarts, seed=seed, warm_start=False)
        ok[rows] &= res.ok
    return ok, q
