"""The roles of the graph (arms_cell.interfaces.roles) are what the code does: each node, built
in this process with the launcher's parameter file, creates exactly its role's publishers,
subscriptions and services; the roles' answers are the topic table's per-period and frame
answers; the sim waits for the roles whose answers it gates."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node

from arms_cell.config.cell import CELL_NODES, NODE_GROUPS, SPECS_BY_NAME, cell_params, load_cell_params
from arms_cell.errors import ArmsCellError
from arms_cell.interfaces import topics
from arms_cell.interfaces.roles import GEOMETRIC, ROLES, SIM, SOURCES, Every, Role, role
from arms_cell.launch import cell_nodes, node_parameters
from arms_cell.nodes.controllers import CameraControllerNode, CuttingControllerNode, PullingControllerNode
from arms_cell.nodes.qos import qos_of
from arms_cell.nodes.recorder import Recorder
from arms_cell.nodes.sim import COMMAND_SOURCES, SimNode
from arms_cell.nodes.supervisor import SupervisorNode
from arms_cell.nodes.vision import VisionNode

#: ROS's own entities of every node (parameter events, parameter and type-description services).
ROS_OWN = ("rcl_interfaces", "type_description_interfaces")


def running(source: str) -> list[Role]:
    return [r for r in ROLES if r.runs(source)]


def publisher_of(topic: topics.Topic, source: str) -> list[str]:
    return [r.name for r in running(source) if topic in r.published(source)]


def test_every_node_of_the_cell_has_a_role_and_every_role_is_a_node() -> None:
    names = [r.name for r in ROLES]
    assert sorted(names) == sorted(CELL_NODES) == sorted(NODE_GROUPS)
    assert len(set(names)) == len(names)


@pytest.mark.parametrize("node, choice", [("cutting_controller", "correction_returns"),
                                          ("supervisor", "retreat_to_start"), ("supervisor", "span_widest")])
def test_a_node_declares_the_groups_its_camera_choices_read(node: str, choice: str) -> None:
    """A choice whose ``auto`` follows vision.source resolves, from the groups the node declares
    (the others at their defaults), as it does from the whole cell's parameters."""
    whole = load_cell_params(assignments=["vision.source=camera"])
    declared = cell_params({name: value for name, value in whole.values().items()
                            if name.split(".")[0] in NODE_GROUPS[node]})
    assert getattr(declared, choice) is getattr(whole, choice) is True


def test_a_role_is_found_by_its_name_and_an_unknown_one_is_named() -> None:
    assert all(role(r.name) is r for r in ROLES)
    with pytest.raises(ArmsCellError, match=r"no role 'simulator'.*roles: sim, vision"):
        role("simulator")


@pytest.mark.parametrize("source", SOURCES)
def test_the_roles_of_a_run_are_the_nodes_the_launcher_starts(source: str) -> None:
    params = load_cell_params(assignments=[f"vision.source={source}"])
    assert {r.name for r in running(source)} == set(cell_nodes(params))


def test_the_sources_are_the_values_of_vision_source() -> None:
    assert set(SOURCES) == set(SPECS_BY_NAME["vision.source"].choices)


@pytest.mark.parametrize("source", SOURCES)
def test_every_topic_a_role_subscribes_is_published_by_a_role_of_the_run(source: str) -> None:
    for r in running(source):
        if r.name == "recorder":  # it records recorder.topics: those of the run that are published
            continue
        unpublished = [t.name for t in r.subscribed(source) if not publisher_of(t, source)]
        assert not unpublished, f"{r.name} subscribes {unpublished}, which no role of a {source} run publishes"


@pytest.mark.parametrize("source", SOURCES)
def test_every_topic_of_a_run_has_one_publishing_role(source: str) -> None:
    published = {t for r in running(source) for t in r.published(source)}
    several = {t.name: publisher_of(t, source) for t in published if len(publisher_of(t, source)) > 1}
    assert not several


def test_every_topic_of_the_table_is_published_and_recorded() -> None:
    published = {t for source in SOURCES for r in running(source) for t in r.published(source)}
    assert set(topics.ALL_TOPICS) <= published
    recorded = role("recorder").subscribed(GEOMETRIC)
    assert [t.name for t in recorded] == list(SPECS_BY_NAME["recorder.topics"].default)


def test_the_answers_are_the_topic_tables_per_period_and_frame_answers() -> None:
    answers = [(r, a) for r in ROLES for a in r.answers]
    per_period = {a.topic for _, a in answers if a.every is Every.PERIOD}
    assert per_period == set(topics.PER_PERIOD_TOPICS) - set(topics.STATE_TOPICS)
    assert {a.topic for _, a in answers if a.every is Every.FRAME} == {answer for answer, _ in topics.FRAME_ANSWERS}
    frame_asked = {a.asked for _, a in answers if a.every is Every.FRAME and a.source == GEOMETRIC}
    assert frame_asked == {(asked,) for _, asked in topics.FRAME_ANSWERS}


