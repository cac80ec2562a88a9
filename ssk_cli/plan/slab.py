"""The paper's slab coverage model (§VI-C, Algorithm 1's candidates): the wall seen from above.

1. S′ — the floor-plane projection (x, y) of the universe points inside the reach slab
   [z_min, z_max]: the whole surface (paper §VI-C) or the drawing poses; deduplicated at 1 mm
   (an extruded wall projects onto its profile curve).
2. Algorithm 1's candidates — random coverage circles C (radius ``coverage_radius``) centred
   near S′; each gets its base pose from the two extreme points it covers (Fig. 7: heading
   perpendicular to their chord, toward the wall; origin = centre − coverage_offset·heading).
   A candidate whose base circle B meets the wall (any surface point, Eq. 6) is discarded; it
   covers the points of S′ in C − B that face it. More are sampled until their union covers S′.

:class:`SlabCoverage` is this model behind the interface :mod:`.cover` asks of a coverage model
(``targets``, ``rows_of``, ``candidates``, ``coverage_of``, ``nothing_reached``); its sibling
:mod:`.coverage3d` is the 3-D model with the same interface. The wall's samples
(:func:`surface_samples`) and the floor-plane grid (:func:`dedupe_xy`) serve both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import artifacts as A
from .. import tolerances as T
from ..errors import ReachError
from . import setcover

#: S′ points closer than this (m) in the floor plane are merged ...
DEDUPE_GRID = 1e-3
#: ... and the grid doubles until S′ holds at most this many points (a wall that is not an
#: extrusion projects onto an area, not a curve); poses are still checked exactly afterwards
MAX_UNIVERSE = 20000
#: spacing (m) of the samples along surface edges used for the collision test and S′
EDGE_SPACING = 0.02
#: a wall point counts as covered only when the base heading is within this angle of −normal
FACING_DEG = T.FACING_DEG


@dataclass
class Candidates:
    """Candidate coverage circles with their base poses.

    centre : (K, 2) circle centres, m;  base : (K, 3) base poses (x, y, yaw)
    members : list of K int arrays, the S′ indices each candidate covers
    """

    centre: np.ndarray
    base: np.ndarray
    members: list

    def matrix(self, n_points: int):
        """(n_points, K) sparse bool cover matrix."""
        return setcover.members_matrix(self.members, n_points)


# ----------------------------------------------------------------------------------------
# geometry of the wall in the floor plane
def surface_samples(surface: A.Surface, spacing: float = EDGE_SPACING) -> tuple[np.ndarray, np.ndarray]:
    """Points on the surface: its vertices plus samples along every edge at most ``spacing``
    apart (so a base circle cannot slip between sparse vertices).

    Returns (points (n, 3) m, normals (n, 3) unit, interpolated along edges).
    """
    v = surface.vertices
    nrm = surface.vertex_normals
    faces = surface.faces
    if len(faces) == 0:
        return v.copy(), nrm.copy()
    edges = np.sort(np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    edges = np.unique(edges, axis=0)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    count = np.maximum(np.ceil(length / spacing).astype(np.int64) - 1, 0)  # interior samples
    if count.sum() == 0:
        return v.copy(), nrm.copy()
    edge_of = np.repeat(np.arange(len(edges)), count)
    first = np.cumsum(count) - count
    k = np.arange(count.sum()) - np.repeat(first, count) + 1
    t = (k / (np.repeat(count, count) + 1))[:, None]
    pts = a[edge_of] * (1 - t) + b[edge_of] * t
    nn = nrm[edges[edge_of, 0]] * (1 - t) + nrm[edges[edge_of, 1]] * t
    nn /= np.maximum(np.linalg.norm(nn, axis=1, keepdims=True), 1e-12)
    return np.vstack([v, pts]), np.vstack([nrm, nn])


def dedupe_xy(xy: np.ndarray, normals_xy: np.ndarray | None = None, grid: float = DEDUPE_GRID):
    """Merge floor-plane points on a ``grid`` (m). Returns (xy (m, 2), mean normal (m, 2) or
    None, inverse (n,) index of each input point's merged point)."""
    keys = np.round(np.asarray(xy) / grid).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    out = np.asarray(xy)[first]
    if normals_xy is None:
        return out, None, inverse
    summed = np.zeros((len(first), 2))
    np.add.at(summed, inverse, normals_xy)
    norm = np.linalg.norm(summed, axis=1, keepdims=True)
    summed = np.where(norm > 1e-9, summed / np.maximum(norm, 1e-12), 0.0)
    return out, summed, inverse


def unit_xy(normals: np.ndarray) -> np.ndarray:
    n = np.asarray(normals, dtype=float)[:, :2]
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(norm > 1e-9, n / np.maximum(norm, 1e-12), 0.0)


def check_heights(poses: A.Poses, reach: A.Reach) -> None:
    """ReachError when a pose lies outside the reach slab [z_min, z_max] (± resolution / 2)."""
    z = poses.position[:, 2]
    slack = 0.5 * reach.resolution
    lo, hi = float(z.min()), float(z.max())
    if lo < reach.z_min - slack or hi > reach.z_max + slack:
        outside = int(np.count_nonzero((z < reach.z_min - slack) | (z > reach.z_max + slack)))
        move = "higher" if lo < reach.z_min - slack and hi <= reach.z_max + slack else \
            "lower" if hi > reach.z_max + slack and lo >= reach.z_min - slack else "smaller"
        raise ReachError(
            f"the drawing spans heights {lo:.3f}..{hi:.3f} m but the arm reaches "
            f"{reach.z_min:.3f}..{reach.z_max:.3f} m at this slab ({outside} of {len(z)} poses outside); "
            f"recompute the reach map with `z_range` {math.floor(lo * 100 + 1e-6) / 100:.2f},"
            f"{math.ceil(hi * 100 - 1e-6) / 100:.2f}, or place the drawing {move}")


# ----------------------------------------------------------------------------------------
# Algorithm 1: candidates
def _extreme_pair(pts: np.ndarray) -> tuple[int, int]:
    """Indices of two far-apart points (two sweeps: farthest from the centroid, then from it)."""
    i = int(np.argmax(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
    j = int(np.argmax(np.linalg.norm(pts - pts[i], axis=1)))
    return i, j


def candidate_base(centre: np.ndarray, covered_xy: np.ndarray, covered_n: np.ndarray,
                   offset: float) -> np.ndarray:
    """Base pose (x, y, yaw) of a coverage circle (Fig. 7).

    The heading is perpendicular to the chord joining the two extreme covered points, signed
    toward the wall (against the points' mean normal); the base origin lies ``offset`` behind
    the circle centre along the heading.
    """
    mean_n = covered_n.mean(axis=0)
    if len(covered_xy) >= 2:
        i, j = _extreme_pair(covered_xy)
        chord = covered_xy[j] - covered_xy[i]
    else:
        chord = np.zeros(2)
    if np.linalg.norm(chord) < 1e-9:
        heading = -mean_n
    else:
        heading = np.array([-chord[1], chord[0]])
        if heading @ mean_n > 0:
            heading = -heading
    norm = np.linalg.norm(heading)
    heading = heading / norm if norm > 1e-9 else np.array([1.0, 0.0])
    origin = centre - offset * heading
    return np.array([origin[0], origin[1], math.atan2(heading[1], heading[0])])


def covered_mask(xy: np.ndarray, normals_xy: np.ndarray, base: np.ndarray, centre: np.ndarray,
                 reach: A.Reach, facing_deg: float = FACING_DEG) -> np.ndarray:
    """Which floor-plane points a base covers: in C − B and facing the base heading.

    xy : (n, 2) m; normals_xy : (n, 2) unit floor-plane normals; base : (3,); centre : (2,)
    """
    heading = np.array([math.cos(base[2]), math.sin(base[2])])
    in_c = np.linalg.norm(xy - centre, axis=1) <= reach.coverage_radius
    out_b = np.linalg.norm(xy - base[:2], axis=1) >= reach.base_radius
    facing = (-normals_xy @ heading) >= math.cos(math.radians(facing_deg))
    return in_c & out_b & facing


def sample_candidates(targets_xy: np.ndarray, targets_n: np.ndarray, wall_tree, reach: A.Reach,
                      count: int, rng: np.random.Generator, *, seeds: np.ndarray | None = None,
                      facing_deg: float = FACING_DEG) -> Candidates:
    """``count`` random candidate circles centred within ``coverage_radius`` of a target point
    (drawn from ``seeds``, indices into the targets, when given), each with its base pose;
    candidates whose base circle B holds a wall point are discarded.

    targets_xy : (n, 2) S′, m; targets_n : (n, 2) unit normals; wall_tree : cKDTree of the
    whole wall in the floor plane.
    """
    from scipy.spatial import cKDTree

    pool = np.arange(len(targets_xy)) if seeds is None else np.asarray(seeds)
    pick = pool[rng.integers(len(pool), size=count)]
    # half uniform in the disk of radius r around a target point (the paper's random circles)
    radius = reach.coverage_radius * np.sqrt(rng.random(count))
    angle = rng.random(count) * 2 * math.pi
    centres = targets_xy[pick] + radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    # half placed so the target falls in the crescent C − B of a base facing it: the base origin
    # at a distance w in [base_radius, offset + r] in front of the point, shifted along the wall
    wall_aware = rng.random(count) < 0.5
    normal = targets_n[pick]
    tangent = np.column_stack([-normal[:, 1], normal[:, 0]])
    w = rng.uniform(reach.base_radius, reach.coverage_offset + reach.coverage_radius, count)
    shift = rng.uniform(-0.5, 0.5, count) * reach.coverage_radius
    aware = targets_xy[pick] + normal * (w - reach.coverage_offset)[:, None] + tangent * shift[:, None]
    centres[wall_aware] = aware[wall_aware]
    target_tree = cKDTree(targets_xy)
    inside = target_tree.query_ball_point(centres, reach.coverage_radius)
    keep_c, keep_b, keep_m = [], [], []
    for k, members in enumerate(inside):
        members = np.asarray(members, dtype=np.int64)
        if members.size == 0:
            continue
        base = candidate_base(centres[k], targets_xy[members], targets_n[members], reach.coverage_offset)
        # collision test of Eq. 6: B must hold no wall point (Algorithm 1 line 6, corrected)
        if wall_tree.query(base[:2], k=1)[0] < reach.base_radius:
            continue
        ok = covered_mask(targets_xy[members], targets_n[members], base, centres[k], reach, facing_deg)
        members = np.sort(members[ok])
        if members.size == 0:
            continue
        keep_c.append(centres[k])
        keep_b.append(base)
        keep_m.append(members)
    if not keep_c:
        return Candidates(np.zeros((0, 2)), np.zeros((0, 3)), [])
    return Candidates(np.array(keep_c), np.array(keep_b), keep_m)


def candidates_covering(targets_xy, targets_n, wall_tree, reach, count, rng, *,
                        max_rounds: int = 12, facing_deg: float = FACING_DEG) -> tuple[Candidates, np.ndarray]:
    """Algorithm 1 line 2: sample ``count`` candidates, then more near the still-uncovered
    targets until the union covers them all (or ``max_rounds`` extra rounds pass).

    Returns (candidates, uncovered target indices).
    """
    def sample(k, seeds):
        return sample_candidates(targets_xy, targets_n, wall_tree, reach, k, rng, seeds=seeds, facing_deg=facing_deg)

    def merge(a, b):
        return Candidates(np.vstack([a.centre, b.centre]), np.vstack([a.base, b.base]), a.members + b.members)

    return setcover.sample_until_covered(sample, merge, len(targets_xy), count, max_rounds=max_rounds)


# ----------------------------------------------------------------------------------------
class SlabCoverage:
    """The paper's coverage model: the wall projected on the floor, covered by circles C − B
    that reach every height of the reach map's slab. Base poses are (x, y, yaw, 0)."""

    def __init__(self, reach: A.Reach, facing_deg: float = FACING_DEG):
        self.reach, self.facing_deg = reach, facing_deg

    def targets(self, points: np.ndarray, normals: np.ndarray, remember: bool = False, coarse=None):
        """Floor-plane targets S′ of 3-D points: merged on a 1 mm grid, doubled until at most
        MAX_UNIVERSE remain (``coarse`` is not used: the projection merges the wall already).
        Returns (xy (m, 2), unit normals (m, 2), grid m)."""
        grid = DEDUPE_GRID
        while True:
            xy, nxy, _ = dedupe_xy(points[:, :2], unit_xy(normals), grid)
            if len(xy) <= MAX_UNIVERSE:
                break
            grid *= 2
        if remember:
            self.universe = (np.round(xy / grid).astype(np.int64), grid)
        return xy, nxy, grid

    def rows_of(self, points: np.ndarray) -> np.ndarray:
        """(N,) index of each point's floor-plane cell in the remembered S′, −1 where none."""
        from .coverage3d import find_rows

        keys, grid = self.universe
        return find_rows(keys, np.round(np.asarray(points)[:, :2] / grid).astype(np.int64))

    def candidates(self, targets, normals, wall_tree, count, rng):
        cands, uncovered = candidates_covering(targets, normals, wall_tree, self.reach, count, rng,
                                               facing_deg=self.facing_deg)
        base = np.column_stack([cands.base, np.zeros(len(cands.base))])
        return Candidates(cands.centre, base, cands.members), uncovered

    def coverage_of(self, positions, normals, bases, centres, sparse: bool = False, workers: int = 1):
        """(N, J) bool coverage and (N, J) margin (m inside circle C, negative outside) of the
        poses from the bases (J, 4) with their circles' centres (J, 2); ``sparse``: the margin as
        a ``scipy.sparse`` CSR matrix (the same values: the slab model's instances are small);
        ``workers`` is not used."""
        n = len(positions)
        if not len(bases):
            cov, marg = np.zeros((n, 0), bool), np.zeros((n, 0))
        else:
            nxy = unit_xy(normals)
            cov = np.column_stack([covered_mask(positions[:, :2], nxy, bb[:3], cc, self.reach, self.facing_deg)
                                   for bb, cc in zip(bases, centres)])
            marg = self.reach.coverage_radius - np.linalg.norm(positions[:, None, :2] - centres[None], axis=2)
        if sparse:
            import scipy.sparse as sp

            return cov, sp.csr_matrix(marg)
        return cov, marg

    def nothing_reached(self) -> str:
        r = self.reach
        return ("no collision-free base pose reaches any point of the wall: the coverage circle "
                f"(radius {r.coverage_radius:.2f} m, {r.coverage_offset:.2f} m ahead) cannot "
                f"get past the base circle (radius {r.base_radius:.2f} m); check the reach map")
