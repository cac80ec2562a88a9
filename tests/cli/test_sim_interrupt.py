"""Ctrl-C during `ssk simulate -o FILE`: exit 130 and FILE.partial.h5 (beside FILE, never over it) holds the runs finished before it,
marked complete = false with the row to resume from; `--from-run` then draws the rest.

Real subprocesses and real signals: in-process, the command sends SIGINT to itself as the
third run begins (so runs 0 and 1 are finished); with worker processes, the test sends it once
the workers run.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import PROGRESS_LINE

from ssk_cli import artifacts as A
from tests.cli.test_interrupt import finish, kill_group, start, wait_for_workers
from tests.unit.test_sim_resume import two_base_plan

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="POSIX signals and /proc")

#: `ssk` that interrupts itself (SIGINT, as Ctrl-C does) when the third run's stroke is prepared
SIGINT_AT_THIRD_RUN = """
import os, signal, sys
from ssk_cli.sim import posture
real = posture.posture_path
calls = []
def counting(*args, **kwargs):
    calls.append(1)
    if len(calls) == 3:
        os.kill(os.getpid(), signal.SIGINT)
    return real(*args, **kwargs)
posture.posture_path = counting
sys.argv = ["ssk", *sys.argv[1:]]
from ssk_cli.cli import main
main()
"""


def rows_of(run: A.Run) -> set:
    seq = run.plan.sequence
    return {int(np.flatnonzero((seq[:, 1] <= i) & (seq[:, 2] >= i))[0]) for i in run.ink_point}


@pytest.fixture()
def plan_file(tmp_path):
    A.save(two_base_plan(), tmp_path / "plan.h5")
    return tmp_path


def test_ctrl_c_keeps_the_finished_runs_and_from_run_draws_the_rest(plan_file):
    proc = start(["simulate", "plan.h5", "--workers", "1", "--speed", "0.1", "-o", "run.h5"], plan_file,
                 code=SIGINT_AT_THIRD_RUN)
    code, err = finish(proc)
    assert code == 130, err
    lines = [ln for ln in err.strip().splitlines() if not PROGRESS_LINE.match(ln)]   # progress lines aside
    assert len(lines) == 1 and "resume with --from-run 2" in lines[0] and "complete = false" in lines[0], err
    assert not (plan_file / "run.h5").exists()             # the partial goes beside -o, never over it
    part = A.load(plan_file / "run.partial.h5")
    assert not part.complete and part.first_run == 0 and part.next_run == 2
    assert rows_of(part) == {0, 1} and part.contact_ratio > 0.99
    proc = start(["simulate", "plan.h5", "--from-run", str(part.next_run), "-o", "rest.h5"], plan_file)
    code, err = finish_slowly(proc)
    assert code == 0, err
    rest = A.load(plan_file / "rest.h5")
    assert rest.complete and rest.first_run == 2 and rest.next_run == 4 and rows_of(rest) == {2, 3}


def finish_slowly(proc, timeout: float = 600):
    try:
        _, err = proc.communicate(timeout=timeout)
    except Exception:
        kill_group(proc.pid)
        raise
    return proc.returncode, err.decode(errors="replace")


def test_ctrl_c_with_workers_stops_them_and_writes_an_incomplete_run(plan_file):
    proc = start(["simulate", "plan.h5", "--workers", "2", "-o", "run.h5"], plan_file)
    wait_for_workers(proc, 2, timeout=120)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    code, err = finish(proc)                 # fails if a worker outlives the command
    assert code == 130, err
    assert not (plan_file / "run.h5").exists()
    if "before any run was finished" in err:               # nothing finished: nothing written
        assert not (plan_file / "run.partial.h5").exists()
        return
    part = A.load(plan_file / "run.partial.h5")
    assert not part.complete and part.next_run == 2
    assert rows_of(part) == set(range(part.next_run))
    assert not [n for n in os.listdir(plan_file) if n.endswith(".tmp")]
