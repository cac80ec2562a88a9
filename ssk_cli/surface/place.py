"""Place a drawing in Ω and carry it onto the surface: drawing points D → poses D′ ⊂ SE(3).

Paper §V-B estimates each pose from the four nearest UV vertices (bilinear); here the map
is inverted exactly: the UV triangle holding each point is found with an AABB tree (libigl,
on (u, v, 0)), and position and normal are interpolated barycentrically on that triangle.

Placement: the drawing's page (``[0, width] × [0, height]`` of the points, as the SVG or
pen recording defined it; the ink's bounding box when the page has no size) is centred on
Ω's bounding-box centre (or ``center``), at 1:1 physical size unless ``width``/``height``
rescale the page (aspect kept, as ``ssk strokes --width`` does) or ``fit`` scales the drawing
to the largest size whose ink fits inside Ω with ``margin``; ``rotate_deg`` turns it
counter-clockwise about the page centre.
"""

from __future__ import annotations

import warnings

import numpy as np

from .. import progress, tolerances
from ..artifacts import UV, Points, Poses
from ..errors import EmptyInputError, GeometryError, SskWarning, UsageError
from ..geometry import barycentric, face_areas, face_cross, interpolate
from .frames import pen_frames
from .options import PlaceOptions
from .unwrap import face_uv_tangents, weighted_quantile, winding_side

OUTSIDE_MODES = ("error", "clip")
MAX_DENSIFY_ROUNDS = 30
EDGE_BISECTIONS = 40
#: a point this close to Ω (metres) counts as inside (points on the boundary edge)
INSIDE_TOLERANCE = 1e-9


class UVLocator:
    """Exact point location in a UV layout: the triangle holding each query point.

    ``uv`` (V,2) metres, ``faces`` (F,3). Built once (an AABB tree over (u, v, 0)); then
    :meth:`locate` answers for many points at once.
    """

    def __init__(self, uv: np.ndarray, faces: np.ndarray):
        import igl

        self.uv = np.ascontiguousarray(uv, dtype=float)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        self._padded = np.ascontiguousarray(np.c_[self.uv, np.zeros(len(self.uv))])  # 2-D input crashes AABB
        self._tree = igl.AABB()
        self._tree.init(self._padded, self.faces)

    def locate(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For query points (N,2): ``(face (N,), barycentric (N,3), distance (N,))``.

        ``face`` is the triangle holding the point, or the nearest one for points outside Ω,
        whose ``distance`` (metres) to Ω is then > 0; barycentric coordinates are of the
        nearest point of that triangle (all ≥ 0, summing to 1).
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0)
        query = np.ascontiguousarray(np.c_[pts, np.zeros(len(pts))])
        sq_dist, face, closest = self._tree.squared_distance(self._padded, self.faces, query)
        face = np.asarray(face, dtype=np.int64)
        bary = barycentric(self.uv[self.faces[face]], np.asarray(closest)[:, :2])
        return face, bary, np.sqrt(np.maximum(sq_dist, 0.0))


