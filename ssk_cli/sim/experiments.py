"""Experiments of the paper's §VIII-D in simulation, and small test plans built from scratch."""

from __future__ import annotations

import numpy as np

from .. import artifacts as A
from ..geometry import interpolate, surface_area, vertex_normals
from ..surface.frames import pen_frames


def grid_surface(width: float, height: float, *, centre=(0.0, 0.0, 1.0), cells: int = 20,
                 depth=None) -> A.UV:
    """A wall patch facing −y (toward a robot at negative y) as a UV artifact.

    Vertices x ∈ centre_x ± width/2, z ∈ centre_z ± height/2, y = centre_y + depth(x, z)
    (``depth`` a callable, default flat); uv = (x, z) relative to the centre.
    """
    u = np.linspace(-width / 2, width / 2, cells + 1)
    v = np.linspace(-height / 2, height / 2, cells + 1)
    U, W = np.meshgrid(u, v, indexing="xy")
    U, W = U.ravel(), W.ravel()
    X, Z = centre[0] + U, centre[2] + W
    Y = centre[1] + (depth(X, Z) if depth is not None else 0.0 * X)
    V = np.column_stack([X, Y, Z])
    k = cells + 1
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="xy")
    a = (j * k + i).ravel()
    F = np.vstack([np.column_stack([a, a + 1, a + k + 1]), np.column_stack([a, a + k + 1, a + k])])
    N = vertex_normals(V, F, np.tile([0.0, -1.0, 0.0], (len(V), 1)))
    area = surface_area(V, F)
    nf = len(F)
    return A.UV(vertices=V, faces=F, vertex_normals=N, area=area, uv=np.column_stack([U, W]),
                face_conformal=np.ones(nf), face_area_ratio=np.ones(nf), method="projection")


def poses_on(surface: A.UV, strokes_uv: list[np.ndarray]) -> A.Poses:
    """Poses on ``surface`` at UV points: a list of (n_k, 2) arrays, one per stroke (pen-down
    run), mapped barycentrically through the surface's UV triangles."""
    uvs = np.vstack(strokes_uv)
    stroke = np.concatenate([np.full(len(s), k) for k, s in enumerate(strokes_uv)])
    from ..surface.place import UVLocator

    face, w, distance = UVLocator(surface.uv, surface.faces).locate(uvs)
    if np.any(distance > 1e-9):
        raise ValueError("a stroke point lies outside the surface's UV domain")
    tri = surface.faces[face]
    pos = interpolate(w, tri, surface.vertices)
    nrm = interpolate(w, tri, surface.vertex_normals)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    n_strokes = len(strokes_uv)
    return A.Poses(position=pos, normal=nrm, quaternion=pen_frames(nrm), stroke=stroke, xy=uvs,
                   pressure=np.ones(len(uvs)), stroke_layer=np.zeros(n_strokes, np.int64),
                   layer_color=["#000000"], uv=uvs, face=face, surface=surface)


def single_base_plan(poses: A.Poses, base_pose=(0.0, -0.75, np.pi / 2)) -> A.Plan:
    """A plan drawing every stroke of ``poses`` in order from one base pose."""
    strokes = np.unique(poses.stroke)
    rows = []
    for s in strokes:
        idx = np.flatnonzero(poses.stroke == s)
        rows.append((0, idx[0], idx[-1], 0))
    seg = [np.linalg.norm(np.diff(poses.position[poses.stroke == s], axis=0), axis=1).sum() for s in strokes]
    reach = A.Reach(cells=np.zeros((1, 3)), resolution=0.05, cone_deg=0.0, z_min=0.0, z_max=2.0,
                    coverage_radius=0.5, coverage_offset=0.6, base_radius=0.65, robot="iiwa7_ridgeback")
    return A.Plan(base_pose=np.array([base_pose], float), point_base=np.zeros(len(poses.position), np.int64),
                  sequence=np.array(rows, np.int64), poses=poses, reach=reach, covered_fraction=1.0,
                  reachable_fraction=1.0, pen_down_length=float(np.sum(seg)))


