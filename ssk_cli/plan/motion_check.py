"""Pen-down runs checked as continuous joint-space motions (beyond the paper's per-pose IK).

A run is drawn as one joint-space motion through the IK solutions of its poses, in drawing
order, at the drawing speed. It passes when

* every step stays on one IK branch: no joint moves more than :data:`BRANCH_STEP` rad between
  two consecutive poses (they are millimetres apart; a jump is the arm flipping its elbow or
  wrist mid-stroke),
* every joint keeps within its speed limit at the drawing speed (and within its position
  limits, which the IK guarantees),
* no link but the pen touches the wall (pybullet closest-point queries, robot against the wall
  mesh, at poses :data:`PROBE_SPACING` apart along the run and at every pose next to a touch).

A run that jumps is first re-solved pose by pose from the previous pose's joints; if it still
jumps it is split there into two runs of the same base that share the pose before the jump (the
pen lifts, the arm changes posture, the pen comes down where it left), and the seam reported.
Poses where a link touches the wall are re-solved from other postures of the same base (the
elbow swung about the shoulder–wrist line), else given to another base pose that draws them
without touching; the run is split where its posture or base changes. When neither works the
plan is refused, naming the run and the poses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: rad, the largest joint step between consecutive poses of a run on one IK branch
BRANCH_STEP = 0.35
#: m, links closer than this to the wall count as touching
TOUCH_DISTANCE = 0.0
#: m, how far from the wall links are looked for (small: the query's cost grows with it). The
#: links form a chain from the base to the pen, which is at the wall, so an arm reaching behind
#: the wall crosses its surface; a link near the crossing is also tested for lying behind it
PROBE_DISTANCE = 0.01
#: m, the wall kept around the drawing for the queries (the arm's links reach no farther)
NEAR_MARGIN = 1.0
#: the pen's own links may touch the wall
PEN_LINKS = ("pen_tip", "pen")
#: m of tip path between two poses probed for touch along a run (every pose within a probe
#: spacing of a touching one is then probed too); the arm moves a few millimetres between
#: probes at most, so a touch shorter than that, between two probes, can be missed
PROBE_SPACING = 0.01
#: re-solving a run pose by pose stops after this many poses in a row fail from their predecessor
RESOLVE_GIVE_UP = 5
#: rad: a re-solved pose this close to its first solution in every joint has rejoined it
REJOIN = 1e-3
#: rad, how far J3 is turned (J1 half as far against it) for the postures tried where a link
#: touches the wall: the elbow swung about the shoulder–wrist line
ALT_ELBOW_TURNS = (0.6, -0.6, 1.2, -1.2, 1.8, -1.8)
#: ... then this many random postures (from the seed)
ALT_RANDOM_POSTURES = 16


@dataclass
class MotionReport:
    """What the check found: runs split (count), seams (pose index after which a run was cut),
    jumps repaired by re-solving, poses whose arm touched the wall in their first posture
    (``collisions``), how many of them got another posture from their base (``reposed``) and
    those moved to another base (``moved``: pose -> base)."""

    splits: int = 0
    seams: list = field(default_factory=list)
    repaired: int = 0
    collisions: list = field(default_factory=list)
    checked_runs: int = 0
    reposed: int = 0
    moved: dict = field(default_factory=dict)


def joint_steps(q: np.ndarray, positions: np.ndarray, speed: float, velocity_limits: np.ndarray):
    """Per step of a run: (L-1,) bool ok — within BRANCH_STEP and the joint speed limits when
    the tip moves at ``speed`` m/s. q (L, n) rad, positions (L, 3) m, velocity_limits (n,) rad/s."""
    dq = np.abs(np.diff(q, axis=0))
    dt = np.linalg.norm(np.diff(positions, axis=0), axis=1) / max(speed, 1e-9)
    fast = dq > velocity_limits[None] * np.maximum(dt, 1e-9)[:, None]
    # a step too short to time (a repeated pose) must not move the arm at all
    fast &= ~((dt[:, None] < 1e-9) & (dq < 1e-6))
    return ~(fast.any(axis=1) | (dq.max(axis=1) > BRANCH_STEP))


class WallProbe:
    """A pybullet client with the robot (lifted when asked) and the wall, for touch queries."""

    def __init__(self, surface, *, urdf=None, pen_length=None, lift=None, near=None, tip=None):
        from ..robot import model
        from ..robot.bullet import import_pybullet

        p = self.p = import_pybullet()
        self.client = p.connect(p.DIRECT)
        from ..robot import ik

        tip = ik.robot_cell(urdf, tip).tip
        if lift is not None:
            from ..robot.lift import lifted_robot

            urdf, pen_length = lifted_robot(lift, urdf, pen_length, tip), None
        self.robot = model.load_robot(self.client, urdf=urdf, pen_length=pen_length, tip=tip)
        if near is not None:             # only the wall the arm can reach from these points
            from ..robot.bullet import wall_near

            surface = wall_near(surface, np.asarray(near, float), NEAR_MARGIN)
        v = np.asarray(surface.vertices, float)
        shape = p.createCollisionShape(p.GEOM_MESH, vertices=v.tolist(),
                                       indices=np.asarray(surface.faces, int).ravel().tolist(),
                                       flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=self.client)
        self.wall = p.createMultiBody(0, shape, physicsClientId=self.client)
        from scipy.spatial import cKDTree

        self.tree, self.normals = cKDTree(v), np.asarray(surface.vertex_normals, float)
        names = {}
        for j in range(p.getNumJoints(self.robot.body, physicsClientId=self.client)):
            names[p.getJointInfo(self.robot.body, j, physicsClientId=self.client)[12].decode()] = j
        # the pen: the tip link and the links fixed to it whose names say pen (ssk's own, a cell's)
        pen = set(PEN_LINKS) | {tip}
        for j in range(p.getNumJoints(self.robot.body, physicsClientId=self.client)):
            info = p.getJointInfo(self.robot.body, j, physicsClientId=self.client)
            if info[12].decode() == tip and info[16] >= 0:
                parent = p.getJointInfo(self.robot.body, info[16], physicsClientId=self.client)[12].decode()
                if "pen" in parent.lower():
                    pen.add(parent)
        self.links = {-1} | {j for name, j in names.items() if name not in pen}

    def set_base(self, base) -> None:
        from ..robot import model

        model.set_base(self.robot, self.client, base[:3])
        if self.robot.lift_joint >= 0:
            self.p.resetJointState(self.robot.body, self.robot.lift_joint, float(base[3]) if len(base) > 3 else 0.0,
                                   physicsClientId=self.client)

    def touching(self, q: np.ndarray) -> np.ndarray:
        """(L,) bool: the arm at each row of q (L, n) has a link other than the pen on the wall."""
        p, c, body = self.p, self.client, self.robot.body
        out = np.zeros(len(q), dtype=bool)
        joints = [int(j) for j in self.robot.arm_joints]
        for i, row in enumerate(q):      # one call sets the arm (as resetJointState joint by joint would)
            p.resetJointStatesMultiDof(body, joints, [[float(v)] for v in row], physicsClientId=c)
            hits = [h for h in p.getClosestPoints(body, self.wall, PROBE_DISTANCE, physicsClientId=c)
                    if h[3] in self.links]
            if not hits:
                continue
            on_link = np.array([h[5] for h in hits])
            on_wall = np.array([h[6] for h in hits])
            gap = np.array([h[8] for h in hits])
            behind = np.einsum("ij,ij->i", on_link - on_wall, self.normals[self.tree.query(on_wall)[1]]) < 0
            out[i] = bool(np.any((gap <= TOUCH_DISTANCE) | behind))
        return out

    def close(self) -> None:
        if self.p.isConnected(self.client):
            self.p.disconnect(self.client)


def _resolve(solve, base, positions, axes, q_prev, seed, options, q_first=None):
    """Re-solve a run's poses one after another, each from the previous pose's joints (the
    robot's IK, :func:`ssk_cli.robot.ik.solve_in_base`, on the targets in the frame of ``base``
    (x, y, yaw[, lift]) — what ``robot.lift.solve_lifted`` solves —, the chain read once) when
    ``solve`` is that judge; any other ``solve`` is called pose by pose (the compiled
    ``plan.ik_runs.solve_lifted`` by :func:`ik_runs.resolve_each`, the same calls). With ``q_first`` (L, n),
    the poses' first solutions, it stops once 3 re-solved poses in a row lie within REJOIN rad of
    them. Returns (ok (L,), q (L, n), tried (L,) the poses re-solved)."""
    from ..robot import ik, lift as lift_mod, model
    from . import ik_runs

    if solve is ik_runs.solve_lifted:          # the same calls, the chain and the base's frame found once
        ok, out = ik_runs.resolve_each(base, positions, axes, q_prev, seed=seed, **options)
        return ok, out, np.ones(len(positions), bool)
    if solve not in (lift_mod.solve_lifted, ik.solve_pen_poses):
        out = np.empty((len(positions), len(q_prev)))
        ok = np.zeros(len(positions), dtype=bool)
        q = q_prev
        for i in range(len(positions)):
            res = solve(base, positions[i:i + 1], axes[i:i + 1], q_start=q, restarts=0, seed=seed, **options)
            ok[i], out[i] = bool(res.ok[0]), res.q[0]
            q = res.q[0] if ok[i] else q
        return ok, out, np.ones(len(positions), bool)
    chain = ik.arm_chain(options.get("urdf"), options.get("pen_length"), options.get("tip", model.TIP_LINK))
    base = np.asarray(base, dtype=float).reshape(-1)
    W = chain.base_transform(base[:3])
    lift = np.array([0.0, 0.0, base[3] if len(base) > 3 else 0.0])
    pos_b = (np.asarray(positions, float) - lift - W[:3, 3]) @ W[:3, :3]
    axes_b = np.asarray(axes, float) @ W[:3, :3]
    axes_b /= np.linalg.norm(axes_b, axis=1, keepdims=True)
    out = np.empty((len(positions), len(q_prev)))
    ok = np.zeros(len(positions), dtype=bool)
    q, missed, met = q_prev, 0, 0
    tried = np.zeros(len(positions), dtype=bool)
    for i in range(len(positions)):
        tried[i] = True
        res = ik.solve_in_base(chain, pos_b[i:i + 1], axes_b[i:i + 1], q_start=q, restarts=0, seed=seed,
                               warm_start=False)
        ok[i] = bool(res.ok[0])
        out[i] = res.q[0]
        missed = 0 if ok[i] else missed + 1
        if ok[i]:
            q = res.q[0]
        elif missed >= RESOLVE_GIVE_UP:      # the branch ends here: the rest keep their own solutions
            break
        met = met + 1 if ok[i] and q_first is not None and np.abs(out[i] - q_first[i]).max() < REJOIN else 0
        if met >= 3:                         # back on the first solutions: they follow on from here
            break
    return ok, out, tried


#: runs per job when the check runs on several worker processes (fixed: the jobs depend on the
#: plan alone; the merge makes the result that of one process anyway, see :func:`check_runs`)
CHUNK_RUNS = 48


@dataclass
class _Checker:
    """What every run's check reads (:func:`_check_run`): the poses, bases (J, 4), the IK
    ``solve`` and ``verify``, the drawing speed (m/s), joint speed limits (n,), seed, IK keywords."""

    poses: object
    bases: np.ndarray
    solve: object
    verify: object
    speed: float
    velocity_limits: np.ndarray
    seed: int
    options: dict
    pen_axes: np.ndarray | None = None


def _check_run(c: _Checker, r: int, row, q_of: dict, report: MotionReport, probe) -> list:
    """Run ``r`` = ``row`` (base, first, last) checked as a motion (jumps repaired, touches moved
    to another posture or base); ``q_of`` and ``report`` updated; returns its segments."""
    b, f, l = (int(v) for v in row)
    pos = c.poses.position
    axes = -c.poses.normal if c.pen_axes is None else c.pen_axes
    report.checked_runs += 1
    idx = np.arange(f, l + 1)
    q = np.array([q_of[(b, int(i))] for i in idx])
    q, ok = _repair_jumps(q, idx, b, pos, axes, c.bases, q_of, c.solve, c.speed, c.velocity_limits, c.seed,
                          c.options, report)
    base_of = np.full(len(idx), b)
    if probe is not None:
        probe.set_base(c.bases[b])
        touch = probe_sampled(probe, q, pos[idx])
        if touch.any():
            report.collisions += [int(i) for i in idx[touch]]
            base_of, q = _untouch(r, b, idx, touch, q, pos, axes, c.bases, c.verify, probe, c.seed, c.options)
            for i, bb, qrow in zip(idx, base_of, q):
                q_of[(int(bb), int(i))] = qrow
                if bb != b:
                    report.moved[int(i)] = int(bb)
            ok = (base_of[1:] == base_of[:-1]) & joint_steps(q, pos[idx], c.speed, c.velocity_limits)
            report.reposed += int(np.count_nonzero(touch & (base_of == b)))
    return _segments(idx, base_of, ok, report)


def check_runs(pieces: np.ndarray, poses, bases: np.ndarray, q_of: dict, solve, *, speed: float,
               velocity_limits: np.ndarray, seed: int = 0, options: dict | None = None,
               probe: WallProbe | None = None, verify=None, workers: int = 1,
               probe_factory=None, pen_axes=None) -> tuple[np.ndarray, MotionReport]:
    """Check every run (base, first, last) of ``pieces`` (R, 3) as a motion; return the runs
    after splitting (R', 3) and the report. ``q_of[(base, pose)]`` holds the IK solutions and
    is updated with re-solved ones; ``solve`` is the IK (``robot.lift.solve_lifted``);
    ``verify`` (default ``solve``) the IK a pose must pass from a new posture or base (cover's
    margin solver). Poses where a link touches the wall get another posture from the same base,
    else another base of ``bases`` (``report.moved``: pose -> base); the run is split where its
    base or posture changes. ReachError naming the run and its poses when neither is possible.

    ``workers`` > 1 (and more than :data:`CHUNK_RUNS` runs): chunks of runs are checked in worker
    processes (:func:`ssk_cli.workers.process_map`, forked: they read the arguments as they are),
    each with its own probe from ``probe_factory()`` (None: no probe), and merged in run order;
    a chunk whose runs read a joint entry an earlier chunk rewrote (a pose shared at a seam) is
    checked again in this process after the merge of those before it. The result is therefore
    the one-process result, for any ``workers``. ``pen_axes`` (N, 3): the pen axis each pose is
    solved with (default −normal; cover's tilted ones)."""
    axes = None if pen_axes is None else np.asarray(pen_axes, dtype=float)
    c = _Checker(poses, bases, solve, verify or solve, speed, velocity_limits, seed, options or {}, axes)
    pieces = np.asarray(pieces, dtype=np.int64).reshape(-1, 3)
    from .. import workers as W

    if workers > 1 and len(pieces) > CHUNK_RUNS and W.can_fork():
        return _check_parallel(c, pieces, q_of, probe, probe_factory, workers)
    report = MotionReport()
    out = []
    for r, row in enumerate(pieces):
        out += _check_run(c, r, row, q_of, report, probe)
    return np.array(out, dtype=np.int64).reshape(-1, 3), report


class _Overlay(dict):
    """A worker's view of the parent's joints ``base`` {(base, pose): q}: reads fall through to
    it, writes stay here (they are the chunk's result)."""

    def __init__(self, base: dict):
        super().__init__()
        self.base = base

    def __missing__(self, key):
        return self.base[key]


#: the parallel check's arguments, set before the workers fork (they inherit them; never pickled)
_JOB: dict = {}


def _check_chunk(span):
    """A worker's job: runs ``span`` = (first, end) checked against the inherited arguments and
    this process's own probe. Returns (segments, MotionReport, joints written, None) or, when
    the chunk fails, (None, None, None, the exception) — raised in order by the merge."""
    c, pieces = _JOB["checker"], _JOB["pieces"]
    if "probe" not in _JOB:
        factory = _JOB["probe_factory"]
        _JOB["probe"] = factory() if factory is not None else None
    writes, report, out = _Overlay(_JOB["q_of"]), MotionReport(), []
    try:
        for r in range(*span):
            out += _check_run(c, r, pieces[r], writes, report, _JOB["probe"])
    except Exception as exc:            # noqa: BLE001 - handed to the merge, which decides
        return None, None, None, exc
    return out, report, dict(writes), None


def _merge_report(into: MotionReport, part: MotionReport) -> None:
    into.splits += part.splits
    into.seams += part.seams
    into.repaired += part.repaired
    into.collisions += part.collisions
    into.checked_runs += part.checked_runs
    into.reposed += part.reposed
    into.moved.update(part.moved)


def _reads_written(pieces: np.ndarray, span, written: dict) -> bool:
    """True when a run of ``pieces[span[0]:span[1]]`` reads a joint entry (its base, one of its
    poses) that ``written`` {(base, pose): q} holds."""
    if not written:
        return False
    keys = np.array(list(written), dtype=np.int64).reshape(-1, 2)
    for b, f, l in pieces[span[0]:span[1]]:
        if np.any((keys[:, 0] == b) & (keys[:, 1] >= f) & (keys[:, 1] <= l)):
            return True
    return False


def _check_parallel(c: _Checker, pieces: np.ndarray, q_of: dict, probe, probe_factory, workers: int):
    """:func:`check_runs` on worker processes, merged in run order (see there)."""
    from .. import workers as W

    spans = [(a, min(a + CHUNK_RUNS, len(pieces))) for a in range(0, len(pieces), CHUNK_RUNS)]
    _JOB.clear()
    _JOB.update(checker=c, pieces=pieces, q_of=q_of, probe_factory=probe_factory)
    try:
        results = W.process_map(_check_chunk, spans, workers)
    finally:
        own = _JOB.get("probe")       # made here when the map ran inline (inside a worker)
        _JOB.clear()
        if own is not None:
            own.close()
    report, out, written = MotionReport(), [], {}
    for span, (segs, part, writes, exc) in zip(spans, results):
        if _reads_written(pieces, span, written):
            part, segs, writes = MotionReport(), [], _Overlay(q_of)   # again here, on the merged joints
            for r in range(*span):
                segs += _check_run(c, r, pieces[r], writes, part, probe)
            writes, exc = dict(writes), None
        if exc is not None:
            raise exc
        q_of.update(writes)
        written.update(writes)
        _merge_report(report, part)
        out += segs
    return np.array(out, dtype=np.int64).reshape(-1, 3), report


def probe_sampled(probe: WallProbe, q: np.ndarray, positions: np.ndarray, spacing: float = PROBE_SPACING) -> np.ndarray:
    """(L,) bool touch of a run's joints ``q`` (L, 7) at tips ``positions`` (L, 3) m, probed at
    poses about ``spacing`` m of path apart (the first and last always), then at every pose
    between a touching probe and its neighbouring probes; poses not probed count as clear."""
    n = len(q)
    if n <= 2 or spacing <= 0:
        return probe.touching(q)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(positions, axis=0), axis=1))]
    picked = np.unique(np.r_[np.searchsorted(s, np.arange(0.0, s[-1], spacing)), n - 1])
    out = np.zeros(n, dtype=bool)
    out[picked] = probe.touching(q[picked])
    near = np.zeros(n, dtype=bool)
    for k in np.flatnonzero(out[picked]):
        lo = picked[k - 1] if k > 0 else 0
        hi = picked[k + 1] if k + 1 < len(picked) else n - 1
        near[lo:hi + 1] = True
    near[picked] = False
    if near.any():
        out[near] = probe.touching(q[near])
    return out


