"""What each arm's controller does every control period, given the supervisor's decision.

These are the cores of the ``cutting_controller`` and ``pulling_controller`` nodes and of the
in-process runner: they take plain arrays and a :class:`SupervisorTick`, and return torques.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arms_cell.config.control import CuttingControllerParams, PullingControllerParams
from arms_cell.control.cartesian import HoldTarget, TorqueOutput
from arms_cell.control.computed_torque import ComputedTorqueController
from arms_cell.control.impedance import ImpedanceController
from arms_cell.control.trajectory import PassageTrajectory, TrajectoryPoint
from arms_cell.model.robot import ArmModel
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import SupervisorTick


@dataclass
class CuttingCommand:
    output: TorqueOutput
    target: TrajectoryPoint  # the set point used (corrected while cutting)
    position: np.ndarray  # the knife tip at this state, m


class CuttingArmTask:
    """Computed torque on the supervisor's segment, with the online correction while cutting."""

    def __init__(self, model: ArmModel, params: CuttingControllerParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.controller = ComputedTorqueController(model, params, q_rest)

    def command(self, t: float, q: np.ndarray, v: np.ndarray, tick: SupervisorTick,
                guide_line: np.ndarray | None, stamp: float) -> CuttingCommand:
        """Torques at time ``t`` (s) for the state (q, q_dot); ``guide_line`` is the latest
        usable camera line (or None) and ``stamp`` (s) the time of its image."""
        state = self.model.state(q, v)
        target = tick.segment.sample(t)
        motion = tick.segment.motion
        if tick.phase is Phase.CUT and isinstance(motion, PassageTrajectory):
            direction = float(np.sign(motion.end[0] - motion.start[0]))
            target = self.controller.corrected(target, state, guide_line, stamp, motion.planned_y_at, t, direction)
        else:
            self.controller.correction.reset()
        return CuttingCommand(self.controller.torque(q, v, target, state), target, state.position)


class PullingArmTask:
    """Impedance at the set force around the attachment pose while the supervisor says pull;
    when the pull ends (the last link cut, or the run over), hold the tool where it is then
    (not back at the attachment's start, which would drag the freed piece back)."""

    def __init__(self, model: ArmModel, params: PullingControllerParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.controller = ImpedanceController(model, params, q_rest)
        rotation, position = model.tool_pose(q_rest)
        self.start = position  # the attachment's start, m
        self.reference = HoldTarget(position, rotation)

    @property
    def direction(self) -> np.ndarray:
        """Unit pulling direction (world)."""
        return self.controller.direction

    def travel(self, tool_position: np.ndarray) -> float:
        """How far (m) the tool has gone along the pull from the attachment's start."""
        return float((np.asarray(tool_position) - self.start) @ self.direction)

    def command(self, q: np.ndarray, v: np.ndarray, wrench: np.ndarray, tick: SupervisorTick) -> TorqueOutput:
        if self.controller.pulling and not tick.pulling:
            self.reference = HoldTarget(self.model.tool_pose(q)[1], self.reference.rotation)
        self.controller.pulling = tick.pulling
        return self.controller.torque(q, v, self.reference, wrench)
