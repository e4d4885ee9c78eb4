"""Where a long job is: one line on stderr, rewritten in place, only on a terminal and only once the job has
taken a few seconds (a short run, a pipe or a log file gets nothing).

    with Progress(simulated("thesis-depth-60ft", 400.0)) as progress:
        for each step: progress.update(t)        # cheap: a clock read until the next line is due

`describe(done, elapsed)` makes the text: simulated() for a run (simulated time, real-time factor, time
left); a sweep could pass its own (runs done, runs per second). close() (or leaving the with block) wipes
the line, so what the command prints next starts at the left margin.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Callable, TextIO

SHOW_AFTER = 3.0   # s of wall time before the first line: "a run that takes more than a few seconds"
EVERY = 0.5        # s between two rewrites of the line
_CLEAR_TO_END = "\033[K"


class Progress:
    def __init__(self, describe: Callable[[float, float], str], stream: TextIO | None = None,
                 show_after: float = SHOW_AFTER):
        self._stream = stream if stream is not None else sys.stderr
        self._describe = describe
        try:
            self._terminal = self._stream.isatty()
        except (AttributeError, ValueError):   # no isatty, or a closed stream
            self._terminal = False
        self._start = time.monotonic()
        self._due = self._start + show_after
        self._shown = False

    def update(self, done: float) -> None:
        if not self._terminal:
            return
        now = time.monotonic()
        if now < self._due:
            return
        self._due = now + EVERY
        self._write("\r" + self._describe(done, now - self._start) + _CLEAR_TO_END)
        self._shown = True

    def close(self) -> None:
        if self._shown:
            self._write("\r" + _CLEAR_TO_END)
            self._shown = False

    def _write(self, text: str) -> None:
        try:
            self._stream.write(text)
            self._stream.flush()
        except (OSError, ValueError):   # the terminal went away: the job goes on without its line
            self._terminal = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def simulated(label: str, total: float) -> Callable[[float, float], str]:
    """describe() for a run of `total` s simulated: 't of total s simulated, Nx real time, time left'."""
    def describe(t: float, elapsed: float) -> str:
        factor = t / elapsed if elapsed > 0 else 0.0
        left = (total - t) / factor if factor > 0 else math.inf
        return (f"{label}: {t:.0f} s of {total:.0f} s simulated, {factor:.0f}x real time, "
                f"{duration(left)} left")
    return describe


def duration(seconds: float) -> str:
    """'1 h 05 min', '3 min 20 s', '12 s'; '?' when unknown."""
    if not math.isfinite(seconds):
        return "?"
    s = max(0, round(seconds))
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    if s >= 60:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s} s"
