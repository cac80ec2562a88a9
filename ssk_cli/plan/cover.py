"""Mobile-base coverage planning (paper §VI): base poses whose arm reaches every drawing pose.

:func:`plan_cover` is the pipeline; each phase lives with its subject:

1. the universe S′ to cover and the coverage model (:func:`build_universe`): the paper's slab
   model (:mod:`.slab`: S′ in the floor plane, circles C − B) or the 3-D model
   (:mod:`.coverage3d`);
2. Algorithm 1's candidates and the set cover over them (:func:`choose_cover`): greedy
   (Algorithm 1) or the exact ILP (HiGHS, warm-started; :mod:`.setcover`), then the fewest
   candidates that reach the drawing;
3. beyond the paper: the drawing poses assigned stroke by stroke, verified by IK from their
   base, repaired, the seams bridged and the runs checked as motions (:mod:`.assign`);
4. the runs of each base ordered for short pen-up travel, the bases along the wall, in colour
   blocks (:func:`order_plan`, :mod:`.order`, :mod:`.colors`);
5. the base moves planned clear of the wall and the drawing time estimated (:mod:`.timing`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import artifacts as A
from .. import progress
from .. import tolerances as T
from ..errors import EmptyInputError, ReachError, UsageError
from . import order as order_mod
from . import margin as margin_mod
from . import motion as motion_mod
from . import setcover
from .assign import Assignment, assign_and_verify, check_motion
from .options import CoverOptions
from .slab import DEDUPE_GRID, Candidates, SlabCoverage, check_heights, dedupe_xy, surface_samples, unit_xy
from .timing import base_travel_time, finish_motion, plan_base_moves


# ----------------------------------------------------------------------------------------
# the planner, phase by phase: universe -> cover -> assign and verify -> order -> time
@dataclass
class CoverReport:
    """Diagnostics of one :func:`plan_cover` run (counts, first-pass IK fraction, timings).

    Also readable as a mapping (``report["cover_size"]``, ``report.get("optimal")``)."""

    universe_grid: float = DEDUPE_GRID          # m, S′ dedupe grid actually used
    universe_points: int = 0                    # S′ points before dedupe
    universe_unique: int = 0                    # ... after
    uncoverable_universe: int = 0               # S′ points no candidate covers
    candidates: int = 0
    cover_size: int = 0
    greedy_size: int = 0
    reduced_rows: int = 0
    cover_time: float = 0.0                     # s, in the set-cover solver
    status: str = ""
    optimal: bool = False
    base_poses: int = 0
    added_bases: int = 0
    seams: int = 0
    ik_first_pass: float | None = None          # share of poses IK accepted in the first round
    timing: dict = field(default_factory=dict)  # s by kind of motion segment (plan/motion.py KINDS) and "total"
    motion: object = None                       # plan.motion_check.MotionReport (None: not checked)
    time: float = 0.0                           # s, whole planner

    def __getitem__(self, key: str):
        return getattr(self, key)

    def get(self, key: str, default=None):
        return getattr(self, key, default)


@dataclass
class Universe:
    """The wall in the floor plane and the universe S′ to cover.

    wall_xy (W, 2) m and its KD-tree (for base collisions); pose_nxy (N, 2) unit floor-plane
    normals of the poses; points (U, 2) m and normals (U, 2) of S′ after deduplication (the 3-D
    model: (U, 3) points and normals); the coverage model (:class:`SlabCoverage` or
    ``coverage3d.Coverage3D``)."""

    wall_xy: np.ndarray
    wall_tree: object
    pose_nxy: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    model: object = None


@dataclass
class Cover:
    """The set cover of S′ and the drawing's bases: bases (J, 4) (x, y, yaw, lift) — the fewest
    candidates reaching the drawing first (``active`` of them), then the cover's others, in
    reserve —, their centres (J, 2), the cover's own bases ``cover_pose`` (C, 4), the share of S′
    covered and the solver's result."""

    bases: np.ndarray
    centres: np.ndarray
    covered_fraction: float
    result: object
    active: int = 0
    cover_pose: np.ndarray = None


@dataclass
class Ordering:
    """Base visits in execution order (J', 3), their indices into the assignment's bases (J',;
    a base repeats when visited once per colour), the sequence (R, 4), each pose's visit (N,),
    pen-up travel before/after ordering (m), each run's layer (R,), the pen changes, the
    colour mode chosen and the cost (s) of each mode tried."""

    bases: np.ndarray
    base_order: np.ndarray
    sequence: np.ndarray
    point_base: np.ndarray
    pen_up_input: float
    pen_up: float
    run_layer: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    pen_changes: int = 0
    color_mode: str = "base-major"
    color_costs: dict = field(default_factory=dict)


