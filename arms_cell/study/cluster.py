"""Ray for a study: a local Ray started for the sweep (or an existing cluster), and the runs
as Ray tasks, at most one per free slot so that a run's wall-clock limit counts from its start.

Ray does the scheduling, the workers and the placement on the cluster's machines; this module
only keeps the number of runs in flight, gives each graph run a free ROS domain, enforces the
timeout (cancel, then kill the worker), and stops cleanly on Ctrl-C.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from arms_cell.study.outcome import ERROR_TAIL, RunStatus, outcome
from arms_cell.study.plan import RunPlan
from arms_cell.study.results import run_dir

#: ROS domains of graph runs, one per run in flight; the test suite's fixed domains are 60-99.
GRAPH_DOMAINS = range(20, 60)
CANCEL_GRACE = 45.0  # s a cancelled graph run gets to stop its launcher and nodes before its worker is killed
POLL = 0.25  # s between checks of the runs in flight
#: The environment of a local Ray: no usage statistics sent anywhere; workers at the normal
#: priority (Ray renices them to 15, which loses every core to the other load of a shared machine).
LOCAL_RAY_ENVIRONMENT = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_worker_niceness": "0"}


@dataclass(frozen=True)
class RayOptions:
    """Where the runs go: ``address`` None for a local Ray; ``workers`` runs at once (None: as
    many as the CPUs allow); ``cpus_per_run`` Ray CPUs each run reserves."""

    address: str | None = None
    workers: int | None = None
    cpus_per_run: float = 1.0


class RaySession:
    """``ray.init`` for the sweep and ``ray.shutdown`` after it; a Ray the caller already
    initialised is used as it is and left running. A local Ray gets no dashboard, no usage
    statistics and its session files in a temporary folder (removed after)."""

    def __init__(self, options: RayOptions) -> None:
        self.options = options
        self.owned = False
        self.temp_dir: str | None = None

    def __enter__(self) -> RaySession:
        import ray

        if ray.is_initialized():
            return self
        self.owned = True
        if self.options.address is None:
            os.environ.update(LOCAL_RAY_ENVIRONMENT)
            self.temp_dir = tempfile.mkdtemp(prefix="arms_cell_ray_")
            cpus = (math.ceil(self.options.workers * self.options.cpus_per_run) if self.options.workers
                    else os.cpu_count() or 1)
            ray.init(num_cpus=cpus, include_dashboard=False, _temp_dir=self.temp_dir, _node_ip_address="127.0.0.1",
                     log_to_driver=False, logging_level="warning")
        else:
            ray.init(address=self.options.address, log_to_driver=False, logging_level="warning")
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        if self.owned:
            import ray

            ray.shutdown()
            if self.temp_dir is not None:
                shutil.rmtree(self.temp_dir, ignore_errors=True)

    def slots(self) -> int:
        """Runs in flight at once: ``workers``, else the cluster's CPUs over ``cpus_per_run``."""
        import ray

        if self.options.workers:
            return self.options.workers
        return max(1, int(ray.cluster_resources().get("CPU", 1) // self.options.cpus_per_run))


@dataclass
class InFlight:
    """A submitted run: its plan, slot, submission time, when it was cancelled and whether
    for its timeout (already reported) rather than for Ctrl-C."""

    plan: RunPlan
    slot: int
    submitted: float
    cancelled: float | None = None
    timed_out: bool = False


def _failure(status: RunStatus, error: str, wall: float) -> dict:
    """The result of a run that returned none (timed out, its worker died)."""
    return {**outcome(status, None, None, error[-ERROR_TAIL:], wall), "host": None, "pid": None}


def run_plans(plans: list[RunPlan], out: Path, session: RaySession, timeout_s: float,
              on_result: Callable[[RunPlan, dict], None], on_start: Callable[[RunPlan], None] = lambda plan: None,
              execute: Callable[[RunPlan, str, int | None], dict] | None = None) -> bool:
    """Run ``plans`` as Ray tasks; ``on_result`` gets each run's result (with
    ``driver_wall_time_s``, submission to result) as it ends. Returns False when Ctrl-C
    stopped the sweep (the runs in flight were cancelled and are not reported), else True.
    ``execute`` runs one plan in a worker (default :func:`arms_cell.study.execute.execute_run`,
    imported here only: the driver itself loads no simulation)."""
    import ray

    if execute is None:
        from arms_cell.study.execute import execute_run as execute

    # A fresh worker process for every run (max_calls=1): PyBullet keeps the memory of every visual
    # shape it made until its process ends (the camera's tissue meshes, ~2 GB a camera run), so
    # runs that shared a worker would pile it up until Ray's memory monitor killed one.
    remote = ray.remote(num_cpus=session.options.cpus_per_run, max_retries=0, max_calls=1)(execute)
    slots = session.slots()
    if any(plan.runner == "graph" for plan in plans):
        slots = min(slots, len(GRAPH_DOMAINS))
    pending, free = deque(plans), list(range(slots))
    flying: dict[Any, InFlight] = {}

    def submit() -> None:
        while pending and free:
            plan, slot = pending.popleft(), free.pop(0)
            domain = GRAPH_DOMAINS[slot] if plan.runner == "graph" else None
            flying[remote.remote(plan, str(run_dir(out, plan.key).resolve()), domain)] = InFlight(
                plan, slot, time.perf_counter())
            on_start(plan)

    def collect(wait: float) -> None:
        ready, _ = ray.wait(list(flying), num_returns=len(flying), timeout=wait, fetch_local=True)
        for ref in ready:
            run = flying.pop(ref)
            free.append(run.slot)
            wall = time.perf_counter() - run.submitted
            try:
                result = ray.get(ref)
            except ray.exceptions.RayError as exc:  # cancelled by us, or the task's worker died
                if run.cancelled is not None:
                    continue
                result = _failure(RunStatus.ERROR, f"{type(exc).__name__}: {exc}", wall)
            if not run.timed_out:
                on_result(run.plan, {**result, "driver_wall_time_s": wall})

    def cancel(run: InFlight, ref: Any, now: float) -> None:
        """A cell in its worker is killed with it; a graph run's task is interrupted, so that it
        stops its launcher (killed with the worker only after CANCEL_GRACE)."""
        run.cancelled = now
        ray.cancel(ref, force=run.plan.runner != "graph")

    try:
        while pending or flying:
            submit()
            collect(POLL)
            now = time.perf_counter()
            for ref, run in list(flying.items()):
                if run.cancelled is None and now - run.submitted > timeout_s:
                    run.timed_out = True
                    on_result(run.plan, {**_failure(RunStatus.TIMEOUT, f"no end after {timeout_s:g} s of wall time",
                                                    now - run.submitted), "driver_wall_time_s": now - run.submitted})
                    cancel(run, ref, now)
                elif run.cancelled is not None and now - run.cancelled > CANCEL_GRACE:
                    ray.cancel(ref, force=True)
        return True
    except KeyboardInterrupt:
        _stop(flying, cancel, collect)
        return False


def _stop(flying: dict[Any, InFlight], cancel: Callable[[InFlight, Any, float], None],
          collect: Callable[[float], None]) -> None:
    """Cancel every run in flight, let them stop within CANCEL_GRACE (a second Ctrl-C: at
    once), then kill the workers of those left."""
    import ray

    now = time.perf_counter()
    for ref, run in list(flying.items()):
        if run.cancelled is None:
            cancel(run, ref, now)
    try:
        deadline = now + CANCEL_GRACE
        while flying and time.perf_counter() < deadline:
            collect(POLL)
    except KeyboardInterrupt:
        pass
    for ref in flying:
        ray.cancel(ref, force=True)