def line_strokes(lines, spacing: float = 0.002) -> list[np.ndarray]:
    """UV polylines (n, 2) sampled every ``spacing`` metres along straight lines ((u0, v0), (u1, v1))."""
    out = []
    for a, b in lines:
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / spacing)) + 1)
        out.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return out


# ---------------------------------------------------------------------------------------
# the paper's §VIII-D experiments
def grid_polylines(cells: int = 7, size: float = 1.0, spacing: float = 0.002) -> list[np.ndarray]:
    """A cells × cells square grid in paper space: cells+1 horizontal lines (bottom to top)
    then cells+1 vertical lines (left to right), each an (n, 2) polyline, metres."""
    ticks = np.linspace(0.0, size, cells + 1)
    n = max(2, int(np.ceil(size / spacing)) + 1)
    run = np.linspace(0.0, size, n)
    lines = [np.column_stack([run, np.full(n, t)]) for t in ticks]
    lines += [np.column_stack([np.full(n, t), run]) for t in ticks]
    return lines


def points_from_polylines(lines: list[np.ndarray]) -> A.Points:
    """A Points artifact (one stroke per polyline, one black layer)."""
    xy = np.vstack(lines)
    stroke = np.concatenate([np.full(len(l), k) for k, l in enumerate(lines)])
    span = xy.max(axis=0) - xy.min(axis=0)
    steps = np.concatenate([np.linalg.norm(np.diff(l, axis=0), axis=1) for l in lines])
    return A.Points(xy=xy, stroke=stroke, pressure=np.ones(len(xy)), stroke_layer=np.zeros(len(lines), np.int64),
                    layer_color=["#000000"], tolerance=1e-4, max_spacing=float(steps.max()),
                    width=float(span[0]), height=float(span[1]))


def hemisphere_model(radius: float = 0.3, centre_height: float = 1.0, subdivisions: int = 5) -> A.Surface:
    """The dome of Fig. 13: the front half (y <= 0) of an icosphere of ``radius`` metres, centred
    at (0, 0, centre_height) (on a table, at the arm's shoulder height), facing −y. An icosphere
    has no pole: every vertex joins at most 6 triangles, so the pen never meets a fan of many
    triangles at once (in pybullet's soft contact each touched triangle adds its own spring).
    The cut at y = 0 is along triangle edges, so the rim is slightly jagged."""
    import trimesh
    from scipy.spatial.transform import Rotation

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    # a generic rotation: no mesh vertex at the apex, where the grid's middle lines cross (a pen
    # passing exactly over a vertex touches all of its triangles at once)
    V = Rotation.from_rotvec([0.11, 0.07, 0.05]).apply(np.asarray(sphere.vertices, float))
    F = np.asarray(sphere.faces, np.int64)
    keep = np.all(V[F][:, :, 1] <= 1e-9, axis=1)
    F = F[keep]
    used = np.unique(F)
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    V, F = V[used] + np.array([0.0, radius, centre_height]), remap[F]
    centre = np.array([0.0, radius, centre_height])
    N = vertex_normals(V, F, V - centre)          # outward = toward the robot at −y
    area = surface_area(V, F)
    return A.Surface(vertices=V, faces=F, vertex_normals=N, area=area, source="mesh")


