"""3-D coverage: which wall points a base pose (x, y, yaw, lift) reaches with the pen perpendicular.

The slab model (``plan.slab``, paper §VI) projects the wall onto the floor and covers it with
one coverage circle that must reach every height of a slab. Here a candidate base pose covers a
wall point when the arm's reach table (``robot.reach_table``) says the tip reaches it — at the
point's own height above the (lifted) mount, its own horizontal distance from the mount and with
the pen along the point's own −normal. A lift under the arm shifts the heights the arm reaches,
so a base pose is (x, y, yaw, lift). Candidates are sampled around the points still to cover;
the set cover (greedy or ILP, ``plan.setcover``) picks among them; the chosen poses are then
verified by exact IK by the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ReachError
from ..robot import reach_table as RT
from . import setcover

#: 3-D points closer than this (m) are merged in the universe; the grid doubles until at most
#: ``MAX_UNIVERSE`` points remain (every pose is still checked exactly afterwards)
UNIVERSE_GRID = 0.02
MAX_UNIVERSE = 20000
#: the wall around the drawing (universe "surface") is merged on a grid this many times coarser
#: than the drawing's poses: it only steers the cover to reach the whole wall (the table's own
#: step is 5 cm), while each pose answers for its own cell
WALL_GRID_FACTOR = 2
#: bases per block of :meth:`Coverage3D.coverage_of` (a job of its workers; bounds its memory)
COVERAGE_BLOCK = 32
#: lift positions are multiples of this step (m) inside the travel
LIFT_STEP = 0.05
#: a candidate's tip bearing from the wall normal, and its heading jitter (deg)
BEARING_SPREAD_DEG = 45.0
HEADING_JITTER_DEG = 30.0


@dataclass
class Coverage3D:
    """The 3-D coverage model: the reach table, its node margins and their per-cell minimum
    (``robot.reach_table.block_margin``), the lift positions (L,) m (``[0]`` without a lift),
    the base circle's radius (m), the remembered universe (see :meth:`targets`), the offsets
    (m) along the normal tested beside each point (:meth:`build`) and the (height, distance)
    cells reachable at some pen angle (``robot.reach_table.cell_reachable``)."""

    table: RT.ReachTable
    margin: np.ndarray
    block: np.ndarray
    lift_levels: np.ndarray
    base_radius: float
    universe: tuple | None = None
    offsets: tuple = ()
    cells: np.ndarray | None = None

    def __post_init__(self):
        if self.cells is None:
            self.cells = RT.cell_reachable(self.block)

    @classmethod
    def build(cls, table: RT.ReachTable, base_radius: float, lift: tuple[float, float] | None = None,
              offsets=()):
        """``offsets`` (m): a point counts as covered only when the tips that far along its
        normal (toward the robot; negative = into the wall) are reached too — the model-error
        margin and the pen-up hop that cover's IK check asks for (``plan.margin``)."""
        if lift is None:
            levels = np.zeros(1)
        else:
            lo, hi = lift
            count = int(math.floor((hi - lo) / LIFT_STEP + 1e-9)) + 1
            levels = np.unique(np.r_[lo + LIFT_STEP * np.arange(count), hi])
        margin = table.margin()
        return cls(table=table, margin=margin, block=RT.block_margin(margin), lift_levels=levels,
                   base_radius=float(base_radius), offsets=tuple(float(s) for s in offsets if s != 0))

    def band(self, elevation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (N,) m: heights reachable with pens of ``elevation`` (N,) rad, lift included."""
        t = self.table
        bands = np.array([t.height_band(e) for e in t.elevation])
        e = np.clip(np.round((elevation - t.elevation[0]) / (t.elevation[1] - t.elevation[0])), 0,
                    len(t.elevation) - 1).astype(np.int64)
        lo, hi = bands[e, 0], bands[e, 1]
        outside = (elevation < t.elevation[0] - 1e-9) | (elevation > t.elevation[-1] + 1e-9)
        lo, hi = np.where(outside, np.inf, lo), np.where(outside, -np.inf, hi)
        return lo + self.lift_levels.min(), hi + self.lift_levels.max()

    def covers(self, points: np.ndarray, pen_axes: np.ndarray, bases: np.ndarray,
               owner: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ok, margin) (N,) for points (N, 3) with pen axes (N, 3) from bases (x, y, yaw, lift):
        (4,) one for all, (N, 4) one each, or (K, 4) with ``owner`` (N,) the base of each point;
        the margin in table grid steps. The points' tips ``offsets`` m along the normal must be
        reached too."""
        bases = np.asarray(bases, dtype=float).reshape(-1, 4)
        if owner is None:
            owner = np.zeros(len(points), np.int64) if len(bases) == 1 else np.arange(len(points))
        mx, my = RT.mount_position(bases[:, :3], self.table.mount)
        mount_xy = np.column_stack([mx, my])[owner]
        heading = np.column_stack([np.cos(bases[:, 2]), np.sin(bases[:, 2])])[owner]
        lift = bases[owner, 3]
        d = np.hypot(points[:, 0] - mount_xy[:, 0], points[:, 1] - mount_xy[:, 1])
        ok = RT.maybe_reachable(self.table, self.cells, points[:, 2] - lift, d)
        worst = np.full(len(points), np.inf)
        beta = np.zeros(len(points))
        for s in (0.0, *self.offsets):  # the tip s m out along the normal, only where still ok
            sel = np.flatnonzero(ok)
            ax = pen_axes[sel]
            if s == 0.0:
                beta[sel] = RT.pen_elevation(ax)
            coords = RT.tip_coordinates(points[sel] - s * ax, ax, mount_xy[sel], heading[sel], lift[sel], beta[sel])
            o, m = RT.lookup(self.table, self.block, *coords)
            ok[sel] &= o
            worst[sel] = np.minimum(worst[sel], m)
        return ok, np.where(ok, worst, 0.0)

    def coverage_of(self, points, normals, bases: np.ndarray, centres=None, chunk: int = 2_000_000,
                    sparse: bool = False, block: int | None = None, workers: int = 1):
        """(N, J) bool coverage and (N, J) float32 margin (table grid steps; 0 where not covered)
        of every point (N, 3) with its surface normal (N, 3) (the pen along −normal) from every
        base (J, 4); ``centres`` is not used. ``sparse``: the margin as a ``scipy.sparse`` CSR
        matrix holding the covered pairs only (a facade's dense margin is GBs).

        Only the (point, base) pairs whose floor distance to the base's mount is within the
        table's farthest distance (and whose height lies in the lifted band) are tested — the
        points sorted by x, ``block`` (default :data:`COVERAGE_BLOCK`) bases at a time (bounded memory; the blocks on ``workers``
        processes, :func:`ssk_cli.workers.process_map`) —, so the work grows with the pairs
        that can cover (each point meets the few bases around it), not with N × J; the test of
        each pair is :meth:`covers` exactly, so the result equals the dense one for any blocks
        and workers."""
        import scipy.sparse as sp

        points, normals = self.representatives(np.asarray(points, dtype=float), np.asarray(normals, dtype=float))
        bases = np.asarray(bases, dtype=float).reshape(-1, 4)
        n, j = len(points), len(bases)
        ok = np.zeros((n, j), dtype=bool)
        block = COVERAGE_BLOCK if block is None else block
        parts = _covered_pairs(self, points, normals, bases, block, chunk, workers) if n and j else []
        if parts:
            r, o, m = (np.concatenate(v) for v in zip(*parts))
        else:
            r, o, m = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.float32)
        ok[r, o] = True
        if sparse:
            return ok, sp.csr_matrix((m, (r, o)), shape=(n, j), dtype=np.float32)
        marg = np.zeros((n, j), dtype=np.float32)
        marg[r, o] = m
        return ok, marg

    def targets(self, points: np.ndarray, normals: np.ndarray, remember: bool = False, coarse=None):
        """The universe: points (n, 3) merged on a 3-D grid; returns (points, normals, grid m).
        ``coarse`` (n,) bool marks points (the wall around the drawing, not its poses) merged on
        a grid :data:`WALL_GRID_FACTOR` times coarser; they follow the others in the result.
        ``remember``: later coverage queries of points in a cell of the fine grid answer for the
        cell's representative, so a pose is covered exactly when its universe point is."""
        points, normals = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
        coarse = np.zeros(len(points), bool) if coarse is None else np.asarray(coarse, bool)
        pts, nrm, grid = dedupe_3d(points[~coarse], normals[~coarse])
        if remember:
            self.universe = (np.round(pts / grid).astype(np.int64), pts, nrm, grid)
        if coarse.any():
            wall_pts, wall_n, _ = dedupe_3d(points[coarse], normals[coarse], max(MAX_UNIVERSE - len(pts), 1),
                                            WALL_GRID_FACTOR * grid)
            pts, nrm = np.vstack([pts, wall_pts]), np.vstack([nrm, wall_n])
        return pts, nrm, grid

    def rows_of(self, points: np.ndarray) -> np.ndarray:
        """(N,) index of each point's cell in the remembered universe, −1 where none."""
        keys, _, _, grid = self.universe
        return find_rows(keys, np.round(np.asarray(points, dtype=float) / grid).astype(np.int64))

    def representatives(self, points: np.ndarray, normals: np.ndarray):
        """Each point (N, 3) replaced by its remembered universe point (and normal) when it has one."""
        if self.universe is None:
            return points, normals
        _, pts, nrm, _ = self.universe
        rows = self.rows_of(points)
        hit = rows >= 0
        out_p, out_n = points.copy(), normals.copy()
        out_p[hit], out_n[hit] = pts[rows[hit]], nrm[rows[hit]]
        return out_p, out_n

    def candidates(self, targets, normals, wall_tree, count, rng):
        return candidates_covering(self, targets, normals, wall_tree, count, rng)

    def nothing_reached(self) -> str:
        lo, hi = self.band(np.zeros(1))
        return (f"no collision-free base pose reaches any point of the wall with the pen perpendicular "
                f"(the arm reaches heights {lo[0]:.2f}..{hi[0]:.2f} m on a vertical wall, from "
                f"{self.base_radius:.2f} m away at the closest); check the wall and the reach map")