def check_cover_inputs(poses: A.Poses, reach: A.Reach) -> None:
    """Raise EmptyInputError for inputs the planner cannot use (the options check themselves:
    :meth:`CoverOptions.check`)."""
    if len(poses.position) == 0:
        raise EmptyInputError("the poses artifact holds no poses: nothing to plan; place a drawing first")


def _coverage_model(poses: A.Poses, reach: A.Reach, coverage: str, lift, facing_deg: float, offsets=()):
    """The coverage model asked for, after checking the reach map suits it and the drawing is
    within reach (ReachError saying what can be reached otherwise); the 3-D model also tests the
    tips ``offsets`` m along each normal (the IK check's model-error margin and hop)."""
    if coverage not in ("slab", "3d"):
        raise UsageError(f"`coverage` must be '3d' or 'slab', got '{coverage}'")
    if coverage == "slab":
        if lift is not None:
            raise UsageError("`lift` needs the 3-D coverage (`coverage` 3d): a slab circle has one height band")
        if len(reach.cells) == 0:
            raise ReachError(f"the reach map has no reachable cells for the slab {reach.z_min:.2f}..{reach.z_max:.2f} m; "
                             f"recompute it with ssk reach and a `z_range` the arm reaches (about 0.2..1.8 m)")
        if reach.coverage_radius <= 0 or reach.base_radius <= 0:
            raise ReachError(f"the reach map has no coverage circle (radius {reach.coverage_radius} m); "
                             f"recompute it with ssk reach")
        check_heights(poses, reach)
        return SlabCoverage(reach, facing_deg)
    from ..robot import lift as lift_mod
    from ..robot import reach_table
    from . import coverage3d

    table = reach_table.from_reach(reach)
    if table is None:
        raise ReachError("the reach map holds no 3-D reach table (it predates 3-D coverage); recompute it with "
                         "ssk reach, or plan with `coverage` slab")
    if lift is not None:
        lift = lift_mod.check_lift(lift)
    model = coverage3d.Coverage3D.build(table, reach.base_radius, lift, offsets)
    coverage3d.check_reachable(model, poses.position, poses.normal, lift)
    return model


def build_universe(poses: A.Poses, reach: A.Reach, universe: str, report: CoverReport, model) -> Universe:
    """Phase 1: the wall's floor-plane samples and S′ ("surface": the wall inside the reach slab
    and the poses; "drawing": the poses), merged by the coverage ``model`` (its ``targets``: the
    slab model's floor-plane grid, or the 3-D model's grid in space)."""
    from scipy.spatial import cKDTree

    surf_pts, surf_n = surface_samples(poses.surface)
    wall_xy, _, _ = dedupe_xy(np.vstack([surf_pts[:, :2], poses.position[:, :2]]))
    if universe == "surface":
        z = surf_pts[:, 2]
        in_band = (z >= reach.z_min) & (z <= reach.z_max)
        u_pts, u_n = np.vstack([surf_pts[in_band], poses.position]), np.vstack([surf_n[in_band], poses.normal])
        wall = np.r_[np.ones(int(in_band.sum()), bool), np.zeros(len(poses.position), bool)]
    else:
        u_pts, u_n, wall = poses.position, poses.normal, None
    s_pts, s_n, grid = model.targets(u_pts, u_n, remember=True, coarse=wall)
    report.universe_grid, report.universe_points, report.universe_unique = grid, int(len(u_pts)), int(len(s_pts))
    return Universe(wall_xy=wall_xy, wall_tree=cKDTree(wall_xy), pose_nxy=unit_xy(poses.normal), points=s_pts,
                    normals=s_n, model=model)


def solve_cover(cands: Candidates, n_points: int, solver: str, *, time_limit: float, seed: int,
                prune: bool = False):
    """Set cover of ``n_points`` by ``cands``. Returns (chosen candidate indices, CoverResult).

    For greedy, the lower bound is that of the LP relaxation (:func:`setcover.lp_lower_bound`);
    ``prune``: greedy's redundant picks dropped (:func:`setcover.prune_redundant`; the 3-D
    model — the slab model keeps the paper's Algorithm 1 as it is).
    """
    matrix = cands.matrix(n_points)
    greedy = setcover.greedy_cover(matrix)
    if prune:
        greedy = setcover.prune_redundant(matrix, greedy)
    if solver == "greedy":
        lower = setcover.lp_lower_bound(matrix, time_limit=min(time_limit, 10.0)) if greedy else 0
        gap = (len(greedy) - lower) / len(greedy) if greedy else 0.0
        res = setcover.CoverResult(sorted(greedy), lower == len(greedy), lower, gap, "greedy",
                                   {"rows": int(n_points)})
        return greedy, res
    res = setcover.ilp_cover(matrix, warm_start=greedy, time_limit=time_limit, seed=seed)
    return res.chosen, res


