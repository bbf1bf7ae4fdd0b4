"""Waiting in the tests: for an observable condition, with a deadline, never for a fixed time.

A test that needs something to happen (a process to be ready, a file to appear, a message to
arrive) polls for that very thing; when the deadline passes, the AssertionError says what was
awaited, so a slow machine only makes a test slower, and a broken one fails with a reason.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")

#: What was awaited, for the error message: a text, or a function giving it at the deadline
#: (to include, say, a process's log as it is then).
Description = str | Callable[[], str]


def _timed_out(what: Description, timeout: float) -> AssertionError:
    text = what() if callable(what) else what
    return AssertionError(f"timed out after {timeout:g} s waiting for {text}")


def _poll(predicate: Callable[[], T], pause: Callable[[float], Any], timeout: float, what: Description,
          interval: float) -> T:
    """Check ``predicate`` until it returns a true value (returned), calling ``pause(seconds)``
    between the checks; AssertionError naming ``what`` once ``timeout`` seconds have passed."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise _timed_out(what, timeout)
        pause(min(interval, remaining))  # the polling interval, bounded by the deadline


def wait_until(predicate: Callable[[], T], timeout: float, what: Description,
               interval: float = 0.02) -> T:
    """Poll ``predicate`` every ``interval`` seconds until it returns a true value, and return it.

    Raises AssertionError naming ``what`` once ``timeout`` seconds have passed without it (the
    predicate may itself raise, e.g. when the process it waits on has exited).
    """
    return _poll(predicate, time.sleep, timeout, what, interval)


def spin_until(executor: Any, predicate: Callable[[], T], timeout: float, what: Description,
               interval: float = 0.05) -> T:
    """As :func:`wait_until`, spinning the rclpy ``executor`` (its callbacks may make the
    predicate true) instead of sleeping between the checks."""
    return _poll(predicate, lambda seconds: executor.spin_once(timeout_sec=seconds), timeout, what, interval)
