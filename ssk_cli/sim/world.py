"""The pybullet world of a simulated drawing: the mobile robot and the wall as a static mesh.

The robot is a cell (:mod:`ssk_cli.robot.cell`: its URDF, tip, limits, speeds and postures),
loaded by :func:`ssk_cli.robot.model.load_robot`, the one pybullet robot loader: base joints
``base_x``, ``base_y``, ``base_yaw``, the arm joints of the chain to the tip (6, 7 or any count),
limits from the URDF.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError
from ..robot import model as M
from ..robot.bullet import import_pybullet  # noqa: F401  (sim's pybullet, banner silenced)
from ..robot.model import BASE_JOINTS, TIP_LINK  # noqa: F401  (the world's joint names)

#: the pen tip's contact spring and damper (N/m, N s/m): one spring for the pen (World.press_pen);
#: pybullet's rigid contact gives force spikes > 100 N. 2 kN/m (a felt tip in a sprung holder,
#: 1.25 mm at 2.5 N): the arm's ~7 kg along the pen meets the wall at the 2 cm/s creep with
#: v·sqrt(k m) ≈ 2.4 N, no overshoot of the 2.5 N target (10 kN/m: 5.3 N at touchdown, measured)
PEN_CONTACT_STIFFNESS = 2.0e3
PEN_CONTACT_DAMPING = 150.0
#: depth (m) from which the contact damping is whole; it grows from 0 at first touch (Hunt-Crossley),
#: so a touchdown meets no damper step (c times the creep speed: 4 N at 2 cm/s): the nominal pen's depth
PEN_DAMPING_DEPTH = 1.25e-3
PEN_FRICTION = 0.15                      # felt tip on paint, Coulomb coefficient
PEN_STICK_SPEED = 1e-3                   # m/s: below it the friction is viscous (regularised Coulomb)



@dataclass
class World:
    """A connected pybullet client holding the robot and the wall.

    ``movable`` are the indices of every non-fixed joint (the order pybullet's dynamics
    functions use); ``arm_dofs``/``base_dofs`` index into that order.
    """

    client: int
    body: int
    wall: int
    tip: int
    base_joints: list
    arm_joints: list
    movable: list
    arm_dofs: np.ndarray
    base_dofs: np.ndarray
    lower: np.ndarray                       # (n,) rad
    upper: np.ndarray                       # (n,) rad
    velocity_limit: np.ndarray              # (n,) rad/s
    torque_limit: np.ndarray                # (n,) N m
    rest: np.ndarray                        # (n,) rad, the cell's drawing posture
    dt: float
    tuck: np.ndarray = None                 # (n,) rad, the cell's posture for base moves
    pen_length: float = 0.0
    urdf: str = ""
    extra: dict = field(default_factory=dict)
    pen_force: float = 0.0                  # N, the pen's contact force in the last step
    pen_point: tuple | None = None          # where the pen touched the wall in it (3,), or None

    def close(self) -> None:
        import pybullet as p

        if p.isConnected(self.client):
            p.disconnect(self.client)

    # the simulation's calls into pybullet, one method each
    def step(self) -> None:
        """Advance the physics by one step of ``dt`` seconds, the pen pressed on the wall by its
        one spring (:meth:`press_pen`)."""
        import pybullet as p

        self.press_pen()
        p.stepSimulation(physicsClientId=self.client)

    def press_pen(self) -> None:
        """The pen tip's contact with the wall as one spring-damper, applied for the next step:
        normal force f = max(k d + c min(d / d₀, 1) ḋ, 0) at the deepest point of the wall under
        the tip (depth d m, k = PEN_CONTACT_STIFFNESS, c = PEN_CONTACT_DAMPING, d₀ =
        PEN_DAMPING_DEPTH: a Hunt-Crossley damper, nothing at first touch) and regularised Coulomb
        friction −μ f v_t / max(|v_t|, PEN_STICK_SPEED). Sets ``pen_force`` (N) and
        ``pen_point`` (the wall point (3,) or None).

        pybullet's own contact (disabled between the tip and the wall) adds a spring per mesh
        triangle the tip touches, and reports one or two at an edge as its contact manifold
        decides: the force jumped by 2-3x for a step whenever a triangle came or went (50 times
        a second on the hemisphere, most of a run's force spread and its spikes)."""
        import pybullet as p

        c = self.client
        near = p.getClosestPoints(self.body, self.wall, 0.0, self.tip, -1, physicsClientId=c)
        deepest = min(near, key=lambda cp: cp[8]) if near else None
        if deepest is None or deepest[8] >= 0.0:
            self.pen_force, self.pen_point = 0.0, None
            return
        n = deepest[7]                                    # on the wall, toward the tip
        v = p.getLinkState(self.body, self.tip, computeLinkVelocity=1, physicsClientId=c)[6]
        vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2]
        depth = -deepest[8]
        f = PEN_CONTACT_STIFFNESS * depth - PEN_CONTACT_DAMPING * min(depth / PEN_DAMPING_DEPTH, 1.0) * vn
        if f <= 0.0:
            self.pen_force, self.pen_point = 0.0, deepest[6]
            return
        vt = [v[i] - vn * n[i] for i in range(3)]
        slip = max((vt[0] ** 2 + vt[1] ** 2 + vt[2] ** 2) ** 0.5, PEN_STICK_SPEED)
        mu = PEN_FRICTION * f / slip
        force = [f * n[i] - mu * vt[i] for i in range(3)]
        p.applyExternalForce(self.body, self.tip, force, deepest[5], p.WORLD_FRAME, physicsClientId=c)
        self.pen_force, self.pen_point = f, deepest[6]

    def arm_positions(self) -> np.ndarray:
        """The arm's joint angles (7,) rad."""
        import pybullet as p

        return np.array([st[0] for st in p.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)])

    def servo_arm(self, q: np.ndarray) -> None:
        """Position-control the arm joints toward ``q`` (7,) rad within the torque limits."""
        import pybullet as p

        p.setJointMotorControlArray(self.body, self.arm_joints, p.POSITION_CONTROL, targetPositions=list(q.tolist()),
                                    forces=self.torque_limit.tolist(), physicsClientId=self.client)


