"""Provenance (what made an artifact: command line, inputs' SHA-256, parameters, seed) and the
content digest every stored group carries (``ssk_digest``)."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .. import __version__
from .schema import STRING_DTYPE_TAG, Artifact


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
# the content digest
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


