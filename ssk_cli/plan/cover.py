"""Mobile-base coverage planning (paper §VI): base poses whose arm reaches every drawing pose.

Pipeline of :func:`plan_cover`:

1. S′ — the floor-plane projection (x, y) of the universe points inside the reach slab
   [z_min, z_max]: the whole surface (paper §VI-C) or the drawing poses; deduplicated at 1 mm
   (an extruded wall projects onto its profile curve).
2. Algorithm 1's candidates — random coverage circles C (radius ``coverage_radius``) centred
   near S′; each gets its base pose from the two extreme points it covers (Fig. 7: heading
   perpendicular to their chord, toward the wall; origin = centre − coverage_offset·heading).
   A candidate whose base circle B meets the wall (any surface point, Eq. 6) is discarded; it
   covers the points of S′ in C − B that face it. More are sampled until their union covers S′.
3. Set cover over the candidates: greedy (Algorithm 1) or the exact ILP (HiGHS, warm-started).
4. Beyond the paper: drawing poses are assigned stroke by stroke (a stroke stays whole when
   one base can draw it), each pose is verified by IK from its base with the pen along
   −normal (failures are reassigned, or new bases added), the runs of each base are ordered
   for short pen-up travel, the bases along the wall, the base moves planned clear of the
   wall, and the drawing time estimated.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import artifacts as A
from .. import tolerances as T
from .. import progress
from ..errors import EmptyInputError, ReachError, SskWarning, UsageError
from . import order as order_mod
from . import margin as margin_mod
from . import motion as motion_mod
from . import setcover
from .options import CoverOptions

#: S′ points closer than this (m) in the floor plane are merged ...
DEDUPE_GRID = 1e-3
#: ... and the grid doubles until S′ holds at most this many points (a wall that is not an
#: extrusion projects onto an area, not a curve); poses are still checked exactly afterwards
MAX_UNIVERSE = 20000
#: spacing (m) of the samples along surface edges used for the collision test and S′
EDGE_SPACING = 0.02
#: a wall point counts as covered only when the base heading is within this angle of −normal
FACING_DEG = T.FACING_DEG
#: the base backs off this far (m) from its drawing pose before driving to the next one
BASE_CLEARANCE = T.BASE_CLEARANCE
#: pen lift (m) along the normal between runs of a plan without a model-error margin
PEN_LIFT = motion_mod.PEN_LIFT
#: the default pen lift clears the model-error margin by this much (m)
MARGIN_CLEARANCE = margin_mod.CLEARANCE
#: seconds an operator needs to change the pen (``ssk cover --pen-change-time``)
PEN_CHANGE_TIME = T.PEN_CHANGE_TIME
#: rounds of "reassign, else add bases" after IK failures
MAX_REPAIR_ROUNDS = 4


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


def _unit_xy(normals: np.ndarray) -> np.ndarray:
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


def solve_cover(cands: Candidates, n_points: int, solver: str, *, time_limit: float, seed: int,
                prune: bool = False):
    """Set cover of ``n_points`` by ``cands``. Returns (chosen candidate indices, CoverResult).

    For greedy, the lower bound is that of the LP relaxation (:func:`setcover.lp_lower_bound`);
    ``prune``: greedy's redundant picks dropped (:func:`setcover.prune_redundant`; the 3-D
    model — the slab model keeps the paper's Algorithm 1 as it is).
    """
    matrix = cands.matrix(n_points)
    greedy = setcover.greedy_cover(matrix)
    if prune:
        greedy = setcover.prune_redundant(matrix, greedy)
    if solver == "greedy":
        lower = setcover.lp_lower_bound(matrix, time_limit=min(time_limit, 10.0)) if greedy else 0
        gap = (len(greedy) - lower) / len(greedy) if greedy else 0.0
        res = setcover.CoverResult(sorted(greedy), lower == len(greedy), lower, gap, "greedy",
                                   {"rows": int(n_points)})
        return greedy, res
    res = setcover.ilp_cover(matrix, warm_start=greedy, time_limit=time_limit, seed=seed)
    return res.chosen, res


def drawing_bases(matrix, drawing_rows: np.ndarray, chosen, solver: str, *, time_limit: float,
                  seed: int, prune: bool = False) -> tuple[list[int], int]:
    """The fewest candidates that reach the drawing: a set cover, by the same solver, of the
    universe rows the drawing poses fall in (``drawing_rows`` (N,), −1 = none) over every
    candidate, warm-started from the universe's cover ``chosen`` (so never more of them). The
    cover's other bases follow, in reserve for poses IK later refuses.

    matrix : (rows, K) sparse bool. Returns (candidate columns, how many of them draw).
    """
    rows = np.unique(drawing_rows[drawing_rows >= 0])
    chosen = [int(c) for c in chosen]
    if rows.size == 0:
        return chosen, len(chosen)
    sub = setcover.as_csr(matrix)[rows]
    warm = [c for c in chosen if sub[:, c].nnz]
    if solver == "ilp":
        picked = setcover.ilp_cover(sub, warm_start=warm, time_limit=min(time_limit, 10.0), seed=seed).chosen
    else:
        picked = setcover.greedy_cover(sub)
        if prune:
            picked = setcover.prune_redundant(sub, picked)
        if len(picked) > len(warm) and setcover.is_cover(sub, warm):
            picked = warm
    picked = [int(c) for c in picked]
    return picked + [c for c in chosen if c not in picked], len(picked)


# ----------------------------------------------------------------------------------------
# stroke assignment
def _run_lengths(mask: np.ndarray) -> np.ndarray:
    """For a (L, J) bool array: run[i, j] = how many consecutive rows from i are true in column j."""
    n = len(mask)
    idx = np.arange(n)[:, None]
    nxt_false = np.where(~mask, idx, n)
    nxt_false = np.minimum.accumulate(nxt_false[::-1], axis=0)[::-1]
    return nxt_false - idx


def assign_strokes(stroke_ranges: np.ndarray, drawable: np.ndarray, margin: np.ndarray):
    """Split the drawing among bases: a stroke whole when one base can draw all of it (the one
    with the widest margin), else greedy longest pieces (fewest cuts for that stroke).

    stroke_ranges : (S, 2) first/last pose index of each stroke; drawable : (N, J) bool;
    margin : (N, J) m, how far inside the coverage circle each pose is.
    Returns (pieces (R, 3) int = (base, first, last), seams = number of cuts). Poses no base
    can draw are left out (the caller checks).
    """
    pieces = []
    seams = 0
    for first, last in stroke_ranges:
        ok = drawable[first:last + 1]
        whole = np.flatnonzero(ok.all(axis=0))
        if whole.size:
            worst = margin[first:last + 1][:, whole].min(axis=0)
            pieces.append((int(whole[np.argmax(worst)]), int(first), int(last)))
            continue
        runs = _run_lengths(ok)
        i = 0
        parts = 0
        length = last - first + 1
        while i < length:
            best_len = runs[i].max()
            if best_len == 0:
                i += 1
                continue
            tied = np.flatnonzero(runs[i] == best_len)
            b = int(tied[np.argmax(margin[first + i, tied])])
            pieces.append((b, int(first + i), int(first + i + best_len - 1)))
            parts += 1
            i += best_len
        seams += max(parts - 1, 0)
    return np.array(pieces, dtype=np.int64).reshape(-1, 3), seams


def bridge_seams(pieces: np.ndarray, poses: A.Poses, bases: np.ndarray, drawable: np.ndarray,
                 verified: np.ndarray, q_of: dict, solve, seed: int, ik_options: dict) -> np.ndarray:
    """Let the two runs at a seam share a pose, so the step across the cut is drawn too.

    At a cut between a run of base a ending at pose i and a run of base b starting at i + 1,
    base a's run is extended to i + 1 when a can draw it (IK-verified when ``solve`` is given),
    else base b's run is extended back to i. ``point_base`` keeps one base per pose; the shared
    pose appears at the end of one run and the start of the next.
    """
    pieces = pieces.copy()
    stroke = poses.stroke
    cut = np.flatnonzero((pieces[1:, 1] == pieces[:-1, 2] + 1) & (stroke[pieces[1:, 1]] == stroke[pieces[:-1, 2]]))
    if cut.size == 0:
        return pieces

    def try_extend(pairs):  # pairs: (piece index, pose, base) -> bool ok each
        ok = drawable[pairs[:, 1], pairs[:, 2]].copy()
        if solve is not None:
            need = ok & ~verified[pairs[:, 1], pairs[:, 2]]
            for b in np.unique(pairs[need, 2]):
                sel = np.flatnonzero(need & (pairs[:, 2] == b))
                idx = pairs[sel, 1]
                res = solve(bases[b], poses.position[idx], -poses.normal[idx], seed=seed, **ik_options)
                good = np.asarray(res.ok, dtype=bool)
                verified[idx[good], b] = True
                for i, qq in zip(idx[good], np.asarray(res.q)[good]):
                    q_of[(int(b), int(i))] = qq
                ok[sel[~good]] = False
        return ok

    forward = np.column_stack([cut, pieces[cut + 1, 1], pieces[cut, 0]])
    ok_fwd = try_extend(forward)
    pieces[cut[ok_fwd], 2] += 1
    rest = cut[~ok_fwd]
    if rest.size:
        backward = np.column_stack([rest + 1, pieces[rest, 2], pieces[rest + 1, 0]])
        ok_back = try_extend(backward)
        pieces[rest[ok_back] + 1, 1] -= 1
    return pieces


def _stroke_ranges(stroke: np.ndarray) -> np.ndarray:
    """(S, 2) first/last index of each run of equal stroke ids (strokes are non-decreasing)."""
    n = len(stroke)
    starts = np.flatnonzero(np.r_[True, stroke[1:] != stroke[:-1]])
    ends = np.r_[starts[1:] - 1, n - 1]
    return np.column_stack([starts, ends])


# ----------------------------------------------------------------------------------------
# IK
def _ik_solver():
    """IK of the pen from a base pose (x, y, yaw[, lift]) (``robot.ik`` through ``robot.lift``)."""
    from ..robot import lift

    return lift.solve_lifted


def _ik_options(reach: A.Reach) -> dict:
    from ..robot import ik

    return ik.robot_of_reach(reach)


def _check_motion(pieces, poses, bases, q_of, solve, seed, ik_options, lift, draw_speed, verify=None):
    """:func:`plan.motion_check.check_runs` with a pybullet probe of the wall (``verify``: the IK
    a pose must pass from a new posture or base); returns (pieces, MotionReport)."""
    from ..robot.model import JOINT_VELOCITY_LIMITS
    from . import motion_check

    from ..errors import SimulationError

    try:
        probe = motion_check.WallProbe(poses.surface, urdf=ik_options.get("urdf"),
                                       pen_length=ik_options.get("pen_length"), lift=lift, near=poses.position)
    except SimulationError as exc:
        warnings.warn(f"the arm's links were not checked against the wall: {exc}", SskWarning)
        probe = None
    try:
        pieces, motion = motion_check.check_runs(pieces, poses, bases, q_of, solve, speed=draw_speed,
                                                 velocity_limits=np.asarray(JOINT_VELOCITY_LIMITS, float),
                                                 seed=seed, options=ik_options, probe=probe, verify=verify)
    finally:
        if probe is not None:
            probe.close()
    return pieces, motion


# ----------------------------------------------------------------------------------------
# base moves
def _segment_clear(a: np.ndarray, b: np.ndarray, wall_tree, radius: float, step: float = 0.02) -> bool:
    n = max(int(math.ceil(np.linalg.norm(b - a) / step)), 1)
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    pts = a * (1 - t) + b * t
    return bool(np.all(wall_tree.query(pts, k=1)[0] >= radius))


def plan_base_moves(bases: np.ndarray, wall_tree, base_radius: float, clearance: float) -> np.ndarray:
    """Waypoints (P, 4) = (x, y, yaw, leg) of the base from pose 0 through every pose in order:
    back off along −heading by the clearance, drive to the next pose's backed-off point,
    approach. The backing-off distance grows (up to 8×) until the drive keeps the base circle
    clear of the wall; leg = index of the pose being driven to."""
    rows = [[*bases[0], 0]]
    for j in range(1, len(bases)):
        a, b = bases[j - 1], bases[j]
        ha = np.array([math.cos(a[2]), math.sin(a[2])])
        hb = np.array([math.cos(b[2]), math.sin(b[2])])
        dist = max(clearance, 0.05)
        for _ in range(12):
            ra, rb = a[:2] - dist * ha, b[:2] - dist * hb
            if (_segment_clear(a[:2], ra, wall_tree, base_radius) and _segment_clear(ra, rb, wall_tree, base_radius)
                    and _segment_clear(rb, b[:2], wall_tree, base_radius)):
                break
            dist *= 1.25
        else:
            warnings.warn(f"the base's drive from pose {j - 1} to pose {j} passes closer than its radius "
                          f"{base_radius:.2f} m to the wall even after backing off {dist:.2f} m; check it "
                          f"before running the robot", SskWarning)
        rows += [[ra[0], ra[1], a[2], j], [rb[0], rb[1], b[2], j], [*b, j]]
    return np.array(rows, dtype=float)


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
            xy, nxy, _ = dedupe_xy(points[:, :2], _unit_xy(normals), grid)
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

    def coverage_of(self, positions, normals, bases, centres):
        n = len(positions)
        if not len(bases):
            return np.zeros((n, 0), bool), np.zeros((n, 0))
        nxy = _unit_xy(normals)
        cov = np.column_stack([covered_mask(positions[:, :2], nxy, bb[:3], cc, self.reach, self.facing_deg)
                               for bb, cc in zip(bases, centres)])
        marg = self.reach.coverage_radius - np.linalg.norm(positions[:, None, :2] - centres[None], axis=2)
        return cov, marg

    def nothing_reached(self) -> str:
        r = self.reach
        return ("no collision-free base pose reaches any point of the wall: the coverage circle "
                f"(radius {r.coverage_radius:.2f} m, {r.coverage_offset:.2f} m ahead) cannot "
                f"get past the base circle (radius {r.base_radius:.2f} m); check the reach map")


def _coverage_model(poses: A.Poses, reach: A.Reach, coverage: str, lift, facing_deg: float, offsets=()):
    """The coverage model asked for, after checking the reach map suits it and the drawing is
    within reach (ReachError saying what can be reached otherwise); the 3-D model also tests the
    tips ``offsets`` m along each normal (the IK check's model-error margin and hop)."""
    if coverage not in ("slab", "3d"):
        raise UsageError(f"`coverage` must be '3d' or 'slab', got '{coverage}'")
    if coverage == "slab":
        if lift is not None:
            raise UsageError("`lift` needs the 3-D coverage (`coverage` 3d): a slab circle has one height band")
        if len(reach.cells) == 0:
            raise ReachError(f"the reach map has no reachable cells for the slab {reach.z_min:.2f}..{reach.z_max:.2f} m; "
                             f"recompute it with ssk reach and a `z_range` the arm reaches (about 0.2..1.8 m)")
        if reach.coverage_radius <= 0 or reach.base_radius <= 0:
            raise ReachError(f"the reach map has no coverage circle (radius {reach.coverage_radius} m); "
                             f"recompute it with ssk reach")
        check_heights(poses, reach)
        return SlabCoverage(reach, facing_deg)
    from ..robot import lift as lift_mod
    from ..robot import reach_table
    from . import coverage3d

    table = reach_table.from_reach(reach)
    if table is None:
        raise ReachError("the reach map holds no 3-D reach table (it predates 3-D coverage); recompute it with "
                         "ssk reach, or plan with `coverage` slab")
    if lift is not None:
        lift = lift_mod.check_lift(lift)
    model = coverage3d.Coverage3D.build(table, reach.base_radius, lift, offsets)
    coverage3d.check_reachable(model, poses.position, poses.normal, lift)
    return model


# ----------------------------------------------------------------------------------------
# the planner, phase by phase: universe -> cover -> assign and verify -> order -> time
@dataclass
class CoverReport:
    """Diagnostics of one :func:`plan_cover` run (counts, first-pass IK fraction, timings).

    Also readable as a mapping (``report["cover_size"]``, ``report.get("optimal")``)."""

    universe_grid: float = DEDUPE_GRID          # m, S′ dedupe grid actually used
    universe_points: int = 0                    # S′ points before dedupe
    universe_unique: int = 0                    # ... after
    uncoverable_universe: int = 0               # S′ points no candidate covers
    candidates: int = 0
    cover_size: int = 0
    greedy_size: int = 0
    reduced_rows: int = 0
    cover_time: float = 0.0                     # s, in the set-cover solver
    status: str = ""
    optimal: bool = False
    base_poses: int = 0
    added_bases: int = 0
    seams: int = 0
    ik_first_pass: float | None = None          # share of poses IK accepted in the first round
    timing: dict = field(default_factory=dict)  # s by kind of motion segment (plan/motion.py KINDS) and "total"
    motion: object = None                       # plan.motion_check.MotionReport (None: not checked)
    time: float = 0.0                           # s, whole planner

    def __getitem__(self, key: str):
        return getattr(self, key)

    def get(self, key: str, default=None):
        return getattr(self, key, default)


@dataclass
class Universe:
    """The wall in the floor plane and the universe S′ to cover.

    wall_xy (W, 2) m and its KD-tree (for base collisions); pose_nxy (N, 2) unit floor-plane
    normals of the poses; points (U, 2) m and normals (U, 2) of S′ after deduplication (the 3-D
    model: (U, 3) points and normals); the coverage model (:class:`SlabCoverage` or
    ``coverage3d.Coverage3D``)."""

    wall_xy: np.ndarray
    wall_tree: object
    pose_nxy: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    model: object = None


@dataclass
class Cover:
    """The set cover of S′ and the drawing's bases: bases (J, 4) (x, y, yaw, lift) — the fewest
    candidates reaching the drawing first (``active`` of them), then the cover's others, in
    reserve —, their centres (J, 2), the cover's own bases ``cover_pose`` (C, 4), the share of S′
    covered and the solver's result."""

    bases: np.ndarray
    centres: np.ndarray
    covered_fraction: float
    result: object
    active: int = 0
    cover_pose: np.ndarray = None


@dataclass
class Assignment:
    """Bases (J, 3) and centres (J, 2) after repair, the stroke pieces (P, 3) = (base, first,
    last), seams, each pose's base (N,), the IK joints q_of[(base, pose)] (7,), and the share of
    poses IK-verified from their base (0 when IK was not run)."""

    bases: np.ndarray
    centres: np.ndarray
    pieces: np.ndarray
    seams: int
    point_base: np.ndarray
    q_of: dict
    reachable_fraction: float
    added_bases: int = 0
    ik_first_pass: float | None = None


@dataclass
class Ordering:
    """Base visits in execution order (J', 3), their indices into the assignment's bases (J',;
    a base repeats when visited once per colour), the sequence (R, 4), each pose's visit (N,),
    pen-up travel before/after ordering (m), each run's layer (R,), the pen changes, the
    colour mode chosen and the cost (s) of each mode tried."""

    bases: np.ndarray
    base_order: np.ndarray
    sequence: np.ndarray
    point_base: np.ndarray
    pen_up_input: float
    pen_up: float
    run_layer: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    pen_changes: int = 0
    color_mode: str = "base-major"
    color_costs: dict = field(default_factory=dict)


def check_cover_inputs(poses: A.Poses, reach: A.Reach) -> None:
    """Raise EmptyInputError for inputs the planner cannot use (the options check themselves:
    :meth:`CoverOptions.check`)."""
    if len(poses.position) == 0:
        raise EmptyInputError("the poses artifact holds no poses: nothing to plan; place a drawing first")


def build_universe(poses: A.Poses, reach: A.Reach, universe: str, report: CoverReport, model) -> Universe:
    """Phase 1: the wall's floor-plane samples and S′ ("surface": the wall inside the reach slab
    and the poses; "drawing": the poses), merged by the coverage ``model`` (its ``targets``: the
    slab model's floor-plane grid, or the 3-D model's grid in space)."""
    from scipy.spatial import cKDTree

    surf_pts, surf_n = surface_samples(poses.surface)
    wall_xy, _, _ = dedupe_xy(np.vstack([surf_pts[:, :2], poses.position[:, :2]]))
    if universe == "surface":
        z = surf_pts[:, 2]
        in_band = (z >= reach.z_min) & (z <= reach.z_max)
        u_pts, u_n = np.vstack([surf_pts[in_band], poses.position]), np.vstack([surf_n[in_band], poses.normal])
        wall = np.r_[np.ones(int(in_band.sum()), bool), np.zeros(len(poses.position), bool)]
    else:
        u_pts, u_n, wall = poses.position, poses.normal, None
    s_pts, s_n, grid = model.targets(u_pts, u_n, remember=True, coarse=wall)
    report.universe_grid, report.universe_points, report.universe_unique = grid, int(len(u_pts)), int(len(s_pts))
    return Universe(wall_xy=wall_xy, wall_tree=cKDTree(wall_xy), pose_nxy=_unit_xy(poses.normal), points=s_pts,
                    normals=s_n, model=model)


@progress.timed("set cover")
def choose_cover(universe: Universe, poses: A.Poses, *, solver: str, candidates: int, rng, time_limit: float,
                 seed: int, report: CoverReport) -> Cover:
    """Phase 2: the model's candidates over S′, the set cover ("greedy" or "ilp"), then the
    fewest candidates that reach the drawing (:func:`drawing_bases`)."""
    import time as _time

    model = universe.model
    cands, uncovered = model.candidates(universe.points, universe.normals, universe.wall_tree, candidates, rng)
    n_u = len(universe.points)
    coverable = np.setdiff1d(np.arange(n_u), uncovered)
    if coverable.size == 0:
        raise ReachError(model.nothing_reached())
    remap = -np.ones(n_u, dtype=np.int64)
    remap[coverable] = np.arange(coverable.size)
    cands_c = Candidates(cands.centre, cands.base, [remap[m] for m in cands.members])
    t_cover = _time.perf_counter()
    prune = not isinstance(model, SlabCoverage)
    chosen, result = solve_cover(cands_c, coverable.size, solver, time_limit=time_limit, seed=seed, prune=prune)
    report.cover_time = _time.perf_counter() - t_cover
    report.candidates = len(cands.members)
    report.cover_size = len(chosen)
    if solver == "ilp":
        greedy = setcover.greedy_cover(cands_c.matrix(coverable.size))
        report.greedy_size = len(setcover.prune_redundant(cands_c.matrix(coverable.size), greedy) if prune else greedy)
    else:
        report.greedy_size = len(chosen)
    report.reduced_rows = result.extra.get("rows", 0)
    report.uncoverable_universe = int(uncovered.size)
    report.status, report.optimal = result.status, result.optimal
    columns, active = drawing_bases(cands_c.matrix(coverable.size), remap[model.rows_of(poses.position)], chosen,
                                    solver, time_limit=time_limit, seed=seed, prune=prune)
    return Cover(bases=cands.base[columns], centres=cands.centre[columns], covered_fraction=coverable.size / n_u,
                 result=result, active=active, cover_pose=cands.base[chosen])


def bases_for_orphans(poses: A.Poses, orphans: np.ndarray, universe: Universe, *, candidates: int,
                      rng) -> tuple[np.ndarray, np.ndarray]:
    """New bases (K, 4) and centres (K, 2) covering poses no base draws: the model's candidates
    again on those poses only (K = 0 when no candidate reaches any of them)."""
    model = universe.model
    o_pts, o_n, _ = model.targets(poses.position[orphans], poses.normal[orphans])
    extra, missing = model.candidates(o_pts, o_n, universe.wall_tree, max(candidates // 4, 64), rng)
    ok_pts = np.setdiff1d(np.arange(len(o_pts)), missing)
    if ok_pts.size == 0:
        return np.zeros((0, 4)), np.zeros((0, 2))
    rm = -np.ones(len(o_pts), dtype=np.int64)
    rm[ok_pts] = np.arange(ok_pts.size)
    sub = Candidates(extra.centre, extra.base, [rm[m][rm[m] >= 0] for m in extra.members])
    keep = [k for k, m in enumerate(sub.members) if m.size]
    sub = Candidates(sub.centre[keep], sub.base[keep], [sub.members[k] for k in keep])
    pick = setcover.greedy_cover(sub.matrix(ok_pts.size))
    return sub.base[pick], sub.centre[pick]


def verify_by_ik(poses: A.Poses, bases: np.ndarray, point_base: np.ndarray, todo: np.ndarray, solve,
                 ik_options: dict, seed: int) -> tuple[np.ndarray, dict]:
    """IK-check poses ``todo`` (T,) from their bases ``point_base`` (N,), pen along −normal, by
    ``solve`` (:func:`ssk_cli.robot.ik.solve_pen_poses`, the one reachability judge). Returns
    (ok (T,) bool, joints {(base, pose): q (7,)} of the poses accepted)."""
    ok_all = np.zeros(len(todo), dtype=bool)
    q_of = {}
    for b in progress.iterate(np.unique(point_base[todo]), "IK check", unit="bases"):
        sel = np.flatnonzero(point_base[todo] == b)
        idx = todo[sel]
        res = solve(bases[b], poses.position[idx], -poses.normal[idx], seed=seed, **ik_options)
        ok = np.asarray(res.ok, dtype=bool)
        ok_all[sel] = ok
        for i, qq in zip(idx[ok], np.asarray(res.q)[ok]):
            q_of[(int(b), int(i))] = qq
    return ok_all, q_of


def _point_base(pieces: np.ndarray, n: int) -> np.ndarray:
    point_base = np.full(n, -1, dtype=np.int64)
    for b, f, l in pieces:
        point_base[f:l + 1] = b
    return point_base


@progress.timed("assign and verify")
def assign_and_verify(poses: A.Poses, universe: Universe, cover: Cover, *, candidates: int, rng,
                      seed: int, solve, ik_options: dict, refuse=None) -> Assignment:
    """Phase 3: split the strokes among the bases; with ``solve`` (an IK, or None) verify every
    pose from its base, drop the failures from that base and reassign, adding bases (Algorithm
    1 on the orphans) for poses no base draws, for at most MAX_REPAIR_ROUNDS rounds; then join
    seams where a neighbouring base can draw one more pose. The cover's bases beyond
    ``cover.active`` are kept in reserve: poses IK refuses go to them before new bases are added.
    ``refuse(bases, point_base, bad)`` (plans with a model-error margin, :func:`margin.pose_refusal`)
    makes the error for poses no base draws."""
    n = len(poses.position)
    bases, centres = cover.bases, cover.centres
    model = universe.model
    drawable, margin = model.coverage_of(poses.position, poses.normal, bases, centres)
    reserve = drawable.copy()
    drawable[:, cover.active:] = False
    reserve[:, :cover.active] = False
    verified = np.zeros_like(drawable)      # IK succeeded for (pose, base)
    ranges = _stroke_ranges(poses.stroke)
    q_of, first_pass, added = {}, None, 0
    for round_ in range(MAX_REPAIR_ROUNDS + 1):
        orphans = np.flatnonzero(~drawable.any(axis=1))
        if orphans.size and reserve[orphans].any():
            drawable[orphans] |= reserve[orphans]
            reserve[orphans] = False
            orphans = np.flatnonzero(~drawable.any(axis=1))
        if orphans.size:
            if round_ == MAX_REPAIR_ROUNDS:
                break
            new_b, new_c = bases_for_orphans(poses, orphans, universe, candidates=candidates, rng=rng)
            if not len(new_b):
                break
            bases, centres, added = np.vstack([bases, new_b]), np.vstack([centres, new_c]), added + len(new_b)
            new_cov, new_marg = model.coverage_of(poses.position, poses.normal, new_b, new_c)
            drawable, margin = np.hstack([drawable, new_cov]), np.hstack([margin, new_marg])
            verified = np.hstack([verified, np.zeros_like(new_cov)])
            reserve = np.hstack([reserve, np.zeros_like(new_cov)])
            continue
        if solve is None:
            break
        pieces, _ = assign_strokes(ranges, drawable, margin)
        point_base = _point_base(pieces, n)
        todo = np.flatnonzero(~verified[np.arange(n), point_base])
        if todo.size == 0:
            break
        ok, found = verify_by_ik(poses, bases, point_base, todo, solve, ik_options, seed)
        verified[todo[ok], point_base[todo[ok]]] = True
        drawable[todo[~ok], point_base[todo[~ok]]] = False
        q_of.update(found)
        if first_pass is None:
            first_pass = 1.0 - int((~ok).sum()) / n
        if ok.all():
            break
    orphans = np.flatnonzero(~drawable.any(axis=1))
    if orphans.size and refuse is not None:
        raise refuse(bases, np.full(n, -1), orphans)
    _refuse_orphans(poses, drawable)
    pieces, seams = assign_strokes(ranges, drawable, margin)
    point_base = _point_base(pieces, n)
    mine = verified[np.arange(n), point_base]
    if solve is not None and not np.all(mine):
        bad = np.flatnonzero(~mine)
        if refuse is not None:
            raise refuse(bases, point_base, bad)
        raise ReachError(f"{bad.size} of {n} poses failed IK from every base that covers them (first at pose "
                         f"{bad[0]}); the reach map is optimistic for this wall: recompute it with a smaller "
                         f"`cone` or a larger `safety`")
    pieces = bridge_seams(pieces, poses, bases, drawable, verified, q_of, solve, seed,
                          ik_options if solve is not None else {})
    return Assignment(bases=bases, centres=centres, pieces=pieces, seams=seams, point_base=point_base, q_of=q_of,
                      reachable_fraction=float(np.mean(mine)) if solve is not None else 0.0, added_bases=added,
                      ik_first_pass=first_pass)


def _refuse_orphans(poses: A.Poses, drawable: np.ndarray) -> None:
    orphans = np.flatnonzero(~drawable.any(axis=1))
    if orphans.size:
        where = poses.position[orphans]
        raise ReachError(
            f"{orphans.size} of {len(drawable)} poses cannot be drawn from any collision-free base pose "
            f"(first at pose {orphans[0]}, x={where[0, 0]:.3f} y={where[0, 1]:.3f} z={where[0, 2]:.3f} m; "
            f"heights {where[:, 2].min():.2f}..{where[:, 2].max():.2f} m); the arm cannot reach them with "
            f"the pen perpendicular to the wall: move the drawing or use a robot with more reach")


def order_plan(poses: A.Poses, assignment: Assignment, wall_xy: np.ndarray, *, pen_change_time: float = 60.0,
               travel_time=None, color_mode: str = "auto") -> Ordering:
    """Phase 4: drop bases that draw nothing, order the rest along the wall, choose the base
    visits and the colour blocks of each (:func:`colors.plan_colors`, priced by
    ``travel_time(bases (V, 3)) -> s`` and ``pen_change_time`` s per change), and order each
    block's runs for short pen-up travel."""
    from . import colors

    pieces, bases = assignment.pieces, assignment.bases
    used = np.unique(pieces[:, 0])
    base_order = used[order_mod.order_bases(assignment.centres[used], wall_xy)]
    layer = colors.run_layers(pieces, poses.stroke, poses.stroke_layer)
    colours_at = {int(b): set(layer[pieces[:, 0] == b].tolist()) for b in base_order}
    travel = (lambda visits: travel_time(bases[np.asarray(visits, dtype=np.int64), :3])) if travel_time \
        else (lambda v: 0.0)
    plan = colors.plan_colors([int(b) for b in base_order], colours_at, pen_change_time, travel, color_mode)
    pos = poses.position
    sequence, run_layer, visit_base, visit_of = [], [], [], {}
    up_in = up_out = 0.0
    for v, (b, cs) in enumerate(plan.visits):
        visit_base.append(b)
        for c in cs:
            visit_of[(b, c)] = v
            mine = pieces[(pieces[:, 0] == b) & (layer == c)]
            starts, ends = pos[mine[:, 1]], pos[mine[:, 2]]
            o, r = order_mod.order_runs(starts, ends)
            up_in += order_mod.pen_up_length(starts, ends)
            up_out += order_mod.pen_up_length(starts, ends, o, r)
            for k in o:
                sequence.append((v, mine[k, 1], mine[k, 2], int(r[k])))
                run_layer.append(c)
    visit_base = np.asarray(visit_base, dtype=np.int64)
    point_base = np.full(len(pos), -1, dtype=np.int64)
    pose_layer = np.asarray(poses.stroke_layer, dtype=np.int64)[poses.stroke]
    for (b, c), v in visit_of.items():
        point_base[(assignment.point_base == b) & (pose_layer == c)] = v
    return Ordering(bases=bases[visit_base], base_order=visit_base,
                    sequence=np.array(sequence, dtype=np.int64).reshape(-1, 4),
                    point_base=point_base, pen_up_input=float(up_in), pen_up=float(up_out),
                    run_layer=np.asarray(run_layer, dtype=np.int64), pen_changes=plan.pen_changes,
                    color_mode=plan.mode, color_costs=plan.costs)


@progress.timed("cover")
def plan_cover(poses: A.Poses, reach: A.Reach, options: CoverOptions | None = None, *, seed: int = 0,
               **overrides) -> tuple[A.Plan, CoverReport]:
    """Plan the base poses that draw ``poses`` and split and order the drawing among them.

    poses : the drawing poses D′ (world, m) with their surface; reach : the arm's coverage map
    options : :class:`~ssk_cli.plan.options.CoverOptions` (default: its defaults), every knob's
    meaning, unit and default declared there; ``overrides`` replace single fields of it
    (``plan_cover(poses, reach, solver="ilp")``); seed : the RNG seed of the candidate sampling
    and the IK restarts.
    Returns the plan and a :class:`CoverReport`. The phases: :func:`build_universe` →
    :func:`choose_cover` → :func:`assign_and_verify` → :func:`order_plan` → time
    (:func:`plan_base_moves`, :func:`finish_motion`: the motion model of plan/motion.py).
    """
    import time as _time

    t0 = _time.perf_counter()
    o = CoverOptions.of(options, **overrides)
    check_cover_inputs(poses, reach)
    solver, universe, candidates, time_limit, verify_ik = o.solver, o.universe, o.candidates, o.time_limit, o.verify_ik
    speed_fraction, base_speed, clearance, speed, model_error = (o.speed_fraction, o.base_speed, o.clearance,
                                                                 o.speed, o.model_error)
    pen_change_time, coverage, lift, facing_deg, color_mode = (o.pen_change_time, o.coverage, o.lift,
                                                               o.facing_deg, o.color_mode)
    hop_asked, pen_lift = o.pen_lift, o.hop
    model = _coverage_model(poses, reach, coverage, lift, facing_deg,
                            offsets=(-model_error, model_error, pen_lift) if verify_ik else ())
    rng = np.random.default_rng(seed)
    report = CoverReport()
    space = build_universe(poses, reach, universe, report, model)
    cover = choose_cover(space, poses, solver=solver, candidates=candidates, rng=rng, time_limit=time_limit,
                         seed=seed, report=report)
    raw_solve = _ik_solver() if verify_ik else None
    ik_options = _ik_options(reach) if verify_ik else {}
    refuse = None
    if verify_ik and (model_error > 0 or hop_asked is not None):
        def refuse(bases, assigned, bad):
            return margin_mod.pose_refusal(raw_solve, bases, assigned, poses.position, poses.normal, bad, model_error,
                                           hop_asked, seed=seed, **ik_options)
    assignment = assign_and_verify(poses, space, cover, candidates=candidates, rng=rng, seed=seed,
                                   solve=margin_mod.margin_solver(raw_solve, model_error, pen_lift) if verify_ik else None,
                                   ik_options=ik_options, refuse=refuse)
    if verify_ik and o.check_motion:
        assignment.pieces, report.motion = _check_motion(
            assignment.pieces, poses, assignment.bases, assignment.q_of, raw_solve, seed, ik_options, lift, speed,
            verify=margin_mod.margin_solver(raw_solve, model_error, pen_lift))
        assignment.seams += report.motion.splits
        for i, b in report.motion.moved.items():
            assignment.point_base[i] = b
    ordering = order_plan(poses, assignment, space.wall_xy, pen_change_time=pen_change_time, color_mode=color_mode,
                          travel_time=lambda b: base_travel_time(b, space.wall_tree, reach.base_radius, clearance,
                                                                 base_speed))
    base_path = plan_base_moves(ordering.bases[:, :3], space.wall_tree, reach.base_radius, clearance)
    pen_down = A.runs_length(ordering.sequence, poses.position, poses.stroke)
    report.base_poses, report.added_bases, report.seams = len(ordering.bases), assignment.added_bases, assignment.seams
    report.ik_first_pass = assignment.ik_first_pass
    result = cover.result
    plan = A.Plan(
        base_pose=ordering.bases[:, :3], point_base=ordering.point_base, sequence=ordering.sequence, poses=poses,
        reach=reach, solver=solver, universe=universe, seed=int(seed), covered_fraction=float(cover.covered_fraction),
        reachable_fraction=assignment.reachable_fraction, pen_down_length=pen_down, pen_up_length=ordering.pen_up,
        estimated_time=0.0, base_path=base_path, optimality_gap=float(result.gap), pen_lift=float(pen_lift),
        draw_speed=float(speed), model_error=float(model_error),
        lower_bound=int(result.lower_bound), seams=int(assignment.seams), pen_up_length_input=ordering.pen_up_input,
        cover_size=int(report.cover_size), greedy_size=int(report.greedy_size), cover_pose=cover.cover_pose[:, :3],
        run_layer=ordering.run_layer, pen_changes=int(ordering.pen_changes), pen_change_time=float(pen_change_time),
        color_mode=ordering.color_mode, coverage=coverage,
        base_lift=None if lift is None else ordering.bases[:, 3],
        lift_min=0.0 if lift is None else float(lift[0]), lift_max=0.0 if lift is None else float(lift[1]),
        motion_splits=0 if report.motion is None else int(report.motion.splits),
    )
    report.timing = finish_motion(plan, motion_mod.Motion(joint_fraction=speed_fraction, base_speed=base_speed),
                                  raw_solve, model_error, seed, _ik_options(reach))
    report.time = _time.perf_counter() - t0
    return plan.validate(), report


def finish_motion(plan: A.Plan, motion, solve, model_error: float, seed: int, ik_options: dict) -> dict:
    """Phase 5: verify the plan's pen-up hops (when ``solve`` is given), set its per-run travel
    heights and its ``estimated_time`` from the motion model; return the time by kind of segment (s)."""
    motion = motion.with_plan(plan)
    if solve is not None:
        margin_mod.check_hops(plan, motion, solve, model_error, seed=seed, **ik_options)
        plan.run_travel = margin_mod.travel_heights(plan, motion, solve, seed=seed, **ik_options)
    timeline = motion_mod.plan_timeline(plan, motion, motion_mod.travel_configs(plan, motion, seed=seed,
                                                                                **ik_options))
    plan.estimated_time = timeline.total
    return timeline.by_kind()


def base_travel_time(bases: np.ndarray, wall_tree, base_radius: float, clearance: float, base_speed: float) -> float:
    """Seconds the base needs to drive through ``bases`` (V, 3) in order (:func:`plan_base_moves`,
    its legs timed by the motion model at ``base_speed``); quiet about tight drives."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SskWarning)
        path = plan_base_moves(np.asarray(bases, dtype=float).reshape(-1, 3), wall_tree, base_radius, clearance)
    return float(motion_mod.base_leg_times(path[:, :3], motion_mod.Motion(base_speed=base_speed)).sum())
