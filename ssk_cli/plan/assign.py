"""Phase 3 of :func:`~ssk_cli.plan.cover.plan_cover`: the drawing split among the bases, verified.

Drawing poses are assigned stroke by stroke (a stroke stays whole when one base can draw it:
:func:`assign_strokes`), each pose is verified by IK from its base with the pen along −normal
(:func:`verify_by_ik`; failures are reassigned, or new bases added: :func:`bases_for_orphans`),
the two runs at a seam share a pose (:func:`bridge_seams`), and the pen-down runs are checked as
joint-space motions (:func:`check_motion`). :func:`assign_and_verify` composes them.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import artifacts as A
from .. import progress
from ..errors import ReachError, SskWarning
from . import ik_runs, setcover
from .slab import Candidates
#: rounds of "reassign, else add bases" after IK failures
MAX_REPAIR_ROUNDS = 4


@dataclass
class Assignment:
    """Bases (J, 3) and centres (J, 2) after repair, the stroke pieces (P, 3) = (base, first,
    last), seams, each pose's base (N,), the IK joints q_of[(base, pose)] (7,), and the share of
    poses IK-verified from their base (0 when IK was not run)."""

    bases: np.ndarray
    centres: np.ndarray
    pieces: np.ndarray
    seams: int
    point_base: np.ndarray
    q_of: dict
    reachable_fraction: float
    added_bases: int = 0
    ik_first_pass: float | None = None


# ----------------------------------------------------------------------------------------
# stroke assignment
def _run_lengths(mask: np.ndarray) -> np.ndarray:
    """For a (L, J) bool array: run[i, j] = how many consecutive rows from i are true in column j."""
    n = len(mask)
    idx = np.arange(n)[:, None]
    nxt_false = np.where(~mask, idx, n)
    nxt_false = np.minimum.accumulate(nxt_false[::-1], axis=0)[::-1]
    return nxt_false - idx


def _margin_block(margin, first: int, last: int, cols: np.ndarray) -> np.ndarray:
    """Rows ``first..last`` and columns ``cols`` of ``margin`` (dense, or scipy.sparse: implicit 0) dense."""
    block = margin[first:last + 1]
    return block[:, cols].toarray() if hasattr(block, "toarray") else np.asarray(block[:, cols])


def assign_strokes(stroke_ranges: np.ndarray, drawable: np.ndarray, margin):
    """Split the drawing among bases: a stroke whole when one base can draw all of it (the one
    with the widest margin), else greedy longest pieces (fewest cuts for that stroke).

    stroke_ranges : (S, 2) first/last pose index of each stroke; drawable : (N, J) bool;
    margin : (N, J) m, how far inside the coverage circle each pose is (dense, or a
    ``scipy.sparse`` matrix whose missing entries are 0). Each stroke looks only at the bases
    that draw one of its poses (in column order, so ties go as over all columns).
    Returns (pieces (R, 3) int = (base, first, last), seams = number of cuts). Poses no base
    can draw are left out (the caller checks).
    """
    pieces = []
    seams = 0
    for first, last in stroke_ranges:
        block = drawable[first:last + 1]
        cols = np.flatnonzero(block.any(axis=0))
        if cols.size == 0:
            continue
        ok = block[:, cols]
        marg = _margin_block(margin, first, last, cols)
        whole = np.flatnonzero(ok.all(axis=0))
        if whole.size:
            worst = marg[:, whole].min(axis=0)
            pieces.append((int(cols[whole[np.argmax(worst)]]), int(first), int(last)))
            continue
        runs = _run_lengths(ok)
        i = 0
        parts = 0
        length = last - first + 1
        while i < length:
            best_len = runs[i].max()
            if best_len == 0:
                i += 1
                continue
            tied = np.flatnonzero(runs[i] == best_len)
            b = int(cols[tied[np.argmax(marg[i, tied])]])
            pieces.append((b, int(first + i), int(first + i + best_len - 1)))
            parts += 1
            i += best_len
        seams += max(parts - 1, 0)
    return np.array(pieces, dtype=np.int64).reshape(-1, 3), seams


def bridge_seams(pieces: np.ndarray, poses: A.Poses, bases: np.ndarray, drawable: np.ndarray,
                 verified: np.ndarray, q_of: dict, solve, seed: int, ik_options: dict) -> np.ndarray:
    """Let the two runs at a seam share a pose, so the step across the cut is drawn too.

    At a cut between a run of base a ending at pose i and a run of base b starting at i + 1,
    base a's run is extended to i + 1 when a can draw it (IK-verified when ``solve`` is given),
    else base b's run is extended back to i. ``point_base`` keeps one base per pose; the shared
    pose appears at the end of one run and the start of the next.
    """
    pieces = pieces.copy()
    stroke = poses.stroke
    cut = np.flatnonzero((pieces[1:, 1] == pieces[:-1, 2] + 1) & (stroke[pieces[1:, 1]] == stroke[pieces[:-1, 2]]))
    if cut.size == 0:
        return pieces

    def try_extend(pairs):  # pairs: (piece index, pose, base) -> bool ok each
        ok = drawable[pairs[:, 1], pairs[:, 2]].copy()
        if solve is not None:
            need = ok & ~verified[pairs[:, 1], pairs[:, 2]]
            for b in np.unique(pairs[need, 2]):
                sel = np.flatnonzero(need & (pairs[:, 2] == b))
                idx = pairs[sel, 1]
                res = solve(bases[b], poses.position[idx], -poses.normal[idx], seed=seed, **ik_options)
                good = np.asarray(res.ok, dtype=bool)
                verified[idx[good], b] = True
                for i, qq in zip(idx[good], np.asarray(res.q)[good]):
                    q_of[(int(b), int(i))] = qq
                ok[sel[~good]] = False
        return ok

    forward = np.column_stack([cut, pieces[cut + 1, 1], pieces[cut, 0]])
    ok_fwd = try_extend(forward)
    pieces[cut[ok_fwd], 2] += 1
    rest = cut[~ok_fwd]
    if rest.size:
        backward = np.column_stack([rest + 1, pieces[rest, 2], pieces[rest + 1, 0]])
        ok_back = try_extend(backward)
        pieces[rest[ok_back] + 1, 1] -= 1
    return pieces


def stroke_ranges(stroke: np.ndarray) -> np.ndarray:
    """(S, 2) first/last index of each run of equal stroke ids (strokes are non-decreasing)."""
    n = len(stroke)
    starts = np.flatnonzero(np.r_[True, stroke[1:] != stroke[:-1]])
    ends = np.r_[starts[1:] - 1, n - 1]
    return np.column_stack([starts, ends])


def verify_by_ik(poses: A.Poses, bases: np.ndarray, point_base: np.ndarray, todo: np.ndarray, solve,
                 ik_options: dict, seed: int, batch=None, workers: int = 1) -> tuple[np.ndarray, dict]:
    """IK-check poses ``todo`` (T,) from their bases ``point_base`` (N,), pen along −normal, by
    ``solve`` (:func:`ssk_cli.robot.ik.solve_pen_poses`, the one reachability judge); with
    ``batch`` (the tips' offsets along the normal that ``solve`` checks too, m) and at least
    :data:`ik_runs.MIN_POSES` poses, by :func:`ik_runs.verify_runs` (the same judge, run by run
    in ``workers`` processes, each pose seeded from its predecessor: consistent branches). Returns
    (ok (T,) bool, joints {(base, pose): q (7,)} of the poses accepted). ``batch`` may also be a
    function of ``todo`` giving [(positions in ``todo`` (K,), offsets)]: poses verified at
    margins of their own (cover's lowered ones), each group with its offsets."""
    ok_all = np.zeros(len(todo), dtype=bool)
    q_of = {}
    if batch is not None and len(todo) >= ik_runs.MIN_POSES:
        groups = batch(todo) if callable(batch) else [(np.arange(len(todo)), batch)]
        for sel, offsets in groups:
            sub = todo[sel]
            ok, q = ik_runs.verify_runs(poses.position, -poses.normal, poses.stroke, bases, point_base, sub,
                                        offsets=offsets, seed=seed, workers=workers, **ik_options)
            ok_all[sel] = ok
            b_of = point_base[sub]
            q_of.update({(int(b_of[k]), int(sub[k])): q[k] for k in np.flatnonzero(ok)})
        return ok_all, q_of
    for b in progress.iterate(np.unique(point_base[todo]), "IK check", unit="bases"):
        sel = np.flatnonzero(point_base[todo] == b)
        idx = todo[sel]
        res = solve(bases[b], poses.position[idx], -poses.normal[idx], seed=seed, **ik_options)
        ok = np.asarray(res.ok, dtype=bool)
        ok_all[sel] = ok
        for i, qq in zip(idx[ok], np.asarray(res.q)[ok]):
            q_of[(int(b), int(i))] = qq
    return ok_all, q_of


@dataclass
class KnownCoverage:
    """The coverage ``model``'s verdicts on ``bases`` (J, 4) as it gave them (before a round
    edits them): bit-packed blocks of the (N, J) bool matrix [(packed (N, ⌈w/8⌉) uint8, w)] and
    the (N, J) margin; the next margin round on the same bases reads them instead of asking
    the model again (the model is a pure function of the poses and the bases)."""

    model: object
    blocks: list
    margin: object
    bases: np.ndarray

    def add(self, ok: np.ndarray, margin, bases: np.ndarray) -> None:
        self.blocks.append((np.packbits(ok, axis=1), ok.shape[1]))
        self.margin = margin if self.margin is None else _hstack_sparse(self.margin, margin)
        self.bases = np.vstack([self.bases, bases])

    def matrix(self) -> np.ndarray:
        return np.hstack([np.unpackbits(p, axis=1, count=w).view(bool) for p, w in self.blocks])


def _coverage(model, poses: A.Poses, bases: np.ndarray, centres: np.ndarray, prior, workers: int):
    """(drawable (N, J) bool, margin (N, J) sparse, :class:`KnownCoverage`) of ``bases`` (J, 4):
    what ``prior`` (an earlier round's :class:`RoundState`) knows of the leading ones, the
    coverage ``model`` for the rest."""
    known = getattr(prior, "coverage", None)
    if known is None or known.model is not model or len(known.bases) > len(bases) \
            or not np.array_equal(known.bases, bases[:len(known.bases)]):
        known = KnownCoverage(model, [], None, np.zeros((0, bases.shape[1])))
    k = len(known.bases)
    known = KnownCoverage(model, list(known.blocks), known.margin, known.bases)
    fresh = None
    if k < len(bases) or not known.blocks:
        fresh, marg = model.coverage_of(poses.position, poses.normal, bases[k:], centres[k:], sparse=True,
                                        workers=workers)
        known.add(fresh, marg, bases[k:])
    drawable = fresh if k == 0 and fresh is not None else known.matrix()
    return drawable, known.margin, known


def _hstack_sparse(a, b):
    """Two margin matrices (N, J1) and (N, J2) side by side, CSR (sparse) or dense as ``a``."""
    import scipy.sparse as sp

    return sp.hstack([a, b], format="csr") if sp.issparse(a) else np.hstack([a, b])


def _point_base(pieces: np.ndarray, n: int) -> np.ndarray:
    point_base = np.full(n, -1, dtype=np.int64)
    for b, f, l in pieces:
        point_base[f:l + 1] = b
    return point_base


@progress.timed("assign and verify")
def assign_and_verify(poses: A.Poses, model, wall_tree, bases: np.ndarray, centres: np.ndarray, active: int, *,
                      candidates: int, rng, seed: int, solve, ik_options: dict, refuse=None,
                      batch=None, pinned=None, prior=None, workers: int = 1) -> Assignment:
    """Phase 3: split the strokes among the cover's ``bases`` (J, 4) with ``centres`` (J, 2), as the
    coverage ``model`` (:class:`~ssk_cli.plan.slab.SlabCoverage` or ``coverage3d.Coverage3D``) sees
    them, ``wall_tree`` the wall's floor-plane KD-tree; with ``solve`` (an IK, or None) verify every
    pose from its base, drop the failures from that base and reassign, adding bases (Algorithm
    1 on the orphans) for poses no base draws, for at most MAX_REPAIR_ROUNDS rounds; then join
    seams where a neighbouring base can draw one more pose. The bases beyond the first
    ``active`` are kept in reserve: poses IK refuses go to them before new bases are added.
    ``refuse(bases, point_base, bad)`` (plans with a model-error margin, :func:`margin.pose_refusal`)
    makes the error for poses no base draws (called as ``refuse(bases, point_base, bad, state)``,
    ``state`` = :class:`RoundState`, what this round learnt, for the next round's ``prior``).
    ``batch``, ``workers``: see :func:`verify_by_ik`. A re-plan after lowered margins (cover's margin rounds)
    passes ``pinned`` {pose index: (J0,) bool, the bases that hold its lowered margin, already
    verified there} and ``prior`` (a :class:`RoundState` of the same bases: its IK verdicts stand,
    so only what changed is solved again)."""
    n = len(poses.position)
    pool = ik_runs.workers_for(n, workers)
    drawable, margin, known = _coverage(model, poses, bases, centres, prior, pool)
    reserve = drawable.copy()
    drawable[:, active:] = False
    reserve[:, :active] = False
    ranges = stroke_ranges(poses.stroke)
    q_of, first_pass, added = {}, None, 0
    if prior is not None:                   # IK succeeded / refused for (pose, base): the earlier round's
        verified, failed = _apply_prior(prior, drawable, reserve, q_of)
    else:
        verified, failed = np.zeros_like(drawable), np.zeros_like(drawable)
    for i, mask in (pinned or {}).items():
        drawable[i], reserve[i] = False, False
        drawable[i, :len(mask)] = mask
        verified[i, :len(mask)] = mask
    for round_ in range(MAX_REPAIR_ROUNDS + 1):
        orphans = np.flatnonzero(~drawable.any(axis=1))
        if orphans.size and reserve[orphans].any():
            drawable[orphans] |= reserve[orphans]
            reserve[orphans] = False
            orphans = np.flatnonzero(~drawable.any(axis=1))
        if orphans.size:
            if round_ == MAX_REPAIR_ROUNDS:
                break
            new_b, new_c = bases_for_orphans(poses, orphans, model, wall_tree, candidates=candidates, rng=rng)
            if not len(new_b):
                break
            bases, centres, added = np.vstack([bases, new_b]), np.vstack([centres, new_c]), added + len(new_b)
            new_cov, new_marg = model.coverage_of(poses.position, poses.normal, new_b, new_c, sparse=True,
                                                  workers=pool)
            known.add(new_cov, new_marg, new_b)
            margin = known.margin
            # one (N, J) array replaced at a time: the old one is freed before the next grows
            drawable = np.hstack([drawable, new_cov])
            verified = np.hstack([verified, np.zeros_like(new_cov)])
            failed = np.hstack([failed, np.zeros_like(new_cov)])
            reserve = np.hstack([reserve, np.zeros_like(new_cov)])
            continue
        if solve is None:
            break
        pieces, _ = assign_strokes(ranges, drawable, margin)
        point_base = _point_base(pieces, n)
        todo = np.flatnonzero(~verified[np.arange(n), point_base])
        if todo.size == 0:
            break
        ok, found = verify_by_ik(poses, bases, point_base, todo, solve, ik_options, seed, batch, workers)
        verified[todo[ok], point_base[todo[ok]]] = True
        drawable[todo[~ok], point_base[todo[~ok]]] = False
        failed[todo[~ok], point_base[todo[~ok]]] = True
        q_of.update(found)
        if first_pass is None:
            first_pass = 1.0 - int((~ok).sum()) / n
        if ok.all():
            break
    state = RoundState(bases=bases, centres=centres, verified=verified, failed=failed, q_of=q_of, added=added,
                       coverage=known)
    return _final_assignment(poses, state, drawable, margin, ranges, solve, refuse, seed, ik_options, first_pass)


def _final_assignment(poses: A.Poses, state: "RoundState", drawable, margin, ranges, solve, refuse, seed: int,
                      ik_options: dict, first_pass) -> Assignment:
    """The end of :func:`assign_and_verify`: the refusals (``refuse``'s or a ReachError) of poses
    no base draws or IK refuses from every base, else the strokes assigned and seams bridged."""
    n = len(poses.position)
    bases, centres, verified, q_of = state.bases, state.centres, state.verified, state.q_of
    orphans = np.flatnonzero(~drawable.any(axis=1))
    if orphans.size and refuse is not None:
        raise refuse(bases, np.full(n, -1), orphans, state)
    _refuse_orphans(poses, drawable)
    pieces, seams = assign_strokes(ranges, drawable, margin)
    point_base = _point_base(pieces, n)
    mine = verified[np.arange(n), point_base]
    if solve is not None and not np.all(mine):
        bad = np.flatnonzero(~mine)
        if refuse is not None:
            raise refuse(bases, point_base, bad, state)
        raise ReachError(f"{bad.size} of {n} poses failed IK from every base that covers them (first at pose "
                         f"{bad[0]}); the reach map is optimistic for this wall: recompute it with a smaller "
                         f"`cone` or a larger `safety`")
    pieces = bridge_seams(pieces, poses, bases, drawable, verified, q_of, solve, seed,
                          ik_options if solve is not None else {})
    return Assignment(bases=bases, centres=centres, pieces=pieces, seams=seams, point_base=point_base, q_of=q_of,
                      reachable_fraction=float(np.mean(mine)) if solve is not None else 0.0,
                      added_bases=state.added, ik_first_pass=first_pass)


@dataclass
class RoundState:
    """What one :func:`assign_and_verify` round learnt on its bases (J, 4) and centres (J, 2):
    the (pose, base) pairs IK verified and refused (N, J) bool, the joints of the verified
    {(base, pose): q}, and how many bases it added to the ones it was given."""

    bases: np.ndarray
    centres: np.ndarray
    verified: np.ndarray
    failed: np.ndarray
    q_of: dict
    added: int = 0
    coverage: KnownCoverage | None = None


def _apply_prior(prior: RoundState, drawable, reserve, q_of: dict):
    """An earlier round's verdicts on this round's bases (the same columns: the earlier round's
    bases, those it added included): its refusals are not drawable, its verified pairs need no
    IK again. Updates the masks and ``q_of`` in place; returns (verified, failed) (N, J) bool,
    the earlier round's own arrays, which this round takes over (no copies of (N, J) arrays)."""
    if prior.verified.shape != drawable.shape:
        raise ValueError(f"a prior round on {prior.verified.shape[1]} bases given for {drawable.shape[1]}")
    np.greater(drawable, prior.failed, out=drawable)        # a and not failed
    np.greater(reserve, prior.failed, out=reserve)
    q_of.update(prior.q_of)
    return prior.verified, prior.failed


def _refuse_orphans(poses: A.Poses, drawable: np.ndarray) -> None:
    orphans = np.flatnonzero(~drawable.any(axis=1))
    if orphans.size:
        where = poses.position[orphans]
        raise ReachError(
            f"{orphans.size} of {len(drawable)} poses cannot be drawn from any collision-free base pose "
            f"(first at pose {orphans[0]}, x={where[0, 0]:.3f} y={where[0, 1]:.3f} z={where[0, 2]:.3f} m; "
            f"heights {where[:, 2].min():.2f}..{where[:, 2].max():.2f} m); the arm cannot reach them with "
            f"the pen perpendicular to the wall: move the drawing or use a robot with more reach")


def bases_for_orphans(poses: A.Poses, orphans: np.ndarray, model, wall_tree, *, candidates: int,
                      rng) -> tuple[np.ndarray, np.ndarray]:
    """New bases (K, 4) and centres (K, 2) covering poses no base draws: the model's candidates
    again on those poses only (K = 0 when no candidate reaches any of them)."""
    o_pts, o_n, _ = model.targets(poses.position[orphans], poses.normal[orphans])
    extra, missing = model.candidates(o_pts, o_n, wall_tree, max(candidates // 4, 64), rng)
    ok_pts = np.setdiff1d(np.arange(len(o_pts)), missing)
    if ok_pts.size == 0:
        return np.zeros((0, 4)), np.zeros((0, 2))
    rm = -np.ones(len(o_pts), dtype=np.int64)
    rm[ok_pts] = np.arange(ok_pts.size)
    sub = Candidates(extra.centre, extra.base, [rm[m][rm[m] >= 0] for m in extra.members])
    keep = [k for k, m in enumerate(sub.members) if m.size]
    sub = Candidates(sub.centre[keep], sub.base[keep], [sub.members[k] for k in keep])
    pick = setcover.greedy_cover(sub.matrix(ok_pts.size))
    return sub.base[pick], sub.centre[pick]


def check_motion(pieces, poses, bases, q_of, solve, seed, ik_options, lift, draw_speed, verify=None,
                 pen_axes=None, workers: int = 1):
    """:func:`plan.motion_check.check_runs` with a pybullet probe of the wall (``verify``: the IK
    a pose must pass from a new posture or base; ``pen_axes`` (N, 3): each pose's pen axis,
    default −normal), on ``workers`` processes (each its own probe; the same result); returns
    (pieces, MotionReport)."""
    from ..robot import ik
    from . import motion_check

    from ..errors import SimulationError

    def make_probe():
        return motion_check.WallProbe(poses.surface, urdf=ik_options.get("urdf"),
                                      pen_length=ik_options.get("pen_length"), lift=lift, near=poses.position,
                                      tip=ik_options.get("tip"))

    try:
        probe = make_probe()
    except SimulationError as exc:
        warnings.warn(f"the arm's links were not checked against the wall: {exc}", SskWarning)
        probe = None
    try:
        pieces, motion = motion_check.check_runs(pieces, poses, bases, q_of, solve, speed=draw_speed,
                                                 velocity_limits=np.asarray(ik.robot_cell(ik_options.get("urdf"), ik_options.get("tip", ik.TIP)).velocity, float),
                                                 seed=seed, options=ik_options, probe=probe, verify=verify,
                                                 pen_axes=pen_axes, workers=workers,
                                                 probe_factory=make_probe if probe is not None else None)
    finally:
        if probe is not None:
            probe.close()
    return pieces, motion
