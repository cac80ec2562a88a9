"""Worker processes and threads that stop when the command stops.

Every use of several processes or threads in ssk goes through here (``reach``, the 3-D reach
table, ``simulate``'s pieces, the surface's threads), so that a signal — Ctrl-C, SIGTERM to ssk
alone, or to ssk and its workers together as ``timeout``, ``kill -- -PGID`` and container
stops send it — ends the whole command within a second or two, leaving no zombie.

Why not ``multiprocessing.Pool``: its workers share one task queue guarded by a lock; a worker
killed while it waits on that queue (a SIGTERM to the process group kills idle workers too)
dies holding the lock, and ``Pool.terminate`` then waits on it forever (measured: 2 of 4 group
SIGTERMs late in ``ssk reach``'s 3-D table hung; workers left as zombies).

:class:`Workers` instead gives each worker process its own pipe (no lock is shared):

* workers ignore SIGINT (the parent answers Ctrl-C) and die the default way on SIGTERM;
* each worker watches its parent and leaves (``os._exit``) within ~0.2 s once the parent is
  gone (SIGKILL of the parent alone, an out-of-memory kill);
* the parent waits on the pipes and the workers' sentinels together; on an exception in the
  parent (KeyboardInterrupt, the CLI's SIGTERM, an error) every worker is sent SIGTERM, joined
  with a timeout, then SIGKILLed and reaped;
* a worker that dies of SIGINT/SIGTERM/SIGHUP while the parent was not told (someone signalled
  the group, or the worker alone) raises :class:`WorkersInterrupted`, a KeyboardInterrupt with
  that signal's number: the command stops as if it had been signalled itself; a worker that
  dies otherwise (SIGKILL, a crash) is an :class:`~ssk_cli.errors.SskError` naming how.

:func:`thread_map` is the threads' counterpart: on an exception (Ctrl-C) the queued pieces are
cancelled and only the running ones are waited for (threads cannot be killed; each piece is a
chunk of a second or less).
"""

from __future__ import annotations

import os
import signal
import threading
import time
from typing import Callable, Iterable, Iterator, Sequence

from .errors import SskError

#: seconds a worker is given to die after SIGTERM before it is SIGKILLed
TERMINATE_GRACE = 1.0
#: how often (s) a worker checks that its parent still runs
PARENT_POLL = 0.2
#: seconds the parent waits, after a worker died of a signal, for that signal to reach it too
SIGNAL_GRACE = 0.3
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class WorkersInterrupted(KeyboardInterrupt):
    """A worker died of SIGINT, SIGTERM or SIGHUP: the command is being stopped (``signum``)."""

    def __init__(self, signum: int):
        super().__init__(f"a worker process was stopped by {signal.Signals(signum).name}")
        self.signum = int(signum)


def signal_of(exc: BaseException) -> int:
    """The signal a KeyboardInterrupt stands for: its ``signum`` if it has one (the CLI's
    SIGTERM and :class:`WorkersInterrupted` do), else SIGINT."""
    signum = getattr(exc, "signum", None)
    if signum is None and type(exc).__name__ == "_Terminated":
        signum = signal.SIGTERM
    return int(signum) if signum is not None else int(signal.SIGINT)


def in_worker() -> bool:
    """True inside a worker process (which may not start workers of its own: it runs inline)."""
    import multiprocessing as mp

    return bool(mp.current_process().daemon)


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL)
        if os.getppid() != parent:
            os._exit(1)


def _worker_main(task: Callable, conn, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)        # the parent alone answers Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)       # die at once, holding nothing
    threading.Thread(target=_watch_parent, args=(parent,), name="ssk-parent-watch", daemon=True).start()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            os._exit(0)
        if message is None:
            return
        k, job = message
        try:
            reply = (k, True, task(job))
        except BaseException as exc:  # handed to the parent, which re-raises it
            reply = (k, False, exc)
        try:
            conn.send(reply)
        except (EOFError, OSError):
            os._exit(0)
        except Exception as exc:  # an unpicklable result or exception
            conn.send((k, False, RuntimeError(f"{type(exc).__name__} while returning a result: {exc}")))


