"""Pen-down runs checked as continuous joint-space motions (beyond the paper's per-pose IK).

A run is drawn as one joint-space motion through the IK solutions of its poses, in drawing
order, at the drawing speed. It passes when

* every step stays on one IK branch: no joint moves more than :data:`BRANCH_STEP` rad between
  two consecutive poses (they are millimetres apart; a jump is the arm flipping its elbow or
  wrist mid-stroke),
* every joint keeps within its speed limit at the drawing speed (and within its position
  limits, which the IK guarantees),
* no link but the pen touches the wall (pybullet closest-point queries, robot against the wall
  mesh, at every pose of the run).

A run that jumps is first re-solved pose by pose from the previous pose's joints; if it still
jumps it is split there into two runs of the same base that share the pose before the jump (the
pen lifts, the arm changes posture, the pen comes down where it left), and the seam reported.
Poses where a link touches the wall are reported (the caller warns).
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


@dataclass
class MotionReport:
    """What the check found: runs split (count), seams (pose index after which a run was cut),
    jumps repaired by re-solving, and poses whose arm touches the wall from every posture."""

    splits: int = 0
    seams: list = field(default_factory=list)
    repaired: int = 0
    collisions: list = field(default_factory=list)
    checked_runs: int = 0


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

    def __init__(self, surface, *, urdf=None, pen_length=None, lift=None, near=None):
        from ..robot import model
        from ..robot.bullet import import_pybullet

        p = self.p = import_pybullet()
        self.client = p.connect(p.DIRECT)
        if lift is not None:
            from ..robot.lift import lift_urdf_path

            urdf, pen_length = str(lift_urdf_path(lift, pen_length)), None
        self.robot = model.load_robot(self.client, urdf=urdf, pen_length=pen_length)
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
        self.links = {-1} | {j for name, j in names.items() if name not in PEN_LINKS}

    def set_base(self, base) -> None:
        from ..robot import model

        model.set_base(self.robot, self.client, base[:3])
        if self.robot.lift_joint >= 0:
            self.p.resetJointState(self.robot.body, self.robot.lift_joint, float(base[3]) if len(base) > 3 else 0.0,
                                   physicsClientId=self.client)

    def touching(self, q: np.ndarray) -> np.ndarray:
        """(L,) bool: the arm at each row of q (L, 7) has a link other than the pen on the wall."""
        p, c, body = self.p, self.client, self.robot.body
        out = np.zeros(len(q), dtype=bool)
        for i, row in enumerate(q):
            for j, v in zip(self.robot.arm_joints, row):
                p.resetJointState(body, j, float(v), physicsClientId=c)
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


def _resolve(solve, base, positions, axes, q_prev, seed, options):
    """Re-solve a run's poses one after another, each from the previous pose's joints."""
    out = np.empty((len(positions), len(q_prev)))
    ok = np.zeros(len(positions), dtype=bool)
    q = q_prev
    for i in range(len(positions)):
        res = solve(base, positions[i:i + 1], axes[i:i + 1], q_start=q, restarts=0, seed=seed, **options)
        ok[i] = bool(res.ok[0])
        out[i] = res.q[0]
        if ok[i]:
            q = res.q[0]
    return ok, out


def check_runs(pieces: np.ndarray, poses, bases: np.ndarray, q_of: dict, solve, *, speed: float,
               velocity_limits: np.ndarray, seed: int = 0, options: dict | None = None,
               probe: WallProbe | None = None) -> tuple[np.ndarray, MotionReport]:
    """Check every run (base, first, last) of ``pieces`` (R, 3) as a motion; return the runs
    after splitting (R', 3) and the report. ``q_of[(base, pose)]`` holds the IK solutions and
    is updated with re-solved ones; ``solve`` is the IK (``robot.lift.solve_lifted``)."""
    options = options or {}
    report = MotionReport()
    out = []
    pos, axes = poses.position, -poses.normal
    last_base = None
    for b, f, l in np.asarray(pieces, dtype=np.int64):
        report.checked_runs += 1
        idx = np.arange(f, l + 1)
        q = np.array([q_of[(int(b), int(i))] for i in idx])
        ok = joint_steps(q, pos[idx], speed, velocity_limits)
        if not ok.all():
            good, q_new = _resolve(solve, bases[b], pos[idx[1:]], axes[idx[1:]], q[0], seed, options)
            q_try = np.vstack([q[:1], np.where(good[:, None], q_new, q[1:])])
            ok_try = joint_steps(q_try, pos[idx], speed, velocity_limits) & np.r_[good]
            if ok_try.sum() > ok.sum():
                report.repaired += int(ok_try.sum() - ok.sum())
                q, ok = q_try, ok_try
                for i, row in zip(idx, q):
                    q_of[(int(b), int(i))] = row
        if probe is not None:
            if last_base != b:
                probe.set_base(bases[b])
                last_base = b
            touch = probe.touching(q)
            report.collisions += [int(i) for i in idx[touch]]
        # split after every jump: the next run starts again at the pose before the jump (the pen
        # lifts, the arm changes posture, the pen comes down where it left), so no step is lost
        jumps = np.flatnonzero(~ok)
        starts = np.r_[0, jumps]
        ends = np.r_[jumps, len(idx) - 1]
        for s_, e in zip(starts, ends):
            out.append((int(b), int(idx[s_]), int(idx[e])))
        report.splits += len(jumps)
        report.seams += [int(idx[k]) for k in jumps]
    return np.array(out, dtype=np.int64).reshape(-1, 3), report
