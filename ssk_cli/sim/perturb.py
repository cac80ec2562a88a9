"""A wall that differs from its model: smooth random deviations along the normals."""

from __future__ import annotations

import numpy as np

from .. import artifacts as A
from ..geometry import surface_area, vertex_normals


def deviation_field(vertices: np.ndarray, amplitude: float, *, seed: int = 0, bumps: int = 6,
                    width: float = 0.25) -> np.ndarray:
    """Smooth signed offsets (V,) in metres with max |d| = ``amplitude``.

    A sum of ``bumps`` Gaussian bumps centred on random vertices, of standard deviation
    ``width`` × the bounding-box diagonal and random signed weights, rescaled to the amplitude.
    """
    vertices = np.asarray(vertices, float)
    rng = np.random.default_rng(seed)
    size = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))) or 1.0
    centres = vertices[rng.integers(0, len(vertices), bumps)]
    weights = rng.uniform(-1.0, 1.0, bumps)
    weights[np.argmax(np.abs(weights))] = np.sign(weights[np.argmax(np.abs(weights))]) or 1.0
    sigma = width * size
    d2 = ((vertices[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
    field = np.exp(-d2 / (2 * sigma * sigma)) @ weights
    peak = np.abs(field).max()
    if amplitude == 0 or peak == 0:
        return np.zeros(len(vertices))
    return field * (amplitude / peak)


def displace(surface: A.Surface, offsets: np.ndarray) -> A.Surface:
    """The surface with each vertex moved ``offsets`` (V,) metres along its normal."""
    V = surface.vertices + offsets[:, None] * surface.vertex_normals
    F = surface.faces
    N = vertex_normals(V, F, surface.vertex_normals)
    return A.Surface(vertices=V, faces=F.copy(), vertex_normals=N, area=surface_area(V, F), source="perturbed")


def perturb_surface(surface: A.Surface, amplitude: float, *, seed: int = 0) -> A.Surface:
    """The model moved along its normals by a smooth random field of largest |d| = amplitude (m)."""
    return displace(surface, deviation_field(surface.vertices, amplitude, seed=seed))


def surface_deviation(model: A.Surface, vertices: np.ndarray, faces: np.ndarray) -> float:
    """Largest distance (m) between the model surface and the mesh (vertices, faces), both
    ways, as libigl's Hausdorff distance measures it (from each vertex to the other mesh), but
    from the mesh's side only from its vertices within max(0.5 m, a quarter of the model's
    diagonal) of the model's bounding box: a true wall larger than the model (a 1 km scan) is
    not measured where no robot draws."""
    import igl

    mv, mf = np.asarray(model.vertices, float), np.asarray(model.faces, np.int64)
    vertices, faces = np.asarray(vertices, float), np.asarray(faces, np.int64)
    to_wall, _, _ = igl.point_mesh_squared_distance(mv, vertices, faces)
    worst = float(to_wall.max()) if len(to_wall) else 0.0
    lo, hi = mv.min(axis=0), mv.max(axis=0)
    margin = max(0.5, 0.25 * float(np.linalg.norm(hi - lo)))
    near = vertices[np.all((vertices >= lo - margin) & (vertices <= hi + margin), axis=1)]
    if len(near):
        to_model, _, _ = igl.point_mesh_squared_distance(near, mv, mf)
        worst = max(worst, float(to_model.max()))
    return float(np.sqrt(worst))


def orient_like(model: A.Surface, wall: A.Surface) -> A.Surface:
    """``wall`` with its vertex normals flipped where they disagree with the nearest model
    normal, so that both face the robot (a scan's winding may be either way)."""
    from scipy.spatial import cKDTree

    _, near = cKDTree(model.vertices).query(wall.vertices)
    agree = np.einsum("ij,ij->i", wall.vertex_normals, model.vertex_normals[near])
    if np.all(agree >= 0):
        return wall
    sign = np.where(np.sum(agree) >= 0, 1.0, -1.0)   # one consistent orientation for the whole wall
    return A.Surface(vertices=wall.vertices, faces=wall.faces, vertex_normals=sign * wall.vertex_normals,
                     area=wall.area, source=wall.source)
