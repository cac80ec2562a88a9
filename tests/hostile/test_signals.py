"""Signals to ssk and its workers together — what ``timeout``, ``kill -- -PGID`` and container
stops send — end every command with workers promptly, with no process of its group left (no
zombie), no temporary file or folder, and the exit status of the signal (130, 143).

Real subprocesses in their own session (process group), real signals to the whole group. The
deterministic cases replace the work of one job by a long sleep and the others by instant
results, so one worker is idle, waiting for work, when the signal comes: the moment that hung
``multiprocessing.Pool`` (its idle worker dies holding the task queue's lock, and
``Pool.terminate`` waits for that lock forever: 2 of 4 tries of ``ssk reach``'s 3-D table).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import PROGRESS_LINE, ROOT

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="POSIX signals and /proc")

#: seconds within which a signalled command must be gone, workers and all
PROMPT = 5.0
SIGNALS = [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
SIGNAL_IDS = ["SIGINT", "SIGTERM"]


def group_members(pgid: int) -> list[tuple[int, str]]:
    """(pid, state) of every process in process group ``pgid`` (from /proc; 'Z' = zombie)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid:
                found.append((int(entry.name), fields[0]))
    return found


def start(args, cwd: Path, code: str | None = None, env: dict | None = None) -> subprocess.Popen:
    """``ssk ARGS`` (or ``python -c CODE ARGS``) in a new session: its own process group."""
    (cwd / "tmp").mkdir(exist_ok=True)
    env = dict(os.environ, SSK_CACHE=str(cwd / "cache"), PYTHONPATH=str(ROOT), SSK_PROGRESS_INTERVAL="60",
               TMPDIR=str(cwd / "tmp"), **(env or {}))
    env.pop("SSK_DEBUG", None)
    command = [sys.executable, "-c", code, *map(str, args)] if code else [sys.executable, "-m", "ssk_cli",
                                                                           *map(str, args)]
    return subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)


def wait_for_group(proc: subprocess.Popen, size: int, timeout: float = 120) -> None:
    """Wait until ``proc``'s group has ``size`` live processes (it and its workers)."""
    deadline = time.monotonic() + timeout
    while len([p for p in group_members(proc.pid) if p[1] != "Z"]) < size:
        if proc.poll() is not None or time.monotonic() > deadline:
            kill_group(proc.pid)
            out, err = proc.communicate()
            pytest.fail(f"the command did not start its workers (exit {proc.returncode}): {err.decode()}")
        time.sleep(0.05)


def kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def signal_group(proc: subprocess.Popen, sig: int) -> tuple[int, str, float]:
    """Send ``sig`` to the whole group; (exit status, stderr, seconds until it and every worker
    were gone). Fails when anything of the group outlives :data:`PROMPT` seconds."""
    sent = time.monotonic()
    os.killpg(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=PROMPT)
    except subprocess.TimeoutExpired:
        members = group_members(proc.pid)
        kill_group(proc.pid)
        proc.communicate()
        pytest.fail(f"not gone {PROMPT} s after {signal.Signals(sig).name} to its group: {members}")
    while group_members(proc.pid) and time.monotonic() - sent < PROMPT:
        time.sleep(0.02)
    took = time.monotonic() - sent
    left = group_members(proc.pid)
    if left:
        kill_group(proc.pid)
        pytest.fail(f"processes of the group outlived the command (state Z = zombie): {left}")
    return proc.returncode, err.decode(errors="replace"), took


def error_lines(err: str) -> list[str]:
    return [ln for ln in err.strip().splitlines() if ln.strip() and not PROGRESS_LINE.match(ln)]


def leftovers(folder: Path) -> list[str]:
    """What ssk left in ``folder``: temporary files, outputs (``out*``), and anything in the
    $TMPDIR it was given (``folder/tmp``: the bag's scratch folders would be there)."""
    mine = [p.name for p in folder.rglob("*") if ".tmp" in p.name or p.name.startswith("out")]
    return sorted(mine + [p.name for p in (folder / "tmp").iterdir()])


#: ssk whose workers' first job sleeps (its worker stays busy) while the others return at once
#: (their worker then waits idle for work); ssk's arguments follow
STALLED_JOB = """
import sys, time
import numpy as np
from ssk_cli import workers
real_map = workers.process_map
def stalled(item):
    k, job = item
    if k == 0:
        time.sleep(600)
    return np.zeros(len(job[0]), dtype=bool)
def stalled_map(task, jobs, count, *args, **kwargs):
    return real_map(stalled, list(enumerate(jobs)), count, *args, **kwargs)
workers.process_map = stalled_map
sys.argv = ["ssk", *sys.argv[1:]]
from ssk_cli.cli import main
main()
"""


