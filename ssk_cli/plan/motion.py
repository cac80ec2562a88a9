"""The motion model: what the robot cell does to execute a plan, and how long each part takes.

One timeline serves ``cover``'s ``estimated_time``, the exports' time stamps and ``simulate``'s
execution. Per base visit (a row of ``base_pose`` with runs in ``sequence``), in order:

* ``tuck``   — joint move of the arm to the cell's tuck posture (not before the first visit);
* ``pen_change`` — the operator swaps the pen (``pen_change_time``) when the layer changes, or
  fits a fresh pen of the same colour where the plan schedules a swap (``run_pen_swap``);
* ``drive``  — the base along its waypoints (``base_path``), leg by leg, then settles;
* ``lift_axis`` — the lift travels to the visit's height (plans with ``base_lift``).

Per pen-down run of the visit:

* ``move``   — first run of the visit (or after a pen change): joint move from the tuck to a
  point further out, then ``move_in_time`` straight in to the *travel point* ``travel_height`` m
  off the start along its normal;
  ``travel`` — otherwise a Cartesian pen-up move from the previous travel point;
* ``descend`` — travel point → *hop point* ``pen_lift`` m off the wall (skipped when equal);
* ``approach`` — hop point → the modelled surface, its last ``creep_distance`` crept at
  ``creep_speed`` (a guarded touchdown); ``press`` — the target pushed γz beyond it;
* ``dwell``  — contact settles; ``draw`` — the run at the drawing speed;
* ``lift``   — the pen back to the hop point; ``retreat`` — on to the travel point.

Joint moves are minimum-jerk with every joint's peak speed at most ``joint_fraction`` of its
limit (the paper drew at 20 % of the iiwa's limits); Cartesian moves are minimum-jerk with a
peak speed; base legs also respect a peak acceleration. A minimum-jerk move of length d and
duration T peaks at 1.875 d / T in speed and 5.7735 d / T² in acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import UsageError
from .. import tolerances as _T
from ..robot import ik as _ik

#: minimum-jerk profile: peak speed = MJ_SPEED * d / T, peak acceleration = MJ_ACCEL * d / T²
MJ_SPEED = 1.875
MJ_ACCEL = 5.7735
#: pen-up clearance (m) off the wall of a plan made without a model-error margin
PEN_LIFT = 0.02
#: pen-up travel between runs happens at least this far (m) off the wall: a move close to a
#: curved wall brushes it
TRAVEL_HEIGHT = 0.08
#: s, the shortest pen-down speed ramp, from rest at a run's start and to rest at its end
#: (ramp_warp): the period of the pen-on-wall mode, the pen's contact spring (2 kN/m) against the
#: arm's inertia along the pen (built-in 3.1 kg: 2π sqrt(3.1 / 2000) = 0.25 s; the shipped arms
#: 0.18-0.30 s), so the smooth rise excites it little (docs/robot.md, "The speed ramp")
DRAW_RAMP = 0.25
#: m/s², the ramp's peak acceleration (1.5 v / T for a smoothstep of T s): a faster drawing speed
#: ramps longer, T = max(DRAW_RAMP, 1.5 v / this); 0.3 m/s² is DRAW_RAMP's at the 5 cm/s default
DRAW_RAMP_ACCEL = 0.3
#: the kinds of timeline segments, in the order they occur within a run
KINDS = ("tuck", "pen_change", "drive", "lift_axis", "move", "travel", "descend", "approach", "press", "dwell",
         "draw", "lift", "retreat")


@dataclass(frozen=True)
class Motion:
    """Speeds (m/s, rad/s), accelerations (m/s²) and fixed times (s) of the robot cell."""

    joint_velocity: tuple = ()           # rad/s per arm joint: the cell's (robot.cell) when empty
    rest: tuple = ()                     # rad, the cell's drawing posture (the travel points' fallback)
    tuck: tuple = ()                     # rad, the cell's posture for base moves
    joint_fraction: float = 0.2          # share of the joint speed limits at the peak of a move
    joint_min_time: float = 0.4          # s, shortest joint move
    move_in_time: float = 0.5            # s, straight in to the travel point after a joint move from the tuck
                                         # that ends further out (the joint sweep keeps off a bulging wall)
    settle_time: float = 0.2             # s, holding still after a joint move
    draw_speed: float = 0.05             # m/s along the path, pen down
    draw_ramp: float = DRAW_RAMP         # s, a run's speed rises from rest over at least this at its start and
                                         # falls to rest over it at its end (ramp_time, ramp_warp; docs/robot.md)
    draw_ramp_accel: float = DRAW_RAMP_ACCEL  # m/s², at most this acceleration in the ramps (a longer ramp if needed)
    travel_speed: float = 0.2            # m/s, peak of Cartesian pen-up travel
    turn_speed: float = 0.5              # rad/s, peak turn of the pen frame during travel
    travel_min_time: float = 0.5
    approach_speed: float = 0.05         # m/s, peak of the move onto the wall
    approach_min_time: float = 0.8
    creep_speed: float = 0.02            # m/s, the end of the approach (guarded touchdown) until the pen touches
    touch_margin: float = 0.003          # m in front of the nearest the wall can be, where the creep starts
    hop_speed: float = 0.2               # m/s, peak of descend / retreat moves
    hop_min_time: float = 0.5
    lift_speed: float = 0.3              # m/s, peak of the target leaving the wall (γz + pen_lift)
    lift_min_time: float = 0.6
    press_time: float = 0.5              # s, the target pushed γz beyond the surface
    dwell_time: float = 1.0              # s, the pressed pen held still before the stroke (measured: 0.5 s leaves
                                         # 12 % of a 3 cm-off wall uninked, the soft pen spring needs ~1 s to meet it)
    offset: float = 0.08                 # m, γz (paper Eq. 7)
    pen_lift: float = PEN_LIFT           # m, hop point off the wall
    travel_height: float = TRAVEL_HEIGHT # m, pen-up travel at max(pen_lift, this)
    base_speed: float = 0.3              # m/s
    base_yaw_speed: float = 0.3          # rad/s
    base_accel: float = 0.5              # m/s²
    base_min_time: float = 0.5           # s per leg
    base_settle_time: float = 0.5        # s after the last leg
    lift_axis_speed: float = _T.CELL_LIFT_SPEED  # m/s, peak of the lift under the arm (robot.lift); the cell's
                                         # [lift] speed replaces this default (for_robot)
    lift_axis_min_time: float = 0.5      # s per lift move
    lift_axis_settle_time: float = 0.5   # s after it
    pen_change_time: float = 60.0        # s, operator swaps the pen

    def for_robot(self, urdf=None, tip=_ik.TIP, **_ignored) -> "Motion":
        """This motion with the robot cell's facts where it has none: joint speed limits, rest and
        tuck postures, lift speed (``urdf``/``tip`` as ``robot.ik.robot_of_reach`` gives them)."""
        cell = _ik.robot_cell(urdf, tip)
        chain = _ik.arm_chain(urdf, None, tip)
        rest = tuple(float(v) for v in _ik.home_posture(chain))
        changes = {}
        if len(self.joint_velocity) != cell.dof:
            changes["joint_velocity"] = tuple(float(v) for v in cell.velocity)
        if len(self.rest) != cell.dof:
            changes["rest"] = rest
        if len(self.tuck) != cell.dof:
            changes["tuck"] = rest if cell.tuck is None else tuple(float(v) for v in cell.tuck)
        if self.lift_axis_speed == _T.CELL_LIFT_SPEED and cell.lift_speed != _T.CELL_LIFT_SPEED:
            changes["lift_axis_speed"] = float(cell.lift_speed)
        return replace(self, **changes) if changes else self

    def with_plan(self, plan) -> "Motion":
        """This motion with the plan's robot (:meth:`for_robot`, the robot its reach map records)
        and its own pen lift, drawing speed and pen-change time (when set)."""
        self = self.for_robot(**_ik.robot_of_reach(plan.reach)) if getattr(plan, "reach", None) is not None \
            else self.for_robot()
        changes = {}
        for name, attr in (("pen_lift", "pen_lift"), ("draw_speed", "draw_speed"),
                           ("pen_change_time", "pen_change_time")):
            value = getattr(plan, attr, None)
            if value is not None and float(value) > 0:
                changes[name] = float(value)
        return replace(self, **changes) if changes else self

    @property
    def ramp_time(self) -> float:
        """s, how long a run's speed ramps from rest and to rest take: ``draw_ramp``, longer when
        the drawing speed would then accelerate faster than ``draw_ramp_accel`` (peak 1.5 v / T)."""
        return max(float(self.draw_ramp), 1.5 * float(self.draw_speed) / float(self.draw_ramp_accel))

    @property
    def hop_out(self) -> float:
        """Distance (m) off the wall of the pen-up travel points."""
        return max(self.pen_lift, self.travel_height)


def check_motion(m: Motion) -> None:
    """UsageError when a speed or time is not a positive finite number (times may be 0)."""
    for name in ("joint_fraction", "draw_speed", "travel_speed", "turn_speed", "approach_speed", "hop_speed",
                 "lift_speed", "base_speed", "base_yaw_speed", "base_accel", "lift_axis_speed", "draw_ramp_accel"):
        v = float(getattr(m, name))
        if not np.isfinite(v) or v <= 0:
            raise UsageError(f"the motion model's {name} must be a positive number, got {v}")
    if m.joint_fraction > 1:
        raise UsageError(f"the share of the joint speed limits must lie in (0, 1], got {m.joint_fraction}")
    for name in ("pen_lift", "pen_change_time", "dwell_time", "press_time"):
        v = float(getattr(m, name))
        if not np.isfinite(v) or v < 0:
            raise UsageError(f"the motion model's {name} must be a number >= 0, got {v}")


# ----------------------------------------------------------------------------------------
# primitives (pure numpy)
def min_jerk_time(distance, peak_speed: float, minimum: float = 0.0, peak_accel: float | None = None):
    """Duration (s) of a minimum-jerk move over ``distance`` (m or rad, scalar or array) whose
    speed peaks at ``peak_speed`` and, if given, acceleration at ``peak_accel``; at least ``minimum``."""
    d = np.abs(np.asarray(distance, dtype=float))
    t = MJ_SPEED * d / peak_speed
    if peak_accel is not None:
        t = np.maximum(t, np.sqrt(MJ_ACCEL * d / peak_accel))
    return np.maximum(t, minimum)


def lift_axis_time(distance: float, m: Motion) -> tuple[float, float]:
    """(move s, settle s) of the lift under the arm travelling ``distance`` m (either sign):
    min-jerk at ``lift_axis_speed``, at least ``lift_axis_min_time``, then the settle time."""
    return float(min_jerk_time(distance, m.lift_axis_speed, m.lift_axis_min_time)), float(m.lift_axis_settle_time)


def joint_move_time(q_from, q_to, m: Motion) -> float:
    """Duration (s) of a joint move q_from → q_to (n,) rad, without the settle time: the joint
    that needs longest at ``joint_fraction`` of its limit sets it."""
    dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
    if len(m.joint_velocity) != len(dq):
        m = replace(m, joint_velocity=()).for_robot() if len(dq) == _ik.robot_cell().dof else m
    if len(m.joint_velocity) != len(dq):
        raise ValueError(f"a joint move of {len(dq)} joints timed with {len(m.joint_velocity)} speed limits")
    limits = np.asarray(m.joint_velocity, dtype=float) * m.joint_fraction
    return float(max(m.joint_min_time, MJ_SPEED * float(np.max(dq / limits)) if len(dq) else 0.0))


def travel_time(a, b, qa, qb, m: Motion) -> float:
    """Duration (s) of a Cartesian pen-up move a → b (3,) m turning the pen frame qa → qb (xyzw)."""
    dist = float(np.linalg.norm(np.asarray(b, float) - np.asarray(a, float)))
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    cos_half = abs(float(np.dot(qa, qb))) / max(float(np.linalg.norm(qa) * np.linalg.norm(qb)), 1e-12)
    angle = 2.0 * float(np.arccos(min(1.0, cos_half)))
    return float(max(m.travel_min_time, MJ_SPEED * dist / m.travel_speed, MJ_SPEED * angle / m.turn_speed))


def draw_time(positions: np.ndarray, m: Motion) -> float:
    """Duration (s) of a pen-down run through ``positions`` (n, 3) m at the drawing speed, its
    speed ramped from and to rest over ``m.ramp_time`` s at either end (:func:`ramped_time`)."""
    p = np.asarray(positions, dtype=float)
    length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0
    return ramped_time(length / m.draw_speed, m.ramp_time)


def ramped_time(t0: float, ramp: float) -> float:
    """Duration (s) of a run that takes ``t0`` s at its unramped speed once its speed rises from
    rest over ``ramp`` s and falls to rest over ``ramp`` s (:func:`ramp_warp`): ``t0 + ramp``,
    and ``2 ramp`` for a run shorter than ``ramp`` at full speed; 0 for a run of no length."""
    t0, ramp = float(t0), max(float(ramp), 0.0)
    return t0 if t0 <= 0 or ramp == 0 else max(t0 + ramp, 2.0 * ramp)


def _ramp_area(u):
    """∫₀ᵘ h, h(u) = 3u² − 2u³ (smoothstep: 0 → 1 with zero slope at both ends), u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 - 0.5 * u ** 4


