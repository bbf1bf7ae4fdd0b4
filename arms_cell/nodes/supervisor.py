"""``supervisor``: runs the passages. Answers every state with its decision for the knife,
/supervisor/segment (arms_cell_interfaces/msg/SupervisorDecision),
and reports its phase on /supervisor/state (diagnostic_msgs/DiagnosticArray) on every change
and at 2 Hz of sim time. The run is over when the phase is ``done`` (separated) or ``failed``.
"""

from __future__ import annotations

import numpy as np
from arms_cell_interfaces.msg import GroundTruth as GroundTruthMessage
from nav_msgs.msg import Path
from rclpy.subscription import Subscription

from arms_cell.cell.timing import GuideLineInbox, StepHistory, camera_schedule
from arms_cell.interfaces import topics
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.model.arms import load_arm
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, run_node
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.publications import SupervisorPublications
from arms_cell.supervisor.passages import Supervisor, knife_reach


class SupervisorNode(DrainingNode):
    def __init__(self) -> None:
        super().__init__("supervisor")
        self.params = declare_cell_parameters(self)
        self.dt = self.params.dt
        knife = load_arm(self.params.cutting_arm)
        rotation, position = knife.tool_pose(np.asarray(self.params.cutting_arm.initial_posture))
        self.supervisor = Supervisor(self.params.supervisor, position, rotation, reach_check=knife_reach(knife),
                                     retreat_to_start=self.params.retreat_to_start,
                                     span_widest=self.params.span_widest)
        self.lines = GuideLineInbox(camera_schedule(self.params))
        self.knife: StepHistory[np.ndarray] = StepHistory()
        self.intact: StepHistory[int] = StepHistory()
        self.next_step = 0
        self.logged: tuple | None = None
        self.outputs = SupervisorPublications(self.dt)
        self.pubs = {topic.name: self.publisher(topic) for topic in (topics.SEGMENT, topics.SUPERVISOR_STATE)}
        self.truth_input = self.subscribe(GroundTruthMessage, topics.GROUND_TRUTH.name, self.on_truth)
        self.line_input = self.subscribe(Path, topics.GUIDE_LINE.name, self.on_guide_line)

    def on_truth(self, msg: GroundTruthMessage) -> None:
        truth = GroundTruth.of_message(msg, self.dt)
        self.intact.add(truth.step, truth.links_intact)
        self.knife.add(truth.step, np.array(truth.knife_position))

    def on_guide_line(self, msg: Path) -> None:
        step = step_of_stamp(msg.header.stamp, self.dt)
        if not self.lines.add(step, convert.points_of_path(msg)):
            self.get_logger().warning(f"rejected guide line of step {step}: non-finite points; "
                                      "using none", throttle_duration_sec=1.0)

    def missing(self, step: int) -> list[Subscription]:
        """The inputs of the decision of ``step`` that have not arrived yet: its ground truth,
        then the guide line (a frame's, usually in long before)."""
        missing = [] if self.knife.has(step) and self.intact.has(step) else [self.truth_input]
        return missing if self.lines.ready_for(step) else [*missing, self.line_input]

    def awaited(self) -> list[Subscription]:
        return self.missing(self.next_step)[-1:]

    def process(self) -> None:
        while not self.missing(self.next_step):
            k = self.next_step
            t = k * self.dt
            line, stamp = self.lines.line_for(k)
            sup = self.supervisor
            sup.update(t, self.knife.get(k), self.intact.get(k), line, stamp)
            for name, msg in self.outputs.decision(k, sup, self.intact.get(k)):
                self.pubs[name].publish(msg)
            self.log_change(k)
            self.next_step += 1

    def log_change(self, step: int) -> None:
        """Log the phase and passage whenever either changes (at the decision of ``step``)."""
        sup, t = self.supervisor, step * self.dt
        key = (sup.phase, sup.passage_index)
        if key != self.logged:
            self.logged = key
            self.get_logger().info(f"t = {t:.3f} s: {sup.phase.value}, passage {sup.passage_index}, "
                                   f"{self.intact.get(step)} links intact {sup.failure}")


def main(args: list[str] | None = None) -> None:
    run_node("supervisor", SupervisorNode, args)
