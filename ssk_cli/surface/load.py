"""Read a wall — a mesh or a point cloud, given as a file's name and bytes — into a
:class:`~ssk_cli.artifacts.Surface`: one oriented disk-topology triangle mesh with unit
normals toward the drawing side.

Meshes: ``.ply .obj .stl .off .glb`` (trimesh). Clouds: ``.ply`` without faces, ``.xyz``
(``x y z [extra columns]`` per line, spaces or commas, ``#`` comments) and ``.npy`` ((N, 3)),
and the scanner formats ``.e57 .las .laz .pcd`` (:mod:`ssk_cli.surface.scanners`).
A PLY written by ``ssk canvas --points`` carries the camera position in a header line
``comment ssk_viewpoint X Y Z``: a station, as E57's scan poses and PCD's VIEWPOINT are.
How the side of a cloud is decided from stations, ``viewpoint`` and the shape:
:mod:`ssk_cli.surface.side`. A wall in site coordinates (beyond
:data:`~ssk_cli.tolerances.PLAUSIBLE_COORDINATE`, e.g. UTM) is moved to a local frame by its
centre rounded to :data:`~ssk_cli.tolerances.SITE_SHIFT` metres across and its lowest point in
height (:func:`site_shift`), recorded as the Surface's ``site_origin``; ``viewpoint``, ``scanner`` and ``crop`` are given in the file's coordinates.
"""

from __future__ import annotations

import io
import re
import warnings
from pathlib import PurePath

import numpy as np

from .. import artifacts as A
from .. import progress, tolerances
from ..errors import EmptyInputError, GeometryError, InputError, SskWarning, UsageError
from . import cloud as C
from . import merge as MG
from . import mesh as mesh_mod
from . import scanners as SC
from . import side as SD
from . import smooth as S
from .mesh_check import check_mesh_file
from .options import LoadingOptions, SurfaceOptions
from .ply import read_simple_ply

MESH_SUFFIXES = ("ply", "obj", "stl", "off", "glb")
CLOUD_SUFFIXES = ("ply", "xyz", "npy")
SCAN_ORIGIN = (0.0, 0.0, 0.0)
_VIEWPOINT_COMMENT = re.compile(rb"^comment\s+ssk_viewpoint\s+(\S+)\s+(\S+)\s+(\S+)\s*$", re.M)


def suffix_of(name: str) -> str:
    return PurePath(str(name)).suffix.lower().lstrip(".")


