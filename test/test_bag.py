"""Tests of arms_cell.bag: bags written here are read back by rosbags, by mcap_ros2 and by our
own reader; schemas, metadata.yaml, truncation and crash recovery are checked on real files."""

from __future__ import annotations

import array
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
import yaml
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Vector3, Wrench,
                               WrenchStamped)
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell.bag import (
    BagError,
    BagTruncatedError,
    BagTruncatedWarning,
    BagWriter,
    MessageDefinitionNotFoundError,
    load_metadata,
    message_definition,
    read_bag,
    topic_counts,
    type_description_hash,
)
from arms_cell.bag.schema import SEPARATOR, interface_prefixes
from arms_cell.errors import ConfigError
from waiting import spin_until

REPO = Path(__file__).resolve().parents[1]
T0 = 1_700_000_000_000_000_000  # ns since the epoch
STEP = 1_000_000  # 1 ms between messages


@dataclass(frozen=True)
class Sample:
    """A message as published, with the CDR bytes a raw subscription (rosbag2) receives."""

    topic: str
    msg_type: str
    message: Any
    data: bytes
    log_time_ns: int


def _stamp(i: int) -> Header:
    return Header(stamp=Time(sec=1000 + i, nanosec=250_000 * i), frame_id=f"frame_{i}")


def _pose(i: int) -> Pose:
    return Pose(position=Point(x=0.1 * i, y=-0.2, z=0.35 - 0.02 * i),
                orientation=Quaternion(x=0.0, y=1.0, z=0.0, w=0.0))


def _messages() -> list[tuple[str, Any]]:
    """Two or three messages of each type, interleaved, with distinct field values."""
    out: list[tuple[str, Any]] = []
    for i in range(3):
        out.append(("/cutting_arm/joint_states", JointState(
            header=_stamp(i), name=[f"lwr_joint_{j}" for j in range(1, 8)],
            position=[0.1 * j + i for j in range(7)], velocity=[-0.5 * j for j in range(7)],
            effort=[176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0 - i])))
        out.append(("/knife/pose", PoseStamped(header=_stamp(i), pose=_pose(i))))
        out.append(("/pulling_arm/wrench", WrenchStamped(header=_stamp(i), wrench=Wrench(
            force=Vector3(x=0.0, y=100.0 + i, z=-3.5), torque=Vector3(x=0.25, y=0.0, z=-0.125)))))
        out.append(("/clock", Clock(clock=Time(sec=i, nanosec=1_000_000 * i))))
        out.append(("/supervisor/depths", Float64MultiArray(
            layout=MultiArrayLayout(dim=[MultiArrayDimension(label="passage", size=5, stride=5)],
                                    data_offset=i),
            data=[0.35, 0.33, 0.31, 0.29, 0.27 - 0.001 * i])))
    for i in range(2):
        out.append(("/vision/guide_line", PathMsg(header=_stamp(i), poses=[
            PoseStamped(header=_stamp(10 * i + k), pose=_pose(k)) for k in range(4)])))
        out.append(("/markers", MarkerArray(markers=[
            Marker(header=_stamp(i), ns="links", id=k, type=Marker.SPHERE_LIST, action=Marker.ADD,
                   pose=_pose(k), scale=Vector3(x=0.01, y=0.01, z=0.01),
                   color=ColorRGBA(r=1.0, g=0.5, b=0.25, a=1.0), lifetime=Duration(sec=2),
                   points=[Point(x=0.5 * p, y=0.0, z=0.27) for p in range(3)],
                   text=f"link set {k}") for k in range(2)])))
        out.append(("/diagnostics", DiagnosticArray(header=_stamp(i), status=[DiagnosticStatus(
            level=DiagnosticStatus.WARN, name="lockstep", message="command late",
            hardware_id="sim", values=[KeyValue(key="missing", value="/pulling_arm/command"),
                                       KeyValue(key="waited_ms", value=str(50 + i))])])))
    return out


