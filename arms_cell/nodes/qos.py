"""QoS of the cell's topics: reliable and deep everywhere (a lockstep run never drops a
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

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arms_cell.interfaces import topics

LOCKSTEP_DEPTH = 1000
#: Periods the sim may run ahead of the recorder's word on /recorder/recorded: with a safe
#: stop's hold after them (lockstep.hold_time, 500 periods at the defaults) they stay within
#: the LOCKSTEP_DEPTH messages a writer keeps for a reader that has not taken them.
RECORDER_SLACK = 400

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


def qos_of(topic: str, depth: int = LOCKSTEP_DEPTH) -> QoSProfile:
    """The QoS every node of the cell uses on ``topic`` (the recorder with its own depth):
    transient-local for the lockstep topics, and depth 1 for the latched ones, volatile for the others;
    at most ``IMAGE_DEPTH`` for the images."""
    if topic in LATCHED_TOPICS:
        depth = 1
    elif topic in IMAGE_TOPICS:
        depth = min(depth, IMAGE_DEPTH)
    durability = (DurabilityPolicy.TRANSIENT_LOCAL if topic in LOCKSTEP_TOPICS | LATCHED_TOPICS
                  else DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=durability)


#: The QoS of the lockstep topics.
LOCKSTEP_QOS = qos_of(topics.CUTTING_JOINTS.name)
