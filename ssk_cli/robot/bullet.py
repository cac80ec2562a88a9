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
    needed; pybullet also caps a collision mesh at 131,072 vertices and 524,288 indices, and a
    part still over them is decimated to fit (:func:`fit_to_pybullet`). Faces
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
    vertices = wall.vertices[used]
    if len(used) > PYBULLET_MAX_VERTICES or faces.size > PYBULLET_MAX_INDICES:
        vertices, faces = fit_to_pybullet(vertices, faces)
        from ..geometry import vertex_normals

        normals = vertex_normals(vertices, faces)
        if np.sum(normals @ wall.vertex_normals.sum(axis=0)) < 0:    # keep the drawing side
            faces, normals = faces[:, ::-1].copy(), -normals
        return A.Surface(vertices=vertices, faces=faces, vertex_normals=normals, area=float(wall.area),
                         source=wall.source)
    if len(used) == len(wall.vertices):
        return wall
    return A.Surface(vertices=vertices, faces=faces, vertex_normals=wall.vertex_normals[used],
                     area=float(wall.area), source=wall.source)


def fit_to_pybullet(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V', 3), faces (F', 3)) within pybullet's mesh caps (:data:`PYBULLET_MAX_VERTICES`,
    :data:`PYBULLET_MAX_INDICES`): unchanged when they fit, else decimated by libigl's ``qslim``
    (Garland-Heckbert quadric-error edge collapses, cheapest first, the boundary kept) to 90 %
    of the caps. A collapse moves the surface by about its quadric error, so flat and ruled
    parts decimate exactly and smooth curvature costs micrometres (tests/unit/test_sim_wall.py
    measures it with libigl's point-to-mesh distance); the collision checks of the arm's links
    and the ray-cast scans see that wall. About 10 s for a 200k-vertex part on this machine's
    two cores. Raises :class:`SimulationError` only when decimation fails."""
    if len(vertices) <= PYBULLET_MAX_VERTICES and faces.size <= PYBULLET_MAX_INDICES:
        return vertices, faces
    import igl

    target = int(0.9 * min(PYBULLET_MAX_INDICES // 3, 2 * PYBULLET_MAX_VERTICES))
    try:
        result = igl.qslim(np.ascontiguousarray(vertices, dtype=np.float64),
                              np.ascontiguousarray(faces, dtype=np.int64), target)
    except Exception as exc:  # libigl raises on non-manifold input
        raise SimulationError(f"the wall near the drawing has {len(vertices):,} vertices and {len(faces):,} faces, "
                              f"more than pybullet's collision meshes hold, and decimating it failed "
                              f"({type(exc).__name__}); make the surface coarser, e.g. 'ssk surface SCAN `voxel` "
                              f"0.01'") from None
    arrays = [r for r in (result if isinstance(result, tuple) else (result,)) if isinstance(r, np.ndarray)]
    reduced, kept = np.asarray(arrays[0], float), np.asarray(arrays[1], np.int64)
    if len(reduced) > PYBULLET_MAX_VERTICES or kept.size > PYBULLET_MAX_INDICES or not len(kept):
        raise SimulationError(f"the wall near the drawing has {len(vertices):,} vertices; decimating it for "
                              f"pybullet left {len(reduced):,}; make the surface coarser, e.g. 'ssk surface SCAN "
                              f"`voxel` 0.01'")
    return reduced, kept
