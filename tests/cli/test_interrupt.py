"""An interrupted command (Ctrl-C = SIGINT, or SIGTERM) leaves no output, no temporary file and
no worker process behind, says so in one line, and never touches an existing output file.

Real subprocesses and real signals: ``ssk reach`` at a fine resolution (minutes of work, two
worker processes) is interrupted once its workers run; the write itself is interrupted by a
SIGTERM the process sends itself from inside the atomic write.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="POSIX signals and /proc")

EXISTING = b"an earlier artifact, byte for byte"


def children(pid: int) -> list[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def start(args, cwd: Path, code: str | None = None) -> subprocess.Popen:
    env = dict(os.environ, SSK_CACHE=str(cwd / "cache"), PYTHONPATH=str(ROOT))
    env.pop("SSK_DEBUG", None)
    command = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "ssk_cli", *args]
    return subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)  # its own process group: survivors can be found


def finish(proc: subprocess.Popen) -> tuple[int, str]:
    """Wait for ``proc``; fail (after killing its group) if it or a worker of it outlives it."""
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        kill_group(proc.pid)
        proc.communicate()
        pytest.fail("the interrupted command did not stop within 30 s")
    try:
        os.killpg(proc.pid, 0)
    except ProcessLookupError:
        pass
    else:
        kill_group(proc.pid)
        pytest.fail("a worker process outlived the interrupted command")
    return proc.returncode, err.decode(errors="replace")


def wait_for_workers(proc: subprocess.Popen, count: int = 2, timeout: float = 60) -> None:
    """Wait until ``proc`` has ``count`` child processes; fail (killing its group) otherwise."""
    deadline = time.monotonic() + timeout
    while len(children(proc.pid)) < count:
        if proc.poll() is not None or time.monotonic() > deadline:
            kill_group(proc.pid)
            pytest.fail(f"the command did not start its workers: {proc.communicate()[1].decode()}")
        time.sleep(0.05)


def interrupt_reach(folder: Path, sig: int) -> tuple[int, str]:
    """Start a long ``ssk reach -o out.h5`` (2 workers) and send ``sig`` once its workers run."""
    proc = start(["reach", "--resolution", "0.02", "--no-cache", "--workers", "2", "-o", "out.h5"], folder)
    wait_for_workers(proc)
    time.sleep(0.2)
    proc.send_signal(sig)  # to the main process only, as `kill PID` does
    return finish(proc)


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != "cache")


@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated")], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_interrupted_reach_leaves_no_file(tmp_path, sig, code, word, existing):
    if existing:
        (tmp_path / "out.h5").write_bytes(EXISTING)
    returncode, err = interrupt_reach(tmp_path, sig)
    assert returncode == code, err
    lines = err.strip().splitlines()
    assert lines == [f"ssk: error: {word}; no output was written"], err
    if existing:
        assert leftovers(tmp_path) == ["out.h5"] and (tmp_path / "out.h5").read_bytes() == EXISTING
    else:
        assert leftovers(tmp_path) == []  # neither out.h5 nor .out.h5.*.tmp


#: an `ssk` whose atomic write sends SIGTERM to its own process right after writing the
#: temporary file (before the rename): the worst moment for a kill
TERM_DURING_WRITE = """
import os, signal, sys
real_fsync = os.fsync
def fsync_then_terminated(fd):
    real_fsync(fd)
    assert any(n.startswith(".out.h5.") for n in os.listdir(".")), "the temporary file exists now"
    os.kill(os.getpid(), signal.SIGTERM)
os.fsync = fsync_then_terminated
sys.argv = ["ssk", *sys.argv[1:]]
from ssk_cli.cli import main
main()
"""


@pytest.mark.parametrize("existing", [False, True], ids=["new", "existing"])
def test_sigterm_during_the_write_leaves_no_temporary_file(tmp_path, existing):
    (tmp_path / "a.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm" '
                                    'viewBox="0 0 10 10"><path d="M 1 1 L 9 9" stroke="#000"/></svg>')
    if existing:
        (tmp_path / "out.h5").write_bytes(EXISTING)
    returncode, err = finish(start(["strokes", "a.svg", "-o", "out.h5"], tmp_path, code=TERM_DURING_WRITE))
    assert returncode == 143, err
    assert err.strip().splitlines() == ["ssk: error: terminated; no output was written"], err
    assert leftovers(tmp_path) == (["a.svg", "out.h5"] if existing else ["a.svg"])
    if existing:
        assert (tmp_path / "out.h5").read_bytes() == EXISTING


def test_sigterm_handler_does_not_outlive_the_command():
    """In-process use (tests, notebooks): after a command, SIGTERM has its old handler again."""
    from typer.testing import CliRunner

    from ssk_cli.cli import app

    before = signal.getsignal(signal.SIGTERM)
    result = CliRunner().invoke(app, ["info", "--help"])
    assert result.exit_code == 0
    assert signal.getsignal(signal.SIGTERM) is before
