"""One piece of a plan executed in pybullet: the simulated clock, the pen's contact and the record.

Per base pose: the base drives along the plan's ``base_path`` (or a straight move) with the arm
tucked; per run of ``sequence``: a joint-space move above the first point, an approach along
the normal, the stroke under Cartesian impedance control with the target pushed γz beyond the
model (paper Eq. 7), and a lift along the normal. Ink is recorded only during pen-down runs.
A pose cover drew with a tilted pen (the plan's ``pose_axis``) is held in its tilted frame, and its
press and force tracking push along the pen (the approach, creep and lift stay along the normal,
where cover verified the margin): the contact force is the wall's, along the normal.
:class:`Execution` holds one method per kind of motion; :func:`execution_motion` is the motion
model (plan/motion.py) it executes; :func:`stroke_targets` a run's per-step targets.
"""

from __future__ import annotations

import numpy as np

from .. import artifacts as A
from ..errors import SimulationError
from ..plan.motion import PEN_LIFT
STANDOFF = PEN_LIFT        # pen-up clearance above the surface of a plan without a pen_lift, metres
INK_SPACING = 5e-4         # metres between recorded ink points
FORCE_TRACKING_TIME = 0.02 # s, time constant of the force-tracking integral term (tuned: 0.3 s left 0.8 N std on small curves)
FORCE_TRACKING_REACH = 0.1 # m, how far beyond gamma_z the force tracking may move the target
JOINT_SPEED_FRACTION = 0.5  # strokes slow down where a joint would turn faster than this fraction of its limit
FOLLOW_POSTURE = True       # the null-space posture follows the IK branch along each stroke (sim/posture.py)
CLEARANCE_OUT = 0.3         # m beyond the retreat point where a move from the tucked arm ends
CONTACT_FORCE = 0.05       # N: weaker contact leaves no ink


def _min_jerk(n: int):
    """Min-jerk profile s(τ) and ds/dτ on n samples of τ ∈ (0, 1]."""
    tau = np.arange(1, n + 1) / n
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    ds = 30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4
    return s, ds


def _segment(a: np.ndarray, b: np.ndarray, duration: float, dt: float):
    """Min-jerk straight move a → b: positions (n, 3), velocities (n, 3) m/s."""
    n = max(1, int(round(duration / dt)))
    s, ds = _min_jerk(n)
    d = b - a
    return a + s[:, None] * d, (ds / (n * dt))[:, None] * d


def stroke_targets(positions: np.ndarray, normals: np.ndarray, quaternions: np.ndarray, offset: float,
                   speed: float, dt: float, s: np.ndarray | None = None):
    """Per-step targets of one pen-down run at constant path speed (or along the arc lengths
    ``s`` (T,) m reached at each step, when given).

    positions, normals : (n, 3); quaternions : (n, 4). Returns x_d (T, 3) pushed ``offset``
    along −n (Eq. 7), v_d (T, 3) m/s, R_d (T, 3, 3), s (T,) planned arc length (m) and the
    pose index (T,) the step lies after.
    """
    from ..geometry import quat_to_matrix

    seg = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    length = cum[-1]
    if s is None:
        steps = max(1, int(np.ceil(length / (speed * dt))))
        s = np.minimum(np.arange(1, steps + 1) * speed * dt, length)
    step_speed = np.diff(s, prepend=0.0) / dt
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, max(len(positions) - 2, 0))
    if len(positions) == 1:
        frac = np.zeros(len(s))
        j = i
    else:
        frac = np.where(seg[i] > 0, (s - cum[i]) / np.where(seg[i] > 0, seg[i], 1.0), 0.0)
        j = i + 1
    pts = positions - offset * normals
    x = pts[i] + frac[:, None] * (pts[j] - pts[i])
    tangent = positions[j] - positions[i]
    tl = np.linalg.norm(tangent, axis=1, keepdims=True)
    v = np.where(tl > 0, step_speed[:, None] * tangent / np.where(tl > 0, tl, 1.0), 0.0)
    qa, qb = quaternions[i], quaternions[j].copy()
    qb[np.einsum("ij,ij->i", qa, qb) < 0] *= -1
    R = quat_to_matrix(qa + frac[:, None] * (qb - qa))
    return x, v, R, s, i


