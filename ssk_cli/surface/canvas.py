"""The paper's test walls (its Table IV, Figs. 10-13) as meshes or simulated RGB-D scans.

Every wall stands on the floor (z from 0 up), is centred on x = 0 and faces a robot at -y:
its drawing side's normals point toward -y, its nearest point lies on y = 0 and its bounding
box spans y in [0, depth]. Sizes are bounding boxes, width (x) x depth (y) x height (z):

- ``plane``: a flat wall, default 2.6 x 0 x 2.0 m.
- ``column``: a circular column seen from outside (convex toward the robot), Table IV
  "circular" 260 x 30 x 200 cm: an arc of chord 2.6 m and sagitta 0.3 m (radius 2.967 m).
- ``wave``: 1.5 periods of a sine across the width, Table IV 290 x 20 x 170 cm.
- ``curved``: a concave arc (bending away from the robot), Table IV 260 x 15 x 180 cm.
- ``hemisphere``: the dome of Fig. 13 facing the robot, default radius 0.3 m (0.6 x 0.3 x 0.6 m);
  other width/depth/height make it a half-ellipsoid.

``grid = (columns, rows)`` sets the tessellation of the four sheets (vertices = columns x rows,
triangles = 2 (columns - 1)(rows - 1)). Table IV's counts come out exactly as triangles with two
rows: column (49, 2) -> 98 vertices / 96 faces, wave (97, 2) -> 194 / 192, curved (376, 2) ->
752 / 750. For the hemisphere ``grid = (rim points, rings)``. Without ``grid`` the spacing is
about 2 cm.
"""

from __future__ import annotations

import numpy as np

from ..errors import UsageError

KINDS = ("plane", "column", "wave", "curved", "hemisphere")
#: default (width, depth, height) in metres
DEFAULT_SIZE = {
    "plane": (2.6, 0.0, 2.0),
    "column": (2.6, 0.3, 2.0),
    "wave": (2.9, 0.2, 1.7),
    "curved": (2.6, 0.15, 1.8),
    "hemisphere": (0.6, 0.3, 0.6),
}
DEFAULT_SPACING = 0.02          # metres between grid vertices when no grid is given
WAVE_PERIODS = 1.5
CAMERA_DISTANCE = 2.0           # simulated camera: this far in front of the wall's y = 0 face, m
OUTLIER_FRACTION = 0.005        # flying pixels in a simulated scan
_PROFILE_SAMPLES = 8193


MIN_SIZE = 0.05   # metres: smaller test walls cannot hold a pen stroke
MAX_SIZE = 100.0  # metres


def wall_size(kind: str, width=None, depth=None, height=None) -> tuple[float, float, float]:
    """(width, depth, height) in metres with the kind's defaults filled in, checked."""
    if kind not in KINDS:
        raise UsageError(f"unknown canvas '{kind}'; choose one of {', '.join(KINDS)}")
    w0, d0, h0 = DEFAULT_SIZE[kind]
    if kind == "hemisphere" and width is not None:
        # one number scales the dome: a sphere of that diameter unless depth/height are given
        d0, h0 = width / 2.0, width
    w = w0 if width is None else float(width)
    d = d0 if depth is None else float(depth)
    h = h0 if height is None else float(height)
    if not (w > 0 and h > 0 and np.isfinite(w) and np.isfinite(h)):
        raise UsageError(f"`width` and `height` must be positive metres, got {w:g} and {h:g}")
    if min(w, h) < MIN_SIZE or max(w, h, d) > MAX_SIZE:
        raise UsageError(f"a test wall must be {MIN_SIZE * 100:g} cm to {MAX_SIZE:g} m in each direction, "
                         f"got {w:g} x {d:g} x {h:g} m (width x depth x height)")
    if kind == "plane" and depth is not None and float(depth) != 0.0:
        raise UsageError("a plane has no depth: leave out `depth` (or use 'curved' for a bent wall)")
    if not (d >= 0 and np.isfinite(d)):
        raise UsageError(f"`depth` must be zero or positive metres, got {d:g}")
    if kind in ("column", "curved") and not d > 0:
        raise UsageError(f"a {kind} needs `depth` > 0 (the arc's sagitta, metres)")
    if kind in ("column", "curved") and d > w / 2:
        raise UsageError(f"a {kind}'s `depth` {d:g} m is more than half its width {w:g} m; "
                         f"an arc can be at most a half circle")
    if kind == "hemisphere" and not d > 0:
        raise UsageError("a hemisphere needs `depth` > 0 (how far the dome stands out, metres)")
    return w, d, h


