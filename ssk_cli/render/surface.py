"""Picture of an ``ssk.surface/1``: the shaded mesh in 3-D with a few normals."""

from __future__ import annotations

import numpy as np

from ..geometry import surface_area

#: most triangles drawn; larger meshes are shown through a random subset of faces
MAX_DRAWN_FACES = 20000
DRAWN_NORMALS = 60


def render_surface(art, *, title: str | None = None, max_faces: int = MAX_DRAWN_FACES,
                   normals: int = DRAWN_NORMALS, **_ignored):
    """3-D view of ``art.vertices``/``art.faces`` shaded by the normals' facing, ``normals``
    quivers of length 5 % of the size, equal axes; title with V, F and area."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    vertices = np.asarray(art.vertices, dtype=float)
    faces = np.asarray(art.faces, dtype=np.int64)
    vnormals = np.asarray(art.vertex_normals, dtype=float)
    fig = plt.figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    rng = np.random.default_rng(0)
    shown_vertices, shown, shown_normals = vertices, faces, vnormals
    if len(faces) > max_faces:
        shown_vertices, shown, shown_normals = decimate(vertices, faces, vnormals, max_faces)
    if len(shown):
        tri = shown_vertices[shown]
        face_normal = shown_normals[shown].mean(axis=1)
        face_normal /= np.maximum(np.linalg.norm(face_normal, axis=1, keepdims=True), 1e-12)
        light = np.array([-0.4, -0.7, 0.6])
        light /= np.linalg.norm(light)
        shade = np.clip(face_normal @ light, 0.0, 1.0)
        base = np.array([0.80, 0.68, 0.52])     # a plaster-like wall colour
        colors = np.column_stack([np.outer(0.25 + 0.75 * shade, base), np.ones(len(shade))])
        ax.add_collection3d(Poly3DCollection(tri, facecolors=colors, edgecolors="none",
                                             linewidths=0.0, alpha=1.0))
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    size = float(np.max(hi - lo)) if len(vertices) else 1.0
    if normals and len(vertices):
        pick = rng.choice(len(vertices), min(normals, len(vertices)), replace=False)
        p, n = vertices[pick], vnormals[pick] * 0.05 * size
        ax.quiver(p[:, 0], p[:, 1], p[:, 2], n[:, 0], n[:, 1], n[:, 2], color="tab:red", linewidth=0.8)
    centre = (lo + hi) / 2.0
    half = 0.55 * size
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    from .style import label_3d_axes

    label_3d_axes(ax, centre - half, centre + half)
    # look from the robot's side (-y), a little from above and to the left
    ax.view_init(elev=20.0, azim=-60.0)
    sampled = f", drawn decimated to {len(shown)} faces" if len(shown) < len(faces) else ""
    ax.set_title(title or f"Wall mesh: {len(vertices):,} vertices, {len(faces):,} faces, {float(art.area):.4g} m²"
                          f"{sampled}\nred arrows: normals, pointing to the drawing side", fontsize=9)
    return fig


def decimate(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, max_faces: int):
    """Vertex-clustering decimation for display: vertices snapped to a grid whose cells hold
    about one vertex per two target faces; returns (vertices, faces, normals) of the clusters."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    extent = np.maximum(hi - lo, 1e-12)
    # a surface's vertex count grows with cell size^-2: pick the cell from the area
    area = surface_area(vertices, faces)
    cell = max(np.sqrt(2.0 * area / max(max_faces, 2)), 1e-9 * float(extent.max()))
    key = np.floor((vertices - lo) / cell).astype(np.int64)
    _, cluster = np.unique(key, axis=0, return_inverse=True)
    cluster = cluster.ravel()
    count = np.bincount(cluster)
    centre = np.column_stack([np.bincount(cluster, weights=vertices[:, k]) for k in range(3)]) / count[:, None]
    normal = np.column_stack([np.bincount(cluster, weights=normals[:, k]) for k in range(3)])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    new_faces = cluster[faces]
    keep = ((new_faces[:, 0] != new_faces[:, 1]) & (new_faces[:, 1] != new_faces[:, 2])
            & (new_faces[:, 0] != new_faces[:, 2]))
    new_faces = np.unique(new_faces[keep], axis=0)
    return centre, new_faces, normal
