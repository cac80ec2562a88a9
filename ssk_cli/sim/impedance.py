"""Torque controllers of the arm: Cartesian impedance (drawing) and joint-space computed torque
(moves with the pen up).

Cartesian impedance, in the pen frame of the target (z = pen axis, into the wall):

    F = K (x_d − x) + D (ẋ_d − ẋ),   τ = Jᵀ F + N (K_n (q_rest − q) − D_n q̇) + g(q) + c(q, q̇)

with K = diag(k_t, k_t, k_z) compliant along the pen axis and stiff across it, rotational
stiffness keeping the pen perpendicular (only a loose spring about the round pen's own axis),
a joint-limit spring added to the posture term, D per mode from the operational-space inertia
Λ = (J M⁻¹ Jᵀ)⁻¹ (critical damping of each axis), and N = I − Jᵀ Λ J M⁻¹ the dynamically
consistent null-space projector. The target is pushed γz beyond the modelled surface
(paper Eq. 7), so the pen presses with f_z = k_z γz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np



#: control steps between refreshes of J, M and the bias torques (8 ms at 1 kHz: the arm moves
#: a few milliradians in that time; the refresh is most of the loop's cost. Measured against 4:
#: the same force std and maximum on the wave-wall grid, 13 % less CPU per simulated second)
MODEL_EVERY = 8


@dataclass(frozen=True)
class ImpedanceGains:
    """Stiffness in N/m (translation, pen frame), N m/rad (rotation); damping ratio ζ."""

    k_lateral: float = 6000.0
    k_axial: float = 31.25                  # = force / offset; 2.5 N at 8 cm
    k_rotation: float = 30.0
    k_roll: float = 3.0                     # N m/rad about the pen axis: loose (the pen is round), keeps the roll from drifting
    damping_ratio: float = 2.5
    d_axial: float = 0.0                    # N s/m, least damping along the pen axis (contact mode)
    k_null: float = 20.0                    # N m/rad, posture
    d_null: float = 4.0                     # N m s/rad
    limit_margin: float = 0.15              # rad: joints closer to a limit are pushed back
    k_limit: float = 40.0                   # N m/rad, that push


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) (world frame, rad) turning R toward R_d (first order in the angle):
    ½ Σ_i r_i × r_d,i, i.e. the axial vector of the skew part of R_d Rᵀ."""
    E = R_d @ R.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class _Model:
    """Arm state and model terms from pybullet, refreshed every ``model_every`` steps.

    The 1 kHz loop's cost is mostly Python around pybullet's calls: state and model terms are
    read with as few calls and conversions as possible (index arrays made once; the Jacobian
    and the tip's pose only for controllers that use them, ``task``)."""

    def __init__(self, world, model_every: int, task: bool = True):
        self.w = world
        self.model_every = max(1, int(model_every))
        self.n = len(world.movable)
        self.zeros = [0.0] * self.n
        self.arm = np.asarray(world.arm_dofs)
        self.arm_block = np.ix_(self.arm, self.arm)
        self.task = task
        self.count = 0
        self.J = self.M = self.h = None

    def state(self):
        """(q (7,), q̇ (7,), tip position (3,) or None, tip frame (3, 3) or None, refreshed?)"""
        import pybullet as p

        w = self.w
        js = p.getJointStates(w.body, w.movable, physicsClientId=w.client)
        both = np.array([s[:2] for s in js])
        refresh = self.count % self.model_every == 0 or self.M is None
        self.count += 1
        if refresh:
            # python lists only: numpy arrays here crash pybullet
            q_l, qd_l = both[:, 0].tolist(), both[:, 1].tolist()
            if self.task:
                jt, jr = p.calculateJacobian(w.body, w.tip, [0.0, 0.0, 0.0], q_l, self.zeros, self.zeros,
                                             physicsClientId=w.client)
                self.J = np.array(jt + jr)[:, self.arm]
            self.M = np.array(p.calculateMassMatrix(w.body, q_l, physicsClientId=w.client))[self.arm_block]
            self.h = np.array(p.calculateInverseDynamics(w.body, q_l, qd_l, self.zeros,
                                                         physicsClientId=w.client))[self.arm]
        arm = both[self.arm]
        if not self.task:
            return arm[:, 0], arm[:, 1], None, None, refresh
        ls = p.getLinkState(w.body, w.tip, computeForwardKinematics=1, physicsClientId=w.client)
        R = np.array(p.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
        return arm[:, 0], arm[:, 1], np.array(ls[4]), R, refresh


class CartesianImpedance:
    """Cartesian impedance control of the pen tip (see the module docstring).

    ``step(x_d, R_d, v_d)`` reads the state, applies the torques (N m, clipped to the joint
    torque limits) and returns (x, R, q̇): tip position (3,) m, frame (3, 3), joint speeds (7,).
    """

    def __init__(self, world, gains: ImpedanceGains = ImpedanceGains(), *, model_every: int = MODEL_EVERY):
        self.w = world
        self.g = gains
        self.model = _Model(world, model_every)
        self.k = np.array([gains.k_lateral, gains.k_lateral, gains.k_axial])
        # the pen is round: only a loose spring about its own axis (k_roll), so the last wrist
        # joint is not forced toward its limits by the planned frame's arbitrary roll
        self.k_rot = np.array([gains.k_rotation, gains.k_rotation, gains.k_roll])
        self.k_rot_damp = np.array([gains.k_rotation, gains.k_rotation, max(gains.k_roll, 1.0)])
        self.eye = np.eye(len(world.arm_joints))
        self._reg = 1e-6 * np.eye(6)
        self.limit = world.torque_limit
        self.vmax = 0.9 * world.velocity_limit
        self.q_rest = world.rest.copy()
        self.lo_soft = world.lower + gains.limit_margin
        self.hi_soft = world.upper - gains.limit_margin
        self.dt = world.dt
        self._D = None
        self.lam_axial = 0.0
        self.torque = np.zeros(len(world.arm_joints))

    def start(self):
        """Release the arm's velocity motors (torque control needs them off)."""
        import pybullet as p

        w = self.w
        p.setJointMotorControlArray(w.body, w.arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * len(w.arm_joints),
                                    physicsClientId=w.client)
        self.model.count = 0

    def _refresh_model(self, J: np.ndarray, M: np.ndarray, R_d: np.ndarray) -> None:
        """Null-space projector, per-axis damping and speed brake from J (6, 7) and M (7, 7)."""
        # M⁻¹ = L⁻ᵀ L⁻¹ (Cholesky): A = J M⁻¹ Jᵀ = B Bᵀ with B = J L⁻ᵀ
        Li = np.linalg.inv(np.linalg.cholesky(M))
        B = J @ Li.T
        A = B @ B.T
        self.null = self.eye - J.T @ (np.linalg.inv(A + self._reg) @ (B @ Li))
        # critical damping per axis of the target frame, d_i = 2 ζ sqrt(λ_i k_i), with λ_i the
        # inertia felt along that axis alone (1 / (Rᵀ A R)_ii), capped at λ_i / dt so that the
        # explicit step stays stable for the light wrist joints
        lam_t = 1.0 / (R_d * (A[:3, :3] @ R_d)).sum(axis=0)
        lam_r = 1.0 / (R_d * (A[3:, 3:] @ R_d)).sum(axis=0)
        zeta = self.g.damping_ratio
        d_t = 2 * zeta * np.sqrt(lam_t * self.k)
        d_t[2] = max(d_t[2], self.g.d_axial)
        d_t = np.minimum(d_t, 0.5 * lam_t / self.dt)
        d_r = np.minimum(2 * zeta * np.sqrt(lam_r * self.k_rot_damp), 0.5 * lam_r / self.dt)
        self._D = (d_t, d_r)
        self.lam_axial = float(lam_t[2])             # kg, the inertia felt along the pen (touchdown speed)
        # the wrench's gains per axis of the target frame, for the errors (position, orientation,
        # velocity, angular velocity) as the columns of step's error matrix
        self._C = np.column_stack([self.k, self.k_rot, d_t, -d_r])
        self._JT = np.ascontiguousarray(J.T)
        self._brake = 50.0 * np.diag(M)

    def step(self, x_d: np.ndarray, R_d: np.ndarray, v_d: np.ndarray):
        import pybullet as p

        m = self.model
        q, qd, x, R, refresh = m.state()
        J = m.J
        if refresh or self._D is None:
            self._refresh_model(J, m.M, R_d)
        twist = J @ qd
        # the wrench in the target frame (position, orientation, velocity and angular velocity
        # errors there), back in the world frame: force (3) and moment (3); the orientation
        # error is the axial vector of the skew part of R_d Rᵀ (orientation_error)
        E = R_d @ R.T
        e_o = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
        local = self._C * (R_d.T @ np.array([x_d - x, e_o, v_d - twist[:3], twist[3:]]).T)      # (3, 4)
        wrench = (R_d @ (local[:, :2] + local[:, 2:])).T.ravel()
        # posture and joint-limit avoidance (a spring out of the last limit_margin before each
        # limit), both in the null space of the task
        g = self.g
        posture = g.k_null * (self.q_rest - q) - g.d_null * qd \
            + g.k_limit * (np.minimum(np.maximum(q, self.lo_soft), self.hi_soft) - q)
        # joint speed limit: brake joints beyond 90 % of their limit
        over = qd - np.minimum(np.maximum(qd, -self.vmax), self.vmax)
        tau = self._JT @ wrench + self.null @ posture + m.h - self._brake * over
        tau = np.minimum(np.maximum(tau, -self.limit), self.limit)
        self.torque = tau
        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.TORQUE_CONTROL, forces=tau.tolist(),
                                    physicsClientId=self.w.client)
        return x, R, qd


class JointTorquePD:
    """Computed-torque joint tracking τ = M (q̈_d + K_p e + K_d ė) + g + c, for pen-up moves."""

    def __init__(self, world, *, omega: float = 20.0, model_every: int = 2):
        self.w = world
        self.model = _Model(world, model_every, task=False)
        self.kp = omega * omega
        self.kd = 2.0 * omega
        self.limit = world.torque_limit

    def start(self):
        import pybullet as p

        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * len(self.w.arm_joints),
                                    physicsClientId=self.w.client)
        self.model.count = 0

    def step(self, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray):
        import pybullet as p

        q, qd, _, _, _ = self.model.state()
        tau = self.model.M @ (qdd_d + self.kp * (q_d - q) + self.kd * (qd_d - qd)) + self.model.h
        tau = np.minimum(np.maximum(tau, -self.limit), self.limit)
        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.TORQUE_CONTROL, forces=tau.tolist(),
                                    physicsClientId=self.w.client)
        return q, qd