def grid_corners(run: A.Run, cells: int, window: float = 0.008) -> np.ndarray:
    """Inked grid corners (cells+1, cells+1, 3), metres. For horizontal line i and vertical line
    j: a straight line fitted (principal axis) to each line's ink within ``window`` metres of
    their planned crossing (mapped onto the simulated wall along the normal), and the midpoint of the two fitted lines' closest points (NaN where
    a line has fewer than 5 ink points there). Runs follow :func:`grid_polylines` order."""
    from .metrics import project_along_normals

    k = cells + 1
    poses = run.plan.poses
    stroke = poses.stroke[run.ink_point]
    planned = planned_corners(run.plan, cells).reshape(-1, 3)
    # the planned crossings moved onto the simulated wall along the normals (the ink is there)
    near = np.argmin(np.linalg.norm(poses.position[None, :, :] - planned[:, None, :], axis=2), axis=1)
    if run.true_vertices is not None:
        planned = project_along_normals(planned, poses.normal[near], run.true_vertices, run.true_faces)
    planned = planned.reshape(k, k, 3)
    out = np.full((k, k, 3), np.nan)
    inks = [run.ink[stroke == line] for line in range(2 * k)]

    def fit(points, centre):
        near = points[np.linalg.norm(points - centre, axis=1) < window]
        if len(near) < 5:
            return None
        mean = near.mean(axis=0)
        direction = np.linalg.svd(near - mean, full_matrices=False)[2][0]
        return mean, direction

    for i in range(k):
        for j in range(k):
            a, b = fit(inks[i], planned[i, j]), fit(inks[k + j], planned[i, j])
            if a is None or b is None:
                continue
            (p, u), (q, v) = a, b
            w = p - q
            uv, uu, vv = u @ v, u @ u, v @ v
            den = uu * vv - uv * uv
            if den < 1e-9:
                continue
            s = (uv * (v @ w) - vv * (u @ w)) / den
            t = (uu * (v @ w) - uv * (u @ w)) / den
            out[i, j] = 0.5 * ((p + s * u) + (q + t * v))
    return out


def planned_corners(plan: A.Plan, cells: int) -> np.ndarray:
    """Planned grid corners (cells+1, cells+1, 3) on the model: the poses of horizontal line i
    nearest to vertical line j."""
    k = cells + 1
    pos, stroke = plan.poses.position, plan.poses.stroke
    out = np.zeros((k, k, 3))
    for i in range(k):
        h = pos[stroke == i]
        for j in range(k):
            v = pos[stroke == k + j]
            d = np.linalg.norm(h[:, None, :] - v[None, :, :], axis=2)
            a, b = np.unravel_index(np.argmin(d), d.shape)
            out[i, j] = 0.5 * (h[a] + v[b])
    return out


def cell_shape(corners: np.ndarray, normals: np.ndarray | None = None):
    """Per-cell aspect ratio (C,) (mean horizontal / mean vertical side, chords) and corner
    angles (C, 4) radians, measured in each corner's tangent plane when ``normals``
    (k, k, 3) are given. ``corners`` (k, k, 3): row i = horizontal line i, column j = vertical j."""
    c = corners
    h_len = np.linalg.norm(c[:, 1:] - c[:, :-1], axis=2)          # (k, k-1)
    v_len = np.linalg.norm(c[1:, :] - c[:-1, :], axis=2)          # (k-1, k)
    aspect = (0.5 * (h_len[:-1] + h_len[1:])) / (0.5 * (v_len[:, :-1] + v_len[:, 1:]))
    angles = []
    k = c.shape[0]
    for di, dj, ei, ej, oi, oj in ((0, 1, 1, 0, 0, 0), (0, -1, 1, 0, 0, 1), (0, -1, -1, 0, 1, 1), (0, 1, -1, 0, 1, 0)):
        rows = np.arange(k - 1)[:, None] + oi
        cols = np.arange(k - 1)[None, :] + oj
        p0 = c[rows, cols]
        a = c[rows + di, cols + dj] - p0
        b = c[rows + ei, cols + ej] - p0
        if normals is not None:
            n = normals[rows, cols]
            a = a - np.einsum("...i,...i->...", a, n)[..., None] * n
            b = b - np.einsum("...i,...i->...", b, n)[..., None] * n
        cos = np.einsum("...i,...i->...", a, b) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
        angles.append(np.arccos(np.clip(cos, -1, 1)))
    return aspect.ravel(), np.stack(angles, axis=-1).reshape(-1, 4)


