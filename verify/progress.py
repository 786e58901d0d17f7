"""Progress of long work on stderr: one line per update, with the rate and an estimate of the time left.

Each update is a whole line (no carriage returns), so a log redirected to a file stays readable; a line is
written once ``every`` seconds have passed since the last one (or the start), and at the last item unless the
whole work took less than ``every`` seconds."""

from __future__ import annotations

import contextlib
import time

_stream = None


def stream():
    """Where long work inside a command reports (the command's stderr), or None (in a report's workers, in a
    user's program): set by :func:`reporting`."""
    return _stream


@contextlib.contextmanager
def reporting(to):
    """Long work started inside this block writes its progress lines to ``to``."""
    global _stream
    old, _stream = _stream, to
    try:
        yield
    finally:
        _stream = old


def duration(seconds: float) -> str:
    """``seconds`` as "42 s", "3 min 05 s" or "1 h 02 min"."""
    s = int(round(max(seconds, 0.0)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """``done`` of ``total`` items of ``unit`` finished, written to ``stream`` as they finish.

    Parameters
    ----------
    total : int
        The items the work has (an upper bound where it may stop early: the estimate is then an upper bound too,
        and says so with ``bound=True``).
    unit : str
        What an item is, plural ("samples", "scenarios").
    stream : file-like or None
        Where the lines go (stderr); None writes nothing.
    every : float, optional
        The least time between two lines [s] (0: a line per update).
    done : int, optional
        Items already finished before this run (a resumed sweep): they count in ``done`` but not in the rate.
    bound : bool, optional
        ``total`` is an upper bound (the line says "at most").
    """

    def __init__(self, total: int, unit: str, stream, every: float = 2.0, done: int = 0, bound: bool = False):
        self.total, self.unit, self.stream, self.every, self.bound = total, unit, stream, every, bound
        self.done = self.start_done = done
        self.t0 = self.last = time.perf_counter()
        self.printed = False

    def line(self, note: str = "") -> str:
        """The current line: "k/N unit, rate, time so far, about T left[; note]"."""
        head = f"{self.done} of at most {self.total} {self.unit}" if self.bound else \
            f"{self.done}/{self.total} {self.unit}"
        pace = self.pace()
        return head + (f", {pace}" if pace else "") + (f"; {note}" if note else "")

    def pace(self) -> str:
        """"rate, time so far, about T left" ("" before the first item of this run)."""
        elapsed = time.perf_counter() - self.t0
        new = self.done - self.start_done
        if new <= 0 or elapsed <= 0:
            return ""
        rate = new / elapsed
        left = max(self.total - self.done, 0) / rate
        speed = f"{rate:.3g} {self.unit}/s" if rate >= 1 else f"{elapsed / new:.3g} s per {self.unit.rstrip('s')}"
        when = "done" if self.done >= self.total else f"{'at most ' if self.bound else 'about '}{duration(left)} left"
        return f"{speed}, {duration(elapsed)} so far, {when}"

    def update(self, n: int = 1, note: str = "") -> None:
        """``n`` more items finished; writes a line if ``every`` seconds have passed, or at the last item."""
        self.done += n
        now = time.perf_counter()
        if self.stream is None:
            return
        quick = not self.printed and now - self.t0 < self.every   # work this short needs no progress line
        if now - self.last >= self.every or (self.done >= self.total and not quick):
            print(self.line(note), file=self.stream, flush=True)
            self.last, self.printed = now, True
