"""Crafted HDF5 artifacts: nothing outside the file is read, nothing from the file is echoed,
declared sizes are checked before reading, corruption is detected (issue 15, items 1, 3, 5, 7)."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

from ssk_cli import artifacts as A

from .conftest import PEAK_RSS_CODE, one_line

SECRET = "root:x:0:0:SECRET-LINE-from-a-local-file:/root:/bin/bash\n" * 4


@pytest.fixture
def secret(tmp_path):
    path = tmp_path / "passwd"
    path.write_text(SECRET)
    return path


def _edit(path, fn, drop_digest=False):
    with h5py.File(path, "r+") as h5:
        fn(h5)
        if drop_digest and A.DIGEST_ATTR in h5.attrs:
            del h5.attrs[A.DIGEST_ATTR]
    return path


# ---- item 1: external storage, links, virtual datasets -----------------------------------
def test_external_storage_of_a_string_dataset_is_refused_without_echo(fresh, secret, ssk):
    def craft(h5):
        del h5["layer_color"]
        h5.create_dataset("layer_color", shape=(2,), dtype="S40", external=[(str(secret), 0, 80)])

    path = _edit(fresh("strokes.h5"), craft)
    proc = ssk("sample", path, "-o", "{d}/p.h5")
    line = one_line(proc, "layer_color", "another file")
    assert "SECRET" not in line and "root:x" not in line
    assert not (ssk.root / "p.h5").exists()


def test_external_storage_in_a_reach_map_never_reaches_the_plan(fresh, secret, ssk):
    def craft(h5):
        del h5["tested_cells"]
        h5.create_dataset("tested_cells", shape=(4, 3), dtype="<f8", external=[(str(secret), 0, 96)])

    reach = _edit(fresh("reach.h5"), craft)
    proc = ssk("cover", fresh("poses.h5"), "--reach", reach, "-o", "{d}/plan.h5", "--no-ik")
    one_line(proc, "tested_cells", "external or virtual")
    assert not (ssk.root / "plan.h5").exists()


def test_virtual_dataset_is_refused(fresh, tmp_path, ssk):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as h5:
        h5["x"] = np.zeros((26, 4, 2))
    layout = h5py.VirtualLayout(shape=(26, 4, 2), dtype="f8")
    layout[:] = h5py.VirtualSource(str(other), "x", shape=(26, 4, 2))
    path = _edit(fresh("strokes.h5"), lambda h5: (h5.__delitem__("segments"),
                                                  h5.create_virtual_dataset("segments", layout)))
    one_line(ssk("info", path), "segments", "virtual")


@pytest.mark.parametrize("link, words", [
    (lambda: h5py.ExternalLink("/etc/hostname", "/x"), ["external link", "segments"]),
    (lambda: h5py.SoftLink("/segments"), ["soft link", "segments"]),        # a link to itself
    (lambda: h5py.SoftLink("/nowhere"), ["soft link", "segments"]),         # dangling
    (lambda: h5py.SoftLink("/segment_pressure"), ["soft link", "segments"]),
], ids=["external", "self", "dangling", "inside"])
def test_links_are_refused(fresh, ssk, link, words):
    def craft(h5):
        del h5["segments"]
        h5["segments"] = link()

    one_line(ssk("info", _edit(fresh("strokes.h5"), craft)), *words)


def test_external_link_in_place_of_a_group_is_refused(fresh, ssk):
    def craft(h5):
        del h5["surface"]
        h5["surface"] = h5py.ExternalLink("/tmp/none.h5", "/")

    one_line(ssk("info", _edit(fresh("poses.h5"), craft)), "external link", "surface")


# ---- item 7: structure in the wrong place ---------------------------------------------------
def test_group_where_a_dataset_belongs(fresh, ssk):
    path = _edit(fresh("strokes.h5"), lambda h5: (h5.__delitem__("segments"), h5.create_group("segments")))
    one_line(ssk("info", path), "'segments' is a group where a dataset belongs")


def test_dataset_where_a_group_belongs(fresh, ssk):
    path = _edit(fresh("poses.h5"), lambda h5: (h5.__delitem__("surface"), h5.create_dataset("surface", data=[1.0])))
    one_line(ssk("info", path), "'surface' is a dataset where a group belongs")


def test_wrong_dataset_types_and_attribute_shapes(fresh, ssk):
    compound = np.zeros(26, dtype=[("a", "f8"), ("b", "i4")])
    path = _edit(fresh("strokes.h5"), lambda h5: (h5.__delitem__("segment_stroke"),
                                                  h5.create_dataset("segment_stroke", data=compound)))
    one_line(ssk("info", path), "segment_stroke", "wrong type")
    path = _edit(fresh("strokes.h5"), lambda h5: h5.attrs.__setitem__("width", np.zeros(1000)))
    one_line(ssk("info", path), "attribute 'width' must be a single value")
    path = _edit(fresh("strokes.h5"), lambda h5: h5.attrs.__setitem__("width", "wide" * 50))
    line = one_line(ssk("info", path), "attribute 'width' is not a float")
    assert "widewide" not in line


def test_malformed_schema_is_not_echoed_in_full(fresh, ssk):
    path = _edit(fresh("strokes.h5"), lambda h5: h5.attrs.__setitem__("ssk_schema", "ssk.strokes/" + "9" * 5000))
    line = one_line(ssk("info", path), "malformed ssk_schema")
    assert len(line) < 300


def test_deep_provenance_json_is_tolerated(legacy, ssk):
    path = _edit(legacy("strokes.h5"), lambda h5: h5.attrs.__setitem__("provenance", "[" * 100_000))
    assert ssk("info", path).returncode == 0  # provenance is informational: unreadable -> empty


# ---- item 3: declared sizes are checked before reading -------------------------------------
def _huge(h5):
    del h5["segments"], h5["segment_stroke"], h5["segment_pressure"]
    h5.create_dataset("segments", shape=(80_000_000, 4, 2), dtype="f8", chunks=(4096, 4, 2), compression="gzip")
    h5.create_dataset("segment_stroke", shape=(80_000_000,), dtype="i8", chunks=(65536,), compression="gzip")
    h5.create_dataset("segment_pressure", shape=(80_000_000, 2), dtype="f8", chunks=(4096, 2), compression="gzip")


def test_huge_declared_dataset_refused_before_reading(fresh, ssk):
    path = _edit(fresh("strokes.h5"), _huge)
    assert path.stat().st_size < 100_000
    one_line(ssk("info", path), "declares more than", "numbers")


def test_declared_size_beyond_stored_bytes_refused(fresh, ssk):
    def craft(h5):  # 10M values, allowed in number, but no data stored behind them
        del h5["tested_cells"]
        h5.create_dataset("tested_cells", shape=(3_000_000, 3), dtype="f8", chunks=(100_000, 3), compression="gzip")

    one_line(ssk("info", _edit(fresh("reach.h5"), craft)), "tested_cells", "stores only", "truncated or crafted")


def test_huge_chunk_of_a_small_dataset_refused(fresh, ssk):
    """10 values in one 800 MB chunk (a 0.8 MB file): reading them would inflate the whole chunk."""
    def craft(h5):
        seg = h5["segment_stroke"][()]
        del h5["segment_stroke"]
        h5.create_dataset("segment_stroke", data=seg, chunks=(100_000_000,), maxshape=(None,), compression="gzip")

    path = _edit(fresh("strokes.h5"), craft)
    assert path.stat().st_size < 1_000_000
    one_line(ssk("info", path), "segment_stroke", "chunks of 800 MB")


def test_huge_declared_dataset_stays_small_in_a_real_process(fresh):
    """The 80M x 4 x 2 file (5.7 GB before issue 15) read in a real process: the cap message, and
    the process's peak resident memory stays that of the interpreter and its imports."""
    path = _edit(fresh("strokes.h5"), _huge)
    code = (PEAK_RSS_CODE + "import sys\nfrom ssk_cli import artifacts as A\n"
            "try:\n A.load(sys.argv[1])\nexcept Exception as e:\n print(type(e).__name__, e)\n"
            "print('maxrss_kb', _peak_kb())")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120)
    assert "ArtifactError" in out.stdout and "declares more than" in out.stdout, out.stdout + out.stderr
    rss_kb = int(out.stdout.split("maxrss_kb")[1])
    assert rss_kb < 400_000, f"peak RSS {rss_kb} kB"