class Workers:
    """``count`` worker processes running ``task`` (a module-level function) on jobs sent to
    them; use as a context manager::

        with Workers(task, 2) as pool:
            for result in pool.imap(jobs):      # results in the order of the jobs
                ...

    Leaving the block normally stops the workers; leaving it by an exception terminates them
    (SIGTERM, join within :data:`TERMINATE_GRACE`, SIGKILL) before the exception goes on.
    """

    def __init__(self, task: Callable, count: int):
        import multiprocessing as mp

        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        ctx = mp.get_context(method)
        self._procs, self._conns = [], []
        #: results received but not yet handed out, by job index
        self.received: dict[int, object] = {}
        try:
            for _ in range(max(1, int(count))):
                mine, theirs = ctx.Pipe(duplex=True)
                proc = ctx.Process(target=_worker_main, args=(task, theirs, os.getpid()), daemon=True,
                                   name="ssk-worker")
                proc.start()
                theirs.close()
                self._procs.append(proc)
                self._conns.append(mine)
        except BaseException:
            self.terminate()
            raise

    def __enter__(self) -> "Workers":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.terminate()

    # ---- work ------------------------------------------------------------------------------
    def imap(self, jobs: Sequence) -> Iterator:
        """Each job's result, in the jobs' order, as soon as it and all before it are done; a
        job's exception is raised here (the block's exit then terminates the workers)."""
        from multiprocessing.connection import wait

        jobs = list(jobs)
        idle = list(range(len(self._procs)))
        busy: dict[int, int] = {}                        # worker -> job index
        sent = handed = 0
        while handed < len(jobs):
            while idle and sent < len(jobs):
                w = idle.pop()
                try:
                    self._conns[w].send((sent, jobs[sent]))
                except (OSError, ValueError):            # it died while idle
                    self._died(w)
                busy[w] = sent
                sent += 1
            if handed in self.received:
                result = self.received.pop(handed)
                handed += 1
                yield result
                continue
            watched = {self._conns[w]: w for w in busy}
            watched.update({self._procs[w].sentinel: w for w in busy})
            for ready in wait(list(watched)):
                w = watched[ready]
                if w not in busy:                        # its pipe and its sentinel both woke us
                    continue
                reply = None
                try:
                    if self._conns[w].poll():            # a result first, even from a worker that died since
                        reply = self._conns[w].recv()
                except (EOFError, OSError):
                    pass
                if reply is None:
                    self._died(w)
                k, ok, value = reply
                del busy[w]
                idle.append(w)
                if not ok:
                    raise value
                self.received[k] = value

    def _died(self, w: int) -> None:
        proc = self._procs[w]
        proc.join(TERMINATE_GRACE)
        code = proc.exitcode
        if code is not None and code < 0 and -code in _STOP_SIGNALS:
            time.sleep(SIGNAL_GRACE)          # a signal to the whole group reaches the parent now
            raise WorkersInterrupted(-code)
        how = f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 else f"exit status {code}"
        hint = " (out of memory? try fewer --workers)" if code == -signal.SIGKILL else ""
        raise SskError(f"a worker process died ({how}){hint}; rerun the command")

    # ---- stopping --------------------------------------------------------------------------
    def close(self) -> None:
        """Tell the workers to stop and reap them (terminate any that do not stop in time)."""
        for conn, proc in zip(self._conns, self._procs):
            if proc.is_alive():
                try:
                    conn.send(None)
                except (OSError, ValueError):
                    pass
        deadline = time.monotonic() + 5.0
        for proc in self._procs:
            proc.join(max(0.0, deadline - time.monotonic()))
        self.terminate()

    def terminate(self) -> None:
        """SIGTERM every worker still alive, join them within :data:`TERMINATE_GRACE`, SIGKILL
        what is left; no zombie stays."""
        for proc in self._procs:
            if proc.exitcode is None:
                try:
                    proc.terminate()
                except (OSError, ValueError, AttributeError):
                    pass
        deadline = time.monotonic() + TERMINATE_GRACE
        for proc in self._procs:
            try:
                proc.join(max(0.0, deadline - time.monotonic()))
                if proc.exitcode is None:
                    proc.kill()
                    proc.join(TERMINATE_GRACE)
            except (OSError, ValueError, AssertionError):
                pass
        for conn in self._conns:
            try:
                conn.close()
            except OSError:
                pass


def process_map(task: Callable, jobs: Iterable, workers: int, label: str | None = None,
                unit: str = "jobs") -> list:
    """``[task(job) for job in jobs]`` in ``min(workers, len(jobs))`` :class:`Workers` (inline
    when that is 1 or inside a worker), reported as progress task ``label`` when given."""
    from . import progress

    jobs = list(jobs)
    count = min(max(1, int(workers)), len(jobs))
    if count <= 1 or in_worker():
        results = (task(job) for job in jobs)
        return list(progress.iterate(results, label, len(jobs), unit) if label else results)
    with Workers(task, count) as pool:
        results = pool.imap(jobs)
        return list(progress.iterate(results, label, len(jobs), unit) if label else results)


def can_fork() -> bool:
    """Whether worker processes can be forked here (they then inherit this process's memory)."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()


def forked_map(task: Callable, jobs: Iterable, workers: int, shared: dict, **values) -> list:
    """:func:`process_map` of ``task`` over ``jobs`` whose arguments too big to send are read
    from the module dict ``shared`` (``values`` put there before the workers fork, cleared
    after): the jobs run inline where processes cannot be forked, since a spawned worker would
    find ``shared`` empty."""
    shared.update(values)
    try:
        return process_map(task, jobs, workers if can_fork() else 1)
    finally:
        shared.clear()


def thread_map(fn: Callable, items: Iterable, workers: int) -> list:
    """``[fn(x) for x in items]`` on ``workers`` threads (in one when that is 1); on an
    exception (the first error of a piece, Ctrl-C) pieces not yet started are cancelled and the
    running ones waited for, then the exception goes on."""
    from concurrent.futures import ThreadPoolExecutor

    items = list(items)
    workers = min(max(1, int(workers)), len(items))
    if workers <= 1:
        return [fn(x) for x in items]
    pool = ThreadPoolExecutor(workers)
    try:
        return list(pool.map(fn, items))
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True)
