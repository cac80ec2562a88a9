"""The artifact kinds (SPEC "Datasets each kind must hold"): one dataclass per kind, its
datasets and attributes declared with :mod:`ssk_cli.artifacts.schema` (shapes, units, docs,
values), and the kind's own invariants in ``validate()``.

:data:`KINDS` names every kind; :data:`READERS` maps ``(kind, major)`` to the class that reads
that layout (an older major with a registered upgrade is read and upgraded, an unknown one is
refused with a message that says which versions this ssk reads).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import tolerances
from ..errors import ArtifactError
from .schema import (_DURATION, _FLAG, _GE0, _GT0, _LIFT, _RATIO, _SIGMA_RATIO, _UNIT_INTERVAL, STRING_DTYPE_TAG,
                     Artifact, Values, attribute, dataset, group)


def _check_stroke_index(schema: str, name: str, stroke: np.ndarray, n_strokes: int | None = None):
    if stroke.size == 0:
        return
    if stroke.min() < 0 or np.any(np.diff(stroke) < 0):
        raise ArtifactError(f"{schema}: '{name}' must be non-negative and non-decreasing")
    if n_strokes is not None and stroke.max() >= n_strokes:
        raise ArtifactError(f"{schema}: '{name}' refers to stroke {stroke.max()} of {n_strokes}")


def _check_unit_rows(schema: str, name: str, rows: np.ndarray) -> None:
    """Every row of ``rows`` (n, d) must have unit length within UNIT_TOLERANCE."""
    if rows.size and np.any(np.abs(np.linalg.norm(rows, axis=1) - 1.0) > tolerances.UNIT_TOLERANCE):
        raise ArtifactError(f"{schema}: '{name}' must hold unit vectors (some rows have another length)")


def _face_geometry(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Cross products (F, 3) of each face's edges (twice its area along its winding normal)."""
    t = vertices[faces]
    return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])


def _check_surface_area(schema: str, vertices: np.ndarray, faces: np.ndarray) -> None:
    """A wall is at least one triangle of positive area (a point or a line covers nothing)."""
    if not len(faces) or not np.linalg.norm(_face_geometry(vertices, faces), axis=1).sum() > 0:
        raise ArtifactError(f"{schema}: the surface has no triangle of positive area (it is a point, a line "
                            f"or empty); rerun the stage that wrote it on a real wall")


def _check_not_mirrored(schema: str, vertices, faces, normals, uv) -> None:
    """Ω must not be mirrored: seen from the drawing side (the normals' side) its triangles turn
    the way their 3-D triangles do, over most of the area. Area-weighted sum of the UV signed
    areas, each signed by its 3-D face's winding against the vertex normals, must be > 0."""
    if not len(faces):
        return
    cross = _face_geometry(vertices, faces)
    side = np.sign(np.einsum("ij,ij->i", cross, normals[faces].sum(axis=1)))
    t = uv[faces]
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    signed = (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) * side
    if not signed.sum() > 0:
        raise ArtifactError(f"{schema}: 'uv' is mirrored (its triangles turn against the 3-D faces seen from "
                            f"the drawing side): a drawing placed on it would come out mirror-written; "
                            f"rerun ssk unwrap")


def _check_layers(schema: str, stroke_layer: np.ndarray, layer_color: list[str]):
    if stroke_layer.size and (stroke_layer.min() < 0 or stroke_layer.max() >= len(layer_color)):
        raise ArtifactError(f"{schema}: 'stroke_layer' refers to a layer not in 'layer_color'")
    for i, c in enumerate(layer_color):
        if len(c) != 7 or c[0] != "#" or any(ch not in "0123456789abcdefABCDEF" for ch in c[1:]):
            shown = c if len(c) <= 16 and c.isprintable() else f"of {len(c)} characters"
            raise ArtifactError(f"{schema}: layer colour {i} ({shown}) is not #rrggbb")




# ----------------------------------------------------------------------------------------
# the kinds (SPEC "Datasets each kind must hold")
@dataclass(kw_only=True)
class Strokes(Artifact):
    """Cubic Bézier strokes in paper space (x right, y up, metres)."""

    kind: ClassVar[str] = "strokes"
    segments: np.ndarray = dataset(("K", 4, 2), "f", unit="m", doc="cubic Bézier control points")
    segment_stroke: np.ndarray = dataset(("K",), "i", doc="stroke of each segment, non-decreasing",
                                         values=Values(index="S"))
    segment_pressure: np.ndarray = dataset(("K", 2), "f", doc="pen pressure at segment start/end, [0, 1]",
                                           values=_UNIT_INTERVAL)
    stroke_layer: np.ndarray = dataset(("S",), "i", doc="layer of each stroke", values=Values(index="L"))
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG, doc="#rrggbb of each layer")
    width: float = attribute(float, unit="m", doc="drawing width", values=_GE0)
    height: float = attribute(float, unit="m", doc="drawing height", values=_GE0)
    layer_name: list = dataset(("L",), STRING_DTYPE_TAG, optional=True, doc="layer names (SVG ids)")
    source: str = attribute(str, default="", doc="'svg', 'pen' or 'raster' (an image)")

    @property
    def n_strokes(self) -> int:
        return int(len(self.stroke_layer))

    def check(self):
        _check_stroke_index(self.schema, "segment_stroke", self.segment_stroke, self.n_strokes)
        if self.segment_stroke.size and len(np.unique(self.segment_stroke)) != self.n_strokes:
            raise ArtifactError(f"{self.schema}: every stroke must have at least one segment")
        _check_layers(self.schema, self.stroke_layer, self.layer_color)


