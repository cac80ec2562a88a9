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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Iterable

import numpy as np

from . import __version__, files, tolerances
from .errors import ArtifactError, UsageError

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
STRING_DTYPE_TAG = "str"


# ----------------------------------------------------------------------------------------
# field declarations
@dataclass(frozen=True)
class Values:
    """What the numbers of one field may be, declared beside its shape and unit and checked
    by :meth:`Artifact.validate` for every element (columns ``cols`` only when given).

    ``ge``/``gt``/``le``/``lt``: bounds (numbers, or the name of a float attribute of the same
    artifact, e.g. ``le="lift_max"``); ``index``: the values are row numbers of a dimension,
    ``0 <= v < n`` — a dimension of this artifact ("L") or of a group ("poses:N",
    "plan:poses:N"); ``none``: one more value allowed besides (e.g. -1 = none); ``choices``: the
    only values allowed (integers or strings); ``nan``: NaN allowed ("not measured"),
    infinities never; ``cols``: a slice of the last axis the spec applies to.
    """

    ge: Any = None
    gt: Any = None
    le: Any = None
    lt: Any = None
    index: str | None = None
    none: int | None = None
    choices: tuple | None = None
    nan: bool = False
    cols: slice | None = None

    def text(self) -> str:
        """The spec in words, for docs/formats.md and error messages."""
        parts = []
        if self.choices is not None:
            parts.append("one of " + ", ".join(repr(c) if isinstance(c, str) else str(c) for c in self.choices))
        if self.index is not None:
            parts.append(f"row of {self.index}")
        for word, bound in (("≥", self.ge), (">", self.gt), ("≤", self.le), ("<", self.lt)):
            if bound is not None:
                parts.append(f"{word} {bound:g}" if isinstance(bound, (int, float)) else f"{word} {bound}")
        if self.none is not None:
            parts.append(f"or {self.none}")
        if self.nan:
            parts.append("NaN = not measured")
        return ", ".join(parts)


def dataset(shape: tuple, dtype: str, *, optional: bool = False, unit: str = "", doc: str = "",
            values: Values | tuple[Values, ...] | None = None):
    """Declare an array field. ``shape`` holds ints or dimension names; ``dtype`` is
    ``"f"`` (float64), ``"i"`` (int64), ``"b"`` (bool) or ``"str"`` (UTF-8 strings);
    ``values``: what its numbers may be (:class:`Values`, or several with ``cols``); floats are
    always finite unless a spec allows NaN, lengths (unit ``m``) within PLAUSIBLE_COORDINATE."""
    if isinstance(values, Values):
        values = (values,)
    meta = {"role": "dataset", "shape": shape, "dtype": dtype, "unit": unit, "doc": doc,
            "optional": optional, "values": tuple(values or ())}
    if optional:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


def attribute(kind: type, *, default: Any = dataclasses.MISSING, unit: str = "", doc: str = "",
              values: Values | None = None):
    """Declare a scalar root attribute (float, int, str or bool); ``values`` as for :func:`dataset`."""
    meta = {"role": "attribute", "type": kind, "unit": unit, "doc": doc,
            "values": (values,) if values is not None else ()}
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def group(doc: str = "", optional: bool = False):
    """Declare a nested artifact stored as an HDF5 group."""
    meta = {"role": "group", "doc": doc, "optional": optional}
    if optional:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


#: the bound every float of a unit gets without a spec of its own: |v| <= bound
_UNIT_BOUND = {"m": "PLAUSIBLE_COORDINATE", "m^2": "PLAUSIBLE_AREA", "s": "PLAUSIBLE_DURATION",
               "N": "PLAUSIBLE_FORCE", "m/s": "PLAUSIBLE_SPEED"}