def _msg_type(message: Any) -> str:
    module = type(message).__module__.split(".")[0]
    return f"{module}/msg/{type(message).__name__}"


QOS = {
    "/clock": {"history": HistoryPolicy.KEEP_LAST, "depth": 1,
               "reliability": ReliabilityPolicy.BEST_EFFORT},
    "/markers": [{"durability": DurabilityPolicy.TRANSIENT_LOCAL, "history": "keep_last",
                  "depth": 1}, {}],
}


@pytest.fixture(scope="module")
def samples() -> list[Sample]:
    """Publish every message and take it back through a raw subscription, in its own context."""
    messages = _messages()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_bag_recorder", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received: dict[str, list[bytes]] = defaultdict(list)
    publishers = {}
    try:
        for topic, message in messages:
            if topic not in publishers:
                node.create_subscription(type(message), topic, received[topic].append, 100,
                                         raw=True)
                publishers[topic] = node.create_publisher(type(message), topic, 100)
        spin_until(executor, lambda: all(p.get_subscription_count() for p in publishers.values()),
                   10.0, "the test's subscriptions to match its publishers")
        out = []
        for i, (topic, message) in enumerate(messages):
            expected = len(received[topic]) + 1
            publishers[topic].publish(message)
            spin_until(executor, lambda: len(received[topic]) == expected, 10.0,
                       f"rclpy to deliver test message {i} on {topic}")
            out.append(Sample(topic, _msg_type(message), message, received[topic][-1],
                              T0 + i * STEP))
        return out
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def _write(directory: Path, samples: list[Sample], **options: Any) -> Path:
    with BagWriter(directory, custom_data={"experiment": "2"}, **options) as writer:
        for sample in samples:
            writer.add_topic(sample.topic, sample.msg_type, QOS.get(sample.topic))
        for sample in samples:
            writer.write(sample.topic, sample.data, sample.log_time_ns, sample.log_time_ns - 500)
    return directory