@dataclass(kw_only=True)
class Points(Artifact):
    """Drawing points D in paper space (metres), grouped in strokes."""

    kind: ClassVar[str] = "points"
    xy: np.ndarray = dataset(("N", 2), "f", unit="m", doc="drawing points")
    stroke: np.ndarray = dataset(("N",), "i", doc="stroke of each point, non-decreasing", values=Values(index="S"))
    pressure: np.ndarray = dataset(("N",), "f", doc="pen pressure, [0, 1]", values=_UNIT_INTERVAL)
    stroke_layer: np.ndarray = dataset(("S",), "i", doc="layer of each stroke", values=Values(index="L"))
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG, doc="#rrggbb of each layer")
    tolerance: float = attribute(float, unit="m", doc="flatness tolerance of the sampling", values=_GE0)
    max_spacing: float = attribute(float, unit="m", doc="longest step between points", values=_GE0)
    width: float = attribute(float, unit="m", values=_GE0)
    height: float = attribute(float, unit="m", values=_GE0)

    def check(self):
        _check_stroke_index(self.schema, "stroke", self.stroke, len(self.stroke_layer))
        _check_layers(self.schema, self.stroke_layer, self.layer_color)


@dataclass(kw_only=True)
class Surface(Artifact):
    """A disk-topology triangle mesh of the wall, in the world frame (metres)."""

    kind: ClassVar[str] = "surface"
    vertices: np.ndarray = dataset(("V", 3), "f", unit="m")
    faces: np.ndarray = dataset(("F", 3), "i", values=Values(index="V"))
    vertex_normals: np.ndarray = dataset(("V", 3), "f", doc="unit normals toward the drawing side",
                                         values=Values(ge=-1, le=1))
    area: float = attribute(float, unit="m^2", values=_GT0)
    source: str = attribute(str, default="", doc="'mesh' or 'cloud'")
    noise: float = attribute(float, default=0.0, unit="m",
                             doc="measurement noise estimated along the normals (0: not estimated)", values=_GE0)
    smooth_radius: float = attribute(float, default=0.0, unit="m",
                                     doc="radius of the denoising fits (0: not denoised)", values=_GE0)
    side: str = attribute(str, default=None, doc="how the drawing side was decided: 'station' (scanner positions per "
                                               "point: E57 scan poses, --scanner), 'header' (a PCD VIEWPOINT, a PLY "
                                               "ssk_viewpoint comment), 'viewpoint' (--viewpoint), 'guess' (the "
                                               "shape's convex side, else a convention); absent: a "
                                               "mesh's own face winding, or not recorded",
                         values=Values(choices=("station", "header", "viewpoint", "guess")))
    side_agreement: float = attribute(float, default=None, doc="share (0..1) of the area whose normals agree with "
                                                               "the evidence that decided the side", values=_UNIT_INTERVAL)
    site_origin: np.ndarray = dataset((3,), "f", optional=True, unit="m (site)",
                                      doc="the file's (site) coordinates of this frame's origin, for a wall read "
                                          "from coordinates beyond 1e4 m (e.g. UTM): file = vertices + site_origin")

    def check(self):
        if self.faces.size and (self.faces.min() < 0 or self.faces.max() >= len(self.vertices)):
            raise ArtifactError(f"{self.schema}: 'faces' index a vertex that does not exist")
        _check_surface_area(self.schema, self.vertices, self.faces)
        if len(self.vertex_normals):
            norms = np.linalg.norm(self.vertex_normals, axis=1)
            if np.any(np.abs(norms - 1.0) > tolerances.UNIT_TOLERANCE):
                raise ArtifactError(f"{self.schema}: 'vertex_normals' must be unit vectors")


