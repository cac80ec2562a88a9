"""The reach-map cache read and written with the care of any input and output.

Planted links, crafted (valid) maps, entries of other keys, other users' files and folders,
a secret others can read, a read-only cache: none is used or followed, each is said, and the
map is recomputed (and stored when the cache can be written). Through ``robot.cache`` with a
recorded map standing for the IK computation, and through ``ssk reach`` itself with the
golden reach map (tests/golden/reach.h5) standing for the computation, so each run takes a
second instead of minutes.
"""

from __future__ import annotations

import dataclasses
import os
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from tests.conftest import ROOT

from ssk_cli import artifacts as A
from ssk_cli.errors import SskWarning
from ssk_cli.robot import cache, model as M, reach as R

GOLDEN = ROOT / "tests" / "golden" / "reach.h5"
PARAMS = R.reach_parameters(resolution=0.1, cone_deg=15.0, z_range=(0.9, 1.1), pen_length=None, tip="pen_tip",
                            safety=0.05, seed=0)
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.fixture()
def golden():
    return A.load(GOLDEN, A.Reach)


@pytest.fixture()
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


class Computer:
    def __init__(self, art):
        self.art, self.calls = art, 0

    def __call__(self):
        self.calls += 1
        return self.art


def lookup(compute, text=None, params=PARAMS):
    """cached_reach with warnings recorded: (reach, lookup, [warning texts])."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        art, found = cache.cached_reach(M.urdf_text() if text is None else text, params, compute)
    return art, found, [str(w.message) for w in seen if issubclass(w.category, SskWarning)]


def entry(params=PARAMS, text=None) -> Path:
    return cache.reach_path(cache.reach_key(M.urdf_text() if text is None else text, params))


def test_a_stored_map_is_hit_and_equal(store, golden):
    compute = Computer(golden)
    first, found1, said1 = lookup(compute)
    second, found2, said2 = lookup(compute)
    assert (found1.hit, found1.stored, found2.hit) == (False, True, True) and compute.calls == 1
    assert said1 == said2 == []
    assert second.coverage_radius == golden.coverage_radius and len(second.cells) == len(golden.cells)
    assert stat.S_IMODE(os.stat(store).st_mode) == 0o700
    assert stat.S_IMODE(os.stat(store / cache.SECRET_NAME).st_mode) == 0o600


def test_a_link_planted_at_the_key_is_replaced_not_its_target(store, golden, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    lookup(Computer(golden))                       # makes the folder and the secret
    path = entry()
    path.unlink()
    path.symlink_to(victim)
    art, found, said = lookup(Computer(golden))
    assert victim.read_text() == "precious"        # the target untouched
    assert not path.is_symlink() and path.is_file() and found.stored and not found.hit
    assert len(said) == 1 and "symbolic link" in said[0]
    assert lookup(Computer(golden))[1].hit         # the entry written in its place is used


def test_a_crafted_valid_map_at_the_key_is_not_used(store, golden):
    lookup(Computer(golden))
    path = entry()
    crafted = dataclasses.replace(A.load(path, A.Reach), coverage_radius=3.0)
    crafted.provenance = A.load(path, A.Reach).provenance      # even its provenance names the key
    path.write_bytes(A.to_bytes(crafted))                      # a valid reach map, MAC left as it was
    compute = Computer(golden)
    art, found, said = lookup(compute)
    assert not found.hit and compute.calls == 1 and art.coverage_radius == golden.coverage_radius
    assert len(said) == 1 and "HMAC" in said[0]
    assert A.load(path, A.Reach).coverage_radius == golden.coverage_radius      # replaced by the real one


def test_an_entry_copied_from_another_key_is_not_used(store, golden):
    lookup(Computer(golden))
    other = {**PARAMS, "cone_deg": 10.0}
    src, dst = entry(), entry(other)
    dst.write_bytes(src.read_bytes())
    Path(str(dst) + ".mac").write_bytes(Path(str(src) + ".mac").read_bytes())
    compute = Computer(golden)
    art, found, said = lookup(compute, params=other)
    assert not found.hit and compute.calls == 1 and "HMAC" in said[0]


def test_an_entry_signed_for_its_key_but_recording_another_is_not_used(store, golden):
    """Defence in depth: even with a matching MAC, the entry's provenance must name its key."""
    lookup(Computer(golden))
    path = entry()
    art = A.load(path, A.Reach)
    art.provenance = A.make_provenance((), {"cache_key": "0" * 32}, None)
    data = A.to_bytes(art)
    path.write_bytes(data)
    secret = (store / cache.SECRET_NAME).read_bytes()
    Path(str(path) + ".mac").write_text(cache._mac(secret, cache.reach_key(M.urdf_text(), PARAMS), data))
    found, said = lookup(Computer(golden))[1:]
    assert not found.hit and "records another key" in said[0]


