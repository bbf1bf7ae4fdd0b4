"""``sim``: the PyBullet scene and the tissue, stepped in lockstep with the controllers.

Each control period the node publishes the state at t_k (/clock, joint states, tool poses,
wrench, ground truth; when a camera frame is due, the intact link nodes, and with
``vision.source: camera`` the eye-in-hand camera's colour and depth images), then waits until
every arm's effort command stamped t_k and the supervisor's decision the knife executes at step k
(its passage labels the period's cut events) have arrived, and only then advances to
t_{k+1}. A command that does not come within ``lockstep.timeout`` (wall-clock seconds)
stops the arms safely (the model-based brake of :mod:`arms_cell.control.brake`), names the
silent node, and ends the node with exit code 3. A malformed command (wrong length,
non-finite, or stamped for another state) is rejected with a log line and never integrated.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from arms_cell.cell.lockstep import CommandGate, RateLimitedLog
from arms_cell.cell.timing import camera_schedule, end_of_run
from arms_cell.control.brake import brake_torque
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.interfaces.ground_truth import LAYOUT_LABEL
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.model.frames import WORLD_FRAME, ArmFrames, FrameTransform
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, follow_supervisor, run_node
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.sim.scene import Scene

#: Which node sends each arm's commands.
COMMAND_SOURCES = {"cutting_arm": "cutting_controller", "pulling_arm": "pulling_controller",
                   "camera_arm": "camera_controller"}
TABLE_FRAME = "table"
TOOL_POSE_PERIOD = 0.01  # s of sim time between tool poses (100 Hz)


class SimNode(DrainingNode):
    def __init__(self) -> None:
        super().__init__("sim")
        self.params = declare_cell_parameters(self)
        self.scene = Scene(self.params, gui=self.params.sim.gui)
        self.get_logger().info(self.scene.integration_note)
        self.dt = self.scene.dt
        self.schedule = camera_schedule(self.params)
        self.arm_names = self.scene.arm_names
        self.names = {arm: self.scene.models[arm].joint_names for arm in self.arm_names}
        pub = self.publisher
        self.clock_pub = pub(topics.CLOCK)
        self.joint_pubs = {arm: pub(topics.ARM_JOINTS[arm]) for arm in self.arm_names}
        self.pose_pubs = {arm: pub(topics.ARM_TOOL_POSES[arm]) for arm in self.arm_names}
        self.wrench_pub = pub(topics.WRENCH)
        self.truth_pub = pub(topics.GROUND_TRUTH)
        self.events_pub = pub(topics.SIM_EVENTS)
        self.nodes_pub = pub(topics.LINK_NODES)
        self.camera = self.scene.view.camera if self.scene.view is not None else None  # the renderer's pinhole
        if self.camera is not None:
            self.image_pubs = [pub(topics.COLOR_IMAGE), pub(topics.DEPTH_IMAGE), pub(topics.CAMERA_INFO)]
            self.optical_frame = f"camera_arm/{self.scene.models['camera_arm'].tool_frame}"
        self.marker_pub = pub(topics.LINK_MARKERS)
        self.status_pub = pub(topics.SIM_STATUS)
        self.meat_pub = pub(topics.MEAT_MARKERS)
        self.tf_pub = pub(topics.TF)
        self.frames = {arm: ArmFrames(self.scene.models[arm], f"{arm}/") for arm in self.arm_names}
        self.publish_fixed_frames()
        self.command_inputs = {
            arm: self.subscribe(JointState, topics.ARM_COMMANDS[arm].name, lambda msg, a=arm: self.on_command(a, msg))
            for arm in self.arm_names}
        self.decisions, self.decision_input = follow_supervisor(self, self.params)
        self.create_service(Trigger, topics.RESET_SERVICE, self.on_reset)
        self.create_service(SetBool, topics.PAUSE_SERVICE, self.on_pause)
        self.gate = CommandGate({arm: self.scene.arms[arm].guard for arm in self.arm_names})
        self.rejection_log = RateLimitedLog(1.0)
        self.paused = False
        self.started = False
        self.discovered_at: float | None = None
        self.stopping = False
        self.reset_periodic()
        self.surfaces = {m: self.scene.tissue.surface_triangles(m) for m in ("A", "B")}  # fixed topology
        self.pose_every = max(1, int(round(TOOL_POSE_PERIOD / self.dt)))
        self.clock_every = max(1, int(round(self.params.sim.clock_period / self.dt)))
        self.marker_every = max(1, int(round(self.params.sim.marker_period / self.dt)))
        tf_period = self.params.sim.tf_period
        self.tf_every = max(1, int(round(tf_period / self.dt))) if tf_period > 0 else None
        self.waiting_since = time.monotonic()
        self.wall_start = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self.watchdog, clock=steady)

    def reset_periodic(self) -> None:
        """The next steps with tool poses and markers are the current one; no event shown yet."""
        self.next_marker_step = self.next_pose_step = self.next_tf_step = self.scene.step_index
        self.events_shown = (0, 0, 0)

    # -- lockstep ---------------------------------------------------------------------------
    def watchdog(self) -> None:
        if not self.started:
            self.try_start()
            return
        if self.paused or self.stopping:
            return
        waited = time.monotonic() - self.waiting_since
        if waited > self.params.lockstep.timeout:
            silent = [f"{COMMAND_SOURCES[arm]} ({topics.ARM_COMMANDS[arm].name})" for arm in self.gate.missing()]
            if not self.decisions.has_used_at(self.scene.step_index):
                silent.append(f"supervisor ({topics.SEGMENT.name})")
            self.get_logger().error(
                f"no command for the state of step {self.scene.step_index} (t = {self.scene.time:.3f} s) "
                f"after {waited:.1f} s: silent: {', '.join(silent)}; stopping the arms safely")
            self.safe_stop()

    def try_start(self) -> None:
        """Start once every wanted node is up and every subscriber the graph knows of each
        topic this node publishes is matched (nothing published at t = 0 is lost)."""
        wanted = set(self.params.lockstep.wait_for_nodes)
        if not wanted <= set(self.get_node_names()) or not self.all_matched():
            self.discovered_at = None
            return
        if self.discovered_at is None:
            self.discovered_at = time.monotonic()
        if time.monotonic() - self.discovered_at < self.params.lockstep.start_grace:
            return
        self.started = True
        self.get_logger().info(f"all nodes up ({sorted(wanted)}); starting at t = 0")
        self.wall_start = time.monotonic()
        self.publish_state()

    def all_matched(self) -> bool:
        for publisher_ in self.publishers:
            known = len(self.get_subscriptions_info_by_topic(publisher_.topic_name))
            if publisher_.get_subscription_count() < known:
                return False
        return True

    def on_command(self, arm: str, msg: JointState) -> None:
        if not self.started or self.stopping:
            return
        refusal = self.gate.offer(arm, step_of_stamp(msg.header.stamp, self.dt), self.scene.step_index, msg.effort)
        if refusal is not None and self.rejection_log.allows(f"{arm} {refusal.kind.name}", time.monotonic()):
            self.get_logger().warning(f"rejected command ({self.gate.rejected} so far): {refusal.message}")

    def missing(self) -> list[Subscription]:
        """The inputs of the current step's advance that have not arrived yet, in the order they
        are expected: the decision the knife executes (two periods old), then the commands of
        the arms still silent, the cutting arm's (the costliest law, as a rule the last) last."""
        missing = [] if self.decisions.has_used_at(self.scene.step_index) else [self.decision_input]
        return missing + [self.command_inputs[arm] for arm in reversed(self.gate.missing())]

    def awaited(self) -> list[Subscription] | None:
        return self.missing()[-1:] if self.started and not (self.paused or self.stopping) else None

    def process(self) -> None:
        k = self.scene.step_index
        if self.missing() or self.paused or self.stopping:
            return
        if end_of_run(k, self.decisions.used_at(k), self.params):
            self.paused = True
            self.get_logger().info(f"the run ends at step {k} (t = {self.scene.time:.3f} s); paused")
            self.status_pub.publish(self.status(convert.stamp_of_step(k, self.dt), topics.RUN_ENDED))
            return
        self.advance()

    def advance(self) -> None:
        commands = self.gate.take()
        passage = self.decisions.used_at(self.scene.step_index).passage
        try:
            self.scene.step(commands, passage)
        except ArmsCellError as exc:
            self.get_logger().error(f"simulation stopped: {exc}")
            self.safe_stop()
            return
        self.publish_state()

    def close(self) -> None:
        self.get_logger().info(f"{self.scene.step_index} periods simulated, "
                               f"{self.scene.step_index + 1} states published")
        self.scene.close()

    def publish_state(self) -> None:
        """The state of the current step: first what the controllers wait on (joint states,
        wrench), then the ground truth (the supervisor's, two periods ahead of its use), the
        camera's input when a frame is due, then what only viewers and the recorder read."""
        scene, k = self.scene, self.scene.step_index
        stamp = convert.stamp_of_step(k, self.dt)
        readings = {arm: scene.reading(arm) for arm in self.arm_names}
        for arm, reading in readings.items():
            self.joint_pubs[arm].publish(
                convert.joint_state(stamp, self.names[arm], reading.q, reading.v, scene.applied_torque[arm]))
        self.wrench_pub.publish(convert.wrench_stamped(stamp, scene.wrench))
        self.truth_pub.publish(convert.float_array(scene.ground_truth().encode(), LAYOUT_LABEL))
        if self.schedule.due(k):
            self.nodes_pub.publish(convert.point_cloud(stamp, scene.tissue.intact_link_nodes()))
            if self.camera is not None:
                self.publish_images(stamp)
        if k % self.clock_every == 0:
            self.clock_pub.publish(ClockMsg(clock=stamp))
        if k >= self.next_pose_step:
            self.next_pose_step = k + self.pose_every
            for arm, reading in readings.items():
                self.pose_pubs[arm].publish(convert.pose_stamped(stamp, reading.tool_rotation, reading.tool_position))
        if self.tf_every is not None and k >= self.next_tf_step:
            self.next_tf_step = k + self.tf_every
            self.tf_pub.publish(convert.tf_message(
                stamp, [edge for arm, reading in readings.items() for edge in self.frames[arm].moving(reading.q)]))
        self.publish_events(stamp)
        if k >= self.next_marker_step:
            self.next_marker_step = k + self.marker_every
            tissue = scene.tissue
            self.marker_pub.publish(convert.link_markers(stamp, tissue.link_endpoints(), tissue.intact))
            if self.params.sim.meat_markers:
                x = tissue.positions
                self.meat_pub.publish(convert.meat_markers(
                    stamp, {muscle: x[triangles] for muscle, triangles in self.surfaces.items()}))
            self.status_pub.publish(self.status(stamp))
        self.waiting_since = time.monotonic()

    def publish_fixed_frames(self) -> None:
        """Once, latched: /tf_static (world -> table top centre, world -> each arm's base) and
        each arm's robot description."""
        table = FrameTransform(WORLD_FRAME, TABLE_FRAME, np.eye(3),  # the table's top centre
                               np.array([*self.params.sim.table_center_xy, self.params.tissue.geometry.table_height]))
        edges = [table] + [self.frames[arm].static() for arm in self.arm_names]
        descriptions = {arm: topics.ARM_DESCRIPTIONS[arm] for arm in self.arm_names}
        self.latched_pubs = {topic.name: self.publisher(topic) for topic in (topics.TF_STATIC, *descriptions.values())}
        self.latched_pubs[topics.TF_STATIC.name].publish(convert.tf_message(convert.stamp_of_step(0, self.dt), edges))
        for arm, topic in descriptions.items():
            self.latched_pubs[topic.name].publish(String(data=self.frames[arm].description()))

    def publish_images(self, stamp) -> None:
        """The eye-in-hand camera's colour and depth images of the current state, and its intrinsics."""
        rgb, depth = self.scene.render_camera()
        color_pub, depth_pub, info_pub = self.image_pubs
        color_pub.publish(convert.image(stamp, self.optical_frame, rgb))
        depth_pub.publish(convert.image(stamp, self.optical_frame, depth))
        info_pub.publish(convert.camera_info(stamp, self.optical_frame, self.camera))

    def publish_events(self, stamp) -> None:
        """The cut, break and damage events logged since the last state, one status each."""
        tissue = self.scene.tissue
        logs = (tissue.cut_events, tissue.break_events, tissue.damage.events)
        shown = self.events_shown
        if all(len(log) == n for log, n in zip(logs, shown)):
            return
        cuts, breaks, damage = (log[n:] for log, n in zip(logs, shown))
        self.events_shown = tuple(len(log) for log in logs)
        self.events_pub.publish(convert.diagnostic_array(stamp, convert.event_statuses(cuts, breaks, damage)))

    # -- safe stop, services ----------------------------------------------------------------
    def safe_stop(self) -> None:
        """Brake and hold both arms for ``lockstep.hold_time`` (arms_cell.control.brake), then exit 3."""
        self.stopping = True
        rate = self.params.lockstep.hold_damping
        passage = self.decisions.used_at(self.scene.step_index).passage if self.decisions.has_used_at(
            self.scene.step_index) else 0
        for _ in range(int(round(self.params.lockstep.hold_time / self.dt))):
            torques = {}
            for arm in self.arm_names:
                reading = self.scene.reading(arm)
                wrench = self.scene.wrench if arm == "pulling_arm" else None
                torques[arm] = brake_torque(self.scene.models[arm], reading.q, reading.v, rate, wrench)
            self.scene.step(torques, passage)
            self.publish_state()
        speeds = {arm: float(np.abs(self.scene.reading(arm).v).max()) for arm in self.arm_names}
        self.get_logger().error(f"arms held at step {self.scene.step_index}; joint speeds (rad/s) {speeds}")
        raise SystemExit(ExitCode.NODE_FAILED)

    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """A new scene at t = 0, and a new gate over its arms' guards: no command held for the
        old state is integrated, and the counters start again with the new arms' clamp counts."""
        self.scene.close()
        self.scene = Scene(self.params, gui=self.params.sim.gui)
        self.gate = CommandGate({arm: self.scene.arms[arm].guard for arm in self.arm_names})
        self.reset_periodic()
        response.success, response.message = True, "reset to t = 0"
        if self.started:
            self.publish_state()
        return response

    def on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self.paused = bool(request.data)
        response.success = True
        response.message = f"{'paused' if self.paused else 'running'} at step {self.scene.step_index}"
        if not self.paused:
            self.process()
        self.waiting_since = time.monotonic()
        return response

    def status(self, stamp, message: str = "running") -> object:
        """/sim/status: the run's counters and the real-time factor since the first state;
        ``message`` is "running", or ``topics.RUN_ENDED`` once the run is over."""
        tissue = self.scene.tissue
        wall = max(time.monotonic() - self.wall_start, 1e-9)
        values = {
            "step": self.scene.step_index, "sim_time_s": f"{self.scene.time:.3f}",
            "links_intact": tissue.n_intact, "links_total": tissue.n_links,
            "muscle_damage": tissue.damage.count(), "rejected_commands": self.gate.rejected,
            "torque_clamps_cutting_arm": self.scene.arms["cutting_arm"].guard.clamp_count,
            "torque_clamps_pulling_arm": self.scene.arms["pulling_arm"].guard.clamp_count,
            "real_time_factor": f"{self.scene.time / wall:.3f}",
        }
        return convert.diagnostic_array(stamp, [convert.diagnostic_status("arms_cell/sim", message, values)])


def main(args: list[str] | None = None) -> None:
    run_node("sim", SimNode, args)


if __name__ == "__main__":
    main()
