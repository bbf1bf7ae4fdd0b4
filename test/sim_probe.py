"""The sim alone on its own ROS domain, and a node of the test in the place of the rest of the
cell: the one node the sim waits for, it sees the arms' states and the ground truth, sends the
effort commands and calls the sim's services."""

from __future__ import annotations

import subprocess
import threading
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any, TypeVar

import pytest
import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from arms_cell_interfaces.msg import GroundTruth as GroundTruthMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from std_srvs.srv import SetBool

from arms_cell.interfaces import topics
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.launch import node_environment
from arms_cell.nodes.convert import stamp_of_step
from arms_cell.nodes.qos import qos_of
from cell_config import overlay
from waiting import Description, spin_until, wait_until

T = TypeVar("T")
ARMS = ("cutting_arm", "pulling_arm")
DT = 1e-3  # s, the default control period


class SimProbe:
    """``sim`` started with ``values`` over the defaults, waiting for this probe (node ``name``)."""

    def __init__(self, directory: Path, domain: int, name: str, values: dict[str, Any]) -> None:
        config = overlay(directory, {"lockstep.wait_for_nodes": [name], "lockstep.start_grace": 0.5, **values})
        self.sim = subprocess.Popen(["sim", "--ros-args", "--params-file", str(config)], env=node_environment(domain),
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []  # what the sim says, as it says it
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.states: dict[str, list[JointState]] = {arm: [] for arm in ARMS}
        for arm in ARMS:
            topic = topics.ARM_JOINTS[arm].name
            self.node.create_subscription(JointState, topic, self.states[arm].append, qos_of(topic))
        self.truths: list[list[float]] = []
        self.node.create_subscription(GroundTruthMessage, topics.GROUND_TRUTH.name,
                                      lambda msg: self.truths.append(GroundTruth.of_message(msg, DT).encode()),
                                      qos_of(topics.GROUND_TRUTH.name))
        # The pulling arm's writer has depth 1: a command on it is acknowledged at once (a deeper
        # one waits for its periodic heartbeat, 3 s), so the test can know the sim holds it.
        command_qos = qos_of(topics.CUTTING_COMMAND.name)
        self.publishers = {
            "cutting_arm": self.node.create_publisher(JointState, topics.CUTTING_COMMAND.name, command_qos),
            "pulling_arm": self.node.create_publisher(JointState, topics.PULLING_COMMAND.name, QoSProfile(
                depth=1, reliability=command_qos.reliability, durability=command_qos.durability))}
        self.pause = self.node.create_client(SetBool, topics.PAUSE_SERVICE)

    def __enter__(self) -> SimProbe:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
        if self.sim.poll() is None:
            self.sim.kill()
            self.sim.wait()
        self.reader.join(timeout=10)

    def _read(self) -> None:
        for line in self.sim.stdout:
            self.lines.append(line)

    def output(self) -> str:
        """What the sim has said so far."""
        return "".join(self.lines)

    def until(self, predicate: Callable[[], T], timeout: float, what: Description) -> T:
        """Spin the probe until ``predicate`` holds (:func:`waiting.spin_until`)."""
        return spin_until(self.executor, predicate, timeout, what, interval=0.1)

    def wait_for_output(self, texts: list[str], timeout: float = 30) -> None:
        """Until the sim has said each of ``texts``."""
        wait_until(lambda: all(text in self.output() for text in texts), timeout,
                   lambda: f"{texts} from the sim, which said:\n{self.output()}")

    def start(self) -> None:
        """Until the sim has published its first state, hears the probe's commands, and serves."""
        self.until(lambda: all(self.states.values()) and self.truths, 60, "the sim's first state")
        self.until(lambda: all(p.get_subscription_count() >= 1 for p in self.publishers.values()), 30,
                   "the probe's command publishers to match the sim's subscriptions")
        assert self.pause.wait_for_service(timeout_sec=30), "the sim offers no pause service"

    def command(self, arm: str, effort: list[float], step: int = 0) -> None:
        """``arm``'s effort command, stamped for ``step``."""
        self.publishers[arm].publish(JointState(header=Header(stamp=stamp_of_step(step, DT)),
                                                effort=[float(e) for e in effort]))

    def held(self, arm: str) -> None:
        """Until the sim has the commands sent for ``arm`` (at once for the pulling arm; for the
        cutting arm, whose writer is deep, at its next heartbeat: up to 3 s)."""
        assert self.publishers[arm].wait_for_all_acked(Duration(seconds=10)), f"the sim did not take {arm}'s command"

    def call(self, client: Any, request: Any) -> Any:
        """``client``'s answer to ``request``."""
        assert client.wait_for_service(timeout_sec=30), f"the sim offers no {client.srv_name}"
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=10)
        assert future.done() and future.result() is not None, f"{client.srv_name} did not answer"
        return future.result()

    def sim_step(self) -> str:
        """The sim's own account of its step: resuming answers 'running at step N'. Asked once
        the sim has acted on the commands awaited before, so the answer comes after them."""
        answer = self.call(self.pause, SetBool.Request(data=False)).message
        self.executor.spin_once(timeout_sec=0)  # a state already delivered is counted
        return answer

    def fail(self, why: str) -> None:
        """Fail the test with ``why`` and all the sim said (it is killed first)."""
        self.sim.kill()
        self.reader.join(timeout=10)
        pytest.fail(f"{why}; {len(self.states['cutting_arm'])} states; the sim said:\n{self.output()}")
