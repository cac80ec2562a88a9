"""Artifact dataclasses and their HDF5 I/O — the only module that reads or writes artifacts.

Every artifact is one HDF5 file whose root carries ``ssk_schema = "ssk.<kind>/<major>"``,
``ssk_version`` and ``provenance`` (JSON: command line, inputs' names and SHA-256,
parameters, seed). Nested artifacts (the ``surface/`` group of poses, the ``poses/`` and
``reach/`` groups of a plan) are stored as groups carrying their own ``ssk_schema``.

Fields are declared with :func:`dataset` (an array with a symbolic shape and a dtype
class) or :func:`attribute` (a scalar root attribute). Symbolic dimensions ("K", "N", ...)
must agree across the datasets of one artifact; ``validate()`` checks shapes, dtypes and
finiteness, and runs the kind's own invariants.

Readers are versioned: :data:`READERS` maps ``(kind, major)`` to the class that reads that
layout; an older major with a registered upgrade is read and upgraded, an unknown one is
refused with a message that says which versions this ssk reads.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Iterable

import numpy as np

from . import __version__
from .errors import ArtifactError, InputError, UsageError

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
STRING_DTYPE_TAG = "str"


# ----------------------------------------------------------------------------------------
# field declarations
def dataset(shape: tuple, dtype: str, *, optional: bool = False, unit: str = "", doc: str = ""):
    """Declare an array field. ``shape`` holds ints or dimension names; ``dtype`` is
    ``"f"`` (float64), ``"i"`` (int64), ``"b"`` (bool) or ``"str"`` (UTF-8 strings)."""
    meta = {"role": "dataset", "shape": shape, "dtype": dtype, "unit": unit, "doc": doc,
            "optional": optional}
    if optional:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


def attribute(kind: type, *, default: Any = dataclasses.MISSING, unit: str = "", doc: str = ""):
    """Declare a scalar root attribute (float, int, str or bool)."""
    meta = {"role": "attribute", "type": kind, "unit": unit, "doc": doc}
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def group(doc: str = "", optional: bool = False):
    """Declare a nested artifact stored as an HDF5 group."""
    meta = {"role": "group", "doc": doc, "optional": optional}
    if optional:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


_NUMPY_DTYPES = {"f": np.float64, "i": np.int64, "b": np.bool_}


def _coerce(name: str, value: Any, dtype: str) -> Any:
    if dtype == STRING_DTYPE_TAG:
        if isinstance(value, np.ndarray):
            value = value.tolist()
        return [v.decode() if isinstance(v, bytes) else str(v) for v in value]
    arr = np.asarray(value)
    target = _NUMPY_DTYPES[dtype]
    if dtype == "f" and not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise ArtifactError(f"dataset '{name}' must be numeric, got {arr.dtype}")
    if dtype == "i" and arr.size and np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            raise ArtifactError(f"dataset '{name}' must hold integers")
    return np.ascontiguousarray(arr, dtype=target)


# ----------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class Artifact:
    """Base of all artifact kinds. Subclasses set ``kind`` and ``major``."""

    kind: ClassVar[str] = ""
    major: ClassVar[int] = 1

    provenance: dict = field(default_factory=dict, metadata={"role": "provenance"})

    # -- declared layout --
    @classmethod
    def fields_by_role(cls, role: str) -> list[dataclasses.Field]:
        return [f for f in dataclasses.fields(cls) if f.metadata.get("role") == role]

    @property
    def schema(self) -> str:
        return f"ssk.{self.kind}/{self.major}"

    def __post_init__(self):
        for f in self.fields_by_role("dataset"):
            value = getattr(self, f.name)
            if value is None:
                continue
            setattr(self, f.name, _coerce(f.name, value, f.metadata["dtype"]))
        for f in self.fields_by_role("attribute"):
            value = getattr(self, f.name)
            if value is not None and not isinstance(value, f.metadata["type"]):
                try:
                    setattr(self, f.name, f.metadata["type"](value))
                except (TypeError, ValueError) as exc:
                    raise ArtifactError(f"attribute '{f.name}' must be {f.metadata['type'].__name__}") from exc

    # -- validation --
    def validate(self) -> "Artifact":
        """Check shapes, dtypes, finiteness and the kind's invariants; return self."""
        dims: dict[str, int] = {}
        for f in self.fields_by_role("dataset"):
            value = getattr(self, f.name)
            if value is None:
                if not f.metadata["optional"]:
                    raise ArtifactError(f"{self.schema}: dataset '{f.name}' is missing")
                continue
            shape = (len(value),) if f.metadata["dtype"] == STRING_DTYPE_TAG else value.shape
            want = f.metadata["shape"]
            if len(shape) != len(want):
                raise ArtifactError(
                    f"{self.schema}: dataset '{f.name}' has shape {shape}, expected {_shape_text(want)}")
            for got, dim in zip(shape, want):
                if isinstance(dim, int):
                    if got != dim:
                        raise ArtifactError(
                            f"{self.schema}: dataset '{f.name}' has shape {shape}, expected {_shape_text(want)}")
                elif dims.setdefault(dim, got) != got:
                    raise ArtifactError(
                        f"{self.schema}: dataset '{f.name}' has {got} rows along {dim}, "
                        f"but another dataset has {dims[dim]}")
            if f.metadata["dtype"] == "f" and value.size and not np.all(np.isfinite(value)):
                raise ArtifactError(f"{self.schema}: dataset '{f.name}' holds NaN or infinite values")
        for f in self.fields_by_role("group"):
            sub = getattr(self, f.name)
            if sub is None:
                if not f.metadata["optional"]:
                    raise ArtifactError(f"{self.schema}: group '{f.name}/' is missing")
                continue
            sub.validate()
        self.check()
        return self

    def check(self) -> None:
        """Kind-specific invariants; raise :class:`ArtifactError` when broken."""

    def summary(self) -> dict:
        """Attributes and dataset shapes, for ``ssk info``."""
        out: dict[str, Any] = {"kind": self.schema}
        attrs = {f.name: getattr(self, f.name) for f in self.fields_by_role("attribute")}
        out["attributes"] = attrs
        shapes = {}
        for f in self.fields_by_role("dataset"):
            value = getattr(self, f.name)
            if value is None:
                continue
            shapes[f.name] = [len(value)] if f.metadata["dtype"] == STRING_DTYPE_TAG else list(value.shape)
        out["datasets"] = shapes
        groups = {}
        for f in self.fields_by_role("group"):
            sub = getattr(self, f.name)
            if sub is not None:
                groups[f.name] = sub.summary()
        if groups:
            out["groups"] = groups
        if self.provenance:
            out["provenance"] = self.provenance
        return out

    def replace(self, **changes) -> "Artifact":
        return dataclasses.replace(self, **changes)


