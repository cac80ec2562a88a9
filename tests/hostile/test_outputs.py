"""Where outputs go (issue 15, items 2, 7, 8): through symlinks, into FIFOs and device nodes,
never over an input, with the permissions a user expects, and no stale temporary files."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading
import time

import pytest

from ssk_cli import files

from .conftest import GOLDEN, one_line

SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="20mm" height="20mm" viewBox="0 0 20 20">'
       '<path d="M 2 2 L 18 2 L 18 18" fill="none" stroke="#000"/></svg>')


@pytest.fixture
def svg(tmp_path):
    path = tmp_path / "d.svg"
    path.write_text(SVG)
    return path


def _ok(proc):
    assert proc.returncode == 0, proc.stderr.decode()


def test_symlinked_output_writes_its_target(ssk, svg, tmp_path):
    target = tmp_path / "real.h5"
    target.write_bytes(b"old")
    link = tmp_path / "link.h5"
    link.symlink_to(target)
    _ok(ssk("strokes", svg, "-o", link))
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_bytes().startswith(b"\x89HDF")
    dangling = tmp_path / "dangling.h5"
    dangling.symlink_to(tmp_path / "new.h5")
    _ok(ssk("strokes", svg, "-o", dangling))
    assert dangling.is_symlink() and (tmp_path / "new.h5").read_bytes().startswith(b"\x89HDF")


def _drain(path, into: list):
    with open(path, "rb") as fh:
        into.append(fh.read())


def test_fifo_output_is_streamed_not_replaced(ssk, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=_drain, args=(fifo, got))
    reader.start()
    _ok(ssk("pattern", "hilbert", "--order", "2", "-o", fifo))
    reader.join(10)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and got[0].startswith(b"<?xml") or got[0].lstrip().startswith(b"<svg")


def test_device_node_output_is_written_into(ssk, svg, tmp_path):
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a null device, in our own folder
    except PermissionError:
        pytest.skip("mknod needs CAP_MKNOD")
    _ok(ssk("strokes", svg, "-o", node))
    st = os.stat(node)
    assert stat.S_ISCHR(st.st_mode) and os.major(st.st_rdev) == 1 and os.minor(st.st_rdev) == 3


@pytest.mark.parametrize("how", ["same", "symlink", "hardlink", "dotted"])
def test_output_equal_to_an_input_is_refused(ssk, svg, tmp_path, how):
    out = {"same": svg, "symlink": tmp_path / "alias.svg", "hardlink": tmp_path / "hard.svg",
           "dotted": tmp_path / "." / "sub" / ".." / "d.svg"}[how]
    (tmp_path / "sub").mkdir()
    if how == "symlink":
        out.symlink_to(svg)
    elif how == "hardlink":
        os.link(svg, out)
    one_line(ssk("strokes", svg, "-o", out), "one of this command's inputs")
    assert svg.read_text() == SVG


def test_map_onto_its_wall_is_refused(ssk, svg, tmp_path):
    wall = tmp_path / "g.ply"
    wall.write_bytes((GOLDEN / "wall.ply").read_bytes())
    before = wall.read_bytes()
    one_line(ssk("map", wall, svg, "-o", wall), "inputs")
    assert wall.read_bytes() == before


def test_new_files_follow_the_umask_and_existing_files_keep_their_mode(ssk, svg, tmp_path):
    old = os.umask(0o077)
    try:
        _ok(ssk("strokes", svg, "-o", tmp_path / "private.h5"))
        assert stat.S_IMODE(os.stat(tmp_path / "private.h5").st_mode) == 0o600
        os.umask(0o022)
        _ok(ssk("strokes", svg, "-o", tmp_path / "public.h5"))
        assert stat.S_IMODE(os.stat(tmp_path / "public.h5").st_mode) == 0o644
        kept = tmp_path / "kept.h5"
        kept.write_bytes(b"x")
        kept.chmod(0o640)
        _ok(ssk("strokes", svg, "-o", kept))
        assert stat.S_IMODE(os.stat(kept).st_mode) == 0o640 and kept.read_bytes().startswith(b"\x89HDF")
    finally:
        os.umask(old)


def test_stale_temporary_files_of_ours_are_cleaned(ssk, svg, tmp_path):
    dead = tmp_path / ".out.h5.ssk99999999-k2j4f.tmp"      # its writer is not running
    alive_proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        alive = tmp_path / f".out.h5.ssk{alive_proc.pid}-abcd.tmp"  # a writer still at work
        old_alive = tmp_path / f".out.h5.ssk{alive_proc.pid}-old1.tmp"
        foreign = tmp_path / ".out.h5.someone.tmp"                  # not our naming
        legacy_old = tmp_path / ".out.h5.k2j_4fq9.tmp"               # an earlier ssk's, two hours old
        legacy_new = tmp_path / ".out.h5.a8d0zz1x.tmp"               # an earlier ssk's, being written
        other = tmp_path / ".other.h5.ssk99999999-zz.tmp"           # another output's
        for p in (dead, alive, old_alive, foreign, other, legacy_old, legacy_new):
            p.write_bytes(b"partial")
        week, hours = time.time() - 7 * 86400, time.time() - 7200
        os.utime(old_alive, (week, week))
        os.utime(legacy_old, (hours, hours))
        _ok(ssk("strokes", svg, "-o", tmp_path / "out.h5"))
        assert not dead.exists() and not old_alive.exists() and not legacy_old.exists()
        assert alive.exists() and foreign.exists() and other.exists() and legacy_new.exists()
    finally:
        alive_proc.kill()
        alive_proc.wait()


def test_long_file_name_and_missing_folder(ssk, svg, tmp_path):
    one_line(ssk("strokes", svg, "-o", tmp_path / ("x" * 300 + ".h5")), "file name is too long")
    one_line(ssk("strokes", svg, "-o", tmp_path / "none" / "a.h5"), "does not exist")


def test_export_of_a_plan_to_a_file_name_is_refused(ssk, tmp_path):
    one_line(ssk("export", GOLDEN / "plan.h5", "-o", tmp_path / "x.json"), "folder", "--format")
    assert not (tmp_path / "x.json").exists()
    _ok(ssk("export", GOLDEN / "plan.h5", "--format", "json", "-o", tmp_path / "plan_dir"))
    assert (tmp_path / "plan_dir" / "plan.json").is_file()


def _immutable(folder, on: bool) -> bool:
    """chattr +i / -i (root cannot write into an immutable folder); False when unsupported."""
    try:
        return subprocess.run(["chattr", "+i" if on else "-i", str(folder)], capture_output=True).returncode == 0
    except FileNotFoundError:
        return False


def test_read_only_output_folder(ssk, svg, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:  # permissions do not stop root; an immutable folder does
        if not _immutable(ro, True):
            pytest.skip("running as root without chattr: no folder is read-only for us")
    else:
        ro.chmod(0o555)
    try:
        one_line(ssk("strokes", svg, "-o", ro / "out.h5"), "not writable")
    finally:
        _immutable(ro, False) if os.geteuid() == 0 else ro.chmod(0o755)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads every folder")
def test_unreadable_input_folder(ssk, tmp_path):
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "d.svg").write_text(SVG)
    hidden.chmod(0o000)
    try:
        one_line(ssk("strokes", hidden / "d.svg", "-o", tmp_path / "o.h5"), "permission denied")
    finally:
        hidden.chmod(0o755)


def test_clean_stale_tmp_leaves_other_files_alone(tmp_path):
    (tmp_path / ".a.h5.ssk99999999-1.tmp").mkdir()  # a folder with our naming: not a temp file of ours
    (tmp_path / "a.h5").write_bytes(b"x")
    assert files.clean_stale_tmp(tmp_path, "a.h5") == []
    assert sorted(p.name for p in tmp_path.iterdir()) == [".a.h5.ssk99999999-1.tmp", "a.h5"]
