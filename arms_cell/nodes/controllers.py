"""``cutting_controller``, ``pulling_controller`` and ``camera_controller``: the arms' control
laws as nodes (the camera arm's only with ``vision.source: camera``).

Each answers the state of step k of its arm with an effort command stamped like that state,
using the supervisor's decision of step k − 2 (``arms_cell.cell.timing.SUPERVISOR_DELAY``; and,
for the knife, the guide line of the last camera frame at least ``camera.latency`` old) —
exactly the inputs the in-process runner gives the same cores.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Path
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState

from arms_cell.cell.tasks import CameraArmTask, CuttingArmTask, PullingArmTask
from arms_cell.cell.timing import GuideLineInbox, StepHistory, camera_schedule
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.model.arms import load_arm
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, follow_supervisor, run_node
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.publications import CuttingPublications, effort_command
from arms_cell.supervisor.segment_codec import SupervisorTick


class ArmControllerNode(DrainingNode):
    """Shared plumbing: parameters, the arm's model, the supervisor's ticks, pending states."""

    def __init__(self, name: str, arm: str) -> None:
        super().__init__(name)
        self.arm = arm
        self.params = declare_cell_parameters(self)
        self.dt = self.params.dt
        self.model = load_arm(self.params.arm(arm))
        self.q_rest = np.asarray(self.params.arm(arm).initial_posture)
        self.states: StepHistory[JointState] = StepHistory()
        self.next_step = 0
        self.command_pub = self.publisher(topics.ARM_COMMANDS[arm])
        self.state_input = self.subscribe(JointState, topics.ARM_JOINTS[arm].name, self.on_state)
        self.decisions, self.decision_input = follow_supervisor(self, self.params)

    def on_state(self, msg: JointState) -> None:
        self.states.add(step_of_stamp(msg.header.stamp, self.dt), msg)

    def process(self) -> None:
        """Answer every pending state whose inputs have all arrived, in order."""
        while not self.missing(self.next_step):
            k = self.next_step
            msg = self.states.get(k)
            q, v = np.array(msg.position), np.array(msg.velocity)
            torque = self.control(k, q, v, self.decisions.used_at(k))
            self.command_pub.publish(effort_command(msg.header.stamp, torque))
            self.next_step += 1

    def missing(self, step: int) -> list[Subscription]:
        """The inputs of the command of ``step`` that have not arrived yet, in the order they
        are expected: the decision (two periods old), the state, then the task's."""
        missing = [] if self.decisions.has_used_at(step) else [self.decision_input]
        if not self.states.has(step):
            missing.append(self.state_input)
        return missing + self.missing_inputs_of_task(step)

    def missing_inputs_of_task(self, step: int) -> list[Subscription]:
        """Inputs of the command of ``step`` besides the state and the decision, not arrived yet."""
        return []

    def awaited(self) -> list[Subscription]:
        return self.missing(self.next_step)[-1:]

    def control(self, step: int, q: np.ndarray, v: np.ndarray, tick: SupervisorTick) -> np.ndarray:
        raise NotImplementedError


class CuttingControllerNode(ArmControllerNode):
    def __init__(self) -> None:
        super().__init__("cutting_controller", "cutting_arm")
        self.task = CuttingArmTask(self.model, self.params.cutting_controller, self.q_rest,
                                   self.params.correction_returns, self.params.correction_at_knife)
        self.lines = GuideLineInbox(camera_schedule(self.params))
        self.outputs = CuttingPublications(self.dt)
        self.pubs = {topic.name: self.publisher(topic)
                     for topic in (topics.TRACKING_ERROR, topics.DESIRED_PATH, topics.DESIRED_PATH_MARKER)}
        self.line_input = self.subscribe(Path, topics.GUIDE_LINE.name, self.on_guide_line)

    def on_guide_line(self, msg: Path) -> None:
        step = step_of_stamp(msg.header.stamp, self.dt)
        if not self.lines.add(step, convert.points_of_path(msg)):
            self.get_logger().warning(f"rejected guide line of step {step}: non-finite points; "
                                      "using none", throttle_duration_sec=1.0)

    def missing_inputs_of_task(self, step: int) -> list[Subscription]:
        return [] if self.lines.ready_for(step) else [self.line_input]

    def control(self, step: int, q: np.ndarray, v: np.ndarray, tick: SupervisorTick) -> np.ndarray:
        line, stamp = self.lines.line_for(step)
        t = step * self.dt
        command = self.task.command(t, q, v, tick, line, stamp)
        for name, msg in self.outputs.answer(step, command, tick):
            self.pubs[name].publish(msg)
        return command.output.torque


class PullingControllerNode(ArmControllerNode):
    def __init__(self) -> None:
        super().__init__("pulling_controller", "pulling_arm")
        self.task = PullingArmTask(self.model, self.params.pulling_controller, self.q_rest)
        self.wrenches: StepHistory[np.ndarray] = StepHistory()
        self.wrench_input = self.subscribe(WrenchStamped, topics.WRENCH.name, self.on_wrench)

    def on_wrench(self, msg: WrenchStamped) -> None:
        self.wrenches.add(step_of_stamp(msg.header.stamp, self.dt), convert.wrench_of(msg))

    def missing_inputs_of_task(self, step: int) -> list[Subscription]:
        return [] if self.wrenches.has(step) else [self.wrench_input]

    def control(self, step: int, q: np.ndarray, v: np.ndarray, tick: SupervisorTick) -> np.ndarray:
        return self.task.command(q, v, self.wrenches.get(step), tick).torque


class CameraControllerNode(ArmControllerNode):
    def __init__(self) -> None:
        super().__init__("camera_controller", "camera_arm")
        self.task = CameraArmTask(self.model, self.params.camera_controller, self.q_rest)

    def control(self, step: int, q: np.ndarray, v: np.ndarray, tick: SupervisorTick) -> np.ndarray:
        return self.task.command(step * self.dt, q, v, tick).torque


def cutting_main(args: list[str] | None = None) -> None:
    run_node("cutting_controller", CuttingControllerNode, args)


def pulling_main(args: list[str] | None = None) -> None:
    run_node("pulling_controller", PullingControllerNode, args)


def camera_main(args: list[str] | None = None) -> None:
    run_node("camera_controller", CameraControllerNode, args)
