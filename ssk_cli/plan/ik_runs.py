"""IK of a whole drawing's poses, run by run, on every core (facade scale).

A drawing is drawn along runs whose poses are millimetres apart, so each pose's IK is best
started from its predecessor's solution: it converges in an iteration or two and stays on the
predecessor's branch (no jumps for the motion check to repair). Where the predecessor's joints
already meet the solver's own stopping test at the next pose (tip within 0.1 mm, pen axis within
1e-3 rad — stricter than the acceptance tolerances), the solver stops before its first step:
that pose costs one FK, and its verdict is still the FK's. Poses are never accepted by
interpolation or by a neighbour's verdict.

How: the runs are cut into chunks of about :data:`CHUNK_POSES` poses (whole runs, fixed by the
drawing alone) solved in ``workers`` processes (:func:`ssk_cli.workers.process_map`: the
project's pool, Ctrl-C and SIGTERM stop it as they stop every pool); each chunk walks its runs
pose by pose in the compiled damped-least-squares of :mod:`._ik_kernels` (the update of
``robot.ik._dls``). Every pose is then judged by the robot's FK (:meth:`ArmChain.fk`) and IK
tolerances (``tolerances.IK_*``, ``robot.ik._accept``). Poses that fail from their seed are
solved again as alone by :func:`ssk_cli.robot.ik.solve_in_base` (rest posture, warm starts, random
restarts). The tips ``offsets`` m along the normal (the model-error margin and the hop,
:mod:`.margin`) are solved the same way, each started from the previous pose's tip solution, else
from the pose's own joints, and judged the same way. A chunk's result depends on the chunk
alone, so the verdicts and joints are the same for any number of workers.
"""

from __future__ import annotations

import math

import numpy as np

#: batches of fewer poses are verified base by base as before (plans of that size stay as they were)
MIN_POSES = 20000

#: poses per chunk of whole runs (one job of the worker pool; fixed, so results do not depend on workers)
CHUNK_POSES = 16384


def workers_for(poses: int, workers: int) -> int:
    """Worker processes for a parallel stage of cover on ``poses`` poses: ``workers`` from
    :data:`MIN_POSES` poses on (facade scale), else 1 (small plans stay in one process)."""
    return int(workers) if poses >= MIN_POSES else 1


def _runs(todo: np.ndarray, point_base: np.ndarray, stroke: np.ndarray) -> list[np.ndarray]:
    """``todo`` (T,) sorted pose indices cut into runs of consecutive poses of one base and stroke."""
    if todo.size == 0:
        return []
    cut = np.flatnonzero((np.diff(todo) != 1) | (point_base[todo[1:]] != point_base[todo[:-1]])
                         | (stroke[todo[1:]] != stroke[todo[:-1]])) + 1
    return np.split(todo, cut)


def _chunks(run_lengths: np.ndarray, size: int) -> list[tuple[int, int, np.ndarray]]:
    """Consecutive runs grouped into chunks of at least ``size`` rows: (first row, end row, run starts
    relative to the chunk (R + 1,))."""
    out, first, starts, rows = [], 0, [0], 0
    for length in run_lengths:
        rows += int(length)
        starts.append(rows)
        if rows >= size:
            out.append((first, first + rows, np.array(starts, dtype=np.int64)))
            first, starts, rows = first + rows, [0], 0
    if rows:
        out.append((first, first + rows, np.array(starts, dtype=np.int64)))
    return out


def _chain(robot: dict):
    from ..robot import ik, model

    return ik.arm_chain(robot.get("urdf"), robot.get("pen_length"), robot.get("tip") or model.TIP_LINK)


def _start_posture(chain) -> np.ndarray:
    from ..robot import model

    return model.REST_POSTURE.copy() if chain.names == model.ARM_JOINTS else np.clip(
        np.zeros(chain.dof), chain.lower, chain.upper)


