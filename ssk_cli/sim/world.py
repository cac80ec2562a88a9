"""The pybullet world of a simulated drawing: the mobile robot and the wall as a static mesh.

The robot comes from :mod:`ssk_cli.robot.model` (its URDF, limits and rest posture); joints
are looked up by name (``base_x``, ``base_y``, ``base_yaw``, ``iiwa_joint_1..7``, link
``pen_tip``), so any URDF that keeps those names works.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
ARM_JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
TIP_LINK = "pen_tip"

#: softened pen-tip contact (N/m, N s/m): rigid default contact gives force spikes > 100 N
PEN_CONTACT_STIFFNESS = 1.0e4
PEN_CONTACT_DAMPING = 200.0
PEN_FRICTION = 0.15                      # felt tip on paint, Coulomb coefficient

# published iiwa 7 R800 limits (KUKA spec sheet), used if the robot module does not give them
_IIWA7_TORQUE = np.array([176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0])
_IIWA7_VELOCITY = np.radians([98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0])
_REST = np.array([0.0, 0.5, 0.0, -1.6, 0.0, 1.0, 0.0])
#: arm folded back for base moves: pen horizontal and forward, tip about 0.42 m ahead of the
#: base centre and 1.38 m high (iiwa on the default riser), clear of a wall 0.6 m away
TUCK = np.array([0.0, -0.6, 0.0, -2.05, 0.0, 0.1, 0.0])


def import_pybullet():
    """The pybullet module, imported with its C-level 'build time' banner on stderr silenced
    (the CLI promises exactly one stderr line on error)."""
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    import os

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no real stderr (embedded interpreter)
        import pybullet

        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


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


def _robot_defaults(urdf: str | None):
    """(urdf, torque limits, velocity limits, rest posture, joint lower, upper) from the robot module."""
    try:
        from ..robot import model as M
    except ImportError:  # the robot stage is not installed in this build
        if urdf is None:
            raise SimulationError("the robot model (ssk_cli.robot.model) is not available in this ssk build; "
                                  "install the full ssk") from None
        return urdf, _IIWA7_TORQUE, _IIWA7_VELOCITY, _REST, None, None

    def get(name, default):
        value = getattr(M, name, None)
        if value is None:
            return default
        if isinstance(value, dict):
            return np.array([value[j] for j in ARM_JOINTS], float)
        return np.asarray(value, float)

    urdf = urdf or str(getattr(M, "DEFAULT_URDF", ""))
    return (urdf, get("JOINT_TORQUE_LIMITS", _IIWA7_TORQUE)[-7:], get("JOINT_VELOCITY_LIMITS", _IIWA7_VELOCITY)[-7:],
            get("REST_POSTURE", _REST)[-7:], get("JOINT_LOWER", None), get("JOINT_UPPER", None))


def orient_faces(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Faces (F, 3) re-wound so that each triangle's geometric normal agrees with its vertex
    normals (toward the robot): pybullet's concave trimesh collides from the front side."""
    v = vertices[faces]
    geometric = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    wanted = normals[faces].sum(axis=1)
    flip = np.einsum("ij,ij->i", geometric, wanted) < 0
    out = faces.copy()
    out[flip] = out[flip][:, ::-1]
    return out


def create_world(wall_vertices: np.ndarray, wall_faces: np.ndarray, wall_normals: np.ndarray, *,
                 rate: float = 1000.0, gui: bool = False, urdf: str | None = None) -> World:
    """Connect pybullet and load the robot and the wall.

    wall_vertices : (V, 3) float, metres; wall_faces : (F, 3) int; wall_normals : (V, 3) unit,
    toward the robot. ``rate`` is the physics and control rate in Hz.
    """
    p = import_pybullet()

    urdf, torque, velocity, rest, lower, upper = _robot_defaults(urdf)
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
        try:
            body = p.loadURDF(urdf, [0, 0, 0], useFixedBase=True,
                              flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        except p.error as exc:
            raise SimulationError(f"cannot load the robot URDF {urdf} ({exc}); check the file") from None
        names, links, movable = {}, {}, []
        for j in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, j, physicsClientId=client)
            names[info[1].decode()] = j
            links[info[12].decode()] = j
            if info[2] != p.JOINT_FIXED:
                movable.append(j)
        missing = [n for n in BASE_JOINTS + ARM_JOINTS if n not in names]
        if missing or TIP_LINK not in links:
            raise SimulationError(f"the robot URDF {urdf} lacks {', '.join(missing) or TIP_LINK}; "
                                  "use a URDF with the ssk joint names")
        base_joints = [names[n] for n in BASE_JOINTS]
        arm_joints = [names[n] for n in ARM_JOINTS]
        if lower is None or upper is None:
            lim = np.array([p.getJointInfo(body, j, physicsClientId=client)[8:10] for j in arm_joints])
            lower, upper = lim[:, 0], lim[:, 1]
        tip = links[TIP_LINK]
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
        extra = {"lift": names["arm_lift"]} if "arm_lift" in names else {}
        return World(client=client, body=body, wall=wall, tip=tip, base_joints=base_joints,
                     arm_joints=arm_joints, movable=movable,
                     arm_dofs=np.array([index[j] for j in arm_joints]),
                     base_dofs=np.array([index[j] for j in base_joints]),
                     lower=np.asarray(lower, float), upper=np.asarray(upper, float),
                     velocity_limit=np.asarray(velocity, float), torque_limit=np.asarray(torque, float),
                     rest=np.asarray(rest, float), dt=dt, pen_length=pen_length, urdf=str(urdf), extra=extra)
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

    from .impedance import _quat_matrix, orientation_error, quat_to_matrix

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
        R = _quat_matrix(ls[5])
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
