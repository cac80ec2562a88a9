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


def _cases():
    """(id, kind, path of groups, field name, value, cols) for every declared field present."""
    cases = []
    for kind, name in FILES.items():
        root = A.load(GOLDEN / name)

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


_LOADED: dict[str, A.Artifact] = {}


def _crafted(kind, path, name, value, cols, monkeypatch) -> bytes:
    """The golden artifact with ``value`` put into field ``name`` (first row, columns ``cols``)
    of the group at ``path``, written with a valid digest (validation off while writing)."""
    if kind not in _LOADED:
        _LOADED[kind] = A.load(GOLDEN / FILES[kind])
    art = copy.deepcopy(_LOADED[kind])
    target = art
    for p in path:
        target = getattr(target, p)
    f = next(f for f in dataclasses.fields(target) if f.name == name)
    if f.metadata["role"] == "attribute":
        setattr(target, name, value)
    else:
        arr = np.array(getattr(target, name), dtype=float if isinstance(value, float) else None)
        if isinstance(value, float) and f.metadata["dtype"] == "i":
            value = int(value) if np.isfinite(value) else 2 ** 62
        flat = arr.reshape(len(arr), -1) if arr.ndim > 1 else arr.reshape(-1, 1)
        flat[0, cols if cols is not None else slice(None)] = value
        setattr(target, name, flat.reshape(arr.shape).astype(arr.dtype if f.metadata["dtype"] != "f" else float))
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
    with pytest.raises(ArtifactError):
        A.from_bytes(data, "crafted.h5")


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
    assert "internal error" not in line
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
