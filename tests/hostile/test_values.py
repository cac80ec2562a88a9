"""Crafted artifacts with a non-finite or out-of-range value in each declared attribute and
index (issue 27, class 1). The cases are generated from the declarations in ssk_cli/artifacts/kinds.py
(each field's Values spec), not listed by hand: every kind's golden artifact, every numeric
field it holds (nested groups too), each bound and index broken once, written with a valid
digest, must be refused by the reader and by every command reading that kind with one line."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import ArtifactError

from .conftest import GOLDEN, one_line

#: golden artifact of each kind
FILES = {"strokes": "strokes.h5", "points": "points.h5", "surface": "surface.h5", "uv": "uv.h5",
         "poses": "poses.h5", "reach": "reach.h5", "plan": "plan.h5", "run": "run.h5"}

#: every command that reads a kind, {f} = the crafted file
READERS = {
    "strokes": [["sample", "{f}", "-o", "{d}/o.h5"], ["render", "{f}", "-o", "{d}/o.png"], ["info", "{f}"]],
    "points": [["place", "{f}", str(GOLDEN / "uv.h5"), "-o", "{d}/o.h5"], ["render", "{f}", "-o", "{d}/o.png"]],
    "surface": [["unwrap", "{f}", "-o", "{d}/o.h5"], ["render", "{f}", "-o", "{d}/o.png"],
                ["simulate", str(GOLDEN / "plan.h5"), "--true-surface", "{f}", "-o", "{d}/o.h5"]],
    "uv": [["place", str(GOLDEN / "points.h5"), "{f}", "-o", "{d}/o.h5"], ["render", "{f}", "-o", "{d}/o.png"],
           ["view", "{f}", "-o", "{d}/o.html"]],
    "poses": [["cover", "{f}", "--reach", str(GOLDEN / "reach.h5"), "--no-ik", "-o", "{d}/o.h5"],
              ["render", "{f}", "-o", "{d}/o.png"], ["view", "{f}", "-o", "{d}/o.html"],
              ["export", "{f}", "-o", "{d}/o.csv"]],
    "reach": [["cover", str(GOLDEN / "poses.h5"), "--reach", "{f}", "--no-ik", "-o", "{d}/o.h5"],
              ["render", "{f}", "-o", "{d}/o.png"]],
    "plan": [["simulate", "{f}", "-o", "{d}/o.h5"], ["export", "{f}", "-o", "{d}/o"],
             ["render", "{f}", "-o", "{d}/o.png"], ["view", "{f}", "-o", "{d}/o.html"]],
    "run": [["export", "{f}", "-o", "{d}/o.csv"], ["render", "{f}", "-o", "{d}/o.png"],
            ["view", "{f}", "-o", "{d}/o.html"]],
}


def _bad_values(art: A.Artifact, meta: dict, current) -> list[tuple[str, object]]:
    """(label, value) of each value the declaration forbids: NaN/inf, beyond each bound, an
    index one past its dimension or below 0, a value outside the choices."""
    dtype = meta.get("dtype") or {float: "f", int: "i", str: "str"}[meta["type"]]
    out = []
    if dtype == "f":
        nan_ok = any(s.nan for s in meta["values"])
        out.append(("inf", np.inf) if nan_ok else ("nan", np.nan))
        out.append(("-inf", -np.inf))
    for spec in meta["values"]:
        mine = []
        if spec.choices is not None:
            mine.append(("choice", "bogus" if dtype == "str" else max(spec.choices) + 7))
        if spec.index is not None:
            n = art._dimension(spec.index)
            if n is not None:
                mine.append((f"index {spec.index}={n}", n))
                mine.append(("index -2", -2 if spec.none == -1 else -1))
        for word, bound, delta in (("ge", spec.ge, -1), ("gt", spec.gt, 0), ("le", spec.le, 1), ("lt", spec.lt, 0)):
            b = art._bound(bound)
            if b is not None:
                value = b + delta * max(1.0, abs(b))
                if spec.none is not None and value == spec.none:
                    value -= 1
                mine.append((f"{word} {bound}", int(value) if dtype == "i" else value))
        if spec.cols is not None:
            mine = [(f"{label} col {spec.cols.start}", (v, spec.cols)) for label, v in mine]
        out += mine
    if dtype == "f" and meta.get("unit") in A._UNIT_BOUND:
        out.append(("unit bound", 10 * getattr(A.tolerances, A._UNIT_BOUND[meta["unit"]])))
    return out


#: the golden artifact of each kind, as read
_LOADED: dict[str, A.Artifact] = {}


def _cases():
    """(id, kind, path of groups, field name, value, cols) for every declared field present."""
    cases = []
    for kind, name in FILES.items():
        root = _LOADED[kind] = A.load(GOLDEN / name)

        def walk(art, path):
            for f in dataclasses.fields(art):
                role = f.metadata.get("role")
                value = getattr(art, f.name)
                if value is None:
                    continue
                if role == "group":
                    walk(value, path + (f.name,))
                elif role in ("dataset", "attribute"):
                    if role == "dataset" and (f.metadata["dtype"] in ("b", "str") or not np.asarray(value).size):
                        continue
                    if role == "attribute" and f.metadata["type"] is bool:
                        continue
                    if role == "attribute" and f.metadata["type"] is str and not f.metadata["values"]:
                        continue
                    for label, bad in _bad_values(art, f.metadata, value):
                        v, cols = bad if isinstance(bad, tuple) else (bad, None)
                        where = "/".join(path + (f.name,))
                        cases.append((f"{kind}:{where}:{label}", kind, path, f.name, v, cols))  # noqa: B023 - walk runs inside this iteration
        walk(root, ())
    return cases


CASES = _cases()


#: the golden artifact of each kind as this ssk writes it (validated, with its digests), once
_WRITTEN: dict[str, bytes] = {}


def _put(target, name, value, cols) -> dataclasses.Field:
    """Put ``value`` into field ``name`` of ``target`` (an attribute, or the first row, columns
    ``cols``, of a new copy of the dataset); return the field."""
    f = next(f for f in dataclasses.fields(target) if f.name == name)
    if f.metadata["role"] == "attribute":
        # a bound of a float attribute may be an int (cone_deg lt 90): stored as the float the
        # artifact's constructor makes of it, else the digest (of "90", read back as 90.0) refused it
        setattr(target, name, float(value) if f.metadata["type"] is float and type(value) is int else value)
    else:
        arr = np.array(getattr(target, name), dtype=float if isinstance(value, float) else None)
        if isinstance(value, float) and f.metadata["dtype"] == "i":
            value = int(value) if np.isfinite(value) else 2 ** 62
        flat = arr.reshape(len(arr), -1) if arr.ndim > 1 else arr.reshape(-1, 1)
        flat[0, cols if cols is not None else slice(None)] = value
        setattr(target, name, flat.reshape(arr.shape).astype(arr.dtype if f.metadata["dtype"] != "f" else float))
    return f


def _crafted(kind, path, name, value, cols, monkeypatch=None) -> bytes:
    """The golden artifact with ``value`` put into field ``name`` (first row, columns ``cols``)
    of the group at ``path``, with a valid digest in every group.

    The bytes are those the writer (:func:`A.to_bytes`, validation off) gives for the changed
    artifact, up to the order of the members in the HDF5 group: the golden file as written by this
    ssk is edited in memory with h5py (the one attribute set, or the one dataset written again
    the way the writer writes it) and the content digest of the changed group and of each group
    above it recomputed with :func:`A.content_digest`, as the writer computes it. Writing the whole
    file for each of ~1,400 cases took as long as reading it back (the assertion)."""
    import io

    import h5py

    if kind not in _WRITTEN:
        _WRITTEN[kind] = A.to_bytes(_LOADED[kind])
    chain = [_LOADED[kind]]
    for p in path:
        chain.append(getattr(chain[-1], p))
    target = copy.copy(chain[-1])          # the changed group; its arrays are not written to
    f = _put(target, name, value, cols)
    buf = io.BytesIO(_WRITTEN[kind])
    with h5py.File(buf, "r+") as h5:
        groups = [h5]
        for p in path:
            groups.append(groups[-1][p])
        g = groups[-1]
        new = getattr(target, name)
        if f.metadata["role"] == "attribute":
            g.attrs[name] = new
        else:                              # as hdf5._write_group writes a numeric dataset
            del g[name]
            kwargs = {"compression": "gzip", "compression_opts": 1, "shuffle": True} if new.size > 4096 else {}
            g.create_dataset(name, data=new, track_times=False, **kwargs)
        arts = chain[:-1] + [target]
        for level in range(len(groups) - 1, -1, -1):
            here = groups[level]
            subs = {s.name: str(here[s.name].attrs[A.DIGEST_ATTR]) for s in arts[level].fields_by_role("group")
                    if getattr(arts[level], s.name) is not None}
            prov = here.attrs["provenance"]
            prov = prov.decode() if isinstance(prov, bytes) else str(prov)
            here.attrs[A.DIGEST_ATTR] = A.content_digest(arts[level], prov, subs)
    return buf.getvalue()


def _crafted_by_writer(kind, path, name, value, cols, monkeypatch) -> bytes:
    """The same artifact written whole by :func:`A.to_bytes` (validation off): the slow way,
    kept as the truth :func:`_crafted` is checked against."""
    art = copy.deepcopy(_LOADED[kind])
    target = art
    for p in path:
        target = getattr(target, p)
    _put(target, name, value, cols)
    monkeypatch.setattr(A.Artifact, "validate", lambda self: self)
    data = A.to_bytes(art)
    monkeypatch.undo()
    return data


def test_the_declarations_give_many_cases():
    kinds = {c[1] for c in CASES}
    assert kinds == set(FILES), kinds
    assert len(CASES) > 200, len(CASES)


# one case per declared field in the quick suite; every case (each bound and index of each
# field) and every command on every field under -m slow (~1,400 + ~700 runs, a few minutes)
_PER_FIELD = {}
for _c in CASES:
    _PER_FIELD.setdefault((_c[1], _c[2], _c[3]), _c)
QUICK = list(_PER_FIELD.values())
REST = [c for c in CASES if c not in QUICK]


def _refused(case, monkeypatch):
    _, kind, path, name, value, cols = case
    data = _crafted(kind, path, name, value, cols, monkeypatch)
    with pytest.raises(ArtifactError) as err:
        A.from_bytes(data, "crafted.h5")
    assert "digest" not in str(err.value)     # refused for the value, not for a wrong digest


def _h5_content(data: bytes) -> dict:
    """Everything an HDF5 file stores, by path: each group's attributes, each dataset's dtype,
    shape, filters and values (the order of the members left out)."""
    import io

    import h5py

    out = {}
    with h5py.File(io.BytesIO(data), "r") as h5:
        def visit(where, obj):
            attrs = {k: repr(np.asarray(obj.attrs[k]).tolist()) for k in obj.attrs}   # NaN == NaN
            out[where] = ("group", attrs) if isinstance(obj, h5py.Group) else (
                "dataset", attrs, obj.dtype.str, obj.shape, obj.compression, obj.shuffle,
                repr(obj[()].tolist()) if obj.dtype.kind == "O" else np.asarray(obj[()]).tobytes())
        visit("/", h5)
        h5.visititems(visit)
    return out


#: one case of each kind for each way a field is stored (root or nested, attribute or dataset)
_SHAPES = {}
for _c in CASES:
    _group = _LOADED[_c[1]]
    for _p in _c[2]:
        _group = getattr(_group, _p)
    _role = next(f.metadata["role"] for f in dataclasses.fields(_group) if f.name == _c[3])
    _SHAPES.setdefault((_c[1], bool(_c[2]), _role), _c)


@pytest.mark.parametrize("case", list(_SHAPES.values()), ids=[c[0] for c in _SHAPES.values()])
def test_the_edited_file_is_the_one_the_writer_writes(case, monkeypatch):
    """:func:`_crafted` edits the written golden file in place; the writer, given the changed
    artifact, writes the same attributes, datasets and digests (the refusal then comes from the
    value, as the reader of a file the writer wrote sees it)."""
    _, kind, path, name, value, cols = case
    fast = _crafted(kind, path, name, value, cols)
    assert _h5_content(fast) == _h5_content(_crafted_by_writer(kind, path, name, value, cols, monkeypatch))


@pytest.mark.parametrize("case", QUICK, ids=[c[0] for c in QUICK])
def test_reader_refuses_an_out_of_range_value_in_every_field(case, monkeypatch):
    _refused(case, monkeypatch)


@pytest.mark.slow  # ~1,200 crafted files, about two minutes
@pytest.mark.parametrize("case", REST, ids=[c[0] for c in REST])
def test_reader_refuses_every_bound_and_index_of_every_field(case, monkeypatch):
    _refused(case, monkeypatch)


def _run(case, argv, ssk, monkeypatch, tmp_path):
    _, kind, path, name, value, cols = case
    crafted = tmp_path / "crafted.h5"
    crafted.write_bytes(_crafted(kind, path, name, value, cols, monkeypatch))
    proc = ssk(*[a.replace("{f}", str(crafted)) for a in argv])
    line = one_line(proc)
    assert "internal error" not in line and "digest" not in line   # refused for the value
    assert not any(p.name.startswith("o.") or p.name == "o" for p in Path(ssk.root).iterdir())




#: quick suite: every (kind, reading command) pair once, each on another field of the kind
PAIRS = []
for _kind, _argvs in READERS.items():
    _fields = [c for c in QUICK if c[1] == _kind]
    PAIRS += [(_fields[(7 * i) % len(_fields)], argv) for i, argv in enumerate(_argvs)]

#: every command reading the kind on every field, less the quick suite's PAIRS (run there). It
#: holds every (field, command) pair the earlier 'each field once, commands in turn' test ran
#: (273 runs, each the same case and the same assertions again), so that test is gone
ALL_CLI = [(c, argv) for c in QUICK for argv in READERS[c[1]] if (c, argv) not in PAIRS]


@pytest.mark.parametrize("case, argv", PAIRS, ids=[f"{c[0]}:{a[0]}" for c, a in PAIRS])
def test_each_reading_command_refuses_in_one_line(case, argv, ssk, monkeypatch, tmp_path):
    _run(case, argv, ssk, monkeypatch, tmp_path)


@pytest.mark.slow  # every command reading the kind on every field: ~880 runs, ~90 s of CPU
@pytest.mark.parametrize("case, argv", ALL_CLI, ids=[f"{c[0]}:{a[0]}" for c, a in ALL_CLI])
def test_every_reading_command_refuses_every_field(case, argv, ssk, monkeypatch, tmp_path):
    _run(case, argv, ssk, monkeypatch, tmp_path)
