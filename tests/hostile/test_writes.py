"""Every short or failed write is one ``ssk: error:`` line and a non-zero exit, and an
interrupted command never destroys a complete output.

Exit status: 2 for a write the system refused (full, read-only, ``/dev/full``, a stdout the
process was started without); 141 (= 128 + SIGPIPE, what a shell shows for a writer a closed
pipe killed) when the reader of a pipe closed it before the output was all written.

Real file systems where the test may make them: a 64 KiB tmpfs mounted by the test (as root),
read-only bind of a tmpfs; elsewhere the test skips saying why, and the same refusals are
injected through the writer (``os.write`` taking part of a write, then ENOSPC) in-process.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT, assert_one_line_error, run_ssk

from ssk_cli import artifacts as A
from ssk_cli import files
from ssk_cli.errors import UsageError

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="POSIX file systems and /proc")

SSK = [sys.executable, "-m", "ssk_cli"]


def sh(command: str, cwd: Path, env: dict | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run a shell command line (for redirections such as '>&-') with ssk as $SSK."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), SSK=" ".join(SSK), SSK_CACHE=str(cwd / "cache"), **(env or {}))
    env.pop("SSK_DEBUG", None)
    return subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True, timeout=timeout)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """strokes.h5 (small) and points.h5 (72 KB) of the Hilbert test drawing."""
    folder = tmp_path_factory.mktemp("writes")
    run_ssk("pattern", "hilbert", "-o", folder / "h.svg", check=True)
    run_ssk("strokes", folder / "h.svg", "-o", folder / "strokes.h5", check=True)
    run_ssk("sample", folder / "strokes.h5", "-o", folder / "points.h5", check=True)
    return folder


def _mount(where: Path, options: str) -> str | None:
    """Mount a tmpfs at ``where``; None on success, else why not."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return "mounting a tmpfs needs root"
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True)
    return None if proc.returncode == 0 else f"mount -t tmpfs failed: {proc.stderr.decode().strip()}"


@pytest.fixture()
def full_fs(tmp_path):
    """A 64 KiB tmpfs with 16 KiB left (a 72 KB output cannot fit)."""
    where = tmp_path / "full"
    where.mkdir()
    why = _mount(where, "size=64k,mode=0777")
    if why:
        pytest.skip(f"no small file system to fill ({why}); test_injected_* cover the same refusals")
    try:
        (where / "filler").write_bytes(b"\0" * (48 * 1024))
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.fixture()
def read_only(tmp_path):
    """A read-only folder: a tmpfs mounted read-only as root (root ignores permission bits), a
    mode 0555 folder otherwise."""
    where = tmp_path / "ro"
    where.mkdir()
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        why = _mount(where, "ro,size=64k")
        if why:
            pytest.skip(f"root ignores a folder's mode and {why}")
        try:
            yield where
        finally:
            subprocess.run(["umount", "-l", str(where)], capture_output=True)
    else:
        where.chmod(0o555)
        try:
            yield where
        finally:
            where.chmod(0o755)


