"""What the in-process runner tells an observer at each control period: the answers the graph's
nodes publish for the state of that step (the in-process bag writes them, see
:mod:`arms_cell.nodes.in_process_bag`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from arms_cell.cell.tasks import CuttingCommand
from arms_cell.supervisor.segment_codec import SupervisorTick

if TYPE_CHECKING:
    from arms_cell.cell.runner import InProcessCell


@dataclass(frozen=True)
class Frame:
    """A camera frame taken at a state: the guide line seen ((M, 3) m in the world; None: none
    seen) and, with ``vision.source: camera``, the colour (H, W, 3) uint8 and depth (H, W)
    float32 m images it was seen in."""

    line: np.ndarray | None
    images: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class Period:
    """The answers to the state of ``step``, before the scene advances from it."""

    step: int
    decision: SupervisorTick  #: the supervisor's decision the arms used (step - SUPERVISOR_DELAY)
    torques: dict[str, np.ndarray]  #: each arm's command answering the state, N m
    cutting: CuttingCommand  #: the knife's law at this state (its set point and position)
    frame: Frame | None  #: the camera's frame of this state, if one was due


class PeriodObserver(Protocol):
    """Told of every control period of an in-process run."""

    def period(self, cell: InProcessCell, period: Period) -> None:
        """Called once per period, after the answers to the state and before the scene advances."""