def create_world(wall_vertices: np.ndarray, wall_faces: np.ndarray, wall_normals: np.ndarray, *,
                 rate: float = 1000.0, gui: bool = False, urdf: str | None = None, tip: str | None = None) -> World:
    """Connect pybullet and load the robot and the wall.

    wall_vertices : (V, 3) float, metres; wall_faces : (F, 3) int; wall_normals : (V, 3) unit,
    toward the robot. ``rate`` is the physics and control rate in Hz.
    """
    p = import_pybullet()

    mode = p.DIRECT
    if gui:
        import os

        mode = p.GUI if os.environ.get("DISPLAY") else p.DIRECT
    client = p.connect(mode)
    if client < 0:
        raise SimulationError("cannot start pybullet; check the pybullet installation")
    try:
        p.resetSimulation(physicsClientId=client)
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        dt = 1.0 / float(rate)
        p.setPhysicsEngineParameter(fixedTimeStep=dt, numSolverIterations=50, numSubSteps=0,
                                    physicsClientId=client)
        handle = M.load_robot(client, urdf=urdf, tip=tip, flags=p.URDF_USE_INERTIA_FROM_FILE)
        body, tip, urdf = handle.body, handle.tip_link, str(handle.urdf)
        if len(handle.base_joints) != len(BASE_JOINTS):
            raise SimulationError(f"the robot {urdf} lacks the holonomic base joints {', '.join(BASE_JOINTS)}; "
                                  "simulate needs a mobile base (a cell's [compose] table makes one)")
        base_joints = list(handle.base_joints)
        arm_joints = list(handle.arm_joints)
        lift = [handle.lift_joint] if handle.lift_joint >= 0 else []      # robot.lift, held by set_lift
        # every non-fixed joint (pybullet's dynamics calls want them all; off-chain ones such as
        # gripper fingers keep their default motors)
        movable = [j for j in range(p.getNumJoints(body, physicsClientId=client))
                   if p.getJointInfo(body, j, physicsClientId=client)[2] != p.JOINT_FIXED]
        # release the default velocity motors of the arm: torque control needs them off
        p.setJointMotorControlArray(body, arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * len(arm_joints),
                                    physicsClientId=client)
        for j in movable:
            p.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                             physicsClientId=client)
        pen_length = float(np.linalg.norm(p.getJointInfo(body, tip, physicsClientId=client)[14]))

        from ..geometry import orient_faces

        faces = orient_faces(np.asarray(wall_vertices, float), np.asarray(wall_faces, int),
                             np.asarray(wall_normals, float))
        shape = p.createCollisionShape(p.GEOM_MESH, vertices=np.asarray(wall_vertices, float).tolist(),
                                       indices=faces.ravel().astype(int).tolist(),
                                       flags=p.GEOM_FORCE_CONCAVE_TRIMESH | p.GEOM_CONCAVE_INTERNAL_EDGE,
                                       physicsClientId=client)
        visual = -1
        if mode == p.GUI:
            visual = p.createVisualShape(p.GEOM_MESH, vertices=np.asarray(wall_vertices, float).tolist(),
                                         indices=faces.ravel().astype(int).tolist(), physicsClientId=client)
        wall = p.createMultiBody(0, shape, visual, physicsClientId=client)
        p.changeDynamics(wall, -1, lateralFriction=PEN_FRICTION, physicsClientId=client)
        # the pen tip meets the wall through its own spring (World.press_pen), not pybullet's contact
        p.setCollisionFilterPair(body, wall, tip, -1, 0, physicsClientId=client)
        # the wall may only touch the pen: other robot links pass through (a collision there is a
        # planning error, reported by the run as contact outside the pen tip)
        for j in [-1] + list(range(p.getNumJoints(body, physicsClientId=client))):
            if j != tip:
                p.setCollisionFilterPair(body, wall, j, -1, 0, physicsClientId=client)
        index = {j: k for k, j in enumerate(movable)}
        extra = {"lift": handle.lift_joint} if lift else {}
        return World(client=client, body=body, wall=wall, tip=tip, base_joints=base_joints,
                     arm_joints=arm_joints, movable=movable,
                     arm_dofs=np.array([index[j] for j in arm_joints]),
                     base_dofs=np.array([index[j] for j in base_joints]),
                     lower=handle.lower.copy(), upper=handle.upper.copy(),
                     velocity_limit=handle.velocity_limits.copy(), torque_limit=handle.torque_limits.copy(),
                     rest=handle.rest.copy(), tuck=handle.tuck.copy(), dt=dt, pen_length=pen_length, urdf=urdf, extra=extra)
    except BaseException:
        p.disconnect(client)
        raise