def hemisphere_grid_experiment(*, radius: float = 0.3, cells: int = 7, width: float = 0.24, deviation: float = 0.035,
                               seed: int = 0, speed: float = 0.08, base_pose=(0.0, -0.70, np.pi / 2),
                               centre_height: float = 1.0, offset: float = 0.03,
                               progress=None, **simulate_options) -> dict:
    """The paper's robustness test (§VIII-D, Fig. 13): a cells × cells grid ``width`` metres wide,
    LSCM-mapped onto a hemisphere of ``radius``, drawn on a hemisphere perturbed by
    ``deviation`` × radius (Hausdorff). Returns the run and the relative deviations of the inked
    cells' aspect ratios and corner angles from the planned cells (paper, physical robot: 3.0 %
    and 4.4 %), with the same measures against the ideal square (1:1, 90°). ``offset`` is γz
    (m): 3 cm, three times the 1 cm deviation (a stiffer pen axis follows the dome better than
    the 8 cm default, measured: contact 96.5 % vs 94 %)."""
    from ..surface.place import place
    from ..surface.unwrap import unwrap
    from .perturb import perturb_surface
    from .run import simulate

    model = hemisphere_model(radius, centre_height)
    uv = unwrap(model, method="lscm")
    poses = place(points_from_polylines(grid_polylines(cells)), uv, width=width)
    plan = single_base_plan(poses, base_pose=base_pose)
    wall = perturb_surface(model, deviation * radius, seed=seed)
    run = simulate(plan, true_surface=wall, speed=speed, seed=seed, progress=progress, offset=offset,
                   **simulate_options)
    ink_c = grid_corners(run, cells)
    plan_c = planned_corners(plan, cells)
    k = cells + 1
    # normals at the planned corners (from the nearest pose)
    near = np.argmin(np.linalg.norm(poses.position[None, :, :] - plan_c.reshape(-1, 1, 3), axis=2), axis=1)
    normals = poses.normal[near].reshape(k, k, 3)
    ar_ink, ang_ink = cell_shape(ink_c, normals)
    ar_plan, ang_plan = cell_shape(plan_c, normals)
    ok = np.isfinite(ar_ink) & np.all(np.isfinite(ang_ink), axis=1)
    return {
        "run": run,
        "hausdorff": run.surface_deviation,
        "hausdorff_relative": run.surface_deviation / radius,
        "cells_measured": int(ok.sum()),
        "aspect_deviation": float(np.mean(np.abs(ar_ink[ok] / ar_plan[ok] - 1.0))),
        "angle_deviation": float(np.mean(np.abs(ang_ink[ok] / ang_plan[ok] - 1.0))),
        "aspect_deviation_vs_square": float(np.mean(np.abs(ar_ink[ok] - 1.0))),
        "angle_deviation_vs_right": float(np.mean(np.abs(ang_ink[ok] / (np.pi / 2) - 1.0))),
        "plan_aspect_vs_square": float(np.mean(np.abs(ar_plan - 1.0))),
        "plan_angle_vs_right": float(np.mean(np.abs(ang_plan / (np.pi / 2) - 1.0))),
        "paper": {"aspect_deviation": 0.030, "angle_deviation": 0.044},
    }


def surface_deviation_experiment(amplitude: float = 0.05, *, seed: int = 0, cells: int = 4, width: float = 0.3,
                                 controller: str = "impedance", **simulate_options) -> A.Run:
    """§VIII-D 1): a grid drawn on a flat wall model while the simulated wall deviates from it by
    up to ``amplitude`` metres (smooth random bumps, seeded)."""
    from .run import simulate

    wall = grid_surface(0.8, 0.6, cells=16)
    lines = [l * (width / 1.0) - width / 2 for l in grid_polylines(cells)]
    plan = single_base_plan(poses_on(wall, lines))
    return simulate(plan, perturb=amplitude, seed=seed, controller=controller, **simulate_options)


