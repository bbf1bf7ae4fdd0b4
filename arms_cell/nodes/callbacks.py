"""Running an executor's ready callbacks, every one, not one per call as ``spin_once`` does."""

from __future__ import annotations

from rclpy.executors import Executor, TimeoutException


def run_ready_callbacks(executor: Executor, first_wait: float = 0.0) -> int:
    """Wait up to ``first_wait`` s for a ready callback, then run it and every other one ready
    (a callback's exception is raised), until a look finds none; how many ran. A node that
    reads a topic this way after its publisher exited gets that publisher's last messages, all
    of them.

    rclpy's executor yields at most one callback per entity from each wait, and a wait with a
    zero timeout ends its round with TimeoutException however much is still queued: so the
    rounds go on until one runs nothing.
    """
    ran, wait = 0, first_wait
    while True:
        ran_before = ran
        try:
            while True:
                handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=wait)
                handler()
                handler.result()
                ran, wait = ran + 1, 0.0
        except TimeoutException:
            if ran == ran_before:
                return ran