@dataclass(kw_only=True)
class UV(Surface):
    """A surface with its parameterization Ω (metres, area-preserving scale, upright); it carries its
    surface's drawing side (``side``, ``side_agreement``) and ``site_origin`` on, as unwrap made it."""

    kind: ClassVar[str] = "uv"
    uv: np.ndarray = dataset(("V", 2), "f", unit="m", doc="parameter coordinates, upright, not mirrored")
    face_conformal: np.ndarray = dataset(("F",), "f", doc="sigma1/sigma2 per face, 1 = conformal",
                                         values=_SIGMA_RATIO)
    face_area_ratio: np.ndarray = dataset(("F",), "f", doc="UV area / 3-D area per face (negative: flipped)",
                                          values=Values(ge=-tolerances.PLAUSIBLE_RATIO, le=tolerances.PLAUSIBLE_RATIO))
    method: str = attribute(str, default="lscm", doc="'lscm', 'projection' or 'arap'")
    conformal_median: float = attribute(float, default=1.0, values=_SIGMA_RATIO)
    conformal_p95: float = attribute(float, default=1.0, values=_SIGMA_RATIO)
    area_ratio_p05: float = attribute(float, default=1.0, values=Values(ge=-tolerances.PLAUSIBLE_RATIO,
                                                                       le="area_ratio_p95"))
    area_ratio_p95: float = attribute(float, default=1.0, values=Values(le=tolerances.PLAUSIBLE_RATIO))
    flipped_faces: int = attribute(int, default=0, doc="UV triangles of reversed orientation", values=_GE0)

    def check(self):
        super().check()
        if self.flipped_faces > len(self.faces):
            raise ArtifactError(f"{self.schema}: 'flipped_faces' ({self.flipped_faces}) exceeds the "
                                f"{len(self.faces)} faces")
        _check_not_mirrored(self.schema, self.vertices, self.faces, self.vertex_normals, self.uv)


@dataclass(kw_only=True)
class Poses(Artifact):
    """Drawing poses D' on the surface: positions, normals and pen-frame quaternions."""

    kind: ClassVar[str] = "poses"
    position: np.ndarray = dataset(("N", 3), "f", unit="m", doc="pen-tip targets on the surface")
    normal: np.ndarray = dataset(("N", 3), "f", doc="unit surface normal, toward the robot")
    quaternion: np.ndarray = dataset(("N", 4), "f", doc="pen frame (x, y, z, w); z = -normal")
    stroke: np.ndarray = dataset(("N",), "i", values=Values(index="S"))
    xy: np.ndarray = dataset(("N", 2), "f", unit="m", doc="paper-space point of each pose")
    pressure: np.ndarray = dataset(("N",), "f", values=_UNIT_INTERVAL)
    stroke_layer: np.ndarray = dataset(("S",), "i", values=Values(index="L"))
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG)
    uv: np.ndarray = dataset(("N", 2), "f", unit="m")
    face: np.ndarray = dataset(("N",), "i", doc="surface face holding each pose", values=Values(index="surface:F"))
    surface: UV = group(doc="the uv artifact the poses were placed on")
    width: float = attribute(float, default=0.0, unit="m", doc="placed drawing width", values=_GE0)
    height: float = attribute(float, default=0.0, unit="m", doc="placed drawing height", values=_GE0)
    drawing_conformal_p95: float = attribute(float, default=1.0,
                                             doc="sigma1/sigma2 p95 over the faces the drawing covers",
                                             values=_SIGMA_RATIO)
    drawing_area_ratio_p05: float = attribute(float, default=1.0,
                                              doc="UV / 3-D area ratio p05 over the faces the drawing covers",
                                              values=Values(ge=-tolerances.PLAUSIBLE_RATIO,
                                                            le="drawing_area_ratio_p95"))
    drawing_area_ratio_p95: float = attribute(float, default=1.0,
                                              doc="UV / 3-D area ratio p95 over the faces the drawing covers",
                                              values=Values(le=tolerances.PLAUSIBLE_RATIO))

    def check(self):
        _check_stroke_index(self.schema, "stroke", self.stroke, len(self.stroke_layer))
        _check_layers(self.schema, self.stroke_layer, self.layer_color)
        if self.face.size and (self.face.min() < 0 or self.face.max() >= len(self.surface.faces)):
            raise ArtifactError(f"{self.schema}: 'face' indexes a face not in 'surface/'")
        _check_unit_rows(self.schema, "normal", self.normal)
        _check_unit_rows(self.schema, "quaternion", self.quaternion)


