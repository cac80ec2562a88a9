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


#: Python that prints the process's peak resident memory (VmHWM of its own address space: unlike
#: getrusage's ru_maxrss it does not inherit the forking pytest process's peak) as 'peak_kb N'
PEAK_RSS_CODE = ("def _peak_kb():\n"
                 "    for line in open('/proc/self/status'):\n"
                 "        if line.startswith('VmHWM:'):\n"
                 "            return int(line.split()[1])\n")