# ----------------------------------------------------------------------------------------
# the sheets: a profile curve (x(t), y(t)), t in [0, 1], extruded from z = 0 to z = height
def _arc_radius(width: float, depth: float) -> float:
    return (width * width / 4.0 + depth * depth) / (2.0 * depth)


def _profile(kind: str, width: float, depth: float, t: np.ndarray):
    """Points (x, y) of the profile and their derivatives d/dt."""
    t = np.asarray(t, dtype=float)
    if kind == "plane":
        return width * (t - 0.5), np.zeros_like(t), np.full_like(t, width), np.zeros_like(t)
    if kind == "wave":
        k = 2.0 * np.pi * WAVE_PERIODS
        y = 0.5 * depth * (1.0 - np.cos(k * t))
        return width * (t - 0.5), y, np.full_like(t, width), 0.5 * depth * k * np.sin(k * t)
    radius = _arc_radius(width, depth)
    half_angle = np.arcsin(min(1.0, width / (2.0 * radius)))
    phi = half_angle * (2.0 * t - 1.0)
    dphi = 2.0 * half_angle
    x = radius * np.sin(phi)
    dx = radius * np.cos(phi) * dphi
    if kind == "column":       # centre of curvature behind the wall (y = radius)
        return x, radius * (1.0 - np.cos(phi)), dx, radius * np.sin(phi) * dphi
    # curved: centre of curvature on the robot's side (y = depth - radius)
    return x, depth - radius * (1.0 - np.cos(phi)), dx, -radius * np.sin(phi) * dphi


def _arc_length_table(kind, width, depth):
    t = np.linspace(0.0, 1.0, _PROFILE_SAMPLES)
    x, y, _, _ = _profile(kind, width, depth, t)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return t, s


def _sheet_frame(kind, width, depth, t, z):
    """Positions (n, 3) and unit normals toward -y (n, 3) at profile parameter t, height z."""
    x, y, dx, dy = _profile(kind, width, depth, t)
    speed = np.hypot(dx, dy)
    # the tangent (dx, dy) turned by -90 degrees points to the robot side (-y)
    normal = np.column_stack([dy / speed, -dx / speed, np.zeros_like(x)])
    return np.column_stack([x, y, z]), normal


# ----------------------------------------------------------------------------------------
# the dome: directions d = (sin(theta) cos(phi), -cos(theta), sin(theta) sin(phi)) around -y
def _dome_frame(width, depth, height, disk_xy):
    """Positions and outward unit normals of the half-ellipsoid at disk coordinates (n, 2)
    whose radius is the polar angle theta in [0, pi/2] from the -y axis."""
    theta = np.hypot(disk_xy[:, 0], disk_xy[:, 1])
    phi = np.arctan2(disk_xy[:, 1], disk_xy[:, 0])
    unit = np.column_stack([np.sin(theta) * np.cos(phi), -np.cos(theta), np.sin(theta) * np.sin(phi)])
    semi = np.array([width / 2.0, depth, height / 2.0])
    centre = np.array([0.0, depth, height / 2.0])
    normal = unit / semi                  # gradient of the ellipsoid's implicit function
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return centre + unit * semi, normal