def drawing_bases(matrix, drawing_rows: np.ndarray, chosen, solver: str, *, time_limit: float,
                  seed: int, prune: bool = False) -> tuple[list[int], int]:
    """The fewest candidates that reach the drawing: a set cover, by the same solver, of the
    universe rows the drawing poses fall in (``drawing_rows`` (N,), −1 = none) over every
    candidate, warm-started from the universe's cover ``chosen`` (so never more of them). The
    cover's other bases follow, in reserve for poses IK later refuses.

    matrix : (rows, K) sparse bool. Returns (candidate columns, how many of them draw).
    """
    rows = np.unique(drawing_rows[drawing_rows >= 0])
    chosen = [int(c) for c in chosen]
    if rows.size == 0:
        return chosen, len(chosen)
    sub = setcover.as_csr(matrix)[rows]
    warm = [c for c in chosen if sub[:, c].nnz]
    if solver == "ilp":
        picked = setcover.ilp_cover(sub, warm_start=warm, time_limit=min(time_limit, 10.0), seed=seed).chosen
    else:
        picked = setcover.greedy_cover(sub)
        if prune:
            picked = setcover.prune_redundant(sub, picked)
        if len(picked) > len(warm) and setcover.is_cover(sub, warm):
            picked = warm
    picked = [int(c) for c in picked]
    return picked + [c for c in chosen if c not in picked], len(picked)


@progress.timed("set cover")
def choose_cover(universe: Universe, poses: A.Poses, *, solver: str, candidates: int, rng, time_limit: float,
                 seed: int, report: CoverReport) -> Cover:
    """Phase 2: the model's candidates over S′, the set cover ("greedy" or "ilp"), then the
    fewest candidates that reach the drawing (:func:`drawing_bases`)."""
    import time as _time

    model = universe.model
    cands, uncovered = model.candidates(universe.points, universe.normals, universe.wall_tree, candidates, rng)
    n_u = len(universe.points)
    coverable = np.setdiff1d(np.arange(n_u), uncovered)
    if coverable.size == 0:
        raise ReachError(model.nothing_reached())
    remap = -np.ones(n_u, dtype=np.int64)
    remap[coverable] = np.arange(coverable.size)
    cands_c = Candidates(cands.centre, cands.base, [remap[m] for m in cands.members])
    t_cover = _time.perf_counter()
    prune = not isinstance(model, SlabCoverage)
    chosen, result = solve_cover(cands_c, coverable.size, solver, time_limit=time_limit, seed=seed, prune=prune)
    report.cover_time = _time.perf_counter() - t_cover
    report.candidates = len(cands.members)
    report.cover_size = len(chosen)
    if solver == "ilp":
        greedy = setcover.greedy_cover(cands_c.matrix(coverable.size))
        report.greedy_size = len(setcover.prune_redundant(cands_c.matrix(coverable.size), greedy) if prune else greedy)
    else:
        report.greedy_size = len(chosen)
    report.reduced_rows = result.extra.get("rows", 0)
    report.uncoverable_universe = int(uncovered.size)
    report.status, report.optimal = result.status, result.optimal
    columns, active = drawing_bases(cands_c.matrix(coverable.size), remap[model.rows_of(poses.position)], chosen,
                                    solver, time_limit=time_limit, seed=seed, prune=prune)
    return Cover(bases=cands.base[columns], centres=cands.centre[columns], covered_fraction=coverable.size / n_u,
                 result=result, active=active, cover_pose=cands.base[chosen])