@pytest.fixture(scope="module")
def bag(samples: list[Sample], tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _write(tmp_path_factory.mktemp("bags") / "cell_run", samples)


def assert_same(expected: Any, actual: Any, where: str = "msg") -> None:
    """Field-by-field equality of an rclpy message and a decoded one (any decoder)."""
    if hasattr(expected, "get_fields_and_field_types"):
        for field in expected.get_fields_and_field_types():
            assert_same(getattr(expected, field), getattr(actual, field), f"{where}.{field}")
    elif isinstance(expected, bytes) and len(expected) == 1 and not hasattr(actual, "__len__"):
        assert expected[0] == actual, where  # a `byte` field: rclpy gives bytes, decoders an int
    elif isinstance(expected, (list, tuple, array.array, np.ndarray, bytes)):
        assert len(expected) == len(actual), f"{where}: length {len(actual)} != {len(expected)}"
        for i, (e, a) in enumerate(zip(expected, actual)):
            assert_same(e, a, f"{where}[{i}]")
    else:
        assert expected == actual, f"{where}: {actual!r} != {expected!r}"


# --- reading back with three independent readers -------------------------------------------


def test_rosbags_reads_every_message(bag: Path, samples: list[Sample]) -> None:
    with AnyReader([bag]) as reader:  # also checks each schema against its RIHS01 hash
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {s.topic: s.msg_type for s in samples}
        assert reader.message_count == len(samples)
        assert reader.start_time == T0
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        digests = {c.topic: c.digest for c in reader.connections}
    assert [(topic, t) for topic, t, _ in got] == [(s.topic, s.log_time_ns) for s in samples]
    for sample, (_, _, message) in zip(samples, got):
        assert_same(sample.message, message, sample.topic)
    assert digests["/vision/guide_line"] == type_description_hash("nav_msgs/msg/Path")
    assert digests["/vision/guide_line"].startswith("RIHS01_")
    clock = qos["/clock"][0]
    assert (clock.history, clock.depth, clock.reliability) == (
        QosHistory.KEEP_LAST, 1, QosReliability.BEST_EFFORT)
    assert [p.durability for p in qos["/markers"]] == [
        QosDurability.TRANSIENT_LOCAL, QosDurability.VOLATILE]
    default = qos["/knife/pose"][0]
    assert (default.reliability, default.durability) == (
        QosReliability.RELIABLE, QosDurability.VOLATILE)


def test_mcap_ros2_decodes_every_message(bag: Path, samples: list[Sample]) -> None:
    metadata = load_metadata(bag)
    qos_strings = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
                   for t in metadata["topics_with_message_count"]}
    with open(bag / "cell_run_0.mcap", "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        decoded = list(reader.iter_decoded_messages())
    assert header.profile == "ros2"
    assert "arms_cell" in header.library
    assert summary is not None and summary.chunk_indexes and summary.statistics is not None
    assert summary.statistics.message_count == len(samples)
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {s.name for s in summary.schemas.values()} == {s.msg_type for s in samples}
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert channel.metadata["offered_qos_profiles"] == qos_strings[channel.topic]
        schema = summary.schemas[channel.schema_id]
        assert channel.metadata["topic_type_hash"] == type_description_hash(schema.name)
        assert schema.data.decode() == message_definition(schema.name)
    assert len(decoded) == len(samples)
    for sample, item in zip(samples, decoded):
        assert item.channel.topic == sample.topic
        assert item.message.log_time == sample.log_time_ns
        assert item.message.publish_time == sample.log_time_ns - 500
        assert bytes(item.message.data) == sample.data
        assert_same(sample.message, item.decoded_message, sample.topic)


def test_read_bag_round_trips(bag: Path, samples: list[Sample]) -> None:
    got = list(read_bag(bag))
    assert [(m.topic, m.msg_type, m.log_time_ns) for m in got] == [
        (s.topic, s.msg_type, s.log_time_ns) for s in samples]
    for sample, message in zip(samples, got):
        assert_same(sample.message, message.message, sample.topic)


def test_read_bag_selects_topics(bag: Path, samples: list[Sample]) -> None:
    got = list(read_bag(bag, "/knife/pose"))
    expected = [s for s in samples if s.topic == "/knife/pose"]
    assert [m.log_time_ns for m in got] == [s.log_time_ns for s in expected]
    both = {m.topic for m in read_bag(bag, ["/clock", "/markers"])}
    assert both == {"/clock", "/markers"}
    with pytest.raises(BagError, match=r"/not_recorded") as error:
        read_bag(bag, ["/clock", "/not_recorded"])
    assert error.value.path == bag


def test_read_bag_selects_a_time_window(bag: Path, samples: list[Sample]) -> None:
    times = sorted({s.log_time_ns for s in samples})
    start, end = times[2], times[-2]  # [start, end): the last messages are left out
    got = list(read_bag(bag, ["/clock", "/markers"], start_ns=start, end_ns=end))
    expected = [s for s in samples if s.topic in ("/clock", "/markers") and start <= s.log_time_ns < end]
    assert 0 < len(expected) < len([s for s in samples if s.topic in ("/clock", "/markers")])
    assert [(m.topic, m.log_time_ns) for m in got] == [(s.topic, s.log_time_ns) for s in expected]
    assert [m.topic for m in read_bag(bag, start_ns=times[-1])] == [s.topic for s in samples
                                                                   if s.log_time_ns == times[-1]]


def test_topic_counts_and_metadata_yaml(bag: Path, samples: list[Sample]) -> None:
    expected: dict[str, int] = defaultdict(int)
    for sample in samples:
        expected[sample.topic] += 1
    assert topic_counts(bag) == expected

    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["message_count"] == len(samples)
    assert info["starting_time"]["nanoseconds_since_epoch"] == T0
    assert info["duration"]["nanoseconds"] == (len(samples) - 1) * STEP
    assert info["relative_file_paths"] == ["cell_run_0.mcap"]
    assert info["files"] == [{"path": "cell_run_0.mcap", "starting_time": info["starting_time"],
                              "duration": info["duration"], "message_count": len(samples)}]
    assert info["custom_data"] == {"experiment": "2"}
    assert (info["compression_format"], info["compression_mode"]) == ("", "")
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {name: t["message_count"] for name, t in topics.items()} == expected
    clock = topics["/clock"]["topic_metadata"]
    assert clock["type"] == "rosgraph_msgs/msg/Clock"
    assert clock["serialization_format"] == "cdr"
    assert clock["type_description_hash"] == type_description_hash("rosgraph_msgs/msg/Clock")
    profiles = yaml.safe_load(clock["offered_qos_profiles"])
    assert profiles == [{
        "history": "keep_last", "depth": 1, "reliability": "best_effort",
        "durability": "volatile",
        "deadline": {"sec": 9223372036, "nsec": 854775807},
        "lifespan": {"sec": 9223372036, "nsec": 854775807},
        "liveliness": "automatic",
        "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
        "avoid_ros_namespace_conventions": False,
    }]
    # rosbag2 keeps the same metadata inside the file too.
    with open(bag / "cell_run_0.mcap", "rb") as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"]) == info


# --- schemas -------------------------------------------------------------------------------


def _sections(text: str) -> list[tuple[str | None, str]]:
    """Split a ros2msg schema into (MSG name or None for the root, .msg text)."""
    chunks = text.split("\n" + SEPARATOR + "\n")
    out: list[tuple[str | None, str]] = [(None, chunks[0])]
    for chunk in chunks[1:]:
        first, _, body = chunk.partition("\n")
        assert first.startswith("MSG: ")
        out.append((first[len("MSG: "):], body))
    return out


def _msg_file(package: str, name: str) -> str:
    return (Path(sys.prefix) / "share" / package / "msg" / f"{name}.msg").read_text()


def test_schema_has_each_dependency_once_depth_first() -> None:
    sections = _sections(message_definition("nav_msgs/msg/Path"))
    names = [name for name, _ in sections[1:]]
    assert names == ["geometry_msgs/PoseStamped", "geometry_msgs/Pose", "geometry_msgs/Point",
                     "geometry_msgs/Quaternion", "std_msgs/Header", "builtin_interfaces/Time"]
    assert sections[0][1] == _msg_file("nav_msgs", "Path")
    for name, body in sections[1:]:
        package, type_name = name.split("/")
        assert body == _msg_file(package, type_name)
    # MarkerArray: Header is used at several depths but written once.
    names = [n for n, _ in _sections(message_definition("visualization_msgs/msg/MarkerArray"))]
    assert names.count("std_msgs/Header") == 1 and names.count("geometry_msgs/Point") == 1
    assert len(names) == len(set(names))


def _fake_prefix(root: Path, files: dict[str, str]) -> Path:
    for relative, text in files.items():
        package, name = relative.split("/")
        path = root / "share" / package / "msg" / f"{name}.msg"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_schema_resolves_bare_bounded_and_primitive_types(tmp_path: Path) -> None:
    prefix = _fake_prefix(tmp_path, {
        "cell_msgs/Outer": ("# constants and comments are not fields\nuint8 MODE_A=1\n"
                            "Inner[<=3] bounded\nInner[] items\nstring<=5 short_name\n"
                            "leaf_msgs/Leaf leaf\nint32[4] fixed\nwstring w\n"
                            "builtin_interfaces/Time[2] stamps\n"),
        "cell_msgs/Inner": "leaf_msgs/Leaf a\nfloat64[] b\n",
        "leaf_msgs/Leaf": "float64 v 0.5\n",
        "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    })
    text = message_definition("cell_msgs/msg/Outer", prefixes=[prefix])
    assert [n for n, _ in _sections(text)[1:]] == [
        "builtin_interfaces/Time", "cell_msgs/Inner", "leaf_msgs/Leaf"]
    types = get_types_from_msg(text, "cell_msgs/msg/Outer")  # an independent parser agrees
    assert set(types) == {"cell_msgs/msg/Outer", "cell_msgs/msg/Inner", "leaf_msgs/msg/Leaf",
                          "builtin_interfaces/msg/Time"}
    assert type_description_hash("cell_msgs/msg/Outer", prefixes=[prefix]) == ""


def test_missing_definition_names_type_and_paths(tmp_path: Path) -> None:
    prefix = _fake_prefix(tmp_path, {"cell_msgs/Broken": "cell_msgs/Absent a\n"})
    with pytest.raises(MessageDefinitionNotFoundError) as error:
        message_definition("cell_msgs/msg/Broken", prefixes=[prefix])
    assert error.value.msg_type == "cell_msgs/Absent"
    assert error.value.searched == (prefix / "share/cell_msgs/msg/Absent.msg",)
    assert "cell_msgs/Absent" in str(error.value) and str(prefix) in str(error.value)
    with BagWriter(tmp_path / "bag", prefixes=[prefix]) as writer:
        with pytest.raises(MessageDefinitionNotFoundError, match="cell_msgs/msg/Nope"):
            writer.add_topic("/x", "cell_msgs/msg/Nope")


def test_definitions_found_with_and_without_ament_prefix_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert interface_prefixes() == (Path(sys.prefix),)
    assert message_definition("std_msgs/msg/Header").startswith(_msg_file("std_msgs", "Header"))
    overlay = _fake_prefix(tmp_path, {"std_msgs/Header": "uint32 seq\n"})
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(overlay), sys.prefix]))
    assert interface_prefixes() == (overlay, Path(sys.prefix))
    assert message_definition("std_msgs/msg/Header") == "uint32 seq\n"  # the overlay wins



