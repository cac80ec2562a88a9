"""The HDF5 encoding of artifacts: the writer (:func:`to_bytes`) and the budgeted reader
(:func:`from_bytes`: links refused, sizes checked against what the file stores and
``tolerances.ARTIFACT_MAX_VALUES`` before anything is read, the digest compared, the kind's
reader chosen by :func:`parse_schema`)."""

from __future__ import annotations

import dataclasses
import io
import json
from typing import Any

import numpy as np

from .. import __version__, tolerances
from ..errors import ArtifactError
from .kinds import READERS
from .provenance import DIGEST_ATTR, _jsonable, content_digest
from .schema import STRING_DTYPE_TAG, Artifact, _quote, _shape_text

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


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

