"""Shared fixtures: the repository root, ../shared data, and ways to run the CLI."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SSK_SHARED", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (third-party SVGs and meshes); tests using it skip when it is absent."""
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"third-party SVGs and meshes not found at {data} (../shared/data beside the checkout; "
                    "set SSK_SHARED to the folder holding data/ to run this test)")
    return data


@pytest.fixture(scope="session")
def assets() -> Path:
    return ROOT / "assets"


def run_ssk(*args: str, input: bytes | None = None, cwd: Path | None = None, check: bool = False,
            timeout: float = 600) -> subprocess.CompletedProcess:
    """Run ``python -m ssk_cli ARGS`` in a subprocess (real stdin/stdout pipes)."""
    proc = subprocess.run([sys.executable, "-m", "ssk_cli", *map(str, args)], input=input,
                          capture_output=True, cwd=cwd, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"ssk {' '.join(map(str, args))} failed ({proc.returncode}):\n"
                             f"{proc.stderr.decode(errors='replace')}")
    return proc


@pytest.fixture
def ssk():
    """Fixture form of :func:`run_ssk`."""
    return run_ssk


#: a live progress line of long work ('ssk: place: 11 s so far', 'ssk: place: stopped, in 18 s'):
#: printed while a stage runs, so also before the error line of a long stage that then fails
PROGRESS_LINE = re.compile(r"^ssk: (?!error: |warning: )[^:]+: (?:.* so far(?:, ETA .*)?|(?:done|stopped), .*in .*)$")


def without_progress(lines: list[str]) -> list[str]:
    """``lines`` less the progress lines."""
    return [ln for ln in lines if not PROGRESS_LINE.match(ln)]


def assert_one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> str:
    """Exit 2, exactly one stderr line starting 'ssk: error:' (after any progress lines of a
    long stage), holding each fragment."""
    err = proc.stderr.decode(errors="replace")
    lines = without_progress([ln for ln in err.splitlines() if ln.strip()])
    assert proc.returncode == 2, f"exit {proc.returncode}, stderr:\n{err}"
    assert len(lines) == 1 and lines[0].startswith("ssk: error: "), f"stderr was:\n{err}"
    assert "Traceback" not in err
    for frag in fragments:
        assert frag.lower() in lines[0].lower(), f"'{frag}' not in: {lines[0]}"
    return lines[0]
