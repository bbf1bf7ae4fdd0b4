"""The RViz 2 config and the Foxglove layout of the package open on the cell's frames and topics:
they parse, name the displays the cell needs, and name no topic the cell does not publish."""

from __future__ import annotations

import importlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from arms_cell.interfaces import topics

ROOT = Path(__file__).resolve().parents[1]
RVIZ, FOXGLOVE = ROOT / "rviz" / "cell.rviz", ROOT / "foxglove" / "cell.json"
DESCRIPTIONS = [topics.CUTTING_DESCRIPTION.name, topics.PULLING_DESCRIPTION.name, topics.CAMERA_DESCRIPTION.name]
#: The message type each RViz display class shows.
RVIZ_TYPES = {
    "rviz_default_plugins/RobotModel": "std_msgs/msg/String",
    "rviz_default_plugins/MarkerArray": "visualization_msgs/msg/MarkerArray",
    "rviz_default_plugins/Marker": "visualization_msgs/msg/Marker",
    "rviz_default_plugins/Path": "nav_msgs/msg/Path",
    "rviz_default_plugins/Image": "sensor_msgs/msg/Image",
}


def type_of(topic: str) -> str:
    """The topic's type from the cell's table; fails for any other name."""
    assert topic in topics.TOPIC_TYPES, f"{topic} is not in arms_cell.interfaces.topics"
    return topics.TOPIC_TYPES[topic]


@pytest.fixture(scope="module")
def rviz() -> dict[str, Any]:
    return yaml.safe_load(RVIZ.read_text())


@pytest.fixture(scope="module")
def foxglove() -> dict[str, Any]:
    return json.loads(FOXGLOVE.read_text())


def displays(rviz: dict[str, Any], cls: str) -> list[dict[str, Any]]:
    return [d for d in rviz["Visualization Manager"]["Displays"] if d["Class"] == f"rviz_default_plugins/{cls}"]


def topic_of(display: dict[str, Any]) -> str:
    return (display.get("Topic") or display.get("Description Topic"))["Value"]


def test_rviz_shows_the_cell_in_the_world_frame(rviz: dict[str, Any]) -> None:
    assert rviz["Visualization Manager"]["Global Options"]["Fixed Frame"] == "world"
    assert len(displays(rviz, "TF")) == 1
    models = displays(rviz, "RobotModel")
    assert [topic_of(d) for d in models] == DESCRIPTIONS
    for model in models:  # the sim publishes each description once, transient local
        assert model["Description Source"] == "Topic" and model["TF Prefix"] == ""
        assert model["Description Topic"]["Durability Policy"] == "Transient Local"
    assert {topic_of(d) for d in displays(rviz, "MarkerArray")} == {topics.MEAT_MARKERS.name, topics.LINK_MARKERS.name}
    assert {topic_of(d) for d in displays(rviz, "Marker")} == {topics.GUIDE_LINE_MARKER.name,
                                                               topics.DESIRED_PATH_MARKER.name}
    assert [topic_of(d) for d in displays(rviz, "Path")] == [topics.GUIDE_LINE.name]
    assert [topic_of(d) for d in displays(rviz, "Image")] == [topics.COLOR_IMAGE.name]  # with vision.source camera


def test_rviz_names_only_the_cells_topics_with_their_types(rviz: dict[str, Any]) -> None:
    for display in rviz["Visualization Manager"]["Displays"]:
        if display["Class"] in RVIZ_TYPES:
            assert type_of(topic_of(display)) == RVIZ_TYPES[display["Class"]], display["Name"]
        else:
            assert "Topic" not in display and "Description Topic" not in display, display["Name"]


def test_foxglove_layout_places_every_panel(foxglove: dict[str, Any]) -> None:
    def panels(node: str | dict[str, Any]) -> Iterator[str]:
        if isinstance(node, str):
            yield node
        else:
            yield from panels(node["first"])
            yield from panels(node["second"])

    assert sorted(panels(foxglove["layout"])) == sorted(foxglove["configById"])


def test_foxglove_3d_panel_shows_the_cell(foxglove: dict[str, Any]) -> None:
    (scene,) = [c for panel, c in foxglove["configById"].items() if panel.startswith("3D!")]
    assert scene["followTf"] == "world"
    urdfs = [layer for layer in scene["layers"].values() if layer["layerId"] == "foxglove.Urdf"]
    assert [(u["sourceType"], u["topic"], u["framePrefix"]) for u in urdfs] == [("topic", t, "") for t in DESCRIPTIONS]
    shown = {name for name, settings in scene["topics"].items() if settings["visible"]}
    assert {topics.MEAT_MARKERS.name, topics.LINK_MARKERS.name, topics.GUIDE_LINE_MARKER.name,
            topics.DESIRED_PATH_MARKER.name, topics.GUIDE_LINE.name} <= shown
    for name in [*scene["topics"], *(u["topic"] for u in urdfs)]:
        type_of(name)


def test_foxglove_shows_the_eye_in_hand_cameras_image(foxglove: dict[str, Any]) -> None:
    (image,) = [c for panel, c in foxglove["configById"].items() if panel.startswith("Image!")]
    assert type_of(image["imageMode"]["imageTopic"]) == "sensor_msgs/msg/Image"


def test_foxglove_plots_read_fields_the_messages_have(foxglove: dict[str, Any]) -> None:
    paths = [p["value"] for panel, c in foxglove["configById"].items() if panel.startswith("Plot!") for p in c["paths"]]
    assert f"{topics.WRENCH.name}.wrench.force.y" in paths
    assert {p.split(".")[0] for p in paths} >= {topics.KNIFE_POSE.name, topics.GRIPPER_POSE.name}
    for path in paths:
        topic, *fields = path.split(".")
        package, _, name = type_of(topic).split("/")
        value = getattr(importlib.import_module(f"{package}.msg"), name)()
        for field in fields:
            value = getattr(value, field)
        assert isinstance(value, float), path