def contents(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---- stdout --------------------------------------------------------------------------------
def test_dev_full_as_stdout_is_one_error(inputs):
    proc = sh("$SSK sample strokes.h5 > /dev/full", inputs)
    assert_one_line_error(proc, "cannot write stdout", "no space", "0 of")


def test_a_full_file_system_as_stdout_is_one_error_saying_how_much(inputs, full_fs):
    size = (inputs / "points.h5").stat().st_size
    proc = sh(f"$SSK sample strokes.h5 > {full_fs}/out.h5", inputs)
    line = assert_one_line_error(proc, "cannot write stdout", "no space")
    assert f"of {size:,} bytes written" in line
    assert (full_fs / "out.h5").stat().st_size < size            # the shell's file, cut: said so above


def test_a_full_file_system_as_output_leaves_nothing(inputs, full_fs):
    assert_one_line_error(run_ssk("sample", inputs / "strokes.h5", "-o", full_fs / "out.h5"), "no space left")
    assert contents(full_fs) == ["filler"]
    (full_fs / "old.h5").write_bytes(b"earlier")                  # an existing output stays as it was
    assert_one_line_error(run_ssk("sample", inputs / "strokes.h5", "-o", full_fs / "old.h5"), "no space left")
    assert (full_fs / "old.h5").read_bytes() == b"earlier" and contents(full_fs) == ["filler", "old.h5"]


def test_a_stdout_started_closed_is_one_error(inputs):
    assert_one_line_error(sh("$SSK sample strokes.h5 >&-", inputs), "stdout", "closed", "-o FILE")
    assert_one_line_error(sh("$SSK info points.h5 >&-", inputs), "stdout", "closed")


def test_a_stderr_started_closed_keeps_stdout_clean(inputs, tmp_path):
    proc = sh(f"$SSK sample strokes.h5 2>&- > {tmp_path}/out.h5", inputs)
    assert proc.returncode == 0
    got = A.load(tmp_path / "out.h5", A.Points)                   # no summary line mixed into it
    np.testing.assert_array_equal(got.xy, A.load(inputs / "points.h5").xy)


def test_a_pipe_closed_by_its_reader_exits_141_with_one_line(inputs):
    proc = sh("$SSK sample strokes.h5 | (exec 0<&-; sleep 2); exit ${PIPESTATUS[0]}", inputs)
    err = proc.stderr.decode()
    assert proc.returncode == 141, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ssk: error: cannot write stdout: the reading end of the pipe"), err


def test_text_for_a_reader_that_stops_early_is_quiet(inputs):
    """`ssk info x | head -1`: a reader may stop reading text; no complaint at exit."""
    proc = sh("$SSK info points.h5 | head -c 1 > /dev/null; exit ${PIPESTATUS[0]}", inputs)
    assert proc.returncode in (0, 141), proc.stderr      # 0 when all was in the pipe before head left
    assert b"Exception ignored" not in proc.stderr and b"Traceback" not in proc.stderr


def test_printed_text_to_dev_full_is_one_error(inputs):
    assert_one_line_error(sh("$SSK info points.h5 > /dev/full", inputs), "cannot write")


def test_a_directory_on_stdin_stops_cpython_before_ssk(inputs):
    """CPython itself refuses a directory as stdin before any ssk code runs ('Fatal Python
    error: init_sys_streams: <stdin> is a directory'): exit 1 and no output; ssk cannot change
    it (documented in docs/cli.md). A directory named as a path is ssk's one line."""
    proc = sh("$SSK info - < /", inputs)
    assert proc.returncode == 1 and b"is a directory" in proc.stderr and proc.stdout == b""
    assert_one_line_error(run_ssk("info", "/"), "is a directory")


# ---- files and folders -----------------------------------------------------------------------
def test_a_read_only_folder_is_one_error_for_files_and_folders(inputs, tmp_path, read_only):
    assert_one_line_error(run_ssk("sample", inputs / "strokes.h5", "-o", read_only / "out.h5"), "not writable")
    plan = _plan(tmp_path)
    assert_one_line_error(run_ssk("export", plan, "-o", read_only / "trajectories"), "not writable")
    assert contents(read_only) == []


def test_a_full_file_system_for_an_export_folder_leaves_nothing(tmp_path, full_fs):
    plan = _plan(tmp_path)
    fd = os.open(full_fs / "filler", os.O_WRONLY | os.O_APPEND)  # not one page more: the json files are
    try:                                                          # smaller than the 16 KiB left
        while os.write(fd, b"\0" * 4096):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)
    for args in (["--format", "rosbag"], ["--format", "json"]):
        assert_one_line_error(run_ssk("export", plan, "-o", full_fs / "bag", *args), "no space left")
        assert contents(full_fs) == ["filler"]


def test_a_full_tmpdir_for_the_bag_is_one_error(tmp_path, full_fs):
    plan = _plan(tmp_path)
    proc = sh(f"$SSK export {plan} -o {tmp_path}/bag --format rosbag", tmp_path, env={"TMPDIR": str(full_fs)})
    assert_one_line_error(proc, "temporary folder", str(full_fs), "TMPDIR")
    assert not (tmp_path / "bag").exists() and contents(full_fs) == ["filler"]


#: ssk export whose bag writer is SIGKILLed at its first message (no cleanup can run)
KILLED_IN_THE_BAG = """
import os, signal, sys
from rosbags.rosbag2 import Writer
def killed(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGKILL)
Writer.write = killed
sys.argv = ["ssk", *sys.argv[1:]]
from ssk_cli.cli import main
main()
"""


def test_a_bag_export_killed_leaves_a_folder_the_next_export_removes(tmp_path):
    plan = _plan(tmp_path)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT), TMPDIR=str(scratch))
    killed = subprocess.Popen([sys.executable, "-c", KILLED_IN_THE_BAG, "export", str(plan), "-o",
                               str(tmp_path / "bag"), "--format", "rosbag"], env=env, stderr=subprocess.PIPE)
    killed.communicate(timeout=120)
    assert killed.returncode == -signal.SIGKILL
    left = contents(scratch)
    assert len(left) == 1 and left[0].startswith(f"ssk-bag-{killed.pid}-")    # the killed export's folder
    assert not (tmp_path / "bag").exists()
    proc = subprocess.run([*SSK, "export", str(plan), "-o", str(tmp_path / "bag"), "--format", "rosbag"],
                          env=env, capture_output=True)
    assert proc.returncode == 0, proc.stderr.decode()
    assert contents(scratch) == []                                 # the dead export's folder is gone
    assert contents(tmp_path / "bag") == ["metadata.yaml", "ssk_plan.db3"]


def _plan(folder: Path) -> Path:
    from tests.unit.test_sim_resume import two_base_plan

    path = folder / "plan.h5"
    if not path.exists():
        A.save(two_base_plan(), path)
    return path