def _repair_jumps(q, idx, b, pos, axes, bases, q_of, solve, speed, velocity_limits, seed, options, report):
    """A run's joints re-solved pose by pose from the previous pose's when it jumps, from the
    pose before its first jump on (the steps before it are kept) until the re-solved joints meet
    the first solutions again (:data:`REJOIN` rad for 3 poses: the rest already follow them);
    returns (q (L, 7), ok (L-1,) per step)."""
    ok = joint_steps(q, pos[idx], speed, velocity_limits)
    if ok.all():
        return q, ok
    k0 = int(np.argmin(ok))                       # the first step that jumps: poses k0 + 1 .. re-solved
    good, q_new, tried = _resolve(solve, bases[b], pos[idx[k0 + 1:]], axes[idx[k0 + 1:]], q[k0], seed, options,
                                  q_first=q[k0 + 1:])
    q_try = q.copy()
    q_try[k0 + 1:][good] = q_new[good]
    failed = np.zeros(len(ok), bool)
    failed[k0:] = tried & ~good
    ok_try = joint_steps(q_try, pos[idx], speed, velocity_limits) & ~failed
    if ok_try.sum() <= ok.sum():
        return q, ok
    report.repaired += int(ok_try.sum() - ok.sum())
    for i, row in zip(idx, q_try):
        q_of[(b, int(i))] = row
    return q_try, ok_try