def _walk(chain, pos, axes, runs, start, use):
    """The compiled run-by-run DLS (:func:`._ik_kernels.dls_runs`) from ``start`` (N, n) of the
    rows ``use`` (N,) bool, then the robot's own verdict: (ok (N,), q (N, n))."""
    from .. import tolerances as T
    from ..robot import ik
    from . import _ik_kernels as K

    q = np.empty_like(start)
    reached = np.zeros(len(pos), dtype=bool)
    revolute = np.array([k != "prismatic" for k in chain.kinds])
    K.dls_runs(np.ascontiguousarray(chain.pre, float), np.ascontiguousarray(chain.axes, float), revolute,
               np.ascontiguousarray(chain.post, float), np.asarray(chain.lower, float),
               np.asarray(chain.upper, float), np.asarray(ik.home_posture(chain), float),
               np.ascontiguousarray(pos), np.ascontiguousarray(axes), runs, np.ascontiguousarray(start), use, q,
               reached, 100, 0.3, 0.03, 0.05, 1e-4, 1e-3, T.IK_POSITION_TOLERANCE,
               math.radians(T.IK_ANGLE_TOLERANCE_DEG))
    ok = np.zeros(len(pos), dtype=bool)
    rows = np.flatnonzero(use)
    if rows.size:
        pe, ae = ik._errors(chain, q[rows], pos[rows], axes[rows])
        ok[rows] = ik._accept(chain, q[rows], pe, ae)
    return ok, q


def solve_chunk(job) -> list[tuple[np.ndarray, np.ndarray]]:
    """One chunk of runs (a worker's job): ``job`` = (robot keywords, positions (N, 3) m and unit
    pen axes (N, 3) in the base frame, the rows to solve ``use`` (N,) bool, the start postures (N,
    n) or None (the rest posture), run starts (R + 1,), offsets m). Offsets () solve the poses;
    else the tips s m out along the normal from the poses' joints ``start``, each started from the
    previous pose's tip solution. Returns [(ok (N,) bool, q (N, n))] per target set."""
    robot, pos, axes, use, start, runs, offsets = job
    chain = _chain(robot)
    if start is None:
        start = np.broadcast_to(_start_posture(chain), (len(pos), chain.dof))
    if not offsets:
        return [_walk(chain, pos, axes, runs, start, use)]
    return [_walk(chain, pos - s * axes, axes, runs, start, use) for s in offsets]


def _in_base_frame(chain, positions, pen_axes, bases, point_base, todo):
    """Poses ``todo`` in their bases' frames (the lift lowers the target by its height):
    positions (T, 3) m, unit axes (T, 3)."""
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
    return pos_b, axes_b


def verify_runs(positions: np.ndarray, pen_axes: np.ndarray, stroke: np.ndarray, bases: np.ndarray,
                point_base: np.ndarray, todo: np.ndarray, *, offsets=(), seed: int = 0, urdf=None,
                pen_length=None, tip=None, restarts: int = 8, workers: int = 1):
    """IK of poses ``todo`` (T,) from their bases: positions (N, 3) m and pen axes (N, 3) unit
    (into the wall), world frame; ``bases`` (J, 3|4) (x, y, yaw[, lift m]); ``point_base`` (N,)
    each pose's base. A pose passes when it and its tips ``offsets`` m out along the normal
    (−pen axis) are reached. Returns (ok (T,) bool, q (T, n) the joints at each pose).
    Deterministic for a seed, and the same for any ``workers`` (processes): the chunks depend on
    the runs alone."""
    from .. import workers as W
    from ..robot import ik

    positions, pen_axes = np.asarray(positions, float), np.asarray(pen_axes, float)
    todo = np.asarray(todo, dtype=np.int64)
    chain = _chain({"urdf": urdf, "pen_length": pen_length, "tip": tip})
    if todo.size == 0:
        return np.zeros(0, bool), np.zeros((0, chain.dof))
    pos_b, axes_b = _in_base_frame(chain, positions, pen_axes, np.asarray(bases, dtype=float), point_base, todo)
    prefilter = ik.wrist_shell_ok(pos_b, axes_b, pen_length) if urdf is None else np.ones(len(todo), bool)
    lengths = np.array([len(r) for r in _runs(todo, point_base, np.asarray(stroke))])
    robot = {"urdf": urdf, "pen_length": pen_length, "tip": tip}
    chunks = _chunks(lengths, CHUNK_POSES)
    offsets = tuple(float(s) for s in offsets if s != 0)
    if len(chunks) > 1 and workers > 1:      # compiled (or read from numba's cache) once, before forking
        solve_chunk((robot, pos_b[:1], axes_b[:1], prefilter[:1], None, np.array([0, 1]), ()))

    def pool(use, start, offs):
        jobs = [(robot, pos_b[a:b], axes_b[a:b], use[a:b], None if start is None else start[a:b], runs, offs)
                for a, b, runs in chunks]
        out = W.process_map(solve_chunk, jobs, workers, "IK check" if not offs else "IK check › margins",
                            unit="chunks")
        return [(np.concatenate([r[k][0] for r in out]), np.concatenate([r[k][1] for r in out]))
                for k in range(max(len(offs), 1))]

    [(ok, q)] = pool(prefilter, None, ())
    # what failed from its seed: alone, as the solver would (rest posture, warm starts, restarts)
    failed = np.flatnonzero(~ok & prefilter)
    if failed.size:
        ok[failed], q[failed] = solve_alone(robot, chain, pos_b[failed], axes_b[failed], restarts=restarts,
                                            seed=seed, workers=workers)
    if offsets and ok.any():                 # the tips s m out along the normal
        for s, (ok_s, _) in zip(offsets, pool(ok, q, offsets)):
            again = np.flatnonzero(ok & ~ok_s)
            if again.size:
                ok_s[again], _ = solve_alone(robot, chain, pos_b[again] - s * axes_b[again], axes_b[again],
                                             q_start=q[again], restarts=restarts, seed=seed, warm_start=False,
                                             workers=workers)
            ok = ok & ok_s
    return ok, q