def _shape_text(shape: tuple) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ")"


def _check_stroke_index(schema: str, name: str, stroke: np.ndarray, n_strokes: int | None = None):
    if stroke.size == 0:
        return
    if stroke.min() < 0 or np.any(np.diff(stroke) < 0):
        raise ArtifactError(f"{schema}: '{name}' must be non-negative and non-decreasing")
    if n_strokes is not None and stroke.max() >= n_strokes:
        raise ArtifactError(f"{schema}: '{name}' refers to stroke {stroke.max()} of {n_strokes}")


def _check_layers(schema: str, stroke_layer: np.ndarray, layer_color: list[str]):
    if stroke_layer.size and (stroke_layer.min() < 0 or stroke_layer.max() >= len(layer_color)):
        raise ArtifactError(f"{schema}: 'stroke_layer' refers to a layer not in 'layer_color'")
    for c in layer_color:
        if len(c) != 7 or c[0] != "#" or any(ch not in "0123456789abcdefABCDEF" for ch in c[1:]):
            raise ArtifactError(f"{schema}: layer colour '{c}' is not #rrggbb")


# ----------------------------------------------------------------------------------------
# the kinds (SPEC "Datasets each kind must hold")
@dataclass(kw_only=True)
class Strokes(Artifact):
    """Cubic Bézier strokes in paper space (x right, y up, metres)."""

    kind: ClassVar[str] = "strokes"
    segments: np.ndarray = dataset(("K", 4, 2), "f", unit="m", doc="cubic Bézier control points")
    segment_stroke: np.ndarray = dataset(("K",), "i", doc="stroke of each segment, non-decreasing")
    segment_pressure: np.ndarray = dataset(("K", 2), "f", doc="pen pressure at segment start/end, [0, 1]")
    stroke_layer: np.ndarray = dataset(("S",), "i", doc="layer of each stroke")
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG, doc="#rrggbb of each layer")
    width: float = attribute(float, unit="m", doc="drawing width")
    height: float = attribute(float, unit="m", doc="drawing height")
    layer_name: list = dataset(("L",), STRING_DTYPE_TAG, optional=True, doc="layer names (SVG ids)")
    source: str = attribute(str, default="", doc="'svg' or 'pen'")

    @property
    def n_strokes(self) -> int:
        return int(len(self.stroke_layer))

    def check(self):
        _check_stroke_index(self.schema, "segment_stroke", self.segment_stroke, self.n_strokes)
        if self.segment_stroke.size and len(np.unique(self.segment_stroke)) != self.n_strokes:
            raise ArtifactError(f"{self.schema}: every stroke must have at least one segment")
        if self.segment_pressure.size and (self.segment_pressure.min() < 0 or self.segment_pressure.max() > 1):
            raise ArtifactError(f"{self.schema}: pressure must lie in [0, 1]")
        _check_layers(self.schema, self.stroke_layer, self.layer_color)