def order_plan(poses: A.Poses, assignment: Assignment, wall_xy: np.ndarray, *, pen_change_time: float = 60.0,
               travel_time=None, color_mode: str = "auto") -> Ordering:
    """Phase 4: drop bases that draw nothing, order the rest along the wall, choose the base
    visits and the colour blocks of each (:func:`colors.plan_colors`, priced by
    ``travel_time(bases (V, 3)) -> s`` and ``pen_change_time`` s per change), and order each
    block's runs for short pen-up travel."""
    from . import colors

    pieces, bases = assignment.pieces, assignment.bases
    used = np.unique(pieces[:, 0])
    base_order = used[order_mod.order_bases(assignment.centres[used], wall_xy)]
    layer = colors.run_layers(pieces, poses.stroke, poses.stroke_layer)
    colors_at = {int(b): set(layer[pieces[:, 0] == b].tolist()) for b in base_order}
    travel = (lambda visits: travel_time(bases[np.asarray(visits, dtype=np.int64), :3])) if travel_time \
        else (lambda v: 0.0)
    plan = colors.plan_colors([int(b) for b in base_order], colors_at, pen_change_time, travel, color_mode)
    pos = poses.position
    sequence, run_layer, visit_base, visit_of = [], [], [], {}
    up_in = up_out = 0.0
    for v, (b, cs) in enumerate(plan.visits):
        visit_base.append(b)
        for c in cs:
            visit_of[(b, c)] = v
            mine = pieces[(pieces[:, 0] == b) & (layer == c)]
            starts, ends = pos[mine[:, 1]], pos[mine[:, 2]]
            o, r = order_mod.order_runs(starts, ends)
            up_in += order_mod.pen_up_length(starts, ends)
            up_out += order_mod.pen_up_length(starts, ends, o, r)
            for k in o:
                sequence.append((v, mine[k, 1], mine[k, 2], int(r[k])))
                run_layer.append(c)
    visit_base = np.asarray(visit_base, dtype=np.int64)
    point_base = np.full(len(pos), -1, dtype=np.int64)
    pose_layer = np.asarray(poses.stroke_layer, dtype=np.int64)[poses.stroke]
    for (b, c), v in visit_of.items():
        point_base[(assignment.point_base == b) & (pose_layer == c)] = v
    return Ordering(bases=bases[visit_base], base_order=visit_base,
                    sequence=np.array(sequence, dtype=np.int64).reshape(-1, 4),
                    point_base=point_base, pen_up_input=float(up_in), pen_up=float(up_out),
                    run_layer=np.asarray(run_layer, dtype=np.int64), pen_changes=plan.pen_changes,
                    color_mode=plan.mode, color_costs=plan.costs)


@progress.timed("cover")
def plan_cover(poses: A.Poses, reach: A.Reach, options: CoverOptions | None = None, *, seed: int = 0,
               **overrides) -> tuple[A.Plan, CoverReport]:
    """Plan the base poses that draw ``poses`` and split and order the drawing among them.

    poses : the drawing poses D′ (world, m) with their surface; reach : the arm's coverage map
    options : :class:`~ssk_cli.plan.options.CoverOptions` (default: its defaults), every knob's
    meaning, unit and default declared there; ``overrides`` replace single fields of it
    (``plan_cover(poses, reach, solver="ilp")``); seed : the RNG seed of the candidate sampling
    and the IK restarts.
    Returns the plan and a :class:`CoverReport`. The phases: :func:`build_universe` →
    :func:`choose_cover` → :func:`assign_and_verify` (the three re-run with lowered per-pose
    margins by :func:`_assign_with_margins`) → :func:`order_plan` → time
    (:func:`plan_base_moves`, :func:`finish_motion`: the motion model of plan/motion.py).
    """
    import time as _time

    t0 = _time.perf_counter()
    o = CoverOptions.of(options, **overrides)
    check_cover_inputs(poses, reach)
    raw_solve = _ik_solver(len(poses.position)) if o.verify_ik else None
    ik_options = _ik_options(reach) if o.verify_ik else {}
    assignment, margins, space, cover, report = _assign_with_margins(poses, reach, o, seed, raw_solve, ik_options)
    if o.verify_ik and margins.axis:                  # tilted pens turn gradually along their strokes
        margins = margin_mod.ramp_tilts(raw_solve, poses, assignment.bases, assignment.point_base, assignment.q_of,
                                        margins, o.hop, rate=T.TILT_RATE, seed=seed, **ik_options)
    # (N, 3) each pose's pen axis where some pose is tilted (None: every pen along −normal)
    pen_axes = margins.axes_of(poses.position, poses.normal) if o.verify_ik and margins.axis else None
    if o.verify_ik and o.check_motion:
        _check_run_motion(poses, assignment, report, o, raw_solve, margins, pen_axes, seed, ik_options)
    ordering = order_plan(poses, assignment, space.wall_xy, pen_change_time=o.pen_change_time,
                          color_mode=o.color_mode,
                          travel_time=lambda b: base_travel_time(b, space.wall_tree, reach.base_radius, o.clearance,
                                                                 o.base_speed))
    plan = _assemble_plan(poses, reach, o, seed, space, cover, assignment, ordering, margins, pen_axes, report)
    if o.pen_capacity is not None:
        schedule_pen_swaps(plan, o.pen_capacity)
    report.timing = finish_motion(plan, motion_mod.Motion(joint_fraction=o.speed_fraction, base_speed=o.base_speed),
                                  raw_solve, o.model_error, seed, _ik_options(reach),
                                  after=None if o.shift is None else lambda p, m, tl: cut_sessions(p, m, tl, o.shift),
                                  workers=_pool(o, poses))
    report.time = _time.perf_counter() - t0
    return plan.validate(), report