@dataclass(kw_only=True)
class Reach(Artifact):
    """Reachability (coverage) map of the arm in its base frame, for one height slab."""

    kind: ClassVar[str] = "reach"
    cells: np.ndarray = dataset(("M", 3), "f", unit="m", doc="reachable pen-tip positions, base frame")
    resolution: float = attribute(float, unit="m", values=_GT0)
    cone_deg: float = attribute(float, doc="pen axis cone about horizontal-forward, degrees",
                                values=Values(ge=0, lt=90))
    z_min: float = attribute(float, unit="m", doc="slab bottom, world height", values=Values(le="z_max"))
    z_max: float = attribute(float, unit="m", doc="slab top, world height")
    coverage_radius: float = attribute(float, unit="m", doc="radius of the coverage circle C", values=_GE0)
    coverage_offset: float = attribute(float, unit="m", doc="C's centre is (coverage_offset, 0) in the base frame")
    base_radius: float = attribute(float, unit="m", doc="radius of the base bounding circle B (with safety)",
                                   values=_GE0)
    robot: str = attribute(str, doc="robot model name or URDF path (read only when the user names it: "
                                    "built-in, or the --robot given; else robot_embedded, its copy)")
    tested_cells: np.ndarray = dataset(("T", 3), "f", optional=True, unit="m", doc="every cell tested")
    tip_link: str = attribute(str, default="pen_tip")
    pen_length: float = attribute(float, default=0.0, unit="m", values=_GE0)
    safety: float = attribute(float, default=0.0, unit="m", values=_GE0)
    table: np.ndarray = dataset(("TZ", "TD", "TP", "TE"), "b", optional=True,
                                doc="3-D reach: pen perpendicular reachable at (height, distance from the mount axis, "
                                    "azimuth of the pen from the tip's bearing, pen elevation); robot.reach_table")
    table_z: np.ndarray = dataset(("TZ",), "f", optional=True, unit="m", doc="table heights, stock mount")
    table_distance: np.ndarray = dataset(("TD",), "f", optional=True, unit="m", doc="table horizontal distances",
                                         values=_GE0)
    table_azimuth: np.ndarray = dataset(("TP",), "f", optional=True, unit="rad", doc="table pen azimuths",
                                        values=Values(ge=-2 * np.pi, le=2 * np.pi))
    table_elevation: np.ndarray = dataset(("TE",), "f", optional=True, unit="rad", doc="table pen elevations",
                                          values=Values(ge=-np.pi / 2 - 1e-9, le=np.pi / 2 + 1e-9))

    def check(self):
        if not self.robot.strip() or not self.robot.isprintable():
            raise ArtifactError(f"{self.schema}: 'robot' must name the robot model (a built-in name or a URDF path)")
        for name in ("table_z", "table_distance", "table_azimuth", "table_elevation"):
            axis = getattr(self, name)
            if axis is not None and np.any(np.diff(axis) <= 0):
                raise ArtifactError(f"{self.schema}: '{name}' must increase strictly (it is an axis of 'table')")
        if (self.robot_embedded is None) != (self.robot_digest is None):
            raise ArtifactError(f"{self.schema}: 'robot_embedded' and 'robot_digest' come together; rerun ssk reach")
        if self.robot_embedded is not None and (len(self.robot_embedded) != 1 or not
                                                re.fullmatch(r"[0-9a-f]{64}", self.robot_digest)):
            raise ArtifactError(f"{self.schema}: 'robot_embedded' holds one text and 'robot_digest' its 64-digit "
                                "SHA-256 hex; rerun ssk reach")
        if self.robot_meshes is not None and self.robot_embedded is None:
            raise ArtifactError(f"{self.schema}: 'robot_meshes' belongs to a robot copy ('robot_embedded'); rerun ssk reach")
        if self.robot_meshes is not None and 8 * len(self.robot_meshes) > tolerances.EMBED_MESH_MAX_BYTES + 7:
            raise ArtifactError(f"{self.schema}: 'robot_meshes' holds {8 * len(self.robot_meshes) / 1e6:,.1f} MB, more "
                                f"than the {tolerances.EMBED_MESH_MAX_BYTES / 1e6:g} MB of meshes a map carries; "
                                "rerun ssk reach, or pass --robot PATH")
    table_mount: np.ndarray = dataset((2,), "f", optional=True, unit="m", doc="the arm's mount axis (x, y), base frame")
    robot_embedded: list = dataset(("RE",), STRING_DTYPE_TAG, optional=True,
                                   doc="the robot file's copy (one JSON text: cell TOML text, URDF text, tip, name; "
                                       "meshes as pybullet_data:/ssk_assets: references, the robot's own mesh files "
                                       "as ssk_mesh:K with 'meshes': K's suffix, byte count and SHA-256): later stages "
                                       "build the robot from it, reading no file the map names; robot.embedded")
    robot_meshes: np.ndarray = dataset(("RM",), "i", optional=True,
                                       doc="the bytes of the robot's own mesh files robot_embedded names (ssk_mesh:0, "
                                           "1, ... concatenated), packed 8 to a value (little-endian int64, the last "
                                           "zero-padded); at most tolerances.EMBED_MESH_MAX_BYTES bytes; robot.embedded")
    robot_digest: str = attribute(str, default=None, doc="SHA-256 hex of robot_embedded[0]; a copy that does not "
                                                         "match is refused (altered)")


