"""The raster kernels' numba cache: kept on disk where it can be written, silently skipped where
it cannot (a read-only install, no writable home), never a failure. Real numba, real files,
each case in its own process (numba decides where to cache when a module is imported)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import ssk_cli

KERNEL = textwrap.dedent("""
    from ssk_cli.drawing.raster._jit import njit_cached

    @njit_cached
    def twice(x):
        return 2.0 * x
    """)
PROBE = ("import sys; sys.path.insert(0, sys.argv[1]); import kernel; "
         "print(kernel.twice(21.0), type(kernel.twice._cache).__name__, kernel.twice.stats.cache_hits)")


def _run(folder: Path, home: Path) -> list[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / "cache"),
               PYTHONPATH=str(Path(ssk_cli.__file__).parents[1]))
    proc = subprocess.run([sys.executable, "-c", PROBE, str(folder)], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr          # silently: no warning either
    return proc.stdout.split()


def test_the_cache_is_written_once_and_read_by_later_runs(tmp_path):
    (tmp_path / "kernel.py").write_text(KERNEL)
    first = _run(tmp_path, tmp_path / "home")
    assert first[0] == "42.0" and first[1] == "FunctionCache"
    assert list((tmp_path / "__pycache__").glob("kernel.twice-*.nbi"))     # beside the module
    second = _run(tmp_path, tmp_path / "home")
    assert second[0] == "42.0" and second[2] != "{}"                        # loaded, not compiled


def test_no_writable_cache_anywhere_compiles_without_one(tmp_path):
    """__pycache__ is a file (not a directory: unwritable even for root) and the home and
    cache directories lie under a file: numba finds no cache location; the kernel still runs."""
    (tmp_path / "kernel.py").write_text(KERNEL)
    (tmp_path / "__pycache__").write_text("not a directory")
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = _run(tmp_path, blocker / "home")
    assert out[0] == "42.0" and out[1] == "NullCache"