@dataclass(kw_only=True)
class Points(Artifact):
    """Drawing points D in paper space (metres), grouped in strokes."""

    kind: ClassVar[str] = "points"
    xy: np.ndarray = dataset(("N", 2), "f", unit="m", doc="drawing points")
    stroke: np.ndarray = dataset(("N",), "i", doc="stroke of each point, non-decreasing")
    pressure: np.ndarray = dataset(("N",), "f", doc="pen pressure, [0, 1]")
    stroke_layer: np.ndarray = dataset(("S",), "i", doc="layer of each stroke")
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG, doc="#rrggbb of each layer")
    tolerance: float = attribute(float, unit="m", doc="flatness tolerance of the sampling")
    max_spacing: float = attribute(float, unit="m", doc="longest step between points")
    width: float = attribute(float, unit="m")
    height: float = attribute(float, unit="m")

    def check(self):
        _check_stroke_index(self.schema, "stroke", self.stroke, len(self.stroke_layer))
        _check_layers(self.schema, self.stroke_layer, self.layer_color)


@dataclass(kw_only=True)
class Surface(Artifact):
    """A disk-topology triangle mesh of the wall, in the world frame (metres)."""

    kind: ClassVar[str] = "surface"
    vertices: np.ndarray = dataset(("V", 3), "f", unit="m")
    faces: np.ndarray = dataset(("F", 3), "i")
    vertex_normals: np.ndarray = dataset(("V", 3), "f", doc="unit normals toward the drawing side")
    area: float = attribute(float, unit="m^2")
    source: str = attribute(str, default="", doc="'mesh' or 'cloud'")

    def check(self):
        if self.faces.size and (self.faces.min() < 0 or self.faces.max() >= len(self.vertices)):
            raise ArtifactError(f"{self.schema}: 'faces' index a vertex that does not exist")
        if len(self.vertex_normals):
            norms = np.linalg.norm(self.vertex_normals, axis=1)
            if np.any(np.abs(norms - 1.0) > 1e-6):
                raise ArtifactError(f"{self.schema}: 'vertex_normals' must be unit vectors")


@dataclass(kw_only=True)
class UV(Surface):
    """A surface with its parameterization Ω (metres, area-preserving scale, upright)."""

    kind: ClassVar[str] = "uv"
    uv: np.ndarray = dataset(("V", 2), "f", unit="m", doc="parameter coordinates, upright, not mirrored")
    face_conformal: np.ndarray = dataset(("F",), "f", doc="sigma1/sigma2 per face, 1 = conformal")
    face_area_ratio: np.ndarray = dataset(("F",), "f", doc="UV area / 3-D area per face")
    method: str = attribute(str, default="lscm", doc="'lscm', 'projection' or 'arap'")
    conformal_median: float = attribute(float, default=1.0)
    conformal_p95: float = attribute(float, default=1.0)
    area_ratio_p05: float = attribute(float, default=1.0)
    area_ratio_p95: float = attribute(float, default=1.0)
    flipped_faces: int = attribute(int, default=0, doc="UV triangles of reversed orientation")


