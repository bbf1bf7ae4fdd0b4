"""The roles of the cell's graph: what the node in each role subscribes, publishes, serves and
answers, as plain data over the topic table (:mod:`arms_cell.interfaces.topics`).

A role is a node name of the graph. Whoever runs a node of their own in a role must give it
that name and these topics (docs/roles.md is generated from this module). Two more facts of
each role live where the code states them: the parameter groups its node declares are
``arms_cell.config.cell.NODE_GROUPS[name]``, and the QoS of every topic is
``arms_cell.interfaces.delivery.delivery_of``.

The answer rule: a role that answers a state publishes, for each state it answers, one message
whose header stamp is that state's (t_k = k dt, so the step k = stamp / dt). The sim waits for
the answers given every control period before it integrates one; the answers given per camera
frame are waited for by the roles that use them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from arms_cell.errors import ArmsCellError
from arms_cell.interfaces import topics
from arms_cell.interfaces.topics import Topic
from arms_cell.interfaces.view import VIEWED

#: The values of ``vision.source``: the guide line from the links' nodes, or from the
#: eye-in-hand camera's images (the camera arm and its controller then run too).
GEOMETRIC, CAMERA = "geometric", "camera"
SOURCES = (GEOMETRIC, CAMERA)

#: The recorder's words to the sim (not recorded): once, that it hears every node; then the step
#: through which the bag holds every state topic.
RECORDER_HEARS = Topic(topics.RECORDER_HEARS, "std_msgs/msg/String", "latched",
                       "the names of the nodes the recorder hears, once it hears all of them: the sim starts "
                       "time then")
RECORDER_RECORDED = Topic(topics.RECORDER_RECORDED, "std_msgs/msg/Int64", "latched",
                          "the step through which the bag holds every state topic: the sim keeps within "
                          "arms_cell.nodes.qos.RECORDER_SLACK periods of it")


@dataclass(frozen=True)
class Use:
    """A topic a role subscribes or publishes: with either ``vision.source`` (``source`` None)
    or with that one only."""

    topic: Topic
    source: str | None = None

    def applies(self, source: str) -> bool:
        """Whether the role uses the topic in a run of this ``vision.source``."""
        return self.source in (None, source)


class Every(Enum):
    """How often a role answers."""

    PERIOD = "every control period (sim.control_period)"
    FRAME = "every camera frame (camera.rate_hz)"


@dataclass(frozen=True)
class Answer:
    """What a role answers: for each state of ``asked`` (the messages of one step that it needs,
    each stamped t_k), one message on ``topic`` stamped t_k; with either ``vision.source`` or
    with ``source`` only."""

    asked: tuple[Topic, ...]
    topic: Topic
    every: Every
    source: str | None = None

    def applies(self, source: str) -> bool:
        """Whether the role answers so in a run of this ``vision.source``."""
        return self.source in (None, source)


@dataclass(frozen=True)
class Service:
    """A service a role serves: its name and type (``pkg/srv/Type``)."""

    name: str
    srv_type: str


@dataclass(frozen=True)
class Role:
    """One node of the graph: its name, what it is for, its topics, services and answers; it
    runs with either ``vision.source`` (``source`` None) or with that one only."""

    name: str
    purpose: str
    subscribes: tuple[Use, ...]
    publishes: tuple[Use, ...]
    answers: tuple[Answer, ...] = ()
    serves: tuple[Service, ...] = ()
    source: str | None = None

    def runs(self, source: str) -> bool:
        """Whether the role is in a run of this ``vision.source``."""
        return self.source in (None, source)

    def subscribed(self, source: str) -> tuple[Topic, ...]:
        """The topics the role subscribes in a run of this ``vision.source``."""
        return tuple(use.topic for use in self.subscribes if use.applies(source))

    def published(self, source: str) -> tuple[Topic, ...]:
        """The topics the role publishes in a run of this ``vision.source``."""
        return tuple(use.topic for use in self.publishes if use.applies(source))

    def answers_in(self, source: str) -> tuple[Answer, ...]:
        """The role's answers in a run of this ``vision.source``."""
        return tuple(answer for answer in self.answers if answer.applies(source))

    @property
    def sim_waits(self) -> bool:
        """Whether the sim waits for this role's answer every control period."""
        return any(answer.every is Every.PERIOD for answer in self.answers)


def _camera_arm(arm: str) -> str | None:
    """The ``vision.source`` an arm's topics need: the camera arm's only with the camera."""
    return CAMERA if arm == "camera_arm" else None


def _per_arm(*tables: dict[str, Topic]) -> tuple[Use, ...]:
    """Each arm's topic of each table (topics.ARM_JOINTS, ...), the camera arm's with the camera only."""
    return tuple(Use(table[arm], _camera_arm(arm)) for table in tables for arm in table)


#: Every node runs with ``use_sim_time``: rclpy's time source subscribes /clock.
_SIM_TIME = Use(topics.CLOCK)
_DECISION = Use(topics.SEGMENT)


