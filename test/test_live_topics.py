"""A running cell, as a user meets it (on its own ROS domain): a viewer joining late sees the
present, not a replay of the run's history; services and parameters answer while it steps."""

from __future__ import annotations

import signal
import subprocess
from collections.abc import Iterator

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool
from tf2_msgs.msg import TFMessage

from arms_cell.interfaces import topics
from arms_cell.launch import NODES
from cell_config import QUICK_MOVES, overlay
from waiting import spin_until

pytestmark = pytest.mark.integration

DOMAIN = 81
JOINED_AFTER_NS = 300_000_000  # the viewer joins once the run is past 0.3 s of sim time


def stamp_ns(msg) -> int:
    """A message's stamp (its header's, or /clock's), ns."""
    time = msg.clock if isinstance(msg, Clock) else msg.header.stamp
    return time.sec * 1_000_000_000 + time.nanosec


class Viewer:
    """A node of the test on the cell's domain, and the latest joint-state stamp it has seen."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=DOMAIN)
        self.node = Node("late_viewer", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.progress: list[int] = []
        self.node.create_subscription(JointState, topics.CUTTING_JOINTS.name,
                                      lambda m: self.progress.append(stamp_ns(m)), 10)

    def until(self, predicate, what: str, timeout: float = 120):
        return spin_until(self.executor, predicate, timeout, what)

    def call(self, service_type: type, name: str, request):
        client = self.node.create_client(service_type, name)
        self.until(lambda: client.service_is_ready(), f"service {name}")
        future = client.call_async(request)
        self.until(future.done, f"an answer from {name}")
        return future.result()


@pytest.fixture(scope="module")
def viewer(tmp_path_factory) -> Iterator[Viewer]:
    """A cell running experiment 2, and a viewer that has seen it pass 0.3 s of sim time."""
    base = tmp_path_factory.mktemp("live")
    launcher = subprocess.Popen(["cell", "--experiment", "2", "--out", str(base / "run"), "--params-file",
                                 str(overlay(base, QUICK_MOVES)), "--domain", str(DOMAIN)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    viewer = Viewer()
    try:
        viewer.until(lambda: viewer.progress and viewer.progress[-1] >= JOINED_AFTER_NS,
                     "the run to pass 0.3 s of sim time", timeout=300)
        yield viewer
    finally:
        rclpy.try_shutdown(context=viewer.context)
        launcher.send_signal(signal.SIGINT)
        launcher.communicate(timeout=120)


def test_late_subscribers_receive_current_stamps_first(viewer: Viewer) -> None:
    joined_at = viewer.progress[-1]
    # A default subscriber, and one with the publisher's durability (what `ros2 topic echo` picks).
    offered = viewer.node.get_publishers_info_by_topic(topics.CLOCK.name)[0].qos_profile.durability
    first: dict[str, int] = {}
    for key, cls, topic, qos in (
            ("clock, default QoS", Clock, topics.CLOCK.name, QoSProfile(depth=10)),
            ("clock, echo's QoS", Clock, topics.CLOCK.name, QoSProfile(depth=10, durability=offered)),
            ("joint states, default QoS", JointState, topics.CUTTING_JOINTS.name, QoSProfile(depth=10))):
        viewer.node.create_subscription(cls, topic, lambda m, k=key: first.setdefault(k, stamp_ns(m)), qos)
    viewer.until(lambda: len(first) == 3, "a message on every late subscription")
    stale = {key: stamp for key, stamp in first.items() if stamp < joined_at}
    assert not stale, f"replayed history (ns, joined at {joined_at}): {stale}"


def test_a_late_tf_listener_gets_the_static_frames_the_descriptions_and_live_frames(viewer: Viewer) -> None:
    """What tf2's listener and RViz's RobotModel subscribe with: /tf_static and the descriptions
    transient-local (published once, at start, long before this reader), /tf volatile depth 100."""
    joined_at = viewer.progress[-1]
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got: dict[str, object] = {}
    for key, cls, topic, qos in (
            ("static", TFMessage, topics.TF_STATIC.name, latched),
            ("cutting description", String, topics.CUTTING_DESCRIPTION.name, latched),
            ("pulling description", String, topics.PULLING_DESCRIPTION.name, latched),
            ("tf", TFMessage, topics.TF.name, QoSProfile(depth=100))):
        viewer.node.create_subscription(cls, topic, lambda m, k=key: got.setdefault(k, m), qos)
    viewer.until(lambda: len(got) == 4, "/tf_static, both descriptions and /tf")
    assert {t.child_frame_id for t in got["static"].transforms} == {"table", "cutting_arm/link_0",
                                                                     "pulling_arm/link_0"}
    assert "cutting_arm/knife_tip" in got["cutting description"].data
    assert "pulling_arm/gripper_tip" in got["pulling description"].data
    live = got["tf"].transforms
    assert {"cutting_arm/knife_tip", "pulling_arm/gripper_tip"} <= {t.child_frame_id for t in live}
    assert stamp_ns(live[0]) >= joined_at


def test_pause_and_parameters_answer_while_the_cell_steps(viewer: Viewer) -> None:
    paused = viewer.call(SetBool, topics.PAUSE_SERVICE, SetBool.Request(data=True))
    assert paused.success and paused.message.startswith("paused at step")
    resumed = viewer.call(SetBool, topics.PAUSE_SERVICE, SetBool.Request(data=False))
    assert resumed.success and resumed.message.startswith("running at step")
    moved_from = viewer.progress[-1]
    viewer.until(lambda: viewer.progress[-1] > moved_from, "the cell to step on after the pause")
    for node in NODES:
        answer = viewer.call(GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=["use_sim_time"]))
        assert [value.bool_value for value in answer.values] == [True], node