# ---- the writer with refusals injected (runs everywhere) -------------------------------------
class ShortThenFull:
    """``os.write`` that takes ``first`` bytes of the first write and refuses the next (ENOSPC),
    as a filling file system does."""

    def __init__(self, first: int):
        self.first, self.calls = first, 0
        self.real = os.write

    def __call__(self, fd, data):
        self.calls += 1
        if self.calls == 1:
            return self.real(fd, bytes(data[: self.first]))
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_injected_short_write_never_replaces_a_file(tmp_path, monkeypatch):
    target = tmp_path / "out.h5"
    target.write_bytes(b"earlier complete output")
    monkeypatch.setattr(files.os, "write", ShortThenFull(1000))
    with pytest.raises(UsageError, match="no space left"):
        files.write_file(target, b"x" * 100_000)
    monkeypatch.undo()
    assert target.read_bytes() == b"earlier complete output" and contents(tmp_path) == ["out.h5"]


def test_injected_short_write_to_a_pipe_says_how_much(monkeypatch):
    read_end, write_end = os.pipe()
    try:
        monkeypatch.setattr(files.os, "write", ShortThenFull(1000))
        with pytest.raises(OSError) as info:
            files.write_all(write_end, b"x" * 100_000)
        monkeypatch.undo()
        assert info.value.errno == errno.ENOSPC and info.value.written == 1000
        assert "(1,000 of 100,000 bytes written)" in str(files._stdout_problem(info.value, 100_000))
        assert os.read(read_end, 5000) == b"x" * 1000
    finally:
        os.close(read_end)
        os.close(write_end)


def test_injected_short_write_of_a_folder_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(files.os, "write", ShortThenFull(10))
    with pytest.raises(UsageError, match="no space left"):
        files.write_new_folder(tmp_path / "bag", {"a.json": b"{}" * 1000, "b.json": b"[]"})
    monkeypatch.undo()
    assert contents(tmp_path) == []


def test_write_all_takes_every_byte_of_short_writes(tmp_path, monkeypatch):
    """A writer that takes 7 bytes at a time (as a slow pipe may) still gets all of it."""
    real = os.write
    monkeypatch.setattr(files.os, "write", lambda fd, data: real(fd, bytes(data[:7])))
    files.write_file(tmp_path / "out.bin", bytes(range(256)) * 10)
    monkeypatch.undo()
    assert (tmp_path / "out.bin").read_bytes() == bytes(range(256)) * 10


# ---- an interrupted run never destroys a complete output -------------------------------------
@pytest.mark.slow      # ~25 s: two runs are simulated before the SIGINT at the third
def test_an_interrupted_simulate_writes_beside_a_complete_output(tmp_path):
    from tests.cli.test_interrupt import finish, start
    from tests.cli.test_sim_interrupt import SIGINT_AT_THIRD_RUN

    _plan(tmp_path)
    complete = b"an earlier complete run, byte for byte"
    (tmp_path / "run.h5").write_bytes(complete)
    code, err = finish(start(["simulate", "plan.h5", "--workers", "1", "--speed", "0.1", "-o", "run.h5"], tmp_path,
                             code=SIGINT_AT_THIRD_RUN))
    assert code == 130, err
    assert (tmp_path / "run.h5").read_bytes() == complete
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("ssk: error:")]
    assert len(lines) == 1 and "written to run.partial.h5" in lines[0] and "run.h5 is untouched" in lines[0], err
    part = A.load(tmp_path / "run.partial.h5", A.Run)
    assert not part.complete and part.next_run == 2


def test_the_partial_name_never_replaces_something_else(tmp_path):
    from ssk_cli.cli.common import partial_output

    out = tmp_path / "run.h5"
    assert partial_output(str(out)) == str(tmp_path / "run.partial.h5")
    (tmp_path / "run.partial.h5").write_bytes(b"the user's own file")        # not a partial run of ours
    assert partial_output(str(out)) == str(tmp_path / "run.partial.2.h5")
    assert partial_output("-") is None and partial_output(None) is None
    assert partial_output("/dev/null") is None                              # a device: nothing beside it


def test_a_new_folder_of_a_killed_export_is_removed_by_the_next(tmp_path):
    """A SIGKILLed folder export leaves ``.NAME.ssk<pid>-XXXX.tmpdir``; the next write there
    removes it (its pid no longer runs) and leaves other folders alone."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".bag.ssk{pid}-abcd.tmpdir"
    stale.mkdir()
    (stale / "half.db3").write_bytes(b"half")
    mine = tmp_path / f".bag.ssk{os.getpid()}-abcd.tmpdir"     # a live writer's: kept
    mine.mkdir()
    files.write_new_folder(tmp_path / "bag", {"a.json": b"{}"})
    assert contents(tmp_path) == sorted([mine.name, "bag"]) and contents(tmp_path / "bag") == ["a.json"]
