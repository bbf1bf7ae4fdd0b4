"""What RViz and Foxglove read from a running cell or its bag: /tf, /tf_static, the robot
descriptions and the meat in 3D, checked on a short run of the real node graph.

The bag is read with rosbags (its own ROS 2 Jazzy type store, which knows tf2_msgs), not with
the package's reader.
"""

from __future__ import annotations

import json
import os
import subprocess
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from arms_cell.config import load_cell_params
from arms_cell.config.cell import ARM_NAMES
from arms_cell.interfaces import topics
from arms_cell.model.frames import WORLD_FRAME, FrameTransform, compose
from arms_cell.sim.lattice_tissue import LatticeTissue
from cell_config import QUICK_MOVES, overlay

pytestmark = pytest.mark.integration

DOMAIN = 85
SIM_TIME = 0.5  # s
TOOL_POSE_TOPICS = {"cutting_arm": topics.KNIFE_POSE.name, "pulling_arm": topics.GRIPPER_POSE.name}
DESCRIPTIONS = {"cutting_arm": topics.CUTTING_DESCRIPTION.name, "pulling_arm": topics.PULLING_DESCRIPTION.name}
JOINTS = {"cutting_arm": topics.CUTTING_JOINTS.name, "pulling_arm": topics.PULLING_JOINTS.name}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, Path]:
    base = tmp_path_factory.mktemp("tf")
    config = overlay(base, {**QUICK_MOVES, "run.max_sim_time": SIM_TIME})
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["cell", "--out", str(base / "run"), "--experiment", "2", "--params-file", str(config),
                             "--domain", str(DOMAIN)], capture_output=True, text=True, timeout=300, env=env)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # a timeout: not separated
    assert json.loads((base / "run" / "summary.json").read_text())["outcome"] == "stopped at max_sim_time"
    return base / "run", config


@pytest.fixture(scope="module")
def messages(run) -> dict[str, list[tuple[int, object]]]:
    """Every message of the bag by topic: (log time ns, message decoded by rosbags)."""
    out, _ = run
    by_topic: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([out / "bag"], default_typestore=TYPESTORE) as reader:
        for connection, timestamp, raw in reader.messages():
            by_topic.setdefault(connection.topic, []).append((timestamp, reader.deserialize(raw, connection.msgtype)))
    return by_topic


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def rotation_of(q) -> np.ndarray:
    return pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix()


def edges_of(message) -> list[FrameTransform]:
    return [FrameTransform(t.header.frame_id, t.child_frame_id, rotation_of(t.transform.rotation),
                           np.array([t.transform.translation.x, t.transform.translation.y, t.transform.translation.z]))
            for t in message.transforms]


def test_tf_from_the_world_to_each_tool_is_its_tool_pose_at_every_stamp(messages) -> None:
    (_, static), = messages[topics.TF_STATIC.name]
    static_edges = edges_of(static)
    assert {e.child for e in static_edges} == {"table", "cutting_arm/link_0", "pulling_arm/link_0"}
    assert all(e.parent == WORLD_FRAME for e in static_edges)
    tf_at = {stamp_ns(m.transforms[0].header): edges_of(m) for _, m in messages[topics.TF.name]}
    assert len(tf_at) >= round(SIM_TIME / 0.01)  # 100 Hz
    for arm, tool in (("cutting_arm", "knife_tip"), ("pulling_arm", "gripper_tip")):
        poses = messages[TOOL_POSE_TOPICS[arm]]
        assert len(poses) >= round(SIM_TIME / 0.01)
        for _, pose in poses:
            rotation, position = compose(static_edges + tf_at[stamp_ns(pose.header)], f"{arm}/{tool}")
            p = pose.pose.position
            np.testing.assert_allclose(position, [p.x, p.y, p.z], atol=1e-9, rtol=0)
            np.testing.assert_allclose(rotation, rotation_of(pose.pose.orientation), atol=1e-9, rtol=0)


def test_tf_carries_the_jazzy_type_hash(run) -> None:
    out, _ = run
    with open(next((out / "bag").glob("*.mcap")), "rb") as stream:
        summary = make_reader(stream).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    for topic in (topics.TF.name, topics.TF_STATIC.name):
        channel = channels[topic]
        assert summary.schemas[channel.schema_id].name == "tf2_msgs/msg/TFMessage"
        assert channel.metadata["topic_type_hash"] == TYPESTORE.hash_rihs01("tf2_msgs/msg/TFMessage")


def test_each_description_is_a_urdf_whose_joints_are_the_joint_states_names(messages) -> None:
    frames = {e.child for _, m in messages[topics.TF.name][:1] for e in edges_of(m)}
    frames |= {e.child for _, m in messages[topics.TF_STATIC.name] for e in edges_of(m)}
    for arm in ARM_NAMES:
        (_, description), = messages[DESCRIPTIONS[arm]]
        model = pin.buildModelFromXML(description.data)
        joint_names = [model.names[i] for i in range(1, model.njoints)]
        names_published = {tuple(m.name) for _, m in messages[JOINTS[arm]]}
        assert names_published == {tuple(joint_names)}
        links = {link.get("name") for link in ElementTree.fromstring(description.data).iter("link")}
        assert links <= frames and all(link.startswith(f"{arm}/") for link in links)


def test_the_meat_markers_are_the_muscles_outer_faces(run, messages) -> None:
    _, config = run
    tissue = LatticeTissue(load_cell_params([config], experiment=2).tissue)
    meat = messages[topics.MEAT_MARKERS.name]
    assert len(meat) >= round(SIM_TIME / 0.1)
    first, last = meat[0][1], meat[-1][1]
    for message in (first, last):
        assert [(m.ns, m.id, m.type) for m in message.markers] == [("meat", 0, 11), ("meat", 1, 11)]  # TRIANGLE_LIST
    geometry = tissue.params.geometry
    for marker, muscle in zip(first.markers, ("A", "B")):
        corners = np.array([[p.x, p.y, p.z] for p in marker.points])
        np.testing.assert_array_equal(corners, tissue.positions[tissue.surface_triangles(muscle)].reshape(-1, 3))
    for marker, muscle in zip(last.markers, ("A", "B")):
        corners = np.array([[p.x, p.y, p.z] for p in marker.points])
        assert len(corners) == 3 * len(tissue.surface_triangles(muscle))
        assert corners[:, 2].min() >= geometry.table_height - 1e-9  # on the table, never below it
        assert corners[:, 2].max() < geometry.top + 0.01
        assert geometry.x_min - 0.01 < corners[:, 0].min() and corners[:, 0].max() < geometry.x_max + 0.01
        assert np.abs(corners - np.array([[p.x, p.y, p.z] for p in first.markers[0 if muscle == "A" else 1].points])
                      ).max() > 0  # the surface moves with the pull


def test_the_guide_line_and_the_planned_path_are_line_strips(messages) -> None:
    for topic in (topics.GUIDE_LINE_MARKER.name, topics.DESIRED_PATH_MARKER.name):
        markers = [m for _, m in messages[topic]]
        assert markers and all(m.type == 4 for m in markers)  # LINE_STRIP
        assert any(len(m.points) >= 2 for m in markers)