def reset_state(world: World, base_pose, arm_q) -> None:
    """Teleport the base to (x, y, yaw) and the arm to ``arm_q`` (n,), velocities zero."""
    import pybullet as p

    for j, v in zip(world.base_joints, base_pose):
        p.resetJointState(world.body, j, float(v), 0.0, physicsClientId=world.client)
    for j, v in zip(world.arm_joints, arm_q):
        p.resetJointState(world.body, j, float(v), 0.0, physicsClientId=world.client)


def set_lift(world: World, height: float, teleport: bool = False) -> None:
    """Position-control (or with ``teleport`` reset) the lift under the arm at ``height`` m above
    the stock mount; nothing when the robot has no lift (robot.lift)."""
    import pybullet as p

    lift = world.extra.get("lift")
    if lift is None:
        return
    if teleport:
        p.resetJointState(world.body, lift, float(height), 0.0, physicsClientId=world.client)
    p.setJointMotorControl2(world.body, lift, p.POSITION_CONTROL, targetPosition=float(height), force=1.0e5,
                            positionGain=0.3, velocityGain=1.0, physicsClientId=world.client)


def hold_base(world: World, base_pose) -> None:
    """Position-control the base joints at (x, y, yaw)."""
    import pybullet as p

    p.setJointMotorControlArray(world.body, world.base_joints, p.POSITION_CONTROL,
                                targetPositions=[float(v) for v in base_pose], forces=[5.0e4] * 3,
                                positionGains=[0.3] * 3, velocityGains=[1.0] * 3,
                                physicsClientId=world.client)


def pen_contact_force(world: World) -> float:
    """The pen's contact force (N) in the last step (:meth:`World.press_pen`)."""
    return float(world.pen_force)


def solve_ik(world: World, position, quaternion, q_seed=None, iterations: int = 100) -> tuple[np.ndarray, float, float]:
    """Arm joints (n,) placing the pen tip at ``position`` (m) with its axis along the z axis of
    ``quaternion`` (x, y, z, w; the roll about the pen is free) from the current base pose (the
    base stays put), by damped least squares on the arm's Jacobian within the joint limits. Returns (q, position error m, pen-axis error rad); the
    arm's state is restored afterwards."""
    import pybullet as p

    from ..geometry import quat_to_matrix
    from .impedance import orientation_error

    c, b = world.client, world.body
    saved = [s[:2] for s in p.getJointStates(b, world.arm_joints, physicsClientId=c)]
    q = (world.rest if q_seed is None else np.asarray(q_seed, float)).copy()
    R_d = quat_to_matrix(np.asarray(quaternion, float))
    x_d = np.asarray(position, float)
    zeros = [0.0] * len(world.movable)
    full = np.array([s[0] for s in p.getJointStates(b, world.movable, physicsClientId=c)])
    err = angle = np.inf
    lam2 = 1e-4
    for _ in range(iterations):
        for j, v in zip(world.arm_joints, q):
            p.resetJointState(b, j, float(v), physicsClientId=c)
        ls = p.getLinkState(b, world.tip, computeForwardKinematics=1, physicsClientId=c)
        R = quat_to_matrix(ls[5], normalize=False)
        # the pen is round: its roll about its own axis is left free (a 5-D task)
        z_d = R_d[:, 2]
        e_o = orientation_error(R, R_d)
        e = np.concatenate([x_d - np.asarray(ls[4]), 0.3 * (e_o - (e_o @ z_d) * z_d)])
        err = float(np.linalg.norm(e[:3]))
        angle = float(np.arccos(np.clip(R[:, 2] @ R_d[:, 2], -1.0, 1.0)))
        if err < 1e-4 and angle < 1e-3:
            break
        full[world.arm_dofs] = q
        jt, jr = p.calculateJacobian(b, world.tip, [0.0, 0.0, 0.0], full.tolist(), zeros, zeros,
                                     physicsClientId=c)
        J_r = np.asarray(jr)[:, world.arm_dofs]
        J = np.vstack([np.asarray(jt)[:, world.arm_dofs], 0.3 * (J_r - np.outer(z_d, z_d @ J_r))])
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
        dq += 0.05 * (np.eye(len(q)) - np.linalg.pinv(J) @ J) @ (world.rest - q)
        step = np.max(np.abs(dq))
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, world.lower, world.upper)
    for j, (v, w) in zip(world.arm_joints, saved):
        p.resetJointState(b, j, float(v), float(w), physicsClientId=c)
    return q, err, angle
