"""QoS of the cell's topics: reliable, transient-local, deep queues (a lockstep run never drops).

Transient-local because discovery is not instantaneous: with a dozen processes starting on
two cores, the supervisor could answer the first state before its publisher had matched the
controllers, and a volatile tick 0 was then lost to them for good (the run stalled at step 2,
seen in about one two-cell run in three). A late-matched reader now gets the writer's history.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP_DEPTH = 1000

LOCKSTEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=LOCKSTEP_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
