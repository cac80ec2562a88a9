"""A simulation's pieces on a Dask distributed cluster (``ssk simulate --cluster ADDRESS``).

Why Dask and not Ray: ``dask.distributed`` is a pure-Python pip install (no daemon, no native
object store), a scheduler address (``tcp://host:8786``) is all a user names, and
``LocalCluster`` starts real worker processes on one machine, so the same code runs on a laptop,
in the tests and on a cluster. Our tasks are coarse (a piece is seconds to minutes of pybullet),
so Ray's lower per-task latency buys nothing here.

The pieces (:mod:`.pieces`) are independent: each starts from the state the plan gives it, so
the stitched run is the same on one core, on the local pool (:mod:`.parallel`) and on a
cluster. The plan and the shared configuration go to the workers once (``scatter``
broadcast); each piece is one task. A worker that dies loses the pieces it held: the scheduler
runs them again on another worker (``allowed_failures`` times at most), so a lost worker costs
the visit it was drawing, not the run. Results come back in execution order; ``progress(k)``
counts the finished pieces (any order), so the bar and its ETA cover the whole job.
"""

from __future__ import annotations

from typing import Callable, Sequence

from ..errors import SimulationError, UsageError

#: a piece whose workers died this many times fails (the scheduler's ``allowed-failures``,
#: Dask's default; set on the scheduler, e.g. DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES)
ALLOWED_FAILURES = 3
#: seconds to wait for the scheduler at ADDRESS
CONNECT_TIMEOUT = 30.0


def connect(address: str):
    """A ``distributed.Client`` for the scheduler at ``address`` (``tcp://host:port``);
    UsageError saying how to install dask or start a scheduler when it cannot."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - dask is a dependency
        raise UsageError("`cluster` needs dask.distributed: pip install 'distributed'") from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"no Dask scheduler answers at `cluster` {address} ({exc}); start one with "
                         f"`dask scheduler` and workers with `dask worker {address}`, or drop `cluster` to use the "
                         f"local cores") from None


def run_on_cluster(task: Callable, shared, jobs: Sequence, address, progress: Callable | None = None) -> list:
    """``[task(shared, job) for job in jobs]`` on the Dask cluster at ``address`` (an address
    string, or a ``distributed.Client``), in order. ``shared`` (the plan and configuration) is
    sent to every worker once. A lost worker's pieces are re-run elsewhere; a piece that fails
    (its own error, or ``ALLOWED_FAILURES`` lost workers) raises SimulationError naming it."""
    import uuid

    from distributed import as_completed

    from .parallel import Interrupted

    client = connect(address) if isinstance(address, str) else address
    futures = []
    try:
        common = client.scatter(shared, broadcast=True, hash=False)
        run_id = uuid.uuid4().hex[:8]
        futures = [client.submit(task, common, job, pure=False, key=f"ssk-piece-{k}-{run_id}")
                   for k, job in enumerate(jobs)]
        done = 0
        for fut in as_completed(futures, loop=client.loop):   # the client is no default (set_as_default=False)
            if fut.status == "error":
                k = futures.index(fut)
                raise SimulationError(f"piece {k} of the simulation failed on the cluster: {fut.exception()}; "
                                      f"its worker may have died {ALLOWED_FAILURES} times (out of memory?)")
            done += 1
            if progress is not None:
                progress(done)
        return [f.result() for f in futures]
    except KeyboardInterrupt:
        prefix = []
        for fut in futures:
            if fut.status != "finished":
                break
            prefix.append(fut.result())
        raise Interrupted(prefix) from None
    finally:
        for fut in futures:
            if fut.status == "pending":
                fut.cancel()
        if isinstance(address, str):
            client.close()
