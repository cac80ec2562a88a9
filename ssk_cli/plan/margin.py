"""Plans with a margin for model error: the wall may lie anywhere within ±M of its model.

The real wall is not its scan: the paper handles up to 5 cm of model error. A pose drawn on a
wall displaced by s along the normal puts the pen tip at ``p + s n`` (the impedance controller
follows the wall), so a pose is verified at the offsets s ∈ {−M, 0, +M} and at its hop point
``pen_lift`` in front (any pose may start or end a run once strokes are split and ordered), so
that cover's IK repair moves poses that fail to other or new bases. The pen-up hops (approach
and retreat along the normal, :mod:`.motion`) are fixed in the model's frame and verified where
they are; pen-up travel lies as far out as the arm reaches (:func:`travel_heights`). The
default pen lift clears the margin: M + 2 cm.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import tolerances as T
from ..errors import ReachError
from . import motion as motion_mod
from . import tilt as tilt_mod

#: resolution (m) of the margin reported when the asked one cannot be met
MARGIN_STEP = 0.005
#: the default pen lift clears the margin by this much (m)
CLEARANCE = T.MARGIN_CLEARANCE


class PoseMargins:
    """What each pose is verified against: the model-error margin (m), ``default`` for every pose
    but those of ``margin`` {position bytes: m} (poses that hold less, :func:`best_tilted_margins`), and
    the pen axis, −normal for every pose but those of ``axis`` {position bytes: (pen axis (3,),
    −normal (3,))} (poses drawn with a tilted pen, :mod:`.tilt`). Called with positions (N, 3) m
    (rows of the poses' ``position``), returns (N,) m."""

    def __init__(self, default: float, positions: np.ndarray | None = None, margins: np.ndarray | None = None,
                 tilted: np.ndarray | None = None, axes: np.ndarray | None = None, normals: np.ndarray | None = None):
        self.default = float(default)
        self.margin = {}
        self.axis = {}
        if positions is not None:
            for p, m in zip(np.asarray(positions, dtype=float), np.asarray(margins, dtype=float)):
                self.margin[p.tobytes()] = float(m)
        if tilted is not None:
            for p, a, n in zip(np.asarray(tilted, dtype=float), np.asarray(axes, dtype=float),
                               np.asarray(normals, dtype=float)):
                self.axis[p.tobytes()] = (np.array(a, dtype=float), -np.array(n, dtype=float))

    def __call__(self, positions: np.ndarray) -> np.ndarray:
        rows = np.ascontiguousarray(positions, dtype=float).reshape(-1, 3)
        return np.array([self.margin.get(r.tobytes(), self.default) for r in rows])

    def of_poses(self, positions: np.ndarray) -> np.ndarray:
        """(N,) m, the ``pose_margin`` dataset of a plan of these poses."""
        return self(positions)

    def axes_of(self, positions: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """(N, 3) the unit pen axis each pose (positions, normals (N, 3)) is drawn with: −normal,
        or its tilted axis."""
        return self._tilted(positions, -np.array(normals, dtype=float).reshape(-1, 3), 0)

    def along(self, positions: np.ndarray, pen_axes: np.ndarray) -> np.ndarray:
        """(N, 3) the direction into the wall along which the poses' tips ±margin and hop lie:
        −normal for the tilted poses, the given ``pen_axes`` (N, 3) (the untilted ones' −normal)
        for the others."""
        return self._tilted(positions, np.array(pen_axes, dtype=float).reshape(-1, 3), 1)

    def _tilted(self, positions: np.ndarray, out: np.ndarray, item: int) -> np.ndarray:
        """``out`` (N, 3) with the rows of the tilted poses among ``positions`` (N, 3) replaced
        by item ``item`` of their ``axis`` entry (0: the pen axis, 1: the −normal)."""
        if self.axis:
            rows = np.ascontiguousarray(positions, dtype=float).reshape(-1, 3)
            for k, r in enumerate(rows):
                hit = self.axis.get(r.tobytes())
                if hit is not None:
                    out[k] = hit[item]
        return out


def margin_solver(solve, margin, lift: float = 0.0):
    """Wrap an IK ``solve(base_pose, positions, pen_axes, **options) -> IKResult`` (robot.ik)
    so that a target counts as reached only when the targets ``margin`` m in front of and behind
    it along the normal, and the hop point ``lift`` m in front (where a run starting or ending
    there is approached and left), are reached too (each seeded from the target's own solution,
    with the target's pen axis). ``margin`` is a number or a :class:`PoseMargins` (each target its
    own margin). The normal is −``pen_axes``, or ``along`` (N, 3) (the direction into the wall,
    given for poses drawn with a tilted pen; a PoseMargins knows its tilted poses' own). The
    returned result's ``q`` is the solution at the target itself. Both 0: ``solve`` itself."""
    if not isinstance(margin, PoseMargins):
        margin = PoseMargins(float(margin))
    if not margin.margin and margin.default == 0 and lift == 0:
        return solve

    def solve_with_margin(base_pose, positions, pen_axes, along=None, **options):
        res = solve(base_pose, positions, pen_axes, **options)
        ok = np.asarray(res.ok, dtype=bool).copy()
        if not ok.any():
            return res
        p, axes = np.asarray(positions, dtype=float), np.asarray(pen_axes, dtype=float)
        into = margin.along(p, axes) if along is None else np.asarray(along, dtype=float).reshape(-1, 3)
        m = margin(p)
        for sign in (-1.0, 1.0, None):
            step = np.full(len(p), float(lift)) if sign is None else sign * m
            sel = np.flatnonzero(ok & (step != 0))
            if not sel.size:
                continue
            seeded = {**options, "q_start": np.asarray(res.q)[sel]}
            ok[sel] &= np.asarray(solve(base_pose, p[sel] - step[sel, None] * into[sel], axes[sel], **seeded).ok,
                                  dtype=bool)
        return type(res)(ok=ok, q=res.q, position_error=res.position_error, axis_error=res.axis_error)

    return solve_with_margin


#: poses solved from the arm's rest posture in a batch: every SEED_STRIDE-th (in drawing order);
#: the others start from the solution of the anchor before them (millimetres away)
SEED_STRIDE = 16


def seeded_solver(solve, stride: int = SEED_STRIDE):
    """Wrap an IK ``solve(base_pose, positions, pen_axes, **options) -> IKResult`` so a large
    batch costs a few iterations a pose: the anchors (every ``stride``-th target, in the given
    order — drawing order, where neighbours are millimetres apart) are solved as ``solve``
    solves them, the others start from their anchor's solution (``q_start`` (N, 7)), each
    target still judged by ``solve``'s own tolerances (an exact verification, not an
    interpolation); targets that fail from there are solved again as ``solve`` would alone
    (rest posture, warm starts, restarts). A batch given its own ``q_start``, or of fewer than
    2 × ``stride`` targets, goes to ``solve`` as it is."""
    stride = max(int(stride), 1)

    def solve_seeded(base_pose, positions, pen_axes, q_start=None, **options):
        p, axes = np.asarray(positions, dtype=float), np.asarray(pen_axes, dtype=float)
        n = len(p)
        if q_start is not None or n < 2 * stride or stride == 1:
            return solve(base_pose, p, axes, q_start=q_start, **options)
        anchors = np.arange(0, n, stride)
        first = solve(base_pose, p[anchors], axes[anchors], **options)
        q = np.zeros((n, np.asarray(first.q).shape[1]))
        ok = np.zeros(n, dtype=bool)
        pos_err, ang_err = np.zeros(n), np.zeros(n)
        q[anchors], ok[anchors] = first.q, first.ok
        pos_err[anchors], ang_err[anchors] = first.position_error, first.axis_error
        rest = np.setdiff1d(np.arange(n), anchors)
        seed_of = anchors[np.minimum(rest // stride, len(anchors) - 1)]
        for idx, start in ((rest, q[seed_of]), (None, None)):
            if idx is None:                         # those that failed from their anchor: alone
                idx = rest[~ok[rest]]
                if not idx.size:
                    break
            res = solve(base_pose, p[idx], axes[idx], q_start=start, **options)
            good = np.asarray(res.ok, dtype=bool)
            take = good | (start is None)
            q[idx[take]], ok[idx[take]] = np.asarray(res.q)[take], good[take]
            pos_err[idx[take]] = np.asarray(res.position_error)[take]
            ang_err[idx[take]] = np.asarray(res.axis_error)[take]
            if start is not None:
                ok[idx[~good]] = False
        return type(first)(ok=ok, q=q, position_error=pos_err, axis_error=ang_err)

    return solve_seeded


def _levels(margin: float, floor: float, step: float) -> list[float]:
    """The margins tried (m): ``margin``, the multiples of ``step`` below it, then ``floor``."""
    levels = [float(margin)] + [float(v) for v in np.arange(np.floor((margin - 1e-9) / step) * step, floor - 1e-9,
                                                             -step) if v < margin - 1e-9]
    if levels[-1] > floor + 1e-12:
        levels.append(float(floor))
    return levels


def best_margins(solve, bases: np.ndarray, positions: np.ndarray, normals: np.ndarray, bad: np.ndarray,
                 margin: float, floor: float, lift: float, *, reach: float, step: float = MARGIN_STEP, **options):
    """Each pose's best achievable margin over every base that might reach it, computed once,
    the pen along −normal: :func:`best_tilted_margins` without tilt. Returns (held (B,) m,
    holders (B, J) bool, q {(base, pose index): joints})."""
    held, holders, q, _ = best_tilted_margins(solve, bases, positions, normals, bad, margin, floor, lift,
                                              reach=reach, step=step, max_tilt_deg=0.0, **options)
    return held, holders, q


def best_tilted_margins(solve, bases: np.ndarray, positions: np.ndarray, normals: np.ndarray, bad: np.ndarray,
                        margin: float, floor: float, lift: float, *, reach: float, step: float = MARGIN_STEP,
                        max_tilt_deg: float = 0.0, tilt_steps: int = tilt_mod.TILT_STEPS, **options):
    """Each pose's best achievable margin over every base that might reach it and every pen axis
    tried, computed once; for that margin the smallest tilt.

    For each pose ``bad`` (B,) the largest of ``margin``, the multiples of ``step`` below it and
    ``floor`` (m) at which some base of ``bases`` (J, 3|4) within ``reach`` m in the floor plane
    draws it by :func:`margin_solver` (the targets ±margin along the normal and the hop ``lift``
    m in front, all with one pen axis) with one of the pen axes of :func:`.tilt.candidate_axes`
    (−normal, then tilts up to ``max_tilt_deg`` in ``tilt_steps`` angles, smallest first), and
    every base that does at that margin with the first such axis. The search runs margin by
    margin from the largest down, axis by axis within a margin, base by base within an axis, on
    the poses still short (a pose stops at the first margin and axis some base meets). A (pose,
    base, axis) the base does not reach on the model wall (no margin, no hop) is not tried
    there again; the others start each level from that solution.

    Returns (held (B,) m, -1 where no base reaches the pose even at ``floor``; holders (B, J)
    bool, the bases that reach it at ``held`` with its axis; q {(base, pose index): (n,) joints
    there}; axes (B, 3) the pen axis each pose is held with, −normal where untilted or not held)."""
    bad = np.asarray(bad, dtype=np.int64)
    bases = np.asarray(bases, dtype=float)
    held = np.full(len(bad), -1.0)
    holders = np.zeros((len(bad), len(bases)), dtype=bool)
    q = {}
    P, N = positions[bad], normals[bad]
    tilts = tilt_mod.candidate_axes(N, max_tilt_deg, tilt_steps)
    axes = tilts[0][1].copy()
    near = np.linalg.norm(P[:, None, :2] - bases[None, :, :2], axis=2) <= reach        # (B, J)
    reached, start = {}, {}
    for m in _levels(margin, floor, step):
        for t, (_, X) in enumerate(tilts):
            todo_any = held < 0
            if not todo_any.any():
                break
            if t not in reached:          # the pose itself first, once per base and axis, on the poses still short
                reached[t] = _model_wall(solve, bases, P, X, near & todo_any[:, None], start, t, options)
            solver = margin_solver(solve, m, lift)
            for b in np.flatnonzero((reached[t] & todo_any[:, None]).any(axis=0)):
                todo = np.flatnonzero(todo_any & reached[t][:, b])
                seeded = {**options, "q_start": np.array([start[(t, int(b))][int(k)] for k in todo])}
                if m > 0 or lift:
                    seeded["along"] = -N[todo]
                res = solver(bases[b], P[todo], X[todo], **seeded)
                ok = np.asarray(res.ok, dtype=bool)
                holders[todo[ok], b] = True
                for k, qq in zip(todo[ok], np.asarray(res.q)[ok]):
                    q[(int(b), int(bad[k]))] = np.asarray(qq)
            won = todo_any & holders.any(axis=1)
            held[won] = m
            axes[won] = X[won]
    return held, holders, q, axes


def _model_wall(solve, bases, P, X, near, start: dict, t: int, options: dict) -> np.ndarray:
    """(B, J) bool: the poses P (B, 3) with pen axes X (B, 3) each base of ``bases`` (J, 3|4)
    marked in ``near`` (B, J) reaches on the model wall (no margin, no hop); their joints go to
    ``start[(t, base)]`` {pose row: q}."""
    reached = near.copy()
    for b in np.flatnonzero(near.any(axis=0)):
        sel = np.flatnonzero(near[:, b])
        res = solve(bases[b], P[sel], X[sel], **options)
        ok = np.asarray(res.ok, dtype=bool)
        reached[sel[~ok], b] = False
        start[(t, int(b))] = dict(zip(sel[ok].tolist(), np.asarray(res.q)[ok]))
    return reached


def ramp_tilts(solve, poses, bases: np.ndarray, point_base: np.ndarray, q_of: dict, margins: PoseMargins,
               lift: float, *, rate: float, seed: int = 0, **options) -> PoseMargins:
    """The tilted pens of ``margins`` ramped along their strokes (:func:`.tilt.ramped_axes`, at
    most ``rate`` deg per m of path), each pose whose axis that changes verified again from its
    base (``point_base`` (N,) into ``bases``) at its own margin with the hop ``lift`` by
    :func:`margin_solver` (seeded from its joints in ``q_of``, updated); a pose that fails keeps
    its axis. A pen whose tilt jumps between neighbouring poses turns fast under the impedance
    controller (simulated: ±1.6 N where 5 deg steps meet, ±0.15 N along a constant 15 deg).
    Returns the PoseMargins with the ramped axes."""
    if not margins.axis:
        return margins
    P, N = np.asarray(poses.position, dtype=float), np.asarray(poses.normal, dtype=float)
    axes = margins.axes_of(P, N)
    want = tilt_mod.ramped_axes(P, N, poses.stroke, axes, rate)
    change = np.flatnonzero(np.any(want != axes, axis=1) & (point_base >= 0))
    solver = margin_solver(solve, margins, lift)
    for b in np.unique(point_base[change]):
        sel = change[point_base[change] == b]
        seeded = dict(options)
        if all((int(b), int(i)) in q_of for i in sel):
            seeded["q_start"] = np.array([q_of[(int(b), int(i))] for i in sel])
        res = solver(bases[b], P[sel], want[sel], along=-N[sel], seed=seed, **seeded)
        ok = np.asarray(res.ok, dtype=bool)
        axes[sel[ok]] = want[sel[ok]]
        for i, qq in zip(sel[ok], np.asarray(res.q)[ok]):
            q_of[(int(b), int(i))] = np.asarray(qq)
    held = margins(P)
    low = np.flatnonzero(held < margins.default)
    tilted = np.flatnonzero(np.any(axes != -N, axis=1))
    return PoseMargins(margins.default, P[low], held[low], P[tilted], axes[tilted], N[tilted])


#: the gaps (m) beyond circle B at which :func:`facing_bases` places a base in front of short poses
FACING_GAPS = (0.01, 0.05, 0.10)
#: poses within this (m, floor plane) share one facing base
FACING_GROUP = 0.3


def facing_bases(positions: np.ndarray, normals: np.ndarray, base_radius: float, wall_tree, lift: float = 0.0,
                 *, group: float = FACING_GROUP, gaps=FACING_GAPS) -> np.ndarray:
    """Bases (K, 4) (x, y, yaw, lift) straight in front of poses (positions, normals (N, 3)),
    for poses at the edge of the arm's reach that the sampled candidates miss: the poses grouped
    greedily (each group: the poses within ``group`` m in the floor plane of its first), each
    group's base facing its mean floor-plane normal, its centre ``base_radius`` + each of ``gaps``
    m out from the group's centroid, kept where the wall (``wall_tree``, a KD-tree of its
    floor-plane samples) lies at least ``base_radius`` away. K = 0 for horizontal normals none."""
    xy = np.asarray(positions, dtype=float)[:, :2]
    nxy = np.asarray(normals, dtype=float)[:, :2]
    left = np.ones(len(xy), dtype=bool)
    out = []
    while left.any():
        first = int(np.flatnonzero(left)[0])
        mine = left & (np.linalg.norm(xy - xy[first], axis=1) <= group)
        left &= ~mine
        n = nxy[mine].mean(axis=0)
        if np.linalg.norm(n) < 1e-6:
            continue
        n /= np.linalg.norm(n)
        centre = xy[mine].mean(axis=0)
        yaw = float(np.arctan2(-n[1], -n[0]))
        for gap in gaps:
            c = centre + n * (float(base_radius) + float(gap))
            if wall_tree.query(c)[0] >= base_radius:
                out.append((c[0], c[1], yaw, float(lift)))
    return np.array(out, dtype=float).reshape(-1, 4)


def largest_margin(solve, base_pose, positions: np.ndarray, pen_axes: np.ndarray, margin: float,
                   step: float = MARGIN_STEP, lift: float | None = None, **options) -> float:
    """The largest multiple of ``step`` below ``margin`` (m) at which every target passes
    :func:`margin_solver` from ``base_pose`` with the hop ``lift`` m in front (default: the
    margin + CLEARANCE, as cover's default pen lift); -1.0 when not even margin 0 passes."""
    for m in np.arange(np.floor((margin - 1e-9) / step) * step, -1e-12, -step):
        hop = float(m) + CLEARANCE if lift is None else float(lift)
        res = margin_solver(solve, float(m), hop)(base_pose, positions, pen_axes, **options)
        if np.all(res.ok):
            return float(max(m, 0.0))
    return -1.0


def _refusal_bases(plan_bases: np.ndarray, assigned: np.ndarray, position: np.ndarray, near: float | None):
    """The bases :func:`pose_refusal` tries for one pose: its own (``assigned`` >= 0), else those
    within ``near`` m in the floor plane (nearest first; None or none within: the nearest)."""
    if assigned >= 0:
        return [int(assigned)]
    d = np.linalg.norm(plan_bases[:, :2] - position[:2], axis=1)
    within = np.flatnonzero(d <= near) if near is not None else np.zeros(0, dtype=np.int64)
    return [int(b) for b in within[np.argsort(d[within])]] if within.size else [int(np.argmin(d))]


#: poses without a base of their own that :func:`pose_refusal` tries from every base within reach
#: (each costs IK from every such base at every margin step)
REFUSAL_POSES_NEAR = 5


def pose_refusal(solve, plan_bases: np.ndarray, assigned: np.ndarray, positions: np.ndarray, normals: np.ndarray,
                 bad: np.ndarray, margin: float, lift: float | None = None, *, near: float | None = None,
                 **options) -> ReachError:
    """The error for poses ``bad`` that no base reaches within ±``margin`` (with the hop ``lift``
    in front; None = cover's default, margin + CLEARANCE): names the first poses and the margin
    that can be met for them from their bases (``assigned`` (N,) base index; -1 = none: every
    base within ``near`` m in the floor plane, for the first :data:`REFUSAL_POSES_NEAR` such
    poses, else the nearest base). "Out of reach even on the model wall" is said only when none
    of the bases tried reaches the pose itself (margin 0, no hop)."""
    met, on_model = margin, True
    tried_near = 0
    for i in bad[:50]:
        if assigned[i] < 0:
            if tried_near >= REFUSAL_POSES_NEAR:
                continue
            tried_near += 1
        cands = _refusal_bases(plan_bases, int(assigned[i]), positions[i], near)
        best = max(largest_margin(solve, plan_bases[b], positions[i:i + 1], -normals[i:i + 1], margin, lift=lift,
                                  **options) for b in cands)
        met = min(met, best)
        if met < 0:
            on_model = any(bool(np.all(solve(plan_bases[b], positions[i:i + 1], -normals[i:i + 1], **options).ok))
                           for b in cands)
            break
    names = ", ".join(str(int(i)) for i in bad[:5]) + (", …" if len(bad) > 5 else "")
    where = positions[bad[0]]
    hop = f"{lift:.3f}" if lift is not None else f"{margin + CLEARANCE:.3f}"
    if met >= 0:
        can = f"they are reached with a margin of {met:.3f} m: pass --model-error {met:.3f}"
    elif on_model:
        can = (f"they are reached on the model wall but not with the pen-up hop {hop} m in front of them: "
               f"pass a smaller --pen-lift (and --model-error)")
    else:
        can = "they are out of reach even on the model wall"
    return ReachError(f"with the wall anywhere within ±{margin:.3f} m of its model, {len(bad)} poses cannot be "
                      f"drawn from any base pose (poses {names}; first at x={where[0]:.3f} y={where[1]:.3f} "
                      f"z={where[2]:.3f} m); {can}, or move the drawing")


def hop_targets(plan, motion: motion_mod.Motion, rows: np.ndarray, travel: float | None = None):
    """Pen-up points of sequence ``rows``: (positions (2R, 3), pen axes (2R, 3), run (2R,)) —
    before the start and after the end of each run, ``travel`` m off the wall along the normal
    (default: the hop point, ``pen_lift``), the pen as at the pose (the plan's ``pen_axes``)."""
    pos, nrm, pen = plan.poses.position, plan.poses.normal, plan.pen_axes()
    pts, axes, run = [], [], []
    for r in rows:
        idx = motion_mod.run_points(plan.sequence[r])
        for i in (idx[0], idx[-1]):
            far, hop = motion_mod.hop_points(pos[i], nrm[i], motion, travel)
            pts.append(hop if travel is None else far)
            axes.append(pen[i])
            run.append(r)
    return np.array(pts).reshape(-1, 3), np.array(axes).reshape(-1, 3), np.array(run, dtype=np.int64)


def _hops_ok(plan, motion, solve, rows, travel=None, *, seed: int = 0, **options) -> np.ndarray:
    """(len(rows),) bool: both pen-up points of each run reached from its base."""
    ok = np.ones(len(rows), dtype=bool)
    rows = np.asarray(rows)
    for j in np.unique(plan.sequence[rows, 0]):
        sel = np.flatnonzero(plan.sequence[rows, 0] == j)
        pts, axes, _ = hop_targets(plan, motion, rows[sel], travel)
        res = np.asarray(solve(motion_mod.visit_pose(plan, j), pts, axes, seed=seed, **options).ok, dtype=bool)
        ok[sel] = res.reshape(-1, 2).all(axis=1)
    return ok


def check_hops(plan, motion: motion_mod.Motion, solve, margin: float, *, seed: int = 0, **options) -> None:
    """ReachError when the hop point (``pen_lift`` off the wall, where every approach starts and
    every lift ends) of a run cannot be reached from its base: names the runs and the margin
    (pen lift − 2 cm) that can be met there."""
    rows = np.arange(len(plan.sequence))
    bad_runs = rows[~_hops_ok(plan, motion, solve, rows, seed=seed, **options)]
    if not bad_runs.size:
        return
    lift = 0.0
    for trial in np.arange(np.floor((motion.pen_lift - 1e-9) / MARGIN_STEP) * MARGIN_STEP, 1e-9, -MARGIN_STEP):
        if _hops_ok(plan, replace(motion, pen_lift=float(trial)), solve, bad_runs, seed=seed, **options).all():
            lift = float(trial)
            break
    names = ", ".join(str(r) for r in bad_runs[:5]) + (", …" if len(bad_runs) > 5 else "")
    can = (f"a pen lift of {lift:.3f} m can be reached there (a margin of {max(lift - CLEARANCE, 0.0):.3f} m: "
           f"--model-error {max(lift - CLEARANCE, 0.0):.3f})" if lift > 0 else "no pen lift can be reached there")
    raise ReachError(f"the pen-up approach or retreat of {len(bad_runs)} runs (sequence rows {names}) cannot be "
                     f"reached with the pen {motion.pen_lift:.3f} m off the wall (`model_error` {margin:.3f}); "
                     f"{can}; or pass a smaller `pen_lift`, or move the drawing")


def travel_heights(plan, motion: motion_mod.Motion, solve, *, seed: int = 0, **options) -> np.ndarray:
    """(R,) m: per run, the largest of ``hop_out``, ``hop_out`` − 1 cm, … down to ``pen_lift``
    at which both its pen-up travel points are reached (pen-up travel keeps clear of a curved
    wall; close to the base the arm cannot back off as far)."""
    rows = np.arange(len(plan.sequence))
    heights = np.full(len(rows), motion.pen_lift)
    todo = rows
    for h in np.arange(motion.hop_out, motion.pen_lift + 1e-9, -0.01):
        if not todo.size:
            break
        ok = _hops_ok(plan, motion, solve, todo, travel=float(h), seed=seed, **options)
        heights[todo[ok]] = h
        todo = todo[~ok]
    return heights