@pytest.mark.parametrize("sig, code, word", SIGNALS, ids=SIGNAL_IDS)
def test_reach_with_an_idle_worker_stops_on_a_group_signal(tmp_path, sig, code, word):
    """The slab map's pool: one worker busy, the other idle (the moment Pool hung at)."""
    proc = start(["reach", "--no-cache", "--resolution", "0.05",
                  "--workers", "2", "-o", "out.h5"], tmp_path, code=STALLED_JOB)
    wait_for_group(proc, 3)
    time.sleep(1.0)                          # the quick jobs are done: one worker waits for work
    returncode, err, took = signal_group(proc, sig)
    assert returncode == code, err
    assert error_lines(err) == [f"ssk: error: {word}; no output was written"], err
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("sig, code, word", SIGNALS, ids=SIGNAL_IDS)
def test_the_3d_reach_table_with_an_idle_worker_stops_on_a_group_signal(tmp_path, sig, code, word):
    """The 3-D table's pool (``cover --coverage 3d`` with an empty cache computes it)."""
    from ssk_cli import artifacts as A
    from tests.unit.test_cover import make_poses, make_wall, polyline

    wall = make_wall("plane", length=2.0, height=1.5)
    A.save(make_poses(wall, [polyline([(0.5, 0.8), (1.1, 0.8)])]), tmp_path / "poses.h5")
    proc = start(["cover", "poses.h5", "--coverage", "3d",
                  "-o", "out.h5"], tmp_path, code=STALLED_JOB)
    wait_for_group(proc, 3)
    time.sleep(1.0)
    returncode, err, took = signal_group(proc, sig)
    assert returncode == code, err
    assert error_lines(err) == [f"ssk: error: {word}; no output was written"], err
    assert leftovers(tmp_path) == []
    assert not list((tmp_path / "cache").rglob("*.h5"))          # nothing half-made was cached


@pytest.mark.parametrize("sig, code, word", SIGNALS, ids=SIGNAL_IDS)
def test_reach_stops_on_a_group_signal_while_both_workers_compute(tmp_path, sig, code, word):
    proc = start(["reach", "--no-cache", "--resolution", "0.02", "--workers", "2", "-o", "out.h5"], tmp_path)
    wait_for_group(proc, 3)
    time.sleep(0.5)
    returncode, err, took = signal_group(proc, sig)
    assert returncode == code, err
    assert error_lines(err) == [f"ssk: error: {word}; no output was written"], err
    assert leftovers(tmp_path) == []


@pytest.fixture()
def plan_folder(tmp_path):
    from ssk_cli import artifacts as A
    from tests.unit.test_sim_resume import two_base_plan

    A.save(two_base_plan(), tmp_path / "plan.h5")
    return tmp_path


@pytest.mark.parametrize("sig, code, word", SIGNALS, ids=SIGNAL_IDS)
def test_simulate_with_workers_stops_on_a_group_signal(plan_folder, sig, code, word):
    proc = start(["simulate", "plan.h5", "--workers", "2", "--no-check", "-o", "out.h5"], plan_folder)
    wait_for_group(proc, 3)
    time.sleep(1.0)
    returncode, err, took = signal_group(proc, sig)
    assert returncode == code, err
    lines = error_lines(err)
    assert len(lines) == 1 and lines[0].startswith(f"ssk: error: {word}"), err
    assert "resume with --from-run" in lines[0]
    assert not (plan_folder / "out.h5").exists()                 # never a partial run over -o
    assert not [p for p in plan_folder.iterdir() if ".tmp" in p.name]