def _assign_with_margins(poses: A.Poses, reach: A.Reach, o: CoverOptions, seed: int, raw_solve, ik_options: dict):
    """Phases 1–3 (universe, set cover, assignment verified by IK) at the full margin, then, while
    poses hold less than ``model_error``, up to :data:`MARGIN_ROUNDS` re-assignments on the same
    bases: each short pose gets the best margin any base within reach holds for it, computed
    once (:func:`margin_mod.best_margins`, down to ``min_model_error``), and is pinned to the
    bases that hold it; the others keep the full margin and every IK verdict of the round before
    (:class:`assign.RoundState`). The pinned set only grows and the bases stay, so the rounds
    converge; a pose below the floor is refused (:func:`_refusal`). The search also tilts the pen
    up to ``max_tilt`` deg (:func:`margin_mod.best_tilted_margins`, also when the floor is the
    target); the tilted poses' axes live in the returned PoseMargins.

    raw_solve : the IK solver (None without ``verify_ik``); ik_options : its robot keywords.
    Returns (Assignment, margin_mod.PoseMargins, Universe, Cover, CoverReport).
    """
    model_error, pen_lift, hop_asked, verify_ik = o.model_error, o.hop, o.pen_lift, o.verify_ik
    floor = min(float(o.min_model_error), float(model_error))
    margins = margin_mod.PoseMargins(model_error)
    model = _coverage_model(poses, reach, o.coverage, o.lift, o.facing_deg,
                            offsets=(-model_error, model_error, pen_lift) if verify_ik else ())
    rng = np.random.default_rng(seed)
    report = CoverReport()
    space = build_universe(poses, reach, o.universe, report, model)
    cover = choose_cover(space, poses, solver=o.solver, candidates=o.candidates, rng=rng, time_limit=o.time_limit,
                         seed=seed, report=report)
    bases, centres, pinned, prior, added = cover.bases, cover.centres, {}, None, 0
    current = np.full(len(poses.position), float(model_error))
    pen_axes = -np.asarray(poses.normal, dtype=float)       # each pose's pen axis, tilted by the margin rounds
    for attempt in range(MARGIN_ROUNDS + 1):
        refuse = None
        if verify_ik and (model_error > 0 or hop_asked is not None or o.max_tilt > 0):
            refuse = _refusal_hook(raw_solve, poses, margins, floor, model_error, hop_asked, attempt, seed, ik_options,
                                   near=_margin_reach(reach, max(model_error, pen_lift)), tilt=o.max_tilt)
        try:
            assignment = assign_and_verify(poses, space.model, space.wall_tree, bases, centres, cover.active,
                                           candidates=o.candidates, rng=rng, seed=seed,
                                           solve=margin_mod.margin_solver(raw_solve, margins, pen_lift)
                                           if verify_ik else None, ik_options=ik_options, refuse=refuse,
                                           batch=_batch_offsets(current, pen_lift) if verify_ik else None,
                                           pinned=pinned, prior=prior, workers=o.workers)
        except _MarginShort as short:
            margins = _lowered_margins(short, margins, current, pinned, poses, reach, raw_solve, floor, model_error,
                                       pen_lift, hop_asked, seed, ik_options,
                                       extra=_floor_bases(poses, reach, o, floor, space.wall_tree, rng),
                                       tilt=(o.max_tilt, pen_axes))
            prior, bases, centres = short.state, short.state.bases, short.state.centres
            added += short.state.added
            continue
        break
    assignment.added_bases += added
    return assignment, margins, space, cover, report


def _batch_offsets(current: np.ndarray, pen_lift: float):
    """The ``batch`` of :func:`assign_and_verify`: poses grouped by their margin (``current``
    (N,) m), each group's tips ±margin and the hop ``pen_lift`` m out along the normal."""
    def groups(todo):
        m = current[todo]
        return [(np.flatnonzero(m == v), tuple(s for s in (-v, v, pen_lift) if s)) for v in np.unique(m)]
    return groups


