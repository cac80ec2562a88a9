"""The pybullet world of a simulated drawing: the mobile robot and the wall as a static mesh.

The robot comes from :mod:`ssk_cli.robot.model` (its URDF, limits and rest posture, loaded by
:func:`ssk_cli.robot.model.load_robot`, the one pybullet robot loader); joints are looked up by name (``base_x``, ``base_y``, ``base_yaw``, ``iiwa_joint_1..7``, link
``pen_tip``), so any URDF that keeps those names works.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError
from ..robot import model as M
from ..robot.bullet import import_pybullet  # noqa: F401  (sim's pybullet, banner silenced)
from ..robot.model import ARM_JOINTS, BASE_JOINTS, TIP_LINK  # noqa: F401  (the world's joint names)

#: softened pen-tip contact (N/m, N s/m): rigid default contact gives force spikes > 100 N
PEN_CONTACT_STIFFNESS = 1.0e4
PEN_CONTACT_DAMPING = 200.0
PEN_FRICTION = 0.15                      # felt tip on paint, Coulomb coefficient

TUCK = M.TUCK_POSTURE                    # arm folded for base moves (robot/model)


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
    lower: np.ndarray                       # (7,) rad
    upper: np.ndarray                       # (7,) rad
    velocity_limit: np.ndarray              # (7,) rad/s
    torque_limit: np.ndarray                # (7,) N m
    rest: np.ndarray                        # (7,) rad, tucked posture
    dt: float
    pen_length: float = 0.0
    urdf: str = ""
    extra: dict = field(default_factory=dict)

    def close(self) -> None:
        import pybullet as p

        if p.isConnected(self.client):
            p.disconnect(self.client)

    # the simulation's calls into pybullet, one method each
    def step(self) -> None:
        """Advance the physics by one step of ``dt`` seconds."""
        import pybullet as p

        p.stepSimulation(physicsClientId=self.client)

    def tip_contacts(self, gap: float) -> tuple[float, int, tuple | None]:
        """The pen tip's live contacts with the wall (distance <= ``gap`` m, force > 0):
        (total normal force N, how many, the strongest one's point on the wall (3,) or None)."""
        import pybullet as p

        best, total, n = None, 0.0, 0
        for cp in p.getContactPoints(self.body, self.wall, self.tip, -1, physicsClientId=self.client):
            if cp[8] <= gap and cp[9] > 0.0:
                total += cp[9]
                n += 1
                if best is None or cp[9] > best[1]:
                    best = (cp[6], cp[9])
        return total, n, (best[0] if best else None)

    def set_tip_contact(self, stiffness: float, damping: float) -> None:
        """The pen tip's soft-contact spring (N/m) and damper (N s/m)."""
        import pybullet as p

        p.changeDynamics(self.body, self.tip, contactStiffness=stiffness, contactDamping=damping,
                         physicsClientId=self.client)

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
                 rate: float = 1000.0, gui: bool = False, urdf: str | None = None) -> World:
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
        handle = M.load_robot(client, urdf=urdf, flags=p.URDF_USE_INERTIA_FROM_FILE)
        body, tip, urdf = handle.body, handle.tip_link, str(handle.urdf)
        names = dict(zip(handle.joint_names, handle.arm_joints))
        missing = [n for n in ARM_JOINTS if n not in names]
        if len(handle.base_joints) != len(BASE_JOINTS):
            missing += list(BASE_JOINTS)
        if missing:
            raise SimulationError(f"the robot URDF {urdf} lacks {', '.join(missing)}; "
                                  "use a URDF with the ssk joint names")
        base_joints = list(handle.base_joints)
        arm_joints = [names[n] for n in ARM_JOINTS]
        lift = [handle.lift_joint] if handle.lift_joint >= 0 else []      # robot.lift, held by set_lift
        movable = sorted(base_joints + list(handle.arm_joints) + lift)
        # release the default velocity motors of the arm: torque control needs them off
        p.setJointMotorControlArray(body, arm_joints, p.VELOCITY_CONTROL, forces=[0.0] * 7,
                                    physicsClientId=client)
        for j in movable:
            p.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                             physicsClientId=client)
        if PEN_CONTACT_STIFFNESS:
            p.changeDynamics(body, tip, contactStiffness=PEN_CONTACT_STIFFNESS, contactDamping=PEN_CONTACT_DAMPING,
                             physicsClientId=client)
        p.changeDynamics(body, tip, lateralFriction=PEN_FRICTION, physicsClientId=client)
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
                     lower=M.JOINT_LOWER.copy(), upper=M.JOINT_UPPER.copy(),
                     velocity_limit=M.JOINT_VELOCITY_LIMITS.copy(), torque_limit=M.JOINT_TORQUE_LIMITS.copy(),
                     rest=M.REST_POSTURE.copy(), dt=dt, pen_length=pen_length, urdf=urdf, extra=extra)
    except BaseException:
        p.disconnect(client)
        raise


def reset_state(world: World, base_pose, arm_q) -> None:
    """Teleport the base to (x, y, yaw) and the arm to ``arm_q`` (7,), velocities zero."""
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
    """Total normal force (N) of the pen tip's live contacts with the wall (stale points at
    positive distance or zero force are dropped)."""
    import pybullet as p

    total = 0.0
    for c in p.getContactPoints(world.body, world.wall, world.tip, -1, physicsClientId=world.client):
        if c[8] <= 0.0 and c[9] > 0.0:
            total += c[9]
    return total


def solve_ik(world: World, position, quaternion, q_seed=None, iterations: int = 100) -> tuple[np.ndarray, float, float]:
    """Arm joints (7,) placing the pen tip at ``position`` (m) with its axis along the z axis of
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
        dq += 0.05 * (np.eye(7) - np.linalg.pinv(J) @ J) @ (world.rest - q)
        step = np.max(np.abs(dq))
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, world.lower, world.upper)
    for j, (v, w) in zip(world.arm_joints, saved):
        p.resetJointState(b, j, float(v), float(w), physicsClientId=c)
    return q, err, angle
