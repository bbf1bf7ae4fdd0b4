"""``sim``: the PyBullet scene and the tissue, stepped in lockstep with the controllers.

Each control period the node publishes the state at t_k (/clock, joint states, tool poses,
wrench, ground truth; the intact link nodes when a camera frame is due), then waits until
both effort commands stamped t_k have arrived, and only then advances to t_{k+1}. A command
that does not come within ``lockstep.timeout`` (wall-clock seconds) stops the arms safely
(gravity compensation with joint damping), names the silent node, and ends the node with
exit code 3. A malformed command (wrong length, non-finite, or stamped for another state)
is rejected with a log line and never integrated.
"""

from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ArmsCellError
from arms_cell.experiment.runner import RUN_SPECS
from arms_cell.model.arms import ARM_NAMES, ARM_SPECS
from arms_cell.interfaces import topics
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, publisher, run_node
from arms_cell.nodes.parameters import declare_and_validate
from arms_cell.nodes.qos import LOCKSTEP_QOS
from arms_cell.sim.bullet_arm import CommandError
from arms_cell.sim.scene import SCENE_SPECS, Scene
from arms_cell.timing import LOCKSTEP_SPECS, camera_schedule
from arms_cell.vision.camera import CAMERA_SPECS

MAX_TIME_SPEC = [s for s in RUN_SPECS if s.name == "run.max_sim_time"]
COMMAND_SOURCES = {"cutting_arm": "cutting_controller", "pulling_arm": "pulling_controller"}
EXIT_SAFE_STOP = 3