@dataclass(kw_only=True)
class Plan(Artifact):
    """Mobile-base poses and the drawing split and ordered among them."""

    kind: ClassVar[str] = "plan"
    base_pose: np.ndarray = dataset(("J", 3), "f", doc="(x, y, yaw) in the world, execution order",
                                    values=Values(ge=-1e3, le=1e3, cols=slice(2, 3)))
    point_base: np.ndarray = dataset(("N",), "i", doc="base pose drawing each pose; -1 = none",
                                     values=Values(index="J", none=-1))
    sequence: np.ndarray = dataset(("R", 4), "i", doc="(base, first point, last point, reversed)",
                                   values=(Values(index="J", cols=slice(0, 1)),
                                           Values(index="poses:N", cols=slice(1, 3)),
                                           Values(choices=(0, 1), cols=slice(3, 4))))
    poses: Poses = group()
    reach: Reach = group()
    solver: str = attribute(str, default="greedy", values=Values(choices=("greedy", "ilp")))
    universe: str = attribute(str, default="surface", values=Values(choices=("surface", "drawing")))
    seed: int = attribute(int, default=0, values=_GE0)
    covered_fraction: float = attribute(float, default=0.0, values=_UNIT_INTERVAL)
    reachable_fraction: float = attribute(float, default=0.0, values=_UNIT_INTERVAL)
    pen_down_length: float = attribute(float, default=0.0, unit="m", values=_GE0)
    pen_up_length: float = attribute(float, default=0.0, unit="m", values=_GE0)
    estimated_time: float = attribute(float, default=0.0, unit="s", values=_DURATION)
    base_path: np.ndarray = dataset(("P", 4), "f", optional=True,
                                    doc="base waypoints (x, y, yaw, leg) between poses; leg = index of target pose",
                                    values=(Values(ge=-1e3, le=1e3, cols=slice(2, 3)), Values(index="J", cols=slice(3, 4))))
    optimality_gap: float = attribute(float, default=0.0, values=_RATIO)
    lower_bound: int = attribute(int, default=0, doc="proven lower bound on base poses", values=_GE0)
    seams: int = attribute(int, default=0, doc="strokes split between base poses", values=_GE0)
    pen_up_length_input: float = attribute(float, default=0.0, unit="m", doc="pen-up travel before ordering",
                                           values=_GE0)
    cover_size: int = attribute(int, default=0, doc="circles in the set cover of the universe (bases drawing nothing are not kept in base_pose)", values=_GE0)
    greedy_size: int = attribute(int, default=0, doc="circles the greedy algorithm needed on the same candidates",
                                 values=_GE0)
    cover_pose: np.ndarray = dataset(("C", 3), "f", optional=True, doc="(x, y, yaw) of every base pose of the set cover, drawing or not", values=Values(ge=-1e3, le=1e3, cols=slice(2, 3)))
    pen_lift: float = attribute(float, default=0.0, unit="m", doc="pen-up hop off the wall between runs (0 = a plan from before: 0.02)", values=_LIFT)
    draw_speed: float = attribute(float, default=0.0, unit="m/s", doc="pen-down speed the estimated time assumes (0 = 0.05)", values=_GE0)
    run_travel: np.ndarray = dataset(("R",), "f", optional=True, unit="m",
                                     doc="how far off the wall each run's pen-up travel points lie (>= pen_lift)",
                                     values=_LIFT)
    model_error: float = attribute(float, default=0.0, unit="m", doc="poses, approaches and retreats were verified with the wall anywhere within this of its model along its normals", values=_LIFT)
    pose_margin: np.ndarray = dataset(("N",), "f", optional=True, unit="m",
                                      doc="the model error each pose is verified against (<= model_error; "
                                          "less where no base holds more, never below cover's --min-model-error); "
                                          "absent: every pose holds model_error", values=_LIFT)
    coverage: str = attribute(str, default="slab", doc="coverage model: slab (paper, circle C on a height slab) or 3d",
                              values=Values(choices=("slab", "3d")))
    base_lift: np.ndarray = dataset(("J",), "f", optional=True, unit="m",
                                    doc="lift height above the stock mount at each base visit (only with --lift)",
                                    values=Values(ge="lift_min", le="lift_max"))
    lift_min: float = attribute(float, default=0.0, unit="m", doc="the lift's travel, bottom (0 = stock mount)",
                                values=Values(ge=0, le="lift_max"))
    lift_max: float = attribute(float, default=0.0, unit="m", doc="the lift's travel, top; lift_min = lift_max = 0: no lift", values=_LIFT)
    motion_splits: int = attribute(int, default=0, doc="pen-down runs split by the continuous-motion check",
                                   values=_GE0)
    run_layer: np.ndarray = dataset(("R",), "i", optional=True, doc="layer (colour) each pen-down run of sequence draws", values=Values(index="poses:L"))
    pen_changes: int = attribute(int, default=0, doc="colour switches along sequence (the first pen is not a change)",
                                 values=_GE0)
    pen_change_time: float = attribute(float, default=0.0, unit="s", doc="time priced per pen change",
                                       values=_DURATION)
    color_mode: str = attribute(str, default="base-major", doc="'base-major' (one visit per base) or 'colour-major' (one pass per colour)", values=Values(choices=("base-major", "colour-major")))
    visit_session: np.ndarray = dataset(("J",), "i", optional=True,
                                        doc="work session (shift) of each base visit, 0-based, non-decreasing (cover --shift)",
                                        values=_GE0)
    session_time: np.ndarray = dataset(("K",), "f", optional=True, unit="s",
                                       doc="estimated time of each session: its visits, the closing lift-down and pen "
                                           "cap, and (after the first) the re-localisation that opens it", values=_DURATION)
    shift: float = attribute(float, default=0.0, unit="s", doc="the longest session asked for (0 = one session)",
                             values=_DURATION)
    run_pen_swap: np.ndarray = dataset(("R",), "i", optional=True,
                                       doc="1 where a fresh pen of the same colour is fitted before the run (cover --pen-capacity)",
                                       values=_FLAG)
    pen_swaps: int = attribute(int, default=0, doc="pens swapped because they ran dry (beside pen_changes, the colour switches)",
                               values=_GE0)
    pen_capacity: float = attribute(float, default=0.0, unit="m", doc="metres of line a pen draws (0 = not limited)",
                                    values=_GE0)
    session: int = attribute(int, default=-1, doc="the one work session this plan holds (simulate/export --session; "
                                                  "the other sessions' poses have point_base -1), -1 = the whole plan",
                             values=Values(ge=-1))
    pose_axis: np.ndarray = dataset(("N", 3), "f", optional=True,
                                    doc="unit pen axis (into the wall, world frame) each pose is drawn with: "
                                        "-normal, or tilted from it within cover's --max-tilt where only a "
                                        "tilted pen holds the pose's margin; absent: every pose along -normal",
                                    values=Values(ge=-1, le=1))

    def check(self):
        n = len(self.poses.position)
        j = len(self.base_pose)
        if self.pose_axis is not None and (len(self.pose_axis) != n or (
                n and np.abs(np.linalg.norm(self.pose_axis, axis=1) - 1.0).max() > 1e-6)):
            raise ArtifactError(f"{self.schema}: 'pose_axis' must hold one unit pen axis for each of the {n} poses")
        for name in ("base_pose", "cover_pose", "base_path"):
            rows = getattr(self, name)
            if rows is not None and rows.size and np.abs(rows[:, :2]).max() > tolerances.PLAUSIBLE_COORDINATE:
                raise ArtifactError(f"{self.schema}: '{name}' holds base positions beyond "
                                    f"{tolerances.PLAUSIBLE_COORDINATE:g} m")
        if len(self.point_base) != n:
            raise ArtifactError(f"{self.schema}: 'point_base' has {len(self.point_base)} rows for {n} poses")
        if self.point_base.size and (self.point_base.min() < -1 or self.point_base.max() >= j):
            raise ArtifactError(f"{self.schema}: 'point_base' refers to a base pose that does not exist")
        s = self.sequence
        if s.size:
            if s[:, 0].min() < 0 or s[:, 0].max() >= j:
                raise ArtifactError(f"{self.schema}: 'sequence' refers to a base pose that does not exist")
            if s[:, 1:3].min() < 0 or s[:, 1:3].max() >= n or np.any(s[:, 2] < s[:, 1]):
                raise ArtifactError(f"{self.schema}: 'sequence' point ranges are invalid")
        if self.run_layer is not None and len(self.run_layer) != len(s):
            raise ArtifactError(f"{self.schema}: 'run_layer' has {len(self.run_layer)} rows for {len(s)} runs")
        vs = self.visit_session
        if vs is not None and vs.size and (vs[0] != 0 or np.any(np.diff(vs) < 0) or np.any(np.diff(vs) > 1)
                                           or self.session_time is None or len(self.session_time) != vs[-1] + 1):
            raise ArtifactError(f"{self.schema}: 'visit_session' must count sessions 0, 1, ... in visit order, one "
                                f"'session_time' each")

    # derived views (computed, never stored)
    def pen_axes(self) -> np.ndarray:
        """(N, 3) unit pen axes (into the wall, world frame) the poses are drawn with:
        ``pose_axis``, or −normal for plans without it."""
        if self.pose_axis is not None:
            return np.asarray(self.pose_axis, dtype=float)
        return -np.asarray(self.poses.normal, dtype=float)

    def run_points(self, r: int) -> np.ndarray:
        """Pose indices (k,) of ``sequence`` row ``r`` in drawing order."""
        return sequence_run_points(self.sequence[r])

    def runs(self) -> list[np.ndarray]:
        """Pose indices of every ``sequence`` row in drawing order (one (k,) array per row)."""
        return [sequence_run_points(row) for row in self.sequence]

    def distinct_bases(self) -> int:
        """Base poses the robot stops at, counted once however many visits (one per colour
        with ``color_mode`` colour-major) return to them."""
        return len(np.unique(np.round(self.base_pose, 9), axis=0)) if len(self.base_pose) else 0

    def runs_of_base(self, j: int) -> np.ndarray:
        """Row numbers (into ``sequence``) of the runs drawn from base pose ``j``, in order."""
        return np.flatnonzero(self.sequence[:, 0] == j)

    def runs_length(self) -> float:
        """Pen-down length (m) of the runs in ``sequence``, measured on the poses."""
        return runs_length(self.sequence, self.poses.position, self.poses.stroke)

    def runs_layer(self) -> np.ndarray:
        """Layer (R,) each run draws: ``run_layer``, or for plans made before it the layer of
        each run's stroke."""
        if self.run_layer is not None:
            return np.asarray(self.run_layer, dtype=np.int64)
        if not len(self.sequence):
            return np.zeros(0, np.int64)
        return np.asarray(self.poses.stroke_layer, dtype=np.int64)[self.poses.stroke[self.sequence[:, 1]]]