def ramp_warp(tau, t0: float, ramp: float) -> np.ndarray:
    """The unramped run's clock φ (s, same shape as ``tau``) at the ramped run's times ``tau`` (s):
    a run that follows its unramped schedule s₀(t) (``t0`` s long) as s₀(φ(τ)) starts and ends at
    rest. φ' = c h(τ / ramp) over the first ``ramp`` s, 1 in between, c h((T − τ) / ramp) over the
    last ``ramp`` s, T = :func:`ramped_time`, h the smoothstep, c = min(1, t0 / ramp) (a short run
    peaks at c times its speed instead of accelerating harder). The speed's rise is smooth (zero
    acceleration at rest and at full speed, peak acceleration 1.5 v / ramp), each ramp costs
    ramp / 2 s, and φ(T) = t0 exactly."""
    tau = np.asarray(tau, dtype=float)
    total = ramped_time(t0, ramp)
    if total == t0:
        return np.clip(tau, 0.0, max(t0, 0.0))
    c = min(1.0, t0 / ramp)
    rise = c * ramp * _ramp_area(tau / ramp)
    fall = t0 - c * ramp * _ramp_area((total - tau) / ramp)
    middle = c * ramp / 2.0 + (tau - ramp)
    return np.where(tau <= ramp, rise, np.where(tau >= total - ramp, fall, middle))


