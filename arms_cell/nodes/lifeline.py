"""A node started by the ``cell`` launcher ends when the launcher does, whatever ended it.

The launcher starts each node in a session of its own (a Ctrl-C at the terminal reaches the
launcher alone, which then stops the nodes in order), so neither its death nor a closed
terminal's SIGHUP reaches them. It therefore names itself in the nodes' environment
(``ARMS_CELL_LAUNCHER_PID``), and each node watches that process from a thread blocked on a
Linux pidfd (``os.pidfd_open``: woken when the process ends, no polling; elsewhere the thread
checks every POLL_S). When the launcher is gone, ``on_gone`` is called once, from that thread.
The launcher and every node also unblock the stop signals at their start
(:func:`accept_stop_signals`).
"""

from __future__ import annotations

import os
import select
import signal
import threading
import time
from collections.abc import Callable

LAUNCHER_PID_ENV = "ARMS_CELL_LAUNCHER_PID"
#: The launcher's own ROS node (arms_cell.nodes.launch_monitor), which hears the sim's status.
LAUNCHER_NODE = "cell_launcher"
#: The signals that stop a node (and the launcher) cleanly.
STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
POLL_S = 0.5  # where pidfds do not exist: how often the launcher is looked for


def accept_stop_signals() -> None:
    """Unblock the stop signals in this thread (the main one), and so in the processes it starts.
    A blocked signal mask is inherited across fork and exec: a Ray worker blocks SIGINT, so
    under ``sweep`` a launcher and its nodes never got the SIGINT that stops them cleanly, and
    were killed after STOP_TIMEOUT (their bags cut short)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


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