def _refusal_hook(raw_solve, poses: A.Poses, margins, floor: float, model_error: float, hop_asked, attempt: int,
                  seed: int, ik_options: dict, near: float | None = None, tilt: float = 0.0):
    """The ``refuse`` hook of :func:`assign_and_verify` for round ``attempt``: while margins can
    still be lowered (``floor`` < ``model_error``) or pens tilted (``tilt`` > 0 deg), rounds left,
    a :class:`_MarginShort` for the poses ``bad``, else the ReachError of :func:`_refusal`
    (``near``: see there)."""
    def refuse(bases, assigned, bad, state=None):
        if (floor < model_error or tilt > 0) and attempt < MARGIN_ROUNDS and state is not None:
            return _MarginShort(bases, assigned, bad, state)
        return _refusal(raw_solve, bases, assigned, poses, bad, margins, floor, hop_asked, seed, ik_options,
                        near=near, tilt=tilt)
    return refuse


def _lowered_margins(short: _MarginShort, margins, current: np.ndarray, pinned: dict, poses: A.Poses, reach: A.Reach,
                     raw_solve, floor: float, model_error: float, pen_lift: float, hop_asked, seed: int,
                     ik_options: dict, extra=None, tilt=(0.0, None)):
    """The next round's margins: each short pose's best margin over the round's bases within
    reach (:func:`margin_mod.best_margins`), ``current`` (N,) m and ``pinned`` {pose: bases that
    hold it} updated in place, and the verified joints added to the round's state; poses no base
    holds at ``floor`` get new bases (``extra(pose indices) -> (bases (K, 4), centres (K, 2))``,
    Algorithm 1 on them with the floor's margin) and are tried there; the ReachError of :func:`_refusal` if some hold less than ``floor`` m.
    ``tilt`` (max deg, pen axes (N, 3)): the pens tried up to that tilt from −normal for the
    margin (:func:`margin_mod.best_tilted_margins`), the axes updated in place. Returns
    margin_mod.PoseMargins of the poses below ``model_error`` or tilted."""
    state = short.state
    bad = np.asarray(short.bad, dtype=np.int64)
    near = _margin_reach(reach, max(model_error, pen_lift))
    max_tilt, pen_axes = tilt
    pen_axes = -np.asarray(poses.normal, dtype=float) if pen_axes is None else pen_axes
    held, holders, q, axes = margin_mod.best_tilted_margins(raw_solve, state.bases, poses.position, poses.normal, bad,
                                                            float(current[bad].min()), floor, pen_lift, reach=near,
                                                            max_tilt_deg=max_tilt, seed=seed, **ik_options)
    if np.any(held < floor) and extra is not None:       # new bases for them, from the floor's coverage
        low = held < floor
        new_b, new_c = extra(bad[low])
        if len(new_b):
            j0 = len(state.bases)
            _grow_state(state, new_b, new_c)
            h2, hold2, q2, ax2 = margin_mod.best_tilted_margins(raw_solve, state.bases, poses.position, poses.normal,
                                                                bad[low], float(current[bad].min()), floor, pen_lift,
                                                                reach=near, max_tilt_deg=max_tilt, seed=seed,
                                                                **ik_options)
            holders = np.hstack([holders, np.zeros((len(bad), len(state.bases) - j0), dtype=bool)])
            held[low], holders[low], axes[low] = h2, hold2, ax2
            q.update(q2)
    if np.any(held < floor):
        low = bad[held < floor]
        raise _refusal(raw_solve, state.bases, short.assigned, poses, low, margins, floor, hop_asked,
                       seed, ik_options, near=near, tilt=max_tilt) from None
    current[bad] = held
    pen_axes[bad] = axes
    for k, i in enumerate(bad):
        pinned[int(i)] = holders[k]
    state.q_of.update(q)
    changed = np.flatnonzero(current < model_error)
    tilted = np.flatnonzero(np.any(pen_axes != -np.asarray(poses.normal, dtype=float), axis=1))
    return margin_mod.PoseMargins(model_error, poses.position[changed], current[changed], poses.position[tilted],
                                  pen_axes[tilted], poses.normal[tilted])


def _grow_state(state, new_b: np.ndarray, new_c: np.ndarray) -> None:
    """``state`` (assign.RoundState) with bases ``new_b`` (K, 4) and centres (K, 2) appended
    (nothing known of them yet), in place."""
    k = len(new_b)
    pad = np.zeros((len(state.verified), k), dtype=bool)
    state.bases, state.centres = np.vstack([state.bases, new_b]), np.vstack([state.centres, new_c])
    state.verified, state.failed = np.hstack([state.verified, pad]), np.hstack([state.failed, pad])
    state.added += k