def read_geometry(name: str, data: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Parse a mesh or cloud file: (vertices (V, 3), faces (F, 3) or None for a cloud)."""
    kind = suffix_of(name)
    if kind not in MESH_SUFFIXES + CLOUD_SUFFIXES and data.startswith(b"ply"):
        kind = "ply"                       # e.g. a PLY piped on stdin
    if not data:
        raise EmptyInputError(f"{name} is empty; give a mesh ({', '.join(MESH_SUFFIXES)}) or a point cloud "
                              f"({', '.join(CLOUD_SUFFIXES)})")
    if kind == "xyz":
        return _plausible(name, _read_xyz(name, data)), None
    if kind == "npy":
        return _plausible(name, _read_npy(name, data)), None
    if kind in SC.SCAN_SUFFIXES:
        return _plausible(name, SC.read_scan(name, data, kind).points), None
    if kind not in MESH_SUFFIXES:
        raise InputError(f"{name}: unknown file type '.{kind}'; give a mesh (.ply .obj .stl .off .glb) "
                         f"or a point cloud (.ply .xyz .npy .e57 .las .laz .pcd)")
    vertices, faces = _read_trimesh(name, data, kind)
    return _plausible(name, vertices), faces


def read_scan_file(name: str, data: bytes) -> tuple[np.ndarray, np.ndarray | None, SC.Scan | None]:
    """:func:`read_geometry` plus, for a cloud, its :class:`~ssk_cli.surface.scanners.Scan`
    (stations from E57 poses, a PCD VIEWPOINT or a PLY ``ssk_viewpoint`` comment; a LAS scan
    index): (vertices (V, 3), faces (F, 3) or None, Scan or None for a mesh)."""
    kind = suffix_of(name)
    if kind in SC.SCAN_SUFFIXES:
        scan = SC.read_scan(name, data, kind)
        _plausible(name, scan.points)
        return scan.points, None, scan
    vertices, faces = read_geometry(name, data)
    if faces is not None:
        return vertices, faces, None
    scan = SC.Scan(points=vertices, format=kind)
    viewpoint = file_viewpoint(name, data)
    if viewpoint is not None:
        scan.stations, scan.recorded = np.array([viewpoint], dtype=float), "header"
        scan.station_of = np.zeros(len(vertices), dtype=np.int64)
    return vertices, None, scan


def site_shift(vertices: np.ndarray) -> np.ndarray:
    """(3,) metres to subtract from a wall's coordinates (V, 3), metres: zero when they are
    within :data:`~ssk_cli.tolerances.PLAUSIBLE_COORDINATE`, else (site coordinates such as
    UTM with an elevation) the bounding box's centre rounded to
    :data:`~ssk_cli.tolerances.SITE_SHIFT` across, and the lowest point rounded down to the
    centimetre in height, so the wall's foot stands on ssk's floor z = 0 (a scan reaches the
    ground at the wall's foot; crop it afterwards). About a local origin float64 keeps
    sub-micrometre precision."""
    if not len(vertices) or np.abs(vertices).max() <= tolerances.PLAUSIBLE_COORDINATE:
        return np.zeros(3)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    shift = np.round(centre / tolerances.SITE_SHIFT) * tolerances.SITE_SHIFT
    shift[2] = np.floor(vertices[:, 2].min() * 100.0) / 100.0
    return shift


def _plausible(name: str, vertices: np.ndarray) -> np.ndarray:
    """``vertices`` unchanged; refused when not finite or beyond RAW_COORDINATE_LIMIT in any unit."""
    bad = int((~np.isfinite(vertices).all(axis=1)).sum()) if vertices.size else 0
    if bad:
        raise InputError(f"{name}: {bad} of {len(vertices)} points have NaN or infinite coordinates; fix or "
                         f"re-export the file")
    if vertices.size and np.abs(vertices).max() > tolerances.RAW_COORDINATE_LIMIT:
        raise InputError(f"{name} holds coordinates up to {np.abs(vertices).max():.3g}, beyond "
                         f"{tolerances.RAW_COORDINATE_LIMIT:g} in any unit: not a wall; check the file")
    return vertices



def _read_trimesh(name: str, data: bytes, kind: str):
    if isinstance(data, str):
        data = data.encode()
    if kind == "ply" and not data.startswith(b"ply"):
        raise InputError(f"{name} is not a PLY file (it does not start with 'ply'); check the file")
    declared = check_mesh_file(name, data, kind)  # before trimesh allocates what a header claims
    simple = read_simple_ply(data) if kind == "ply" else None
    if simple is not None:
        return simple
    import trimesh

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(io.BytesIO(data), file_type=kind, process=False, maintain_order=True)
    except Exception as exc:  # trimesh raises many kinds on malformed files
        raise InputError(f"{name} is not a readable .{kind} file ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0] if str(exc) else 'malformed'}); check or re-export it") from None
    if isinstance(loaded, trimesh.Scene):
        geometries = list(loaded.dump()) if loaded.geometry else []
        meshes = [g for g in geometries if isinstance(g, trimesh.Trimesh) and len(g.faces)]
        clouds = [g for g in geometries if isinstance(g, trimesh.PointCloud)]
        if meshes:
            loaded = trimesh.util.concatenate(meshes)
        elif clouds:
            loaded = trimesh.PointCloud(np.vstack([c.vertices for c in clouds]))
        else:
            raise EmptyInputError(f"{name} holds no triangles and no points; check the file")
    if "vertex" in declared and kind != "obj" and hasattr(loaded, "vertices") \
            and len(loaded.vertices) != declared["vertex"]:
        raise InputError(f"{name} declares {declared['vertex']:,} vertices but {len(loaded.vertices):,} were "
                         f"read; the file is damaged: re-export it")
    if isinstance(loaded, trimesh.PointCloud):
        return np.asarray(loaded.vertices, dtype=float), None
    if isinstance(loaded, trimesh.Trimesh):
        vertices = np.asarray(loaded.vertices, dtype=float)
        faces = np.asarray(loaded.faces, dtype=np.int64)
        if len(faces) == 0:
            return vertices, None          # a PLY/OFF with vertices only is a cloud
        return vertices, faces
    raise InputError(f"{name} holds {type(loaded).__name__} geometry, not a triangle mesh or a point cloud")


def _read_xyz(name: str, data: bytes) -> np.ndarray:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{name} is not a text .xyz file (x y z per line)") from None
    rows = [ln.replace(",", " ").split() for ln in text.splitlines()]
    rows = [r for r in rows if r and not r[0].startswith("#")]
    if not rows:
        raise EmptyInputError(f"{name} holds no points; an .xyz file has one 'x y z' line per point")
    try:
        table = np.array([[float(v) for v in r[:3]] for r in rows if len(r) >= 3], dtype=float)
    except ValueError as exc:
        raise InputError(f"{name}: a line is not 'x y z [...]' numbers ({exc}); fix the file") from None
    if len(table) != len(rows):
        raise InputError(f"{name}: {len(rows) - len(table)} lines have fewer than 3 numbers; "
                         f"each line must be 'x y z [extra columns]'")
    return table


def _read_npy(name: str, data: bytes) -> np.ndarray:
    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except Exception as exc:
        raise InputError(f"{name} is not a readable .npy array ({type(exc).__name__}); save it with numpy.save") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"{name} holds an array of shape {arr.shape} and dtype {arr.dtype}; "
                         f"a point cloud .npy must be (N, 3) numbers")
    return np.asarray(arr, dtype=float)


def file_viewpoint(name: str, data: bytes) -> tuple[float, float, float] | None:
    """The camera position stored in a PLY header (``comment ssk_viewpoint X Y Z``), if any."""
    if not data.startswith(b"ply"):
        return None
    header = data[: data.find(b"end_header")] if b"end_header" in data[:65536] else b""
    match = _VIEWPOINT_COMMENT.search(header)
    if not match:
        return None
    try:
        return tuple(float(v) for v in match.groups())
    except ValueError:
        return None


# ----------------------------------------------------------------------------------------
@progress.timed("clean the mesh")
def mesh_to_surface(vertices: np.ndarray, faces: np.ndarray, *, viewpoint=None, fill_holes: bool = False,
                    crop=None, what: str = "mesh", smooth: bool | float = True,
                    flip_normals: bool = False) -> A.Surface:
    """Clean and check a triangle mesh and return it as a Surface.

    vertices : (V, 3) float, faces : (F, 3) int. Merges duplicate vertices, drops degenerate
    faces and unreferenced vertices, keeps the largest component (warns), checks it is a
    disk (fills holes with ``fill_holes``), denoises it (``smooth``, see
    :func:`ssk_cli.surface.smooth.denoise_mesh`: True = when its estimated noise calls for
    it, a float = always, over that radius in metres, False = never) and orients it toward
    ``viewpoint`` (None: keep the face winding). ``flip_normals`` reverses every face first.
    A mesh wound consistently away from ``viewpoint`` is refused (:func:`check_mesh_side`).
    """
    return mesh_to_surface_report(vertices, faces, viewpoint=viewpoint, fill_holes=fill_holes, crop=crop,
                                  what=what, smooth=smooth, flip_normals=flip_normals)[0]


def mesh_to_surface_report(vertices: np.ndarray, faces: np.ndarray, *, viewpoint=None, fill_holes: bool = False,
                           crop=None, what: str = "mesh", smooth: bool | float = True, flip_normals: bool = False):
    """:func:`mesh_to_surface` plus the :class:`~ssk_cli.surface.smooth.SmoothReport` of its denoising."""
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise InputError(f"a mesh needs (V, 3) vertices and (F, 3) triangles, got {vertices.shape} "
                         f"and {faces.shape}")
    faces = faces.astype(np.int64)
    if len(faces) == 0:
        raise EmptyInputError(f"the {what} has no faces")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"the {what}'s faces refer to vertices that do not exist")
    finite = np.all(np.isfinite(vertices), axis=1)
    if not finite.all() and not finite[faces].all():
        bad = int(np.count_nonzero(~finite[np.unique(faces[~finite[faces].all(axis=1)])]))
        raise InputError(f"the {what} has {bad} vertices with NaN or infinite coordinates; repair the file")
    if crop is not None:
        faces = mesh_mod.crop_faces(vertices, faces, crop)
        if len(faces) == 0:
            raise GeometryError(f"no face of the {what} lies inside `crop` {','.join(f'{c:g}' for c in crop)}; "
                                f"check the box against the mesh's extent")
    vertices, faces, _ = mesh_mod.compact(vertices, faces)
    if flip_normals:
        faces = faces[:, ::-1].copy()
    if viewpoint is not None:
        check_mesh_side(vertices, faces, viewpoint, what)
    welded = mesh_mod.merge_vertices(vertices, faces, mesh_mod.merge_tolerance(vertices))[1]
    try:
        (vertices, faces, filled), notes = _attempt(vertices, welded, fill_holes, what)
    except GeometryError as first_error:
        # Coincident vertices may be a deliberate cut (a seam that opens a closed shape
        # into a disk); welding zips it shut. Keep them apart if that gives a disk.
        if np.array_equal(welded, faces):
            raise
        try:
            (vertices, faces, filled), notes = _attempt(vertices, faces, fill_holes, what)
        except GeometryError:
            raise first_error from None
        notes.insert(0, f"welding the {what}'s coincident vertices does not give a disk (a cut or "
                        f"seam), so they were kept apart")
    for note in notes:
        warnings.warn(note, SskWarning, stacklevel=2)
    if filled:
        warnings.warn(f"filled {filled} hole(s) of the {what}", SskWarning, stacklevel=2)
    vertices, smoothing = S.denoise_mesh(vertices, smooth)
    faces, normals = mesh_mod.orient_toward(vertices, faces, viewpoint)
    area = float(mesh_mod.face_areas(vertices, faces).sum())
    surface = A.Surface(vertices=vertices, faces=faces, vertex_normals=normals, area=area, source="mesh",
                        noise=smoothing.noise, smooth_radius=smoothing.radius if smoothing.smoothed else 0.0)
    return surface, smoothing


#: a mesh wound so that at most this share of its area faces `viewpoint` is refused (a
#: mixed winding, which the cleaning re-winds one way or the other, is not judged)
AWAY_SHARE = 0.25


def check_mesh_side(vertices: np.ndarray, faces: np.ndarray, viewpoint, what: str = "mesh") -> float:
    """The share (0..1) of the mesh's area (V, 3), (F, 3) whose face winding faces
    ``viewpoint`` (3,), metres; raises :class:`GeometryError` when it is at most
    ``AWAY_SHARE``: the normals of the file point away from the side the robot draws on (SPEC:
    the robot draws on the side the normals point to), so either the wall's far side was
    scanned or the file's winding is reversed, and nothing in the file tells which."""
    cross = mesh_mod.face_cross(vertices, faces)
    to_view = np.asarray(viewpoint, dtype=float) - vertices[faces].mean(axis=1)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    toward = np.einsum("ij,ij->i", cross, to_view) > 0
    share = float(area[toward].sum() / max(area.sum(), 1e-300))
    if share <= AWAY_SHARE:
        where = ",".join(f"{c:g}" for c in viewpoint)
        raise GeometryError(f"the {what}'s faces face away from `viewpoint` {where} (only {100 * share:.0f} % of "
                            f"its area faces it): it is a scan of the wall's far side, or its winding is "
                            f"reversed; scan the side the robot draws on, or give `flip_normals` if the faces "
                            f"are right but wound the other way")
    return share


def _attempt(vertices, faces, fill_holes, what):
    """:func:`_clean_disk` with its warnings collected: (result, messages)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SskWarning)
        result = _clean_disk(vertices, faces, fill_holes, what)
    return result, [str(w.message) for w in caught if issubclass(w.category, SskWarning)]


def _clean_disk(vertices, faces, fill_holes, what):
    faces = mesh_mod.drop_degenerate(vertices, faces, mesh_mod.degenerate_area(vertices))
    if len(faces) == 0:
        raise GeometryError(f"every face of the {what} is degenerate (zero area)")
    faces = mesh_mod.keep_largest_component(faces, what=what)
    non_manifold = int(np.count_nonzero(mesh_mod.edge_table(faces).counts > 2))
    if non_manifold:
        raise GeometryError(f"the {what} has {non_manifold} non-manifold edges (shared by more than two "
                            f"faces); repair it (e.g. in MeshLab) or `crop` away the bad part")
    n_before = len(faces)
    faces = mesh_mod.remove_boundary_pinches(faces, len(vertices))
    if len(faces) < n_before:
        warnings.warn(f"removed {n_before - len(faces)} boundary faces of the {what} where its boundary "
                      f"touched itself", SskWarning, stacklevel=3)
    if len(faces) == 0:
        raise GeometryError(f"the {what}'s boundary touches itself everywhere; it is not a disk")
    vertices, faces, _ = mesh_mod.compact(vertices, faces)
    return mesh_mod.check_disk(vertices, faces, fill=fill_holes, what=what)


def cloud_to_surface(points: np.ndarray, *, viewpoint=None, voxel: float | None = None, crop=None,
                     outlier_neighbors: int = 16, outlier_std: float = 2.0, max_edge: float | None = None,
                     smooth: bool | float = True, stations=None, station_of=None) -> A.Surface:
    """Mesh a point cloud (N, 3), metres, into a disk Surface with PCA normals on the side
    :func:`ssk_cli.surface.side.decide_side` decides (stations (S, 3), each point's station
    ``station_of`` (N,), ``viewpoint`` (3,), else the shape). See :mod:`ssk_cli.surface.cloud`."""
    surface, _ = cloud_to_surface_report(points, viewpoint=viewpoint, voxel=voxel, crop=crop,
                                         outlier_neighbors=outlier_neighbors, outlier_std=outlier_std,
                                         max_edge=max_edge, smooth=smooth, stations=stations, station_of=station_of)
    return surface


def default_cloud_viewpoint(points) -> tuple[float, float, float]:
    """The point a cloud (N, 3) without stations, ``viewpoint`` or a curved shape turns toward
    (:func:`ssk_cli.surface.side.fallback_point`): the origin when it lies off the cloud, else
    far toward -y."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1:] != (3,) or not len(points):
        return SCAN_ORIGIN
    return SD.fallback_point(points[np.all(np.isfinite(points), axis=1)])[0]


def cloud_to_surface_report(points, *, viewpoint=None, voxel=None, crop=None, outlier_neighbors=16,
                            outlier_std=2.0, max_edge=None, smooth=True, stations=None, station_of=None,
                            recorded: str = "station"):
    """:func:`cloud_to_surface` plus the :class:`~ssk_cli.surface.cloud.CloudReport` (its
    ``side``: the :class:`~ssk_cli.surface.side.SideReport`). ``recorded``: the side method
    the stations stand for ("station" or "header"). With stations and ``viewpoint`` both, the
    stations decide and a sheet they turn clearly away from ``viewpoint`` is refused. With
    several stations and each point's station known, the points another station saw through
    are dropped first (:func:`ssk_cli.surface.merge.seen_through`; ``report.n_seen_through``)."""
    ghosts = 0
    if stations is not None and len(stations) > 1 and station_of is not None:
        points = C.finite_points(points)
        station_of = np.asarray(station_of)
        seen = MG.seen_through(points, station_of, stations)
        ghosts = int(seen.sum())
        if ghosts:
            points, station_of = points[~seen], station_of[~seen]
    vertices, faces, normals, report = C.mesh_cloud(
        points, viewpoint=None, voxel=voxel, crop=crop, outlier_neighbors=outlier_neighbors,
        outlier_std=outlier_std, max_edge=max_edge, smooth=smooth)
    report.n_input += ghosts
    report.n_seen_through = ghosts
    labels = None
    if stations is not None and len(stations) and station_of is not None:
        station_of = np.asarray(station_of)
        if len(stations) == 1 and station_of.min() >= 0:
            labels = np.zeros(len(vertices), dtype=np.int64)          # one station saw everything
        else:
            labels = SD.labels_of_vertices(vertices, C.finite_points(points), station_of)
    flip, side = SD.decide_side(vertices, faces, normals, stations=stations, station_of=labels,
                                recorded=recorded, viewpoint=viewpoint)
    if flip:
        faces, normals = faces[:, ::-1].copy(), -normals
    report.side = side
    area = float(mesh_mod.face_areas(vertices, faces).sum())
    surface = A.Surface(vertices=vertices, faces=faces, vertex_normals=normals, area=area, source="cloud",
                        noise=report.noise, smooth_radius=report.smooth_radius, side=side.method,
                        side_agreement=side.agreement)
    if viewpoint is not None and side.method in ("station", "header"):
        _check_scanned_side(surface, viewpoint)
    return surface, report


def scale_units(vertices: np.ndarray, units: str) -> np.ndarray:
    """Coordinates (N, 3) in ``units`` (``m cm mm in``, :data:`ssk_cli.tolerances.LENGTH_UNITS`)
    converted to metres (the very array for ``m``)."""
    if units not in tolerances.LENGTH_UNITS:
        raise UsageError(f"`units` must be one of {', '.join(tolerances.LENGTH_UNITS)}, got '{units}'")
    scale = tolerances.LENGTH_UNITS[units]
    return vertices if scale == 1.0 else vertices * scale


def size_warning(vertices: np.ndarray, units: str = "m") -> str | None:
    """A warning naming ``--units`` when a wall of these vertices (V, 3), metres, has a size no
    wall a mobile robot draws on has (bounding box over ``WALL_MAX_SPAN`` across, over
    ``WALL_MAX_DEPTH`` in its smallest extent, or under ``WALL_MIN_SPAN`` across); else None."""
    extent = np.sort(np.ptp(vertices, axis=0)) if len(vertices) else np.zeros(3)
    size = " x ".join(f"{e:.4g}" for e in np.ptp(vertices, axis=0)) if len(vertices) else "0"
    given = f"read as {units} (`units` {units})"
    if extent[2] > tolerances.WALL_MAX_SPAN or extent[0] > tolerances.WALL_MAX_DEPTH:
        # the smaller units that give a plausible size, the likeliest (nearest a storey's height) first
        spans = {u: extent[2] * k / tolerances.LENGTH_UNITS[units] for u, k in tolerances.LENGTH_UNITS.items()
                 if k < tolerances.LENGTH_UNITS[units]}
        fits = sorted((u for u, span in spans.items() if tolerances.WALL_MIN_SPAN <= span <= tolerances.WALL_MAX_SPAN),
                      key=lambda u: abs(np.log(spans[u] / tolerances.WALL_TYPICAL_SPAN)))
        hint = f"if its coordinates are in {' or '.join(fits)}, give `units` {fits[0]}" if fits else \
            "check its units (`units` m|cm|mm|in)"
        return (f"the wall is {size} m, {given}: too large for a wall a mobile robot draws on; {hint}")
    if extent[2] < tolerances.WALL_MIN_SPAN:
        return (f"the wall is only {size} m across, {given}: too small to draw on; if its coordinates are "
                f"not {units}, give `units` (m|cm|mm|in)")
    return None


def facing_fraction(surface: A.Surface, point) -> float:
    """The share (0..1) of ``surface``'s area whose drawing side (its vertex normals) faces
    ``point`` (3,), metres."""
    tri = surface.vertices[surface.faces]
    area = mesh_mod.face_areas(surface.vertices, surface.faces)
    normal = surface.vertex_normals[surface.faces].sum(axis=1)
    toward = np.einsum("ij,ij->i", normal, np.asarray(point, dtype=float) - tri.mean(axis=1)) > 0
    return float(area[toward].sum() / max(area.sum(), 1e-300))


def _check_scanned_side(surface: A.Surface, viewpoint) -> None:
    """Refuse a cloud its stations oriented clearly away from the given ``viewpoint`` (at most
    :data:`~ssk_cli.tolerances.SIDE_REFUSE_SHARE` of the area faces it): the scanners saw the
    wall's far side, and the side to draw on was not scanned."""
    share = facing_fraction(surface, viewpoint)
    if share <= tolerances.SIDE_REFUSE_SHARE:
        raise GeometryError(f"the scanners saw the side of the wall facing away from `viewpoint` "
                            f"{','.join(f'{c:g}' for c in viewpoint)} (only {100 * share:.0f} % of the area faces it): "
                            f"it is a scan of the wrong side; scan the side the robot draws on, or check `viewpoint` "
                            f"(the robot's side) and the stations")


def load_surface(name: str, data: bytes, options: LoadingOptions | None = None, **overrides) -> A.Surface:
    """A Surface from a mesh or cloud file's ``name`` (its suffix picks the format) and bytes;
    the options of :func:`load_surface_report`."""
    return load_surface_report(name, data, options, **overrides)[0]


def load_surface_report(name: str, data: bytes, options: LoadingOptions | None = None, **overrides):
    """A Surface from a mesh or cloud file's ``name`` and bytes, and a report dict for the CLI
    summary (``input``: "mesh" or "cloud", the cloud's or the mesh's smoothing report,
    ``side``: the :class:`~ssk_cli.surface.side.SideReport`, ``site_origin`` (3,) m).

    options : :class:`~ssk_cli.surface.options.SurfaceOptions` or its
    :class:`~ssk_cli.surface.options.LoadingOptions` part (default: the defaults; each option's
    meaning, unit and default declared there); ``overrides`` replace single fields
    (``load_surface_report(name, data, units="mm")``).
    ``units``: the file's length unit (``m cm mm in``); everything else is in metres, in the
    file's frame. viewpoint : (3,) or None — the robot's side. Meshes: None keeps the face
    winding. Clouds: the stations the file records (E57 scan poses, PCD VIEWPOINT, PLY
    ``ssk_viewpoint``; in ``units``) or ``scanner`` (a sequence of (3,), metres, for files that
    record none; it replaces the file's; ``scanner_scan`` (S,) int, each one's scan id — the LAS
    ``point_source_id`` of the points it saw —, or None) orient each point toward the station that saw it and
    ``viewpoint`` checks them; without stations ``viewpoint`` decides; with neither the shape
    guesses (:mod:`ssk_cli.surface.side`). ``voxel``, ``max_edge`` and ``outlier_*`` apply to
    clouds only; ``smooth``/``smooth_radius`` to both (on = denoise when the estimated noise
    calls for it — always for clouds —, a radius = that fit radius in metres, off = no
    denoising). ``flip_normals`` (meshes) reverses every face's winding first; a mesh wound
    away from a given ``viewpoint`` is refused. A wall of implausible size warns, naming
    ``--units``. ``crop_plane`` (x, y, z, nx, ny, nz, d), metres, the file's frame: only the
    points (the faces with every vertex) within d of the plane through (x, y, z) with normal
    (nx, ny, nz) are kept, after ``crop``'s box.
    """
    o = SurfaceOptions.of_loading(options, **overrides)
    units, crop, crop_plane, smooth = o.units, o.crop, o.crop_plane, o.smoothing()
    vertices, faces, scan = read_scan_file(name, data)
    vertices = scale_units(vertices, units)
    shift = site_shift(vertices)
    if shift.any():
        vertices = vertices - shift
    viewpoint = _shifted(o.viewpoint, shift)
    if crop is not None and shift.any():
        crop = tuple(float(c - shift[k // 2]) for k, c in enumerate(crop))
    near = None if crop_plane is None else _near_plane(name, vertices, crop_plane, shift)
    if faces is None:
        surface, result = _cloud_surface(name, vertices, scan, near, shift, units, viewpoint=viewpoint, voxel=o.voxel,
                                         crop=crop, outlier_neighbors=o.outlier_neighbors, outlier_std=o.outlier_std,
                                         max_edge=o.max_edge, smooth=smooth, flip_normals=o.flip_normals,
                                         scanner=o.scanner, scanner_scan=o.scanner_scan)
    else:
        surface, result = _mesh_surface(name, vertices, faces, near, crop_plane, viewpoint=viewpoint, voxel=o.voxel,
                                        crop=crop, fill_holes=o.fill_holes, max_edge=o.max_edge, smooth=smooth,
                                        flip_normals=o.flip_normals, scanner=o.scanner)
    if shift.any():
        surface.site_origin = shift.astype(float)
    result["site_origin"] = shift
    message = size_warning(surface.vertices, units)
    if message:
        warnings.warn(message, SskWarning, stacklevel=2)
    return surface, result


def _shifted(point, shift: np.ndarray):
    """A ``point`` (3,) of the file's frame, metres, moved by the site ``shift`` (3,), metres,
    as a tuple of floats (None stays None)."""
    return None if point is None else tuple(float(c) for c in np.asarray(point, float) - shift)


def _near_plane(name: str, vertices: np.ndarray, crop_plane, shift: np.ndarray) -> np.ndarray:
    """(V,) True at the ``vertices`` (V, 3), metres, local frame, within d of the plane of
    ``crop_plane`` (x, y, z, nx, ny, nz, d), metres, the file's frame (``shift`` (3,) apart);
    refused when none is."""
    normal = np.asarray(crop_plane[3:6], dtype=float)
    near = np.abs((vertices - _shifted(crop_plane[:3], shift)) @ (normal / np.linalg.norm(normal))) <= crop_plane[6]
    if not near.any():
        raise GeometryError(f"nothing of {name} lies within {crop_plane[6]:g} m of `crop_plane`'s plane; check "
                            f"its point and normal against the wall's coordinates")
    return near


def _cloud_surface(name: str, vertices: np.ndarray, scan: SC.Scan, near: np.ndarray | None, shift: np.ndarray,
                   units: str, *, viewpoint, voxel, crop, outlier_neighbors, outlier_std, max_edge, smooth,
                   flip_normals, scanner, scanner_scan=None):
    """The Surface of a cloud's points ``vertices`` (N, 3), metres, local frame, those of
    ``near`` (N,) only when given, oriented by the ``scan``'s stations (in ``units``, the file's
    frame; ``shift`` (3,) metres apart) or ``scanner``'s (metres, the file's frame), and the
    report dict of :func:`load_surface_report` (its warnings name that function's caller)."""
    if near is not None and not near.all():
        vertices = vertices[near]
        scan.station_of = None if scan.station_of is None else scan.station_of[near]
        scan.scan_index = None if scan.scan_index is None else scan.scan_index[near]
    if flip_normals:
        warnings.warn(f"`flip_normals` applies to meshes only; ignored for the point cloud {name} (its side is "
                      f"the scanner's; `viewpoint` checks it)", SskWarning, stacklevel=3)
    stations = scan.stations * tolerances.LENGTH_UNITS[units] - shift if len(scan.stations) else None
    station_of, recorded = scan.station_of, scan.recorded
    if scanner:
        if stations is not None:
            warnings.warn(f"`scanner` replaces the {len(stations)} station position(s) {name} records",
                          SskWarning, stacklevel=3)
        stations = np.array([_shifted(p, shift) for p in scanner], dtype=float)
        station_of, recorded = _scan_index_stations(name, scan, len(stations), scanner_scan), "station"
    surface, report = cloud_to_surface_report(
        vertices, viewpoint=viewpoint, voxel=voxel, crop=crop, outlier_neighbors=outlier_neighbors,
        outlier_std=outlier_std, max_edge=max_edge, smooth=smooth, stations=stations, station_of=station_of,
        recorded=recorded or "station")
    if near is not None:
        report.n_input, report.n_cropped = report.n_input + int((~near).sum()), \
            report.n_cropped + int((~near).sum())
    return surface, {"input": "cloud", "points": len(vertices), "cloud": report, "side": report.side,
                     "format": scan.format, "stations": 0 if stations is None else len(stations)}


def _mesh_surface(name: str, vertices: np.ndarray, faces: np.ndarray, near: np.ndarray | None, crop_plane, *,
                  viewpoint, voxel, crop, fill_holes, max_edge, smooth, flip_normals, scanner):
    """The Surface of a mesh's ``vertices`` (V, 3), metres, local frame, and ``faces`` (F, 3),
    those with every vertex ``near`` (V,) only when given (``crop_plane``: for the message),
    and the report dict of :func:`load_surface_report` (its warnings name that function's
    caller)."""
    ignored = [f"`{k}`" for k, v in (("voxel", voxel), ("max_edge", max_edge), ("scanner", scanner or None))
               if v is not None]
    if ignored:
        warnings.warn(f"{' and '.join(ignored)} apply to point clouds only; ignored for the mesh {name}",
                      SskWarning, stacklevel=3)
    if near is not None:
        faces = faces[near[faces].all(axis=1)]
        if len(faces) == 0:
            raise GeometryError(f"no face of {name} lies within {crop_plane[6]:g} m of `crop_plane`'s plane")
    surface, smoothing = mesh_to_surface_report(vertices, faces, viewpoint=viewpoint, fill_holes=fill_holes,
                                                crop=crop, smooth=smooth, flip_normals=flip_normals)
    share = 1.0 if viewpoint is None else facing_fraction(surface, viewpoint)
    side = SD.SideReport(method="winding" if viewpoint is None else "viewpoint", agreement=share,
                         detail="the file's face winding" if viewpoint is None else
                         f"{100 * share:.0f} % of the area faces it")
    if viewpoint is not None:            # a mesh's own winding is recorded as no decision (None)
        surface.side, surface.side_agreement = side.method, side.agreement
    return surface, {"input": "mesh", "input_vertices": len(vertices), "input_faces": len(faces),
                     "smoothing": smoothing, "side": side}


def _scan_index_stations(name: str, scan: SC.Scan, n_stations: int, scanner_scan=None):
    """(N,) each point's index into the ``n_stations`` given with ``scanner`` from the scan's
    own per-point scan id (LAS ``point_source_id``): the station whose id ``scanner_scan`` (S,)
    names it (-1, no station, for an id none names), or without those ids the i-th smallest id
    is the i-th station when the scan holds exactly that many ids; else None (each point gets
    the nearest station that sees it). Its warning names the caller of
    :func:`load_surface_report` (two calls up)."""
    ids = scan.scan_index
    if scanner_scan is not None:
        given = np.asarray(scanner_scan, dtype=np.int64)
        if ids is None:
            warnings.warn(f"{name} records no scan id per point, so the stations' scan ids are not used: each "
                          f"point is given the nearest station that sees it", SskWarning, stacklevel=4)
            return None
        order = np.argsort(given)
        at = np.clip(np.searchsorted(given[order], ids), 0, len(given) - 1)
        named = given[order][at] == ids
        if not named.any():
            warnings.warn(f"no point of {name} carries one of the stations' scan ids "
                          f"({', '.join(map(str, given[:5]))}): each point is given the nearest station that sees it",
                          SskWarning, stacklevel=4)
            return None
        return np.where(named, order[at], -1).astype(np.int64)
    if ids is None or n_stations < 2:
        return None
    distinct = np.unique(ids)
    if len(distinct) != n_stations:
        warnings.warn(f"{name} holds {len(distinct)} scan ids (point_source_id) but {n_stations} `scanner` positions "
                      f"were given: each point is given the nearest station that sees it instead", SskWarning,
                      stacklevel=4)
        return None
    return np.searchsorted(distinct, ids).astype(np.int64)