#: shorthands of the common specs
_GE0 = Values(ge=0)
_GT0 = Values(gt=0)
_UNIT_INTERVAL = Values(ge=0, le=1)
_FLAG = Values(choices=(0, 1))
_RATIO = Values(ge=0, le=tolerances.PLAUSIBLE_RATIO)
_SIGMA_RATIO = Values(ge=1 - 1e-9, le=tolerances.PLAUSIBLE_RATIO)
_DURATION = Values(ge=0, le=tolerances.PLAUSIBLE_DURATION)
_LIFT = Values(ge=0, le=tolerances.PLAUSIBLE_LIFT)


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
        for f in self.fields_by_role("group"):
            sub = getattr(self, f.name)
            if sub is None:
                if not f.metadata["optional"]:
                    raise ArtifactError(f"{self.schema}: group '{f.name}/' is missing")
                continue
            sub.validate()
        for f in self.fields_by_role("dataset"):
            value = getattr(self, f.name)
            if value is not None:
                self._check_values(f"dataset '{f.name}'", value, f.metadata)
        for f in self.fields_by_role("attribute"):
            value = getattr(self, f.name)
            if value is not None and f.metadata["type"] in (float, int, str):
                self._check_values(f"attribute '{f.name}'", value, f.metadata)
        self.check()
        return self

    def check(self) -> None:
        """Kind-specific invariants; raise :class:`ArtifactError` when broken."""

    def dims(self) -> dict[str, int]:
        """Length of every symbolic dimension its present datasets declare ("K" -> 26)."""
        dims: dict[str, int] = {}
        for f in self.fields_by_role("dataset"):
            value = getattr(self, f.name)
            if value is None:
                continue
            shape = (len(value),) if f.metadata["dtype"] == STRING_DTYPE_TAG else value.shape
            for got, dim in zip(shape, f.metadata["shape"]):
                if isinstance(dim, str):
                    dims.setdefault(dim, int(got))
        return dims

    def _dimension(self, ref: str) -> int | None:
        """Length of dimension ``ref`` ("L", "poses:N", "plan:poses:N"); None when the group
        it lives in is absent (an optional group)."""
        art: Artifact | None = self
        *path, dim = ref.split(":")
        for name in path:
            art = getattr(art, name, None)
            if art is None:
                return None
        return art.dims().get(dim, 0)

    def _bound(self, bound: Any) -> float | None:
        return float(getattr(self, bound)) if isinstance(bound, str) else bound

    def _check_values(self, label: str, value: Any, meta: dict) -> None:
        """Every element of one field against its declared :class:`Values` (and finiteness and
        the plausible magnitude of its unit); ArtifactError naming the field and the rule."""
        dtype = meta.get("dtype") or {float: "f", int: "i", str: STRING_DTYPE_TAG}[meta["type"]]
        where = f"{self.schema}: {label}"
        if dtype == "b":
            return
        if dtype == STRING_DTYPE_TAG:
            _check_choices(where, [value] if isinstance(value, str) else list(value), meta["values"])
            return
        arr = np.asarray(value, dtype=np.float64 if dtype == "f" else np.int64)
        if not arr.size:
            return
        if dtype == "f":
            _check_finite(where, arr, meta)
        for spec in meta["values"]:
            part = arr[..., spec.cols] if spec.cols is not None else arr
            if part.size:
                self._check_spec(where, part, spec, dtype)

    def _check_spec(self, where: str, part: np.ndarray, spec: Values, dtype: str) -> None:
        """``part`` (the field, or its columns ``spec.cols``) against one :class:`Values`."""
        ok = np.ones(part.shape, bool) if dtype != "f" else ~np.isnan(part)
        if spec.choices is not None:
            ok &= np.isin(part, spec.choices)
        rule = spec.text()
        if spec.index is not None:
            n = self._dimension(spec.index)
            if n is None:  # the group it points into is absent
                return
            ok &= (part >= 0) & (part < n)
            rule = f"a row of {spec.index} (0..{n - 1})" + (f" or {spec.none}" if spec.none is not None else "")
        with np.errstate(invalid="ignore"):
            for bound, test in ((spec.ge, np.greater_equal), (spec.gt, np.greater), (spec.le, np.less_equal),
                                (spec.lt, np.less)):
                b = self._bound(bound)
                if b is not None:
                    ok &= test(part, b)
        if spec.none is not None:
            ok |= part == spec.none
        if dtype == "f":
            ok |= np.isnan(part)  # NaN was judged by _check_finite
        if np.all(ok):
            return
        bad = part[~ok].reshape(-1)[0]
        shown = f"{bad:g}" if dtype == "f" else str(int(bad))
        cols = ""
        if spec.cols is not None:
            last = (spec.cols.stop or 0) - 1
            cols = f" column {spec.cols.start}" + (f"..{last}" if last > spec.cols.start else "")
        raise ArtifactError(f"{where}{cols} holds {shown}, which is not {rule}; the file is damaged "
                            f"or crafted: rerun the stage that wrote it")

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