def ramped_clock(t, t0: float, ramp: float) -> np.ndarray:
    """The inverse of :func:`ramp_warp`: the ramped run's time τ (s) at which its unramped clock
    reads ``t`` (s, 0..t0, e.g. arc length / drawing speed), for the exports' time stamps.
    Exact in between the ramps; within them ∫h is inverted by interpolation on samples dense
    where it is flat (error under 1 µs for a 0.25 s ramp)."""
    t = np.asarray(t, dtype=float)
    total = ramped_time(t0, ramp)
    if total == t0:
        return t.copy()
    c = min(1.0, t0 / ramp)
    u = np.r_[0.0, np.geomspace(1e-7, 0.02, 600), np.linspace(0.02, 1.0, 4000)[1:]]
    area = _ramp_area(u)

    def inverse(a):
        return np.interp(a, area, u)
    rise = ramp * inverse(t / (c * ramp))
    fall = total - ramp * inverse((t0 - t) / (c * ramp))
    middle = t + ramp / 2.0
    return np.where(t <= c * ramp / 2.0, rise, np.where(t >= t0 - c * ramp / 2.0, fall, middle))


def draw_clock(arc: np.ndarray, m: Motion) -> np.ndarray:
    """Times (s) from a run's draw start at which the pen passes the arc lengths ``arc`` (K,) m
    (0 .. the run's length, ``arc[-1]``), at the drawing speed ramped as :func:`draw_time` says."""
    arc = np.asarray(arc, dtype=float)
    length = float(arc[-1]) if len(arc) else 0.0
    return ramped_clock(arc / m.draw_speed, length / m.draw_speed, m.ramp_time)


