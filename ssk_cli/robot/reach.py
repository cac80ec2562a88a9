"""The coverage (reachability) map of the arm and its circles C and B (paper §VI-B, Fig. 6).

A cell p_d of a grid in the base frame, inside the height slab, is reachable when IK finds an
FK-verified joint solution within the joint limits for *every* tested pen axis r_d (the paper:
"for all r_d"): the forward axis (base +x) and four axes on the edge of the cone of half-angle
``cone_deg`` about it (up, down, left, right); the roll about the pen axis is free.

Coverage circle C (centre (coverage_offset, 0), radius coverage_radius): among centres on the base
x axis, the circle maximising the area of C − B such that every grid column (x, y) inside C and
outside B is reachable at *every* tested height of the slab; its radius keeps half a cell clear of
the nearest unreachable column. So C − B is conservative at the grid resolution.
Base circle B: centred at the base origin, radius = half the footprint diagonal + ``safety``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import artifacts as A
from .. import tolerances
from ..errors import ReachError
from . import ik, model
from .options import ReachOptions

DEFAULT_CONE_DEG = tolerances.REACH_CONE_DEG
DEFAULT_Z_RANGE = tolerances.REACH_Z_RANGE      # m: a 0.5 m tall drawing centred on the shoulder height
DEFAULT_SAFETY = tolerances.REACH_SAFETY
DEFAULT_RESTARTS = 6


def pen_axes(cone_deg: float) -> np.ndarray:
    """The tested pen axes (k, 3) in the base frame: +x, then 4 on the cone's edge (if cone > 0)."""
    axes = [np.array([1.0, 0.0, 0.0])]
    if cone_deg > 0:
        c, s = math.cos(math.radians(cone_deg)), math.sin(math.radians(cone_deg))
        axes += [np.array(v) for v in ((c, 0.0, s), (c, 0.0, -s), (c, s, 0.0), (c, -s, 0.0))]
    return np.array(axes)


def height_levels(z_range, resolution: float) -> np.ndarray:
    """Tested heights (m): both slab ends and evenly spaced levels at most ``resolution`` apart."""
    z_min, z_max = z_range
    count = max(1, int(math.ceil((z_max - z_min) / resolution - 1e-9)) + 1)
    return np.linspace(z_min, z_max, count) if z_max > z_min else np.array([z_min])


def _chain_extent(chain: ik.ArmChain) -> tuple[np.ndarray, float]:
    """First arm joint's position at q = 0 (3,) and an upper bound on the tip's distance from it."""
    first = chain.pre[0][:3, 3]
    links = sum(float(np.linalg.norm(chain.pre[k][:3, 3])) for k in range(1, chain.dof))
    return first, links + float(np.linalg.norm(chain.post[:3, 3]))


def workspace_grid(chain: ik.ArmChain, resolution: float, levels: np.ndarray) -> np.ndarray:
    """Cells (T, 3) of the grid (x, y multiples of ``resolution``) that any arm posture could reach."""
    first, extent = _chain_extent(chain)
    lo = np.floor((first[:2] - extent) / resolution) - 1
    hi = np.ceil((first[:2] + extent) / resolution) + 1
    xs = np.arange(lo[0], hi[0] + 1) * resolution
    ys = np.arange(lo[1], hi[1] + 1) * resolution
    X, Y, Z = np.meshgrid(xs, ys, levels, indexing="ij")
    cells = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    near = np.linalg.norm(cells - first, axis=1) <= extent + resolution
    return cells[near]


def _solve_chunk(args) -> np.ndarray:
    """Worker: reachable flags for a chunk of cells (all pen axes)."""
    cells, urdf, pen_length, tip, axes, restarts, seed = args
    chain = ik.arm_chain(urdf, pen_length, tip)
    alive = np.ones(len(cells), dtype=bool)
    q_start = ik.facing_start(chain, cells)      # the first joint turned toward the cell
    for axis in axes:
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        axis_rows = np.broadcast_to(axis, (idx.size, 3))
        pre = ik.wrist_shell_ok(cells[idx], axis_rows, chain)
        res = ik.solve_in_base(chain, cells[idx], axis_rows, q_start=q_start[idx],
                               restarts=restarts, seed=seed, warm_start=False, prefilter=pre)
        alive[idx[~res.ok]] = False
    return alive


def reachable_height_bounds(chain: ik.ArmChain, urdf=None, pen_length=None) -> tuple[float, float]:
    """(low, high) m: heights the tip can possibly reach with a horizontal pen (a necessary bound):
    the shoulder's height ± the outer radius of the chain's reach shell (``ik.chain_shell``; with
    the pen horizontal the shell's wrist point is at the tip's height)."""
    shell = ik.chain_shell(chain)
    return float(shell.shoulder[2] - shell.outer), float(shell.shoulder[2] + shell.outer)