def _check_choices(where: str, texts: list[str], specs: tuple) -> None:
    """Strings of a field against the ``choices`` of its :class:`Values`."""
    for spec in specs:
        bad = [t for t in texts if t not in spec.choices] if spec.choices is not None else []
        if bad:
            raise ArtifactError(f"{where} holds {_quote(bad[0])}, not {spec.text()}; the file is damaged or "
                                f"crafted: rerun the stage that wrote it")


def _check_finite(where: str, arr: np.ndarray, meta: dict) -> None:
    """Floats are finite (NaN only where a spec allows it) and within their unit's plausible
    magnitude (:data:`_UNIT_BOUND`)."""
    finite = np.isfinite(arr)
    allowed_nan = np.zeros(arr.shape, bool)
    for spec in (s for s in meta["values"] if s.nan):
        if spec.cols is None:
            allowed_nan[...] = True
        else:
            allowed_nan[..., spec.cols] = True
    if not np.all(finite | (allowed_nan & np.isnan(arr))):
        raise ArtifactError(f"{where} holds NaN or infinite values")
    unit = meta.get("unit", "")
    if unit in _UNIT_BOUND and np.any(finite):
        limit = getattr(tolerances, _UNIT_BOUND[unit])
        if np.abs(arr[finite]).max() > limit:
            raise ArtifactError(f"{where} holds {'coordinates' if unit == 'm' else 'values'} beyond {limit:g} {unit}"
                                + ("; lengths are metres: rescale the input" if unit == "m" else
                                   "; the file is damaged or crafted: rerun the stage that wrote it"))


def _shape_text(shape: tuple) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ")"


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
                                    "built-in, or the --robot given)")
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
    table_mount: np.ndarray = dataset((2,), "f", optional=True, unit="m", doc="the arm's mount axis (x, y), base frame")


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

    def check(self):
        n = len(self.poses.position)
        j = len(self.base_pose)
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
#: root (and group) attribute holding :func:`content_digest` of what the group stores
DIGEST_ATTR = "ssk_digest"


def content_digest(art: Artifact, provenance_text: str, sub_digests: dict[str, str], stored=None) -> str:
    """SHA-256 over everything a group stores: schema, provenance text, each attribute and
    dataset (dtype, shape and bytes, in declaration order) and the digests of its groups.
    fletcher32 would cover chunked data only; this covers the whole content. ``stored``: the
    names of the attributes the file holds (a reader's; None = all, the writer's), so that a
    file written before an attribute was declared still matches its digest."""
    h = hashlib.sha256()

    def put(b: bytes) -> None:
        h.update(len(b).to_bytes(8, "little"))
        h.update(b)

    put(art.schema.encode())
    put(provenance_text.encode("utf-8", "surrogatepass"))
    for f in art.fields_by_role("attribute"):
        value = getattr(art, f.name)
        if value is None or (stored is not None and f.name not in stored):
            continue
        put(f.name.encode())
        if isinstance(value, bool) or isinstance(value, np.bool_):
            put(b"1" if value else b"0")
        elif isinstance(value, float):
            put(float(value).hex().encode())
        else:
            put(str(value).encode("utf-8", "surrogatepass"))
    for f in art.fields_by_role("dataset"):
        value = getattr(art, f.name)
        if value is None:
            continue
        put(f.name.encode())
        if f.metadata["dtype"] == STRING_DTYPE_TAG:
            put(len(value).to_bytes(8, "little"))
            for text in value:
                put(text.encode("utf-8", "surrogatepass"))
        else:
            put(value.dtype.str.encode() + repr(value.shape).encode())
            put(np.ascontiguousarray(value).tobytes())
    for name in sorted(sub_digests):
        put(name.encode())
        put(sub_digests[name].encode())
    return "sha256:" + h.hexdigest()