def split_plan(poses: A.Poses, bases, split_x: float = 0.0) -> A.Plan:
    """A plan drawing each stroke of ``poses`` from two base visits ``bases`` ((x, y, yaw), (x, y, yaw)):
    a stroke's poses with world x below ``split_x`` from the first, the rest from the second, so a
    stroke crossing x = split_x has a seam there. Runs in stroke order, first visit's runs first."""
    rows = []
    point_base = (poses.position[:, 0] >= split_x).astype(np.int64)
    for j in (0, 1):
        for s in np.unique(poses.stroke):
            idx = np.flatnonzero((poses.stroke == s) & (point_base == j))
            if len(idx):
                rows.append((j, idx[0], idx[-1], 0))
    plan = single_base_plan(poses)
    return A.Plan(base_pose=np.array(bases, float), point_base=point_base, sequence=np.array(rows, np.int64),
                  poses=poses, reach=plan.reach, covered_fraction=1.0, reachable_fraction=1.0,
                  pen_down_length=plan.pen_down_length)


def sheet_mesh(x: np.ndarray, z: np.ndarray, depth) -> tuple[np.ndarray, np.ndarray]:
    """A wall sheet over the grid of world x (i,) and z (k,) m, at y = depth(X, Z) (a callable of
    arrays): vertices (i·k, 3) and faces (2(i−1)(k−1), 3), facing −y. Columns and rows may be
    spaced unevenly (fine across a corrugation, coarse along it)."""
    X, Z = np.meshgrid(np.asarray(x, float), np.asarray(z, float), indexing="xy")
    V = np.column_stack([X.ravel(), np.asarray(depth(X, Z), float).ravel() + 0.0 * X.ravel(), Z.ravel()])
    k = len(x)
    i, j = np.meshgrid(np.arange(k - 1), np.arange(len(z) - 1), indexing="xy")
    a = (j * k + i).ravel()
    return V, np.vstack([np.column_stack([a, a + 1, a + k + 1]), np.column_stack([a, a + k + 1, a + k])])


def corrugated_wall(width: float = 8.0, height: float = 2.0, *, period: float = 0.05, amplitude: float = 0.01,
                    per_period: int = 10, row: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """A corrugated sheet (V, F): y = amplitude·cos(2πx/period), x ∈ ±width/2, z ∈ [0, height] m, a
    wall that repeats every ``period`` along x (re-localisation must refuse it, sim/localize)."""
    x = np.linspace(-width / 2, width / 2, int(round(width / period * per_period)) + 1)
    z = np.linspace(0.0, height, int(round(height / row)) + 1)
    return sheet_mesh(x, z, lambda X, Z: amplitude * np.cos(2 * np.pi * X / period))


def round_column(radius: float = 0.4, height: float = 2.5, *, centre=(0.0, 0.4), segments: int = 96,
                 rows: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """A free-standing round column (V, F): the side of a cylinder of ``radius`` m about the
    vertical axis through ``centre`` (x, y), z ∈ [0, height], open at both ends. Turning about its
    axis maps it onto itself: no scan of it can fix that (sim/localize reports it)."""
    t = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    z = np.linspace(0.0, height, rows + 1)
    T, Z = np.meshgrid(t, z, indexing="xy")
    V = np.column_stack([centre[0] + radius * np.cos(T.ravel()), centre[1] + radius * np.sin(T.ravel()), Z.ravel()])
    i, j = np.meshgrid(np.arange(segments), np.arange(rows), indexing="xy")
    a, b = (j * segments + i).ravel(), (j * segments + (i + 1) % segments).ravel()
    return V, np.vstack([np.column_stack([a, b, b + segments]), np.column_stack([a, b + segments, a + segments])])
