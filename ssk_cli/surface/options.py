"""The options of loading a wall (``ssk surface``, passed on by ``ssk unwrap`` and ``ssk map``) and
of flattening it (``ssk unwrap``, passed on by ``ssk map``) and of placing a drawing on it
(``ssk place``, passed on by ``ssk map``), each declared once.

:class:`LoadingOptions` are the options every command that reads a mesh or scan file shares;
:class:`SurfaceOptions` adds those only ``ssk surface`` offers (cloud meshing); both are taken by
:func:`ssk_cli.surface.load.load_surface_report`. :class:`UnwrapOptions` are taken by
:func:`ssk_cli.surface.unwrap.unwrap`, :class:`PlaceOptions` by
:func:`ssk_cli.surface.place.place`. Each field's default (from :mod:`ssk_cli.tolerances`),
unit, help text and check is here (see :mod:`ssk_cli.options`); the CLI's options are generated
from them and provenance records their ``parameters()``. Choices that the core checks where it
uses them (``units``, ``outside``) stay checked there, with the same message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .. import tolerances as T
from ..errors import UsageError
from ..options import Options, number_list, option


def parse_floats(name: str, count: int):
    """A ``parse`` for ``count`` comma-separated finite numbers (blanks ignored); UsageError
    naming `name` otherwise (:func:`ssk_cli.options.number_list`)."""
    def parse(text: str) -> tuple[float, ...]:
        return number_list(text, count, f"`{name}`")
    return parse


def _positive_length(name: str, value: float | None) -> None:
    if value is not None and not (value > 0 and math.isfinite(value)):
        raise UsageError(f"`{name}` must be a positive length in metres, got {value}")


@dataclass(frozen=True)
class LoadingOptions(Options):
    """How a wall mesh or scan file is read: its side, thinning, cropping, holes, denoising, unit, stations."""

    viewpoint: tuple[float, float, float] | None = option(
        None, "the robot's side, metres, the file's frame: meshes are oriented toward it (one wound away from it is "
        "refused, see --flip-normals); clouds are oriented toward it where no station is known, and a cloud its "
        "stations saw from the other side is refused (default: meshes keep their face winding; clouds face the "
        "stations the file records (E57 scan poses, PCD VIEWPOINT, PLY ssk_viewpoint) or --scanner, else the "
        "shape's convex side, else the origin or -y, with a warning)", flag="--viewpoint", metavar="X,Y,Z",
        parse=parse_floats("viewpoint", 3))
    voxel: float | None = option(
        None, "clouds: downsample to one point per cube of this side, metres (default: keep every point of a cloud "
        f"of up to {T.CLOUD_MESH_POINTS:,}; a bigger one is thinned to cubes leaving about that many)",
        flag="--voxel", metavar="M")
    crop: tuple[float, float, float, float, float, float] | None = option(
        None, "keep only the part inside this box, metres (default: everything)", flag="--crop",
        metavar="XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX", parse=parse_floats("crop", 6))
    crop_plane: tuple[float, float, float, float, float, float, float] | None = option(
        None, "keep only the part within D metres of the plane through X,Y,Z (metres, the file's frame) with normal "
        "NX,NY,NZ: a facade's wall without what stands before or behind it (default: everything)",
        flag="--crop-plane", metavar="X,Y,Z,NX,NY,NZ,D", parse=parse_floats("crop_plane", 7))
    fill_holes: bool = option(
        False, "meshes: close inner holes with fans instead of refusing (default: refuse)", flag="--fill-holes")
    smooth: bool = option(
        True, "denoise: move each point or mesh vertex onto a local quadric (moving least squares) fitted over a "
        "radius set from the estimated noise and spacing; clouds always, meshes when their estimated noise is "
        "measurement noise above 2 % of the vertex spacing (default: on)", flag="--smooth/--no-smooth")
    smooth_radius: float | None = option(
        None, "fit radius of the denoising, metres; meshes are then always denoised (default: chosen from the "
        "estimated noise and spacing)", flag="--smooth-radius", metavar="M")
    units: str = option(
        "m", "length unit of the mesh's or scan's coordinates (default: m); a wall of implausible size warns",
        flag="--units", metavar="m|cm|mm|in")
    scanner: tuple[tuple[float, float, float], ...] | None = option(
        None, "clouds: a scanner station, metres, the file's frame, for files that record none (repeat it for "
        "several; each point faces the nearest station that sees it, or the station its LAS point_source_id "
        "names when there is one id per station), or a station file (.csv: X,Y,Z or SCAN,X,Y,Z a line; .json: "
        "a list of them) whose stations are added in order (default: the file's stations)", flag="--scanner",
        metavar="X,Y,Z|FILE", parse=parse_floats("scanner", 3), multiple=True)
    scanner_scan: tuple[int, ...] | None = option(
        None, "the scan id of each --scanner station (the LAS point_source_id of the points it saw), from a station "
        "file; None when the stations carry none")
    flip_normals: bool = option(
        False, "meshes: reverse every face's winding, so the normals point the other way, for a mesh whose faces "
        "are wound away from the side the robot draws on (default: keep the file's winding)", flag="--flip-normals")

    def check_together(self) -> None:
        """Positive lengths, a box with each min below its max, a plane with a normal and a distance,
        a radius that denoising is on for; three numbers per station."""
        _positive_length("voxel", self.voxel)
        _positive_length("smooth_radius", self.smooth_radius)
        crop = self.crop
        if crop is not None and any(crop[2 * k] >= crop[2 * k + 1] for k in range(3)):
            raise UsageError("`crop` wants xmin,xmax,ymin,ymax,zmin,zmax with each min below its max, got '"
                             + ",".join(f"{v:g}" for v in crop) + "'")
        plane = self.crop_plane
        if plane is not None and (not any(plane[3:6]) or not plane[6] > 0):
            raise UsageError("`crop_plane` wants X,Y,Z,NX,NY,NZ,D with a non-zero normal and a distance D > 0 metres, "
                             "got '" + ",".join(f"{v:g}" for v in plane) + "'")
        if self.smooth_radius is not None and not self.smooth:
            raise UsageError("`smooth_radius` and --no-smooth contradict each other: give one")
        for station in self.scanner or ():
            if len(station) != 3:
                raise UsageError(f"`scanner` expects 3 comma-separated numbers, got {len(station)}")
        if self.scanner_scan is not None and len(self.scanner_scan) != len(self.scanner or ()):
            raise UsageError(f"`scanner_scan` names {len(self.scanner_scan)} scan ids for "
                             f"{len(self.scanner or ())} stations: give one id per station")

    def smoothing(self) -> bool | float:
        """The denoising the loaders take: True (when the noise calls for it), False, or a fit radius, metres."""
        return self.smooth if self.smooth_radius is None else float(self.smooth_radius)

    def loading(self) -> "LoadingOptions":
        """The :class:`LoadingOptions` part of these options."""
        return LoadingOptions(**{f.name: getattr(self, f.name) for f in fields(LoadingOptions)})

    def given(self) -> list[str]:
        """The loading options set away from their defaults, as keywords (``--voxel`` with an
        artifact input, where they do not apply)."""
        default = LoadingOptions()
        return [f.name for f in fields(LoadingOptions) if getattr(self, f.name) != getattr(default, f.name)]


@dataclass(frozen=True)
class SurfaceOptions(LoadingOptions):
    """How ``ssk surface`` reads a wall: the loading options, and how a cloud is cleaned and meshed."""

    max_edge: float | None = option(
        None, "clouds: peel boundary triangles with an edge or circumradius longer than this, metres (default: 5 x "
        "the median point spacing)", flag="--max-edge", metavar="M")
    outlier_neighbors: int = option(
        T.OUTLIER_NEIGHBORS, "clouds: neighbours for statistical outlier removal; 0 = keep every point (default: "
        f"{T.OUTLIER_NEIGHBORS})", flag="--outlier-neighbors", metavar="K", low=0)
    outlier_std: float = option(
        T.OUTLIER_STD, "clouds: drop points whose mean neighbour distance exceeds the mean by S standard deviations "
        f"(default: {T.OUTLIER_STD:.1f})", flag="--outlier-std", metavar="S", low=0.0)

    def check_together(self) -> None:
        super().check_together()
        _positive_length("max_edge", self.max_edge)

    @classmethod
    def of_loading(cls, options: "LoadingOptions | None" = None, **overrides) -> "SurfaceOptions":
        """These options from ``options`` (loading options, or surface options, or None = defaults)
        with ``overrides`` replaced, checked."""
        if options is not None and not isinstance(options, cls):
            options = cls(**{f.name: getattr(options, f.name) for f in fields(LoadingOptions)})
        return cls.of(options, **overrides)


@dataclass(frozen=True)
class PlaceOptions(Options):
    """Where a drawing goes in Ω: centre, size or fit, rotation, chord tolerance, what lies outside."""

    center: tuple[float, float] | None = option(
        None, "Ω point (metres) where the drawing page's centre goes (default: Ω's bounding-box centre)",
        flag="--center", metavar="U,V", parse=parse_floats("center", 2))
    width: float | None = option(
        None, "rescale the drawing (its page) to this width, metres, aspect kept (default: 1:1 size)",
        flag="--width", metavar="M")
    height: float | None = option(
        None, "rescale the drawing (its page) to this height, metres, aspect kept (default: 1:1 size)",
        flag="--height", metavar="M")
    rotate_deg: float = option(0.0, "turn the drawing counter-clockwise, degrees", flag="--rotate", metavar="DEG")
    fit: bool = option(False, "scale the drawing to the largest size that fits in Ω", flag="--fit")
    margin: float = option(0.0, "with --fit: distance kept from Ω's edge, metres", flag="--margin", metavar="M")
    chord_tol: float = option(
        T.CHORD_TOLERANCE, "largest gap between a straight move and the surface, metres", flag="--chord-tol",
        metavar="M")
    outside: str = option(
        "error", "points outside Ω: error or clip (drop them, splitting strokes)", flag="--outside",
        metavar="error|clip")


#: the parameterizations :func:`ssk_cli.surface.unwrap.unwrap` offers
UNWRAP_METHODS = ("lscm", "projection", "arap")

#: a polygon's vertices in Ω as text: ``U,V;U,V;...``
POLYGON_METAVAR = "U,V;U,V;...|FILE"


def parse_polygon(text: str) -> tuple[tuple[float, float], ...]:
    """``'u,v;u,v;...'`` → the polygon's vertices as (u, v) pairs, metres (a UsageError naming
    `crop_polygon` for anything but pairs of finite numbers)."""
    return tuple(number_list(part, 2, "`crop_polygon`") for part in str(text).split(";") if part.strip())


@dataclass(frozen=True)
class UnwrapOptions(Options):
    """How a wall is flattened into Ω: the parameterization and the part of Ω kept."""

    method: str = option(
        "lscm", "parameterization: lscm (conformal), projection (orthographic, the paper's baseline) or arap (keeps "
        "areas: curved caps and noisy scans)", flag="--method", metavar="|".join(UNWRAP_METHODS),
        choices=UNWRAP_METHODS)
    crop_polygon: tuple[tuple[float, float], ...] | None = option(
        None, "keep only the part of the unwrapped wall inside this polygon of Ω, metres (the uv's coordinates; at "
        "least 3 vertices in order), or a .csv (U,V a line) / .json ([[U, V], ...]) file of them; Ω's coordinates "
        "are kept (default: the whole wall)", flag="--crop-polygon", metavar=POLYGON_METAVAR, parse=parse_polygon)

    def check_together(self) -> None:
        """A polygon of at least 3 vertices (whether it is simple is checked where it is used,
        :func:`ssk_cli.surface.unwrap.crop_uv`)."""
        if self.crop_polygon is not None and len(self.crop_polygon) < 3:
            raise UsageError(f"`crop_polygon` needs at least 3 U,V vertices, got {len(self.crop_polygon)}")