@dataclass(kw_only=True)
class Poses(Artifact):
    """Drawing poses D' on the surface: positions, normals and pen-frame quaternions."""

    kind: ClassVar[str] = "poses"
    position: np.ndarray = dataset(("N", 3), "f", unit="m", doc="pen-tip targets on the surface")
    normal: np.ndarray = dataset(("N", 3), "f", doc="unit surface normal, toward the robot")
    quaternion: np.ndarray = dataset(("N", 4), "f", doc="pen frame (x, y, z, w); z = -normal")
    stroke: np.ndarray = dataset(("N",), "i")
    xy: np.ndarray = dataset(("N", 2), "f", unit="m", doc="paper-space point of each pose")
    pressure: np.ndarray = dataset(("N",), "f")
    stroke_layer: np.ndarray = dataset(("S",), "i")
    layer_color: list = dataset(("L",), STRING_DTYPE_TAG)
    uv: np.ndarray = dataset(("N", 2), "f", unit="m")
    face: np.ndarray = dataset(("N",), "i", doc="surface face holding each pose")
    surface: UV = group(doc="the uv artifact the poses were placed on")
    width: float = attribute(float, default=0.0, unit="m", doc="placed drawing width")
    height: float = attribute(float, default=0.0, unit="m", doc="placed drawing height")

    def check(self):
        _check_stroke_index(self.schema, "stroke", self.stroke, len(self.stroke_layer))
        _check_layers(self.schema, self.stroke_layer, self.layer_color)
        if self.face.size and (self.face.min() < 0 or self.face.max() >= len(self.surface.faces)):
            raise ArtifactError(f"{self.schema}: 'face' indexes a face not in 'surface/'")


@dataclass(kw_only=True)
class Reach(Artifact):
    """Reachability (coverage) map of the arm in its base frame, for one height slab."""

    kind: ClassVar[str] = "reach"
    cells: np.ndarray = dataset(("M", 3), "f", unit="m", doc="reachable pen-tip positions, base frame")
    resolution: float = attribute(float, unit="m")
    cone_deg: float = attribute(float, doc="pen axis cone about horizontal-forward, degrees")
    z_min: float = attribute(float, unit="m", doc="slab bottom, world height")
    z_max: float = attribute(float, unit="m", doc="slab top, world height")
    coverage_radius: float = attribute(float, unit="m", doc="radius of the coverage circle C")
    coverage_offset: float = attribute(float, unit="m", doc="C's centre is (coverage_offset, 0) in the base frame")
    base_radius: float = attribute(float, unit="m", doc="radius of the base bounding circle B (with safety)")
    robot: str = attribute(str, doc="robot model name or URDF path")
    tested_cells: np.ndarray = dataset(("T", 3), "f", optional=True, unit="m", doc="every cell tested")
    tip_link: str = attribute(str, default="pen_tip")
    pen_length: float = attribute(float, default=0.0, unit="m")
    safety: float = attribute(float, default=0.0, unit="m")
    table: np.ndarray = dataset(("TZ", "TD", "TP", "TE"), "b", optional=True,
                                doc="3-D reach: pen perpendicular reachable at (height, distance from the mount axis, "
                                    "azimuth of the pen from the tip's bearing, pen elevation); robot.reach_table")
    table_z: np.ndarray = dataset(("TZ",), "f", optional=True, unit="m", doc="table heights, stock mount")
    table_distance: np.ndarray = dataset(("TD",), "f", optional=True, unit="m", doc="table horizontal distances")
    table_azimuth: np.ndarray = dataset(("TP",), "f", optional=True, unit="rad", doc="table pen azimuths")
    table_elevation: np.ndarray = dataset(("TE",), "f", optional=True, unit="rad", doc="table pen elevations")
    table_mount: np.ndarray = dataset((2,), "f", optional=True, unit="m", doc="the arm's mount axis (x, y), base frame")