# ---- item 5: digest and invariants ----------------------------------------------------------
def test_digest_is_stored_and_catches_a_changed_value(fresh, ssk):
    path = fresh("strokes.h5")
    with h5py.File(path, "r") as h5:
        assert h5.attrs[A.DIGEST_ATTR].startswith("sha256:")

    def craft(h5):
        h5["segments"][3, 1, 0] = 82.0  # a plausible-looking, valid but wrong value

    one_line(ssk("sample", _edit(path, craft), "-o", "{d}/p.h5"), "corrupted", "digest")
    path = _edit(fresh("strokes.h5"), lambda h5: h5.attrs.__setitem__("width", 0.5))
    one_line(ssk("info", path), "corrupted")
    path = _edit(fresh("poses.h5"), lambda h5: h5["surface/vertices"].__setitem__((0, 0), 0.125))
    one_line(ssk("info", path), "poses.h5:surface/", "corrupted")


@pytest.mark.parametrize("name", ["strokes.h5", "points.h5", "surface.h5", "uv.h5", "poses.h5", "reach.h5",
                                  "plan.h5", "run.h5"])
def test_artifacts_from_before_the_digest_still_read(name, legacy):
    path = legacy(name)
    with h5py.File(path, "r") as h5:
        assert A.DIGEST_ATTR not in h5.attrs
    art = A.load(path)
    again = A.from_bytes(A.to_bytes(art))  # and the digest written now verifies
    assert again.summary()["datasets"] == art.summary()["datasets"]


@pytest.mark.parametrize("field, value, words", [
    ("quaternion", lambda q: q * 171.0, ["quaternion", "unit"]),
    ("quaternion", lambda q: q * 0.0, ["quaternion", "unit"]),
    ("normal", lambda n: n * 1.01, ["normal", "unit"]),
    ("position", lambda p: p + 1e304, ["position", "beyond"]),
], ids=["quaternion-171", "quaternion-zero", "normal", "position-1e304"])
def test_invariants_of_legacy_files_without_digest(legacy, ssk, field, value, words):
    def craft(h5):
        data = value(h5[field][()])
        del h5[field]
        h5[field] = data

    one_line(ssk("info", _edit(legacy("poses.h5"), craft)), *words)


def test_base_pose_far_away_is_refused(legacy, ssk):
    def craft(h5):
        h5["base_pose"][0, 0] = 1e300

    one_line(ssk("info", _edit(legacy("plan.h5"), craft)), "base_pose", "beyond")


def test_layer_colour_content_not_echoed(legacy, ssk):
    def craft(h5):
        del h5["layer_color"]
        h5.create_dataset("layer_color", data=np.array([SECRET, "#000000"], dtype=object),
                          dtype=h5py.string_dtype())

    line = one_line(ssk("info", _edit(legacy("strokes.h5"), craft)), "layer colour 0", "#rrggbb")
    assert "SECRET" not in line
