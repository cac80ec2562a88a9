"""How well the ink matches the plan: contact ratio, force statistics, ink error on the true wall."""

from __future__ import annotations

import numpy as np

from .. import artifacts as A


def project_along_normals(points: np.ndarray, normals: np.ndarray, vertices: np.ndarray, faces: np.ndarray,
                          iterations: int = 8) -> np.ndarray:
    """Where the lines points + t·normals meet the mesh (P, 3), metres.

    Fixed-point iteration on the closest point: x ← p + ((c(x) − p)·n) n, exact for a plane and
    converging for smooth walls whose deviation varies slowly relative to the distance.
    """
    import igl

    V = np.asarray(vertices, float)
    F = np.asarray(faces, np.int64)
    p = np.asarray(points, float)
    n = np.asarray(normals, float)
    x = p.copy()
    for _ in range(iterations):
        _, _, c = igl.point_mesh_squared_distance(x, V, F)
        t = np.einsum("ij,ij->i", c - p, n)
        x_new = p + t[:, None] * n
        if np.max(np.abs(x_new - x)) < 1e-7:
            x = x_new
            break
        x = x_new
    return x


def point_polyline_distance(points: np.ndarray, polyline: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Distance (P,) of points (P, 3) to the polyline (K, 3), checking the two segments beside
    each point's nearest vertex ``near`` (P,) index into the polyline."""
    k = len(polyline)
    if k == 1:
        return np.linalg.norm(points - polyline[0], axis=1)
    best = np.full(len(points), np.inf)
    for a_idx in (near - 1, near):
        a_idx = np.clip(a_idx, 0, k - 2)
        a, b = polyline[a_idx], polyline[a_idx + 1]
        ab = b - a
        denom = np.einsum("ij,ij->i", ab, ab)
        t = np.clip(np.einsum("ij,ij->i", points - a, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
        d = np.linalg.norm(points - (a + t[:, None] * ab), axis=1)
        best = np.minimum(best, d)
    return best


def ink_errors(plan: A.Plan, ink: np.ndarray, ink_run: np.ndarray, vertices: np.ndarray, faces: np.ndarray):
    """(ink_point (M,) nearest planned pose, ink_error (M,) metres) for ink (M, 3) drawn in runs
    ``ink_run`` (M,): the distance to the planned run mapped onto the true wall along the normals."""
    from scipy.spatial import cKDTree

    poses = plan.poses
    true_path = project_along_normals(poses.position, poses.normal, vertices, faces)
    ink_point = np.zeros(len(ink), np.int64)
    err = np.zeros(len(ink))
    for r in np.unique(ink_run).astype(int):
        sel = np.flatnonzero(ink_run == r)
        idx = plan.run_points(r)
        line = true_path[idx]
        _, near = cKDTree(line).query(ink[sel])
        ink_point[sel] = idx[near]
        err[sel] = point_polyline_distance(ink[sel], line, near)
    return ink_point, err


def contact_ratio(trace: np.ndarray, plan_length: float) -> float:
    """Inked length / planned pen-down length from trace rows (time, force, contact, run, s):
    each step's advance in planned arc length s counts when the pen was in contact."""
    if plan_length <= 0 or not len(trace):
        return 0.0
    run, s, contact = trace[:, 3], trace[:, 4], trace[:, 2] > 0
    start = np.r_[True, run[1:] != run[:-1]]
    ds = np.where(start, s, np.diff(s, prepend=0.0))
    return float(min(1.0, np.sum(ds * contact) / plan_length))


def make_run(plan: A.Plan, ink_rows, trace_rows, *, wall_vertices, wall_faces, sim_time: float, wall_time: float,
             steps: int, deviation: float, controller: str, seed: int, force_target: float = 0.0,
             offset: float = 0.0, pen_up_contact_time: float = 0.0,
             force_feedback: bool = False) -> A.Run:
    """Assemble the Run artifact and its metrics from the raw ink (x, y, z, f, t, run) and the
    per-step trace (t, f, contact, run, s)."""
    ink = np.asarray(ink_rows, float).reshape(-1, 6)
    trace = np.asarray(trace_rows, float).reshape(-1, 5)
    ink_point, err = ink_errors(plan, ink[:, :3], ink[:, 5].astype(int), wall_vertices, wall_faces)
    in_contact = trace[:, 2] > 0
    f_on = trace[in_contact, 1]
    nan = float("nan")
    return A.Run(
        ink=ink[:, :3], ink_force=ink[:, 3], ink_time=ink[:, 4], ink_point=ink_point,
        ink_layer=plan.runs_layer()[ink[:, 5].astype(np.int64)] if len(ink) else np.zeros(0, np.int64),
        contact_ratio=contact_ratio(trace, plan.runs_length()),
        force_mean=float(f_on.mean()) if f_on.size else 0.0,
        force_std=float(f_on.std()) if f_on.size else 0.0,
        force_max=float(trace[:, 1].max()) if len(trace) else 0.0,
        ink_error_mean=float(err.mean()) if err.size else nan,
        ink_error_p95=float(np.percentile(err, 95)) if err.size else nan,
        ink_error=err, sim_time=float(sim_time), wall_time=float(wall_time),
        surface_deviation=float(deviation), controller=controller,
        steps_per_second=float(steps / wall_time) if wall_time > 0 else 0.0,
        real_time_factor=float(sim_time / wall_time) if wall_time > 0 else 0.0,
        seed=int(seed), force_trace=trace[:, :3], true_vertices=np.asarray(wall_vertices, float),
        true_faces=np.asarray(wall_faces, np.int64), plan=plan, force_target=float(force_target),
        pen_offset=float(offset), pen_up_contact_time=float(pen_up_contact_time),
        force_feedback=bool(force_feedback),
    )