def execution_motion(plan: A.Plan, *, speed: float, offset: float, clearance: float | None = None,
                     deviation: float = 0.0):
    """The motion model (plan/motion.py) simulate executes: the plan's pen lift (``clearance``
    overrides it; a plan without one gets STANDOFF + the wall's ``deviation``), the drawing
    ``speed`` m/s and γz ``offset`` m."""
    from dataclasses import replace

    from ..plan.motion import Motion

    lift = float(getattr(plan, "pen_lift", 0.0) or 0.0)
    if clearance is not None:
        lift = float(clearance)
    elif lift <= 0:
        lift = STANDOFF + deviation
    return replace(Motion().with_plan(plan), pen_lift=lift, draw_speed=float(speed), offset=float(offset))


class Execution:
    """One plan executed in a :class:`~ssk_cli.sim.world.World`: the simulated clock, the pen's
    contact state and the record of ink and force, with one method per kind of motion.

    pybullet is reached only through the world's methods (``step``, ``pen_force``,
    ``servo_arm``, ...) and the controllers. ``controller`` "impedance" or "position"; ``force``
    N; ``speed`` m/s along the path; ``offset`` m (γz of Eq. 7; the position servo presses only
    force / contact stiffness); ``motion`` the motion model (plan/motion.py, :func:`execution_motion`)
    whose durations every segment takes, its ``pen_lift`` the pen-up clearance; ``gains``
    ImpedanceGains; ``progress`` callable(metres) told each finished run's planned length, or None;
    ``visits`` where the base really stands at each visit and where it believes it stands
    (sim/localize ``Visits``) or None.
    """

    def __init__(self, world, plan: A.Plan, *, controller: str, force: float, speed: float, offset: float,
                 motion, gains, force_feedback: bool = True, progress=None, visits=None):
        from .impedance import CartesianImpedance, JointTorquePD
        from .pieces import Record
        from .world import PEN_CONTACT_STIFFNESS

        self.world, self.plan, self.controller = world, plan, controller
        from dataclasses import replace

        self.force, self.speed, self.standoff, self.progress = force, speed, motion.pen_lift, progress
        self.motion = motion
        # the arm's own joint speed limits (a custom URDF's) at the model's share of them
        self.arm_motion = replace(motion, joint_velocity=tuple(float(v) for v in world.velocity_limit))
        # a stiff servo presses only as deep as the pen's contact spring needs for the force on
        # the *model*: the best a position controller can be tuned to (the impedance offset,
        # centimetres, would drive the pen through the wall)
        self.offset = force / PEN_CONTACT_STIFFNESS if controller == "position" else offset
        self.dt = world.dt
        self.rec = Record()
        self.imp = CartesianImpedance(world, gains)
        self.jpd = JointTorquePD(world)
        self.k_axial = gains.k_axial
        self.feedback = force_feedback and controller == "impedance"
        self.ink_every = max(1, int(round(INK_SPACING / (speed * self.dt))))
        self.ik_every = max(1, int(round(0.005 / self.dt)))   # position baseline: IK every 5 ms
        self.t, self.steps = 0.0, 0
        self.contact_force, self.contact_point = 0.0, None
        self.travelling, self.smear = False, 0
        # where the base really stands at each visit, and the targets as the robot draws them from
        # where it believes it stands (sim/localize); without visits both are the plan's
        self.visits = visits
        # the pen frames the poses are drawn with: the poses' own, tilted where the plan tilts the pen
        # (pose_axis); U is the direction the press and the force tracking push the target, out of
        # the wall: the normal, or −pen axis for a tilted pose (the pen is pushed along itself)
        from ..plan.tilt import plan_frames

        self.frames = plan_frames(plan)
        self.tilted = None if plan.pose_axis is None else np.any(plan.pose_axis != -plan.poses.normal, axis=1)
        self.P, self.N, self.Q = plan.poses.position, plan.poses.normal, self.frames
        self.U = _push_directions(self.N, self.Q, self.tilted)

    def visit(self, j: int) -> np.ndarray:
        """Base visit j's true pose (3,); re-expresses the targets for it (self.P, N, Q)."""
        poses = self.plan.poses
        if self.visits is None or np.array_equal(self.visits.true[j], self.visits.believed[j]):
            # the robot knows where it stands: the plan's targets, bit for bit
            self.P, self.N, self.Q = poses.position, poses.normal, self.frames
            self.U = _push_directions(self.N, self.Q, self.tilted)
            return self.plan.base_pose[j] if self.visits is None else self.visits.true[j]
        from .visits import move_poses

        self.P, self.N, self.Q = move_poses(self.visits.correction(j), poses.position, poses.normal, self.frames)
        self.U = _push_directions(self.N, self.Q, self.tilted)
        return self.visits.true[j]

    # --- one physics step and what the pen touches ---
    def step(self) -> None:
        w = self.world
        w.step()
        self.t += self.dt
        self.steps += 1
        total = self.contact_force = w.pen_force
        self.contact_point = w.pen_point
        if total > self.rec.force_peak:
            self.rec.force_peak = total               # touchdown and pen-up contact count too
        if self.travelling and total > CONTACT_FORCE:
            self.smear += 1                       # the pen touched the wall while moving pen-up

    # --- motions ---
    def joint_move(self, q_from: np.ndarray, q_to: np.ndarray) -> None:
        """Min-jerk joint-space move (7,) → (7,) rad as long as the motion model says (every joint
        at most its share of its speed limit), then settle."""
        from ..plan.motion import joint_move_time

        dt = self.dt
        duration = joint_move_time(q_from, q_to, self.arm_motion)
        n = max(1, int(round(duration / dt)))
        s, ds = _min_jerk(n)
        tau = np.arange(1, n + 1) / n
        dds = 60 * tau - 180 * tau ** 2 + 120 * tau ** 3
        d = q_to - q_from
        self.jpd.start()
        self.travelling = True
        for k in range(n):
            self.jpd.step(q_from + s[k] * d, ds[k] / duration * d, dds[k] / duration ** 2 * d)
            self.step()
        for _ in range(int(round(self.motion.settle_time / dt))):
            self.jpd.step(q_to, np.zeros(len(q_to)), np.zeros(len(q_to)))
            self.step()
        self.travelling = False

    def track(self, x: np.ndarray, v: np.ndarray, R: np.ndarray, *, run: int = -1, s: np.ndarray | None = None,
              posture: np.ndarray | None = None, extra: float = 0.0) -> None:
        """Follow Cartesian targets x (T, 3) m, v (T, 3) m/s, frames R (T, 3, 3); with ``s`` (T,)
        (planned arc length, m) it is pen-down run ``run``: force tracking on and ink recorded;
        ``posture`` (T, 7) rad: the impedance null space's rest posture at each step; ``extra`` (m):
        the force tracking's starting push along the pen axis beyond the targets. Returns the
        push (m) it ended with."""
        pen_down = s is not None
        if self.controller == "impedance":
            self.imp.start()
        q_t = None
        # force tracking (beyond the paper): an integral term moves the target along the pen
        # axis until the measured force equals the target, so the force no longer varies with
        # the wall's deviation from its model as k_z * (gamma_z + deviation) would
        inked_steps = 0
        for k in range(len(x)):
            if self.controller == "impedance":
                if pen_down and self.feedback:
                    extra += self.dt * (self.force - self.contact_force) / (self.k_axial * FORCE_TRACKING_TIME)
                    extra = min(max(extra, -0.9 * self.offset), FORCE_TRACKING_REACH)
                    if posture is not None:
                        self.imp.q_rest = posture[k]
                    self.imp.step(x[k] + extra * R[k][:, 2], R[k], v[k])
                else:
                    self.imp.step(x[k], R[k], v[k])
            elif k % self.ik_every == 0 or q_t is None:
                q_t = _ik_step(self.world, x[k], R[k])
                self.world.servo_arm(q_t)
            self.step()
            if pen_down:
                f, where = self.contact_force, self.contact_point
                inked = f > CONTACT_FORCE
                self.rec.trace.append((self.t, f, float(inked), run, s[k]))
                if inked and where is not None and (inked_steps % self.ink_every == 0):
                    self.rec.ink.append((*where, f, self.t, run))
                inked_steps += 1
        return extra if pen_down and self.feedback else 0.0

    def dwell(self, x: np.ndarray, R: np.ndarray) -> None:
        """Hold the pushed start target x (3,) for the motion model's dwell time (a fixed time, so
        the run takes the time the plan says)."""
        zero = np.zeros(3)
        impedance = self.controller == "impedance"
        if impedance:
            self.imp.start()
        else:
            self.world.servo_arm(_ik_step(self.world, x, R))
        for _ in range(max(1, int(round(self.motion.dwell_time / self.dt)))):
            if impedance:
                self.imp.step(x, R, zero)
            self.step()

    def pen_change(self) -> None:
        """The operator swaps the pen, arm tucked: the clock advances by the motion model's
        ``pen_change_time`` (nothing moves, so no physics is stepped)."""
        self.t += self.motion.pen_change_time

    def drive_base(self, waypoints: np.ndarray) -> None:
        """Position-control the base along waypoints (k, 3), each leg as long as the motion model
        says, arm held tucked."""
        from ..plan.motion import base_leg_times
        from .world import hold_base

        if len(waypoints) < 2:
            return
        dt = self.dt
        self.jpd.start()
        zero = np.zeros(len(self.world.arm_joints))
        for a, b, duration in zip(waypoints[:-1], waypoints[1:], base_leg_times(waypoints, self.motion)):
            d = b - a
            d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
            n = max(1, int(round(duration / dt)))
            s, _ = _min_jerk(n)
            for k in range(n):
                hold_base(self.world, a + s[k] * d)
                self.jpd.step(self.world.tuck, zero, zero)
                self.step()
        for _ in range(int(round(self.motion.base_settle_time / dt))):
            self.jpd.step(self.world.tuck, zero, zero)
            self.step()

    def drive_lift(self, start: float, end: float) -> None:
        """Move the lift from ``start`` to ``end`` m, min-jerk, as long as the motion model says
        (:func:`plan.motion.lift_axis_time`), arm held tucked."""
        from ..plan.motion import lift_axis_time
        from .world import set_lift

        if self.world.extra.get("lift") is None or abs(end - start) < 1e-9:
            return
        move, settle = lift_axis_time(end - start, self.motion)
        n = max(1, int(round(move / self.dt)))
        s, _ = _min_jerk(n)
        zero = np.zeros(len(self.world.arm_joints))
        self.jpd.start()
        for k in range(n):
            set_lift(self.world, start + s[k] * (end - start))
            self.jpd.step(self.world.tuck, zero, zero)
            self.step()
        for _ in range(int(round(settle / self.dt))):
            self.jpd.step(self.world.tuck, zero, zero)
            self.step()

    # --- the plan ---
    def approach(self, r: int, last) -> None:
        """Pen-up from the previous run's retreat point ``last`` (point, quaternion) or None to
        the standoff above run ``r``'s first pose, via its travel point (plan/motion.py)."""
        from ..plan.motion import run_phase_times, run_travel, travel_time

        w = self.world
        i = self.plan.run_points(r)[0]
        P, N, Q = self.P[i], self.N[i], self.Q[i]
        above = P + self.standoff * N
        # pen-up moves between runs happen at the travel point (motion.TRAVEL_HEIGHT off the wall
        # at least), then straight in along the normal: a move close to a curved wall brushes it
        far = above + (run_travel(self.plan, self.motion, r) - self.standoff) * N
        q_far, err = _ik_best(w, far, Q, (w.rest, w.arm_positions()))
        if err > 0.02:
            q_far, err = _ik_best(w, above, Q, (w.rest, w.arm_positions()))
            far = above
        if err > 0.02:
            raise SimulationError(f"cannot place the pen above the start of run {r} (IK error "
                                  f"{err * 1000:.0f} mm); re-plan with 'ssk cover'")
        if far is not above and np.allclose(far, above):
            far = above
        if last is not None and self.controller == "impedance":
            # between runs at one base: a straight Cartesian move at the travel distance (the
            # arm keeps its posture; a joint-space move can swing the pen across a curved wall)
            x, v, R = _travel(last[0], far, last[1], Q, self.dt, travel_time(last[0], far, last[1], Q, self.motion))
            x, v = self._clear_of_wall(x, v)
            self.travelling = True
            self.track(x, v, R)
            self.travelling = False
        else:
            # from the tucked arm: a joint-space move to the farthest point of CLEARANCE_OUT, 1/2,
            # 1/3, 1/6 of it further out that the arm reaches, then straight in (the joint-space
            # sweep passes nearer a wall that bulges toward the robot: straight to the travel
            # point it brushed a wave wall 5 cm in front of its model)
            for out in (CLEARANCE_OUT, CLEARANCE_OUT / 2, CLEARANCE_OUT / 3, CLEARANCE_OUT / 6):
                clear = far + out * N
                q_clear, err_clear = _ik_best(w, clear, Q, (q_far, w.rest))
                if err_clear <= 0.02:
                    break
            if err_clear > 0.02 or self.controller != "impedance":
                self.joint_move(w.arm_positions(), q_far)
            else:
                self.joint_move(w.arm_positions(), q_clear)
                x, v = _segment(clear, far, self.motion.move_in_time, self.dt)
                self.travelling = True
                self.track(x, v, _frames(Q, len(x)))
                self.travelling = False
        if far is not above:
            descend = run_phase_times(self.motion, run_travel(self.plan, self.motion, r))["descend"]
            x, v = _segment(far, above, descend, self.dt)
            self.track(x, v, _frames(Q, len(x)))

    def _clear_of_wall(self, x: np.ndarray, v: np.ndarray):
        """A pen-up travel x (T, 3) m, v (T, 3) m/s bowed out from the modelled wall where its
        chord passes nearer than the pen lift (a straight move between travel points across a
        dome cuts into it: the hemisphere's pen brushed it at 11 N): the same duration, so the
        motion model's time holds."""
        surf = self.plan.poses.surface
        if surf is None or len(x) < 3:
            return x, v
        bow = travel_bow(x, surf.vertices, surf.faces, surf.vertex_normals, self.standoff)
        if bow is None:
            return x, v
        return x + bow[0], v + bow[1] / self.dt

    def draw_run(self, r: int):
        """Approach the wall, press, draw run ``r`` and lift; returns (retreat point, quaternion)."""
        from ..plan.motion import run_phase_times, run_travel

        dt, off, up = self.dt, self.offset, self.standoff
        travel = run_travel(self.plan, self.motion, r)
        phase = run_phase_times(self.motion, travel)
        idx = self.plan.run_points(r)
        P, N, Q, U = self.P[idx], self.N[idx], self.Q[idx], self.U[idx]
        # approach along the normal until the pen touches, then push the target γz beyond the
        # touch point (Eq. 7; along the pen, −U, for a tilted pen) with zero velocity feed-forward:
        # the force ramps up instead of an impact
        c = self.touch_down(P[0], N[0], Q[0], phase)
        pressed = _pressed(P[0], N[0], U[0], c, off)
        x, _ = _segment(P[0] + c * N[0], pressed, phase["press"], dt)
        self.track(x, np.zeros_like(x), _frames(Q[0], len(x)))
        self.dwell(pressed, _frames(Q[0], 1)[0])
        if np.array_equal(U, N):
            x, v, R, s, posture = self.stroke(P, U, Q)
            push = self.track(x, v, R, run=r, s=s, posture=posture, extra=-c)
        else:   # a tilted pen: the path moved along the normal to where the pen tip touches the wall (the
            # wall's offset from its model), the target's lag behind the tip pushed along the pen
            d = c if self.contact_point is None else float((np.asarray(self.contact_point) - P[0]) @ N[0])
            x, v, R, s, posture = self.stroke(P + d * N, U, Q)
            push = self.track(x, v, R, run=r, s=s, posture=posture, extra=-(c - d) / max(float(U[0] @ N[0]), 0.5))
        # lift along the normal from where the stroke's target ended, pushed by the force
        # tracking (starting at the unpushed target made the pen press up to 8 N harder for the
        # first ~50 ms of the lift where the wall lies in front of its model)
        x, v = _segment(x[-1] + push * R[-1][:, 2], P[-1] + up * N[-1], phase["lift"], dt)
        self.track(x, v, _frames(Q[-1], len(x)))
        if phase["retreat"] > 0:
            x, v = _segment(P[-1] + up * N[-1], P[-1] + travel * N[-1], phase["retreat"], dt)
            self.track(x, v, _frames(Q[-1], len(x)))
        # the null-space posture stays where the stroke left it until the pen is off the wall
        # (its jump back to the rest posture at the start of the lift pressed the pen up to 10 N)
        self.imp.q_rest = self.world.rest.copy()
        self.rec.rows.append(int(r))
        if self.progress is not None:
            self.progress(float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum()))
        return P[-1] + travel * N[-1], Q[-1]

    def touch_down(self, P0: np.ndarray, N0: np.ndarray, Q0: np.ndarray, phase: dict) -> float:
        """Bring the pen from the standoff above pose P0 (normal N0, frame Q0) onto the wall in
        the motion model's approach (``phase``: :func:`~ssk_cli.plan.motion.run_phase_times`);
        return c (m): where it touched along N0 from the model (0 for the position baseline,
        which goes to the model). Impedance: a min-jerk move to ``touch_margin`` in front of where
        the wall can first be (the pen lift's allowance for model error), then a creep at
        ``creep_speed`` until the pen touches, so it never meets the wall at speed; slower when
        the arm is heavy along the pen (:func:`creep_speed_bound`: measured 3.1 kg for the built-in
        robot, 4.7 kg for the Panda cell, 1.6 kg for the xArm 6 cell, none of them slowed)."""
        from ..plan.motion import creep_distance
        from .world import PEN_CONTACT_STIFFNESS

        dt, up, m = self.dt, self.standoff, self.motion
        if self.controller != "impedance":
            x, v = _segment(P0 + up * N0, P0, phase["approach"], dt)
            self.track(x, v, _frames(Q0, len(x)))
            return 0.0
        creep = creep_distance(m)
        start = P0 + creep * N0
        x, v = _segment(P0 + up * N0, start, phase["approach"] - phase["creep"], dt)
        self.track(x, v, _frames(Q0, len(x)))
        R0 = _frames(Q0, 1)[0]
        v_creep = -m.creep_speed * N0
        self.imp.start()
        x_k = base = start
        beyond = max(up - STANDOFF, 0.0) + m.touch_margin     # as far behind the model as it can be
        k, k0, n = 0, 0, int(np.ceil((creep + beyond) / (m.creep_speed * dt)))
        while k < n:
            k += 1
            x_k = base + (k - k0) * dt * v_creep
            self.imp.step(x_k, R0, v_creep)
            self.step()
            if self.contact_force > CONTACT_FORCE:
                break
            if k == 1:
                # the creep no faster than the arm's inertia along the pen lets it meet the pen's
                # contact spring under the target force (creep_speed_bound)
                bound = creep_speed_bound(self.force, PEN_CONTACT_STIFFNESS, self.imp.lam_axial)
                if bound < m.creep_speed:
                    left = creep + beyond - dt * m.creep_speed
                    base, k0, v_creep = x_k, k, -bound * N0
                    n = k + int(np.ceil(left / (bound * dt)))
        return float((x_k - P0) @ N0)

    def stroke(self, P: np.ndarray, N: np.ndarray, Q: np.ndarray):
        """Targets of a pen-down run (poses P, push directions N (n, 3) — the normals, or −pen axis
        where tilted —, pen frames Q (n, 4)) from where the pen stands:
        (x_d, v_d, R_d, s, posture (T, 7) or None). The null-space posture follows the IK branch
        of the arm's start posture along the run, and the pen slows where a joint would turn
        faster than JOINT_SPEED_FRACTION of its limit (sim/posture.py)."""
        from .posture import arc_schedule, posture_at, posture_path, speed_profile

        ramp = self.motion.ramp_time          # the speed rises from rest and falls to it (plan.motion.ramp_warp)
        if not (FOLLOW_POSTURE and self.controller == "impedance"):
            length = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
            s_steps = arc_schedule(length, np.array([0.0, length]), np.full(2, self.speed), self.dt, ramp)
            return (*stroke_targets(P, N, Q, self.offset, self.speed, self.dt, s=s_steps)[:4], None)
        w = self.world
        s_path, q_path = posture_path(w, P, Q, w.arm_positions())
        v_path = speed_profile(s_path, q_path, w.velocity_limit, self.speed, JOINT_SPEED_FRACTION)
        s_steps = arc_schedule(float(s_path[-1]), s_path, v_path, self.dt, ramp)
        x, v, R, s, _ = stroke_targets(P, N, Q, self.offset, self.speed, self.dt, s=s_steps)
        return x, v, R, s, posture_at(s_path, q_path, s)

    def run_piece(self, piece):
        """Execute one :class:`~.pieces.Piece` from the state the plan gives it (see
        :mod:`.pieces`); return its Record. A Ctrl-C (or the CLI's SIGTERM) raises
        :class:`~.parallel.Interrupted` holding the record of the runs finished before it."""
        from ..plan.motion import drive_waypoints
        from .parallel import Interrupted, _signum
        from .world import hold_base, reset_state, set_lift

        plan, w = self.plan, self.world
        lifts = plan.base_lift

        def height(j):
            return 0.0 if lifts is None or j is None else float(lifts[j])
        layers = plan.runs_layer()
        first = piece.rows[0]
        layer = None if piece.after is None and piece.drive_from is None else layers[first - 1]
        last = None                                   # (far point, quaternion) after the last lift
        try:
            if piece.drive_from is not None:          # tucked from the end of the previous visit's last run
                here = self.visit(piece.drive_from)
                set_lift(w, height(piece.drive_from), teleport=True)
                reset_state(w, here, w.rest)
                reset_state(w, here, _ik_best(w, *self._retreat_of(first - 1), (w.rest,))[0])
                hold_base(w, here)
                self.joint_move(w.arm_positions(), w.tuck)
                if layers[first] != layer:
                    self.pen_change()
                base = self.visit(piece.base)
                self.drive_base(np.vstack([here, drive_waypoints(plan, piece.drive_from, piece.base)[1:-1], base]))
                self.drive_lift(height(piece.drive_from), height(piece.base))
            else:
                base = self.visit(piece.base)
                set_lift(w, height(piece.base), teleport=True)
                if piece.after is not None:           # the pen backed off the end of run `after`
                    last = self._retreat_of(piece.after)
                    reset_state(w, base, w.rest)
                    reset_state(w, base, _ik_best(w, last[0], last[1], (w.rest,))[0])
                else:
                    reset_state(w, base, w.tuck)
            hold_base(w, base)
            for r in piece.rows:
                if last is not None and layers[r] != layer:
                    self.joint_move(w.arm_positions(), w.tuck)
                    self.pen_change()
                    last = None                       # the next run starts from the tuck
                self.approach(r, last)
                last = self.draw_run(r)
                layer = layers[r]
        except KeyboardInterrupt as exc:
            self._close_record()
            raise Interrupted(self.rec.keep_rows(self.rec.rows), None, _signum(exc)) from None
        self._close_record()
        return self.rec

    def _retreat_of(self, r: int):
        """(travel point (3,), quaternion (4,)) where the pen backs off to after run r, in the
        current visit's targets."""
        from ..plan.motion import run_travel

        end = self.plan.run_points(r)[-1]
        return self.P[end] + run_travel(self.plan, self.motion, r) * self.N[end], self.Q[end]

    def _close_record(self) -> None:
        self.rec.pen_up_contact, self.rec.sim_time, self.rec.steps = self.smear * self.dt, self.t, self.steps


