"""The cell's topics' QoS as rclpy profiles (what they are and why: :mod:`arms_cell.interfaces.delivery`)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arms_cell.interfaces import topics
from arms_cell.interfaces.delivery import LOCKSTEP_DEPTH, delivery_of

#: Periods the sim may run ahead of the recorder's word on /recorder/recorded: with a safe
#: stop's hold after them (lockstep.hold_time, 500 periods at the defaults) they stay within
#: the LOCKSTEP_DEPTH messages a writer keeps for a reader that has not taken them.
RECORDER_SLACK = 400


def qos_of(topic: str, depth: int = LOCKSTEP_DEPTH) -> QoSProfile:
    """The QoS every node of the cell uses on ``topic`` (:func:`~arms_cell.interfaces.delivery.delivery_of`)."""
    delivery = delivery_of(topic, depth)
    durability = DurabilityPolicy.TRANSIENT_LOCAL if delivery.transient_local else DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=delivery.depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=durability)


#: The QoS of the lockstep topics.
LOCKSTEP_QOS = qos_of(topics.CUTTING_JOINTS.name)
