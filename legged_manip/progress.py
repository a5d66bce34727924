"""Progress on the console for the long commands (play, evaluate): counts that read right and a line with an ETA.

A :class:`Progress` prints at most one line every ``every_s`` seconds (and always for the last unit), e.g.
``pickup, policy: 120 of 400 steps (30 %), 41 s so far, ETA 96 s``; the caller says how much is done.
"""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["Progress", "count", "duration"]


def count(n: int, noun: str, plural: str = "") -> str:
    """``n`` and ``noun``, singular for 1 and plural otherwise (``noun + "s"`` unless ``plural`` is given):
    ``count(1, "world")`` is ``"1 world"``."""
    return f"{n:,} {noun if n == 1 else plural or noun + 's'}"


def duration(seconds: float) -> str:
    """A rounded duration for people: ``"45 s"``, ``"3 min 20 s"``, ``"2 h 05 min"``."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """One line every ``every_s`` seconds of wall time about ``total`` units of work: how many are done, the time
    so far and the time left, extrapolated from the rate so far (after the first unit, which may pay for
    compiles)."""

    def __init__(self, what: str, total: int, unit: str, every_s: float = 5.0, at_most: bool = False,
                 out: Callable[[str], None] | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        """Start the clock; ``what`` opens each line, ``unit`` is the singular noun of the work (``"step"``);
        ``at_most``: ``total`` is an upper bound (the work may end sooner), and the lines say so."""
        if total < 1:
            raise ValueError(f"Progress: total is {total}; it must be >= 1")
        self.what, self.total, self.unit, self.every_s, self.at_most = what, total, unit, every_s, at_most
        self.out = out or (lambda line: print(line, flush=True))
        self.clock = clock
        self.started = clock()
        self._first: tuple[float, int] | None = None
        self._last_print = self.started
        self._finished = False
        self.lines = 0
        """How many lines were printed."""

    def eta(self, done: int, now: float | None = None) -> float | None:
        """Seconds left at ``done`` units, from the rate since the first update; None until it is known."""
        now = self.clock() if now is None else now
        if self._first is None or done <= self._first[1]:
            return None
        t0, d0 = self._first
        return (now - t0) / (done - d0) * max(self.total - done, 0)

    def text(self, done: int, note: str = "", now: float | None = None) -> str:
        """The line for ``done`` units: ``<what>: <done> of <total> <units> (<pct> %), <elapsed> so far, ETA ...``."""
        now = self.clock() if now is None else now
        eta = self.eta(done, now)
        if done >= self.total:
            left = "done"
        elif eta is None:
            left = "ETA after the next update"
        else:
            left = f"at most {duration(eta)} left" if self.at_most else f"ETA {duration(eta)}"
        extra = f" | {note}" if note else ""
        of = "of at most" if self.at_most else "of"
        return (f"{self.what}: {done:,} {of} {count(self.total, self.unit)} ({100.0 * done / self.total:.0f} %), "
                f"{duration(now - self.started)} so far, {left}{extra}")

    def update(self, done: int, note: str | Callable[[], str] = "") -> bool:
        """Record that ``done`` units are finished; print the line when ``every_s`` passed since the last one or
        when all are done (once; nothing after that). Returns whether it printed. ``note`` may be a function, called
        only for a line that prints (what it reads, e.g. a count on the GPU, then costs nothing between lines)."""
        now = self.clock()
        if self._first is None:
            self._first = (now, done)
        final = done >= self.total
        if self._finished or (not final and now - self._last_print < self.every_s):
            return False
        self._last_print, self._finished = now, final
        self.out(self.text(done, note() if callable(note) else note, now))
        self.lines += 1
        return True
