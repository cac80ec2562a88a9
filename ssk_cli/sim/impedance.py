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

from ..geometry import quat_to_matrix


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
    """Arm state and model terms from pybullet, refreshed every ``model_every`` steps."""

    def __init__(self, world, model_every: int):
        self.w = world
        self.model_every = max(1, int(model_every))
        self.n = len(world.movable)
        self.zeros = [0.0] * self.n
        self.arm = world.arm_dofs
        self.count = 0
        self.J = self.M = self.h = None

    def state(self):
        import pybullet as p

        w = self.w
        js = p.getJointStates(w.body, w.movable, physicsClientId=w.client)
        q = [s[0] for s in js]
        qd = [s[1] for s in js]
        ls = p.getLinkState(w.body, w.tip, computeForwardKinematics=1, physicsClientId=w.client)
        refresh = self.count % self.model_every == 0 or self.J is None
        self.count += 1
        if refresh:
            # python lists only: numpy arrays here crash pybullet
            jt, jr = p.calculateJacobian(w.body, w.tip, [0.0, 0.0, 0.0], q, self.zeros, self.zeros,
                                         physicsClientId=w.client)
            self.J = np.vstack([np.asarray(jt)[:, self.arm], np.asarray(jr)[:, self.arm]])
            self.M = np.asarray(p.calculateMassMatrix(w.body, q, physicsClientId=w.client))[np.ix_(self.arm, self.arm)]
            self.h = np.asarray(p.calculateInverseDynamics(w.body, q, qd, self.zeros,
                                                           physicsClientId=w.client))[self.arm]
        qa = np.asarray(q)[self.arm]
        qda = np.asarray(qd)[self.arm]
        return qa, qda, np.asarray(ls[4]), ls[5], refresh


class CartesianImpedance:
    """Cartesian impedance control of the pen tip (see the module docstring).

    ``step(x_d, R_d, v_d)`` reads the state, applies the torques (N m, clipped to the joint
    torque limits) and returns (x, R, q̇): tip position (3,) m, frame (3, 3), joint speeds (7,).
    """

    def __init__(self, world, gains: ImpedanceGains = ImpedanceGains(), *, model_every: int = 2):
        self.w = world
        self.g = gains
        self.model = _Model(world, model_every)
        self.k = np.array([gains.k_lateral, gains.k_lateral, gains.k_axial])
        # the pen is round: only a loose spring about its own axis (k_roll), so the last wrist
        # joint is not forced toward its limits by the planned frame's arbitrary roll
        self.k_rot = np.array([gains.k_rotation, gains.k_rotation, gains.k_roll])
        self.k_rot_damp = np.array([gains.k_rotation, gains.k_rotation, max(gains.k_roll, 1.0)])
        self.eye = np.eye(7)
        self.limit = world.torque_limit
        self.vmax = 0.9 * world.velocity_limit
        self.q_rest = world.rest.copy()
        self.lo_soft = world.lower + gains.limit_margin
        self.hi_soft = world.upper - gains.limit_margin
        self.dt = world.dt
        self._D = None
        self.torque = np.zeros(7)

    def start(self):
        """Release the arm's velocity motors (torque control needs them off)."""
        import pybullet as p

        w = self.w
        p.setJointMotorControlArray(w.body, w.arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * 7,
                                    physicsClientId=w.client)
        self.model.count = 0

    def step(self, x_d: np.ndarray, R_d: np.ndarray, v_d: np.ndarray):
        import pybullet as p

        q, qd, x, quat, refresh = self.model.state()
        m = self.model
        J, M = m.J, m.M
        if refresh or self._D is None:
            Minv = np.linalg.inv(M)
            A = J @ Minv @ J.T
            Lam = np.linalg.inv(A + 1e-6 * np.eye(6))
            self.null = self.eye - J.T @ (Lam @ J @ Minv)
            # critical damping per axis of the target frame, d_i = 2 ζ sqrt(λ_i k_i), with λ_i the
            # inertia felt along that axis alone (1 / (Rᵀ A R)_ii), capped at λ_i / dt so that the
            # explicit step stays stable for the light wrist joints
            lam_t = 1.0 / np.einsum("ji,jk,ki->i", R_d, A[:3, :3], R_d)
            lam_r = 1.0 / np.einsum("ji,jk,ki->i", R_d, A[3:, 3:], R_d)
            zeta = self.g.damping_ratio
            d_t = 2 * zeta * np.sqrt(lam_t * self.k)
            d_t[2] = max(d_t[2], self.g.d_axial)
            d_t = np.minimum(d_t, lam_t / self.dt)
            d_r = np.minimum(2 * zeta * np.sqrt(lam_r * self.k_rot_damp), lam_r / self.dt)
            self._D = (d_t, d_r)
            self._brake = 50.0 * np.diag(M)
        d_t, d_r = self._D
        R = quat_to_matrix(quat, normalize=False)
        twist = J @ qd
        # position and velocity errors expressed in the target frame
        e_p = R_d.T @ (x_d - x)
        e_v = R_d.T @ (v_d - twist[:3])
        force = R_d @ (self.k * e_p + d_t * e_v)
        e_o = orientation_error(R, R_d)
        moment = R_d @ (self.k_rot * (R_d.T @ e_o) - d_r * (R_d.T @ twist[3:]))
        tau = J[:3].T @ force + J[3:].T @ moment
        # posture and joint-limit avoidance (a spring out of the last limit_margin before each
        # limit), both in the null space of the task
        posture = self.g.k_null * (self.q_rest - q) - self.g.d_null * qd
        posture += self.g.k_limit * (np.maximum(self.lo_soft - q, 0.0) - np.maximum(q - self.hi_soft, 0.0))
        tau += self.null @ posture
        tau += m.h
        # joint speed limit: brake joints beyond 90 % of their limit
        over = qd - np.clip(qd, -self.vmax, self.vmax)
        tau -= self._brake * over
        np.clip(tau, -self.limit, self.limit, out=tau)
        self.torque = tau
        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.TORQUE_CONTROL, forces=tau.tolist(),
                                    physicsClientId=self.w.client)
        return x, R, qd


class JointTorquePD:
    """Computed-torque joint tracking τ = M (q̈_d + K_p e + K_d ė) + g + c, for pen-up moves."""

    def __init__(self, world, *, omega: float = 20.0, model_every: int = 2):
        self.w = world
        self.model = _Model(world, model_every)
        self.kp = omega * omega
        self.kd = 2.0 * omega
        self.limit = world.torque_limit

    def start(self):
        import pybullet as p

        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * 7,
                                    physicsClientId=self.w.client)
        self.model.count = 0

    def step(self, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray):
        import pybullet as p

        q, qd, x, quat, _ = self.model.state()
        tau = self.model.M @ (qdd_d + self.kp * (q_d - q) + self.kd * (qd_d - qd)) + self.model.h
        np.clip(tau, -self.limit, self.limit, out=tau)
        p.setJointMotorControlArray(self.w.body, self.w.arm_joints, p.TORQUE_CONTROL, forces=tau.tolist(),
                                    physicsClientId=self.w.client)
        return q, qd, x
