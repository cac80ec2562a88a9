"""The artifacts' schema language: how a kind declares its fields, and the checks every kind shares.

A field is declared with :func:`dataset` (an array with a symbolic shape and a dtype class),
:func:`attribute` (a scalar root attribute) or :func:`group` (a nested artifact), each with a
unit, a doc and its :class:`Values` (bounds, the dimension an index points into, choices, NaN
allowed). :class:`Artifact` is the base of every kind (:mod:`ssk_cli.artifacts.kinds`): its
``validate()`` checks shapes, dtypes, finiteness and values generically, then the kind's own
invariants.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import tolerances
from ..errors import ArtifactError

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


def _quote(text: Any, limit: int = 40) -> str:
    """A value from a file, safe to show in a message: escaped and cut short."""
    text = repr(str(text))
    return text if len(text) <= limit else text[:limit] + "…'"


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


