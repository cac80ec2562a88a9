"""Property: an artifact with bytes flipped at random is either refused (ArtifactError, exit 2)
or reads back with exactly the arrays and attributes it was written with; never a wrong
result that passes (issue 15, item 5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssk_cli import artifacts as A
from ssk_cli.errors import ArtifactError

from .conftest import GOLDEN

ORIGINALS = {name: A.to_bytes(A.load(GOLDEN / name)) for name in ("strokes.h5", "points.h5", "reach.h5", "poses.h5")}
#: each original as the reader reads it: read once, not again for each of the 150 examples (it
#: was half the file's CPU); the comparison only reads it
READ: dict[str, A.Artifact] = {}


def _original(name: str) -> A.Artifact:
    if name not in READ:
        READ[name] = A.from_bytes(ORIGINALS[name])
    return READ[name]


def _same(a: A.Artifact, b: A.Artifact) -> bool:
    if type(a) is not type(b):
        return False
    for f in a.fields_by_role("dataset"):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if (x is None) != (y is None):
            return False
        if x is not None and (list(x) != list(y) if isinstance(x, list) else not np.array_equal(x, y)):
            return False
    for f in a.fields_by_role("attribute"):
        if getattr(a, f.name) != getattr(b, f.name):
            return False
    for f in a.fields_by_role("group"):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if (x is None) != (y is None) or (x is not None and not _same(x, y)):
            return False
    return a.provenance == b.provenance


flips = st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=200)


@pytest.mark.parametrize("name", sorted(ORIGINALS))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=flips)
def test_flipped_bytes_are_refused_or_harmless(name, changes):
    data = bytearray(ORIGINALS[name])
    for where, xor in changes:
        data[int(where * len(data))] ^= xor
    original = _original(name)
    try:
        back = A.from_bytes(bytes(data), where=name)
    except ArtifactError:
        return
    assert _same(original, back), f"{name}: {len(changes)} flipped bytes read back as a different artifact"


@pytest.mark.parametrize("name", sorted(ORIGINALS))
@settings(max_examples=40, deadline=None)
@given(cut=st.floats(0, 1, exclude_max=True))
def test_truncated_files_are_refused(name, cut):
    data = ORIGINALS[name]
    with pytest.raises(ArtifactError):
        A.from_bytes(data[: int(cut * len(data))], where=name)
