"""Progress of long work: the core says how far it is, whoever listens shows it.

The core calls :func:`task` (a context manager) or :func:`iterate` around its long loops; both
cost nothing when nobody listens (the default: the core prints nothing). The CLI installs a
reporter with :func:`set_reporter` — :class:`LineReporter` writes plain lines, at most one every
few seconds and only for work that has already taken a few seconds (logs, ``make``, CI);
``ssk_cli.cli.progress_bar`` shows a bar on a terminal. Nested tasks are shown as
``map › unwrap``.

A reporter has three methods, each given the stack of open :class:`Task` s (outermost first):
``started(tasks)``, ``updated(tasks)``, ``finished(tasks)`` (the finishing task is still last).
"""

from __future__ import annotations

import functools
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Protocol, TextIO, TypeVar

T = TypeVar("T")


@dataclass
class Task:
    """One piece of long work: ``done`` of ``total`` (None = unknown) ``unit``; ``note`` says
    what it does now. Times are seconds of :func:`time.monotonic`."""

    label: str
    total: int | None = None
    unit: str = "steps"
    done: int = 0
    note: str = ""
    started: float = field(default_factory=time.monotonic)
    stopped: bool = False       # ended by an error or an interrupt, not done

    def advance(self, count: int = 1, note: str | None = None) -> None:
        """``count`` more units done (and optionally what it does now)."""
        self.update(self.done + count, note)

    def update(self, done: int, note: str | None = None) -> None:
        """Set the units done (and optionally what it does now)."""
        self.done = int(done)
        if note is not None:
            self.note = note
        _notify("updated")

    def eta(self, now: float) -> float | None:
        """Seconds left at the mean rate so far (None while unknown)."""
        if not self.total or self.done <= 0 or self.done >= self.total:
            return None
        return (now - self.started) * (self.total - self.done) / self.done


class Reporter(Protocol):
    def started(self, tasks: list[Task]) -> None: ...
    def updated(self, tasks: list[Task]) -> None: ...
    def finished(self, tasks: list[Task]) -> None: ...


_STACK: list[Task] = []
_REPORTER: list[Reporter | None] = [None]
_LOCK = threading.RLock()


def set_reporter(reporter: Reporter | None) -> Reporter | None:
    """Install ``reporter`` (None = silent); returns the previous one."""
    with _LOCK:
        previous, _REPORTER[0] = _REPORTER[0], reporter
    return previous


def _notify(event: str) -> None:
    reporter = _REPORTER[0]
    if reporter is not None and _STACK:
        with _LOCK:
            getattr(reporter, event)(list(_STACK))


@contextmanager
def task(label: str, total: int | None = None, unit: str = "steps") -> Iterator[Task]:
    """Open a :class:`Task` for the ``with`` block; report its start and end."""
    clock = getattr(_REPORTER[0], "clock", None) or time.monotonic
    item = Task(label, None if total is None else int(total), unit, started=clock())
    _STACK.append(item)
    try:
        _notify("started")
        yield item
    except BaseException:
        item.stopped = True
        raise
    finally:
        _notify("finished")
        _STACK.remove(item)


def iterate(items: Iterable[T], label: str, total: int | None = None, unit: str = "steps") -> Iterator[T]:
    """Yield ``items`` inside a task that advances by one per item (``total``: len(items) if known)."""
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    with task(label, total, unit) as item:
        for value in items:
            yield value
            item.advance()


def timed(label: str):
    """Decorator: run the function inside a task of unknown length called ``label`` (the plain
    reporter then says it is still working, and for how long, every few seconds)."""
    def wrap(func):
        @functools.wraps(func)
        def inner(*args, **kwargs):
            with task(label):
                return func(*args, **kwargs)
        return inner
    return wrap


def note(text: str) -> None:
    """Say what the innermost open task does now (nothing when no task is open)."""
    if _STACK:
        _STACK[-1].note = text
        _notify("updated")


def describe(tasks: list[Task], now: float) -> str:
    """One plain line for the innermost of ``tasks``: 'a › b: 3/10 runs (30 %), 12 s so far, ETA 28 s'."""
    inner = tasks[-1]
    text = " › ".join(t.label for t in tasks) + ": "
    parts = []
    if inner.total and inner.unit.startswith("%"):      # a percentage: '32 % of the path'
        parts.append(f"{inner.done} {inner.unit}")
    elif inner.total:
        parts.append(f"{inner.done}/{inner.total} {inner.unit} ({100.0 * inner.done / inner.total:.0f} %)")
    elif inner.done:
        parts.append(f"{inner.done} {inner.unit}")
    if inner.note:
        parts.append(inner.note)
    parts.append(f"{format_seconds(now - inner.started)} so far")
    text += ", ".join(parts)
    eta = inner.eta(now)
    if eta is not None:
        text += f", ETA {format_seconds(eta)}"
    return text


def format_seconds(seconds: float) -> str:
    """'7 s', '2 min 05 s', '1 h 02 min'."""
    s = int(round(max(seconds, 0.0)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class LineReporter:
    """Plain progress lines on ``stream`` (not a terminal): nothing during the first ``delay``
    seconds of the outermost task, then at most one line every ``interval`` seconds, and a last
    'done' line for each task that printed. With ``ticker`` a background thread also prints while
    the work sits in one long call (an LSCM solve, a process pool) and reports nothing."""

    def __init__(self, stream: TextIO, *, delay: float = 5.0, interval: float = 5.0, prefix: str = "ssk: ",
                 clock: Callable[[], float] = time.monotonic, ticker: bool = True):
        self.stream, self.delay, self.interval, self.prefix, self.clock = stream, delay, interval, prefix, clock
        self._last = -float("inf")
        self._printed: set[int] = set()
        self._tasks: list[Task] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._ticker = ticker

    def started(self, tasks: list[Task]) -> None:
        self._tasks = tasks
        if len(tasks) == 1 and self._ticker and self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._tick, name="ssk-progress", daemon=True)
            self._thread.start()

    def updated(self, tasks: list[Task]) -> None:
        self._tasks = tasks
        self._maybe_print()

    def finished(self, tasks: list[Task]) -> None:
        inner = tasks[-1]
        if id(inner) in self._printed:
            self._printed.discard(id(inner))
            took = format_seconds(self.clock() - inner.started)
            count = "" if not inner.total else f"{inner.done} {inner.unit} " if inner.unit.startswith("%") \
                else f"{inner.done}/{inner.total} {inner.unit} "
            word = "stopped" if inner.stopped else "done"
            self._write(f"{' › '.join(t.label for t in tasks)}: {word}, {count}in {took}")
        self._tasks = tasks[:-1]
        if len(tasks) == 1:
            self._stop.set()
            self._thread = None

    def _maybe_print(self) -> None:
        tasks = self._tasks
        if not tasks:
            return
        inner, now = tasks[-1], self.clock()
        if inner.total and inner.done >= inner.total:   # its 'done' line follows
            return
        if now - tasks[0].started < self.delay or now - self._last < self.interval:
            return
        self._last = now
        self._printed.update(id(t) for t in tasks)
        self._write(describe(tasks, now))

    def _tick(self) -> None:
        while not self._stop.wait(min(self.interval, 1.0)):
            with _LOCK:
                self._maybe_print()

    def _write(self, line: str) -> None:
        try:
            self.stream.write(self.prefix + line + "\n")
            self.stream.flush()
        except (OSError, ValueError):  # a closed stderr must not stop the work
            pass
