"""Shifts and pens: a long plan cut into work sessions, and pens that run dry (facade scale).

A 30 m facade is days of drawing: the robot works in shifts, each ending with the lift down
and the pen capped; the next starts from wherever the base was left, so it re-localises
against the wall before drawing. A pen draws a limited length of line before it runs dry.

- :func:`parse_duration` — ``--shift`` text: ``8h``, ``90m``, ``45s``, ``1h30m`` or bare seconds.
- :func:`pen_swaps` — which runs start with a fresh pen: a pen (a new colour's included) draws
  at most ``capacity`` m of line; a run is never cut for a swap (a run longer than a pen is
  refused). Swaps are events like colour changes (``motion.plan_timeline`` gives them the
  ``tuck`` + ``pen_change`` segments, priced at ``pen_change_time``).
- :func:`split_sessions` — the visits in execution order packed greedily into sessions whose
  time (visits + the closing lift-down and cap + the opening re-localisation) stays within the
  shift: a session ends at a visit boundary; a visit longer than the shift is a session of its
  own (warned). Greedy packing in order is optimal for the count of sessions: it ends each
  session as late as possible, and sessions must follow the plan's order.
- :func:`session_plan` — the plan of one session alone (its visits, runs and base path),
  for ``simulate --session K`` and ``export --session K``.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np

from .. import tolerances as T
from ..errors import SskWarning, UsageError

_UNITS = {"h": 3600.0, "m": 60.0, "s": 1.0}


def parse_duration(text) -> float:
    """Seconds of a duration ``8h``, ``90m``, ``1h30m``, ``45s`` or bare seconds (``3600``);
    UsageError naming ``--shift`` for anything else or a non-positive one."""
    s = str(text).strip().lower().replace(" ", "")
    try:
        value = float(s)
    except ValueError:
        parts = re.fullmatch(r"((?:\d+(?:\.\d*)?|\.\d+)[hms])+", s)
        if not parts:
            raise UsageError(f"`shift` wants a duration such as 8h, 90m, 1h30m or seconds, got '{text}'") from None
        value = sum(float(n) * _UNITS[u] for n, u in re.findall(r"(\d+(?:\.\d*)?|\.\d+)([hms])", s))
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"`shift` must be a positive duration, got '{text}'")
    return value


def pen_swaps(run_lengths: np.ndarray, run_layer: np.ndarray | None, capacity: float) -> np.ndarray:
    """(R,) bool: a fresh pen of the same colour before run r. ``run_lengths`` (R,) m of line
    in execution order, ``run_layer`` (R,) the colour of each (a colour change brings a fresh pen
    and is not a swap), ``capacity`` m of line a pen draws. UsageError for a run longer than a pen."""
    lengths = np.asarray(run_lengths, dtype=float)
    layer = np.zeros(len(lengths), np.int64) if run_layer is None else np.asarray(run_layer)
    long = np.flatnonzero(lengths > capacity)
    if long.size:
        raise UsageError(f"run {long[0]} draws {lengths[long[0]]:.2f} m of line, more than a pen's "
                         f"`pen_capacity` {capacity:g} m (a run is not cut for a swap); give `pen_capacity` "
                         f"of at least {math.ceil(lengths.max() * 100) / 100:g}")
    swap = np.zeros(len(lengths), dtype=bool)
    used = 0.0
    for r, length in enumerate(lengths):
        if r > 0 and layer[r] != layer[r - 1]:
            used = 0.0
        elif used + length > capacity:
            swap[r], used = True, 0.0
        used += length
    return swap


def visit_times(timeline, visits: int) -> np.ndarray:
    """(J,) s of each visit's segments in a ``motion.Timeline`` (its tuck, drive, lift and runs)."""
    out = np.zeros(visits)
    np.add.at(out, np.asarray(timeline.visit, dtype=np.int64), np.asarray(timeline.duration, dtype=float))
    return out


