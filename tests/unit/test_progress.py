"""Progress reporting: silent by default; plain lines with done/total and ETA, rate-limited."""

from __future__ import annotations

import io

import pytest

from ssk_cli import progress as P


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def lines():
    clock, out = Clock(), io.StringIO()
    previous = P.set_reporter(P.LineReporter(out, delay=5.0, interval=5.0, clock=clock, ticker=False))
    yield clock, out
    P.set_reporter(previous)


def test_silent_without_a_reporter():
    previous = P.set_reporter(None)
    try:
        assert list(P.iterate(range(3), "x")) == [0, 1, 2]     # nothing to print to, nothing breaks
    finally:
        P.set_reporter(previous)


def test_short_work_prints_nothing(lines):
    clock, out = lines
    with P.task("quick", total=10, unit="runs") as t:
        for _ in range(10):
            clock.now += 0.4                       # 4 s in all: below the 5 s delay
            t.advance()
    assert out.getvalue() == ""


def test_long_work_prints_done_total_and_eta_at_most_every_interval(lines):
    clock, out = lines
    with P.task("simulate", total=100, unit="runs") as t:
        for _ in range(100):
            clock.now += 0.5                       # 50 s in all
            t.advance()
    text = out.getvalue().splitlines()
    # first line after 5 s, then one per 5 s (at 5, 10, ..., 45 s) and the closing line
    assert len(text) == 10, text
    assert text[0] == "ssk: simulate: 10/100 runs (10 %), 5 s so far, ETA 45 s"
    assert text[1].startswith("ssk: simulate: 20/100 runs (20 %), 10 s so far, ETA 40 s")
    assert text[-1] == "ssk: simulate: done, 100/100 runs in 50 s"


def test_nested_tasks_and_notes(lines):
    clock, out = lines
    with P.task("map"):
        with P.task("unwrap"):
            clock.now += 6
            P.note("LSCM solve")
        with P.task("place", total=4, unit="strokes") as t:
            clock.now += 6
            t.advance(3)
    text = out.getvalue().splitlines()
    assert text[0] == "ssk: map › unwrap: LSCM solve, 6 s so far"
    assert text[1] == "ssk: map › unwrap: done, in 6 s"
    assert text[2] == "ssk: map › place: 3/4 strokes (75 %), 6 s so far, ETA 2 s"


def test_timed_decorator_wraps_a_call(lines):
    clock, out = lines

    @P.timed("mesh the cloud")
    def work(x):
        clock.now += 7
        P.note("smoothing")
        return x * 2

    assert work(21) == 42
    assert out.getvalue().splitlines() == ["ssk: mesh the cloud: smoothing, 7 s so far",
                                           "ssk: mesh the cloud: done, in 7 s"]


def test_ticker_reports_while_one_call_blocks():
    import threading
    import time

    out = io.StringIO()
    previous = P.set_reporter(P.LineReporter(out, delay=0.2, interval=0.2))
    try:
        release = threading.Event()
        with P.task("solve"):
            release.wait(1.3)                      # no update at all from the work itself
    finally:
        P.set_reporter(previous)
    text = out.getvalue().splitlines()
    assert 2 <= len(text) <= 8, text
    assert text[0].startswith("ssk: solve: ") and text[-1].startswith("ssk: solve: done")
    time.sleep(0.05)
    assert not any(t.name == "ssk-progress" and t.is_alive() for t in threading.enumerate())


def test_format_seconds():
    assert P.format_seconds(7.4) == "7 s"
    assert P.format_seconds(125) == "2 min 05 s"
    assert P.format_seconds(3720) == "1 h 02 min"


def test_a_task_ended_by_an_error_says_stopped_not_done(lines):
    clock, out = lines
    with pytest.raises(KeyboardInterrupt):
        with P.task("simulate", total=10, unit="runs") as t:
            clock.now += 6
            t.advance(4)
            raise KeyboardInterrupt
    assert out.getvalue().splitlines()[-1] == "ssk: simulate: stopped, 4/10 runs in 6 s"


def test_progress_lines_are_told_apart_from_error_lines(lines):
    """tests.conftest.PROGRESS_LINE (how the one-line-error checks skip progress) matches what
    the reporter writes, and no error line."""
    from tests.conftest import PROGRESS_LINE

    clock, out = lines
    with pytest.raises(ValueError):
        with P.task("map"):
            with P.task("place", total=9, unit="strokes") as t:
                for _ in range(4):
                    clock.now += 3
                    t.advance(note="clipping")
                raise ValueError
    text = out.getvalue().splitlines()
    assert len(text) >= 3 and all(PROGRESS_LINE.match(line) for line in text), text
    assert not PROGRESS_LINE.match("ssk: error: place: 3/9 strokes, 12 s so far")
