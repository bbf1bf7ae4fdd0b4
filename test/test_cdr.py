"""CDR without ROS (arms_cell.bag.cdr): the bytes Fast DDS hands a raw subscription, for every
message type the cell publishes, as its nodes build them."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from arms_cell.bag.cdr import ENCAPSULATION, leading_stamp_ns, leads_with_time, serialize
from arms_cell.config.camera import CameraParams
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.interfaces.stamps import ns_of_step
from arms_cell.model.camera import PinholeCamera
from arms_cell.model.frames import FrameTransform
from arms_cell.nodes import convert
from arms_cell.nodes.base import message_class
from arms_cell.nodes.qos import LOCKSTEP_QOS
from arms_cell.sim.cutting import BreakEvent, CutEvent, DamageEvent
from arms_cell.supervisor.segment_codec import initial_tick
from own_types import typestore

DOMAIN = 77
STEP = 1234
RNG = np.random.default_rng(3)


def samples() -> dict[str, object]:
    """One message of each type the cell publishes, odd sizes included (strings that need
    padding, empty sequences, NaN, a deleted marker, an empty path)."""
    stamp = convert.stamp_of_step(STEP, 1e-3)
    edge = FrameTransform("world", "cutting_arm/link_0", np.eye(3), np.array([0.1, -0.2, 0.3]))
    points = RNG.normal(size=(7, 3))
    return {
        "joint_state": convert.joint_state(stamp, ["j1", "joint_22", "j333"], *RNG.normal(size=(3, 3))),
        "effort_command": convert.joint_state(stamp, [], effort=RNG.normal(size=7)),
        "pose": convert.pose_stamped(stamp, np.eye(3), points[0]),
        "wrench": convert.wrench_stamped(stamp, RNG.normal(size=6)),
        "error": convert.vector3_stamped(stamp, points[1]),
        "truth": convert.ground_truth(stamp, GroundTruth(
            STEP, np.nan, 80, 1e-300, 0, 3, 1, 2, 0, 5e-4, (0.4, 0.2, 0.33), (0.1, -0.5, 0.3), 7, 0)),
        "decision": convert.supervisor_decision(stamp, initial_tick(points[2], np.eye(3))),
        "cloud": convert.point_cloud(stamp, points),
        "path": convert.path(stamp, points),
        "no_path": convert.path(stamp, None),
        "strip": convert.marker(stamp, "guide_line", 0, Marker.LINE_STRIP, points, (0.1, 0.5, 1.0, 1.0), 0.002),
        "deleted": convert.marker(stamp, "guide_line", 0, Marker.LINE_STRIP, None, (0.1, 0.5, 1.0, 1.0)),
        "links": convert.link_markers(stamp, RNG.normal(size=(5, 2, 3)), np.array([True, False, True, True, False])),
        "meat": convert.meat_markers(stamp, {"A": RNG.normal(size=(4, 3, 3)), "B": RNG.normal(size=(3, 3, 3))}),
        "events": convert.diagnostic_array(stamp, convert.event_statuses(
            [CutEvent(1.234, 7, (0.4, 0.2, 0.33), 2)], [BreakEvent(1.5, 9, 12.5)],
            [DamageEvent("A", 1.6, 3, (0.4, 0.2, 0.3), 0.002)])),
        "tf": convert.tf_message(stamp, [edge, edge]),
        "colour": convert.image(stamp, "camera", RNG.integers(0, 255, (3, 5, 3), dtype=np.uint8)),
        "depth": convert.image(stamp, "camera", RNG.random((3, 5), dtype=np.float32)),
        "info": convert.camera_info(stamp, "camera", PinholeCamera.from_params(CameraParams())),
        "clock": Clock(clock=stamp),
        "description": String(data="<robot name='odd'/>"),
    }


@pytest.fixture(scope="module")
def executor() -> Iterator[SingleThreadedExecutor]:
    """An executor of one node of the test's process, on its own domain."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(rclpy.create_node("test_cdr", context=context))
    yield executor
    executor.shutdown()
    rclpy.shutdown(context=context)