def _write_group(h5group, art: Artifact) -> str:
    """Write ``art`` into ``h5group``; return the digest stored with it."""
    import h5py

    art.validate()
    provenance_text = json.dumps(_jsonable(art.provenance), sort_keys=True)
    h5group.attrs["ssk_schema"] = art.schema
    h5group.attrs["ssk_version"] = __version__
    h5group.attrs["provenance"] = provenance_text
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
            if value.size > 4096:   # gzip level 1: within 1 % of level 4's size on float data, a quarter faster
                kwargs = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
            h5group.create_dataset(f.name, data=value, track_times=False, **kwargs)
    subs = {}
    for f in art.fields_by_role("group"):
        sub = getattr(art, f.name)
        if sub is not None:
            subs[f.name] = _write_group(h5group.create_group(f.name, track_order=True), sub)
    digest = content_digest(art, provenance_text, subs)
    h5group.attrs[DIGEST_ATTR] = digest
    return digest


def _quote(text: Any, limit: int = 40) -> str:
    """A value from a file, safe to show in a message: escaped and cut short."""
    text = repr(str(text))
    return text if len(text) <= limit else text[:limit] + "…'"


def _check_links(h5group, where: str) -> None:
    """Refuse any member that is not a plain object of this file (external or soft links)."""
    import h5py

    for name in h5group:
        link = h5group.get(name, getlink=True)
        if isinstance(link, h5py.ExternalLink):
            raise ArtifactError(f"{where} holds an external link '{_quote(name)[1:-1]}' to another file; ssk "
                                f"artifacts are self-contained and this file was not written by ssk")
        if not isinstance(link, h5py.HardLink):
            raise ArtifactError(f"{where} holds a soft link '{_quote(name)[1:-1]}'; ssk artifacts hold no links "
                                f"and this file was not written by ssk")


class _Budget:
    """Numbers declared so far by one file, against :data:`tolerances.ARTIFACT_MAX_VALUES`."""

    def __init__(self):
        self.values = 0

    def take(self, n: int, where: str) -> None:
        self.values += int(n)
        if self.values > tolerances.ARTIFACT_MAX_VALUES:
            raise ArtifactError(f"{where} declares more than {tolerances.ARTIFACT_MAX_VALUES:,} numbers, more than "
                                f"ssk reads from one artifact; it is damaged or not a drawing-sized artifact")


def _read_dataset(h5group, f: dataclasses.Field, where: str, budget: _Budget) -> Any:
    """The stored array of field ``f``, after checking what it declares (kind, rank, size,
    storage) without reading it."""
    import h5py

    ds = h5group[f.name]
    label = f"{where}: '{f.name}'"
    if not isinstance(ds, h5py.Dataset):
        raise ArtifactError(f"{label} is a group where a dataset belongs; the file is damaged or not from ssk")
    if ds.is_virtual or ds.external:
        raise ArtifactError(f"{label} keeps its data in another file (external or virtual storage); ssk "
                            f"artifacts are self-contained: refusing to read it")
    is_text = f.metadata["dtype"] == STRING_DTYPE_TAG
    if is_text != (h5py.check_string_dtype(ds.dtype) is not None) or (not is_text and ds.dtype.kind not in "biuf"):
        raise ArtifactError(f"{label} has the wrong type ({ds.dtype.kind!r}); expected "
                            f"{'strings' if is_text else 'numbers'}")
    want = f.metadata["shape"]
    if len(ds.shape) != len(want) or any(isinstance(d, int) and g != d for g, d in zip(ds.shape, want)):
        raise ArtifactError(f"{label} has shape {tuple(ds.shape)}, expected {_shape_text(want)}")
    budget.take(ds.size, where)
    if ds.chunks is not None and int(np.prod(ds.chunks)) * ds.dtype.itemsize > tolerances.ARTIFACT_MAX_CHUNK_BYTES:
        raise ArtifactError(f"{label} is stored in chunks of {np.prod(ds.chunks) * ds.dtype.itemsize / 1e6:,.0f} MB, "
                            f"each decompressed whole to read it; ssk writes chunks under 1 MB: the file is crafted")
    nbytes = ds.size * ds.dtype.itemsize
    stored = ds.id.get_storage_size()
    if nbytes and (stored * tolerances.ARTIFACT_MAX_COMPRESSION < nbytes or (ds.chunks is None and stored < nbytes)):
        raise ArtifactError(f"{label} declares {ds.size:,} values but stores only {stored:,} bytes; the file "
                            f"is truncated or crafted: rerun the stage that wrote it")
    if is_text:
        return [v.decode() if isinstance(v, bytes) else str(v) for v in ds[()]]
    return ds[()]


