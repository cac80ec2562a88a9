"""Registering a scan to the wall model: the base's pose (x, y, yaw) from what the scanner saw.

The registration is point-to-plane ICP (Gauss-Newton) in the base's own three degrees of
freedom (x, y, yaw; the floor fixes the rest), matched to the closest face of the model mesh
through a scipy cKDTree of its vertices (:class:`WallModel`): the model is the plan's
triangulated wall, so the closest face is exact where a fitted plane per vertex would bias a
curved wall, and three unknowns need no general 6-DoF library (open3d is not a dependency).
What the scan constrains is read from the normal equations: a direction whose motion barely
changes the residuals (sliding along a plane) is free in the *shape*; the wall's edges may
still fix it (sim/constraints: the rays that hit the wall and those that went past its end
bracket the slide), and where they do not the registration keeps odometry's value there and
says so. The floor readings give the sensor's height and tilt (sim/constraints). Quick
registrations started a couple of odometry stds around the plan look for a second pose the scan
fits as well (a repeating wall); a scan that misses the wall, fixes only one direction or
matches two places equally is refused. :func:`register` is the whole of it;
:func:`localize_scan` registers a real scan against a plan (``ssk localize``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .. import tolerances as T
from ..errors import LocalizationError, SimulationError
from ..robot import model as M
from .scan import Scanner, base_matrix, pose_matrix, wall_in_range
MAX_ITERATIONS = 40
FIRST_GATE = 0.3                   # m, correspondence distance accepted in the first iterations
MIN_GATE = 0.004                   # m, the gate never closes below this (a few noise sigmas)
MAX_VALENCE = 16                   # faces around a vertex searched for the closest one
REGISTER_POINTS = 4000             # readings registered (an even stride through a larger scan)
QUICK_POINTS = 1000                # readings of the quick registrations that look for a second match
QUICK_ITERATIONS = 15
EDGE_POINTS = 100000               # readings the edge bracket looks at, at most (an even stride through more)


@dataclass
class Localization:
    """The result of registering one scan: ``pose`` (3,) = (x, y, yaw) of the base in the world,
    ``prior`` (3,) the pose it started from (odometry), ``residual_rms`` m over ``inliers`` of
    ``points`` scan points, ``observability`` (3,) the RMS normal component of a unit motion along
    each eigen-direction ``directions`` (3, 3) (columns, in (x, y, yaw·L) with L = ``lever`` m),
    ``constrained`` (3,) bool per direction, ``time`` s, ``iterations``."""

    pose: np.ndarray
    prior: np.ndarray
    residual_rms: float
    points: int
    inliers: int
    observability: np.ndarray
    directions: np.ndarray
    constrained: np.ndarray
    lever: float
    time: float = 0.0
    cpu: float = 0.0                    # s of this process's CPU (the machine may be shared)
    iterations: int = 0
    notes: list = field(default_factory=list)
    floor: object = None                # constraints.Floor: the sensor's height and tilt seen on the floor, or None
    mount: tuple = M.SENSOR_POSE        # the mount used (its z, roll, pitch from the floor when seen)
    fixed_by: list = field(default_factory=list)   # per direction: 'shape', 'edge' or '' (unconstrained)
    edges: list = field(default_factory=list)      # per free direction: the edge bracket (see constraints)

    @property
    def unconstrained(self) -> list[np.ndarray]:
        """The directions (3,) in (x m, y m, yaw rad) the scan does not fix (each unit in (x, y, yaw·L))."""
        scale = np.array([1.0, 1.0, 1.0 / self.lever])
        return [self.directions[:, k] * scale for k in range(3) if not self.constrained[k]]

    def describe_unconstrained(self) -> str:
        """Human words for the unconstrained directions: 'sliding along (+1.00, +0.00)' or
        'turning about a vertical axis at (x, y)' (world m; the axis a column or a dome turns about)."""
        def num(v):
            return f"{0.0 if abs(v) < 0.005 else v:+.2f}"

        words = []
        for d in self.unconstrained:
            if abs(d[2]) < 1e-9 or np.hypot(d[0], d[1]) / abs(d[2]) > 10.0:
                words.append(f"sliding along ({num(d[0])}, {num(d[1])})")
            else:                               # the world point a motion d leaves still
                words.append(f"turning about a vertical axis at ({num(self.pose[0] - d[1] / d[2])}, "
                             f"{num(self.pose[1] + d[0] / d[2])})")
        return ", ".join(words)

    def as_dict(self) -> dict:
        return {"pose": [float(v) for v in self.pose], "prior": [float(v) for v in self.prior],
                "correction": [float(v) for v in self.pose - self.prior],
                "residual_rms": float(self.residual_rms), "points": int(self.points), "inliers": int(self.inliers),
                "observability": [float(v) for v in self.observability],
                "constrained_dof": int(np.count_nonzero(self.constrained)),
                "unconstrained": [[float(v) for v in d] for d in self.unconstrained],
                "fixed_by": list(self.fixed_by), "edges": list(self.edges),
                "mount_used": [float(v) for v in self.mount],
                "floor": None if self.floor is None else {"height": self.floor.height, "roll": self.floor.roll,
                                                          "pitch": self.floor.pitch, "points": self.floor.points,
                                                          "rms": self.floor.rms},
                "notes": list(self.notes),
                "time": float(self.time), "cpu": float(self.cpu), "iterations": int(self.iterations)}


# ----------------------------------------------------------------------------------------
# the model and point-to-plane matching
class WallModel:
    """The wall mesh prepared for closest-face queries: vertices (V, 3), faces (F, 3)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        from scipy.spatial import cKDTree

        from ..geometry import face_normals

        self.vertices = np.asarray(vertices, float)
        self.faces = np.asarray(faces, np.int64)
        self.normals = face_normals(self.vertices, self.faces)
        self.tree = cKDTree(self.vertices)
        # faces around each vertex, padded with -1: (V, k)
        flat = self.faces.ravel()
        owner = np.repeat(np.arange(len(self.faces)), 3)
        order = np.argsort(flat, kind="stable")
        flat, owner = flat[order], owner[order]
        counts = np.bincount(flat, minlength=len(self.vertices))
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        slot = np.arange(len(flat)) - start[flat]
        width = min(max(int(counts.max()), 1), MAX_VALENCE)       # bounded memory on fans of many faces
        self.around = np.full((len(self.vertices), width), -1, np.int64)
        self.around[flat[slot < width], slot[slot < width]] = owner[slot < width]
        edges = np.linalg.norm(self.vertices[self.faces[:, 1]] - self.vertices[self.faces[:, 0]], axis=1)
        self.edge = float(np.median(edges)) if len(edges) else 0.0
        self._boundary = None

    def boundary(self) -> np.ndarray:
        """Samples (m, 3) along the mesh's boundary edges above the floor (computed once)."""
        if self._boundary is None:
            from .constraints import boundary_samples

            self._boundary = boundary_samples(self.vertices, self.faces)
        return self._boundary

    def match(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For points (n, 3): signed distance (n,) m to the plane of the closest face among those
        around the nearest vertex, that face's unit normal (n, 3), and the distance to the nearest
        vertex (n,) m (large where the point lies beyond the model)."""
        near_d, near = self.tree.query(points)
        cand = self.around[near]                                    # (n, k)
        valid = cand >= 0
        f = np.where(valid, cand, 0)
        a, b, c = (self.vertices[self.faces[f, i]] for i in range(3))  # (n, k, 3)
        n = self.normals[f]
        rel = points[:, None, :] - a
        dist = np.einsum("nkd,nkd->nk", rel, n)
        foot = rel - dist[..., None] * n
        e1, e2 = b - a, c - a
        d11, d12, d22 = (np.einsum("nkd,nkd->nk", u, w) for u, w in ((e1, e1), (e1, e2), (e2, e2)))
        p1, p2 = np.einsum("nkd,nkd->nk", foot, e1), np.einsum("nkd,nkd->nk", foot, e2)
        det = np.where(np.abs(d11 * d22 - d12 ** 2) > 0, d11 * d22 - d12 ** 2, 1.0)
        w1, w2 = (d22 * p1 - d12 * p2) / det, (d11 * p2 - d12 * p1) / det
        inside = np.minimum(np.minimum(w1, w2), 1.0 - w1 - w2)     # >= 0 inside the triangle
        score = np.where(valid, np.where(inside >= -1e-9, -np.abs(dist), inside - 1.0), -np.inf)
        best = np.argmax(score, axis=1)
        rows = np.arange(len(points))
        return dist[rows, best], n[rows, best], near_d


def _observability(J: np.ndarray, lever: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigen-analysis of the normal equations of residual Jacobian J (n, 3) in (x, y, yaw):
    returns the RMS normal component of a unit motion per direction (3,), the directions (3, 3)
    as columns in (x, y, yaw·lever), and which are constrained (3,) bool."""
    S = np.diag([1.0, 1.0, 1.0 / lever])
    Js = J @ S
    lam, vec = np.linalg.eigh(Js.T @ Js / max(len(J), 1))
    rms = np.sqrt(np.clip(lam, 0.0, None))
    return rms, vec, rms >= T.LOCALIZE_OBSERVABLE


def _in_base(points_sensor: np.ndarray, sensor_pose) -> np.ndarray:
    """Scan points (n, 3) from the sensor frame into the base frame."""
    X = pose_matrix(sensor_pose)
    return np.asarray(points_sensor, float).reshape(-1, 3) @ X[:3, :3].T + X[:3, 3]


def _thin(q: np.ndarray, count: int) -> np.ndarray:
    """An even stride through q (n, 3) leaving at most ``count`` rows."""
    return q[::max(1, int(np.ceil(len(q) / count)))]


def _to_world(q: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.column_stack([pose[0] + c * q[:, 0] - s * q[:, 1], pose[1] + s * q[:, 0] + c * q[:, 1], q[:, 2]])


def _jacobian(p: np.ndarray, n: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """d residual / d (x, y, yaw) (n, 3) of point-to-plane residuals at world points p with normals n."""
    return np.column_stack([n[:, 0], n[:, 1], n[:, 1] * (p[:, 0] - pose[0]) - n[:, 0] * (p[:, 1] - pose[1])])


@dataclass
class _Match:
    """One ICP solution: pose (3,), the final gate m, lever m, iterations, and the analysis."""

    pose: np.ndarray
    gate: float
    lever: float
    iterations: int
    rms: np.ndarray
    vec: np.ndarray
    ok: np.ndarray
    residual: float
    inliers: int


def _icp(q: np.ndarray, model: WallModel, start, iterations: int = MAX_ITERATIONS) -> _Match:
    """Point-to-plane Gauss-Newton from ``start`` (3,) for base-frame wall points q (n, 3),
    trimmed by a gate that starts at FIRST_GATE and closes to 3.5 robust sigmas; steps only along
    the constrained eigen-directions. Raises LocalizationError when too few points lie on the model."""
    pose, gate, lever = np.asarray(start, float).copy(), FIRST_GATE, 1.0
    done = 0
    for done in range(1, iterations + 1):
        p = _to_world(q, pose)
        r, n, near = model.match(p)
        use = (np.abs(r) < gate) & (near < gate + 2 * model.edge)
        if use.sum() < T.LOCALIZE_MIN_POINTS:
            raise LocalizationError(f"only {int(use.sum())} of {len(q)} scan readings lie on the wall model near "
                                    "the planned base pose: the scan does not show this wall, or the base is "
                                    "far from its plan; check the scan, the plan and `base`")
        J = _jacobian(p[use], n[use], pose)
        lever = float(np.sqrt(np.mean(np.sum((p[use, :2] - pose[:2]) ** 2, axis=1)))) or 1.0
        rms, vec, ok = _observability(J, lever)
        # Gauss-Newton step in (x, y, yaw·lever), restricted to the constrained directions
        S = np.diag([1.0, 1.0, 1.0 / lever])
        g = vec.T @ (S @ J.T @ r[use]) / len(J)
        step = S @ vec @ np.where(ok, -g / np.where(ok, rms ** 2, 1.0), 0.0)
        pose += step
        robust = 1.4826 * float(np.median(np.abs(r[use] - np.median(r[use]))))
        if done >= 3:
            gate = max(MIN_GATE, 3.5 * robust, min(gate, 3.5 * robust + 0.5 * np.hypot(*step[:2])))
        if np.hypot(step[0], step[1]) < 1e-7 and abs(step[2]) * lever < 1e-7 and done >= 4:
            break
    p = _to_world(q, pose)
    r, n, near = model.match(p)
    use = (np.abs(r) < gate) & (near < gate + 2 * model.edge)
    rms, vec, ok = _observability(_jacobian(p[use], n[use], pose), lever)
    return _Match(pose=pose, gate=gate, lever=lever, iterations=done, rms=rms, vec=vec, ok=ok,
                  residual=float(np.sqrt(np.mean(r[use] ** 2))), inliers=int(use.sum()))


def _cost(q: np.ndarray, model: WallModel, pose: np.ndarray, gate: float) -> float:
    """Robust cost (m²) of laying q (n, 3) at ``pose``: mean of min(r², gate²), a point off the model counting gate²."""
    r, _n, near = model.match(_to_world(q, pose))
    r = np.where(near < gate + 2 * model.edge, np.minimum(np.abs(r), gate), gate)
    return float(np.mean(r ** 2))


def _fixed_difference(a: _Match, pose: np.ndarray) -> np.ndarray:
    """pose − a.pose (3,) with yaw wrapped and the components along a's unconstrained directions removed."""
    d = pose - a.pose
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    S = np.diag([1.0, 1.0, a.lever])
    ds = S @ d
    for k in np.flatnonzero(~a.ok):
        ds -= a.vec[:, k] * (a.vec[:, k] @ ds)
    return np.linalg.solve(S, ds)


def _starts(prior: np.ndarray, odometry) -> list[np.ndarray]:
    """Starting poses around ``prior`` (3,): LOCALIZE_SEARCH_SIGMAS odometry stds (m, deg) along x, y and yaw."""
    a, b = T.LOCALIZE_SEARCH_SIGMAS * float(odometry[0]), T.LOCALIZE_SEARCH_SIGMAS * np.radians(float(odometry[1]))
    steps = [(a, 0, 0), (-a, 0, 0), (0, a, 0), (0, -a, 0), (0, 0, b), (0, 0, -b)]
    return [prior + np.array(v, float) for v in steps if np.any(v)]


def _unique_match(q: np.ndarray, model: WallModel, prior: np.ndarray, odometry) -> _Match:
    """The registration from ``prior`` checked against quick registrations started around it
    (:func:`_starts`): a start that ends at a distinct pose (in the fixed directions) laying the
    scan on the wall about as well (robust cost within LOCALIZE_AMBIGUOUS) means the scan matches
    two places equally — refused; one that lays it clearly better replaces the first. Returns the
    match."""
    main = _icp(q, model, prior)
    quick = _thin(q, QUICK_POINTS)
    gate = max(3.0 * main.gate, 0.01)
    best, best_cost = main, _cost(quick, model, main.pose, gate)
    for start in _starts(prior, odometry):
        try:
            other = _icp(quick, model, start, QUICK_ITERATIONS)
        except LocalizationError:
            continue
        d = _fixed_difference(best, other.pose)
        if np.hypot(d[0], d[1]) <= T.LOCALIZE_DISTINCT[0] and abs(d[2]) <= T.LOCALIZE_DISTINCT[1]:
            continue
        cost = _cost(quick, model, other.pose, gate)
        if cost > T.LOCALIZE_AMBIGUOUS * best_cost:
            continue                                    # a local minimum the scan fits clearly worse
        if cost * T.LOCALIZE_AMBIGUOUS < best_cost:     # clearly better: the prior's start fell short
            best, best_cost = _icp(q, model, other.pose), cost
            continue
        raise LocalizationError(_ambiguous(d, best_cost, cost))
    return best


def _ambiguous(d: np.ndarray, cost_a: float, cost_b: float) -> str:
    """The one-line refusal of a scan that matches two base poses equally (d (3,) their difference)."""
    move = np.hypot(d[0], d[1])
    unit = d[:2] / max(move, 1e-12)
    unit = np.where(np.abs(unit) < 0.005, 0.0, unit) * (-1.0 if unit[0] < 0 else 1.0)   # one sign per line
    where = f"{move * 100:.1f} cm apart along ({unit[0] + 0.0:+.2f}, {unit[1] + 0.0:+.2f})" if move > 1e-9 else ""
    turn = f"{np.degrees(abs(d[2])):.1f} deg apart in yaw" if abs(d[2]) > T.LOCALIZE_DISTINCT[1] else ""
    return (f"the scan matches the wall equally well at two base poses {' and '.join(w for w in (where, turn) if w)} "
            f"(residual {np.sqrt(cost_a) * 1000:.1f} and {np.sqrt(cost_b) * 1000:.1f} mm): the wall repeats within "
            "the odometry's uncertainty (`base_error`), like a regular corrugation, so the scan cannot tell which; "
            "scan a part of the wall that does not repeat (its edge or a feature in view) or stop the base closer "
            "to its plan")


def register(points_sensor: np.ndarray, model: WallModel, prior, sensor_pose=M.SENSOR_POSE, *,
             odometry=T.LOCALIZE_ODOMETRY, edges: bool = True) -> Localization:
    """The base pose (x, y, yaw) that lays scan ``points_sensor`` (n, 3) m (sensor frame) onto
    ``model``, starting from odometry's ``prior`` (3,) whose error has stds ``odometry`` (m, deg).

    1. The floor readings give the sensor's height and tilt (:func:`constraints.fit_floor`); the
       mount's z, roll and pitch are taken from them when the floor is seen.
    2. Point-to-plane ICP on the wall readings from the prior, checked against starts
       LOCALIZE_SEARCH_SIGMAS stds around it: two distinct poses fitting equally are refused.
    3. A direction the wall's shape leaves free is bracketed by the wall's edges
       (:func:`constraints.bracket_slide`, ``edges``); a bracket at most LOCALIZE_EDGE_WIDTH wide
       fixes it, else it keeps odometry's value (moved into the bracket if outside) and is
       reported unconstrained.

    Raises LocalizationError when fewer than LOCALIZE_MIN_POINTS points lie on the model, when
    the scan constrains fewer than two directions, when it matches two poses equally, or when
    the match lies farther from the prior than LOCALIZE_MAX_CORRECTION."""
    from .constraints import fit_floor

    started, cpu = time.perf_counter(), time.process_time()
    prior = np.asarray(prior, float).copy()
    raw = np.asarray(points_sensor, float).reshape(-1, 3)
    raw = raw[np.all(np.isfinite(raw), axis=1)]
    floor = fit_floor(raw, sensor_pose, pose_matrix)
    notes = []
    if floor is not None and (abs(floor.height - float(sensor_pose[2])) > T.LOCALIZE_FLOOR_TRUST[0]
                              or max(abs(floor.roll - float(sensor_pose[3])),
                                     abs(floor.pitch - float(sensor_pose[4]))) > T.LOCALIZE_FLOOR_TRUST[1]):
        notes.append(f"the level surface seen near the floor puts the sensor {floor.height:.3f} m high, roll "
                     f"{np.degrees(floor.roll):.1f} deg, pitch {np.degrees(floor.pitch):.1f} deg, far from the "
                     "declared mount: not used (check `sensor_pose`)")
        floor = None
    mount = floor.mount(sensor_pose) if floor is not None else tuple(float(v) for v in sensor_pose)
    q_all = _in_base(raw, mount)
    q = _thin(q_all[q_all[:, 2] > T.LOCALIZE_FLOOR_BAND], REGISTER_POINTS)
    if len(q) < T.LOCALIZE_MIN_POINTS:
        raise LocalizationError(f"the scan has {len(q)} readings above the floor (at least "
                                f"{T.LOCALIZE_MIN_POINTS} are needed): the sensor does not see the wall; check "
                                "the sensor pose (`sensor_pose`) and that the wall is in its field of view")
    match = _unique_match(q, model, prior, odometry)
    result = Localization(pose=match.pose.copy(), prior=prior, residual_rms=match.residual, points=len(q),
                          inliers=match.inliers, observability=match.rms, directions=match.vec,
                          constrained=match.ok.copy(), lever=match.lever, iterations=match.iterations,
                          floor=floor, mount=mount, fixed_by=["shape" if k else "" for k in match.ok], notes=notes)
    if edges and not match.ok.all():
        _fix_by_edges(result, match, _thin(q_all, EDGE_POINTS), model, odometry)
    result.time, result.cpu = time.perf_counter() - started, time.process_time() - cpu
    _check(result)
    return result


def _fix_by_edges(loc: Localization, match: _Match, q_all: np.ndarray, model: WallModel, odometry) -> None:
    """Bracket each direction the shape left free by the wall's edges (see :func:`register`), in place."""
    from .constraints import bracket_slide, near_boundary

    origin = np.asarray(loc.mount[:3], float)
    scale = np.array([1.0, 1.0, 1.0 / match.lever])
    span = T.LOCALIZE_SEARCH_SIGMAS * max(float(odometry[0]), match.lever * np.radians(float(odometry[1])), 1e-3)
    samples = model.boundary()
    far = float(np.linalg.norm(q_all - origin, axis=1).max()) + span
    for k in np.flatnonzero(~match.ok):
        u = match.vec[:, k] * scale                     # (x m, y m, yaw rad) per metre of slide
        X = base_matrix(loc.pose)
        local = (samples - X[:3, 3]) @ X[:3, :3]        # boundary samples in the base frame
        local = local[np.linalg.norm(local - origin, axis=1) <= far]
        reach = span * (np.hypot(u[0], u[1]) + abs(u[2]) * np.hypot(local[:, 0], local[:, 1]))   # (m,) per sample
        rays = near_boundary(origin, q_all, local, reach + T.LOCALIZE_EDGE_GATE)
        entry = {"direction": [float(v) for v in u], "lo": None, "hi": None, "fixed": False, "rays": int(rays.sum())}
        loc.edges.append(entry)
        if rays.sum() == 0:
            continue
        ends = q_all[rays]
        r, _n, near = model.match(_to_world(ends, loc.pose))
        wall = (ends[:, 2] > T.LOCALIZE_FLOOR_BAND) & (np.abs(r) < match.gate) & (near < match.gate + 2 * model.edge)
        base = loc.pose.copy()
        try:
            crop = wall_in_range(model.vertices, model.faces, base[None, :2], far + float(np.hypot(*origin[:2])))
            with Scanner(*crop, floor=False) as caster:
                lo, hi, lo_ok, hi_ok = bracket_slide(origin, ends, wall, caster.cast, base, u, span,
                                                     gate_b=max(match.gate, MIN_GATE))
        except SimulationError:
            loc.notes.append("the wall model in the sensor's range is too dense for the ray caster: its edges "
                             "were not used")
            continue
        entry.update(lo=float(lo) if lo_ok else None, hi=float(hi) if hi_ok else None)
        if lo_ok and hi_ok and hi - lo <= T.LOCALIZE_EDGE_WIDTH:
            loc.pose = base + 0.5 * (lo + hi) * u
            loc.constrained[k], loc.fixed_by[k], entry["fixed"] = True, "edge", True
        elif (lo_ok and lo > 0) or (hi_ok and hi < 0):    # odometry's value is excluded: the nearest allowed
            loc.pose = base + (lo if lo_ok and lo > 0 else hi) * u
            loc.notes.append("odometry's value along the free direction moved into the slides the wall's edge allows")


def _check(loc: Localization) -> None:
    """Refuse a registration that fixes fewer than two directions or strays from the prior."""
    if np.count_nonzero(loc.constrained) < 2:
        raise LocalizationError(f"the scan fixes only {np.count_nonzero(loc.constrained)} of the base's 3 degrees of "
                                f"freedom ({loc.describe_unconstrained()} leave the residual unchanged): it matches "
                                "many base poses equally, like a featureless plane seen edge-on; scan a part of "
                                "the wall with curvature or its edges in view")
    d = loc.pose - loc.prior
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    max_xy, max_yaw = T.LOCALIZE_MAX_CORRECTION
    if np.hypot(d[0], d[1]) > max_xy or abs(d[2]) > max_yaw:
        raise LocalizationError(f"the scan matches the wall {np.hypot(d[0], d[1]):.2f} m and "
                                f"{np.degrees(d[2]):.1f} deg from the planned base pose (more than {max_xy} m / "
                                f"{np.degrees(max_yaw):.0f} deg): a wrong match or a wrong `base`; check the scan")


def localize_scan(points_sensor: np.ndarray, plan, base: int, options=None, *, scanner_pose=M.SENSOR_POSE,
                  **overrides) -> Localization:
    """Register a real scan (n, 3) m in the sensor frame, captured at base visit ``base`` of
    ``plan`` (an ssk Plan; its model wall and planned pose are the model and the prior).
    options : :class:`~ssk_cli.sim.options.LocalizeOptions` (default: its defaults), ``overrides``
    replace single fields: the sensor is mounted at ``sensor_pose`` (x, y, z, roll, pitch, yaw)
    in the base frame, else at ``scanner_pose`` (the robot cell's); ``base_error`` (σ_xy m,
    σ_yaw deg) how far from the plan the base may stand (where other matches are sought)."""
    from ..errors import UsageError
    from .options import LocalizeOptions

    o = LocalizeOptions.of(options, **overrides)
    visits = len(plan.base_pose)
    if not 0 <= int(base) < visits:
        raise UsageError(f"`base` {base} is not a base visit of the plan (it has {visits}: 0..{visits - 1})")
    points = np.asarray(points_sensor, float).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    surface = plan.poses.surface
    sxy, syaw = o.base_error
    sensor_pose = o.mount(scanner_pose)
    return register(points, WallModel(surface.vertices, surface.faces), plan.base_pose[int(base)], sensor_pose,
                    odometry=(sxy, syaw))