def _push_directions(normals: np.ndarray, frames: np.ndarray, tilted) -> np.ndarray:
    """(N, 3) the unit direction, out of the wall, the press and stroke targets are pushed γz
    against: the normal, or where ``tilted`` (N,) bool the pen frame's −z (the pen's own axis
    reversed: a tilted pen is pushed along itself, so the target's offset lies along the soft
    axis of the impedance and not across the pen). ``normals`` itself when nothing is tilted."""
    if tilted is None or not np.any(tilted):
        return normals
    from ..geometry import quat_to_matrix

    out = np.array(normals, dtype=float, copy=True)
    out[tilted] = -quat_to_matrix(frames[tilted])[:, :, 2]
    return out


def _pressed(P0: np.ndarray, N0: np.ndarray, U0: np.ndarray, c: float, off: float) -> np.ndarray:
    """(3,) the pressed start target: ``off`` m (γz) beyond the touch point ``c`` m along the
    normal N0, pushed against U0 (:func:`_push_directions`)."""
    if np.array_equal(U0, N0):
        return P0 + (c - off) * N0
    return P0 + c * N0 - off * U0


def creep_speed_bound(force: float, stiffness: float, inertia: float) -> float:
    """The fastest touchdown (m/s) whose impact stays under ``force`` N: a mass ``inertia`` kg (the
    arm's operational-space inertia along the pen, 1 / (zᵀ J M⁻¹ Jᵀ z)) meeting the pen's contact
    spring ``stiffness`` N/m at speed v peaks at v·sqrt(k m) above the static force (undamped,
    the Hunt-Crossley damper adds nothing at first touch), so v <= force / sqrt(k m). inf when
    the inertia is unknown (<= 0)."""
    if inertia <= 0:
        return float("inf")
    return float(force / np.sqrt(stiffness * inertia))


