"""``ssk reach`` through the real CLI: artifact, cache, render, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk

FAST = ["--resolution", "0.1", "--z-range", "0.95,1.05"]


@pytest.fixture
def cache_env(tmp_path, monkeypatch, warm_cache):
    # a fresh cache but for the stock 3-D reach table (built once per test run): the slab maps
    # these tests ask for are still computed (a miss), then stored and hit
    monkeypatch.setenv("SSK_CACHE", str(warm_cache(tmp_path / "cache")))
    return tmp_path


def test_reach_writes_a_map_then_hits_the_cache(cache_env):
    out = cache_env / "reach.h5"
    proc = run_ssk("reach", *FAST, "-o", out, check=True)
    err = proc.stderr.decode()
    assert "cache miss" in err and "cells reachable" in err
    art = A.load(out, A.Reach)
    assert art.schema == "ssk.reach/1" and len(art.cells) > 50
    assert art.z_min == 0.95 and art.z_max == 1.05 and art.resolution == 0.1
    assert 0 < art.coverage_radius < 1.5 and art.base_radius == pytest.approx(0.672, abs=1e-3)
    out2 = cache_env / "again.h5"
    proc = run_ssk("reach", *FAST, "-o", out2, check=True)
    assert "cache hit" in proc.stderr.decode()
    np.testing.assert_array_equal(A.load(out2, A.Reach).cells, art.cells)
    proc = run_ssk("reach", *FAST, "--no-cache", "--seed", "0", "-o", out2, check=True)
    assert "cache miss" in proc.stderr.decode()                     # recomputed: same seed, same cells
    np.testing.assert_array_equal(A.load(out2, A.Reach).cells, art.cells)
    png = cache_env / "reach.png"
    run_ssk("render", out, "-o", png, check=True)
    assert png.read_bytes().startswith(b"\x89PNG")
    png3 = cache_env / "reach3d.png"
    run_ssk("render", out, "--view", "3d", "-o", png3, check=True)
    assert png3.stat().st_size > 1000


@pytest.mark.parametrize("args, fragment", [
    (["--z-range", "1.0"], "--z-range"),
    (["--z-range", "a,b"], "--z-range"),
    (["--z-range", "1.2,1.0"], "ZMIN <= ZMAX"),
    (["--resolution", "0"], "--resolution"),
    (["--cone", "95"], "--cone"),
    (["--robot", "/no/such/robot.urdf"], "no such file"),
    (["--z-range", "2.5,3.0"], "reaches heights"),
    (["--pen-length", "0.01"], "pen length"),
])
def test_bad_input_is_one_line_and_writes_nothing(cache_env, args, fragment):
    out = cache_env / "bad.h5"
    proc = run_ssk("reach", "--resolution", "0.1", *args, "-o", out)
    assert_one_line_error(proc, fragment)
    assert not out.exists()


def test_robot_that_is_not_urdf(cache_env):
    bad = cache_env / "bad.urdf"
    bad.write_text("<robot><link name='a'>")
    out = cache_env / "bad.h5"
    assert_one_line_error(run_ssk("reach", "--resolution", "0.1", "--robot", bad, "-o", out), "not valid URDF")
    assert not out.exists()