def _dome_disk(n_rim: int, n_rings: int) -> np.ndarray:
    """Disk coordinates: concentric rings of radius up to pi/2, about n_rim * k / n_rings points each."""
    rings = [np.zeros((1, 2))]
    for k in range(1, n_rings + 1):
        count = max(6, int(round(n_rim * k / n_rings)))
        angle = 2.0 * np.pi * np.arange(count) / count
        radius = 0.5 * np.pi * k / n_rings
        rings.append(radius * np.column_stack([np.cos(angle), np.sin(angle)]))
    return np.vstack(rings)


# ----------------------------------------------------------------------------------------
# bumps
def _bump_field(rng, extent_u, extent_v, amplitude):
    """A smooth random height field h(u, v) (sum of Gaussians) with max |h| = amplitude."""
    area = (extent_u[1] - extent_u[0]) * (extent_v[1] - extent_v[0])
    count = int(max(4, round(area / 0.15)))
    scale = np.sqrt(area)
    centre_u = rng.uniform(*extent_u, count)
    centre_v = rng.uniform(*extent_v, count)
    sigma = rng.uniform(0.06, 0.14, count) * scale
    weight = rng.uniform(-1.0, 1.0, count)

    def raw(u, v):
        du = np.subtract.outer(np.asarray(u, float), centre_u)
        dv = np.subtract.outer(np.asarray(v, float), centre_v)
        return np.exp(-(du * du + dv * dv) / (2.0 * sigma * sigma)) @ weight

    gu, gv = np.meshgrid(np.linspace(*extent_u, 160), np.linspace(*extent_v, 160))
    peak = float(np.abs(raw(gu.ravel(), gv.ravel())).max())
    factor = amplitude / peak if peak > 0 else 0.0
    return lambda u, v: factor * raw(u, v)


def _grid_faces(columns: int, rows: int) -> np.ndarray:
    """Two triangles per grid quad, wound so that +x (columns) x +z (rows) gives -y normals."""
    i, j = np.meshgrid(np.arange(columns - 1), np.arange(rows - 1), indexing="ij")
    a = (i * rows + j).ravel()
    b = a + rows          # next column
    c = a + 1             # next row
    d = b + 1
    return np.concatenate([np.column_stack([a, b, c]), np.column_stack([b, d, c])]).astype(np.int64)


def _check_grid(grid, kind):
    if grid is None:
        return None
    try:
        columns, rows = (int(g) for g in grid)
    except (TypeError, ValueError):
        raise UsageError(f"`grid` must be COLUMNSxROWS integers, got {grid!r}") from None
    if kind == "hemisphere":
        if columns < 6 or rows < 1:
            raise UsageError(f"a hemisphere's `grid` is RIMxRINGS with RIM >= 6 and RINGS >= 1, got {columns}x{rows}")
    elif columns < 2 or rows < 2:
        raise UsageError(f"`grid` needs at least 2 columns and 2 rows, got {columns}x{rows}")
    if columns * rows > 5_000_000:
        raise UsageError(f"`grid` {columns}x{rows} is too fine (over 5 million vertices)")
    return columns, rows