def tuck_clearance(plan: A.Plan, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, *,
                   urdf=None, tip: str | None = None) -> tuple[float, int]:
    """(d, j): the least signed distance d (m, + in front of the wall, toward the robot) of the pen
    tip with the arm tucked (the cell's ``tuck``, else its rest posture) at the plan's base visits,
    and the visit j where it is least, on the wall mesh (vertices (V, 3), faces (F, 3), outward
    vertex normals (V, 3)); the lift's height is ignored. A tuck whose pen reaches the wall makes
    every move out of it drag the pen through the wall (simulate warns, sim/run.py)."""
    import igl

    from ..robot import ik

    cell = ik.robot_cell(urdf, tip or ik.TIP)
    q = cell.tuck if cell.tuck is not None else cell.rest
    if q is None:
        q = ik.arm_chain(urdf, None, tip or ik.TIP).home
    best = (float("inf"), -1)
    V, F = np.asarray(vertices, float), np.asarray(faces, np.int64)
    for j, base in enumerate(np.asarray(plan.base_pose, float)):
        x, _ = ik.forward_kinematics(np.asarray(q, float)[None], base, urdf=urdf, tip=tip or ik.TIP)
        _, face, c = igl.point_mesh_squared_distance(np.ascontiguousarray(x), V, F)
        n = np.asarray(normals, float)[F[face]].sum(axis=1)[0]
        d = float((x[0] - c[0]) @ n) / max(float(np.linalg.norm(n)), 1e-12)
        if d < best[0]:
            best = (d, j)
    return best


