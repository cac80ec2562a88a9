"""How the CLI shows long work: a rich bar on a terminal, else plain lines now and then
(:func:`progress_reporter`, the reporter of :mod:`ssk_cli.progress`). Part of the CLI's plumbing
(``cli.common`` re-exports it)."""

from __future__ import annotations

import os
import sys
from typing import Any

from .. import progress


def progress_reporter():
    """The reporter of long work: a bar on a terminal (rich), else plain lines at most every
    ``$SSK_PROGRESS_INTERVAL`` seconds (default 5) for work past that long."""
    if sys.stderr.isatty():
        return _BarReporter()
    try:
        every = float(os.environ.get("SSK_PROGRESS_INTERVAL", "5"))
    except ValueError:
        every = 5.0
    return progress.LineReporter(sys.stderr, delay=every, interval=every)


class _BarReporter:
    """rich progress bars on stderr, one per open task (nested tasks indented)."""

    def __init__(self):
        self._bar = None
        self._ids: dict[int, Any] = {}

    def started(self, tasks):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        if self._bar is None:
            self._bar = Progress(TextColumn("ssk: {task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                                 console=Console(stderr=True), transient=True)
            self._bar.start()
        inner = tasks[-1]
        label = "  " * (len(tasks) - 1) + inner.label
        self._ids[id(inner)] = self._bar.add_task(label, total=inner.total, completed=inner.done)

    def updated(self, tasks):
        inner = tasks[-1]
        if self._bar is not None and id(inner) in self._ids:
            label = "  " * (len(tasks) - 1) + inner.label + (f" [{inner.note}]" if inner.note else "")
            self._bar.update(self._ids[id(inner)], completed=inner.done, total=inner.total, description=label)

    def finished(self, tasks):
        inner = tasks[-1]
        if self._bar is not None and id(inner) in self._ids:
            self._bar.remove_task(self._ids.pop(id(inner)))
        if len(tasks) == 1 and self._bar is not None:
            self._bar.stop()
            self._bar = None
