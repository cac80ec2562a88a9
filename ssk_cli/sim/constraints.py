"""What a wall scan holds beyond the wall's shape: the floor and the wall's edges.

The point-to-plane registration (sim/localize) fixes what the wall's *shape* constrains. Two
more things in a scan fix more:

- **The floor.** Readings on the floor (z = 0 in the world; the base stands on it) give the
  sensor's height and tilt above it: the floor plane seen in the sensor frame has normal
  n = R(mount)ᵀ e_z = (−sin pitch, cos pitch sin roll, cos pitch cos roll) and lies ``height``
  below the sensor. :func:`fit_floor` measures them, so a mount that sits a centimetre lower or a
  degree more pitched than declared (or a base tilted on its wheels) does not bias the
  registration. The floor fixes nothing of the base's (x, y, yaw): its normal is vertical. The
  wall–floor line is where the wall's own points meet the floor; for a straight wall it runs
  along the slide the wall leaves free and so cannot fix it either.
- **The wall's edges.** A plane seen face-on leaves sliding along it free, unless the scan sees
  where the wall ends. Each reading is a ray from the sensor: a ray that hit the wall says the
  model's wall is there along it (within ``gate_b``); a ray that went past the wall's end (it
  hit the floor behind the wall, farther than the model's wall along that ray by more than
  ``gate_a``) says the model's wall is *not* there. :func:`bracket_slide` slides the base along
  the free direction and counts the rays that disagree with the model; the slides with fewest
  disagreements form a bracket [lo, hi]. Rays are used, not points: a reading's range noise does
  not move its ray, and the many rows of rays cross the edge at many phases, so the bracket is far
  narrower than the ray spacing. A bracket open on one side (the end seen but nothing past it,
  or no end in view) does not fix the slide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import tolerances as T

EDGE_STEP = 0.01           # m, coarse step of the slide search (finer than any feature it must not skip)
EDGE_BISECTIONS = 14       # halvings of a coarse step at each change of a ray (0.01 / 2^14 ≈ 0.6 µm)
EDGE_SAMPLE = 0.01         # m, spacing of the samples along the model's boundary edges
FLOOR_POINTS = 20000       # floor candidates fitted at most (an even stride through more)


@dataclass(frozen=True)
class Floor:
    """The floor as the scan saw it: ``height`` m of the sensor above it, ``roll``, ``pitch``
    rad of the sensor (its mount's, with the base's tilt), ``points`` floor readings, ``rms`` m
    their distance from the fitted plane."""

    height: float
    roll: float
    pitch: float
    points: int
    rms: float

    def mount(self, declared) -> tuple:
        """The declared mount (x, y, z, roll, pitch, yaw) with z, roll and pitch as measured."""
        x, y, _z, _r, _p, yaw = (float(v) for v in declared)
        return (x, y, self.height, self.roll, self.pitch, yaw)


def _horizontal(points: np.ndarray, up: np.ndarray, neighbors: int = 10) -> np.ndarray:
    """Which of points (n, 3) lie on a locally level patch: the normal of their ``neighbours``
    nearest readings within LOCALIZE_FLOOR_LEVEL of ``up`` (3,). The wall's foot and the corner
    where it meets the floor drop out. Bool (n,)."""
    from scipy.spatial import cKDTree

    if len(points) <= neighbors:
        return np.zeros(len(points), bool)
    _, idx = cKDTree(points).query(points, neighbors)
    patch = points[idx] - points[idx].mean(axis=1, keepdims=True)          # (n, k, 3)
    _, vec = np.linalg.eigh(np.einsum("nki,nkj->nij", patch, patch))
    return np.abs(vec[:, :, 0] @ up) > np.cos(np.radians(T.LOCALIZE_FLOOR_LEVEL))


def fit_floor(points_sensor: np.ndarray, declared, rotation_of) -> Floor | None:
    """The floor plane in scan ``points_sensor`` (n, 3) m (sensor frame), or None when fewer
    than LOCALIZE_FLOOR_MIN readings lie on it or they cover a strip narrower than
    LOCALIZE_FLOOR_SPREAD (RMS) in either direction. Candidates are the readings below
    LOCALIZE_FLOOR_BAND through the ``declared`` mount (``rotation_of(mount)`` its 4×4 matrix)
    on a locally level patch; a least-squares plane through them is refitted on the readings
    within three robust sigmas of it. The measured height and tilt are blended with the declared
    ones by their variances (the mount's calibration LOCALIZE_MOUNT_SIGMA against the fit's own
    error), so a small patch of floor does not undo a good calibration."""
    X = rotation_of(declared)
    up = X[2, :3]
    z = points_sensor @ up + X[2, 3]
    cand = points_sensor[np.abs(z) < T.LOCALIZE_FLOOR_BAND]
    cand = cand[::max(1, int(np.ceil(len(cand) / FLOOR_POINTS)))]          # bounded memory on a dense scan
    cand = cand[_horizontal(cand, up)]
    for _ in range(3):
        if len(cand) < T.LOCALIZE_FLOOR_MIN:
            return None
        centre = cand.mean(axis=0)
        _, sv, vt = np.linalg.svd(cand - centre, full_matrices=False)
        if sv[1] / np.sqrt(len(cand)) < T.LOCALIZE_FLOOR_SPREAD:
            return None                                      # a strip of floor: its tilt across the strip is unknown
        normal = vt[2] * np.sign(vt[2] @ up)                 # pointing up, as the declared floor normal
        offset = -float(normal @ centre)
        d = cand @ normal + offset
        robust = 1.4826 * float(np.median(np.abs(d)))
        cand = cand[np.abs(d) < max(3.0 * robust, 1e-4)]
    d = cand @ normal + offset
    rms = float(np.sqrt(np.mean(d ** 2)))
    tilt_sd = rms / sv[1]                                    # rad, the worse-determined tilt of the fit
    height_sd = rms / np.sqrt(len(cand))
    fit = np.array([offset, np.arctan2(normal[1], normal[2]), np.arcsin(np.clip(-normal[0], -1.0, 1.0))])
    prior = np.array([float(declared[2]), float(declared[3]), float(declared[4])])
    var_prior = np.array([T.LOCALIZE_MOUNT_SIGMA[0] ** 2, T.LOCALIZE_MOUNT_SIGMA[1] ** 2, T.LOCALIZE_MOUNT_SIGMA[1] ** 2])
    var_fit = np.array([height_sd ** 2, tilt_sd ** 2, tilt_sd ** 2])
    h, roll, pitch = prior + var_prior / (var_prior + var_fit) * (fit - prior)
    return Floor(height=float(h), roll=float(roll), pitch=float(pitch), points=len(cand), rms=rms)


def boundary_samples(vertices: np.ndarray, faces: np.ndarray, spacing: float = EDGE_SAMPLE) -> np.ndarray:
    """Points (m, 3) every ``spacing`` m along the mesh's boundary edges (edges of one face),
    those on the floor (the wall's foot, below LOCALIZE_FLOOR_BAND) left out: there the wall meets
    the floor and a ray sees no edge."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1).astype(np.int64)
    key, count = np.unique(e[:, 0] * len(vertices) + e[:, 1], return_counts=True)   # 1-D keys: fast
    b = np.column_stack([key // len(vertices), key % len(vertices)])[count == 1]
    a, c = vertices[b[:, 0]], vertices[b[:, 1]]
    b = b[(a[:, 2] > T.LOCALIZE_FLOOR_BAND) | (c[:, 2] > T.LOCALIZE_FLOOR_BAND)]
    a, c = vertices[b[:, 0]], vertices[b[:, 1]]
    if not len(a):
        return np.zeros((0, 3))
    k = np.maximum(1, np.ceil(np.linalg.norm(c - a, axis=1) / spacing)).astype(int)
    t = np.concatenate([np.arange(n + 1) / n for n in k])
    owner = np.repeat(np.arange(len(a)), k + 1)
    return a[owner] + t[:, None] * (c - a)[owner]


def near_boundary(origin: np.ndarray, ends: np.ndarray, samples: np.ndarray, reach) -> np.ndarray:
    """Which rays (origin (3,) → ends (n, 3), one frame) pass within ``reach`` m (a number or one
    per sample (m,)) of any boundary sample (m, 3) before their end: the rays a slide that moves
    each sample at most its ``reach`` can turn from wall to past-the-edge or back. Bool (n,)."""
    from scipy.spatial import cKDTree

    if not len(samples) or not len(ends):
        return np.zeros(len(ends), bool)
    rng = np.linalg.norm(ends - origin, axis=1)
    dirs = (ends - origin) / np.maximum(rng, 1e-12)[:, None]
    rel = samples - origin
    dist = np.linalg.norm(rel, axis=1)
    reach = np.broadcast_to(np.asarray(reach, float), dist.shape)
    keep = dist > reach
    if not keep.any():
        return np.ones(len(ends), bool)                # the sensor itself is within reach of an edge
    rel, dist, reach = rel[keep], dist[keep], reach[keep]
    chord = 2.0 * np.sin(np.arcsin(np.minimum(reach / dist, 1.0)) / 2) + 1e-9   # cone of half-angle asin(reach/d)
    out = np.zeros(len(ends), bool)
    for d, r, hits in zip(dist, reach, cKDTree(dirs).query_ball_point(rel / dist[:, None], chord)):
        hits = np.asarray(hits, np.int64)
        out[hits[rng[hits] >= d - r]] = True
    return out


def _world_rays(origin: np.ndarray, dirs: np.ndarray, base: np.ndarray, u: np.ndarray, s: np.ndarray):
    """Origins (n, 3) and directions (n, 3) in the world of base-frame rays (origin (3,), dirs (n, 3))
    with the base at ``base`` + s·u (s (n,) m, one slide per ray)."""
    pose = base[None, :] + s[:, None] * u[None, :]
    c, sn = np.cos(pose[:, 2]), np.sin(pose[:, 2])

    def rotate(v):
        return np.column_stack([c * v[..., 0] - sn * v[..., 1], sn * v[..., 0] + c * v[..., 1],
                                np.broadcast_to(v[..., 2], c.shape)])

    o = rotate(np.broadcast_to(origin, dirs.shape)) + np.column_stack([pose[:, :2], np.zeros(len(pose))])
    return o, rotate(dirs)


def _agree(rays, cast, base, u, s: np.ndarray, wall: np.ndarray, gate_a: float, gate_b: float) -> np.ndarray:
    """Which rays (n,) agree with the model wall with the base slid s (n,) m: not a reading well
    beyond the model's wall (the wall would have blocked it), and not a wall reading where the
    model has no wall or a wall at another range."""
    origin, dirs, rng = rays
    if not len(dirs):
        return np.zeros(0, bool)
    o, d = _world_rays(origin, dirs, base, u, s)
    model = cast(o, d, float(rng.max()) + 1.0)
    model = np.where(np.isfinite(model), model, np.inf)
    blocked = rng > model + gate_a
    off = wall & ~(np.abs(rng - model) <= gate_b)
    return ~(blocked | off)


def bracket_slide(origin: np.ndarray, ends: np.ndarray, wall: np.ndarray, cast, base, u, span: float,
                  gate_a: float = T.LOCALIZE_EDGE_GATE, gate_b: float = 0.004) -> tuple[float, float, bool, bool]:
    """The slides s ∈ [−span, span] (m along the unit free direction ``u`` (3,) in (x m, y m,
    yaw rad)) of the base from ``base`` (3,) that the rays (sensor ``origin`` (3,) and readings
    ``ends`` (n, 3) in the base frame; ``wall`` (n,) bool the readings registered to the wall)
    agree with best. ``cast(origins, dirs, max_range)`` ray-casts the model wall in the world
    (NaN = no hit). Each ray's agreement is found on a grid of EDGE_STEP and its changes bisected
    to EDGE_BISECTIONS, so the count of disagreeing rays is known exactly between them. Returns
    (lo, hi, lo_bounded, hi_bounded): the run of fewest disagreements containing (or nearest to)
    s = 0; an end is unbounded when the run reaches ±span."""
    base, u = np.asarray(base, float), np.asarray(u, float)
    rng = np.linalg.norm(ends - origin, axis=1)
    rays = (origin, (ends - origin) / np.maximum(rng, 1e-12)[:, None], rng)
    n = len(ends)
    grid = np.linspace(-span, span, 2 * int(np.ceil(span / EDGE_STEP)) + 1)
    status = np.array([_agree(rays, cast, base, u, np.full(n, s), wall, gate_a, gate_b) for s in grid])  # (G, n)
    g, i = np.nonzero(status[1:] != status[:-1])       # ray i changes between grid[g] and grid[g + 1]
    lo_s, hi_s = grid[g], grid[g + 1]
    sub = (origin, rays[1][i], rng[i])
    for _ in range(EDGE_BISECTIONS):
        mid = 0.5 * (lo_s + hi_s)
        same = _agree(sub, cast, base, u, mid, wall[i], gate_a, gate_b) == status[g, i]
        lo_s, hi_s = np.where(same, mid, lo_s), np.where(same, hi_s, mid)
    flips = 0.5 * (lo_s + hi_s)
    cuts = np.unique(np.concatenate([grid, flips]))
    probe = 0.5 * (cuts[1:] + cuts[:-1])                # one point inside each piece of constant agreement
    cell = np.clip(np.searchsorted(grid, probe) - 1, 0, len(grid) - 2)
    agree = status[cell]                                # (K, n) before any flip inside the cell
    after = flips[None, :] <= probe[:, None]            # (K, flips): the probe is past this flip
    inside = cell[:, None] == g[None, :]
    for k_flip in range(len(flips)):                    # flips are few; apply each to the probes past it
        hit = inside[:, k_flip] & after[:, k_flip]
        agree[hit, i[k_flip]] = status[g[k_flip] + 1, i[k_flip]]
    count = n - agree.sum(axis=1)
    best = count == count.min()
    k = int(np.argmin(np.where(best, np.abs(probe), np.inf)))
    lo_k, hi_k = k, k
    while lo_k > 0 and best[lo_k - 1]:
        lo_k -= 1
    while hi_k < len(probe) - 1 and best[hi_k + 1]:
        hi_k += 1
    return float(cuts[lo_k]), float(cuts[hi_k + 1]), lo_k > 0, hi_k < len(probe) - 1