class SimNode(DrainingNode):
    def __init__(self) -> None:
        super().__init__("sim")
        specs = ARM_SPECS + SCENE_SPECS + TissueParams.specs("tissue") + LOCKSTEP_SPECS + MAX_TIME_SPEC + [
            s for s in CAMERA_SPECS if s.name in ("camera.rate_hz", "camera.latency")]
        self.params = declare_and_validate(self, specs)
        self.scene = Scene(self.params, TissueParams.from_values(self.params, "tissue"), gui=self.params["sim.gui"])
        self.dt = self.scene.dt
        self.schedule = camera_schedule(self.params)
        self.names = {arm: self.scene.models[arm].joint_names for arm in ARM_NAMES}
        pub = lambda topic: publisher(self, topic, LOCKSTEP_QOS)  # noqa: E731
        self.clock_pub = pub(topics.CLOCK)
        self.joint_pubs = {"cutting_arm": pub(topics.CUTTING_JOINTS), "pulling_arm": pub(topics.PULLING_JOINTS)}
        self.pose_pubs = {"cutting_arm": pub(topics.KNIFE_POSE), "pulling_arm": pub(topics.GRIPPER_POSE)}
        self.wrench_pub = pub(topics.WRENCH)
        self.truth_pub = pub(topics.GROUND_TRUTH)
        self.nodes_pub = pub(topics.LINK_NODES)
        self.marker_pub = pub(topics.LINK_MARKERS)
        self.status_pub = pub(topics.SIM_STATUS)
        for arm, topic in (("cutting_arm", topics.CUTTING_COMMAND), ("pulling_arm", topics.PULLING_COMMAND)):
            self.subscribe(JointState, topic.name, lambda msg, a=arm: self.on_command(a, msg), LOCKSTEP_QOS)
        self.create_service(Trigger, topics.RESET_SERVICE, self.on_reset)
        self.create_service(SetBool, topics.PAUSE_SERVICE, self.on_pause)
        self.commands: dict[str, np.ndarray] = {}
        self.rejected = 0
        self.last_rejection_log: dict[str, float] = {}
        self.paused = False
        self.started = False
        self.discovered_at: float | None = None
        self.stopping = False
        self.exit_code = 0
        self.next_marker_step = 0
        self.next_pose_step = 0
        self.pose_every = max(1, int(round(0.01 / self.dt)))  # tool poses at 100 Hz
        self.clock_every = max(1, int(round(self.params["sim.clock_period"] / self.dt)))
        self.waiting_since = time.monotonic()
        self.wall_start = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self.watchdog, clock=steady)

    # -- lockstep ---------------------------------------------------------------------------
    def watchdog(self) -> None:
        if not self.started:
            self.try_start()
            return
        if self.paused or self.stopping:
            return
        waited = time.monotonic() - self.waiting_since
        if waited > self.params["lockstep.timeout"]:
            missing = [arm for arm in ARM_NAMES if arm not in self.commands]
            silent = ", ".join(f"{COMMAND_SOURCES[a]} ({topics.CUTTING_COMMAND.name if a == 'cutting_arm' else topics.PULLING_COMMAND.name})" for a in missing)
            self.get_logger().error(
                f"no command for the state of step {self.scene.step_index} (t = {self.scene.time:.3f} s) "
                f"after {waited:.1f} s: silent: {silent}; stopping the arms safely")
            self.safe_stop()

    def try_start(self) -> None:
        """Start once every wanted node is up and every subscriber the graph knows of each
        topic this node publishes is matched (nothing published at t = 0 is lost)."""
        wanted = set(self.params["lockstep.wait_for_nodes"])
        if not wanted <= set(self.get_node_names()) or not self.all_matched():
            self.discovered_at = None
            return
        if self.discovered_at is None:
            self.discovered_at = time.monotonic()
        if time.monotonic() - self.discovered_at < self.params["lockstep.start_grace"]:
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
        step = convert.step_of_stamp(msg.header.stamp, self.dt)
        if step != self.scene.step_index:
            self.reject(f"{arm} command stamped for step {step}, the current state is step {self.scene.step_index}")
            return
        try:
            tau = self.scene.arms[arm].guard.check(np.array(msg.effort, dtype=float))
        except CommandError as exc:
            self.reject(str(exc))
            return
        self.commands[arm] = tau

    def process(self) -> None:
        if len(self.commands) == len(ARM_NAMES) and not self.paused and not self.stopping:
            if self.scene.time >= self.params["run.max_sim_time"]:
                self.paused = True
                self.get_logger().info(f"run.max_sim_time reached at step {self.scene.step_index}; paused")
                self.status_pub.publish(self.status(convert.stamp_of_step(self.scene.step_index, self.dt)))
                return
            self.advance()

    def close(self) -> None:
        self.get_logger().info(f"{self.scene.step_index} periods simulated, "
                               f"{self.scene.step_index + 1} states published")
        self.scene.close()

    def reject(self, reason: str) -> None:
        """Count and log a rejected command, each kind of reason at most once a second."""
        self.rejected += 1
        kind = reason.split(":")[0] + reason.split(":")[1][:12] if ":" in reason else reason[:30]
        now = time.monotonic()
        if now - self.last_rejection_log.get(kind, -np.inf) >= 1.0:
            self.last_rejection_log[kind] = now
            self.get_logger().warning(f"rejected command ({self.rejected} so far): {reason}")

    def advance(self) -> None:
        try:
            self.scene.step(self.commands["cutting_arm"], self.commands["pulling_arm"])
        except ArmsCellError as exc:
            self.get_logger().error(f"simulation stopped: {exc}")
            self.safe_stop()
            return
        self.commands = {}
        self.publish_state()

    def publish_state(self) -> None:
        scene, k = self.scene, self.scene.step_index
        stamp = convert.stamp_of_step(k, self.dt)
        if k % self.clock_every == 0:
            self.clock_pub.publish(ClockMsg(clock=stamp))
        show = k >= self.next_pose_step
        if show:
            self.next_pose_step = k + self.pose_every
        for arm in ARM_NAMES:
            reading = scene.reading(arm)
            self.joint_pubs[arm].publish(
                convert.joint_state(stamp, self.names[arm], reading.q, reading.v, scene.applied_torque[arm]))
            if show:
                self.pose_pubs[arm].publish(convert.pose_stamped(stamp, reading.tool_rotation, reading.tool_position))
        self.wrench_pub.publish(convert.wrench_stamped(stamp, scene.wrench))
        error = scene.true_guide_error()
        tissue = scene.tissue
        pull_speed = float(np.linalg.norm(scene.reading("pulling_arm").tool_twist[:3]))
        truth = [k, np.nan if error is None else error, tissue.n_intact, pull_speed, tissue.damage.count(),
                 len(tissue.cut_events), len(tissue.break_events),
                 scene.arms["cutting_arm"].guard.clamp_count, scene.arms["pulling_arm"].guard.clamp_count,
                 tissue.damage.max_depth, *scene.reading("cutting_arm").tool_position,
                 *scene.reading("pulling_arm").tool_position,
                 scene.limit_crossings["cutting_arm"], scene.limit_crossings["pulling_arm"]]
        self.truth_pub.publish(convert.float_array(truth, "arms_cell/ground_truth/v1"))
        if self.schedule.due(k):
            self.nodes_pub.publish(convert.point_cloud(stamp, tissue.intact_link_nodes()))
        if k >= self.next_marker_step:
            self.next_marker_step = k + max(1, int(round(self.params["sim.marker_period"] / self.dt)))
            self.marker_pub.publish(self.markers(stamp))
            self.status_pub.publish(self.status(stamp))
        self.waiting_since = time.monotonic()

    # -- safe stop, services ----------------------------------------------------------------
    def safe_stop(self) -> None:
        """Brake and hold both arms for hold_time, then exit 3.

        The brake is model based, tau = A(q)(-rate q_dot) + H(q, q_dot) (the measured pull on
        the gripper added), so every joint decelerates at the same rate: a plain joint damper
        would be unstable on the light wrist links at this step.
        """
        self.stopping = True
        rate = self.params["lockstep.hold_damping"]
        for _ in range(int(round(self.params["lockstep.hold_time"] / self.dt))):
            torques = {}
            for arm in ARM_NAMES:
                reading, model = self.scene.reading(arm), self.scene.models[arm]
                wrench = self.scene.wrench if arm == "pulling_arm" else None
                torques[arm] = model.inverse_dynamics(reading.q, reading.v, -rate * reading.v, wrench)
            self.scene.step(torques["cutting_arm"], torques["pulling_arm"])
            self.publish_state()
        speeds = {arm: float(np.abs(self.scene.reading(arm).v).max()) for arm in ARM_NAMES}
        self.get_logger().error(f"arms held at step {self.scene.step_index}; joint speeds (rad/s) {speeds}")
        self.exit_code = EXIT_SAFE_STOP
        raise SystemExit(EXIT_SAFE_STOP)

    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.scene.close()
        self.scene = Scene(self.params, TissueParams.from_values(self.params, "tissue"), gui=self.params["sim.gui"])
        self.commands, self.next_marker_step, self.next_pose_step = {}, 0, 0
        response.success, response.message = True, "reset to t = 0"
        if self.started:
            self.publish_state()
        return response

    def on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self.paused = bool(request.data)
        response.success = True
        response.message = f"{'paused' if self.paused else 'running'} at step {self.scene.step_index}"
        if not self.paused and len(self.commands) == len(ARM_NAMES):
            self.advance()
        self.waiting_since = time.monotonic()
        return response

    # -- for people -------------------------------------------------------------------------
    def markers(self, stamp) -> MarkerArray:
        ends = self.scene.tissue.link_endpoints()
        intact = self.scene.tissue.intact
        array = MarkerArray()
        for ns, mask, rgb in (("intact_links", intact, (0.1, 0.8, 0.1)), ("cut_links", ~intact, (0.9, 0.1, 0.1))):
            marker = Marker(header=convert.header(stamp), ns=ns, id=0, type=Marker.LINE_LIST, action=Marker.ADD)
            marker.scale.x = 0.001
            marker.color.r, marker.color.g, marker.color.b, marker.color.a = (*rgb, 1.0)
            marker.pose.orientation.w = 1.0
            for a, b in ends[mask]:
                marker.points.append(convert.Point(x=float(a[0]), y=float(a[1]), z=float(a[2])))
                marker.points.append(convert.Point(x=float(b[0]), y=float(b[1]), z=float(b[2])))
            array.markers.append(marker)
        return array

    def status(self, stamp) -> DiagnosticArray:
        tissue = self.scene.tissue
        wall = max(time.monotonic() - self.wall_start, 1e-9)
        values = {
            "step": self.scene.step_index, "sim_time_s": f"{self.scene.time:.3f}",
            "links_intact": tissue.n_intact, "links_total": tissue.n_links,
            "muscle_damage": tissue.damage.count(), "rejected_commands": self.rejected,
            "torque_clamps_cutting_arm": self.scene.arms["cutting_arm"].guard.clamp_count,
            "torque_clamps_pulling_arm": self.scene.arms["pulling_arm"].guard.clamp_count,
            "real_time_factor": f"{self.scene.time / wall:.3f}",
        }
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name="arms_cell/sim", message="running",
                                  values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        return DiagnosticArray(header=convert.header(stamp), status=[status])


def main(args: list[str] | None = None) -> None:
    run_node("sim", SimNode, args)


if __name__ == "__main__":
    main()
