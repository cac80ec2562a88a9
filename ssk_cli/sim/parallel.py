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


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # the parent alone answers Ctrl-C


def run_ordered(task: Callable, jobs: Sequence, workers: int = 1, progress: Callable | None = None) -> list:
    """``[task(job) for job in jobs]``, in ``workers`` processes when above 1 (fork where
    available). ``progress(k)`` is called in the parent with the number of finished jobs.

    A KeyboardInterrupt (Ctrl-C; the CLI turns SIGTERM into one too) stops the work and raises
    :class:`Interrupted` with the finished prefix; in-process, a task may raise Interrupted
    itself to hand over what it finished (its ``done`` becomes the ``partial`` of the outer one).
    """
    import multiprocessing as mp

    workers = max(1, int(workers))
    jobs = list(jobs)
    if workers == 1 or len(jobs) <= 1 or mp.current_process().daemon:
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
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    pool = mp.get_context(method).Pool(min(workers, len(jobs)), initializer=_ignore_sigint)
    results, pending = [], []
    try:
        pending = [pool.apply_async(task, (job,)) for job in jobs]
        for k, res in enumerate(pending):
            results.append(res.get())
            if progress is not None:
                progress(k + 1)
        pool.close()
    except KeyboardInterrupt as exc:
        while len(results) < len(pending) and pending[len(results)].ready() and \
                pending[len(results)].successful():
            results.append(pending[len(results)].get())
        pool.terminate()
        pool.join()
        raise Interrupted(results, None, _signum(exc)) from None
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
    return results


def _signum(exc: BaseException) -> int:
    """SIGTERM for the CLI's SIGTERM-as-KeyboardInterrupt, else SIGINT."""
    return signal.SIGTERM if type(exc).__name__ == "_Terminated" else signal.SIGINT