def _segments(idx: np.ndarray, base_of: np.ndarray, ok: np.ndarray, report: MotionReport) -> list:
    """A run's poses ``idx`` (L,) cut into runs (base, first, last): after a jump on one base
    the next run starts again at the pose before it (the pen lifts, the arm changes posture,
    the pen comes down where it left), and where the base changes the next base's run starts."""
    out, start = [], 0
    for k in np.flatnonzero(~ok):            # step k -> k + 1 is not drawn as one motion
        same = base_of[k] == base_of[k + 1]
        out.append((int(base_of[start]), int(idx[start]), int(idx[k])))
        start = k if same else k + 1
        report.splits += 1
        report.seams.append(int(idx[k]))
    out.append((int(base_of[start]), int(idx[start]), int(idx[-1])))
    return out


def _alternative_posture(q: np.ndarray, turn: float) -> np.ndarray:
    """A starting posture (T, 7) for re-solving poses whose arm touches the wall: the elbow of
    ``q`` (T, 7) swung about the shoulder–wrist line (J3 turned by ``turn`` rad, J1 half against it)."""
    start = np.array(q, dtype=float, copy=True)
    if start.shape[1] >= 7:               # a redundant arm: swing the elbow (third joint)
        start[:, 2] += turn
        start[:, 0] -= 0.5 * turn
    else:                                 # no redundancy: another IK branch of the wrist and base joint
        start[:, -2] = -start[:, -2]
        start[:, 0] += turn
    return start