def _floor_bases(poses: A.Poses, reach: A.Reach, o: CoverOptions, floor: float, wall_tree, rng):
    """``extra`` of :func:`_lowered_margins`: new bases for poses by Algorithm 1 on them, the
    coverage model's tips at ±``floor`` instead of ±model error, and bases straight in front of
    them (:func:`margin_mod.facing_bases`: at the edge of the arm's reach the sampled candidates
    that the reach table grants often miss the one the IK accepts)."""
    from .assign import bases_for_orphans

    def extra(idx):
        model = _coverage_model(poses, reach, o.coverage, o.lift, o.facing_deg, offsets=(-floor, floor, o.hop))
        new_b, new_c = bases_for_orphans(poses, np.asarray(idx), model, wall_tree, candidates=o.candidates, rng=rng)
        front = margin_mod.facing_bases(poses.position[idx], poses.normal[idx], reach.base_radius, wall_tree,
                                        0.0 if o.lift is None else float(o.lift[0]))   # and straight in front
        return np.vstack([new_b, front]), np.vstack([new_c, front[:, :2]])
    return extra


def _margin_reach(reach: A.Reach, reach_out: float = 0.0) -> float:
    """m: how far from a base (its centre), in the floor plane, a pose may lie for the margin
    search to try that base — the farther of the slab model's reach (twice circle C's radius plus
    circle B) and the 3-D table's (the mount's offset from the base centre, the table's farthest
    reachable distance, one distance step, and ``reach_out`` m, the farthest tip tested along the
    normal). Beyond it the IK's shell prefilter refuses at once anyway. A reach map made of the
    table alone (the built-in robot's) has no circle C (radius 0): its slab bound alone is circle
    B, nearer than most bases that draw a pose."""
    from ..robot import reach_table

    slab = 2.0 * float(reach.coverage_radius) + float(reach.base_radius)
    table = reach_table.from_reach(reach)
    if table is None or len(table.distance) < 2:
        return slab
    arm = (float(np.linalg.norm(table.mount)) + table.max_distance + float(table.distance[1] - table.distance[0])
           + abs(float(reach_out)))
    return max(slab, arm)


def _pool(o: CoverOptions, poses: A.Poses) -> int:
    """Worker processes for a stage of cover on ``poses`` (:func:`ik_runs.workers_for`)."""
    from . import ik_runs

    return ik_runs.workers_for(len(poses.position), o.workers)


def _check_run_motion(poses: A.Poses, assignment: Assignment, report: CoverReport, o: CoverOptions, raw_solve,
                      margins, pen_axes, seed: int, ik_options: dict) -> None:
    """The runs checked as motions (:func:`check_motion`, the poses' ``pen_axes`` (N, 3) or None
    for −normal), in place: ``assignment``'s pieces split and poses moved to other bases as it
    says, ``report.motion`` its MotionReport."""
    assignment.pieces, report.motion = check_motion(
        assignment.pieces, poses, assignment.bases, assignment.q_of, raw_solve, seed, ik_options, o.lift, o.speed,
        verify=margin_mod.margin_solver(raw_solve, margins, o.hop), pen_axes=pen_axes, workers=_pool(o, poses))
    assignment.seams += report.motion.splits
    for i, b in report.motion.moved.items():
        assignment.point_base[i] = b


def _assemble_plan(poses: A.Poses, reach: A.Reach, o: CoverOptions, seed: int, space: Universe, cover: Cover,
                   assignment: Assignment, ordering: Ordering, margins, pen_axes, report: CoverReport) -> A.Plan:
    """The plan artifact (before pen swaps, timing and validation) from the phases' results
    (``pen_axes`` (N, 3) its ``pose_axis``, None when no pen is tilted); the base moves planned
    clear of the wall; ``report``'s base, added-base, seam and IK counts filled."""
    lift = o.lift
    base_path = plan_base_moves(ordering.bases[:, :3], space.wall_tree, reach.base_radius, o.clearance)
    pen_down = A.runs_length(ordering.sequence, poses.position, poses.stroke)
    report.base_poses, report.added_bases, report.seams = len(ordering.bases), assignment.added_bases, assignment.seams
    report.ik_first_pass = assignment.ik_first_pass
    result = cover.result
    return A.Plan(
        base_pose=ordering.bases[:, :3], point_base=ordering.point_base, sequence=ordering.sequence, poses=poses,
        reach=reach, solver=o.solver, universe=o.universe, seed=int(seed),
        covered_fraction=float(cover.covered_fraction),
        reachable_fraction=assignment.reachable_fraction, pen_down_length=pen_down, pen_up_length=ordering.pen_up,
        estimated_time=0.0, base_path=base_path, optimality_gap=float(result.gap), pen_lift=float(o.hop),
        draw_speed=float(o.speed), model_error=float(o.model_error),
        pose_margin=margins.of_poses(poses.position).astype(float) if o.verify_ik and margins.margin else None,
        lower_bound=int(result.lower_bound), seams=int(assignment.seams), pen_up_length_input=ordering.pen_up_input,
        cover_size=int(report.cover_size), greedy_size=int(report.greedy_size), cover_pose=cover.cover_pose[:, :3],
        run_layer=ordering.run_layer, pen_changes=int(ordering.pen_changes), pen_change_time=float(o.pen_change_time),
        color_mode=ordering.color_mode, coverage=o.coverage,
        base_lift=None if lift is None else ordering.bases[:, 3],
        lift_min=0.0 if lift is None else float(lift[0]), lift_max=0.0 if lift is None else float(lift[1]),
        motion_splits=0 if report.motion is None else int(report.motion.splits),
        pose_axis=pen_axes,
    )