def test_tf_message_schema_from_its_installed_definition(tmp_path: Path) -> None:
    """tf2_msgs/msg/TFMessage (the environment's, or the one `make setup` builds into install/)
    is found through AMENT_PREFIX_PATH, and a bag of it reads back with rosbags."""
    from ament_index_python.packages import get_package_share_directory
    from tf2_msgs.msg import TFMessage

    sections = _sections(message_definition("tf2_msgs/msg/TFMessage"))
    share = Path(get_package_share_directory("tf2_msgs"))
    assert sections[0][1] == (share / "msg" / "TFMessage.msg").read_text()
    assert [name for name, _ in sections[1:]] == [
        "geometry_msgs/TransformStamped", "geometry_msgs/Transform", "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3", "std_msgs/Header", "builtin_interfaces/Time"]
    message = TFMessage(transforms=[TransformStamped(
        header=_stamp(0), child_frame_id="knife", transform=Transform(
            translation=Vector3(x=0.5, y=0.1, z=0.35), rotation=Quaternion(x=0.0, y=1.0, z=0.0, w=0.0)))])
    bag = _write(tmp_path / "tf", [Sample("/tf", "tf2_msgs/msg/TFMessage", message, serialize_message(message), T0)])
    with AnyReader([bag]) as reader:  # checks the schema against the channel's RIHS01 hash
        [(connection, _, raw)] = list(reader.messages())
        assert connection.msgtype == "tf2_msgs/msg/TFMessage"
        assert connection.digest == get_typestore(Stores.ROS2_JAZZY).hash_rihs01("tf2_msgs/msg/TFMessage")
        assert_same(message, reader.deserialize(raw, connection.msgtype))

