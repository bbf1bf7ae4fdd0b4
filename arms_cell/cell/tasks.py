"""What each arm's controller does every control period, given the supervisor's decision.

These are the cores of the ``cutting_controller``, ``pulling_controller`` and ``camera_controller``
nodes and of the in-process runner: they take plain arrays and a :class:`SupervisorTick`, and
return torques.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from arms_cell.config.control import CameraControllerParams, CuttingControllerParams, PullingControllerParams
from arms_cell.control.brake import brake_torque
from arms_cell.control.cartesian import HoldTarget, TorqueOutput
from arms_cell.control.computed_torque import CartesianComputedTorque, ComputedTorqueController
from arms_cell.control.impedance import ImpedanceController
from arms_cell.control.reference_filter import CriticallyDampedFilter
from arms_cell.control.trajectory import PassageTrajectory, TrajectoryPoint
from arms_cell.model.robot import ArmModel
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import SupervisorTick

if TYPE_CHECKING:  # the scene (PyBullet) is not imported by the controller nodes
    from arms_cell.sim.scene import Scene


@dataclass
class CuttingCommand:
    output: TorqueOutput
    target: TrajectoryPoint  # the set point used (corrected while cutting)
    position: np.ndarray  # the knife tip at this state, m


class CuttingArmTask:
    """Computed torque on the supervisor's segment, with the online correction while cutting."""

    def __init__(self, model: ArmModel, params: CuttingControllerParams, q_rest: np.ndarray,
                 returns_when_lost: bool = False, reads_at_knife: bool = False) -> None:
        self.model = model
        self.controller = ComputedTorqueController(model, params, q_rest, returns_when_lost, reads_at_knife)

    def command(self, t: float, q: np.ndarray, v: np.ndarray, tick: SupervisorTick,
                guide_line: np.ndarray | None, stamp: float) -> CuttingCommand:
        """Torques at time ``t`` (s) for the state (q, q_dot); ``guide_line`` is the latest
        usable camera line (or None) and ``stamp`` (s) the time of its image."""
        state = self.model.state(q, v)
        target = tick.segment.sample(t)
        motion = tick.segment.motion
        if tick.phase is Phase.CUT and isinstance(motion, PassageTrajectory):
            target = self.controller.corrected(target, state, guide_line, stamp, motion.planned_y_at, t,
                                               motion.direction)
        else:
            self.controller.reset_correction()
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


#: The camera looking straight down: optical z along world -z, optical x along world +x (image
#: right = +x), so optical y = z x x = world -y (image down = -y).
CAMERA_LOOKING_DOWN = np.diag([1.0, -1.0, -1.0])


def camera_view(params: CameraControllerParams, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, position) of the optical frame aimed at (x, y, aim_height) from camera_height:
    R = R_y(view_tilt) CAMERA_LOOKING_DOWN, so the optical axis is (-sin a, 0, -cos a) (leaning
    toward -x by a = view_tilt), and p = aim + (h_c - h_a) (tan a, 0, 1)."""
    tilt = np.radians(params.view_tilt)
    rise = params.camera_height - params.aim_height
    return pin.utils.rotate("y", tilt) @ CAMERA_LOOKING_DOWN, np.array([x + rise * np.tan(tilt), y,
                                                                          params.camera_height])


class CameraArmTask:
    """The camera arm (§II-D): computed torque (15)-(17) on the optical frame, looking down at
    the valley ahead of the knife, from beyond it (:func:`camera_view`).

    The aim is the knife's set point at t moved ``lead`` along its travel in x (the sign of
    x_end - x_start of the current passage, else of the last one: +x before the first), its x
    clamped to [aim_x_min, aim_x_max]; the position reference is the camera's position for that
    aim through :class:`CriticallyDampedFilter` (T = ``smoothing_time``), started at rest at the
    camera's position at the first command, with its velocity and acceleration fed forward; the
    orientation is held. Call it once per control period, in time order: the reference depends
    on the aims so far.
    """

    def __init__(self, model: ArmModel, params: CameraControllerParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.params = params
        self.controller = CartesianComputedTorque(model, params, q_rest)
        self.reference = CriticallyDampedFilter(params.smoothing_time)
        self.rotation = camera_view(params, 0.0, 0.0)[0]
        self.direction = 1.0

    def aim(self, t: float, tick: SupervisorTick) -> np.ndarray:
        """Where the camera is to be at time ``t`` (s), before smoothing (m)."""
        motion = tick.segment.motion
        if isinstance(motion, PassageTrajectory):
            self.direction = motion.direction
        knife = tick.segment.sample(t).position
        x = np.clip(knife[0] + self.direction * self.params.lead, self.params.aim_x_min, self.params.aim_x_max)
        return camera_view(self.params, float(x), float(knife[1]))[1]

    def command(self, t: float, q: np.ndarray, v: np.ndarray, tick: SupervisorTick) -> TorqueOutput:
        """Torques at time ``t`` (s) for the state (q, q_dot)."""
        state = self.model.state(q, v)
        if self.reference.time is None:
            self.reference.reset(t, state.position)
        position, velocity, acceleration = self.reference.update(t, self.aim(t, tick))
        target = HoldTarget(position, self.rotation, velocity, acceleration)
        return self.controller.torque(q, v, target, state)


def hold_torques(scene: Scene, rate: float) -> dict[str, np.ndarray]:
    """Each arm's brake-and-hold torques at the scene's current state (N m, by arm name): the
    law of :func:`~arms_cell.control.brake.brake_torque` at ``rate`` (1/s), the pulling arm's
    against the measured wrench too. What the robot applies while it has no command to follow:
    before the first answer (``sim.command_delay`` > 0) and in the safe stop."""
    return {arm: brake_torque(scene.models[arm], scene.reading(arm).q, scene.reading(arm).v, rate,
                              scene.wrench if arm == "pulling_arm" else None)
            for arm in scene.arm_names}
