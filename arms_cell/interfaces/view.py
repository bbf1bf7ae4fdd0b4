"""What the live view of a running cell forwards, and how (pure data and a rate limiter).

The viewer node (:mod:`arms_cell.nodes.viewer`) subscribes to :data:`VIEWED` and the view's
server (:mod:`arms_cell.view.server`) forwards each message unchanged to Foxglove. These are
the topics the shipped layout ``foxglove/cell.json`` shows (a test checks it), and what a viewer
needs besides: the frames (/tf, /tf_static), the arms' joint states, the pulling force, the
knife's tracking error and the status of the sim and the supervisor.

Delivery to the viewer never slows the cell: every subscription is keep-last and shallow, so a
writer, which keeps its own last messages, never waits for it. The per-period topics (joint
states, wrench: a message every control period) are best effort, the cheapest for the writer, a
lost one a lost frame; the others (markers, meshes, images, status: fewer and larger, which best
effort would lose whole for one lost fragment) reliable and volatile; the latched ones reliable
and transient-local, as tf2 takes them, so that the viewer gets their one message however late
it starts. A stamped topic faster than ``viewer.max_rate`` (the 1 kHz joint states and wrench)
is thinned to the first message of each 1/max_rate slot of sim time: :class:`RateLimiter`.
"""

from __future__ import annotations

from arms_cell.interfaces import topics
from arms_cell.interfaces.delivery import LATCHED_TOPICS
from arms_cell.interfaces.topics import Topic

#: The topics the live view forwards: the layout's, and the frames, joint states, wrench,
#: tracking error and status (the camera arm's and camera's only come with vision.source camera).
VIEWED: tuple[Topic, ...] = (
    topics.TF, topics.TF_STATIC, *topics.ARM_DESCRIPTIONS.values(), *topics.ARM_JOINTS.values(), topics.WRENCH,
    *topics.ARM_TOOL_POSES.values(), topics.MEAT_MARKERS, topics.LINK_MARKERS, topics.GUIDE_LINE,
    topics.GUIDE_LINE_MARKER, topics.DESIRED_PATH_MARKER, topics.TRACKING_ERROR, topics.SIM_STATUS,
    topics.SUPERVISOR_STATE, topics.COLOR_IMAGE)

#: The viewed topics published once and kept for late readers: a client that subscribes later
#: is sent their last message again.
VIEWED_LATCHED = frozenset(t.name for t in VIEWED if t.name in LATCHED_TOPICS)

#: The viewed topics published every control period: best effort to the viewer.
VIEWED_PER_PERIOD = frozenset(t.name for t in VIEWED if t in topics.PER_PERIOD_TOPICS)

#: Messages the viewer's subscriptions keep between two of its takes (it takes every 10 ms or
#: so; older ones are dropped for it, never for the cell).
VIEW_DEPTH = 50


class RateLimiter:
    """At most one message per slot of ``1 / max_rate`` seconds of the messages' own time.

    A message passes when its stamp falls in a later slot (or, after a reset of the cell, an
    earlier one) than the last message that passed: of stamps every 1 ms at ``max_rate`` 100 Hz,
    those at 0, 10, 20 ... ms pass. Slots, not intervals: a topic at the limit passes whole
    (the cell's stamps are whole multiples of its period, in ns) even when it comes late in its slot.
    """

    def __init__(self, max_rate: float) -> None:
        """``max_rate``: messages per second of sim time, > 0."""
        if not max_rate > 0:
            raise ValueError(f"max_rate {max_rate!r}: expected a rate > 0 (Hz)")
        self.slot_ns = max(1, round(1e9 / max_rate))
        self._last_slot: int | None = None

    def admit(self, stamp_ns: int) -> bool:
        """Whether the message stamped ``stamp_ns`` (ns of sim time) passes."""
        slot = stamp_ns // self.slot_ns
        if slot == self._last_slot:
            return False
        self._last_slot = slot
        return True