# --- damaged bags and crashes ---------------------------------------------------------------


def _joint_states(count: int) -> list[Sample]:
    out = []
    for i in range(count):
        message = JointState(header=_stamp(i), name=["j1", "j2"], position=[0.001 * i, -1.0])
        out.append(Sample("/joint_states", "sensor_msgs/msg/JointState", message,
                          serialize_message(message), T0 + i * STEP))
    return out


def test_truncated_file_recovers_leading_chunks(tmp_path: Path) -> None:
    written = _joint_states(200)
    bag = _write(tmp_path / "cut", written, chunk_size=512)
    mcap_file = bag / "cut_0.mcap"
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) * 6 // 10])

    with pytest.raises(BagTruncatedError) as error:
        read_bag(bag)
    recovered = error.value.recovered
    assert 0 < recovered < len(written)
    assert error.value.path == mcap_file
    assert "truncated" in str(error.value) and f"{recovered} messages recovered" in str(error.value)

    with pytest.warns(BagTruncatedWarning, match=f"{recovered} messages recovered"):
        got = list(read_bag(bag, allow_truncated=True))
    assert [m.log_time_ns for m in got] == [s.log_time_ns for s in written[:recovered]]
    for sample, message in zip(written, got):
        assert_same(sample.message, message.message)
    with pytest.warns(BagTruncatedWarning):
        assert topic_counts(bag, allow_truncated=True) == {"/joint_states": recovered}
    with pytest.warns(BagTruncatedWarning):
        window = list(read_bag(bag, allow_truncated=True, start_ns=written[10].log_time_ns,
                               end_ns=written[20].log_time_ns))
    assert [m.log_time_ns for m in window] == [s.log_time_ns for s in written[10:20]]