@dataclass(kw_only=True)
class Plan(Artifact):
    """Mobile-base poses and the drawing split and ordered among them."""

    kind: ClassVar[str] = "plan"
    base_pose: np.ndarray = dataset(("J", 3), "f", doc="(x, y, yaw) in the world, execution order")
    point_base: np.ndarray = dataset(("N",), "i", doc="base pose drawing each pose; -1 = none")
    sequence: np.ndarray = dataset(("R", 4), "i", doc="(base, first point, last point, reversed)")
    poses: Poses = group()
    reach: Reach = group()
    solver: str = attribute(str, default="greedy")
    universe: str = attribute(str, default="surface")
    seed: int = attribute(int, default=0)
    covered_fraction: float = attribute(float, default=0.0)
    reachable_fraction: float = attribute(float, default=0.0)
    pen_down_length: float = attribute(float, default=0.0, unit="m")
    pen_up_length: float = attribute(float, default=0.0, unit="m")
    estimated_time: float = attribute(float, default=0.0, unit="s")
    base_path: np.ndarray = dataset(("P", 4), "f", optional=True,
                                    doc="base waypoints (x, y, yaw, leg) between poses; leg = index of target pose")
    optimality_gap: float = attribute(float, default=0.0)
    lower_bound: int = attribute(int, default=0, doc="proven lower bound on base poses")
    seams: int = attribute(int, default=0, doc="strokes split between base poses")
    pen_up_length_input: float = attribute(float, default=0.0, unit="m", doc="pen-up travel before ordering")
    cover_size: int = attribute(int, default=0, doc="circles in the set cover of the universe (bases drawing nothing are not kept in base_pose)")
    greedy_size: int = attribute(int, default=0, doc="circles the greedy algorithm needed on the same candidates")
    cover_pose: np.ndarray = dataset(("C", 3), "f", optional=True, doc="(x, y, yaw) of every base pose of the set cover, drawing or not")
    coverage: str = attribute(str, default="slab", doc="coverage model: slab (paper, circle C on a height slab) or 3d")
    base_lift: np.ndarray = dataset(("J",), "f", optional=True, unit="m",
                                    doc="lift height above the stock mount at each base visit (only with --lift)")
    lift_min: float = attribute(float, default=0.0, unit="m", doc="the lift's travel, bottom (0 = stock mount)")
    lift_max: float = attribute(float, default=0.0, unit="m", doc="the lift's travel, top; lift_min = lift_max = 0: no lift")
    motion_splits: int = attribute(int, default=0, doc="pen-down runs split by the continuous-motion check")

    def check(self):
        n = len(self.poses.position)
        j = len(self.base_pose)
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


@dataclass(kw_only=True)
class Run(Artifact):
    """A simulated drawing: the ink the pen left and how well it matches the plan."""

    kind: ClassVar[str] = "run"
    ink: np.ndarray = dataset(("M", 3), "f", unit="m", doc="pen-tip contact positions")
    ink_force: np.ndarray = dataset(("M",), "f", unit="N", doc="normal contact force")
    ink_time: np.ndarray = dataset(("M",), "f", unit="s", doc="simulated time")
    ink_point: np.ndarray = dataset(("M",), "i", doc="nearest planned pose")
    contact_ratio: float = attribute(float, doc="inked length / planned pen-down length")
    force_mean: float = attribute(float, unit="N")
    force_std: float = attribute(float, unit="N")
    ink_error_mean: float = attribute(float, unit="m")
    ink_error_p95: float = attribute(float, unit="m")
    sim_time: float = attribute(float, unit="s")
    wall_time: float = attribute(float, unit="s")
    surface_deviation: float = attribute(float, unit="m")
    force_max: float = attribute(float, default=0.0, unit="N")
    controller: str = attribute(str, default="impedance")
    force_target: float = attribute(float, default=0.0, unit="N", doc="the pen force asked for (k_z * gamma_z)")
    force_feedback: bool = attribute(bool, default=False, doc="the impedance target also tracked the measured force")
    pen_offset: float = attribute(float, default=0.0, unit="m", doc="gamma_z: virtual target depth beyond the model (Eq. 7)")
    pen_up_contact_time: float = attribute(float, default=0.0, unit="s", doc="time the pen touched the wall while moving pen-up (no ink recorded)")
    steps_per_second: float = attribute(float, default=0.0)
    real_time_factor: float = attribute(float, default=0.0)
    seed: int = attribute(int, default=0)
    force_trace: np.ndarray = dataset(("T", 3), "f", optional=True,
                                      doc="(time s, force N, in contact 0/1) at every control step while pen down")
    ink_error: np.ndarray = dataset(("M",), "f", optional=True, unit="m", doc="distance of each ink point to the path")
    true_vertices: np.ndarray = dataset(("TV", 3), "f", optional=True, unit="m", doc="the simulated wall")
    true_faces: np.ndarray = dataset(("TF", 3), "i", optional=True)
    plan: Plan = group(optional=True)


KINDS: dict[str, type[Artifact]] = {
    cls.kind: cls for cls in (Strokes, Points, Surface, UV, Poses, Reach, Plan, Run)
}