# ----------------------------------------------------------------------------------------
def make_canvas(kind: str, *, width=None, height=None, depth=None, grid=None, bumps: float = 0.0,
                points: int | None = None, noise: float = 0.0, seed: int = 0):
    """A test wall in the world frame.

    Returns (vertices (V, 3), faces (F, 3)) in metres, normals of the face winding toward -y,
    or with ``points = N`` a simulated scan (M, 3): N points drawn area-uniformly on the wall,
    those facing away from the camera at :func:`scan_viewpoint` dropped, Gaussian noise of
    ``noise`` metres along the normal, plus 0.5 % flying-pixel outliers in front of the wall.
    ``bumps`` (metres) adds smooth random bumps of that peak height along the normal.
    The same ``seed`` gives the same bumps with or without ``points``.
    """
    w, d, h = wall_size(kind, width, depth, height)
    grid = _check_grid(grid, kind)
    bumps = float(bumps or 0.0)
    noise = float(noise or 0.0)
    if not (np.isfinite(bumps) and bumps >= 0):
        raise UsageError(f"`bumps` must be a height >= 0 in metres, got {bumps:g}")
    if not (np.isfinite(noise) and noise >= 0):
        raise UsageError(f"`noise` must be a standard deviation >= 0 in metres, got {noise:g}")
    if points is not None and not int(points) >= 3:
        raise UsageError(f"`points` must be at least 3, got {points}")
    size = max(w, h, d)
    for name, value in (("bumps", bumps), ("noise", noise)):  # beyond the wall's size: overflow, nan geometry
        if value > size:
            raise UsageError(f"`{name}` {value:g} m exceeds the wall's size ({size:g} m); give at most {size:g}")
    bump_rng = np.random.default_rng([int(seed), 1])
    scan_rng = np.random.default_rng([int(seed), 2])

    if kind == "hemisphere":
        return _dome_canvas(w, d, h, grid, bumps, points, noise, bump_rng, scan_rng)
    return _sheet_canvas(kind, w, d, h, grid, bumps, points, noise, bump_rng, scan_rng)


def _dome_canvas(w, d, h, grid, bumps: float, points, noise: float, bump_rng, scan_rng):
    """:func:`make_canvas` of the hemisphere (a half-ellipsoid of width w, depth d, height h m)."""
    reach = 0.5 * np.pi        # disk radius in the dome's parameter plane
    radius = max(w / 2.0, d, h / 2.0)
    field = _bump_field(bump_rng, (-reach * radius, reach * radius), (-reach * radius, reach * radius),
                        bumps) if bumps > 0 else None

    def place(disk_xy):
        pos, nrm = _dome_frame(w, d, h, disk_xy)
        if field is not None:
            # bumps vanish toward the rim so the dome keeps its footprint
            fade = np.cos(np.hypot(disk_xy[:, 0], disk_xy[:, 1]))
            pos = pos + (field(radius * disk_xy[:, 0], radius * disk_xy[:, 1]) * fade)[:, None] * nrm
        return pos, nrm

    if points is None:
        from scipy.spatial import Delaunay

        if grid is None:
            grid = (max(12, int(round(np.pi * (w + h) / 2 / DEFAULT_SPACING))),
                    max(2, int(round(np.pi / 2 * radius / DEFAULT_SPACING))))
        disk = _dome_disk(*grid)
        faces = np.asarray(Delaunay(disk).simplices, dtype=np.int64)
        a, b, c = disk[faces[:, 0]], disk[faces[:, 1]], disk[faces[:, 2]]
        cw = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) < 0
        faces[cw] = faces[cw][:, ::-1]
        # disk (x, z)-like coordinates counter-clockwise -> normals toward -y at the apex
        return place(disk)[0], faces
    n = int(points)
    # uniform on the sphere's cap: cos(theta) uniform in [0, 1] (exact for a sphere,
    # approximate for a half-ellipsoid)
    theta = np.arccos(scan_rng.uniform(0.0, 1.0, n))
    phi = scan_rng.uniform(-np.pi, np.pi, n)
    pos, nrm = place(np.column_stack([theta * np.cos(phi), theta * np.sin(phi)]))
    return _simulate_scan(pos, nrm, scan_rng, noise, (0.0, -CAMERA_DISTANCE, 0.5 * h), w, d, h)


