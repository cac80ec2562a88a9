"""``simulate --cluster``: the pieces on a real Dask LocalCluster (separate worker processes,
started here) give the same run as one core; a worker killed mid-run costs its piece, re-run."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import distributed  # a dependency (pyproject.toml): simulate --cluster

from ssk_cli.sim.cluster import run_on_cluster
from ssk_cli.sim.run import simulate
from tests.unit.test_sim_resume import one_core_run, two_base_plan


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=40)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_the_run_on_a_local_cluster_equals_the_run_on_one_core(client, shared_artifact):
    plan = two_base_plan()
    one = one_core_run(shared_artifact)          # simulate(plan, perturb=0.01, seed=3, workers=1), shared
    seen = []
    far = simulate(plan, perturb=0.01, seed=3, cluster=client.scheduler.address, progress=seen.append)
    assert len(one.ink) > 50
    np.testing.assert_array_equal(one.ink, far.ink)
    np.testing.assert_array_equal(one.force_trace, far.force_trace)
    assert seen and seen[-1] == pytest.approx(1.0)


def _slow(shared, job):
    """Seeded work that takes a while, and says which process did it."""
    time.sleep(shared)
    return job, float(np.random.default_rng(job).normal(size=100).sum()), os.getpid()


def test_a_worker_killed_mid_run_costs_its_piece_which_is_run_again(client):
    pids = set(client.run(os.getpid).values())
    victim = sorted(pids)[0]
    jobs = list(range(6))
    killer = threading.Timer(0.8, lambda: os.kill(victim, signal.SIGKILL))
    killer.start()
    try:
        out = run_on_cluster(_slow, 1.0, jobs, client)
    finally:
        killer.cancel()
    want = [(k, float(np.random.default_rng(k).normal(size=100).sum())) for k in jobs]
    assert [r[:2] for r in out] == want
    assert victim not in {r[2] for r in out}             # what the dead worker held was drawn again elsewhere
