"""The simulated depth scan: a scanner on the robot, ray cast against the wall in pybullet.

Frames: the sensor frame is x forward, y left, z up; its pose in the base frame is (x, y, z,
roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), so a positive pitch looks down.
:class:`Sensor` is the scanner's mount and field of view, :class:`Scanner` the ray caster
(a private pybullet client), :func:`wall_in_range` the part of a wall a scan can see.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import tolerances as T
from ..errors import SimulationError
from ..robot import model as M

SCAN_BATCH = 8192                  # rays per pybullet rayTestBatch call
PYBULLET_MAX_VERTICES = 131072


@dataclass(frozen=True)
class Sensor:
    """A depth scanner: its mount ``pose`` (x, y, z m, roll, pitch, yaw rad) in the base frame,
    field of view (deg), rays across and up, range (m) and the std of a reading (m)."""

    pose: tuple = M.SENSOR_POSE
    fov_deg: tuple = M.SENSOR_FOV_DEG
    rays: tuple = M.SENSOR_RAYS
    range: tuple = M.SENSOR_RANGE
    noise: float = T.SCAN_NOISE


# ----------------------------------------------------------------------------------------
# frames
def pose_matrix(pose) -> np.ndarray:
    """4×4 transform of (x, y, z, roll, pitch, yaw) (m, rad), R = Rz(yaw) Ry(pitch) Rx(roll)."""
    x, y, z, r, p, w = (float(v) for v in pose)
    cr, sr, cp, sp, cw, sw = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(w), np.sin(w)
    out = np.eye(4)
    out[:3, :3] = [[cw * cp, cw * sp * sr - sw * cr, cw * sp * cr + sw * sr],
                   [sw * cp, sw * sp * sr + cw * cr, sw * sp * cr - cw * sr],
                   [-sp, cp * sr, cp * cr]]
    out[:3, 3] = (x, y, z)
    return out


def base_matrix(base_pose) -> np.ndarray:
    """4×4 transform of a planar base pose (x, y, yaw) (m, rad)."""
    x, y, yaw = (float(v) for v in base_pose)
    return pose_matrix((x, y, 0.0, 0.0, 0.0, yaw))


def ray_directions(sensor: Sensor) -> np.ndarray:
    """Unit ray directions (rows·cols, 3) in the sensor frame, row-major from the bottom-left."""
    cols, rows = (int(v) for v in sensor.rays)
    h, v = np.radians(sensor.fov_deg[0]) / 2, np.radians(sensor.fov_deg[1]) / 2
    az, el = np.meshgrid(np.linspace(h, -h, cols), np.linspace(-v, v, rows))
    return np.column_stack([(np.cos(el) * np.cos(az)).ravel(), (np.cos(el) * np.sin(az)).ravel(),
                            np.sin(el).ravel()])


# ----------------------------------------------------------------------------------------
# the simulated scan
class Scanner:
    """Ray casts against a wall mesh (V, 3) m, faces (F, 3), and the floor z = 0, in a private
    pybullet client (pybullet's rayTestBatch: C++ BVH, about 20k rays in tens of milliseconds).
    Use as a context manager or call :meth:`close`."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, *, floor: bool = True):
        from ..robot.bullet import PYBULLET_MAX_INDICES
        from .world import import_pybullet

        p = import_pybullet()
        vertices, faces = np.asarray(vertices, float), np.asarray(faces, np.int64)
        if len(vertices) > PYBULLET_MAX_VERTICES or faces.size > PYBULLET_MAX_INDICES:
            raise SimulationError(f"the wall has {len(vertices):,} vertices and {len(faces):,} faces, more than the "
                                  f"scanner's pybullet mesh holds ({PYBULLET_MAX_VERTICES:,}, "
                                  f"{PYBULLET_MAX_INDICES // 3:,}); make the surface coarser, e.g. "
                                  f"'ssk surface SCAN `voxel` 0.01'")
        self.p = p
        self.client = p.connect(p.DIRECT)
        shape = p.createCollisionShape(p.GEOM_MESH, vertices=vertices.tolist(), indices=faces.ravel().tolist(),
                                       flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=self.client)
        self.wall = p.createMultiBody(0, shape, physicsClientId=self.client)
        if floor:
            plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
            p.createMultiBody(0, plane, physicsClientId=self.client)

    def cast(self, origin: np.ndarray, directions: np.ndarray, max_range: float) -> np.ndarray:
        """Distances (n,) m along unit ``directions`` (n, 3) from ``origin`` (3,) or (n, 3) to the
        first hit, NaN for none."""
        directions = np.asarray(directions, float)
        origin = np.broadcast_to(np.asarray(origin, float), directions.shape)
        ends = origin + max_range * directions
        out = np.full(len(ends), np.nan)
        for a in range(0, len(ends), SCAN_BATCH):
            chunk = ends[a:a + SCAN_BATCH]
            hits = self.p.rayTestBatch(origin[a:a + SCAN_BATCH].tolist(), chunk.tolist(), numThreads=1,
                                       physicsClientId=self.client)
            frac = np.array([h[2] if h[0] >= 0 else np.nan for h in hits])
            out[a:a + len(chunk)] = frac * max_range
        return out

    def scan(self, base_pose, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
        """A noisy scan (m, 3) in the sensor frame from the sensor mounted on a base at (x, y, yaw):
        first hits within the sensor's range, each reading off by N(0, noise²) along its ray."""
        world = base_matrix(base_pose) @ pose_matrix(sensor.pose)
        local = ray_directions(sensor)
        d = self.cast(world[:3, 3], local @ world[:3, :3].T, float(sensor.range[1]))
        keep = np.isfinite(d) & (d >= sensor.range[0])
        d = d[keep] + rng.normal(0.0, float(sensor.noise), int(keep.sum()))
        return local[keep] * d[:, None]

    def close(self) -> None:
        if self.p.isConnected(self.client):
            self.p.disconnect(self.client)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def wall_in_range(vertices: np.ndarray, faces: np.ndarray, centres: np.ndarray, reach: float):
    """The faces with a vertex within ``reach`` m (horizontally) of any of ``centres`` (k, 2)."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(centres).query(vertices[:, :2])
    keep = (d <= reach)[faces].any(axis=1)
    used, remap = np.unique(faces[keep], return_inverse=True)
    return vertices[used], remap.reshape(-1, 3)
