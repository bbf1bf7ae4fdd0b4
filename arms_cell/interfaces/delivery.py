"""How the cell's topics are delivered (pure data; :mod:`arms_cell.nodes.qos` makes rclpy's
profiles of it): reliable and deep everywhere (a lockstep run never drops a
message, and the recorder gets every one); transient-local only where the lockstep needs it.

The lockstep topics are transient-local because discovery is not instantaneous: with a dozen
processes starting on two cores, the supervisor could answer the first state before its
publisher had matched the controllers, and a volatile tick 0 was then lost to them for good
(the run stalled at step 2, seen in about one two-cell run in three). A late-matched reader
of them gets the writer's history. The other topics (clock, poses, markers, status, events,
desired path, tracking error, supervisor state) are volatile: nothing waits on them, and a
viewer joining late (``ros2 topic echo`` matches the publisher's durability) sees the
present, not a replay of the last thousand messages. The latched topics (/tf_static and the
robot descriptions, published once) keep their one message for every late reader, as tf2's
static broadcaster and robot_state_publisher do: transient-local, depth 1. No node takes an input (the sim
starts no time) before its publishers have matched every subscriber known to the graph, the
recorder's included (:meth:`arms_cell.nodes.base.DrainingNode.graph_missing`).

The camera's images are lockstep topics too (the vision waits on them), with a history of
``IMAGE_DEPTH`` images instead of a thousand: at most two are in flight in lockstep, the recorder
may lag by a second, and a thousand would hold half a gigabyte in the sim.
"""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.interfaces import topics

LOCKSTEP_DEPTH = 1000

#: The topics a node waits on before it answers a state.
LOCKSTEP_TOPICS = frozenset(t.name for t in (
    topics.CUTTING_JOINTS, topics.PULLING_JOINTS, topics.WRENCH, topics.GROUND_TRUTH, topics.LINK_NODES,
    topics.GUIDE_LINE, topics.CUTTING_COMMAND, topics.PULLING_COMMAND, topics.SEGMENT, topics.CAMERA_JOINTS,
    topics.CAMERA_COMMAND, topics.COLOR_IMAGE, topics.DEPTH_IMAGE))

#: Images kept for late or slow readers (1 s at 30 Hz).
IMAGE_DEPTH = 30
IMAGE_TOPICS = frozenset(t.name for t in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE))

#: Published once (or a value of which only the last counts), kept for late readers.
LATCHED_TOPICS = frozenset([*(t.name for t in (topics.TF_STATIC, *topics.ARM_DESCRIPTIONS.values())),
                            topics.RECORDER_HEARS, topics.RECORDER_RECORDED])


@dataclass(frozen=True)
class Delivery:
    """A topic's QoS: always reliable and keep-last; ``depth`` messages kept; transient-local
    (a late reader gets the history) or volatile."""

    depth: int
    transient_local: bool

    def __str__(self) -> str:
        """``reliable, transient local, 1000``."""
        return f"reliable, {'transient local' if self.transient_local else 'volatile'}, {self.depth}"


def delivery_of(topic: str, depth: int = LOCKSTEP_DEPTH) -> Delivery:
    """The QoS every node of the cell uses on ``topic`` (the recorder with its own depth):
    transient-local for the lockstep topics, and depth 1 for the latched ones, volatile for the
    others; at most ``IMAGE_DEPTH`` for the images."""
    if topic in LATCHED_TOPICS:
        depth = 1
    elif topic in IMAGE_TOPICS:
        depth = min(depth, IMAGE_DEPTH)
    return Delivery(depth, topic in LOCKSTEP_TOPICS | LATCHED_TOPICS)
