"""pybullet helpers shared by the planner's collision probe (plan.motion_check) and the
simulator (sim): importing pybullet quietly, and cutting a wall to what pybullet can hold."""

from __future__ import annotations

import numpy as np

from .. import artifacts as A
from ..errors import SimulationError

PYBULLET_MAX_VERTICES = 131072
PYBULLET_MAX_INDICES = 524288


def import_pybullet():
    """The pybullet module, imported with its C-level 'build time' banner on stderr silenced
    (the CLI promises exactly one stderr line on error)."""
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    from ..files import silenced

    with silenced(2):
        import pybullet
    return pybullet


def wall_near(wall: A.Surface, points: np.ndarray, margin: float) -> A.Surface:
    """The faces of ``wall`` that meet the box of ``points`` (n, 3) grown by ``margin`` metres.

    Only the pen touches the wall in the simulation, so the rest of a large scanned wall is not
    needed; pybullet also caps a collision mesh at 131,072 vertices and 524,288 indices. Faces
    are kept by the triangle itself meeting the box, not by their vertices (a CAD mesh's large
    triangles can cross the drawing with every vertex far away).
    """
    from .wallcut import triangles_box_overlap

    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    keep = triangles_box_overlap(wall.vertices[wall.faces], lo, hi)
    if not keep.any():
        raise SimulationError(f"no part of the wall lies within {margin:g} m of the drawing; give the wall the "
                              "drawing was placed on")
    if keep.all():
        faces, used = wall.faces, np.arange(len(wall.vertices))
    else:
        used, faces = np.unique(wall.faces[keep], return_inverse=True)
        faces = faces.reshape(-1, 3)
    if len(used) > PYBULLET_MAX_VERTICES or faces.size > PYBULLET_MAX_INDICES:
        raise SimulationError(f"the wall near the drawing has {len(used):,} vertices and {len(faces):,} faces, more "
                              f"than pybullet's collision meshes hold ({PYBULLET_MAX_VERTICES:,} vertices, "
                              f"{PYBULLET_MAX_INDICES // 3:,} faces); make the surface coarser, e.g. "
                              f"'ssk surface SCAN `voxel` 0.01', or draw a smaller part at a time")
    if len(used) == len(wall.vertices):
        return wall
    return A.Surface(vertices=wall.vertices[used], faces=faces, vertex_normals=wall.vertex_normals[used],
                     area=float(wall.area), source=wall.source)