def _repose(base, idx: np.ndarray, q: np.ndarray, pos, axes, verify, probe, seed, options):
    """Postures from ``base`` for poses ``idx`` (T,) (in drawing order) whose joints ``q`` (T, 7)
    touch the wall: each pose is solved from the previous pose's new joints when it follows
    it (one smooth motion), else from :func:`_alternative_posture` turns of its own joints,
    then from :data:`ALT_RANDOM_POSTURES` random postures (``robot.ik.restart_postures``), and
    kept when ``verify`` accepts it and the probe sees no touch. Returns (ok (T,), joints (T, 7))."""
    from ..robot import ik

    chain = ik.arm_chain(options.get("urdf"), options.get("pen_length"), options.get("tip", ik.TIP))
    spread = list(ik.restart_postures(chain, ALT_RANDOM_POSTURES, seed))
    ok, out = np.zeros(len(idx), bool), q.copy()
    for k, i in enumerate(idx):
        follows = k > 0 and ok[k - 1] and idx[k - 1] == i - 1
        starts = ([out[k - 1]] if follows else []) + [_alternative_posture(q[k:k + 1], t)[0]
                                                      for t in ALT_ELBOW_TURNS] + spread
        for start in starts:
            res = verify(base, pos[i:i + 1], axes[i:i + 1], q_start=start, restarts=0, seed=seed, **options)
            if bool(res.ok[0]) and not probe.touching(np.asarray(res.q)[:1])[0]:
                ok[k], out[k] = True, np.asarray(res.q)[0]
                break
    return ok, out