def schedule_pen_swaps(plan: A.Plan, capacity: float) -> None:
    """The plan's pen swaps for pens drawing ``capacity`` m of line each (:func:`sessions.pen_swaps`)."""
    from . import sessions

    lengths = np.array([np.linalg.norm(np.diff(plan.poses.position[plan.run_points(r)], axis=0), axis=1).sum()
                        for r in range(len(plan.sequence))])
    swaps = sessions.pen_swaps(lengths, plan.runs_layer(), capacity)
    plan.run_pen_swap, plan.pen_swaps, plan.pen_capacity = swaps.astype(np.int64), int(swaps.sum()), float(capacity)


def cut_sessions(plan: A.Plan, motion, timeline, shift: float) -> None:
    """The plan's work sessions of at most ``shift`` s (:func:`sessions.split_sessions` on the
    timeline's visit times, each session closed with the lift down and the pen capped)."""
    from ..robot.lift import LIFT_SPEED
    from . import sessions

    j = len(plan.base_pose)
    lift = np.zeros(j) if plan.base_lift is None else np.asarray(plan.base_lift, float)
    closing = np.array([sessions.close_time(h, LIFT_SPEED) for h in lift])
    plan.visit_session, plan.session_time = sessions.split_sessions(sessions.visit_times(timeline, j), shift, closing)
    plan.shift = float(shift)


#: how many times cover re-assigns with lowered margins for the poses that hold less than asked
#: (each round pins the poses short in the round before; few rounds are ever needed)
MARGIN_ROUNDS = 6


class _MarginShort(Exception):
    """Raised by the refusal hook: poses ``bad`` hold less margin than asked; cover lowers theirs.
    ``state``: the round's :class:`assign.RoundState`."""

    def __init__(self, bases, assigned, bad, state):
        super().__init__("margin short")
        self.bases, self.assigned, self.bad, self.state = bases, assigned, np.asarray(bad), state


def _refusal(solve, bases, assigned, poses, bad, margins, floor, hop_asked, seed, ik_options, near=None, tilt=0.0):
    """The ReachError for poses no base draws even at their lowered margins (>= ``floor``) and
    with the pen tilted up to ``tilt`` deg; ``near`` m: poses without a base are tried from every
    base that close (:func:`margin_mod.pose_refusal`, which names the margin met along −normal)."""
    asked = float(margins(poses.position[bad]).min())
    err = margin_mod.pose_refusal(solve, bases, assigned, poses.position, poses.normal, bad, asked, hop_asked,
                                  near=near, seed=seed, **ik_options)
    tilted = f"; the pen was tilted up to `max_tilt` {tilt:g} deg from -normal too" if tilt > 0 else ""
    if floor < margins.default:
        return ReachError(f"{err} (margins were lowered down to `min_model_error` {floor:.3f} m{tilted}; "
                          "a smaller `min_model_error` lets cover go lower)")
    return ReachError(f"{err} ({tilted[2:]})") if tilted else err


# ----------------------------------------------------------------------------------------
# IK
def _ik_solver(poses: int = 0):
    """IK of the pen from a base pose (x, y, yaw[, lift]) (``robot.ik`` through ``robot.lift``);
    for drawings of :data:`ik_runs.MIN_POSES` poses or more its first attempt compiled
    (:func:`ik_runs.solve_lifted`: the same judge)."""
    from ..robot import lift
    from . import ik_runs

    return ik_runs.solve_lifted if poses >= ik_runs.MIN_POSES else lift.solve_lifted


def _ik_options(reach: A.Reach) -> dict:
    from ..robot import ik

    return ik.robot_of_reach(reach)
