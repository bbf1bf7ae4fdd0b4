"""When each piece of information reaches the nodes that use it: the cell's timing model.

Both runners (in-process and the node graph) follow it, so they compute the same thing:

* a node answering the state of step k uses the supervisor's decision of step
  k - SUPERVISOR_DELAY (the supervisor works in parallel with the controllers);
* a camera frame taken at step j (the sim's snapshot of the intact links) is usable from step
  j + L on, L = camera latency / dt (image processing takes time; a real camera has latency);
* period k (t_k -> t_{k+1}) integrates the arms' commands answering the state of step
  k - d, d = ``sim.command_delay``: d = 0 is the zero-delay co-simulation, d = 1 the robot
  under KUKA's FRI (the client answers state k within the cycle, the robot applies it from
  the next cycle on); the periods before the first answer hold the arms (the brake law).

In the graph, messages travel on different topics, so a node holds each state until those
inputs have arrived; the delays keep the supervisor and the camera off the critical path
sim -> controllers -> sim of every control period. With d = 1 that path pipelines: the sim
integrates period k while the controllers answer state k, so a period costs the larger of
the two, not their sum.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Generic, TypeVar

import numpy as np

from arms_cell.config.cell import CellParams
from arms_cell.supervisor.segment_codec import SupervisorTick
from arms_cell.vision.camera import frame_index

T = TypeVar("T")

#: Periods between the supervisor's decision and its use by the controllers and the camera.
SUPERVISOR_DELAY = 2

class CameraSchedule:
    """Which steps carry a camera frame (step k when frame_index(k dt) moved on, and step 0),
    and from which step each frame is usable (``latency_steps`` later)."""

    def __init__(self, rate_hz: float, dt: float, latency_steps: int) -> None:
        self.rate_hz, self.dt, self.latency_steps = rate_hz, dt, latency_steps

    def due(self, step: int) -> bool:
        if step <= 0:
            return step == 0
        return frame_index(step * self.dt, self.rate_hz) > frame_index((step - 1) * self.dt, self.rate_hz)

    def last_usable(self, step: int) -> int | None:
        """The last frame step usable at ``step`` (<= step - latency), None if none yet."""
        j = step - self.latency_steps
        while j >= 0 and not self.due(j):
            j -= 1
        return j if j >= 0 else None


def camera_schedule(params: CellParams) -> CameraSchedule:
    """The schedule of the cell's parameters (camera.rate_hz, camera.latency, sim.control_period)."""
    dt = params.dt
    return CameraSchedule(params.camera.rate_hz, dt, int(round(params.camera.latency / dt)))


class StepHistory(Generic[T]):
    """Values by step, in arrival (= step) order, keeping the last ``keep`` of them."""

    def __init__(self, keep: int = 4096) -> None:
        self._values: OrderedDict[int, T] = OrderedDict()
        self.keep = keep
        self.latest_step = -(10**18)

    def add(self, step: int, value: T) -> None:
        self._values[step] = value
        self.latest_step = max(self.latest_step, step)
        while len(self._values) > self.keep:
            self._values.popitem(last=False)

    def has(self, step: int) -> bool:
        return step in self._values

    def get(self, step: int) -> T:
        return self._values[step]

    def at_or_before(self, step: int) -> tuple[int, T] | None:
        """The latest (step, value) with step <= ``step``."""
        for s in reversed(self._values):
            if s <= step:
                return s, self._values[s]
        return None


class GuideLineInbox:
    """The guide lines seen (an empty one is None), and which one is usable at a step."""

    def __init__(self, schedule: CameraSchedule) -> None:
        self.schedule = schedule
        self.lines: StepHistory[np.ndarray | None] = StepHistory(keep=256)

    def add(self, step: int, points: np.ndarray | None) -> bool:
        """Keep the line of frame ``step``; a malformed one ((M, 3) with a non-finite value) is
        kept as "no line" and False returned, so the caller can say so."""
        valid = points is None or (points.ndim == 2 and points.shape[1] == 3 and bool(np.all(np.isfinite(points))))
        self.lines.add(step, points if valid else None)
        return valid

    def ready_for(self, step: int) -> bool:
        needed = self.schedule.last_usable(step)
        return needed is None or self.lines.latest_step >= needed

    def line_for(self, step: int) -> tuple[np.ndarray | None, float]:
        """(line, stamp in s) of the last frame usable at ``step``; (None, -inf) before any."""
        needed = self.schedule.last_usable(step)
        found = None if needed is None else self.lines.at_or_before(needed)
        if found is None:
            return None, -np.inf
        frame_step, line = found
        return line, frame_step * self.schedule.dt


class Decisions:
    """The supervisor's decisions by step; the one used at step k is k - SUPERVISOR_DELAY's
    (the initial hold before there is one)."""

    def __init__(self, initial: SupervisorTick) -> None:
        self.initial = initial
        self.history: StepHistory[SupervisorTick] = StepHistory(keep=16)

    def add(self, tick: SupervisorTick) -> None:
        self.history.add(tick.step, tick)

    def has_used_at(self, step: int) -> bool:
        return step - SUPERVISOR_DELAY < 0 or self.history.has(step - SUPERVISOR_DELAY)

    def used_at(self, step: int) -> SupervisorTick:
        source = step - SUPERVISOR_DELAY
        return self.initial if source < 0 else self.history.get(source)


def command_source(step: int, delay: int) -> int | None:
    """The state whose answer period ``step`` integrates, k - d; None while k < d (the hold)."""
    source = step - delay
    return source if source >= 0 else None


def end_of_run(step: int, decision: SupervisorTick, params: CellParams) -> bool:
    """Whether the run ends at the state of ``step``: the decision in use there (the
    supervisor's of step - SUPERVISOR_DELAY) says the run is over, or ``run.max_sim_time`` is
    reached. Both runners stop there, so they simulate the same periods."""
    return decision.finished or step >= int(round(params.run.max_sim_time / params.dt))