def _read_attribute(h5group, name: str, kind: type, where: str) -> Any:
    if h5group.attrs.get_id(name).shape not in ((), (1,)):
        raise ArtifactError(f"{where}: attribute '{name}' must be a single value")
    raw = h5group.attrs[name]
    if isinstance(raw, np.ndarray):
        raw = raw.reshape(-1)[0]
    try:
        if kind is str:
            return _attr_str(raw)
        if kind is bool:
            return bool(raw)
        value = kind(raw)
    except (TypeError, ValueError, OverflowError, UnicodeDecodeError):
        raise ArtifactError(f"{where}: attribute '{name}' is not a {kind.__name__}") from None
    if kind is float and isinstance(raw, (str, bytes)):
        raise ArtifactError(f"{where}: attribute '{name}' is not a float")
    return value


def _read_group(h5group, where: str, budget: _Budget) -> tuple[Artifact, str]:
    """The artifact stored in ``h5group`` (validated, digest checked) and its digest."""
    import h5py

    _check_links(h5group, where)
    schema = _attr_str(h5group.attrs.get("ssk_schema"))
    if not schema:
        raise ArtifactError(f"{where} has no 'ssk_schema' attribute: it was not written by ssk")
    kind, major = parse_schema(schema, where)
    cls = READERS.get((kind, major))
    if cls is None:
        known = sorted(f"ssk.{k}/{m}" for k, m in READERS if k == kind)
        if not known:
            raise ArtifactError(f"{where} is of unknown kind {_quote(schema)}")
        raise ArtifactError(
            f"{where} is {schema}, which this ssk {__version__} cannot read (it reads {', '.join(known)}); "
            f"convert it with the ssk version that wrote it, or rerun the stage that made it")
    values: dict[str, Any] = {}
    for f in cls.fields_by_role("dataset"):
        if f.name in h5group:
            values[f.name] = _read_dataset(h5group, f, f"{where} ({schema})", budget)
        elif not f.metadata["optional"]:
            raise ArtifactError(f"{where} ({schema}) lacks the dataset '{f.name}': the file is incomplete")
    for f in cls.fields_by_role("attribute"):
        if f.name in h5group.attrs:
            values[f.name] = _read_attribute(h5group, f.name, f.metadata["type"], f"{where} ({schema})")
        elif f.default is dataclasses.MISSING:
            raise ArtifactError(f"{where} ({schema}) lacks the attribute '{f.name}': the file is incomplete")
    subs = {}
    for f in cls.fields_by_role("group"):
        if f.name in h5group:
            if not isinstance(h5group[f.name], h5py.Group):
                raise ArtifactError(f"{where} ({schema}): '{f.name}' is a dataset where a group belongs")
            values[f.name], subs[f.name] = _read_group(h5group[f.name], f"{where}:{f.name}/", budget)
        elif not f.metadata["optional"]:
            raise ArtifactError(f"{where} ({schema}) lacks the group '{f.name}/': the file is incomplete")
    provenance_text = _attr_str(h5group.attrs.get("provenance", "{}")) or "{}"
    try:
        prov = json.loads(provenance_text)
    except (json.JSONDecodeError, RecursionError):
        prov = {}
    try:
        art = cls(provenance=prov if isinstance(prov, dict) else {}, **values)
    except (TypeError, ValueError) as exc:
        raise ArtifactError(f"{where} ({schema}) is malformed: {type(exc).__name__}") from None
    digest = content_digest(art, provenance_text, subs, set(h5group.attrs.keys()))
    stored = h5group.attrs.get(DIGEST_ATTR)
    if stored is not None and _attr_str(stored) != digest:  # files from before the digest have none
        raise ArtifactError(f"{where} ({schema}) is corrupted: its content does not match the digest stored "
                            f"when it was written; rerun the stage that wrote it")
    return art.validate(), digest


