"""The supervisor's decision of one control period, and its flat float64 vector.

The supervisor node publishes it every period as an arms_cell_interfaces/msg/SupervisorDecision
(/supervisor/segment), and the controllers rebuild from it exactly the knife motion the
supervisor chose: every number travels as float64, so the graph and the in-process runner plan
identical trajectories. Inside the package a decision travels as a flat vector (the in-process
runner's wire, and what :class:`TickDecoder` compares to see that a decision changed);
:func:`values_of_message` reads the message's fields into it.

Vector layout (index: meaning):
  0 step index k of the state it answers (t_k = k * dt)   1 phase code (Phase order)
  2 passage (1-based, 0 before the first)                  3 nominal depth z_k (m)
  4 pulling: 1 while a link holds and the run lasts, else 0
  5 motion kind: 0 straight move, 1 passage                6 t0, start of the motion (s)
  7 duration (s)
  move:     8-10 p0, 11-13 p1 (m), 14-22 R0, 23-31 R1 (row-major)
  passage:  8-10 [a0, a1, a2], 11 x_start, 12 x_end (m), 13 knife height (m)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from arms_cell.control.motion import LinearMove
from arms_cell.control.trajectory import PassageTrajectory
from arms_cell.errors import ArmsCellError
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.supervisor.passages import Phase, Segment, Supervisor, hold_segment

#: Phase codes: a phase's index (SupervisorDecision's PHASE_* constants).
PHASES = list(Phase)
#: Motion kinds (KnifeMotion's KIND_* constants).
MOVE, PASSAGE = 0, 1


class SegmentDecodeError(ArmsCellError, ValueError):
    """A supervisor segment vector that cannot be decoded (wrong length, unknown code, NaN)."""


@dataclass(frozen=True)
class SupervisorTick:
    """What the supervisor decided when answering the state of step ``step``."""

    step: int
    phase: Phase
    passage: int
    depth: float
    segment: Segment
    pulling: bool = True  # the pulling arm pulls (False once the last link is cut, and at the end)

    @property
    def viewing_depth(self) -> float | None:
        """The camera's ceiling: the current passage's depth (None before the first: the top)."""
        return self.depth if self.passage > 0 else None

    @property
    def cut_depth(self) -> float | None:
        """The depth of the passage being cut (m; None outside the cut): the level the geometric
        camera's line follows then (:meth:`arms_cell.vision.camera.Camera.capture_links`)."""
        return self.depth if self.phase is Phase.CUT else None

    @property
    def finished(self) -> bool:
        """The run is over (separated, or failed)."""
        return self.phase in (Phase.DONE, Phase.FAILED)

def encode(step: int, phase: Phase, passage: int, depth: float, segment: Segment, pulling: bool = True) -> list[float]:
    head = [float(step), float(PHASES.index(phase)), float(passage), float(depth), float(pulling)]
    motion = segment.motion
    if isinstance(motion, LinearMove):
        body = [MOVE, segment.t0, motion.duration, *motion.p0, *motion.p1,
                *motion.r0.reshape(-1), *motion.r1.reshape(-1)]
    else:
        body = [PASSAGE, segment.t0, motion.duration, *motion.coeffs,
                float(motion.start[0]), float(motion.end[0]), motion.depth]
    return head + [float(v) for v in body]


def decision_of(step: int, supervisor: Supervisor) -> SupervisorTick:
    """The supervisor's decision at ``step``: its phase, passage (0 before the first), the
    passage's nominal depth (0 before the first), whether the pull goes on and the knife's segment."""
    passage = supervisor.passage_index
    depth = supervisor.depth_of(passage) if passage > 0 else 0.0
    return SupervisorTick(step, supervisor.phase, passage, depth, supervisor.segment, supervisor.pulling)


def encode_decision(step: int, supervisor: Supervisor) -> list[float]:
    """The vector of the supervisor's decision at ``step`` (:func:`decision_of`)."""
    tick = decision_of(step, supervisor)
    return encode(step, tick.phase, tick.passage, tick.depth, tick.segment, tick.pulling)


def values_of_message(msg: Any, dt: float) -> list[float]:
    """The vector of a SupervisorDecision message (rclpy's, or one a bag reader decoded: any
    object with its fields); the step is its stamp's. An unknown motion kind is kept, for
    :func:`decode` to refuse."""
    motion = msg.motion
    head = [float(step_of_stamp(msg.header.stamp, dt)), float(msg.phase), float(msg.passage), float(msg.depth),
            float(msg.pulling), float(motion.kind), float(motion.t0), float(motion.duration)]
    if motion.kind == MOVE:
        body = [*_xyz(motion.start), *_xyz(motion.end), *motion.start_rotation, *motion.end_rotation]
    else:
        body = [*motion.line_coefficients, motion.x_start, motion.x_end, motion.knife_height]
    return head + [float(v) for v in body]


def _xyz(point: Any) -> tuple[float, float, float]:
    return point.x, point.y, point.z


def decode(data: list[float] | np.ndarray) -> SupervisorTick:
    values = np.asarray(data, dtype=float)
    if values.ndim != 1 or values.size < 8 or not np.all(np.isfinite(values)):
        raise SegmentDecodeError(f"supervisor segment must be 8+ finite numbers, got {values.tolist()}")
    phase_code, kind = int(values[1]), int(values[5])
    if not 0 <= phase_code < len(PHASES):
        raise SegmentDecodeError(f"unknown phase code {values[1]}")
    phase = PHASES[phase_code]
    t0, duration = values[6], values[7]
    if kind == MOVE and values.size == 32:
        motion = LinearMove(values[8:11], values[11:14], values[14:23].reshape(3, 3),
                            values[23:32].reshape(3, 3), duration)
    elif kind == PASSAGE and values.size == 14:
        motion = PassageTrajectory(values[8:11], values[11], values[12], values[13], duration)
    else:
        raise SegmentDecodeError(f"motion kind {values[5]} with {values.size} numbers is not a known layout")
    return SupervisorTick(int(values[0]), phase, int(values[2]), float(values[3]),
                          Segment(phase, float(t0), motion, int(values[2])), bool(values[4]))


class TickDecoder:
    """Decodes the supervisor's stream of vectors, rebuilding the motion only when the decision
    changes: between changes only the step index moves (a passage's trajectory costs an
    arc-length setup to rebuild, and the vectors come at 1 kHz)."""

    def __init__(self) -> None:
        self._body: list[float] | None = None
        self._tick: SupervisorTick | None = None

    def __call__(self, data: list[float] | np.ndarray) -> SupervisorTick:
        values = [float(v) for v in data]
        if self._tick is None or values[1:] != self._body:
            self._tick, self._body = decode(values), values[1:]
        elif not values or not math.isfinite(values[0]):
            raise SegmentDecodeError(f"supervisor segment has no finite step: {values[:1]}")
        else:
            self._tick = replace(self._tick, step=int(values[0]))
        return self._tick


def initial_tick(knife_position: np.ndarray, knife_rotation: np.ndarray) -> SupervisorTick:
    """The decision every node assumes before the supervisor's first (step -1): hold the knife."""
    return decode(encode(-1, Phase.WAIT, 0, 0.0, hold_segment(knife_position, knife_rotation)))