def test_the_key_covers_robot_tip_options_and_code(monkeypatch):
    text = M.urdf_text()
    key = cache.reach_key(text, PARAMS)
    assert key == cache.reach_key(text.encode(), PARAMS)                     # the URDF's bytes
    assert key != cache.reach_key(text + " ", PARAMS)
    assert key != cache.reach_key(text, {**PARAMS, "tip": "tool0"})
    assert key != cache.reach_key(text, {**PARAMS, "safety": 0.06})
    monkeypatch.setattr(cache, "code_digest", lambda: "another solver")
    assert key != cache.reach_key(text, PARAMS)


def test_a_secret_others_can_read_stops_the_cache(store, golden):
    lookup(Computer(golden))
    os.chmod(store / cache.SECRET_NAME, 0o644)
    compute = Computer(golden)
    art, found, said = lookup(compute)
    assert not found.hit and not found.stored and compute.calls == 1
    assert "readable by others" in said[0] and "readable by others" in found.note


def test_a_cache_folder_others_may_write_is_made_private_unless_shared(store, golden, tmp_path, monkeypatch):
    store.mkdir(mode=0o775)
    os.chmod(store, 0o777)
    assert lookup(Computer(golden))[1].stored
    assert stat.S_IMODE(os.stat(store).st_mode) == 0o700
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o1777)                        # like /tmp: never taken over
    monkeypatch.setenv("SSK_CACHE", str(shared))
    art, found, said = lookup(Computer(golden))
    assert not found.stored and "shared folder" in found.note
    assert stat.S_IMODE(os.stat(shared).st_mode) == 0o1777 and os.listdir(shared) == []


@pytest.mark.skipif(not IS_ROOT, reason="giving a file to another user needs root")
def test_files_and_folders_of_another_user_are_not_used(store, golden):
    lookup(Computer(golden))
    os.chown(entry(), 65534, 65534)                 # nobody's entry
    found, said = lookup(Computer(golden))[1:]
    assert not found.hit and "another user" in said[0] and found.stored
    os.chown(store / "reach", 65534, 65534)         # nobody's folder: not used at all
    found, said = lookup(Computer(golden))[1:]
    assert not found.hit and not found.stored and "another user" in found.note


def test_a_link_as_the_reach_folder_is_refused(store, golden, tmp_path):
    lookup(Computer(golden))
    elsewhere = tmp_path / "elsewhere"
    (store / "reach").rename(elsewhere)
    (store / "reach").symlink_to(elsewhere)
    found, said = lookup(Computer(golden))[1:]
    assert not found.hit and not found.stored and "link" in found.note


def test_urdf_variants_are_written_by_name_not_through_links(store, tmp_path):
    victim = tmp_path / "victim.urdf"
    victim.write_text("precious")
    (store / "robots").mkdir(parents=True)
    os.chmod(store, 0o700)
    (store / "robots" / "x.urdf").symlink_to(victim)
    path = cache.store_text("robots/x.urdf", "<robot/>")
    assert victim.read_text() == "precious" and not path.is_symlink() and path.read_text() == "<robot/>"