def _attr_str(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size else ""
    if isinstance(value, bytes):
        return value.decode()
    return str(value)


def parse_schema(schema: str, where: str = "artifact") -> tuple[str, int]:
    try:
        prefix, major = schema.rsplit("/", 1)
        if not prefix.startswith("ssk.") or not major.isdigit() or len(major) > 6:
            raise ValueError
        return prefix[4:], int(major)
    except ValueError:
        raise ArtifactError(f"{where} has a malformed ssk_schema {_quote(schema)}") from None


def to_bytes(art: Artifact) -> bytes:
    """Encode an artifact as the bytes of an HDF5 file."""
    import h5py

    buf = io.BytesIO()
    with h5py.File(buf, "w", track_order=True) as h5:
        _write_group(h5, art)
    return buf.getvalue()


def from_bytes(data: bytes, where: str = "input") -> Artifact:
    """Decode the bytes of an HDF5 artifact file. Whatever the bytes, this returns a valid
    artifact or raises :class:`ArtifactError` (no data from the file is echoed)."""
    import h5py

    if not data:
        raise ArtifactError(f"{where} is empty: expected an ssk HDF5 artifact")
    if not data.startswith(HDF5_SIGNATURE):
        raise ArtifactError(f"{where} is not an HDF5 file: expected an ssk artifact (.h5) written by an ssk stage")
    try:
        with h5py.File(io.BytesIO(data), "r") as h5:
            return _read_group(h5, where, _Budget())[0]
    except OSError as exc:
        raise ArtifactError(f"{where} is a damaged HDF5 file ({_quote(exc, 120)[1:-1]}); rerun the stage "
                            f"that wrote it") from None
    except (KeyError, ValueError, TypeError, RuntimeError, UnicodeDecodeError, IndexError, OverflowError,
            RecursionError) as exc:
        raise ArtifactError(f"{where} is a damaged HDF5 file ({type(exc).__name__} while reading it); rerun "
                            f"the stage that wrote it") from None


# ----------------------------------------------------------------------------------------
# files, stdin and stdout (the safe file plumbing lives in ssk_cli.files)
def read_bytes(path: str | os.PathLike) -> bytes:
    """Bytes of a file, or of stdin for ``-``."""
    return files.read_bytes(path)


def read_artifact(path: str | os.PathLike, kinds: type[Artifact] | tuple[type[Artifact], ...] | None = None,
                  data: bytes | None = None) -> Artifact:
    """Read an artifact file (``-`` = stdin) and check it is one of ``kinds``.

    A subclass counts as its parent (a ``uv`` is accepted where a ``surface`` is wanted).
    """
    where = "stdin" if str(path) == "-" else files.shown(path)
    art = from_bytes(read_bytes(path) if data is None else data, where)
    if kinds is not None:
        kinds_t = kinds if isinstance(kinds, tuple) else (kinds,)
        if not isinstance(art, kinds_t):
            wanted = " or ".join(f"ssk.{k.kind}/{k.major}" for k in kinds_t)
            raise ArtifactError(f"{where} is {art.schema}, but this stage needs {wanted}")
    return art


def write_atomic(path: str | os.PathLike, data: bytes, protect: Iterable[tuple[int, int]] = ()) -> None:
    """Write bytes to what ``path`` names: a regular file atomically (temporary file and
    rename), a FIFO or device streamed; never onto a ``protect``ed input (see ssk_cli.files)."""
    files.write_file(path, data, protect)


def write_output(data: bytes, output: str | os.PathLike | None, *, binary: bool = True,
                 protect: Iterable[tuple[int, int]] = ()) -> str:
    """Write ``data`` to ``output`` (a path, ``-`` or None = stdout when it is not a terminal).

    Returns a short name of where it went. Refuses to write binary data to a terminal.
    """
    if output is None or str(output) == "-":
        stream = sys.stdout
        if stream is not None and binary and stream.isatty():
            raise UsageError("refusing to write a binary artifact to the terminal: give -o FILE or pipe it")
        if stream is not None and output is None and stream.isatty():
            raise UsageError("no output given: use -o FILE")
        files.write_stdout(data)     # every byte, or one error (full, read-only, closed, /dev/full)
        return "stdout"
    write_atomic(output, data, protect)
    return str(output)


def write_artifact(art: Artifact, output: str | os.PathLike | None,
                   protect: Iterable[tuple[int, int]] = ()) -> str:
    """Validate, encode and write an artifact atomically (``-``/None = stdout)."""
    return write_output(to_bytes(art), output, protect=protect)


def save(art: Artifact, path: str | os.PathLike) -> None:
    """Python API: write an artifact to a file."""
    write_atomic(path, to_bytes(art))


def load(path: str | os.PathLike, kinds=None) -> Artifact:
    """Python API: read an artifact file."""
    return read_artifact(path, kinds)