def _untouch(run: int, b: int, idx, touch, q, pos, axes, bases, verify, probe, seed, options):
    """New joints for a run's poses whose arm touches the wall (``touch`` (L,) bool): another
    posture from base ``b`` (``verify``-ed IK seeded from :func:`_alternative_posture`, no
    touch), else the first other base of ``bases`` that draws them without touching. Returns
    (base of each pose (L,), joints (L, 7)); ReachError when some pose has neither."""
    from ..errors import ReachError

    base_of, q = np.full(len(idx), b), q.copy()
    good = _repose(bases[b], idx[touch], q[touch], pos, axes, verify, probe, seed, options)
    q[np.flatnonzero(touch)[good[0]]] = good[1][good[0]]
    todo = np.flatnonzero(touch)[~good[0]]
    for other in range(len(bases)):
        if other == b or not todo.size:
            continue
        res = verify(bases[other], pos[idx[todo]], axes[idx[todo]], seed=seed, **options)
        good = np.asarray(res.ok, bool)
        if good.any():
            probe.set_base(bases[other])
            good[good] = ~probe.touching(np.asarray(res.q)[good])
            probe.set_base(bases[b])
        base_of[todo[good]], q[todo[good]] = other, np.asarray(res.q)[good]
        todo = todo[~good]
    if todo.size:
        where = pos[idx[todo[0]]]
        raise ReachError(f"run {run} (poses {idx[0]}..{idx[-1]}, base pose {b}): at {todo.size} poses (first pose "
                         f"{idx[todo[0]]}, x={where[0]:.3f} y={where[1]:.3f} z={where[2]:.3f} m) a link of the arm "
                         f"touches the wall in every posture tried and no other base pose draws them; move the "
                         f"drawing away from the corner or obstacle there")
    return base_of, q