_KILLED_RECORDER = """
import os, signal, sys, time

# The writer's wall clock, advanced by hand: the flush period passes without waiting for it.
now = [1000.0]
time.monotonic = lambda: now[0]

from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from arms_cell.bag import BagWriter

mode, directory = sys.argv[1], sys.argv[2]
options = {{"explicit": dict(flush_period_s=None),
            "size": dict(chunk_size=1024, flush_period_s=None),
            "period": dict(flush_period_s=0.05)}}[mode]
writer = BagWriter(directory, **options)
writer.add_topic("/joint_states", "sensor_msgs/msg/JointState")
for i in range({count}):
    if mode == "explicit" and i == 50:
        writer.flush()
    if mode == "period" and i == 1:
        now[0] += 0.1  # twice the flush period since the writer opened
    data = serialize_message(JointState(name=["j1"], position=[float(i)]))
    writer.write("/joint_states", data, {t0} + i * {step})
os.kill(os.getpid(), signal.SIGKILL)
"""


@pytest.mark.integration
@pytest.mark.parametrize("mode", ["explicit", "size", "period"])
def test_killed_recorder_leaves_a_readable_bag(mode: str, tmp_path: Path) -> None:
    count = 55 if mode != "size" else 100
    script = textwrap.dedent(_KILLED_RECORDER.format(count=count, t0=T0, step=STEP))
    bag = tmp_path / "killed"
    result = subprocess.run([sys.executable, "-c", script, mode, str(bag)], cwd=REPO,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == -signal.SIGKILL, result.stderr

    info = load_metadata(bag)  # written early: it names the topic even after the kill
    assert [t["topic_metadata"]["type"] for t in info["topics_with_message_count"]] == [
        "sensor_msgs/msg/JointState"]
    with pytest.warns(BagTruncatedWarning):
        got = list(read_bag(bag, allow_truncated=True))
    assert [m.message.position[0] for m in got] == [float(i) for i in range(len(got))]
    if mode == "explicit":
        assert len(got) == 50  # exactly what was flushed; the 5 later messages were lost
    elif mode == "size":
        assert 0 < len(got) < count  # finished chunks only
    else:
        assert len(got) == 2  # the write after the pause finished the chunk; the clock stood still after it


def test_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="not a bag") as error:
        read_bag(tmp_path)
    assert error.value.path == tmp_path and str(tmp_path) in str(error.value)
    with pytest.raises(BagError, match="no such bag directory"):
        topic_counts(tmp_path / "absent")
    (tmp_path / "notes_0.mcap").write_bytes(b"this is not mcap data")
    with pytest.raises(BagError, match="not an MCAP file"):
        read_bag(tmp_path)


