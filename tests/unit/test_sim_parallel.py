"""Pieces of a simulation run in worker processes come back in execution order, the same for
any number of workers, and an interrupt hands back the finished prefix."""

import os

import numpy as np
import pytest

from ssk_cli.sim.parallel import Interrupted, run_ordered


def _piece(job):
    """Work that depends on the job alone (seeded), and says which process did it."""
    k, seed = job
    rng = np.random.default_rng(seed)
    return k, float(rng.normal(size=1000).sum()), os.getpid()


def test_results_are_in_job_order_and_do_not_depend_on_the_worker_count():
    jobs = [(k, 100 + k) for k in range(7)]
    one = run_ordered(_piece, jobs, workers=1)
    two = run_ordered(_piece, jobs, workers=2)
    assert [r[0] for r in two] == list(range(7))
    assert [r[:2] for r in one] == [r[:2] for r in two]
    assert {r[2] for r in one} == {os.getpid()}
    assert os.getpid() not in {r[2] for r in two}            # the pieces ran in other processes


def _stop_at_three(job):
    if job == 3:
        raise KeyboardInterrupt
    return job * 10


def test_an_interrupt_in_process_keeps_the_finished_prefix():
    seen = []
    with pytest.raises(Interrupted) as info:
        run_ordered(_stop_at_three, range(6), workers=1, progress=seen.append)
    assert info.value.done == [0, 10, 20]
    assert seen == [1, 2, 3]


def _hand_over(job):
    if job == 2:
        raise Interrupted(["half of piece 2"])
    return job


def test_a_piece_may_hand_over_what_it_finished_before_the_interrupt():
    with pytest.raises(Interrupted) as info:
        run_ordered(_hand_over, range(4), workers=1)
    assert info.value.done == [0, 1] and info.value.partial == ["half of piece 2"]


def _fail(job):
    if job == 1:
        raise ValueError("bad piece")
    return job


def test_a_worker_error_reaches_the_caller():
    with pytest.raises(ValueError, match="bad piece"):
        run_ordered(_fail, range(4), workers=2)
