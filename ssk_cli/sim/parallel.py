"""Independent pieces of a simulation run in worker processes, results kept in execution order.

Each piece (a base visit, or a part of one) starts from the state the plan gives it, so its
result depends on the piece alone: the stitched run is the same for any number of workers.
"""

from __future__ import annotations

import signal
from typing import Callable, Sequence


class Interrupted(Exception):
    """A Ctrl-C (or SIGTERM) during :func:`run_ordered`: ``done`` holds the results of the
    pieces finished before it, a contiguous prefix of the jobs in order, and ``partial`` what
    the interrupted in-process piece left (None from worker processes, whose unfinished pieces
    are dropped)."""

    def __init__(self, done: list, partial=None, signum: int = signal.SIGINT):
        super().__init__("interrupted")
        self.done = done
        self.partial = partial
        self.signum = signum


def run_ordered(task: Callable, jobs: Sequence, workers: int = 1, progress: Callable | None = None) -> list:
    """``[task(job) for job in jobs]``, in ``workers`` processes when above 1
    (:class:`ssk_cli.workers.Workers`: they stop with the command on any signal, to it or to its
    process group). ``progress(k)`` is called in the parent with the number of finished jobs.

    A KeyboardInterrupt (Ctrl-C; the CLI turns SIGTERM into one too; a worker killed by a stop
    signal raises one) stops the work and raises :class:`Interrupted` with the finished prefix;
    in-process, a task may raise Interrupted itself to hand over what it finished (its ``done``
    becomes the ``partial`` of the outer one).
    """
    from .. import workers as worker_processes

    workers = max(1, int(workers))
    jobs = list(jobs)
    if workers == 1 or len(jobs) <= 1 or worker_processes.in_worker():
        done = []
        for job in jobs:
            try:
                done.append(task(job))
            except Interrupted as inner:
                raise Interrupted(done, inner.done, inner.signum) from None
            except KeyboardInterrupt as exc:
                raise Interrupted(done, None, _signum(exc)) from None
            if progress is not None:
                progress(len(done))
        return done
    results: list = []
    pool = None
    try:
        with worker_processes.Workers(task, min(workers, len(jobs))) as pool:
            for result in pool.imap(jobs):
                results.append(result)
                if progress is not None:
                    progress(len(results))
    except KeyboardInterrupt as exc:
        if pool is not None:                     # pieces finished just after the prefix count too
            while len(results) in pool.received:
                results.append(pool.received.pop(len(results)))
        raise Interrupted(results, None, _signum(exc)) from None
    return results


def _signum(exc: BaseException) -> int:
    """SIGTERM for the CLI's SIGTERM-as-KeyboardInterrupt (or a worker killed by it), else SIGINT."""
    from .. import workers as worker_processes

    return worker_processes.signal_of(exc)