def test_metadata_listing_missing_file(bag: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(bag, copy)
    (copy / "cell_run_0.mcap").unlink()
    with pytest.raises(BagError, match="cell_run_0.mcap"):
        read_bag(copy)


def test_bag_without_metadata_yaml_is_read_from_its_mcap(bag: Path, tmp_path: Path,
                                                         samples: list[Sample]) -> None:
    copy = tmp_path / "bare"
    shutil.copytree(bag, copy)
    (copy / "metadata.yaml").unlink()
    assert sum(topic_counts(copy).values()) == len(samples)


# --- writer contract ---------------------------------------------------------------------------


def test_writer_rejects_misuse(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / "bag")
    writer.add_topic("/a", "std_msgs/msg/Float64MultiArray")
    writer.add_topic("/a", "std_msgs/Float64MultiArray")  # same type again: nothing to do
    with pytest.raises(BagError, match="already has type"):
        writer.add_topic("/a", "sensor_msgs/msg/JointState")
    with pytest.raises(BagError, match="not a fully qualified topic name"):
        writer.add_topic("relative", "std_msgs/msg/Float64MultiArray")
    with pytest.raises(BagError, match="not a message type name"):
        writer.add_topic("/b", "Float64MultiArray")
    with pytest.raises(ConfigError, match="qos.reliability"):
        writer.add_topic("/b", "std_msgs/msg/Float64MultiArray", {"reliability": "sometimes"})
    with pytest.raises(ConfigError, match="qos.latency"):
        writer.add_topic("/b", "std_msgs/msg/Float64MultiArray", {"latency": 3})
    with pytest.raises(BagError, match="'/b' was not added"):
        writer.write("/b", b"\x00\x01\x00\x00", T0)
    with pytest.raises(BagError, match="negative time"):
        writer.write("/a", b"\x00\x01\x00\x00", -1)
    writer.close()
    writer.close()
    assert writer.closed
    with pytest.raises(BagError, match="closed"):
        writer.write("/a", b"\x00\x01\x00\x00", T0)
    with pytest.raises(BagError, match="already holds a bag"):
        BagWriter(tmp_path / "bag")
    with pytest.raises(ConfigError, match="compression"):
        BagWriter(tmp_path / "other", compression="gzip")
    assert topic_counts(tmp_path / "bag") == {"/a": 0}


def test_concurrent_writes(tmp_path: Path) -> None:
    """Several recorder callbacks writing at once; serialize_message bytes (which carry rmw's
    estimated-size slack at the end) are decoded all the same."""
    per_thread, threads = 250, 4
    bag = tmp_path / "threads"
    with BagWriter(bag, chunk_size=4096, compression="lz4") as writer:
        for k in range(threads):
            writer.add_topic(f"/t{k}", "sensor_msgs/msg/JointState")

        def record(k: int) -> None:
            for i in range(per_thread):
                data = serialize_message(JointState(name=[f"t{k}"], position=[float(i)]))
                writer.write(f"/t{k}", data, T0 + (i * threads + k) * STEP)

        workers = [threading.Thread(target=record, args=(k,)) for k in range(threads)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
    assert topic_counts(bag) == {f"/t{k}": per_thread for k in range(threads)}
    got = list(read_bag(bag))
    assert [m.log_time_ns for m in got] == sorted(m.log_time_ns for m in got)
    for k in range(threads):
        positions = [m.message.position[0] for m in got if m.topic == f"/t{k}"]
        assert positions == [float(i) for i in range(per_thread)]
