"""A node started by the ``cell`` launcher ends when the launcher does, whatever ended it.

The launcher starts each node in a session of its own (a Ctrl-C at the terminal reaches the
launcher alone, which then stops the nodes in order), so neither its death nor a closed
terminal's SIGHUP reaches them. It therefore names itself in the nodes' environment
(``ARMS_CELL_LAUNCHER_PID``), and each node watches that process from a thread blocked on a
Linux pidfd (``os.pidfd_open``: woken when the process ends, no polling; elsewhere the thread
checks every POLL_S). When the launcher is gone, ``on_gone`` is called once, from that thread.
"""

from __future__ import annotations

import os
import select
import threading
import time
from collections.abc import Callable

LAUNCHER_PID_ENV = "ARMS_CELL_LAUNCHER_PID"
POLL_S = 0.5  # where pidfds do not exist: how often the launcher is looked for


def launcher_pid() -> int | None:
    """The launcher's pid from the environment (None: not started by the launcher)."""
    value = os.environ.get(LAUNCHER_PID_ENV, "")
    return int(value) if value.isdigit() else None


def watch_launcher(on_gone: Callable[[], None]) -> threading.Thread | None:
    """Call ``on_gone`` (from a daemon thread) once the launcher has ended; None if this process
    was not started by the launcher."""
    pid = launcher_pid()
    if pid is None:
        return None
    thread = threading.Thread(target=_wait_then, args=(pid, on_gone), name="launcher-lifeline", daemon=True)
    thread.start()
    return thread


def _wait_then(pid: int, on_gone: Callable[[], None]) -> None:
    try:
        descriptor = os.pidfd_open(pid)
    except ProcessLookupError:  # already gone
        on_gone()
        return
    except (AttributeError, OSError):  # no pidfds here
        while _alive(pid):
            time.sleep(POLL_S)
        on_gone()
        return
    try:
        poller = select.poll()
        poller.register(descriptor, select.POLLIN)
        while not poller.poll():
            pass
    finally:
        os.close(descriptor)
    on_gone()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