@pytest.mark.parametrize("source", SOURCES)
def test_every_answer_answers_a_state_the_role_subscribes_with_a_topic_it_publishes(source: str) -> None:
    frame_topics = {t for t in SIM.published(source) if t.rate == topics.LINK_NODES.rate}
    for r in running(source):
        for answer in r.answers_in(source):
            states = set(topics.STATE_TOPICS) | (frame_topics if answer.every is Every.FRAME else set())
            assert set(answer.asked) <= states, f"{r.name} answers {answer.asked}: not the sim's state"
            assert set(answer.asked) <= set(r.subscribed(source)), f"{r.name} does not subscribe {answer.asked}"
            assert answer.topic in r.published(source), f"{r.name} does not publish {answer.topic.name}"
        assert r.answers_in(source) or not r.sim_waits


def test_the_sim_waits_every_period_for_the_roles_whose_answers_it_gates() -> None:
    """The arms' commands (nodes/sim.py's COMMAND_SOURCES) and the supervisor's decision."""
    for arm, name in COMMAND_SOURCES.items():
        assert [a.topic for a in role(name).answers if a.every is Every.PERIOD] == [topics.ARM_COMMANDS[arm]]
    waited = {r.name for r in ROLES if r.sim_waits}
    assert waited == {*COMMAND_SOURCES.values(), *publisher_of(topics.SEGMENT, GEOMETRIC)}
    assert {r.name for r in ROLES if any(a.every is Every.FRAME for a in r.answers)} == {"vision"}


# --- the nodes themselves --------------------------------------------------------------------

NODES = {"sim": SimNode, "vision": VisionNode, "cutting_controller": CuttingControllerNode,
         "pulling_controller": PullingControllerNode, "camera_controller": CameraControllerNode,
         "supervisor": SupervisorNode, "recorder": lambda: Recorder(threading.Event())}


def _type(entity_type: type, kind: str) -> str:
    """``pkg/kind/Type`` of a message or service class."""
    return f"{entity_type.__module__.split('.')[0]}/{kind}/{entity_type.__name__}"


def _own(entity_type: type) -> bool:
    return entity_type.__module__.split(".")[0] not in ROS_OWN


@pytest.fixture(scope="module", params=SOURCES)
def built(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, dict]]:
    """Every node of a run of each vision.source, built (not spun) in this process with the
    launcher's DIR/params.yaml, and no discovery (nothing on any ROS domain sees them)."""
    source = request.param
    out = tmp_path_factory.mktemp(f"roles_{source}")
    params_file = node_parameters(load_cell_params(assignments=[f"vision.source={source}"]), out)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
        rclpy.init(args=["--ros-args", "--params-file", str(params_file)])
        nodes: dict[str, Node] = {}
        try:
            for r in running(source):
                nodes[r.name] = NODES[r.name]()
            yield source, nodes
        finally:
            for node in nodes.values():
                close = getattr(node, "close", None)
                if close is not None:
                    close()
                node.destroy_node()
            rclpy.try_shutdown()


def test_each_node_creates_exactly_the_topics_and_services_of_its_role(built: tuple[str, dict[str, Node]]) -> None:
    source, nodes = built
    for name, node in nodes.items():
        r = role(name)
        assert node.get_name() == r.name
        publishers = {(p.topic_name, _type(p.msg_type, "msg")) for p in node.publishers if _own(p.msg_type)}
        assert publishers == {(t.name, t.msg_type) for t in r.published(source)}, name
        subscriptions = {(s.topic_name, _type(s.msg_type, "msg")) for s in node.subscriptions}
        assert subscriptions == {(t.name, t.msg_type) for t in r.subscribed(source)}, name
        services = {(s.srv_name, _type(s.srv_type, "srv")) for s in node.services if _own(s.srv_type)}
        assert services == {(s.name, s.srv_type) for s in r.serves}, name


def test_each_node_offers_the_qos_of_its_topics(built: tuple[str, dict[str, Node]]) -> None:
    _, nodes = built
    for name, node in nodes.items():
        for publisher in (p for p in node.publishers if _own(p.msg_type)):
            expected = qos_of(publisher.topic_name)
            offered = publisher.qos_profile
            assert (offered.reliability, offered.durability, offered.depth) == (
                expected.reliability, expected.durability, expected.depth), f"{name} on {publisher.topic_name}"


def test_each_node_waits_for_the_nodes_the_launcher_names(built: tuple[str, dict[str, Node]]) -> None:
    """Every node reads lockstep.wait_for_nodes from the run's parameter file (the camera
    controller included in a camera run), not the parameter's default."""
    source, nodes = built
    waited = sorted(name for name in cell_nodes(load_cell_params(assignments=[f"vision.source={source}"]))
                    if name != "sim")
    for name, node in nodes.items():
        assert sorted(node.get_parameter("lockstep.wait_for_nodes").value) == waited, name