def _controller(name: str, arm: str, purpose: str, asked: tuple[Topic, ...], inputs: tuple[Use, ...] = (),
                outputs: tuple[Use, ...] = ()) -> Role:
    """Node ``name``, the controller of ``arm``: it answers each state of its arm (``asked``)
    with the arm's effort command, using the supervisor's decision and ``inputs``."""
    command = topics.ARM_COMMANDS[arm]
    return Role(name, purpose, (_SIM_TIME, *(Use(topic) for topic in asked), _DECISION, *inputs),
                (Use(command), *outputs), (Answer(asked, command, Every.PERIOD),), source=_camera_arm(arm))


SIM = Role(
    "sim", "Steps the arms and the meat: publishes each state, and integrates a period once its answers are in.",
    (_SIM_TIME, *_per_arm(topics.ARM_COMMANDS), _DECISION, Use(RECORDER_HEARS), Use(RECORDER_RECORDED)),
    (Use(topics.CLOCK), *_per_arm(topics.ARM_JOINTS, topics.ARM_TOOL_POSES, topics.ARM_DESCRIPTIONS),
     Use(topics.WRENCH), Use(topics.GROUND_TRUTH), Use(topics.SIM_EVENTS), Use(topics.LINK_NODES),
     *(Use(topic, CAMERA) for topic in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.CAMERA_INFO)),
     Use(topics.LINK_MARKERS), Use(topics.SIM_STATUS), Use(topics.MEAT_MARKERS), Use(topics.TF),
     Use(topics.TF_STATIC)),
    serves=(Service(topics.RESET_SERVICE, "std_srvs/srv/Trigger"),
            Service(topics.PAUSE_SERVICE, "std_srvs/srv/SetBool")))

VISION = Role(
    "vision", "Turns each camera frame into the guide line seen, at the depth of the current passage (with the "
              "geometric source, during a cut, the line of the level being cut, on both sides of the front).",
    (_SIM_TIME, Use(topics.LINK_NODES, GEOMETRIC),
     *(Use(topic, CAMERA) for topic in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.CAMERA_JOINTS)), _DECISION),
    (Use(topics.GUIDE_LINE), Use(topics.GUIDE_LINE_MARKER)),
    (Answer((topics.LINK_NODES,), topics.GUIDE_LINE, Every.FRAME, GEOMETRIC),
     Answer((topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.CAMERA_JOINTS), topics.GUIDE_LINE, Every.FRAME, CAMERA)))

CUTTING_CONTROLLER = _controller(
    "cutting_controller", "cutting_arm",
    "Computes the cutting arm's joint torques: the knife along the passage, Cartesian computed torque, with the "
    "online correction in experiment 2.",
    (topics.CUTTING_JOINTS,), (Use(topics.GUIDE_LINE),),
    (Use(topics.DESIRED_PATH), Use(topics.DESIRED_PATH_MARKER), Use(topics.TRACKING_ERROR)))

PULLING_CONTROLLER = _controller(
    "pulling_controller", "pulling_arm",
    "Computes the pulling arm's joint torques: impedance control at the set pulling force.",
    (topics.PULLING_JOINTS, topics.WRENCH))

CAMERA_CONTROLLER = _controller(
    "camera_controller", "camera_arm",
    "Computes the camera arm's joint torques: the camera looks at the valley ahead of the knife.",
    (topics.CAMERA_JOINTS,))

SUPERVISOR = Role(
    "supervisor", "Runs the passages: decides each period the knife's motion, whether the arm pulls, and when "
    "the run is over.",
    (_SIM_TIME, Use(topics.GROUND_TRUTH), Use(topics.GUIDE_LINE)),
    (Use(topics.SEGMENT), Use(topics.SUPERVISOR_STATE)),
    (Answer((topics.GROUND_TRUTH,), topics.SEGMENT, Every.PERIOD),))

RECORDER = Role(
    "recorder", "Writes every topic into the run's bag, and tells the sim how far the bag holds every state.",
    tuple(Use(topic) for topic in topics.ALL_TOPICS),  # recorder.topics' default; /clock is its time too
    (Use(RECORDER_HEARS), Use(RECORDER_RECORDED)),
    serves=(Service("/recorder/stop", "std_srvs/srv/Trigger"),))  # closes the bag at once, ends the node

#: Every role of the graph.
ROLES = (SIM, VISION, CUTTING_CONTROLLER, PULLING_CONTROLLER, CAMERA_CONTROLLER, SUPERVISOR, RECORDER)
_BY_NAME = {r.name: r for r in ROLES}

#: The live view (``cell --view``): the viewed topics, as they are, to the Foxglove app.
VIEWER = Role(
    "viewer", "Serves the live view: forwards the viewed topics, as they are, to the Foxglove app over WebSocket.",
    (_SIM_TIME, *(Use(topic) for topic in VIEWED)), ())
#: The optional roles, started on request and off the lockstep's path: they answer nothing, no
#: node waits for them, and what they read stays "viewers only" in the roles' tables (a node of
#: yours may still leave it out).
OPTIONAL_ROLES = (VIEWER,)


def role(name: str) -> Role:
    """The role of node ``name``; ArmsCellError naming it and the roles there are if none."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ArmsCellError(f"no role {name!r} in the cell's graph (roles: {', '.join(_BY_NAME)})") from None
