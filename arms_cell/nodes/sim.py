"""``sim``: the PyBullet scene and the tissue, stepped in lockstep with the controllers.

Each control period the node publishes the state at t_k (/clock, joint states, tool poses,
wrench, ground truth; when a camera frame is due, the intact link nodes, and with
``vision.source: camera`` the eye-in-hand camera's colour and depth images), then waits until
every arm's effort command stamped t_{k-d} (d = ``sim.command_delay``: 0, the answers to this
state; 1, the robot's timing under FRI, the answers to the previous one, so that the sim
integrates while the controllers answer) and the supervisor's decision used at step k have
arrived, and only then advances to t_{k+1} (while k < d the arms hold: the brake law). A
command that does not come within ``lockstep.timeout`` (wall-clock seconds) stops the arms
safely (the model-based brake of :mod:`arms_cell.control.brake`), names the
silent node, and ends the node with exit code 3. A malformed command (wrong length,
non-finite, or stamped for a state no coming period answers) is rejected with a log line and
never integrated. Whenever it stops advancing (the run's end, a pause, a safe stop) it says so
at once on /sim/status ('run ended', 'paused', 'arms held'), stamped with the state it holds.
A stop signal (SIGINT, SIGTERM, SIGHUP; the launcher's end) mid-run stops the arms safely too,
then the node exits 3; before time starts or after the run's end it ends the node at once.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import Int64, String
from std_srvs.srv import SetBool, Trigger

from arms_cell.cell.lockstep import CommandGate, RateLimitedLog
from arms_cell.cell.tasks import hold_torques
from arms_cell.cell.timing import end_of_run
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, follow_supervisor, run_node
from arms_cell.nodes.lifeline import LAUNCHER_NODE, launcher_pid
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.publications import SimPublications, sim_status, wire
from arms_cell.nodes.qos import RECORDER_SLACK, qos_of
from arms_cell.sim.scene import Scene

#: s the sim waits, after a safe stop, for the recorder to hold its last state (without a
#: recorder: for every reader to acknowledge its last messages) before it exits; bounded, as a
#: dead reader never acknowledges
DELIVERY_TIMEOUT = 2.0
#: Which node sends each arm's commands.
COMMAND_SOURCES = {"cutting_arm": "cutting_controller", "pulling_arm": "pulling_controller",
                   "camera_arm": "camera_controller"}


class SimNode(DrainingNode):
    def __init__(self) -> None:
        super().__init__("sim")
        self.params = declare_cell_parameters(self)
        self.scene = Scene(self.params, gui=self.params.sim.gui)
        self.get_logger().info(self.scene.integration_note)
        self.dt = self.scene.dt
        self.arm_names = self.scene.arm_names
        self.outputs = SimPublications(self.params, self.scene)
        self.pubs = {topic.name: self.publisher(topic) for topic in self.outputs.topics}
        self.command_inputs = {
            arm: self.subscribe(JointState, topics.ARM_COMMANDS[arm].name, lambda msg, a=arm: self.on_command(a, msg))
            for arm in self.arm_names}
        self.decisions, self.decision_input = follow_supervisor(self, self.params)
        self.create_service(Trigger, topics.RESET_SERVICE, self.on_reset)
        recorded = "recorder" in self.params.lockstep.wait_for_nodes
        self.recorder_hears = not recorded  # no recorder: nothing to wait for
        self.create_subscription(String, topics.RECORDER_HEARS, self.on_recorder_hears, qos_of(topics.RECORDER_HEARS))
        self.recorded_through = -1  # the recorder's last word: the bag holds every period through this step
        self.recorder_input = (self.subscribe(Int64, topics.RECORDER_RECORDED, self.on_recorded)
                               if recorded else None)
        self.create_service(SetBool, topics.PAUSE_SERVICE, self.on_pause)
        self.gate = self.new_gate()
        self.rejection_log = RateLimitedLog(1.0)
        self.paused = False
        self.started = False
        self.ended = False  # the run's end is reached: the sim holds its last state
        self.stopping = False
        self.stop_asked = ""  # why the arms are to be stopped safely at the watchdog's next round
        self.waiting_since = time.monotonic()
        self.wall_start = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self.watchdog, clock=steady)

    # -- lockstep ---------------------------------------------------------------------------
    def watchdog(self) -> None:
        if self.stop_asked and not self.stopping:
            self.get_logger().error(f"{self.stop_asked} at step {self.scene.step_index}; stopping the arms safely")
            self.safe_stop()
        if not self.started or self.paused or self.stopping:
            return
        waited = time.monotonic() - self.waiting_since
        if waited > self.params.lockstep.timeout:
            silent = [f"{COMMAND_SOURCES[arm]} ({topics.ARM_COMMANDS[arm].name})"
                      for arm in self.gate.missing(self.scene.step_index)]
            if not self.decisions.has_used_at(self.scene.step_index):
                silent.append(f"supervisor ({topics.SEGMENT.name})")
            if self.recorder_behind():
                silent.append(f"recorder ({topics.RECORDER_RECORDED}: the bag holds every period through step "
                              f"{self.recorded_through})")
            self.get_logger().error(
                f"no command for the state of step {self.scene.step_index} (t = {self.scene.time:.3f} s) "
                f"after {waited:.1f} s: silent: {', '.join(silent)}; stopping the arms safely")
            self.safe_stop()

    def on_recorder_hears(self, msg: String) -> None:
        self.recorder_hears = True

    def on_recorded(self, msg: Int64) -> None:
        self.recorded_through = msg.data

    def recorder_behind(self) -> bool:
        """Whether the next period waits for the recorder: it is more than RECORDER_SLACK periods
        behind (beyond that, what a writer keeps for it would be overwritten)."""
        return self.recorder_input is not None and self.scene.step_index - self.recorded_through > RECORDER_SLACK

    def graph_missing(self) -> str:
        """What :meth:`DrainingNode.graph_missing` says, whether the recorder hears every node,
        and (started by the launcher) whether the launcher's subscription to /sim/status is
        known, so matched: the run's end is said once, volatile, and a launcher that matched
        later would wait for it for good (a short run on a loaded machine can end within the
        second a late discovery takes)."""
        missing = super().graph_missing()
        if missing:
            return missing
        if not self.recorder_hears:
            return f"the recorder's word on {topics.RECORDER_HEARS}"
        if launcher_pid() is None:
            return ""
        status_readers = {info.node_name for info in self.get_subscriptions_info_by_topic(topics.SIM_STATUS.name)}
        if LAUNCHER_NODE in status_readers:
            return ""
        return f"the launcher's node '{LAUNCHER_NODE}' on {topics.SIM_STATUS.name}"

    def start(self) -> None:
        """Once every wanted node is up and every subscriber of each topic this node publishes
        is matched (nothing published at t = 0 is lost): the latched messages, the state at
        t = 0, and the periods that need no answer (the hold while k < sim.command_delay)."""
        self.started = True
        self.get_logger().info(f"all nodes up ({sorted(self.params.lockstep.wait_for_nodes)}); starting at t = 0")
        for name, msg in self.outputs.fixed():  # the latched ones: /tf_static, the robot descriptions
            self.pubs[name].publish(msg)
        self.wall_start = time.monotonic()
        self.publish_state()
        self.process()

    def on_command(self, arm: str, msg: JointState) -> None:
        if not self.started or self.stopping:
            return
        refusal = self.gate.offer(arm, step_of_stamp(msg.header.stamp, self.dt), self.scene.step_index, msg.effort)
        if refusal is not None and self.rejection_log.allows(f"{arm} {refusal.kind.name}", time.monotonic()):
            self.get_logger().warning(f"rejected command on {topics.ARM_COMMANDS[arm].name} "
                                      f"({self.gate.rejected} so far): {refusal.message}")

    def missing(self) -> list[Subscription]:
        """The inputs of the current step's advance that have not arrived yet, in the order they
        are expected: the recorder's word when it lags, the decision the knife executes (two
        periods old), then the commands of the arms still silent, the cutting arm's (the
        costliest law, as a rule the last) last."""
        k = self.scene.step_index
        missing = [self.recorder_input] if self.recorder_behind() else []
        missing += [] if self.decisions.has_used_at(k) else [self.decision_input]
        return missing + [self.command_inputs[arm] for arm in reversed(self.gate.missing(k))]

    def awaited(self) -> list[Subscription] | None:
        return self.missing()[-1:] if self.started and not (self.paused or self.stopping) else None

    def process(self) -> None:
        """Advance while every input of the next period is in: with a command delay, the answers
        a period integrates may have been taken with those to an earlier state."""
        while self.started and not (self.missing() or self.paused or self.stopping):
            k = self.scene.step_index
            if end_of_run(k, self.decisions.used_at(k), self.params):
                self.paused = self.ended = True
                self.get_logger().info(f"the run ends at step {k} (t = {self.scene.time:.3f} s); paused")
                self.say_holding(topics.RUN_ENDED)
                return
            self.advance()

    def advance(self) -> None:
        """Period k under the answers to state k - d (the hold while k < d), its events labelled
        with the passage of the decision those answers used."""
        k = self.scene.step_index
        commands = self.gate.take(k)
        if commands is None:
            commands = hold_torques(self.scene, self.params.lockstep.hold_damping)
        passage = self.decisions.used_at(k - self.gate.delay).passage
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
        """The state of the current step (:meth:`SimPublications.state`), each message as soon
        as it is built: what the controllers wait on first."""
        for name, msg in self.outputs.state(self.scene, self.scene.render_camera, self.status):
            self.pubs[name].publish(wire(name, msg))
        self.waiting_since = time.monotonic()

    # -- safe stop, services ----------------------------------------------------------------
    def safe_stop(self) -> None:
        """Brake and hold both arms for ``lockstep.hold_time`` (arms_cell.control.brake), saying
        so on /sim/status as it begins and ends, then exit 3."""
        self.stopping = True
        self.pubs[topics.SIM_STATUS.name].publish(
            self.status(convert.stamp_of_step(self.scene.step_index, self.dt), topics.STOPPING_ARMS))
        passage = self.decisions.used_at(self.scene.step_index).passage if self.decisions.has_used_at(
            self.scene.step_index) else 0
        for _ in range(int(round(self.params.lockstep.hold_time / self.dt))):
            self.scene.step(hold_torques(self.scene, self.params.lockstep.hold_damping), passage)
            self.publish_state()
        speeds = {arm: float(np.abs(self.scene.reading(arm).v).max()) for arm in self.arm_names}
        self.get_logger().error(f"arms held at step {self.scene.step_index}; joint speeds (rad/s) {speeds}")
        self.say_holding(topics.ARMS_HELD)
        if self.recorder_input is not None:
            self.await_recorder(DELIVERY_TIMEOUT)
        else:
            self.deliver(DELIVERY_TIMEOUT)
        raise SystemExit(ExitCode.NODE_FAILED)

    def await_recorder(self, timeout: float) -> None:
        """Wait (at most ``timeout`` s) until the recorder says the bag holds the current state:
        before the node exits, so its last messages are not lost with it (a reader that died,
        the launcher's, is not waited for)."""
        deadline = time.monotonic() + timeout
        while self.recorded_through < self.scene.step_index and (left := deadline - time.monotonic()) > 0:
            if self.loop.wait(left, [self.recorder_input]):
                self.loop.take_all()

    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """A new scene at t = 0, and a new gate over its arms' guards: no command held for the
        old state is integrated, and the counters start again with the new arms' clamp counts."""
        self.scene.close()
        self.scene = Scene(self.params, gui=self.params.sim.gui)
        self.gate = self.new_gate()
        self.ended = False
        self.outputs.reset(self.scene.step_index)
        response.success, response.message = True, "reset to t = 0"
        if self.started:
            self.publish_state()
            self.process()  # the hold periods, as at the start
        return response

    def new_gate(self) -> CommandGate:
        """A gate over the scene's arms' guards, at the cell's command delay."""
        guards = {arm: self.scene.arms[arm].guard for arm in self.arm_names}
        return CommandGate(guards, self.params.sim.command_delay)

    def on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        was_paused, self.paused = self.paused, bool(request.data)
        response.success = True
        response.message = f"{'paused' if self.paused else 'running'} at step {self.scene.step_index}"
        if self.paused and not was_paused and self.started:
            self.say_holding(topics.PAUSED)
        if not self.paused:
            self.process()
        self.waiting_since = time.monotonic()
        return response

    def on_stop_signal(self, name: str) -> None:
        """Mid-run (time started, the run's end not reached): brake and hold the arms at the
        watchdog's next round (then exit 3), as a robot's driver does when it is told to stop;
        before the start, after the run's end or during the hold: end at once."""
        if self.started and not (self.ended or self.stopping or self.stop_asked):
            self.stop_asked = name
        else:
            raise KeyboardInterrupt

    def say_holding(self, message: str) -> None:
        """/sim/status at once with ``message`` (one of topics.HOLDING): the sim holds the
        current state, the last of the run so far (what the recorder waits for before closing)."""
        stamp = convert.stamp_of_step(self.scene.step_index, self.dt)
        self.pubs[topics.SIM_STATUS.name].publish(self.status(stamp, message))

    def status(self, stamp, message: str = "running") -> object:
        """/sim/status (:func:`sim_status`), its real-time factor since the first state."""
        return sim_status(self.scene, stamp, self.gate.rejected, time.monotonic() - self.wall_start, message)


def main(args: list[str] | None = None) -> None:
    run_node("sim", SimNode, args)


if __name__ == "__main__":
    main()
