"""The sweep's progress line: runs done, failed, running and an ETA."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

WIDTH = 30  # characters of the bar


def duration(seconds: float) -> str:
    """``3725`` -> ``1h02m``, ``125`` -> ``2m05s``, ``7`` -> ``7s``."""
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


class Progress:
    """Counts the runs of this sweep and draws a bar (redrawn in place on a terminal, one line
    per change elsewhere). The ETA is the remaining runs at the pace of those done so far."""

    def __init__(self, total: int, stream: TextIO = sys.stderr,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.total, self.stream, self.clock = total, stream, clock
        self.done = self.failed = self.running = 0
        self.start = clock()
        self.tty = stream.isatty()

    def line(self) -> str:
        """The bar, counts and ETA as text."""
        filled = WIDTH * self.done // max(self.total, 1)
        elapsed = self.clock() - self.start
        remaining = self.total - self.done
        eta = duration(elapsed / self.done * remaining) if self.done and remaining else ("-" if remaining else "0s")
        return (f"[{'#' * filled}{'.' * (WIDTH - filled)}] {self.done}/{self.total} done, {self.failed} failed, "
                f"{self.running} running, {duration(elapsed)} elapsed, ETA {eta}")

    def update(self, done: int = 0, failed: int = 0, running: int = 0) -> None:
        """Add to the counts and redraw."""
        self.done += done
        self.failed += failed
        self.running += running
        self.stream.write(("\r" + self.line() + " ") if self.tty else self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End the line on a terminal."""
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
