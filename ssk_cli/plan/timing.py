"""The base's drives between its poses and the plan's time (phases 4 and 5 of
:func:`~ssk_cli.plan.cover.plan_cover`): waypoints that keep the base circle clear of the wall,
their driving time, the verified pen-up hops and the motion model's time estimate."""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import artifacts as A
from ..errors import SskWarning
from . import margin as margin_mod
from . import motion as motion_mod


# ----------------------------------------------------------------------------------------
# base moves
def _segment_clear(a: np.ndarray, b: np.ndarray, wall_tree, radius: float, step: float = 0.02) -> bool:
    n = max(int(math.ceil(np.linalg.norm(b - a) / step)), 1)
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    pts = a * (1 - t) + b * t
    return bool(np.all(wall_tree.query(pts, k=1)[0] >= radius))


def plan_base_moves(bases: np.ndarray, wall_tree, base_radius: float, clearance: float) -> np.ndarray:
    """Waypoints (P, 4) = (x, y, yaw, leg) of the base from pose 0 through every pose in order:
    back off along −heading by the clearance, drive to the next pose's backed-off point,
    approach. The backing-off distance grows (up to 8×) until the drive keeps the base circle
    clear of the wall; leg = index of the pose being driven to."""
    rows = [[*bases[0], 0]]
    for j in range(1, len(bases)):
        a, b = bases[j - 1], bases[j]
        ha = np.array([math.cos(a[2]), math.sin(a[2])])
        hb = np.array([math.cos(b[2]), math.sin(b[2])])
        dist = max(clearance, 0.05)
        for _ in range(12):
            ra, rb = a[:2] - dist * ha, b[:2] - dist * hb
            if (_segment_clear(a[:2], ra, wall_tree, base_radius) and _segment_clear(ra, rb, wall_tree, base_radius)
                    and _segment_clear(rb, b[:2], wall_tree, base_radius)):
                break
            dist *= 1.25
        else:
            warnings.warn(f"the base's drive from pose {j - 1} to pose {j} passes closer than its radius "
                          f"{base_radius:.2f} m to the wall even after backing off {dist:.2f} m; check it "
                          f"before running the robot", SskWarning)
        rows += [[ra[0], ra[1], a[2], j], [rb[0], rb[1], b[2], j], [*b, j]]
    return np.array(rows, dtype=float)


def base_travel_time(bases: np.ndarray, wall_tree, base_radius: float, clearance: float, base_speed: float) -> float:
    """Seconds the base needs to drive through ``bases`` (V, 3) in order (:func:`plan_base_moves`,
    its legs timed by the motion model at ``base_speed``); quiet about tight drives."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SskWarning)
        path = plan_base_moves(np.asarray(bases, dtype=float).reshape(-1, 3), wall_tree, base_radius, clearance)
    return float(motion_mod.base_leg_times(path[:, :3], motion_mod.Motion(base_speed=base_speed)).sum())


def finish_motion(plan: A.Plan, motion, solve, model_error: float, seed: int, ik_options: dict,
                  after=None, workers: int = 1) -> dict:
    """Phase 5: verify the plan's pen-up hops (when ``solve`` is given), set its per-run travel
    heights and its ``estimated_time`` from the motion model; ``after(plan, motion, timeline)``
    then sees the timeline (the sessions, :mod:`.sessions`); return the time by kind of segment (s).
    The travel heights and joints of the visits are found on ``workers`` processes (:func:`_travel`)."""
    motion = motion.with_plan(plan)
    if solve is not None:
        margin_mod.check_hops(plan, motion, solve, model_error, seed=seed, **ik_options)
    heights, q_travel = _travel(plan, motion, solve, seed, ik_options, workers)
    if heights is not None:
        plan.run_travel = heights
    timeline = motion_mod.plan_timeline(plan, motion, q_travel)
    plan.estimated_time = timeline.total
    if after is not None:
        after(plan, motion, timeline)
    return timeline.by_kind()


class _Visits:
    """The runs of some visits of a plan (rows (R',) of its sequence, whole visits, in order),
    as :func:`margin.travel_heights` and :func:`motion.travel_configs` read a plan."""

    def __init__(self, plan, rows: np.ndarray, run_travel=None):
        self.poses, self.base_pose, self.base_lift = plan.poses, plan.base_pose, plan.base_lift
        self.sequence = np.asarray(plan.sequence)[rows]
        self.run_layer = plan.runs_layer()[rows]
        self.run_travel = None if run_travel is None else np.asarray(run_travel)[rows]
        self.pen_axes = plan.pen_axes          # the poses' pen axes (tilted where cover tilted them)


#: visits per job of :func:`_travel` (fixed; each visit's IK batches are the same in any job)
VISITS_PER_JOB = 24
#: what the jobs of :func:`_travel` read (set before the workers fork; never pickled)
_TRAVEL: dict = {}


def _travel_job(visits) -> tuple:
    """Travel heights (R',) (None without IK) and joints {(local run, 0|1): q} of the runs of visits
    ``visits`` = (first, end) of the inherited plan."""
    plan, motion, solve, seed, ik_options = (_TRAVEL[k] for k in ("plan", "motion", "solve", "seed", "ik_options"))
    rows = np.flatnonzero((plan.sequence[:, 0] >= visits[0]) & (plan.sequence[:, 0] < visits[1]))
    view = _Visits(plan, rows, plan.run_travel)
    heights = None
    if solve is not None:
        heights = view.run_travel = margin_mod.travel_heights(view, motion, solve, seed=seed, **ik_options)
    return rows, heights, motion_mod.travel_configs(view, motion, seed=seed, **ik_options)


def _travel(plan, motion, solve, seed: int, ik_options: dict, workers: int):
    """(travel heights (R,) m or None without ``solve``, travel joints {(run, 0|1): q}) of every
    run, as :func:`margin.travel_heights` and :func:`motion.travel_configs` give them for the
    whole plan: each visit's runs are solved in the same batches whichever job holds them,
    jobs of :data:`VISITS_PER_JOB` visits on ``workers`` processes (``workers.process_map``)."""
    from .. import workers as W

    visits = len(plan.base_pose)
    spans = [(a, min(a + VISITS_PER_JOB, visits)) for a in range(0, visits, VISITS_PER_JOB)]
    parts = W.forked_map(_travel_job, spans, workers, _TRAVEL, plan=plan, motion=motion, solve=solve, seed=seed,
                         ik_options=ik_options)
    heights = None if solve is None else np.full(len(plan.sequence), motion.pen_lift)
    q_travel = {}
    for rows, h, q in parts:
        if heights is not None:
            heights[rows] = h
        q_travel.update({(int(rows[r]), side): v for (r, side), v in q.items()})
    return heights, q_travel