class FaceNormals:
    """Unit winding normals of a mesh's faces made when asked for: ``normals[ids]`` (K, 3) for
    face ids (K,) of ``faces`` (F, 3) over ``vertices`` (V, 3); zero on degenerate faces (as
    :func:`ssk_cli.surface.unwrap.face_geometry`'s). Spares the (F, 3) array of all of them when
    only the faces a drawing lands on are asked for."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        self.vertices, self.faces = vertices, faces

    def __getitem__(self, ids) -> np.ndarray:
        cross = face_cross(self.vertices, self.faces[ids])
        length = np.linalg.norm(cross, axis=1, keepdims=True)
        return cross / np.where(length > 0, length, 1.0)


# ----------------------------------------------------------------------------------------
# injectivity: Ω must not cover any point twice where the drawing lands
def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """Edges (E,2) used by exactly one triangle of ``faces`` (F,3): the mesh boundary."""
    n = int(faces.max()) + 1
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    single = keys[counts == 1]
    return np.c_[single // n, single % n]


def boundary_crosses_itself(uv: UV) -> bool:
    """Whether two boundary edges of Ω that share no vertex properly cross (Ω folds over itself).

    Candidate pairs come from a KD-tree on the edge midpoints (radius = longest edge)."""
    from scipy.spatial import cKDTree

    edges = boundary_edges(uv.faces)
    if len(edges) < 4:
        return False
    a, b = uv.uv[edges[:, 0]], uv.uv[edges[:, 1]]
    radius = float(np.linalg.norm(b - a, axis=1).max())
    pairs = cKDTree(0.5 * (a + b)).query_pairs(radius, output_type="ndarray")
    if len(pairs) == 0:
        return False
    i, j = pairs[:, 0], pairs[:, 1]
    disjoint = ~np.any(edges[i][:, :, None] == edges[j][:, None, :], axis=(1, 2))
    i, j = i[disjoint], j[disjoint]

    def orient(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    crosses = ((orient(a[i], b[i], a[j]) * orient(a[i], b[i], b[j]) < 0)
               & (orient(a[j], b[j], a[i]) * orient(a[j], b[j], b[i]) < 0))
    return bool(np.any(crosses))


def covered_twice(uv: UV, points: np.ndarray, neighbors: int = 16) -> np.ndarray:
    """(N,) bool: points (N,2) strictly inside two or more UV triangles (Ω overlaps itself).

    Tests the ``neighbours`` triangles with the nearest centroids of each point."""
    from scipy.spatial import cKDTree

    corners = uv.uv[uv.faces]  # (F,3,2)
    k = min(neighbors, len(uv.faces))
    _, candidates = cKDTree(corners.mean(axis=1)).query(points, k=k)
    candidates = np.asarray(candidates).reshape(len(points), k)
    tri = corners[candidates]  # (N,k,3,2)
    v0, v1 = tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :]
    v2 = points[:, None, :] - tri[..., 0, :]
    det = v0[..., 0] * v1[..., 1] - v0[..., 1] * v1[..., 0]
    safe = np.where(np.abs(det) > 0, det, np.inf)
    w1 = (v2[..., 0] * v1[..., 1] - v2[..., 1] * v1[..., 0]) / safe
    w2 = (v0[..., 0] * v2[..., 1] - v0[..., 1] * v2[..., 0]) / safe
    eps = 1e-9
    inside = (w1 > eps) & (w2 > eps) & (1.0 - w1 - w2 > eps)
    return inside.sum(axis=1) >= 2


# ----------------------------------------------------------------------------------------
# placement in Ω
def _rotation(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def boundary_polygon(uv: UV) -> np.ndarray:
    """Ω's outer boundary as a closed polygon (B,2) in UV metres (the longest boundary loop)."""
    import igl

    loop = np.asarray(igl.boundary_loop(np.ascontiguousarray(uv.faces, dtype=np.int64)))
    return uv.uv[loop]