def close_time(lift_height: float, lift_speed: float) -> float:
    """s to end a session: the lift down from ``lift_height`` m at ``lift_speed`` m/s, the arm
    tucked and the pen capped (:data:`tolerances.SESSION_CLOSE_TIME`)."""
    return float(lift_height) / max(float(lift_speed), 1e-9) + T.SESSION_CLOSE_TIME


def split_sessions(times: np.ndarray, shift: float, closing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Visits (J,) of ``times`` s, in execution order, packed into sessions of at most ``shift``
    s: a session's time is its visits' times + ``closing[j]`` of its last visit j + (after the
    first session) :data:`tolerances.SESSION_OPEN_TIME` to re-localise. Returns (visit_session
    (J,) int, session_time (K,) s). A visit that alone exceeds the shift is a session of its own."""
    times, closing = np.asarray(times, float), np.asarray(closing, float)
    session = np.zeros(len(times), dtype=np.int64)
    spans, k, acc, start = [], 0, 0.0, 0
    for j, t in enumerate(times):
        opening = T.SESSION_OPEN_TIME if k > 0 else 0.0
        if j > start and opening + acc + t + closing[j] > shift:
            spans.append(opening + acc + closing[j - 1])
            k, acc, start = k + 1, 0.0, j
            opening = T.SESSION_OPEN_TIME
        session[j] = k
        acc += t
        if j == start and opening + t + closing[j] > shift:
            warnings.warn(f"base visit {j} takes {t / 3600:.2f} h, more than the shift of {shift / 3600:.2f} h: it "
                          f"is a session of its own; give a longer `shift`", SskWarning)
    if len(times):
        spans.append((T.SESSION_OPEN_TIME if k > 0 else 0.0) + acc + closing[-1])
    return session, np.asarray(spans, dtype=float)


def session_plan(plan, k: int):
    """The plan of session ``k`` alone (``visit_session`` == k): its visits renumbered from 0,
    their runs, base path legs, lifts and per-run data; poses of other sessions get base −1.
    UsageError when the plan has no sessions or ``k`` is not one of them."""
    import dataclasses

    vs = getattr(plan, "visit_session", None)
    if vs is None:
        raise UsageError("the plan has no sessions: make it with `ssk cover --shift DURATION`")
    count = int(vs.max()) + 1 if len(vs) else 0
    if not 0 <= int(k) < count:
        raise UsageError(f"`session` {k} is not a session of the plan (0..{count - 1})")
    visits = np.flatnonzero(vs == int(k))
    renumber = np.full(len(vs), -1, dtype=np.int64)
    renumber[visits] = np.arange(len(visits))
    rows = np.flatnonzero(np.isin(plan.sequence[:, 0], visits))
    seq = plan.sequence[rows].copy()
    seq[:, 0] = renumber[seq[:, 0]]
    pb = plan.point_base
    point_base = np.where(pb >= 0, renumber[np.maximum(pb, 0)], -1)
    path = plan.base_path
    if path is not None and len(path):
        leg = path[:, 3].astype(np.int64)
        keep = np.isin(leg, visits[1:])                     # the drives into this session's later visits
        path = path[keep].copy()
        path[:, 3] = renumber[leg[keep]]
        path = np.vstack([[*plan.base_pose[visits[0]], 0.0], path])

    def per_run(a):
        return None if a is None else np.asarray(a)[rows]
    swaps = getattr(plan, "run_pen_swap", None)
    return dataclasses.replace(
        plan, base_pose=plan.base_pose[visits], point_base=point_base, sequence=seq, base_path=path,
        base_lift=None if plan.base_lift is None else plan.base_lift[visits],
        run_layer=per_run(plan.run_layer), run_travel=per_run(plan.run_travel),
        run_pen_swap=per_run(swaps), pen_swaps=int(np.count_nonzero(per_run(swaps))) if swaps is not None else 0,
        visit_session=np.zeros(len(visits), dtype=np.int64), session_time=plan.session_time[[int(k)]],
        estimated_time=float(plan.session_time[int(k)]), session=int(k),
        pen_down_length=float(sum(_run_length(plan, int(r)) for r in rows)))


def _run_length(plan, r: int) -> float:
    p = plan.poses.position[plan.run_points(r)]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
