"""Tests of the recorder node (real processes, real DDS) and of declare_and_validate.

Each test talks to its own recorder process on its own ROS domain; the bags are read back with
rosbags, with rclpy's deserializer (field equality) and with arms_cell.bag's reader.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseStamped, TransformStamped, Vector3, Wrench, WrenchStamped
from mcap.reader import make_reader
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import ParameterType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell.bag import load_metadata, read_bag, topic_counts
from arms_cell.errors import ConfigError
from arms_cell.exit_codes import ExitCode
from arms_cell.nodes.parameters import declare_and_validate
from arms_cell.nodes.recorder import READY_FILE, STOP_SERVICE
from arms_cell.config.spec import ParamSpec
from waiting import wait_until

REPO = Path(__file__).resolve().parents[1]
BURST = 20_000  # JointState messages published as fast as a Python publisher can
# The test's publishers keep every message, so any loss is the recorder's; transient-local as
# every publisher of the cell (arms_cell/nodes/qos.py), which the recorder asks for.
PUBLISHER_QOS = QoSProfile(depth=BURST + 1000, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: For a topic that carries a single message: the writer keeps it, and (its history full) asks
#: for its acknowledgement at once, where a deeper writer waits for its periodic heartbeat (3 s).
ONE_MESSAGE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _stamp(i: int) -> Time:
    return Time(sec=100 + i, nanosec=7 * i + 1)


def _ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _mixed(i: int) -> list[tuple[str, Any]]:
    """Message ``i`` of each of eight topics (stamped, /clock, and two without a header)."""
    header = Header(stamp=_stamp(i), frame_id=f"frame_{i}")
    pose = Pose(position=Point(x=0.01 * i, y=-0.2, z=0.35))
    return [
        ("/cutting_arm/joint_states", JointState(
            header=header, name=[f"lwr_joint_{j}" for j in range(1, 8)],
            position=[0.1 * j + i for j in range(7)], velocity=[-0.5 * j for j in range(7)],
            effort=[176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0 - i])),
        ("/cutting_arm/tool_pose", PoseStamped(header=header, pose=pose)),
        ("/pulling_arm/wrench", WrenchStamped(header=header, wrench=Wrench(
            force=Vector3(x=0.0, y=100.0 + i, z=-3.5), torque=Vector3(x=0.25)))),
        ("/clock", Clock(clock=_stamp(i))),
        ("/tf", TFMessage(transforms=[TransformStamped(header=header, child_frame_id=f"tool_{i}")])),
        ("/sim/link_markers", MarkerArray(markers=[Marker(
            header=header, ns="links", id=i, type=Marker.LINE_LIST,
            points=[Point(x=0.5 * p, z=0.27) for p in range(4)])])),
        ("/sim/status", DiagnosticArray(header=header, status=[DiagnosticStatus(
            level=DiagnosticStatus.OK, name="sim", message=f"step {i}",
            values=[KeyValue(key="links", value=str(400 - i))])])),
        ("/vision/guide_line", PathMsg(header=header, poses=[
            PoseStamped(header=header, pose=pose) for _ in range(3)])),
    ]


def _burst(i: int) -> JointState:
    return JointState(header=Header(stamp=Time(sec=1000, nanosec=1000 * i)),
                      name=[f"lwr_joint_{j}" for j in range(1, 8)],
                      position=[0.001 * i] * 7, velocity=[0.5] * 7, effort=[1.0] * 7)


# --- processes and peers ---------------------------------------------------------------------


class Recorder:
    """A recorder process; stderr (where ROS logs go) is kept in a file."""

    def __init__(self, tmp: Path, domain: int, *params: str, sim_time: bool = False) -> None:
        self.log = tmp / "recorder.log"
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain),
               "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
               "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
        args = ["-p", f"use_sim_time:={str(sim_time).lower()}"]
        for param in params:
            args += ["-p", param]
        with self.log.open("wb") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "arms_cell.nodes.recorder", "--ros-args", *args],
                cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=log)

    def stderr(self) -> str:
        return self.log.read_text()

    def wait_ready(self, bag: Path, timeout_s: float = 30.0) -> None:
        def ready() -> bool:
            assert self.process.poll() is None, f"recorder exited early:\n{self.stderr()}"
            return (bag / READY_FILE).exists()

        wait_until(ready, timeout_s, lambda: f"the recorder's {bag / READY_FILE}:\n{self.stderr()}")
        assert "recorder ready" in self.stderr()

    def wait(self, timeout_s: float = 30.0) -> int:
        return self.process.wait(timeout=timeout_s)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


@pytest.fixture
def recorders() -> Iterator[list[Recorder]]:
    """The test's recorder processes, killed at the end if still running."""
    started: list[Recorder] = []
    yield started
    for recorder in started:
        recorder.kill()