#: :func:`solve_alone` splits the failures among the workers from this many targets per worker (each
#: of its DLS iterations costs a fixed overhead per job, so the jobs are as few as the workers)
ALONE_CHUNK = 32


def _attempt_job(job):
    """One job of :func:`solve_alone`: ``robot.ik``'s DLS attempt (``_dls``, then the FK errors)
    of targets (M, 3) with axes (M, 3), base frame, from ``q_init`` (M, n) for ``iterations``
    iterations; with ``restarts`` > 0 the restart postures are tried after it as
    ``robot.ik.solve_in_base`` tries them, on the targets still failing (the job's own state:
    a target's restarts depend on it alone). Returns (q (M, n), position error (M,), axis
    error (M,), ok (M,)) of the best attempt so far, given the errors ``best`` (M,) × 2 it beats."""
    from ..robot import ik

    robot, pos, axes, q, pe, ae, q_init, iterations, restarts, seed = job
    chain = _chain(robot)
    home = ik.home_posture(chain)
    q, pe, ae = q.copy(), pe.copy(), ae.copy()
    ok = ik._accept(chain, q, pe, ae)

    def attempt(idx, start, its):
        q_try = ik._dls(chain, pos[idx], axes[idx], start, home, iterations=its)
        e_p, e_a = ik._errors(chain, q_try, pos[idx], axes[idx])
        better = (e_p + 0.1 * e_a) < (pe[idx] + 0.1 * ae[idx])
        sel = idx[better]
        q[sel], pe[sel], ae[sel] = q_try[better], e_p[better], e_a[better]
        ok[idx] = ik._accept(chain, q[idx], pe[idx], ae[idx])

    if q_init is not None:
        attempt(np.arange(len(pos)), q_init, iterations)
    seeds = ik.restart_postures(chain, restarts, seed)
    for r in range(restarts):
        failed = np.flatnonzero(~ok)
        if failed.size == 0:
            break
        attempt(failed, np.broadcast_to(seeds[r], (failed.size, chain.dof)), 60)
    return q, pe, ae, ok


