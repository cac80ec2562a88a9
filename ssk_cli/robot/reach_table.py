"""The arm's reach in 3-D: a table over (height, distance, approach azimuth, pen elevation).

The first arm joint turns about the vertical axis through the arm's mount, so whether the pen
tip can touch a point with a given pen axis depends only on four numbers measured from that axis:

* ``z``  the tip's height above the floor with the arm on its stock mount (m);
* ``d``  the tip's horizontal distance from the mount's vertical axis (m);
* ``psi`` the pen axis's horizontal direction minus the bearing of the tip from the mount (rad;
  0 = the pen points straight away from the mount);
* ``beta`` the pen axis's elevation above horizontal (rad).

:func:`compute_table` samples that box on a grid and asks the IK (``robot.ik``) for an FK-verified,
in-limits solution at every node, with the tip on the mount's +x bearing. :func:`lookup` then
answers for any tip and pen axis in a base frame: reachable when the grid nodes around it in
height and distance are, at its nearest pen angles, with a margin (the distance, in grid steps,
to the nearest unreachable node). A
lift under the arm only shifts ``z``. The plan's chosen poses are then verified by exact IK.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import artifacts as A
from ..errors import ReachError
from . import ik

#: grid steps: height and distance (m), azimuth and elevation (deg)
TABLE_STEP = 0.05
TABLE_ANGLE_STEP_DEG = 15.0
#: the azimuth and elevation half-ranges sampled (deg)
TABLE_AZIMUTH_DEG = 90.0
TABLE_ELEVATION_DEG = 45.0
#: the tip may lie at most this far (deg) to the side of the base's heading
BEARING_LIMIT_DEG = 100.0
TABLE_RESTARTS = 6


@dataclass(frozen=True)
class ReachTable:
    """``ok`` (Z, D, P, E) bool over the axes ``z`` (Z,) m, ``distance`` (D,) m, ``azimuth`` (P,)
    rad, ``elevation`` (E,) rad (all evenly spaced); ``margin`` (Z, D, P, E) grid steps to the
    nearest unreachable node (0 where unreachable); ``mount`` (2,) m, the mount axis in the base
    frame."""

    ok: np.ndarray
    z: np.ndarray
    distance: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    mount: np.ndarray

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        return self.z, self.distance, self.azimuth, self.elevation

    @property
    def max_distance(self) -> float:
        """Farthest reachable horizontal distance (m) at any node."""
        hit = np.flatnonzero(self.ok.any(axis=(0, 2, 3)))
        return float(self.distance[hit[-1]]) if hit.size else 0.0

    def height_band(self, elevation: float = 0.0) -> tuple[float, float]:
        """(low, high) m: the heights reachable from some distance and azimuth at the elevation
        node nearest ``elevation`` rad, on the stock mount; (nan, nan) if none."""
        e = int(np.argmin(np.abs(self.elevation - elevation)))
        hit = np.flatnonzero(self.ok[:, :, :, e].any(axis=(1, 2)))
        if hit.size == 0:
            return math.nan, math.nan
        return float(self.z[hit[0]]), float(self.z[hit[-1]])

    def margin(self) -> np.ndarray:
        """(Z, D, P, E) grid steps from each node to the nearest unreachable node or to the
        grid's outside (0 where unreachable): :func:`edt` of the table padded with unreachable."""
        padded = np.pad(self.ok, 1, constant_values=False)
        return edt(padded)[1:-1, 1:-1, 1:-1, 1:-1]