def packed_keys(keys: np.ndarray, *others: np.ndarray):
    """Rows of int grid keys (n, k) (and of ``others`` (m, k)) packed into one int64 each, the
    same row giving the same number (each column offset by its minimum over all, 63 // k bits
    per column; None when a column's range needs more)."""
    keys = np.asarray(keys, dtype=np.int64)
    allk = [keys, *[np.asarray(o, dtype=np.int64) for o in others]]
    lo = np.min([a.min(axis=0) for a in allk if len(a)], axis=0) if any(len(a) for a in allk) else 0
    hi = np.max([a.max(axis=0) for a in allk if len(a)], axis=0) if any(len(a) for a in allk) else 0
    bits = 63 // keys.shape[1]
    if np.any(np.asarray(hi) - np.asarray(lo) >= (1 << bits)):
        return None
    out = []
    for a in allk:
        v = np.zeros(len(a), dtype=np.int64)
        for c in range(keys.shape[1]):
            v = (v << bits) | (a[:, c] - lo[c])
        out.append(v)
    return out


def find_rows(keys: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Row of ``keys`` (n, k) int equal to each row of ``queries`` (m, k) int; −1 where none."""
    if len(keys) == 0:
        return np.full(len(queries), -1, dtype=np.int64)
    packed = packed_keys(keys, queries) if len(queries) else None
    if packed is not None:
        kv, qv = packed
    else:
        view = np.dtype([(f"c{i}", np.int64) for i in range(keys.shape[1])])
        kv = np.ascontiguousarray(keys, dtype=np.int64).view(view).ravel()
        qv = np.ascontiguousarray(queries, dtype=np.int64).view(view).ravel()
    order = np.argsort(kv)
    pos = np.clip(np.searchsorted(kv[order], qv), 0, len(kv) - 1)
    found = kv[order][pos] == qv
    return np.where(found, order[pos], -1)


#: what the coverage blocks' workers read (set before they fork; never pickled)
_BLOCKS: dict = {}


def _block_pairs(span) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The covered (point, base) pairs of bases ``span`` = (first, end) of the inherited job:
    rows (M,), bases (M,) int64 and margins (M,) float32 (:meth:`Coverage3D.covers`)."""
    model, points, normals, bases, order, chunk = (_BLOCKS[k] for k in ("model", "points", "normals", "bases",
                                                                         "order", "chunk"))
    rows, owner = pairs_in_reach(model, points, bases[span[0]:span[1]], order=order)
    owner += span[0]
    out = ([], [], [])
    for s in range(0, len(rows), chunk):
        r, o = rows[s:s + chunk], owner[s:s + chunk]
        good, m = model.covers(points[r], -normals[r], bases, o)
        for acc, v in zip(out, (r[good], o[good], m[good].astype(np.float32))):
            acc.append(v)
    return tuple(np.concatenate(v) if v else np.zeros(0, t) for v, t in zip(out, (np.int64, np.int64, np.float32)))


def _covered_pairs(model: Coverage3D, points, normals, bases, block: int, chunk: int, workers: int) -> list:
    """:func:`_block_pairs` of every ``block`` bases, in order, on ``workers`` processes."""
    from .. import workers as W

    spans = [(b0, min(b0 + block, len(bases))) for b0 in range(0, len(bases), block)]
    return W.forked_map(_block_pairs, spans, workers, _BLOCKS, model=model, points=points, normals=normals,
                        bases=bases, chunk=chunk, order=np.argsort(points[:, 0], kind="stable"))


def pairs_in_reach(model: Coverage3D, points: np.ndarray, bases: np.ndarray,
                   order: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The (point, base) pairs worth testing: points (N, 3) within the table's farthest floor
    distance (+ one distance step) of each base's (J, 4) mount, at heights inside that base's
    lifted table. Returns (rows (M,), owner (M,)) int64, grouped by base. The points sorted by x
    (``order``, their stable argsort by x, when the caller has it), each base tests the band of x
    within reach: O(N log N + J·band). The offsets' tips may lie that much farther: the radius grows by the largest."""
    t = model.table
    mx, my = RT.mount_position(bases[:, :3], t.mount)
    radius = float(t.max_distance) + float(t.distance[1] - t.distance[0]) + max((abs(o) for o in model.offsets), default=0.0)
    order = np.argsort(points[:, 0], kind="stable") if order is None else order
    xs, ys = points[order, 0], points[order, 1]
    lo, hi = np.searchsorted(xs, mx - radius), np.searchsorted(xs, mx + radius, side="right")
    rows, owner = [], []
    for k in range(len(bases)):
        cand = np.arange(lo[k], hi[k])
        near = cand[(xs[cand] - mx[k]) ** 2 + (ys[cand] - my[k]) ** 2 <= radius * radius]
        rows.append(np.sort(order[near]))
        owner.append(np.full(len(near), k, dtype=np.int64))
    rows, owner = np.concatenate(rows).astype(np.int64), np.concatenate(owner)
    z_rel = points[rows, 2] - bases[owner, 3]
    keep = (z_rel >= t.z[0] - 1e-9) & (z_rel <= t.z[-1] + 1e-9)
    return rows[keep], owner[keep]


def check_reachable(model: Coverage3D, positions: np.ndarray, normals: np.ndarray, lift) -> None:
    """ReachError naming the poses no base pose can reach at their height, and the band it can."""
    axes = -np.asarray(normals, dtype=float)
    beta = np.arctan2(axes[:, 2], np.hypot(axes[:, 0], axes[:, 1]))
    lo, hi = model.band(beta)
    z = positions[:, 2]
    bad = (z < lo - 1e-9) | (z > hi + 1e-9)
    if not np.any(bad):
        return
    flat_lo, flat_hi = model.band(np.zeros(1))
    where = positions[bad]
    lift_text = "" if lift is None else f" with the lift at {lift[0]:g}..{lift[1]:g} m"
    advice = "place the drawing inside that band" + ("" if lift is not None else
                                                      ", or give the arm a lift with `lift` 0,ZMAX")
    above = int(np.count_nonzero(z[bad] > hi[bad]))
    raise ReachError(
        f"{int(bad.sum())} of {len(z)} poses are out of the arm's reach with the pen perpendicular "
        f"({above} above, {int(bad.sum()) - above} below; heights {where[:, 2].min():.2f}..{where[:, 2].max():.2f} m, "
        f"x {where[:, 0].min():.2f}..{where[:, 0].max():.2f} m, y {where[:, 1].min():.2f}..{where[:, 1].max():.2f} m): "
        f"on a vertical wall it reaches heights {flat_lo[0]:.2f}..{flat_hi[0]:.2f} m{lift_text}; {advice}")


def dedupe_3d(points: np.ndarray, normals: np.ndarray, max_points: int = MAX_UNIVERSE,
              grid: float = UNIVERSE_GRID) -> tuple[np.ndarray, np.ndarray, float]:
    """Points (n, 3) merged on a 3-D grid (m), doubled until at most ``max_points`` remain;
    returns (points (m, 3), unit mean normals (m, 3), grid used)."""
    while True:
        keys = np.round(points / grid).astype(np.int64)
        packed = packed_keys(keys) if len(keys) else None
        _, first, inverse = (np.unique(packed[0], return_index=True, return_inverse=True) if packed is not None
                             else np.unique(keys, axis=0, return_index=True, return_inverse=True))
        if len(first) <= max_points:
            break
        grid *= 2
    summed = np.zeros((len(first), 3))
    np.add.at(summed, inverse.ravel(), normals)
    norm = np.linalg.norm(summed, axis=1, keepdims=True)
    fallback = normals[first]
    summed = np.where(norm > 1e-9, summed / np.maximum(norm, 1e-12), fallback)
    return points[first], summed, grid


# ----------------------------------------------------------------------------------------
@dataclass
class Candidates3D:
    """base (K, 4) = (x, y, yaw, lift); centre (K, 2) the mean of the covered points' (x, y);
    members: K int arrays, the universe indices each covers."""

    base: np.ndarray
    centre: np.ndarray
    members: list

    def extend(self, other: "Candidates3D") -> "Candidates3D":
        return Candidates3D(np.vstack([self.base, other.base]), np.vstack([self.centre, other.centre]),
                            self.members + other.members)


def _seed_lifts(model: Coverage3D, z: np.ndarray, lo: np.ndarray, hi: np.ndarray, rng) -> np.ndarray:
    """A lift level per seed point (K,) m: the point at the bottom, the top or anywhere of the
    band the arm reaches (lo, hi are the band's ends on the stock mount)."""
    levels = model.lift_levels
    if len(levels) == 1:
        return np.full(len(z), levels[0])
    mode = rng.integers(3, size=len(z))
    want = np.where(mode == 0, z - lo - rng.uniform(0, 0.1, len(z)),
                    np.where(mode == 1, z - hi + rng.uniform(0, 0.1, len(z)), z - rng.uniform(lo, hi)))
    idx = np.clip(np.round((want - levels[0]) / LIFT_STEP), 0, len(levels) - 1).astype(np.int64)
    return levels[idx]


def _seed_distances(model: Coverage3D, z_rel: np.ndarray, beta: np.ndarray, rng) -> np.ndarray:
    """A random reachable horizontal distance (K,) m for tips at heights ``z_rel`` (stock mount)
    with pen elevation ``beta``, pen straight out; NaN where none."""
    t = model.table
    zi = np.clip(np.round((z_rel - t.z[0]) / (t.z[1] - t.z[0])), 0, len(t.z) - 1).astype(np.int64)
    ei = np.clip(np.round((beta - t.elevation[0]) / (t.elevation[1] - t.elevation[0])), 0,
                 len(t.elevation) - 1).astype(np.int64)
    p0 = int(np.argmin(np.abs(t.azimuth)))
    rows = (model.margin[zi, :, p0, ei] > 0) & (t.distance[None] >= model.base_radius * 0.5)
    counts = rows.sum(axis=1)
    pick = np.floor(rng.random(len(z_rel)) * np.maximum(counts, 1)).astype(np.int64)
    order = np.cumsum(rows, axis=1) - 1
    hit = (order == pick[:, None]) & rows
    col = np.argmax(hit, axis=1)
    return np.where(counts > 0, t.distance[col] + rng.uniform(-0.5, 0.5, len(z_rel)) * (t.distance[1] - t.distance[0]),
                    np.nan)


def sample_candidates(model: Coverage3D, points: np.ndarray, normals: np.ndarray, wall_tree, count: int,
                      rng: np.random.Generator, *, seeds: np.ndarray | None = None) -> Candidates3D:
    """``count`` random base poses, each built around a seed point (drawn from ``seeds``, indices
    into ``points``, when given): the lift puts it inside the arm's band, the mount stands a
    reachable distance in front of it within ±BEARING_SPREAD_DEG of its normal, the heading
    faces the wall within ±HEADING_JITTER_DEG. Poses whose base circle holds a wall point
    (``wall_tree``: cKDTree of the wall's floor-plane samples) are dropped.

    points : (n, 3) universe, m; normals : (n, 3) unit, toward the robot.
    """

    pool = np.arange(len(points)) if seeds is None else np.asarray(seeds)
    pick = pool[rng.integers(len(pool), size=count)]
    p, n = points[pick], normals[pick]
    nh = n[:, :2].copy()
    norm = np.linalg.norm(nh, axis=1)
    rand = rng.uniform(0, 2 * math.pi, count)
    nh = np.where(norm[:, None] > 1e-6, nh / np.maximum(norm, 1e-12)[:, None],
                  np.column_stack([np.cos(rand), np.sin(rand)]))
    beta = np.arctan2(-n[:, 2], np.hypot(n[:, 0], n[:, 1]))
    t = model.table
    bands = np.array([t.height_band(e) for e in t.elevation])
    ei = np.clip(np.round((beta - t.elevation[0]) / (t.elevation[1] - t.elevation[0])), 0,
                 len(t.elevation) - 1).astype(np.int64)
    lift = _seed_lifts(model, p[:, 2], bands[ei, 0], bands[ei, 1], rng)
    dist = _seed_distances(model, p[:, 2] - lift, beta, rng)
    phi = np.radians(rng.uniform(-BEARING_SPREAD_DEG, BEARING_SPREAD_DEG, count))
    c, s = np.cos(phi), np.sin(phi)
    out = np.column_stack([c * nh[:, 0] - s * nh[:, 1], s * nh[:, 0] + c * nh[:, 1]])
    mount_xy = p[:, :2] + dist[:, None] * out
    yaw = np.arctan2(-nh[:, 1], -nh[:, 0]) + np.radians(rng.uniform(-HEADING_JITTER_DEG, HEADING_JITTER_DEG, count))
    cy, sy = np.cos(yaw), np.sin(yaw)
    m = t.mount
    base_xy = mount_xy - np.column_stack([cy * m[0] - sy * m[1], sy * m[0] + cy * m[1]])
    alive = np.isfinite(dist)
    alive[alive] = wall_tree.query(base_xy[alive], k=1)[0] >= model.base_radius
    keep = np.flatnonzero(alive)
    if keep.size == 0:
        return Candidates3D(np.zeros((0, 4)), np.zeros((0, 2)), [])
    bases = np.column_stack([base_xy[keep], yaw[keep], lift[keep]])
    rows, owner = _pairs_near(points[:, :2], mount_xy[keep], t.max_distance + 0.05)
    ok, _ = model.covers(points[rows], -normals[rows], bases, owner)
    return _collect(bases, points, rows[ok], owner[ok])


def _pairs_near(xy: np.ndarray, centres: np.ndarray, radius: float, chunk: int = 1_000_000):
    """Every (point, centre) pair within ``radius`` m in the floor plane, points ``xy`` (n, 2)
    and centres (K, 2): point rows (M,) ascending within each centre, and their centre (M,)
    non-decreasing. Dense distances in blocks of at most ``chunk`` pairs (bounded memory)."""
    rows, owner = [], []
    per = max(1, chunk // max(len(xy), 1))
    for s in range(0, len(centres), per):
        c = centres[s:s + per]
        d2 = (c[:, None, 0] - xy[None, :, 0]) ** 2 + (c[:, None, 1] - xy[None, :, 1]) ** 2
        k, i = np.nonzero(d2 <= radius * radius)
        rows.append(i)
        owner.append(k + s)
    if not rows:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(rows).astype(np.int64), np.concatenate(owner).astype(np.int64)


def _collect(bases: np.ndarray, points: np.ndarray, rows: np.ndarray, owner: np.ndarray) -> Candidates3D:
    """The candidates ``bases`` (K, 4) that cover something: covered point ``rows`` (M,) of
    ``owner`` (M,) non-decreasing, sorted within each owner; centre = the covered points' mean (x, y)."""
    count = np.bincount(owner, minlength=len(bases))
    live = np.flatnonzero(count)
    if live.size == 0:
        return Candidates3D(np.zeros((0, 4)), np.zeros((0, 2)), [])
    centre = np.column_stack([np.bincount(owner, points[rows, a], minlength=len(bases)) for a in (0, 1)])
    members = np.split(rows, np.cumsum(count)[:-1])
    return Candidates3D(bases[live], centre[live] / count[live, None], [members[k] for k in live])


def candidates_covering(model: Coverage3D, points, normals, wall_tree, count: int, rng, *,
                        max_rounds: int = 12) -> tuple[Candidates3D, np.ndarray]:
    """``count`` candidates, then more around the still-uncovered points until every point is
    covered or ``max_rounds`` rounds pass. Returns (candidates, uncovered point indices).

    With a lift whose travel holds the stock mount (level 0), the stock-mount candidates come
    first, drawn as a plan without a lift draws them (same ``rng`` stream), and the lifted ones
    are added: the set cover then picks from a superset of the lift-less plan's first round, so
    a lift never costs base poses that the stock mount would not."""
    def sampler(m):
        return lambda k, seeds: sample_candidates(m, points, normals, wall_tree, k, rng, seeds=seeds)

    def until_covered(m):
        return setcover.sample_until_covered(sampler(m), Candidates3D.extend, len(points), count,
                                             max_rounds=max_rounds, cap=4 * count)

    levels = model.lift_levels
    if len(levels) == 1 or not np.any(np.abs(levels) < 1e-9):
        return until_covered(model)
    stock, stock_missing = until_covered(replace(model, lift_levels=np.zeros(1)))
    lifted, lifted_missing = until_covered(model)
    return stock.extend(lifted), np.intersect1d(stock_missing, lifted_missing)