def _sheet_canvas(kind: str, w, d, h, grid, bumps: float, points, noise: float, bump_rng, scan_rng):
    """:func:`make_canvas` of a wall swept along the floor (plane, curved, wave, column, ...)."""
    table_t, table_s = _arc_length_table(kind, w, d)
    length = float(table_s[-1])
    field = _bump_field(bump_rng, (0.0, length), (0.0, h), bumps) if bumps > 0 else None

    def place(t, z):
        pos, nrm = _sheet_frame(kind, w, d, t, z)
        if field is not None:
            pos = pos + field(np.interp(t, table_t, table_s), z)[:, None] * nrm
        return pos, nrm

    if points is None:
        if grid is None:
            # columns - 1 a multiple of 6, so that the arcs' centre and the wave's crests
            # (t = 1/2, 1/3, 2/3) are vertices and the bounding box is exact
            intervals = 6 * max(1, int(np.ceil(length / DEFAULT_SPACING / 6)))
            grid = (intervals + 1, max(2, int(round(h / DEFAULT_SPACING)) + 1))
        columns, rows = grid
        t, z = np.meshgrid(np.linspace(0.0, 1.0, columns), np.linspace(0.0, h, rows), indexing="ij")
        return place(t.ravel(), z.ravel())[0], _grid_faces(columns, rows)
    n = int(points)
    # uniform in (arc length, height) is area-uniform on the unbumped sheet
    s = scan_rng.uniform(0.0, length, n)
    z = scan_rng.uniform(0.0, h, n)
    pos, nrm = place(np.interp(s, table_s, table_t), z)
    return _simulate_scan(pos, nrm, scan_rng, noise, (0.0, -CAMERA_DISTANCE, 0.5 * h), w, d, h)


def scan_viewpoint(kind: str, width=None, depth=None, height=None) -> tuple[float, float, float]:
    """The simulated camera: centred on the wall, at mid-height, CAMERA_DISTANCE in front (-y)."""
    _, _, h = wall_size(kind, width, depth, height)
    return (0.0, -CAMERA_DISTANCE, 0.5 * h)


def _simulate_scan(pos, nrm, rng, noise, viewpoint, w, d, h):
    seen = np.einsum("ij,ij->i", nrm, np.asarray(viewpoint) - pos) > 0
    pos, nrm = pos[seen], nrm[seen]
    if noise > 0:
        pos = pos + rng.normal(0.0, noise, len(pos))[:, None] * nrm
    n_out = int(round(OUTLIER_FRACTION * len(pos)))
    if n_out:
        # flying pixels: scattered 5 to 50 cm in front of the wall
        out = np.column_stack([rng.uniform(-w / 2, w / 2, n_out), rng.uniform(-0.5, -0.05, n_out),
                               rng.uniform(0.0, h, n_out)])
        pos = np.vstack([pos, out])
        pos = pos[rng.permutation(len(pos))]
    return pos


def to_ply_bytes(vertices: np.ndarray, faces: np.ndarray | None = None, normals: np.ndarray | None = None,
                 comments: tuple[str, ...] = ()) -> bytes:
    """Binary little-endian PLY: vertices (V, 3) double, optional normals (V, 3) and faces (F, 3)."""
    vertices = np.asarray(vertices, dtype=float)
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    if normals is not None:
        fields += [("nx", "<f8"), ("ny", "<f8"), ("nz", "<f8")]
    table = np.empty(len(vertices), dtype=fields)
    table["x"], table["y"], table["z"] = vertices.T
    if normals is not None:
        normals = np.asarray(normals, dtype=float)
        table["nx"], table["ny"], table["nz"] = normals.T
    lines = ["ply", "format binary_little_endian 1.0", "comment written by ssk canvas"]
    lines += [f"comment {c}" for c in comments]
    lines.append(f"element vertex {len(vertices)}")
    lines += [f"property double {name}" for name, _ in fields]
    body = [table.tobytes()]
    if faces is not None:
        faces = np.asarray(faces, dtype=np.int64)
        lines += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
        ftable = np.empty(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
        ftable["n"] = 3
        ftable["i"] = faces
        body.append(ftable.tobytes())
    lines.append("end_header")
    return ("\n".join(lines) + "\n").encode("ascii") + b"".join(body)