def sequence_run_points(row) -> np.ndarray:
    """Pose indices (k,) of one ``sequence`` row (base, first, last, reversed) in drawing order."""
    idx = np.arange(int(row[1]), int(row[2]) + 1)
    return idx[::-1] if int(row[3]) else idx


def runs_length(sequence: np.ndarray, position: np.ndarray, stroke: np.ndarray) -> float:
    """Pen-down length (m): the steps between consecutive poses (N, 3) of one stroke (N,) that
    lie inside a run of ``sequence`` (R, 4); a run never crosses strokes, this also holds if it did."""
    n = len(position)
    if n < 2:
        return 0.0
    steps = np.linalg.norm(np.diff(position, axis=0), axis=1)
    in_run = np.zeros(n - 1, dtype=bool)
    for _, first, last, _ in np.asarray(sequence).reshape(-1, 4):
        in_run[first:last] = True
    return float(steps[in_run & (np.diff(stroke) == 0)].sum())


@dataclass(kw_only=True)
class Run(Artifact):
    """A simulated drawing: the ink the pen left and how well it matches the plan."""

    kind: ClassVar[str] = "run"
    ink: np.ndarray = dataset(("M", 3), "f", unit="m", doc="pen-tip contact positions")
    ink_force: np.ndarray = dataset(("M",), "f", unit="N", doc="normal contact force", values=_GE0)
    ink_time: np.ndarray = dataset(("M",), "f", unit="s", doc="simulated time", values=_DURATION)
    ink_point: np.ndarray = dataset(("M",), "i", doc="nearest planned pose", values=Values(index="plan:poses:N"))
    ink_layer: np.ndarray = dataset(("M",), "i", optional=True, doc="layer (colour) of each ink sample's run",
                                    values=Values(index="plan:poses:L"))
    contact_ratio: float = attribute(float, doc="inked length / planned pen-down length", values=_RATIO)
    force_mean: float = attribute(float, unit="N", doc="mean pen force over the pen-down strokes' control steps "
                                                      "in contact (force_trace rows with contact 1)",
                                  values=Values(ge=0, nan=True))
    force_std: float = attribute(float, unit="N", doc="standard deviation over the same steps as force_mean",
                                 values=Values(ge=0, nan=True))
    ink_error_mean: float = attribute(float, unit="m", values=Values(ge=0, nan=True))
    ink_error_p95: float = attribute(float, unit="m", values=Values(ge=0, nan=True))
    sim_time: float = attribute(float, unit="s", values=_DURATION)
    wall_time: float = attribute(float, unit="s", values=_DURATION)
    surface_deviation: float = attribute(float, unit="m", values=Values(ge=0, nan=True))
    force_max: float = attribute(float, default=0.0, unit="N", doc="largest pen force at any step: strokes, touchdown, lift, pen-up contact", values=_GE0)
    ink_gap_max: float = attribute(float, default=float("nan"), unit="m",
                                   doc="longest stretch of planned pen-down path left without ink (NaN: not measured)",
                                   values=Values(ge=0, nan=True))
    first_run: int = attribute(int, default=0, doc="the sequence row the run started at (simulate --from-run)",
                               values=_GE0)
    complete: bool = attribute(bool, default=True,
                               doc="false: the run was interrupted and holds only the rows first_run..next_run-1")
    next_run: int = attribute(int, default=-1,
                              doc="the sequence row to resume from (--from-run); the row count when complete",
                              values=Values(ge=0, none=-1))
    controller: str = attribute(str, default="impedance", values=Values(choices=("impedance", "position")))
    force_target: float = attribute(float, default=0.0, unit="N", doc="the pen force asked for (k_z * gamma_z)",
                                    values=_GE0)
    force_feedback: bool = attribute(bool, default=False, doc="the impedance target also tracked the measured force")
    pen_offset: float = attribute(float, default=0.0, unit="m", doc="gamma_z: virtual target depth beyond the model (Eq. 7)", values=_GE0)
    pen_up_contact_time: float = attribute(float, default=0.0, unit="s", doc="time the pen touched the wall while moving pen-up (no ink recorded)", values=_DURATION)
    steps_per_second: float = attribute(float, default=0.0, values=Values(ge=0, le=1e12))
    real_time_factor: float = attribute(float, default=0.0, values=Values(ge=0, le=1e12))
    seed: int = attribute(int, default=0, values=_GE0)
    seam_error_max: float = attribute(float, default=0.0, unit="m",
                                      doc="worst misalignment of a stroke's two inked halves where it is split "
                                          "between base poses (step across the path and change of the gap along "
                                          "it, on the true wall); 0 without seams", values=Values(ge=0, nan=True))
    base_error_xy: float = attribute(float, default=0.0, unit="m", doc="std of the simulated odometry error of each base visit, x and y", values=_GE0)
    base_error_yaw: float = attribute(float, default=0.0, unit="deg", doc="std of the simulated odometry error of each base visit, yaw", values=Values(ge=0, le=360))
    localized: bool = attribute(bool, default=False, doc="each visit's base pose was re-registered from a simulated wall scan")
    localize_residual_max: float = attribute(float, default=0.0, unit="m", doc="worst RMS scan-to-model residual of a visit's registration", values=Values(ge=0, nan=True))
    localize_time_max: float = attribute(float, default=0.0, unit="s", doc="longest registration of one visit", values=_DURATION)
    localize_unconstrained: int = attribute(int, default=0, doc="visits whose scan left a direction of the base pose unconstrained (kept from odometry)", values=_GE0)
    seam_errors: np.ndarray = dataset(("S",), "f", optional=True, unit="m", doc="misalignment of each seam",
                                      values=Values(ge=0, nan=True))
    base_true: np.ndarray = dataset(("J", 3), "f", optional=True, doc="where the base really stood at each visit (x m, y m, yaw rad)", values=(Values(ge=-tolerances.PLAUSIBLE_COORDINATE, le=tolerances.PLAUSIBLE_COORDINATE, cols=slice(0, 2)), Values(ge=-1e3, le=1e3, cols=slice(2, 3))))
    base_believed: np.ndarray = dataset(("J", 3), "f", optional=True, doc="where the robot believed it stood (odometry, or the registration)", values=(Values(ge=-tolerances.PLAUSIBLE_COORDINATE, le=tolerances.PLAUSIBLE_COORDINATE, cols=slice(0, 2)), Values(ge=-1e3, le=1e3, cols=slice(2, 3))))
    base_registered: np.ndarray = dataset(("J", 3), "f", optional=True,
                                          doc="what each visit's scan registered the base to (the plan's pose where a "
                                              "visit was not localised); without base error it is reported, not used",
                                          values=(Values(ge=-tolerances.PLAUSIBLE_COORDINATE,
                                                         le=tolerances.PLAUSIBLE_COORDINATE, cols=slice(0, 2)), Values(ge=-1e3, le=1e3, cols=slice(2, 3))))
    force_trace: np.ndarray = dataset(("T", 3), "f", optional=True,
                                      doc="(time s, force N, in contact 0/1) at every control step while pen down",
                                      values=(Values(ge=0, le=tolerances.PLAUSIBLE_DURATION, cols=slice(0, 1)),
                                              Values(ge=0, le=tolerances.PLAUSIBLE_FORCE, cols=slice(1, 2)),
                                              Values(choices=(0, 1), cols=slice(2, 3))))
    ink_error: np.ndarray = dataset(("M",), "f", optional=True, unit="m", doc="distance of each ink point to the path",
                                    values=_GE0)
    true_vertices: np.ndarray = dataset(("TV", 3), "f", optional=True, unit="m", doc="the simulated wall")
    true_faces: np.ndarray = dataset(("TF", 3), "i", optional=True, values=Values(index="TV"))
    plan: Plan = group(optional=True)

    def check(self):
        if self.plan is not None:
            rows = len(self.plan.sequence)
            if self.first_run > rows or self.next_run > rows:
                raise ArtifactError(f"{self.schema}: 'first_run'/'next_run' ({self.first_run}, {self.next_run}) "
                                    f"lie beyond the plan's {rows} runs")


KINDS: dict[str, type[Artifact]] = {
    cls.kind: cls for cls in (Strokes, Points, Surface, UV, Poses, Reach, Plan, Run)
}

#: (kind, major) -> class able to read that layout. Add older majors here with an upgrade.
READERS: dict[tuple[str, int], type[Artifact]] = {(c.kind, c.major): c for c in KINDS.values()}