def delivered(executor: SingleThreadedExecutor, message: object, timeout_s: float = 10.0,
              message_type: type | None = None) -> bytes:
    """The bytes a raw subscription receives when its own node publishes ``message`` (a
    message, or CDR bytes of ``message_type``)."""
    (node,) = executor.get_nodes()
    kind = message_type or type(message)
    topic = f"/test_cdr/{kind.__name__.lower()}_{time.monotonic_ns()}"
    received: list[bytes] = []
    subscription = node.create_subscription(kind, topic, received.append, LOCKSTEP_QOS, raw=True)
    publisher = node.create_publisher(kind, topic, LOCKSTEP_QOS)
    try:
        publisher.publish(message)
        deadline = time.monotonic() + timeout_s
        while not received and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert received, f"no message on {topic} within {timeout_s} s"
        return received[0]
    finally:
        node.destroy_publisher(publisher)
        node.destroy_subscription(subscription)


def with_point_objects(message: object) -> object:
    """``message`` with each marker's points as Point objects, as rclpy can publish it (the
    meat markers hold them as one array, convert.marker's points_as_array)."""
    if isinstance(message, MarkerArray):
        return MarkerArray(markers=[with_point_objects(m) for m in message.markers])
    if isinstance(message, Marker) and isinstance(message.points, np.ndarray):
        copy = deserialize_message(serialize(message), Marker)  # every field, points as objects
        assert copy.points and all(isinstance(p, Point) for p in copy.points)
        return copy
    return message


@pytest.mark.parametrize("name", list(samples()))
def test_serialize_gives_the_bytes_fast_dds_delivers(executor: SingleThreadedExecutor, name: str) -> None:
    message = samples()[name]
    ours, theirs = serialize(message), delivered(executor, with_point_objects(message))
    assert ours.startswith(ENCAPSULATION)
    padding = len(theirs) - len(ours)  # Fast DDS pads a datagram to a multiple of 4 bytes
    assert 0 <= padding < 4 and theirs == ours + bytes(padding), name
    assert serialize(deserialize_message(ours, type(message))) == ours  # rclpy reads them back whole
    if name == "meat":  # rclpy cannot publish the array-holding message itself, only its bytes
        assert isinstance(message.markers[0].points, np.ndarray)
        assert delivered(executor, ours, message_type=MarkerArray) == theirs


def test_independent_readers_decode_the_bytes_exactly() -> None:
    """rosbags (its own CDR reader and message definitions) reads every sample, field for field."""
    store = typestore()
    for name, message in samples().items():
        msg_type = f"{type(message).__module__.split('.')[0]}/msg/{type(message).__name__}"
        assert message_class(msg_type) is type(message)
        decoded = store.deserialize_cdr(serialize(message), msg_type)
        if hasattr(message, "header"):
            assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec, decoded.header.frame_id) == (
                message.header.stamp.sec, message.header.stamp.nanosec, message.header.frame_id), name
    joint_state = samples()["joint_state"]
    decoded = store.deserialize_cdr(serialize(joint_state), "sensor_msgs/msg/JointState")
    assert decoded.name == list(joint_state.name)
    np.testing.assert_array_equal(decoded.position, np.array(joint_state.position))
    meat = samples()["meat"]
    decoded = store.deserialize_cdr(serialize(meat), "visualization_msgs/msg/MarkerArray")
    assert [[(p.x, p.y, p.z) for p in m.points] for m in decoded.markers] == [
        [tuple(p) for p in m.points.tolist()] for m in meat.markers]


def test_the_leading_stamp_is_read_from_the_bytes() -> None:
    for name, message in samples().items():
        stamped = leads_with_time(type(message))
        assert stamped == (name not in ("links", "meat", "tf", "description")), name
        if stamped:
            assert leading_stamp_ns(serialize(message)) == ns_of_step(STEP, 1e-3)