#: ``workers.thread_map`` over 200 pieces of 0.2 s on 2 threads (20 s of work), as the surface's
#: fits and Delaunay slabs run; prints 'started' once the threads work
THREADS = """
import sys, time
from ssk_cli import workers
def piece(k):
    if k == 0:
        print("started", flush=True)
    time.sleep(0.2)
    return k
try:
    workers.thread_map(piece, range(200), 2)
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_threads_stop_at_ctrl_c_after_the_running_pieces():
    """Ctrl-C in the main thread: the queued pieces are cancelled, the two running ones finish
    (threads cannot be killed): gone in well under a second, not after the 20 s of work."""
    proc = subprocess.Popen([sys.executable, "-c", THREADS], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)), start_new_session=True)
    assert proc.stdout.readline().strip() == b"started"
    time.sleep(0.5)
    returncode, err, took = signal_group(proc, signal.SIGINT)
    assert returncode == 130, err
    assert took < 1.5, f"{took:.2f} s"


def test_workers_keep_order_and_pass_errors_on():
    from ssk_cli import workers
    from ssk_cli.errors import ReachError

    assert workers.process_map(_square, range(7), 3) == [k * k for k in range(7)]
    assert workers.process_map(_square, [], 3) == []
    with pytest.raises(ReachError, match="no reach for 3"):
        workers.process_map(_fail_at_3, range(6), 2)
    assert workers.thread_map(_square, range(5), 2) == [0, 1, 4, 9, 16]


def _square(k):
    return k * k


def _fail_at_3(k):
    from ssk_cli.errors import ReachError

    if k == 3:
        raise ReachError("no reach for 3")
    return k


def _kill_self(k):
    if k == 1:
        os.kill(os.getpid(), int(os.environ.get("SSK_TEST_SIGNAL", signal.SIGKILL)))
        time.sleep(5)
    return k


@pytest.mark.parametrize("sig, raised", [(signal.SIGKILL, "SskError"), (signal.SIGTERM, "WorkersInterrupted")])
def test_a_worker_killed_alone_stops_the_work(monkeypatch, sig, raised):
    """A worker killed by SIGKILL (out of memory) is an error naming it; by a stop signal, an
    interruption with that signal's number — never a hang waiting for its result."""
    from ssk_cli import workers
    from ssk_cli.errors import SskError

    monkeypatch.setenv("SSK_TEST_SIGNAL", str(int(sig)))
    started = time.monotonic()
    with pytest.raises((SskError, workers.WorkersInterrupted)) as info:
        workers.process_map(_kill_self, range(4), 2)
    assert type(info.value).__name__ == raised
    if raised == "SskError":
        assert "SIGKILL" in str(info.value)
    else:
        assert info.value.signum == signal.SIGTERM and workers.signal_of(info.value) == signal.SIGTERM
    assert time.monotonic() - started < PROMPT


#: a parent that starts 2 workers on long jobs, prints their pids, then waits: the test SIGKILLs
#: the parent alone and the workers must leave by themselves
ORPHANS = """
import os, sys, time
from ssk_cli import workers
with workers.Workers(time.sleep, 2) as pool:
    print(" ".join(str(p.pid) for p in pool._procs), flush=True)
    list(pool.imap([600, 600]))
"""


def test_workers_leave_when_their_parent_is_killed():
    proc = subprocess.Popen([sys.executable, "-c", ORPHANS], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)), start_new_session=True)
    pids = [int(p) for p in proc.stdout.readline().split()]
    assert len(pids) == 2
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + PROMPT
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = [p for p in pids if Path(f"/proc/{p}").exists() and
                 (Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z")]
    if alive:
        kill_group(proc.pid)
    assert not alive, "workers outlived their SIGKILLed parent"


#: the scenario that hangs ``multiprocessing.Pool`` every time (2 of 2 runs of the same script
#: with ``Pool(2)`` and ``map_async`` instead of Workers hung past 20 s, after its ``with`` block
#: had left): a Python SIGTERM handler in the parent, workers dying of SIGTERM while one of them
#: waits for work, by a group signal or one by one
POOL_SCENARIO = """
import os, signal, sys, threading, time
from ssk_cli import workers
class Terminated(KeyboardInterrupt):
    pass
def on_sigterm(signum, frame):
    raise Terminated()
def job(k):
    if k == 0:
        time.sleep(60)
    return k
signal.signal(signal.SIGTERM, on_sigterm)
try:
    with workers.Workers(job, 2) as pool:
        if sys.argv[1] == "group":
            threading.Timer(1.0, os.killpg, (0, signal.SIGTERM)).start()
        else:
            threading.Timer(1.0, lambda: [os.kill(p.pid, signal.SIGTERM) for p in pool._procs]).start()
        list(pool.imap([0, 1]))
except KeyboardInterrupt as exc:
    print(type(exc).__name__, getattr(exc, "signum", signal.SIGTERM), flush=True)
"""


@pytest.mark.parametrize("how", ["group", "workers"])
def test_the_scenario_that_hangs_a_pool_ends_at_once(how):
    proc = subprocess.Popen([sys.executable, "-c", POOL_SCENARIO, how], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)), start_new_session=True)
    try:
        out, err = proc.communicate(timeout=PROMPT + 1.0)
    except subprocess.TimeoutExpired:
        kill_group(proc.pid)
        proc.communicate()
        pytest.fail("workers hung as multiprocessing.Pool does")
    assert proc.returncode == 0, err.decode()
    name = "Terminated" if how == "group" else "WorkersInterrupted"
    assert out.decode().split() == [name, str(int(signal.SIGTERM))]
    assert group_members(proc.pid) == []