def _segment_distances(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance (N,) from each point (N,2) to a closed polygon's edges (B,2)."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    ab2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    out = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):  # bounded memory: 256 × B at a time
        p = points[start:start + 256, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=2) / ab2, 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
        out[start:start + 256] = d.min(axis=1)
    return out


def _fits(candidates: np.ndarray, path, polygon: np.ndarray, margin: float) -> bool:
    if not np.all(path.contains_points(candidates)):
        return False
    return margin <= 0 or bool(np.all(_segment_distances(candidates, polygon) >= margin))


def _hull(xy: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull, QhullError

    unique = np.unique(xy, axis=0)
    if len(unique) < 4:
        return unique
    try:
        return unique[ConvexHull(unique).vertices]
    except QhullError:  # collinear drawing: its extreme points are enough
        return unique[[np.argmin(unique[:, 0]), np.argmax(unique[:, 0]),
                       np.argmin(unique[:, 1]), np.argmax(unique[:, 1])]]


def _fit_scale(offsets: np.ndarray, centre: np.ndarray, uv: UV, margin: float,
               locator: UVLocator) -> float:
    """Largest scale s such that ``centre + s * offsets`` (drawing points, (N,2)) lie in Ω
    at least ``margin`` from its edge: bisection on the drawing's hull, then on all points."""
    from matplotlib.path import Path

    polygon = boundary_polygon(uv)
    path = Path(polygon)
    hull = _hull(offsets)
    if not _fits(centre[None, :], path, polygon, margin):
        raise GeometryError(f"the placement centre ({centre[0]:.3f}, {centre[1]:.3f}) m is not inside Ω "
                            f"with a {margin * 1000:.0f} mm margin: move it with `center` or lower `margin`")
    span = np.max(np.abs(hull)) if len(hull) else 0.0
    if span == 0:
        return 1.0
    omega_size = float(np.max(uv.uv.max(axis=0) - uv.uv.min(axis=0)))
    lo, hi = 0.0, 2.0 * omega_size / span
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _fits(centre + mid * hull, path, polygon, margin):
            lo = mid
        else:
            hi = mid
    # a concave Ω can reach between hull points: check every point, shrink if needed
    def all_inside(s):
        _, _, dist = locator.locate(centre + s * offsets)
        return bool(np.all(dist <= INSIDE_TOLERANCE))
    if not all_inside(lo):
        good, bad = 0.0, lo
        for _ in range(25):
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if all_inside(mid) else (good, mid)
        lo = good
    if lo <= 0 or lo * span < tolerances.FIT_MIN_SIZE:
        raise GeometryError(f"the drawing fits inside Ω around this centre only {2 * lo * span * 1000:.2g} mm "
                            f"across (the centre lies on Ω's edge or in a sliver): move it with `center` or "
                            f"lower `margin`")
    return lo


# ----------------------------------------------------------------------------------------
def _edge_points(locator: UVLocator, inside_uv: np.ndarray, outside_uv: np.ndarray) -> np.ndarray:
    """Parameter t (M,) in [0,1] of Ω's edge along inside→outside segments (bisection)."""
    lo = np.zeros(len(inside_uv))
    hi = np.ones(len(inside_uv))
    for _ in range(EDGE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        _, _, dist = locator.locate(inside_uv + mid[:, None] * (outside_uv - inside_uv))
        inside = dist <= INSIDE_TOLERANCE
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
    return lo


def _clip(stroke, xy, uvp, pressure, inside, locator):
    """Drop points outside Ω and split strokes there, adding a point on Ω's edge at each
    crossing. Returns the kept (stroke-run id, original stroke, xy, uv, pressure)."""
    n = len(stroke)
    same = np.zeros(n, dtype=bool)
    same[1:] = stroke[1:] == stroke[:-1]
    new_run = ~same | (inside & ~np.r_[True, inside[:-1]])
    run = np.cumsum(new_run) - 1
    leave = np.flatnonzero(same[1:] & inside[:-1] & ~inside[1:])    # i inside, i+1 outside
    enter = np.flatnonzero(same[1:] & ~inside[:-1] & inside[1:])    # i outside, i+1 inside
    t_leave = _edge_points(locator, uvp[leave], uvp[leave + 1])
    t_enter = _edge_points(locator, uvp[enter + 1], uvp[enter])

    def lerp(arr, i, j, t):
        return arr[i] + (t if arr.ndim == 1 else t[:, None]) * (arr[j] - arr[i])

    keep = np.flatnonzero(inside)
    key = np.r_[keep.astype(float), leave + 0.25, enter + 0.75]
    parts = {
        "run": np.r_[run[keep], run[leave], run[enter + 1]],
        "stroke": np.r_[stroke[keep], stroke[leave], stroke[enter + 1]],
        "xy": np.r_[xy[keep], lerp(xy, leave, leave + 1, t_leave), lerp(xy, enter + 1, enter, t_enter)],
        "uv": np.r_[uvp[keep], lerp(uvp, leave, leave + 1, t_leave), lerp(uvp, enter + 1, enter, t_enter)],
        "pressure": np.r_[pressure[keep], lerp(pressure, leave, leave + 1, t_leave),
                          lerp(pressure, enter + 1, enter, t_enter)],
    }
    order = np.argsort(key, kind="stable")
    return {k: v[order] for k, v in parts.items()}


def _map_points(uv: UV, locator: UVLocator, query_uv: np.ndarray, side: float, face_normal: np.ndarray):
    """Positions (N,3), normals (N,3), faces (N,), distance to Ω (N,) of UV points (N,2)."""
    face, bary, dist = locator.locate(query_uv)
    corners = uv.faces[face]
    position = interpolate(bary, corners, uv.vertices)
    normal = interpolate(bary, corners, uv.vertex_normals)
    length = np.linalg.norm(normal, axis=1)
    weak = length < 1e-6  # opposite vertex normals cancel: use the face's drawing-side normal
    normal[weak] = side * face_normal[face[weak]]
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return position, normal, face, dist


@progress.timed("place")
def place(points: Points, uv: UV, options: PlaceOptions | None = None, *, max_points: int = tolerances.MAX_POINTS,
          **overrides) -> Poses:
    """Place drawing ``points`` (N paper-space points, metres) in Ω of ``uv`` and map them onto
    the surface; return the ``Poses`` artifact.

    options : :class:`~ssk_cli.surface.options.PlaceOptions` (default: its defaults; each
    option's meaning, unit and default declared there); ``overrides`` replace single fields
    (``place(points, uv, fit=True)``).
    ``center`` (u, v) metres: where the page centre goes (default Ω's bounding-box centre).
    ``width``/``height`` metres: rescale the page to that width/height (aspect kept; both
    given → the largest size inside that box). ``fit``: scale to the largest size whose ink
    lies inside Ω, ``margin`` metres from its edge. ``rotate_deg``: counter-clockwise, degrees.
    ``chord_tol`` metres: points are inserted until the straight move between consecutive
    poses stays that close to the surface (midpoint estimate). ``outside``: ``"error"`` or
    ``"clip"`` (drop points outside Ω, splitting strokes at its edge). Refuses to make more
    than ``max_points`` poses.
    """
    o = PlaceOptions.of(options, **overrides)
    width, height, rotate_deg, fit, margin, chord_tol, outside = (o.width, o.height, o.rotate_deg, o.fit, o.margin,
                                                                   o.chord_tol, o.outside)
    center = _check_place_options(points, center=o.center, width=width, height=height, rotate_deg=rotate_deg,
                                  fit=fit, margin=margin, chord_tol=chord_tol, outside=outside,
                                  max_points=max_points)
    xy = points.xy
    if points.width > 0 and points.height > 0:  # the page
        lo_xy, hi_xy = np.zeros(2), np.array([points.width, points.height])
    else:  # no page size: the ink's bounding box
        lo_xy, hi_xy = xy.min(axis=0), xy.max(axis=0)
    page_centre = 0.5 * (lo_xy + hi_xy)
    page_w, page_h = hi_xy - lo_xy
    omega_centre = 0.5 * (uv.uv.min(axis=0) + uv.uv.max(axis=0))
    centre = omega_centre if center is None else center
    rotation = _rotation(rotate_deg)
    offsets = (xy - page_centre) @ rotation.T
    locator = UVLocator(uv.uv, uv.faces)
    if fit:
        scale = _fit_scale(offsets, centre, uv, margin, locator)
    else:
        scale = _size_scale(width, height, page_w, page_h)
    placed = centre + scale * offsets
    if not np.all(np.abs(placed) <= tolerances.PLAUSIBLE_COORDINATE):
        raise UsageError(f"the placed drawing reaches {np.abs(placed).max():.3g} m from Ω's origin, beyond "
                         f"{tolerances.PLAUSIBLE_COORDINATE:g} m: check `width`/`height` (metres)")

    vertices = uv.vertices
    face_normal = FaceNormals(vertices, uv.faces)
    side = winding_side(vertices, uv.faces, uv.vertex_normals)
    position, normal, face, dist = _map_points(uv, locator, placed, side, face_normal)
    inside = dist <= INSIDE_TOLERANCE
    stroke, pressure = points.stroke, points.pressure
    stroke_layer = points.stroke_layer
    if not inside.all():
        _refuse_outside(outside, inside, dist, uv, scale * page_w, scale * page_h)
        kept = _clip(stroke, xy, placed, pressure, inside, locator)
        _, stroke = np.unique(kept["run"], return_inverse=True)
        first_of_run = np.r_[0, np.flatnonzero(np.diff(stroke)) + 1]
        stroke_layer = points.stroke_layer[kept["stroke"][first_of_run]]
        xy, placed, pressure = kept["xy"], kept["uv"], kept["pressure"]
        position, normal, face, _ = _map_points(uv, locator, placed, side, face_normal)

    _refuse_flipped(uv, face)  # before densifying: chords across a fold never converge
    xy, placed, pressure, stroke, position, normal, face = _densify(
        uv, locator, side, face_normal, chord_tol, xy, placed, pressure, stroke, position, normal, face,
        max_points=max_points)
    _refuse_flipped(uv, face)
    _refuse_overlap(uv, placed)
    used, where = np.unique(face, return_inverse=True)
    du, _ = face_uv_tangents(vertices, uv.faces[used], uv.uv)  # +u on the wall: x where n is vertical
    quaternion = pen_frames(normal, du[where])
    conformal_p95, ratio_p05, ratio_p95 = drawing_distortion(uv, used, face_areas(vertices, uv.faces[used]))
    message = distortion_warning(conformal_p95, ratio_p05, ratio_p95, uv.method)
    if message:
        warnings.warn(message, SskWarning, stacklevel=2)
    return Poses(position=position, normal=normal, quaternion=quaternion, stroke=stroke, xy=xy,
                 pressure=pressure, stroke_layer=stroke_layer, layer_color=list(points.layer_color),
                 uv=placed, face=face, surface=uv, width=float(scale * page_w), height=float(scale * page_h),
                 drawing_conformal_p95=conformal_p95, drawing_area_ratio_p05=ratio_p05,
                 drawing_area_ratio_p95=ratio_p95)


def _check_place_options(points: Points, *, center, width, height, rotate_deg, fit, margin, chord_tol,
                         outside, max_points) -> np.ndarray | None:
    """Refuse options :func:`place` cannot honour (UsageError naming them) and a drawing without
    points; returns ``center`` as a (2,) array (None: not given)."""
    if outside not in OUTSIDE_MODES:
        raise UsageError(f"`outside` must be one of {', '.join(OUTSIDE_MODES)}, got '{outside}'")
    if not (chord_tol > 0 and np.isfinite(chord_tol)):
        raise UsageError(f"`chord_tol` must be a positive length in metres, got {chord_tol}")
    if not (margin >= 0 and np.isfinite(margin)):
        raise UsageError(f"`margin` must be a length >= 0 in metres, got {margin}")
    for name, value in (("`width`", width), ("`height`", height)):
        if value is not None and not (value > 0 and np.isfinite(value)):
            raise UsageError(f"{name} must be a positive length in metres, got {value}")
    if len(points.xy) > max_points:
        raise UsageError(f"the drawing has {len(points.xy):,} points, more than `max_points` {max_points:,} poses: "
                         f"raise `max_points` or sample the drawing coarser")
    if margin and not fit:
        raise UsageError("`margin` only applies with `fit` (it is the distance `fit` keeps from Ω's edge): "
                         "add `fit` or drop `margin`")
    if fit and (width is not None or height is not None):
        raise UsageError("`fit` chooses the size itself: give either `fit` or `width`/`height`")
    if not np.isfinite(rotate_deg):
        raise UsageError("`rotate_deg` must be a finite angle in degrees")
    if len(points.xy) == 0:
        raise EmptyInputError("the drawing has no points: sample a drawing with strokes first")
    if center is None:
        return None
    center = np.asarray(center, dtype=float).ravel()
    if center.shape != (2,) or not np.all(np.abs(center) <= tolerances.PLAUSIBLE_COORDINATE):
        raise UsageError(f"`center` must be two numbers U,V in metres within "
                         f"{tolerances.PLAUSIBLE_COORDINATE:g} m of Ω's origin, got {center.tolist()}")
    return center


def _size_scale(width, height, page_w: float, page_h: float) -> float:
    """The scale that gives the page ``width`` and/or ``height`` m (the smaller of the two when
    both are given: the largest size inside that box); 1 when neither is."""
    scales = []
    if width is not None:
        if page_w <= 0:
            raise UsageError("the drawing has no width (all points on a vertical line): use `height`")
        scales.append(width / page_w)
    if height is not None:
        if page_h <= 0:
            raise UsageError("the drawing has no height (all points on a horizontal line): use `width`")
        scales.append(height / page_h)
    return min(scales) if scales else 1.0


def _refuse_outside(outside: str, inside: np.ndarray, dist: np.ndarray, uv: UV, width: float, height: float):
    """GeometryError for drawing points outside Ω (``inside`` (N,) false) unless ``outside`` is
    "clip" and some point lands inside; ``width``/``height`` m the placed drawing's size."""
    if outside == "error":
        raise GeometryError(
            f"{int((~inside).sum())} of {len(inside)} drawing points fall outside the surface's Ω, up to "
            f"{dist.max() * 1000:.1f} mm outside (Ω is {np.ptp(uv.uv[:, 0]):.3f} x "
            f"{np.ptp(uv.uv[:, 1]):.3f} m, the drawing {width:.3f} x {height:.3f} m): "
            "shrink it with `fit` or `width`, move it with `center`, or drop them with `outside` clip")
    if not inside.any():
        raise GeometryError("no drawing point lands on the surface: move the drawing with `center` "
                            "or shrink it with `fit`")


def _refuse_overlap(uv: UV, placed: np.ndarray) -> None:
    """GeometryError when drawing points (UV (N, 2) m) land where Ω folds over itself."""
    if boundary_crosses_itself(uv):  # Ω folds over itself somewhere: does the drawing land there?
        twice = covered_twice(uv, placed)
        if twice.any():
            raise GeometryError(f"{int(twice.sum())} drawing points land where Ω overlaps itself (two parts "
                                "of the surface share those UV coordinates): try `method` arap, or move "
                                "the drawing with `center`")


def _refuse_flipped(uv: UV, face: np.ndarray) -> None:
    """Raise when drawing points land on flipped UV triangles (faces (N,) of the points)."""
    bad = uv.face_area_ratio[face] <= 0
    if bad.any():
        other = "`method` lscm" if uv.method != "lscm" else "`method` arap"
        raise GeometryError(f"{int(bad.sum())} of {len(face)} drawing points land on flipped UV triangles of the "
                            f"{uv.method} Ω ({uv.flipped_faces} of {len(uv.faces)} faces flipped), where the map "
                            f"is not one-to-one: try {other}, `crop` the surface, or move the drawing with `center`")


def drawing_distortion(uv: UV, faces: np.ndarray, areas: np.ndarray) -> tuple[float, float, float]:
    """(σ1/σ2 p95, area ratio p05, area ratio p95) of Ω over the faces (K,) a drawing covers,
    weighted by their 3-D areas (K,) m² (each face counted once, however many poses it holds)."""
    return (weighted_quantile(uv.face_conformal[faces], areas, 0.95),
            weighted_quantile(uv.face_area_ratio[faces], areas, 0.05),
            weighted_quantile(uv.face_area_ratio[faces], areas, 0.95))


def distortion_warning(conformal_p95: float, ratio_p05: float, ratio_p95: float, method: str) -> str | None:
    """A warning naming the ways out when the map is visibly distorted where the drawing lies
    (σ1/σ2 p95 over ``DRAWING_CONFORMAL_P95`` or an area ratio outside ``DRAWING_AREA_RATIO``,
    :mod:`ssk_cli.tolerances`), else None."""
    low, high = tolerances.DRAWING_AREA_RATIO
    if conformal_p95 <= tolerances.DRAWING_CONFORMAL_P95 and low <= ratio_p05 and ratio_p95 <= high:
        return None
    ways = ["`method` arap (keeps areas)" if method != "arap" else "`method` lscm (keeps angles)",
            "`smooth_radius` M (a scan's noise)", "`crop` to the part drawn on"]
    return (f"the drawing lands where Ω is distorted (σ1/σ2 p95 {conformal_p95:.3f}, area ratio p05-p95 "
            f"{ratio_p05:.3f}-{ratio_p95:.3f} there, {method}): it will be visibly stretched; try "
            + ", ".join(ways))


def _densify(uv, locator, side, face_normal, chord_tol, xy, placed, pressure, stroke, position, normal, face,
             max_points: int = tolerances.MAX_POINTS):
    """Insert paper-space midpoints where the 3-D chord between consecutive poses strays more
    than ``chord_tol`` from the surface (estimated at the midpoint); repeat until none does."""
    for _ in range(MAX_DENSIFY_ROUNDS):
        if len(stroke) < 2:
            break
        same = stroke[1:] == stroke[:-1]
        idx = np.flatnonzero(same)
        mid_uv = 0.5 * (placed[idx] + placed[idx + 1])
        mid_pos, mid_n, mid_face, mid_dist = _map_points(uv, locator, mid_uv, side, face_normal)
        deviation = np.linalg.norm(mid_pos - 0.5 * (position[idx] + position[idx + 1]), axis=1)
        split = (deviation > chord_tol) & (mid_dist <= INSIDE_TOLERANCE)
        if not split.any():
            break
        if len(stroke) + int(split.sum()) > max_points:
            raise UsageError(f"keeping the moves within `chord_tol` {chord_tol:g} m would make more than "
                             f"{max_points:,} poses: raise `chord_tol` (default {tolerances.CHORD_TOLERANCE:g}) "
                             f"or `max_points`")
        at = idx[split] + 1
        s = split
        xy = np.insert(xy, at, 0.5 * (xy[idx[s]] + xy[idx[s] + 1]), axis=0)
        placed = np.insert(placed, at, mid_uv[s], axis=0)
        pressure = np.insert(pressure, at, 0.5 * (pressure[idx[s]] + pressure[idx[s] + 1]))
        stroke = np.insert(stroke, at, stroke[idx[s]])
        position = np.insert(position, at, mid_pos[s], axis=0)
        normal = np.insert(normal, at, mid_n[s], axis=0)
        face = np.insert(face, at, mid_face[s])
    return xy, placed, pressure, stroke, position, normal, face
