"""Shared pieces of the hostile-input suite: an in-process ``ssk`` runner and small artifacts."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ssk_cli import artifacts as A
from tests.cli.test_sweep import Ssk
from tests.conftest import assert_one_line_error

GOLDEN = Path(__file__).resolve().parents[1] / "golden"


@pytest.fixture
def ssk(tmp_path) -> Ssk:
    """``ssk ARGS`` in-process, with ``{d}`` standing for a fresh temporary folder."""
    return Ssk(tmp_path)


@pytest.fixture
def fresh(tmp_path):
    """``fresh(name)``: a golden artifact rewritten by this ssk (so it carries a digest) in tmp."""

    def make(name: str) -> Path:
        out = tmp_path / name
        A.save(A.load(GOLDEN / name), out)
        return out

    return make


@pytest.fixture
def legacy(tmp_path):
    """``legacy(name)``: a copy of a golden artifact as stored (written before the digest)."""

    def make(name: str) -> Path:
        out = tmp_path / ("legacy_" + name)
        shutil.copy(GOLDEN / name, out)
        return out

    return make


def one_line(proc, *fragments) -> str:
    return assert_one_line_error(proc, *fragments)