# ---- through ssk reach ------------------------------------------------------------------------
#: ssk with the golden reach map standing for the reach computation (slab map and 3-D table)
FAST_REACH = """
import sys
from ssk_cli import artifacts as A
from ssk_cli.robot import reach, reach_table
golden = A.load(sys.argv[1])
reach.compute_reach = lambda *a, **kw: golden
reach_table.compute_table = lambda *a, **kw: reach_table.from_reach(golden)
sys.argv = ["ssk", *sys.argv[2:]]
from ssk_cli.cli import main
main()
"""


def fast_reach(folder: Path, cache_dir: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), SSK_CACHE=str(cache_dir), SSK_PROGRESS_INTERVAL="60")
    env.pop("SSK_DEBUG", None)
    return subprocess.run([sys.executable, "-c", FAST_REACH, str(GOLDEN), "reach", "-o", "out.h5"], cwd=folder,
                          env=env, capture_output=True, timeout=300)


def slab_entry(cache_dir: Path) -> Path:
    """The slab map's entry (the one with a coverage circle; the table's has none)."""
    found = [p for p in (cache_dir / "reach").glob("reach-*.h5") if A.load(p, A.Reach).coverage_radius > 0]
    assert len(found) == 1
    return found[0]


def test_ssk_reach_with_a_planted_link_and_a_crafted_map(tmp_path, golden):
    cache_dir = tmp_path / "cache"
    assert fast_reach(tmp_path, cache_dir).returncode == 0
    path = slab_entry(cache_dir)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    path.unlink()
    path.symlink_to(victim)
    proc = fast_reach(tmp_path, cache_dir)
    err = proc.stderr.decode()
    assert proc.returncode == 0, err
    assert victim.read_text() == "precious" and not path.is_symlink()
    assert "ssk: warning:" in err and "symbolic link" in err and "cache miss, now stored" in err
    crafted = dataclasses.replace(A.load(path, A.Reach), coverage_radius=3.0)
    path.write_bytes(A.to_bytes(crafted))
    proc = fast_reach(tmp_path, cache_dir)
    err = proc.stderr.decode()
    assert proc.returncode == 0 and "HMAC" in err and "cache hit" not in err, err
    assert f"C radius {golden.coverage_radius:.3f} m" in err and "C radius 3.000" not in err


def test_ssk_reach_on_a_read_only_cache_says_not_stored(tmp_path):
    cache_dir = tmp_path / "cache"
    cache_dir.mkdir(mode=0o700)
    if IS_ROOT:
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k,mode=0700", "tmpfs", str(cache_dir)],
                              capture_output=True)
        if proc.returncode:
            pytest.skip(f"root ignores a folder's mode and mount failed: {proc.stderr.decode().strip()}")
    else:
        os.chmod(cache_dir, 0o500)
    try:
        proc = fast_reach(tmp_path, cache_dir)
    finally:
        if IS_ROOT:
            subprocess.run(["umount", "-l", str(cache_dir)], capture_output=True)
        else:
            os.chmod(cache_dir, 0o700)
    err = proc.stderr.decode()
    assert proc.returncode == 0, err
    summary = err.strip().splitlines()[-1]
    assert "cache miss, not stored (" in summary and "now stored" not in summary, err
    assert "not writable" in summary


def test_processes_starting_together_share_one_secret(tmp_path):
    """Eight ssk processes making a new cache at once: one secret, each sees it whole."""
    code = "from ssk_cli.robot import cache; print(cache._secret(create=True).hex())"
    env = dict(os.environ, PYTHONPATH=str(ROOT), SSK_CACHE=str(tmp_path / "cache"))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for _ in range(8)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e.decode() for _, e in outs]
    seen = {o.decode().strip() for o, _ in outs}
    assert len(seen) == 1 and len(seen.pop()) == 2 * cache.SECRET_BYTES
    assert sorted(os.listdir(tmp_path / "cache")) == [cache.SECRET_NAME]       # no temporary left