def reachable_cells(cells: np.ndarray, *, urdf=None, pen_length=None, tip=ik.TIP, cone_deg=DEFAULT_CONE_DEG,
                    restarts: int = DEFAULT_RESTARTS, seed: int = 0, workers: int = 2,
                    min_chunk: int = 4000) -> np.ndarray:
    """(T,) bool: which base-frame ``cells`` (T, 3) are reachable for every tested pen axis.

    Cells are split into at most 4 x ``workers`` chunks of at least ``min_chunk`` cells over
    ``workers`` processes (the vectorised solver's cost is per iteration, so tiny chunks only add overhead). The
    result does not depend on ``workers``: each cell's attempts depend only on the cell and seed."""
    axes = pen_axes(cone_deg)
    workers = max(1, int(workers))
    n_chunks = max(1, min(4 * workers, len(cells) // max(1, int(min_chunk))))   # a few per worker: progress
    chunks = np.array_split(np.arange(len(cells)), n_chunks)
    jobs = [(cells[c], None if urdf is None else str(urdf), pen_length, tip, axes, restarts, seed)
            for c in chunks if c.size]
    if not jobs:
        return np.zeros(0, dtype=bool)
    from .. import workers as worker_processes      # stop together with the command on a signal

    flags = worker_processes.process_map(_solve_chunk, jobs, workers, "reach", "chunks of cells")
    return np.concatenate(flags) if flags else np.zeros(0, dtype=bool)


def base_radius(safety: float = DEFAULT_SAFETY, *, urdf=None, tip=ik.TIP) -> float:
    """Radius (m) of the base bounding circle B: the cell's footprint radius (from the base
    link's collision geometry, robot.cell) + ``safety``."""
    return ik.robot_cell(urdf, tip).footprint_radius + float(safety)


def _lens_area(r1: float, r2: float, d: float) -> float:
    """Area of the intersection of two disks of radii r1, r2 with centres d apart."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = r1 * r1 * math.acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    a2 = r2 * r2 * math.acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2))
    k = 0.5 * math.sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))
    return a1 + a2 - k


def coverage_circle(tested: np.ndarray, reachable: np.ndarray, resolution: float, b_radius: float) -> tuple[float, float]:
    """(offset, radius) of C from the tested cells (T, 3) and their flags (T,); see the module doc."""
    cols, inverse = np.unique(np.round(tested[:, :2] / resolution).astype(np.int64), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    all_heights = np.ones(len(cols), dtype=bool)
    np.logical_and.at(all_heights, inverse, reachable)
    # columns never tested lie beyond the arm's extent: unreachable too; pad the grid with a ring
    lo, hi = cols.min(axis=0) - 1, cols.max(axis=0) + 1
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    good = np.zeros(len(grid), dtype=bool)
    flat = (cols[:, 0] - lo[0]) * (hi[1] - lo[1] + 1) + (cols[:, 1] - lo[1])
    good[flat] = all_heights
    xy = grid * resolution
    outside_b = np.linalg.norm(xy, axis=1) > b_radius
    bad = xy[~good & outside_b]
    ok_pts = xy[good & outside_b]
    if ok_pts.size == 0:
        return 0.0, 0.0
    best = (0.0, 0.0, 0.0)
    offsets = np.arange(0.0, xy[:, 0].max() + resolution, resolution / 2.0)
    for c in offsets:
        r = float(np.min(np.hypot(bad[:, 0] - c, bad[:, 1]))) - resolution / 2.0
        if r <= 0:
            continue
        inside = np.hypot(ok_pts[:, 0] - c, ok_pts[:, 1]) <= r
        if not np.any(inside):
            continue
        area = math.pi * r * r - _lens_area(r, b_radius, abs(c))
        if area > best[0] + 1e-12:
            best = (area, float(c), r)
    return best[1], best[2]


def compute_reach(options: ReachOptions | None = None, *, urdf=None, pen_length=None, tip: str | None = ik.TIP,
                  seed: int = 0, restarts: int = DEFAULT_RESTARTS, **overrides) -> A.Reach:
    """The reach map of the robot for the height slab ``z_range`` = (z_min, z_max) m (world = base heights).

    options : :class:`~ssk_cli.robot.options.ReachOptions` (default: its defaults; ``overrides``
    replace single fields): ``resolution`` m grid step, ``cone_deg`` half-angle of the pen-axis
    cone about base +x, ``z_range``, ``safety`` m added to B's radius, ``workers`` processes.
    The robot: ``urdf`` (default: the built-in one, with ``pen_length`` m), its pen-tip link
    ``tip``. Raises ReachError if nothing in the slab is reachable.
    """
    o = ReachOptions.of(options, **overrides)
    resolution, cone_deg, safety, workers = o.resolution, o.cone_deg, o.safety, o.workers
    z_min, z_max = o.z_range
    chain = ik.arm_chain(urdf, pen_length, tip)
    levels = height_levels((z_min, z_max), resolution)
    tested = workspace_grid(chain, resolution, levels)
    lo, hi = reachable_height_bounds(chain, urdf, pen_length)
    if tested.size == 0 or z_max < lo or z_min > hi:
        raise ReachError(f"the slab {z_min:.2f}..{z_max:.2f} m is out of the arm's reach: with the pen horizontal "
                         f"it reaches heights of about {lo:.2f} to {hi:.2f} m; give a `z_range` inside that")
    flags = reachable_cells(tested, urdf=urdf, pen_length=pen_length, tip=tip, cone_deg=cone_deg,
                            restarts=restarts, seed=seed, workers=workers)
    cells = tested[flags]
    if cells.size == 0:
        raise ReachError(f"no cell between heights {z_min:.2f} and {z_max:.2f} m is reachable with the pen "
                         f"within {cone_deg:g} deg of horizontal; choose a `z_range` inside the arm's reach "
                         f"(about {lo:.2f} to {hi:.2f} m)")
    b_radius = base_radius(safety, urdf=urdf, tip=tip)
    offset, radius = coverage_circle(tested, flags, resolution, b_radius)
    if radius <= 0.0:
        per_level = [f"{z:.2f}" for z in levels if np.any(flags[np.isclose(tested[:, 2], z)])]
        raise ReachError(f"no part of the floor plan outside the base circle is reachable at every height from "
                         f"{z_min:.2f} to {z_max:.2f} m (reachable levels: {', '.join(per_level) or 'none'}); "
                         "narrow `z_range` or the `cone`")
    return A.Reach(cells=cells, tested_cells=tested, resolution=resolution, cone_deg=float(cone_deg), z_min=z_min,
                   z_max=z_max, coverage_radius=radius, coverage_offset=offset, base_radius=b_radius,
                   robot=ik.robot_cell(urdf, tip).record(), tip_link=ik.robot_cell(urdf, tip).tip, pen_length=_pen_length_attribute(urdf, pen_length),
                   safety=float(safety))


def _pen_length_attribute(urdf, pen_length) -> float:
    """The ``pen_length`` stored in the map: the built-in robot's pen (m); 0 = defined by the URDF."""
    if urdf is not None:
        return 0.0
    return float(tolerances.PEN_LENGTH if pen_length is None else pen_length)


def reach_parameters(*, resolution, cone_deg, z_range, pen_length, tip, safety, seed, restarts=DEFAULT_RESTARTS) -> dict:
    """The parameters that determine a reach map (the cache key, with the URDF text)."""
    return {"resolution": float(resolution), "cone_deg": float(cone_deg), "z_range": [float(v) for v in z_range],
            "pen_length": None if pen_length is None else float(pen_length), "tip": tip, "safety": float(safety),
            "seed": int(seed), "restarts": int(restarts), "algorithm": "dls-2"}


def robot_text(urdf=None, pen_length=None, tip=ik.TIP) -> bytes:
    """The bytes that define the robot (for the cache key): its URDF, and its cell file if any."""
    cell = ik.robot_cell(urdf, tip)
    if pen_length is not None and cell.builtin:
        return model.urdf_text(pen_length).encode()
    data = Path(cell.urdf).read_bytes()
    if cell.embedded_cell is not None:      # an artifact's copy (robot.embedded): its cell text, no file
        return (cell.embedded_cell.encode() + b"\0" + data) if cell.embedded_cell else data
    if str(cell.source).lower().endswith(".toml"):
        data = Path(cell.source).read_bytes() + b"\0" + data
    return data


def cached_reach(options: ReachOptions | None = None, *, on_miss=None, urdf=None, pen_length=None,
                 tip: str | None = ik.TIP, seed: int = 0, restarts: int = DEFAULT_RESTARTS,
                 **overrides) -> tuple[A.Reach, bool]:
    """:func:`compute_reach` (same arguments) through the cache (``robot.cache``; not with
    ``use_cache`` False); returns (reach, lookup): ``lookup`` (a ``cache.Lookup``) is false unless
    the cache was hit and says whether the map was stored. ``on_miss()`` is called before a map
    is computed (e.g. to tell the user it takes a while)."""
    from . import cache

    o = ReachOptions.of(options, **overrides)
    params = reach_parameters(resolution=o.resolution, cone_deg=o.cone_deg, z_range=o.z_range,
                              pen_length=pen_length, tip=tip, safety=o.safety, seed=seed, restarts=restarts)
    if urdf is not None:
        params["urdf"] = str(Path(urdf).resolve())     # the map names its URDF: keep it right
    text = robot_text(urdf, pen_length, tip)

    def compute():
        if on_miss is not None:
            on_miss()
        return compute_reach(o, urdf=urdf, pen_length=pen_length, tip=tip, seed=seed, restarts=restarts)

    return cache.cached_reach(text, params, compute, use_cache=o.use_cache)