def _frames(q: np.ndarray, n: int) -> np.ndarray:
    """The rotation matrix of quaternion q (4,) repeated n times: (n, 3, 3) (read-only view)."""
    from ..geometry import quat_to_matrix

    return np.broadcast_to(quat_to_matrix(q), (n, 3, 3))


def _travel(a: np.ndarray, b: np.ndarray, qa: np.ndarray, qb: np.ndarray, dt: float, duration: float):
    """Min-jerk straight move a → b (m) in ``duration`` s with the pen frame turning from qa to
    qb (normalised linear interpolation): positions (n, 3), velocities (n, 3), frames (n, 3, 3)."""
    from ..geometry import quat_to_matrix

    qb = qb if float(np.dot(qa, qb)) >= 0 else -qb
    x, v = _segment(a, b, duration, dt)
    s, _ = _min_jerk(len(x))
    return x, v, quat_to_matrix(qa + s[:, None] * (qb - qa))


def travel_bow(x: np.ndarray, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, clearance: float,
               samples: int = 41):
    """Offsets (T, 3) m bowing the path x (T, 3) out from the wall mesh (vertices, faces, outward
    vertex normals) so that it keeps ``clearance`` m in front of it, and their per-step
    differences (T, 3) m; None when the path keeps that clearance already. The bow is
    h · 16 s² (1 − s)² along the mean outward normal under the path (s ∈ [0, 1] the step's share
    of the path, zero with zero slope at both ends), h the least that clears every sample."""
    import igl

    k = np.unique(np.linspace(0, len(x) - 1, samples).round().astype(int))
    V, F = np.asarray(vertices, float), np.asarray(faces, np.int64)
    _, face, c = igl.point_mesh_squared_distance(np.ascontiguousarray(x[k]), V, F)
    n = np.asarray(normals, float)[F[face]].sum(axis=1)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    height = np.einsum("ij,ij->i", x[k] - c, n)            # signed, + in front of the wall
    s = k / max(len(x) - 1, 1)
    shape = 16 * s ** 2 * (1 - s) ** 2
    inner = shape > 0.05
    deficit = clearance - height
    if not np.any(inner & (deficit > 0)):
        return None
    d = n.mean(axis=0)
    d /= max(np.linalg.norm(d), 1e-12)
    along = np.maximum(np.einsum("ij,j->i", n, d), 0.3)    # the bow's share along each normal
    h = float(np.max(deficit[inner] / (shape[inner] * along[inner])))
    t = np.arange(len(x)) / max(len(x) - 1, 1)
    off = (16 * t ** 2 * (1 - t) ** 2 * h)[:, None] * d
    return off, np.diff(off, axis=0, prepend=off[:1])


def _ik_best(world, x, quat, seeds):
    """IK (7,) and its position error (m) over several seeds: of the converged solutions the one
    farthest from the joint limits (a flipped wrist or shoulder starts a stroke at a limit)."""
    from .world import solve_ik

    best = None
    for seed in seeds:
        q, err, ang = solve_ik(world, x, quat, q_seed=seed)
        converged = err < 1e-3 and ang < 1e-2
        margin = float(np.min(np.minimum(q - world.lower, world.upper - q)))
        score = (0 if converged else 1, -margin if converged else err + 0.01 * ang)
        if best is None or score < best[2]:
            best = (q, err, score)
    return best[0], best[1]


def _ik_step(world, x, R):
    """IK target (7,) for the pen tip at x with frame R, seeded from the current state (pybullet's
    solver refines the motion; reachability was decided by robot/ik before the run)."""
    from ..geometry import matrix_to_quat
    from .world import solve_ik

    q, _, _ = solve_ik(world, x, matrix_to_quat(R), q_seed=world.arm_positions(), iterations=50)
    return q