#: (kind, major) -> class able to read that layout. Add older majors here with an upgrade.
READERS: dict[tuple[str, int], type[Artifact]] = {(c.kind, c.major): c for c in KINDS.values()}


# ----------------------------------------------------------------------------------------
# provenance
def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def make_provenance(inputs: Iterable[tuple[str, bytes | str]] = (), parameters: dict | None = None,
                    seed: int | None = None, command: list[str] | None = None) -> dict:
    """Provenance record: the command line, each input's name and SHA-256, parameters, seed."""
    ins = []
    for name, data in inputs:
        if isinstance(data, str):
            data = data.encode()
        ins.append({"name": str(name), "sha256": sha256_bytes(data)})
    return {
        "command": list(sys.argv) if command is None else list(command),
        "inputs": ins,
        "parameters": _jsonable(parameters or {}),
        "seed": seed,
        "ssk_version": __version__,
    }


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


# ----------------------------------------------------------------------------------------
# HDF5 encoding
def _write_group(h5group, art: Artifact) -> None:
    import h5py

    art.validate()
    h5group.attrs["ssk_schema"] = art.schema
    h5group.attrs["ssk_version"] = __version__
    h5group.attrs["provenance"] = json.dumps(_jsonable(art.provenance), sort_keys=True)
    for f in art.fields_by_role("attribute"):
        value = getattr(art, f.name)
        if value is not None:
            h5group.attrs[f.name] = value
    for f in art.fields_by_role("dataset"):
        value = getattr(art, f.name)
        if value is None:
            continue
        if f.metadata["dtype"] == STRING_DTYPE_TAG:
            h5group.create_dataset(f.name, data=np.array(value, dtype=object),
                                   dtype=h5py.string_dtype("utf-8"), track_times=False)
        else:
            kwargs = {}
            if value.size > 4096:
                kwargs = {"compression": "gzip", "compression_opts": 4, "shuffle": True}
            h5group.create_dataset(f.name, data=value, track_times=False, **kwargs)
    for f in art.fields_by_role("group"):
        sub = getattr(art, f.name)
        if sub is not None:
            _write_group(h5group.create_group(f.name, track_order=True), sub)


def _read_group(h5group, where: str) -> Artifact:
    schema = _attr_str(h5group.attrs.get("ssk_schema"))
    if not schema:
        raise ArtifactError(f"{where} has no 'ssk_schema' attribute: it was not written by ssk")
    kind, major = parse_schema(schema, where)
    cls = READERS.get((kind, major))
    if cls is None:
        known = sorted(f"ssk.{k}/{m}" for k, m in READERS if k == kind)
        if not known:
            raise ArtifactError(f"{where} is of unknown kind '{schema}'")
        raise ArtifactError(
            f"{where} is {schema}, which this ssk {__version__} cannot read (it reads {', '.join(known)}); "
            f"convert it with the ssk version that wrote it, or rerun the stage that made it")
    values: dict[str, Any] = {}
    for f in cls.fields_by_role("dataset"):
        if f.name in h5group:
            ds = h5group[f.name]
            if f.metadata["dtype"] == STRING_DTYPE_TAG:
                values[f.name] = [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]
            else:
                values[f.name] = ds[()]
        elif not f.metadata["optional"]:
            raise ArtifactError(f"{where} ({schema}) lacks the dataset '{f.name}': the file is incomplete")
    for f in cls.fields_by_role("attribute"):
        if f.name in h5group.attrs:
            raw = h5group.attrs[f.name]
            values[f.name] = _attr_str(raw) if f.metadata["type"] is str else f.metadata["type"](raw)
        elif f.default is dataclasses.MISSING:
            raise ArtifactError(f"{where} ({schema}) lacks the attribute '{f.name}': the file is incomplete")
    for f in cls.fields_by_role("group"):
        if f.name in h5group:
            values[f.name] = _read_group(h5group[f.name], f"{where}:{f.name}/")
        elif not f.metadata["optional"]:
            raise ArtifactError(f"{where} ({schema}) lacks the group '{f.name}/': the file is incomplete")
    try:
        prov = json.loads(_attr_str(h5group.attrs.get("provenance", "{}")) or "{}")
    except json.JSONDecodeError:
        prov = {}
    try:
        art = cls(provenance=prov, **values)
    except (TypeError, ValueError) as exc:
        raise ArtifactError(f"{where} ({schema}) is malformed: {exc}") from exc
    return art.validate()