def edt(mask: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance (in grid steps) from each True cell of the bool array ``mask``
    (any shape, small: each axis at most a few hundred) to the nearest False cell, 0 on False
    cells; inf when there is no False cell. Separable: the squared distance along one axis,
    then per further axis the min-plus convolution d²(x) = min_j (d²(…j…) + (x − j)²)."""
    sq = np.where(np.asarray(mask, dtype=bool), np.inf, 0.0)
    for axis in range(sq.ndim):
        n = sq.shape[axis]
        step = (np.arange(n)[:, None] - np.arange(n)[None]) ** 2.0        # (x, j)
        moved = np.moveaxis(sq, axis, -1)                                  # (..., j)
        best = np.min(moved[..., None, :] + step, axis=-1)                 # (..., x)
        sq = np.moveaxis(best, -1, axis)
    return np.sqrt(sq)


def table_axes(chain: ik.ArmChain, urdf=None, pen_length=None, *, step: float = TABLE_STEP,
               angle_step_deg: float = TABLE_ANGLE_STEP_DEG) -> tuple[np.ndarray, ...]:
    """The table's axes: heights from the floor to above the arm's highest reach, distances up
    to its extent, azimuths and elevations within the sampled half-ranges."""
    from .reach import _chain_extent, reachable_height_bounds

    lo, hi = reachable_height_bounds(chain, urdf, pen_length)
    pen = float(np.linalg.norm(chain.post[:3, 3]))        # last joint to tip: the pen's reach
    first, extent = _chain_extent(chain)
    z_lo = max(0.0, math.floor((lo - pen) / step) * step)
    z_hi = math.ceil((hi + pen) / step) * step
    z = np.round(np.arange(z_lo, z_hi + step / 2, step), 9)
    d = np.round(np.arange(step, extent + step, step), 9)
    a_half = math.radians(TABLE_AZIMUTH_DEG)
    e_half = math.radians(TABLE_ELEVATION_DEG)
    da = math.radians(angle_step_deg)
    azim = np.linspace(-a_half, a_half, int(round(2 * a_half / da)) + 1)
    elev = np.linspace(-e_half, e_half, int(round(2 * e_half / da)) + 1)
    return z, d, azim, elev


def node_targets(z, d, azim, elev, mount) -> tuple[np.ndarray, np.ndarray]:
    """Tip positions (T, 3) and pen axes (T, 3) of every grid node, the tip on the mount's +x
    bearing; T = Z·D·P·E in C order of (z, d, azimuth, elevation)."""
    Z, D, P, E = np.meshgrid(z, d, azim, elev, indexing="ij")
    pos = np.column_stack([mount[0] + D.ravel(), np.full(Z.size, mount[1]), Z.ravel()])
    ce = np.cos(E.ravel())
    axes = np.column_stack([ce * np.cos(P.ravel()), ce * np.sin(P.ravel()), np.sin(E.ravel())])
    return pos, axes


def _solve_nodes(args) -> np.ndarray:
    pos, axes, urdf, pen_length, tip, restarts, seed = args
    chain = ik.arm_chain(urdf, pen_length, tip)
    pre = ik.wrist_shell_ok(pos, axes, chain)
    q_start = ik.facing_start(chain, pos)
    res = ik.solve_in_base(chain, pos, axes, q_start=q_start, restarts=restarts, seed=seed,
                           warm_start=False, prefilter=pre)
    return np.asarray(res.ok, dtype=bool)


def compute_table(*, urdf=None, pen_length=None, tip: str | None = ik.TIP, seed: int = 0,
                  workers: int = 2, restarts: int = TABLE_RESTARTS) -> ReachTable:
    """The reach table of the robot (see the module doc); ``workers`` processes."""
    chain = ik.arm_chain(urdf, pen_length, tip)
    mount = chain.pre[0][:2, 3].copy()
    z, d, azim, elev = table_axes(chain, urdf, pen_length)
    pos, axes = node_targets(z, d, azim, elev, mount)
    chunks = np.array_split(np.arange(len(pos)), max(1, int(workers)))
    jobs = [(pos[c], axes[c], None if urdf is None else str(urdf), pen_length, tip, restarts, seed)
            for c in chunks if c.size]
    from .. import workers as worker_processes      # stop together with the command on a signal

    flags = worker_processes.process_map(_solve_nodes, jobs, len(jobs))
    ok = np.concatenate(flags).reshape(len(z), len(d), len(azim), len(elev))
    if not ok.any():
        raise ReachError("the arm reaches no point with the pen at any tested angle; check the robot URDF")
    return ReachTable(ok=ok, z=z, distance=d, azimuth=azim, elevation=elev, mount=mount)


# ----------------------------------------------------------------------------------------
def relative_coordinates(points: np.ndarray, pen_axes: np.ndarray, base: np.ndarray, lift: float | np.ndarray,
                         mount: np.ndarray) -> tuple[np.ndarray, ...]:
    """Table coordinates of world tips ``points`` (N, 3) m with pen ``pen_axes`` (N, 3) unit from
    bases ``base`` (N, 3) or (3,) = (x, y, yaw) with the arm lifted by ``lift`` m ((N,) or scalar).

    Returns z (N,) m, d (N,) m, psi (N,) rad, beta (N,) rad and bearing (N,) rad (the tip's
    direction from the mount relative to the base heading).
    """
    base = np.broadcast_to(np.asarray(base, dtype=float), (len(points), 3))
    mx, my = mount_position(base, mount)
    heading = np.column_stack([np.cos(base[:, 2]), np.sin(base[:, 2])])
    return tip_coordinates(points, pen_axes, np.column_stack([mx, my]), heading, lift)


def tip_coordinates(points: np.ndarray, pen_axes: np.ndarray, mount_xy: np.ndarray, heading: np.ndarray,
                    lift, beta: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """:func:`relative_coordinates` from the mount axes' world (x, y) ``mount_xy`` (N, 2) m and
    the bases' unit headings ``heading`` (N, 2): z, d, psi, beta, bearing (N,) each. ``beta``
    (N,), the pen axes' elevation, when the caller has it already."""
    v = points[:, :2] - mount_xy
    d = np.hypot(v[:, 0], v[:, 1])
    # psi = the pen's horizontal direction minus the tip's bearing: the angle from v to the pen
    psi = np.arctan2(v[:, 0] * pen_axes[:, 1] - v[:, 1] * pen_axes[:, 0],
                     v[:, 0] * pen_axes[:, 0] + v[:, 1] * pen_axes[:, 1])
    if beta is None:
        beta = pen_elevation(pen_axes)
    psi = np.where(np.abs(beta) < 0.5 * np.pi - 1e-9, psi, 0.0)     # a vertical pen has no azimuth
    bearing = np.arctan2(heading[:, 0] * v[:, 1] - heading[:, 1] * v[:, 0],
                         heading[:, 0] * v[:, 0] + heading[:, 1] * v[:, 1])
    return points[:, 2] - lift, d, psi, beta, bearing


def pen_elevation(pen_axes: np.ndarray) -> np.ndarray:
    """(N,) rad: the elevation above horizontal of unit pen axes (N, 3)."""
    return np.arctan2(pen_axes[:, 2], np.hypot(pen_axes[:, 0], pen_axes[:, 1]))


def mount_position(base: np.ndarray, mount: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) (N,), (N,) m of the mount axis of bases (N, 3) = (x, y, yaw)."""
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    return base[:, 0] + c * mount[0] - s * mount[1], base[:, 1] + s * mount[0] + c * mount[1]


def cell_reachable(block: np.ndarray) -> np.ndarray:
    """(Z-1, D-1) bool: the (height, distance) cells where :func:`lookup` grants some pen angle."""
    return (block > 0).any(axis=(2, 3))


def maybe_reachable(table: ReachTable, cells: np.ndarray, z: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(N,) bool: tips at heights ``z`` (N,) m (stock mount) and distances ``d`` (N,) m whose
    (height, distance) cell is in the table and reachable at some pen angle (``cells`` =
    :func:`cell_reachable`); a cheap necessary test before :func:`lookup`."""
    inside = np.ones(len(z), dtype=bool)
    idx = []
    for values, axis in ((z, table.z), (d, table.distance)):
        f = (np.asarray(values, dtype=float) - axis[0]) / (axis[1] - axis[0])
        inside &= (f >= -1e-9) & (f <= len(axis) - 1 + 1e-9)
        idx.append(np.clip(np.floor(f + 1e-9).astype(np.int64), 0, len(axis) - 2))
    return inside & cells[idx[0], idx[1]]


def block_margin(margin: np.ndarray) -> np.ndarray:
    """(Z-1, D-1, P, E): the smallest node margin over the 4 (height, distance) corners of each
    grid cell, per azimuth and elevation node — what :func:`lookup` grants a point in that cell."""
    out = margin
    for axis in range(2):
        n = out.shape[axis]
        out = np.minimum(out.take(np.arange(n - 1), axis=axis), out.take(np.arange(1, n), axis=axis))
    return out


def lookup(table: ReachTable, block: np.ndarray, z, d, psi, beta, bearing) -> tuple[np.ndarray, np.ndarray]:
    """Reachability of (N,) table coordinates: ``ok`` (N,) bool and ``margin`` (N,) grid steps
    (0 where not ok). A point is reachable when the 4 grid nodes around its height and distance
    are, at the azimuth and elevation nodes nearest it (``block`` = :func:`block_margin` of the
    node margins; reach ends sharply in height and distance, changes slowly with the pen's
    angles), and its bearing is within :data:`BEARING_LIMIT_DEG`."""
    inside = np.abs(bearing) <= math.radians(BEARING_LIMIT_DEG)
    idx = []
    for k, (values, axis) in enumerate(zip((z, d, psi, beta), table.axes)):
        f = (np.asarray(values, dtype=float) - axis[0]) / (axis[1] - axis[0])
        if k < 2:
            inside &= (f >= -1e-9) & (f <= len(axis) - 1 + 1e-9)
            idx.append(np.clip(np.floor(f + 1e-9).astype(np.int64), 0, len(axis) - 2))
        else:
            inside &= (f >= -0.5) & (f <= len(axis) - 0.5)
            idx.append(np.clip(np.round(f).astype(np.int64), 0, len(axis) - 1))
    worst = np.where(inside, block[tuple(idx)], 0.0)
    return worst > 0, worst


def reach_parameters(*, pen_length, tip, seed, restarts=TABLE_RESTARTS) -> dict:
    """What determines a table (the cache key, with the URDF text)."""
    return {"table": "zdpe-1", "step": TABLE_STEP, "angle_step_deg": TABLE_ANGLE_STEP_DEG,
            "azimuth_deg": TABLE_AZIMUTH_DEG, "elevation_deg": TABLE_ELEVATION_DEG,
            "pen_length": None if pen_length is None else float(pen_length), "tip": tip, "seed": int(seed),
            "restarts": int(restarts)}


def attach(reach: A.Reach, table: ReachTable) -> A.Reach:
    """``reach`` with the table's datasets added (a new artifact)."""
    return dataclasses.replace(reach, table=table.ok, table_z=table.z, table_distance=table.distance,
                               table_azimuth=table.azimuth, table_elevation=table.elevation,
                               table_mount=table.mount).validate()


def from_reach(reach: A.Reach) -> ReachTable | None:
    """The table a reach map holds, or None (a map made before 3-D coverage)."""
    if reach.table is None or reach.table_z is None:
        return None
    return ReachTable(ok=np.asarray(reach.table, dtype=bool), z=reach.table_z, distance=reach.table_distance,
                      azimuth=reach.table_azimuth, elevation=reach.table_elevation, mount=reach.table_mount)


def table_reach(table: ReachTable, *, urdf=None, pen_length=None, tip: str | None = ik.TIP,
                safety: float = 0.05) -> A.Reach:
    """A reach map made of the table alone: ``cells`` = the nodes reachable with the pen
    horizontal and straight out (base frame), the slab = the table's height band there, and
    no coverage circle (radius 0: the slab model is not available from it)."""
    from .reach import _pen_length_attribute, base_radius

    e0 = int(np.argmin(np.abs(table.elevation)))
    p0 = int(np.argmin(np.abs(table.azimuth)))
    zi, di = np.nonzero(table.ok[:, :, p0, e0])
    cells = np.column_stack([table.mount[0] + table.distance[di], np.full(zi.size, table.mount[1]), table.z[zi]])
    lo, hi = table.height_band(0.0)
    reach = A.Reach(cells=cells, resolution=float(table.z[1] - table.z[0]), cone_deg=0.0, z_min=lo, z_max=hi,
                    coverage_radius=0.0, coverage_offset=0.0, base_radius=base_radius(safety, urdf=urdf, tip=tip),
                    robot=ik.robot_cell(urdf, tip).record(), tip_link=ik.robot_cell(urdf, tip).tip, pen_length=_pen_length_attribute(urdf, pen_length),
                    safety=float(safety))
    return attach(reach, table)


def cached_table_reach(*, urdf=None, pen_length=None, tip: str | None = ik.TIP, seed: int = 0,
                       safety: float = 0.05, use_cache: bool = True, on_miss=None) -> tuple[A.Reach, bool]:
    """:func:`table_reach` through the reach-map cache; returns (reach, lookup) as
    ``reach.cached_reach`` does."""
    from pathlib import Path

    from . import cache
    from .reach import robot_text

    params = reach_parameters(pen_length=pen_length, tip=tip, seed=seed)
    params["safety"] = float(safety)
    if urdf is not None:
        params["urdf"] = str(Path(urdf).resolve())

    def compute():
        if on_miss is not None:
            on_miss()
        return table_reach(compute_table(urdf=urdf, pen_length=pen_length, tip=tip, seed=seed), urdf=urdf,
                           pen_length=pen_length, tip=tip, safety=safety)

    return cache.cached_reach(robot_text(urdf, pen_length, tip), params, compute, use_cache=use_cache)