def solve_alone(robot: dict, chain, positions: np.ndarray, pen_axes: np.ndarray, *, restarts: int = 8,
                seed: int = 0, workers: int = 1, q_start=None, warm_start: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``robot.ik.solve_in_base(chain, positions, pen_axes, q_start=q_start, restarts=restarts,
    seed=seed, warm_start=warm_start)`` (from ``q_start`` (n,) or (N, n), default the rest posture;
    with ``warm_start`` two rounds of warm starts from the nearest solved target; then
    ``restarts`` random postures) with its attempts split among ``workers`` processes, one job each (from
    :data:`ALONE_CHUNK` targets a worker): every attempt of a target depends on that target alone (its
    DLS rows are independent; the warm starts' choice of the nearest solved target is made here,
    over all), so the result is solve_in_base's. Targets (N, 3) m and unit axes (N, 3), base
    frame. Returns (ok (N,) bool, q (N, n))."""
    from .. import workers as W
    from ..robot import ik

    n = len(positions)
    if workers <= 1 or n < 2 * ALONE_CHUNK:
        res = ik.solve_in_base(chain, positions, pen_axes, q_start=q_start, restarts=restarts, seed=seed,
                               warm_start=warm_start)
        return res.ok, res.q
    axes = pen_axes / np.linalg.norm(pen_axes, axis=1)[:, None]
    start = ik.home_posture(chain) if q_start is None else np.asarray(q_start, dtype=float)
    q = np.broadcast_to(np.clip(start, chain.lower, chain.upper), (n, chain.dof)).copy()
    pe, ae = np.full(n, np.inf), np.full(n, np.pi)

    def run(idx, q_init, its, rs):
        size = max(ALONE_CHUNK, -(-len(idx) // workers))
        spans = [idx[a:a + size] for a in range(0, len(idx), size)]
        jobs = [(robot, positions[i], axes[i], q[i], pe[i], ae[i], None if q_init is None else q_init[k:k + len(i)],
                 its, rs, seed) for k, i in zip(range(0, len(idx), size), spans)]
        for i, (qq, p, a, _) in zip(spans, W.process_map(_attempt_job, jobs, workers, "IK check › alone",
                                                         unit="jobs")):
            q[i], pe[i], ae[i] = qq, p, a
        return ik._accept(chain, q, pe, ae)

    ok = run(np.arange(n), q.copy(), 100, 0)
    for _ in range(2 if warm_start else 0):  # warm starts: the nearest solved target (the previous preferred)
        failed, solved = np.flatnonzero(~ok), np.flatnonzero(ok)
        if failed.size == 0 or solved.size == 0:
            break
        at = np.searchsorted(solved, failed)
        prev, nxt = solved[np.clip(at - 1, 0, solved.size - 1)], solved[np.clip(at, 0, solved.size - 1)]
        use = np.where(np.abs(prev - failed) <= np.abs(nxt - failed), prev, nxt)
        ok = run(failed, q[use], 100, 0)
    failed = np.flatnonzero(~ok)
    if failed.size and restarts:
        ok = run(failed, None, 0, restarts)
    return ok, q


def solve_lifted(base, positions, pen_axes, *, urdf=None, pen_length=None, tip=None, q_start=None,
                 restarts: int = 8, seed: int = 0, client=None):
    """:func:`ssk_cli.robot.lift.solve_lifted` (the pen IK from a base (x, y, yaw[, lift m]),
    :func:`ssk_cli.robot.ik.solve_pen_poses`) with its first attempt compiled: every target
    (N, 3) m with pen axis (N, 3), world frame, is solved from ``q_start`` (n,) or (N, n) (default
    the chain's home posture) by the kernel — the solver's own first attempt — and judged by the
    robot's FK and tolerances; the targets that fail it (inside the reach shell) go to
    :func:`ssk_cli.robot.ik.solve_in_base` with its warm starts and ``restarts`` random postures.
    Returns an :class:`~ssk_cli.robot.ik.IKResult`. Bad input is left to ``robot.lift``'s checks."""
    from ..robot import lift as lift_mod

    base = np.asarray(base, dtype=float).reshape(-1)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    pen_axes = np.asarray(pen_axes, dtype=float).reshape(-1, 3)
    norms = np.linalg.norm(pen_axes, axis=1) if len(pen_axes) else np.zeros(0)
    if (len(positions) != len(pen_axes) or not len(positions) or np.any(~(norms > 1e-9))
            or not np.all(np.isfinite(positions)) or not np.all(np.isfinite(base))):
        return lift_mod.solve_lifted(base, positions, pen_axes, urdf=urdf, pen_length=pen_length, tip=tip,
                                     q_start=q_start, restarts=restarts, seed=seed)
    chain = _chain({"urdf": urdf, "pen_length": pen_length, "tip": tip})
    return _solve_in_frame(chain, _frame(chain, base), positions, pen_axes, norms, q_start, restarts, seed)


def _frame(chain, base: np.ndarray):
    """(R (3, 3), t (3,), lift offset (3,)) of a base (x, y, yaw[, lift m]) for ``chain``."""
    W = chain.base_transform(base[:3])
    return W[:3, :3], W[:3, 3], np.array([0.0, 0.0, float(base[3]) if len(base) > 3 else 0.0])


def _solve_in_frame(chain, frame, positions, pen_axes, norms, q_start, restarts: int, seed: int):
    """The body of :func:`solve_lifted` once the chain and the base's ``frame`` (:func:`_frame`)
    are known: targets (N, 3) m, pen axes (N, 3) of lengths ``norms`` (N,), world frame."""
    from ..robot import ik

    R, t, lifted = frame
    pos_b = np.ascontiguousarray((positions - lifted - t) @ R)
    axes_b = np.ascontiguousarray((pen_axes / norms[:, None]) @ R)
    n = len(pos_b)
    start = ik.home_posture(chain) if q_start is None else np.asarray(q_start, dtype=float)
    start = np.broadcast_to(np.clip(start, chain.lower, chain.upper), (n, chain.dof)).copy()
    prefilter = ik.wrist_shell_ok(pos_b, axes_b, chain)
    ok, q = _walk(chain, pos_b, axes_b, np.arange(n + 1, dtype=np.int64), start, prefilter)
    q[~prefilter] = start[~prefilter]
    pe, ae = ik._errors(chain, q, pos_b, axes_b)
    failed = np.flatnonzero(~ok & prefilter)
    if failed.size:
        res = ik.solve_in_base(chain, pos_b[failed], axes_b[failed], q_start=start[failed], restarts=restarts,
                               seed=seed, warm_start=True)
        q[failed], ok[failed], pe[failed], ae[failed] = res.q, res.ok, res.position_error, res.axis_error
    return ik.IKResult(ok=ok, q=q, position_error=pe, axis_error=ae)


def resolve_each(base, positions, pen_axes, q_prev, *, seed: int = 0, urdf=None, pen_length=None, tip=None,
                 **_ignored):
    """The motion check's re-solve of a run (``plan.motion_check``) with this module's solver:
    each target (L, 3) m with pen axis (L, 3), world frame, in order, by
    ``solve_lifted(base, target, axis, q_start=q, restarts=0, seed=seed)`` where ``q`` (n,) is
    the last accepted solution (``q_prev`` before any) — the chain and the base's frame found
    once, each target transformed alone (the same arithmetic as the call on it alone). Returns
    (ok (L,) bool, q (L, n))."""
    base = np.asarray(base, dtype=float).reshape(-1)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    pen_axes = np.asarray(pen_axes, dtype=float).reshape(-1, 3)
    chain = _chain({"urdf": urdf, "pen_length": pen_length, "tip": tip})
    frame = _frame(chain, base) if np.all(np.isfinite(base)) else None
    out = np.empty((len(positions), len(q_prev)))
    ok = np.zeros(len(positions), dtype=bool)
    q = q_prev
    for i in range(len(positions)):
        p, a = positions[i:i + 1], pen_axes[i:i + 1]
        norms = np.linalg.norm(a, axis=1)
        if frame is None or not norms[0] > 1e-9 or not np.all(np.isfinite(p)):
            res = solve_lifted(base, p, a, urdf=urdf, pen_length=pen_length, tip=tip, q_start=q, restarts=0,
                               seed=seed)
        else:
            res = _solve_in_frame(chain, frame, p, a, norms, q, 0, seed)
        ok[i], out[i] = bool(res.ok[0]), res.q[0]
        q = res.q[0] if ok[i] else q
    return ok, out