def _attr_str(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode()
    return str(value)


def parse_schema(schema: str, where: str = "artifact") -> tuple[str, int]:
    try:
        prefix, major = schema.rsplit("/", 1)
        if not prefix.startswith("ssk."):
            raise ValueError
        return prefix[4:], int(major)
    except ValueError:
        raise ArtifactError(f"{where} has a malformed ssk_schema '{schema}'") from None


def to_bytes(art: Artifact) -> bytes:
    """Encode an artifact as the bytes of an HDF5 file."""
    import h5py

    buf = io.BytesIO()
    with h5py.File(buf, "w", track_order=True) as h5:
        _write_group(h5, art)
    return buf.getvalue()


def from_bytes(data: bytes, where: str = "input") -> Artifact:
    """Decode the bytes of an HDF5 artifact file."""
    import h5py

    if not data:
        raise ArtifactError(f"{where} is empty: expected an ssk HDF5 artifact")
    if not data.startswith(HDF5_SIGNATURE):
        raise ArtifactError(f"{where} is not an HDF5 file: expected an ssk artifact (.h5) written by an ssk stage")
    try:
        with h5py.File(io.BytesIO(data), "r") as h5:
            return _read_group(h5, where)
    except OSError as exc:
        raise ArtifactError(f"{where} is a damaged HDF5 file ({exc}); rerun the stage that wrote it") from exc


# ----------------------------------------------------------------------------------------
# files, stdin and stdout
def read_bytes(path: str | os.PathLike) -> bytes:
    """Bytes of a file, or of stdin for ``-``."""
    if str(path) == "-":
        if sys.stdin is None or sys.stdin.isatty():
            raise InputError("input '-' means stdin, but nothing is piped in: pipe an artifact or give a path")
        return sys.stdin.buffer.read()
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file; check the path")
    if p.is_dir():
        raise InputError(f"{p} is a directory; give a file")
    try:
        return p.read_bytes()
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from exc


def read_artifact(path: str | os.PathLike, kinds: type[Artifact] | tuple[type[Artifact], ...] | None = None,
                  data: bytes | None = None) -> Artifact:
    """Read an artifact file (``-`` = stdin) and check it is one of ``kinds``.

    A subclass counts as its parent (a ``uv`` is accepted where a ``surface`` is wanted).
    """
    where = "stdin" if str(path) == "-" else str(path)
    art = from_bytes(read_bytes(path) if data is None else data, where)
    if kinds is not None:
        kinds_t = kinds if isinstance(kinds, tuple) else (kinds,)
        if not isinstance(art, kinds_t):
            wanted = " or ".join(f"ssk.{k.kind}/{k.major}" for k in kinds_t)
            raise ArtifactError(f"{where} is {art.schema}, but this stage needs {wanted}")
    return art


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write bytes to ``path`` through a temporary file in the same folder and a rename."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise UsageError(f"cannot write {p}: the folder {parent} does not exist; create it first")
    if p.is_dir():
        raise UsageError(f"cannot write {p}: it is a directory; give a file name")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_output(data: bytes, output: str | os.PathLike | None, *, binary: bool = True) -> str:
    """Write ``data`` to ``output`` (a path, ``-`` or None = stdout when it is not a terminal).

    Returns a short name of where it went. Refuses to write binary data to a terminal.
    """
    if output is None or str(output) == "-":
        stream = sys.stdout
        if binary and stream.isatty():
            raise UsageError("refusing to write a binary artifact to the terminal: give -o FILE or pipe it")
        if output is None and stream.isatty():
            raise UsageError("no output given: use -o FILE")
        stream.buffer.write(data)
        stream.buffer.flush()
        return "stdout"
    write_atomic(output, data)
    return str(output)


def write_artifact(art: Artifact, output: str | os.PathLike | None) -> str:
    """Validate, encode and write an artifact atomically (``-``/None = stdout)."""
    return write_output(to_bytes(art), output)


def save(art: Artifact, path: str | os.PathLike) -> None:
    """Python API: write an artifact to a file."""
    write_atomic(path, to_bytes(art))


def load(path: str | os.PathLike, kinds=None) -> Artifact:
    """Python API: read an artifact file."""
    return read_artifact(path, kinds)