@contextmanager
def peer(domain: int, monkeypatch: pytest.MonkeyPatch) -> Iterator[Node]:
    """An rclpy node on ``domain`` in a fresh context."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_recorder_peer", context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def _publishers(node: Node, types: dict[str, type], qos: QoSProfile = PUBLISHER_QOS) -> dict[str, Any]:
    publishers = {topic: node.create_publisher(cls, topic, qos)
                  for topic, cls in types.items()}
    wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), 20.0,
               f"the recorder's subscriptions to match the publishers of {sorted(types)}")
    return publishers


def _assert_acked(*publishers: Any, timeout_s: float = 10.0) -> None:
    """Wait until the recorder's (reliable) readers hold every message published so far
    (at once with ONE_MESSAGE_QOS)."""
    for publisher in publishers:
        assert publisher.wait_for_all_acked(Duration(seconds=timeout_s)), \
            f"the recorder did not acknowledge the messages on {publisher.topic_name} in {timeout_s} s"


def _bag_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """(log time, CDR bytes) per topic, read with rosbags, which must decode every message."""
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with AnyReader([bag]) as reader:
        for connection, log_time, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            out[connection.topic].append((log_time, raw))
    return out


def _assert_indexed(bag: Path, count: int, compression: str = "zstd") -> None:
    """The file ends with a summary (chunk indexes, statistics); metadata.yaml is final."""
    with open(bag / f"{bag.name}_0.mcap", "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.chunk_indexes
    assert {index.compression for index in summary.chunk_indexes} == {compression}
    assert summary.statistics is not None and summary.statistics.message_count == count
    assert load_metadata(bag)["message_count"] == count


# --- the recorder ----------------------------------------------------------------------------


@pytest.mark.integration
def test_records_every_message_and_stops_on_sigint(
    tmp_path: Path, recorders: list[Recorder], monkeypatch: pytest.MonkeyPatch
) -> None:
    bag = tmp_path / "run"
    recorders.append(recorder := Recorder(tmp_path, 61, f"recorder.output:={bag}"))
    recorder.wait_ready(bag)
    mixed = [_mixed(i) for i in range(40)]
    burst = [_burst(i) for i in range(BURST)]
    with peer(61, monkeypatch) as node:
        types = {topic: type(message) for topic, message in mixed[0]}
        publishers = _publishers(node, {**types, "/pulling_arm/joint_states": JointState})
        start_ns = time.time_ns()
        for messages in mixed:
            for topic, message in messages:
                publishers[topic].publish(message)
        t0 = time.perf_counter()
        for message in burst:
            publishers["/pulling_arm/joint_states"].publish(message)
        published_s = time.perf_counter() - t0
        recorder.process.send_signal(signal.SIGINT)
        assert recorder.wait() == 0, recorder.stderr()
        recorded_s = time.perf_counter() - t0
        end_ns = time.time_ns()
    print(f"\n{BURST} JointState published in {published_s:.2f} s ({BURST / published_s:.0f}/s), "
          f"all recorded and the bag closed {recorded_s:.2f} s after the first "
          f"({BURST / recorded_s:.0f}/s)")

    expected: dict[str, list[Any]] = defaultdict(list)
    for messages in mixed:
        for topic, message in messages:
            expected[topic].append(message)
    expected["/pulling_arm/joint_states"] = burst
    got = _bag_messages(bag)
    assert {topic: len(m) for topic, m in got.items()} == {t: len(m) for t, m in expected.items()}
    for topic, messages in expected.items():
        cls = type(messages[0])
        assert [deserialize_message(raw, cls) for _, raw in got[topic]] == messages, topic
        times = [log_time for log_time, _ in got[topic]]
        if topic in ("/tf", "/sim/link_markers"):  # no header: reception time
            assert all(start_ns <= t <= end_ns for t in times) and times == sorted(times)
        elif topic == "/clock":
            assert times == [_ns(m.clock) for m in messages]
        else:
            assert times == [_ns(m.header.stamp) for m in messages]

    counts = {topic: len(m) for topic, m in expected.items()}
    assert {t: c for t, c in topic_counts(bag).items() if c} == counts
    ours = list(read_bag(bag))
    assert len(ours) == sum(counts.values())
    frames = [m.message.header.frame_id for m in ours if m.topic == "/cutting_arm/tool_pose"]
    assert frames == [f"frame_{i}" for i in range(40)]
    _assert_indexed(bag, sum(counts.values()))
    assert f"wrote {sum(counts.values())} messages" in recorder.stderr()
    assert f"/pulling_arm/joint_states {BURST}" in recorder.stderr()


@pytest.mark.integration
def test_sigterm_mid_stream_leaves_an_indexed_bag_with_everything_before_it(
    tmp_path: Path, recorders: list[Recorder], monkeypatch: pytest.MonkeyPatch
) -> None:
    bag = tmp_path / "run"
    topic = "/cutting_arm/joint_states"
    recorders.append(recorder := Recorder(
        tmp_path, 62, f"recorder.output:={bag}", f"recorder.topics:=[{topic}]",
        "recorder.compression:=lz4"))
    recorder.wait_ready(bag)
    with peer(62, monkeypatch) as node:
        publisher = _publishers(node, {topic: JointState})[topic]
        before_signal = 0
        for i in range(8_000):  # as fast as a Python publisher can, the signal in the middle
            if i == 5_000:
                recorder.process.send_signal(signal.SIGTERM)
                before_signal = i
            publisher.publish(_burst(i))
        assert recorder.wait() == 0, recorder.stderr()
    _, recorded = zip(*sorted(_bag_messages(bag)[topic]), strict=True)
    assert len(recorded) >= before_signal
    # Messages after the signal may be recorded too, but nothing is missing up to the last one.
    assert [deserialize_message(raw, JointState) for raw in recorded] == \
        [_burst(i) for i in range(len(recorded))]
    _assert_indexed(bag, len(recorded), "lz4")


@pytest.mark.integration
def test_stop_service_closes_the_bag_and_sim_time_stamps_unstamped_messages(
    tmp_path: Path, recorders: list[Recorder], monkeypatch: pytest.MonkeyPatch
) -> None:
    bag = tmp_path / "run"
    recorders.append(recorder := Recorder(
        tmp_path, 63, f"recorder.output:={bag}",
        "recorder.topics:=[/clock,/tf,/sim/link_markers]", sim_time=True))
    recorder.wait_ready(bag)
    now = Time(sec=5, nanosec=123_000)
    with peer(63, monkeypatch) as node:
        publishers = _publishers(node, {"/clock": Clock, "/tf": TFMessage,
                                        "/sim/link_markers": MarkerArray}, ONE_MESSAGE_QOS)
        publishers["/clock"].publish(Clock(clock=now))
        # The recorder's node has the clock message before the unstamped ones are published:
        # its recording reader acknowledged it, its time source's (best-effort) reader got the
        # same delivery and is handled first (the executor takes subscriptions in creation order).
        _assert_acked(publishers["/clock"])
        publishers["/tf"].publish(TFMessage())
        publishers["/sim/link_markers"].publish(MarkerArray())
        # Queued messages are not recorded once the stop service answers: the recorder's readers
        # hold both before the request is sent (its executor takes subscriptions before services).
        _assert_acked(publishers["/tf"], publishers["/sim/link_markers"])
        client = node.create_client(Trigger, STOP_SERVICE)
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(Trigger.Request())
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec=10.0)
        executor.shutdown()
        response = future.result()
        assert response is not None and response.success, recorder.stderr()
        assert "wrote 3 messages" in response.message
        assert recorder.wait() == 0, recorder.stderr()
    got = _bag_messages(bag)
    assert {topic: [t for t, _ in m] for topic, m in got.items()} == {
        "/clock": [_ns(now)], "/tf": [_ns(now)], "/sim/link_markers": [_ns(now)]}
    _assert_indexed(bag, 3)


@pytest.mark.integration
@pytest.mark.parametrize(("params", "expected"), [
    (["recorder.compression:=gzip"],
     ["'recorder.compression'", "'gzip'", "['zstd', 'lz4', 'none']"]),
    ([], ["'recorder.output'", "''", "a non-empty directory path"]),
    (["recorder.topics:=[/clock,/not_a_topic]"],
     ["'recorder.topics'", "'/not_a_topic'", "'/clock'"]),
    (["recorder.qos_depth:=0"], ["'recorder.qos_depth'", "= 0", "integer in [1, inf]"]),
])
def test_a_bad_parameter_stops_the_node_with_a_message(
    tmp_path: Path, recorders: list[Recorder], params: list[str], expected: list[str]
) -> None:
    bag = tmp_path / "run"
    output = [f"recorder.output:={bag}"] if params else []
    recorders.append(recorder := Recorder(tmp_path, 64, *output, *params))
    assert recorder.wait() == ExitCode.BAD_CONFIGURATION
    stderr = recorder.stderr()
    assert all(text in stderr for text in expected), stderr
    assert "Traceback" not in stderr and not bag.exists()


# --- declare_and_validate --------------------------------------------------------------------


SPECS = [
    ParamSpec("g.flag", False, "a bool"),
    ParamSpec("g.count", 3, "an int", low=1, high=10),
    ParamSpec("g.gain", 0.5, "a float", low=0.0, high=2.0),
    ParamSpec("g.mode", "fast", "a choice", choices=("fast", "slow")),
    ParamSpec("g.weights", [1.0, 2.0], "floats", length=2, low=0.0),
    ParamSpec("g.ids", [1, 2, 3], "ints"),
    ParamSpec("g.names", ["a"], "strings"),
    ParamSpec("g.offsets", [], "empty by default"),
]


@contextmanager
def node_with(overrides: list[Parameter]) -> Iterator[Node]:
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=69)
    node = rclpy.create_node("test_parameters", context=context, parameter_overrides=overrides)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_declare_and_validate_gives_defaults_and_typed_descriptors() -> None:
    with node_with([]) as node:
        values = declare_and_validate(node, SPECS)
        assert values == {spec.name: spec.default for spec in SPECS}
        gain = node.describe_parameters(["g.gain"])[0]
        assert gain.type == ParameterType.PARAMETER_DOUBLE and gain.read_only
        assert gain.description == "a float" and "[0, 2]" in gain.additional_constraints
        assert (gain.floating_point_range[0].from_value, gain.floating_point_range[0].to_value) \
            == (0.0, 2.0)
        count = node.describe_parameters(["g.count"])[0]
        assert (count.integer_range[0].from_value, count.integer_range[0].to_value) == (1, 10)
        assert node.describe_parameters(["g.offsets"])[0].type == \
            ParameterType.PARAMETER_DOUBLE_ARRAY
        assert node.get_parameter("g.names").value == ["a"]
        result = node.set_parameters([Parameter("g.mode", value="slow")])[0]
        assert not result.successful  # read-only


def test_declare_and_validate_takes_overrides_and_converts_them() -> None:
    overrides = [Parameter("g.flag", value=True), Parameter("g.count", value=10),
                 Parameter("g.gain", value=2), Parameter("g.weights", value=[0.0, 3.5]),
                 Parameter("g.ids", value=[7]), Parameter("g.names", value=["x", "y"]),
                 Parameter("g.offsets", value=[0.25])]
    with node_with(overrides) as node:
        values = declare_and_validate(node, SPECS, read_only=False)
        assert values["g.gain"] == 2.0 and isinstance(values["g.gain"], float)
        assert node.get_parameter("g.gain").type_ == Parameter.Type.DOUBLE
        assert (values["g.flag"], values["g.count"], values["g.weights"], values["g.ids"],
                values["g.names"], values["g.offsets"]) == (True, 10, [0.0, 3.5], [7],
                                                            ["x", "y"], [0.25])
        assert node.set_parameters([Parameter("g.mode", value="slow")])[0].successful
        assert not node.set_parameters([Parameter("g.count", value="many")])[0].successful


@pytest.mark.parametrize(("name", "value"), [
    ("g.count", 11), ("g.count", 2.0), ("g.gain", "high"), ("g.mode", "medium"),
    ("g.weights", [1.0]), ("g.weights", [-1.0, 1.0]), ("g.ids", [1.5]), ("g.flag", 1),
])
def test_declare_and_validate_names_a_bad_value(name: str, value: Any) -> None:
    with node_with([Parameter(name, value=value)]) as node:
        with pytest.raises(ConfigError) as error:
            declare_and_validate(node, SPECS)
    assert (error.value.name, error.value.value) == (name, value)
    assert f"'{name}'" in str(error.value) and "allowed" in str(error.value)
