"""Long stages report progress on stderr also when it is not a terminal; --quiet silences it."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from tests.golden.pipeline import GOLDEN


def _run(args, tmp_path, interval="0.5"):
    env = {**os.environ, "SSK_PROGRESS_INTERVAL": interval, "SSK_CACHE": str(tmp_path / "cache")}
    return subprocess.run([sys.executable, "-m", "ssk_cli", *map(str, args)], capture_output=True, env=env,
                          timeout=600)


def test_simulate_prints_plain_progress_lines_with_eta_when_piped(tmp_path):
    proc = _run(["simulate", GOLDEN / "plan.h5", "--speed", "0.08", "--workers", "1", "-o", tmp_path / "run.h5"], tmp_path)
    assert proc.returncode == 0, proc.stderr.decode()
    lines = proc.stderr.decode().splitlines()
    progress = [ln for ln in lines if ln.startswith("ssk: simulate: ")]
    assert "\r" not in proc.stderr.decode() and "\x1b" not in proc.stderr.decode()   # plain lines, no bar
    done = [int(m.group(1)) for ln in progress if (m := re.match(r"ssk: simulate: (\d+) % of the pen-down path", ln))]
    assert len(done) >= 2 and done == sorted(done), progress          # it moves forward
    assert any(re.search(r"ETA \d+ s", ln) for ln in progress)
    assert progress[-1].startswith("ssk: simulate: done, 100 % of the pen-down path in ")
    assert lines[-1].startswith("ssk: impedance run:")                 # the summary stays last


def test_quiet_silences_progress_and_short_work_is_silent(tmp_path, warm_cache):
    warm_cache(tmp_path / "cache")   # the stock 3-D table from the cache: the slab map alone takes seconds
    proc = _run(["reach", "--resolution", "0.1", "--z-range", "0.9,1.1", "--no-cache", "-q", "-o",
                 tmp_path / "r.h5"], tmp_path)
    assert proc.returncode == 0 and proc.stderr == b""
    proc = _run(["unwrap", GOLDEN / "surface.h5", "-o", tmp_path / "uv.h5"], tmp_path, interval="5")
    assert proc.returncode == 0
    assert [ln for ln in proc.stderr.decode().splitlines() if not ln.startswith("ssk: uv ")] == []
