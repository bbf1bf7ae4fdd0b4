"""``vision``: the simulated camera. Turns each snapshot of the links' nodes (sent by the sim at
the camera rate, /sim/link_nodes) into the guide line, /vision/guide_line (nav_msgs/Path, world
frame, ordered by x; an empty path when no line can be seen), stamped like the snapshot: the top
of the intact links' surface, or, while a passage is cut, the line of its level (the links'
midpoints, intact or cut, on both sides of the cutting front).
With ``vision.source: camera`` the line is extracted instead from the eye-in-hand camera's
colour and depth images, back-projected from the camera's pose given by the camera arm's
kinematics at the image's step (its joint states).

The line is taken at the depth of the supervisor's current passage (the decision the
controllers use at the snapshot's step, see arms_cell.cell.timing), or at the top of the surface
before the first passage.
"""

from __future__ import annotations

import numpy as np
from rclpy.subscription import Subscription
from sensor_msgs.msg import Image, JointState, PointCloud2

from arms_cell.cell.timing import StepHistory, camera_schedule
from arms_cell.model.arms import load_arm
from arms_cell.interfaces import topics
from arms_cell.interfaces.arrays import LINK_NODE_FIELDS
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, follow_supervisor, run_node
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.publications import guide_line
from arms_cell.vision.camera import Camera


class VisionNode(DrainingNode):
    def __init__(self) -> None:
        super().__init__("vision")
        self.params = declare_cell_parameters(self)
        self.dt = self.params.dt
        self.camera = Camera(self.params.camera)
        self.snapshots: StepHistory[np.ndarray] = StepHistory(keep=64)
        self.pending: list[int] = []
        self.pubs = {topic.name: self.publisher(topic) for topic in (topics.GUIDE_LINE, topics.GUIDE_LINE_MARKER)}
        self.from_images = self.params.vision.source == "camera"
        if self.from_images:
            self.schedule = camera_schedule(self.params)
            self.camera_arm = load_arm(self.params.camera_arm)
            self.images = {kind: StepHistory(keep=64) for kind in ("color", "depth")}
            self.camera_poses: StepHistory[tuple[np.ndarray, np.ndarray]] = StepHistory(keep=64)
            self.frame_input = self.subscribe(Image, topics.COLOR_IMAGE.name, lambda msg: self.on_image("color", msg))
            self.depth_input = self.subscribe(Image, topics.DEPTH_IMAGE.name, lambda msg: self.on_image("depth", msg))
            self.pose_input = self.subscribe(JointState, topics.CAMERA_JOINTS.name, self.on_camera_joints)
        else:
            self.frame_input = self.subscribe(PointCloud2, topics.LINK_NODES.name, self.on_nodes)
        self.decisions, self.decision_input = follow_supervisor(self, self.params)

    def on_nodes(self, msg: PointCloud2) -> None:
        step = step_of_stamp(msg.header.stamp, self.dt)
        try:
            self.snapshots.add(step, convert.points_of_cloud(msg, LINK_NODE_FIELDS))
        except ValueError as exc:
            self.get_logger().warning(f"ignored link nodes: {exc}", throttle_duration_sec=1.0)
            return
        self.pending.append(step)

    def on_image(self, kind: str, msg: Image) -> None:
        step = step_of_stamp(msg.header.stamp, self.dt)
        try:
            self.images[kind].add(step, convert.pixels_of_image(msg))
        except ValueError as exc:
            self.get_logger().warning(f"ignored {kind} image: {exc}", throttle_duration_sec=1.0)
            return
        if kind == "color":
            self.pending.append(step)

    def on_camera_joints(self, msg: JointState) -> None:
        """Keep the camera's pose (forward kinematics of the camera arm) at the image steps."""
        step = step_of_stamp(msg.header.stamp, self.dt)
        if self.schedule.due(step):
            self.camera_poses.add(step, self.camera_arm.tool_pose(np.array(msg.position)))

    def missing(self, step: int) -> list[Subscription]:
        """The inputs of the frame of ``step`` that have not arrived yet (besides the frame
        itself), in the order they are expected: the decision, the camera's pose (its arm's
        state, published before the images), the depth image (published after the colour one)."""
        missing = [] if self.decisions.has_used_at(step) else [self.decision_input]
        if self.from_images:
            missing += [] if self.camera_poses.has(step) else [self.pose_input]
            missing += [] if self.images["depth"].has(step) else [self.depth_input]
        return missing

    def awaited(self) -> list[Subscription]:
        """What the oldest pending frame lacks last, or the next frame: the vision is not woken
        by the supervisor's ticks (or the camera arm's states) between frames."""
        return self.missing(self.pending[0])[-1:] if self.pending else [self.frame_input]

    def capture(self, step: int) -> np.ndarray | None:
        decision = self.decisions.used_at(step)
        ceiling = decision.viewing_depth
        if not self.from_images:
            return self.camera.capture_links(step * self.dt, self.snapshots.get(step), ceiling, decision.cut_depth)
        rotation, position = self.camera_poses.get(step)
        return self.camera.capture_image(step * self.dt, self.images["color"].get(step),
                                         self.images["depth"].get(step), rotation, position, ceiling)

    def process(self) -> None:
        """Capture each pending frame once the decision used at its step (and, from images,
        the depth image and the camera's pose of its step) are known."""
        while self.pending and not self.missing(self.pending[0]):
            step = self.pending.pop(0)
            line = self.capture(step)
            if line is None:
                self.get_logger().info(f"no guide line at step {step}", throttle_duration_sec=2.0)
            for name, msg in guide_line(step, self.dt, line):
                self.pubs[name].publish(msg)


def main(args: list[str] | None = None) -> None:
    run_node("vision", VisionNode, args)