def base_leg_times(waypoints: np.ndarray, m: Motion) -> np.ndarray:
    """Durations (k-1,) s of the base legs between ``waypoints`` (k, >=3) = (x, y, yaw): each a
    minimum-jerk move whose translation and turn both keep within the base's speed and
    acceleration (the yaw difference taken the short way round)."""
    w = np.asarray(waypoints, dtype=float)
    if len(w) < 2:
        return np.zeros(0)
    d = np.diff(w[:, :3], axis=0)
    dxy = np.hypot(d[:, 0], d[:, 1])
    dyaw = np.abs((d[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    t_xy = min_jerk_time(dxy, m.base_speed, m.base_min_time, m.base_accel)
    t_yaw = min_jerk_time(dyaw, m.base_yaw_speed, m.base_min_time)
    return np.maximum(t_xy, t_yaw)


def run_travel(plan, m: Motion, r: int) -> float:
    """How far (m) off the wall run ``r``'s pen-up travel points lie: the plan's ``run_travel``
    (cover lowers it where the arm cannot reach ``hop_out``), else ``m.hop_out``; never below
    the pen lift."""
    heights = getattr(plan, "run_travel", None)
    h = float(heights[r]) if heights is not None and len(heights) > r else m.hop_out
    return max(h, m.pen_lift)


def hop_points(position, normal, m: Motion, travel: float | None = None):
    """(travel point, hop point) (3,) each, m: ``travel`` (default ``hop_out``) and ``pen_lift``
    off ``position`` along ``normal``."""
    p, n = np.asarray(position, float), np.asarray(normal, float)
    return p + (m.hop_out if travel is None else travel) * n, p + m.pen_lift * n


def creep_distance(m: Motion) -> float:
    """m of the approach crept at ``creep_speed`` onto the model: from ``touch_margin`` in front
    of the nearest the wall can be (the pen lift's allowance beyond :data:`PEN_LIFT` for model
    error) to the surface."""
    return min(max(m.pen_lift - PEN_LIFT, 0.0) + m.touch_margin, m.pen_lift)


def run_phase_times(m: Motion, travel: float | None = None) -> dict:
    """Durations (s) of the fixed phases around a pen-down run whose travel points lie
    ``travel`` m (default ``hop_out``) off the wall: descend, approach, press, dwell, lift,
    retreat (descend and retreat 0 when the travel point is the hop point); ``creep`` is the
    end of ``approach`` crept onto the wall (:func:`creep_distance`), the rest a min-jerk move."""
    hop = (m.hop_out if travel is None else travel) - m.pen_lift
    hop_t = float(min_jerk_time(hop, m.hop_speed, m.hop_min_time)) if hop > 1e-9 else 0.0
    creep = creep_distance(m) / m.creep_speed
    return {"descend": hop_t,
            "approach": float(min_jerk_time(m.pen_lift, m.approach_speed, m.approach_min_time)) + creep,
            "creep": creep,
            "press": float(m.press_time), "dwell": float(m.dwell_time),
            "lift": float(min_jerk_time(m.offset + m.pen_lift, m.lift_speed, m.lift_min_time)),
            "retreat": hop_t}


# ----------------------------------------------------------------------------------------
# the plan's timeline
@dataclass
class Timeline:
    """Segments of a plan's execution in order: ``kind`` (str, one of :data:`KINDS`), ``visit``
    (base visit index), ``run`` (sequence row, -1 for visit-level segments), ``start`` and
    ``duration`` in seconds from the start of the (resumed) execution."""

    kind: list = field(default_factory=list)
    visit: list = field(default_factory=list)
    run: list = field(default_factory=list)
    start: list = field(default_factory=list)
    duration: list = field(default_factory=list)

    def add(self, kind: str, visit: int, run: int, duration: float) -> None:
        self.start.append(self.total)
        self.kind.append(kind)
        self.visit.append(int(visit))
        self.run.append(int(run))
        self.duration.append(float(duration))

    @property
    def total(self) -> float:
        return float(self.start[-1] + self.duration[-1]) if self.start else 0.0

    def by_kind(self) -> dict:
        """Seconds spent in each kind of segment, and "total"."""
        out = {k: 0.0 for k in KINDS}
        for k, d in zip(self.kind, self.duration):
            out[k] += d
        out["total"] = self.total
        return out

    def segment(self, kind: str, run: int) -> tuple[float, float]:
        """(start, duration) s of the segment of ``kind`` belonging to ``run`` (KeyError if none)."""
        for k, r, s, d in zip(self.kind, self.run, self.start, self.duration):
            if k == kind and r == run:
                return s, d
        raise KeyError((kind, run))


def run_points(row) -> np.ndarray:
    """Pose indices of a sequence row (base, first, last, reversed) in drawing order."""
    idx = np.arange(int(row[1]), int(row[2]) + 1)
    return idx[::-1] if int(row[3]) else idx


def visit_runs(plan, first_run: int = 0) -> list:
    """[(visit j, [sequence rows r of j, in order])] for the visits with runs at or after
    ``first_run``, in execution order (visits by index, runs in sequence order)."""
    seq = np.asarray(plan.sequence)
    if not 0 <= first_run < max(len(seq), 1):
        raise UsageError(f"`from_run` {first_run} is not a row of the plan's sequence (0..{len(seq) - 1})")
    rows = np.arange(first_run, len(seq))
    out = []
    for j in range(len(plan.base_pose)):
        mine = rows[seq[rows, 0] == j]
        if mine.size:
            out.append((j, [int(r) for r in mine]))
    return out


def drive_waypoints(plan, j_from: int, j_to: int) -> np.ndarray:
    """Base waypoints (k, 3) from visit ``j_from`` to visit ``j_to`` through the plan's
    ``base_path`` legs (and any visits in between)."""
    bp = np.asarray(plan.base_pose, dtype=float)
    path = getattr(plan, "base_path", None)
    pts = [bp[j_from]]
    for leg in range(j_from + 1, j_to + 1):
        if path is not None and len(path):
            pts.extend(path[path[:, 3].astype(int) == leg, :3])
        pts.append(bp[leg])
    return np.array(pts)


def _layer(plan, r: int):
    """The layer run ``r`` draws (the plan's ``runs_layer()``, or ``run_layer``), None if unknown."""
    layers = plan.runs_layer() if hasattr(plan, "runs_layer") else getattr(plan, "run_layer", None)
    return None if layers is None or len(layers) <= r else int(layers[r])


def _swap(plan, r: int) -> bool:
    """Whether a fresh pen (the last one ran dry: ``run_pen_swap``) is fitted before run ``r``."""
    swaps = getattr(plan, "run_pen_swap", None)
    return swaps is not None and len(swaps) > r and bool(swaps[r])


def _lift_height(plan, j: int) -> float:
    lift = getattr(plan, "base_lift", None)
    return float(lift[j]) if lift is not None and len(lift) > j else 0.0


def visit_pose(plan, j: int) -> np.ndarray:
    """Base visit ``j``'s pose as ``robot.lift.solve_lifted`` takes it: (x m, y m, yaw rad) (3,),
    with the lift height (4,) (x, y, yaw, lift m) when the plan has a lift."""
    base = np.asarray(plan.base_pose[j], dtype=float)[:3]
    return base if getattr(plan, "base_lift", None) is None else np.r_[base, _lift_height(plan, j)]


def plan_timeline(plan, m: Motion, q_travel: dict | None = None, first_run: int = 0) -> Timeline:
    """The timeline of ``plan`` from sequence row ``first_run`` (the arm starts tucked at that
    run's base visit). ``q_travel`` maps (run, 0) / (run, 1) to the arm joints (n,) at the run's
    travel point before / after it (:func:`travel_configs`); missing entries use the robot's
    rest posture."""
    check_motion(m)
    from .tilt import plan_frames

    pos, nrm, quat = plan.poses.position, plan.poses.normal, plan_frames(plan)
    q_travel = q_travel or {}
    if not m.rest or not m.tuck:
        m = m.with_plan(plan)
    rest = np.asarray(m.rest, dtype=float)
    TUCK_POSTURE = np.asarray(m.tuck, dtype=float)
    tl = Timeline()
    prev = None                                  # (visit, last run) executed
    for j, runs in visit_runs(plan, first_run):
        if prev is not None:
            tl.add("tuck", j, -1, joint_move_time(q_travel.get((prev[1], 1), rest), TUCK_POSTURE, m) + m.settle_time)
            if _layer(plan, runs[0]) != _layer(plan, prev[1]) or _swap(plan, runs[0]):
                tl.add("pen_change", j, -1, m.pen_change_time)
            legs = base_leg_times(drive_waypoints(plan, prev[0], j), m)
            tl.add("drive", j, -1, float(legs.sum()) + m.base_settle_time)
            dz = _lift_height(plan, j) - _lift_height(plan, prev[0])
            if abs(dz) > 1e-9:
                tl.add("lift_axis", j, -1, sum(lift_axis_time(dz, m)))
        last = None
        for r in runs:
            idx = run_points(plan.sequence[r])
            if last is not None and (_layer(plan, r) != _layer(plan, last) or _swap(plan, r)):
                tl.add("tuck", j, r, joint_move_time(q_travel.get((last, 1), rest), TUCK_POSTURE, m) + m.settle_time)
                tl.add("pen_change", j, r, m.pen_change_time)
                last = None
            if last is None:
                tl.add("move", j, r, joint_move_time(TUCK_POSTURE, q_travel.get((r, 0), rest), m) + m.settle_time
                       + m.move_in_time)
            else:
                end = run_points(plan.sequence[last])[-1]
                a, _ = hop_points(pos[end], nrm[end], m, run_travel(plan, m, last))
                b, _ = hop_points(pos[idx[0]], nrm[idx[0]], m, run_travel(plan, m, r))
                tl.add("travel", j, r, travel_time(a, b, quat[end], quat[idx[0]], m))
            phases = run_phase_times(m, run_travel(plan, m, r))
            for kind in ("descend", "approach", "press", "dwell"):
                if phases[kind] > 0:
                    tl.add(kind, j, r, phases[kind])
            tl.add("draw", j, r, draw_time(pos[idx], m))
            for kind in ("lift", "retreat"):
                if phases[kind] > 0:
                    tl.add(kind, j, r, phases[kind])
            last = r
        prev = (j, last)
    return tl


def travel_configs(plan, m: Motion, first_run: int = 0, *, urdf=None, pen_length=None, tip: str | None = _ik.TIP,
                   seed: int = 0) -> dict:
    """Arm joints at the travel points next to every joint move: {(run, 0): q before the
    first run of a visit (or after a pen change), (run, 1): q after the last one}, solved by the
    numpy IK (robot.ik, the arm raised by the visit's lift) with the pen as at the pose (−normal or
    the plan's tilted ``pose_axis``);
    unreachable points are left out."""
    from ..robot import lift

    pos, nrm, pen = plan.poses.position, plan.poses.normal, plan.pen_axes()
    layers = [_layer(plan, r) for r in range(len(plan.sequence))]
    out = {}
    for j, runs in visit_runs(plan, first_run):
        want = []
        for k, r in enumerate(runs):
            idx = run_points(plan.sequence[r])
            if k == 0 or layers[r] != layers[runs[k - 1]]:
                want.append(((r, 0), idx[0]))
            if k == len(runs) - 1 or layers[r] != layers[runs[k + 1]]:
                want.append(((r, 1), idx[-1]))
        points = np.array([hop_points(pos[i], nrm[i], m, run_travel(plan, m, key[0]))[0] for key, i in want])
        res = lift.solve_lifted(visit_pose(plan, j), points, pen[[i for _, i in want]], urdf=urdf,
                                 pen_length=pen_length, tip=tip, seed=seed)
        for (key, _), ok, q in zip(want, res.ok, res.q):
            if ok:
                out[key] = np.asarray(q, dtype=float)
    return out


def plan_motion(plan, first_run: int = 0) -> tuple[Motion, Timeline]:
    """(motion, timeline) of ``plan`` from sequence row ``first_run``: the default motion with
    the plan's pen lift, drawing speed and pen-change time, joint moves timed from IK of the
    travel points (the robot the plan's reach map was made for)."""
    from ..robot.ik import robot_of_reach

    motion = Motion().with_plan(plan)
    q = travel_configs(plan, motion, first_run, seed=int(plan.seed), **robot_of_reach(plan.reach))
    return motion, plan_timeline(plan, motion, q, first_run)
