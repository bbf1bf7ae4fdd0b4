"""``viewer``: the live view of a running cell, for the Foxglove app (desktop or web), with no ROS
install on the viewing side (``cell --view``, or ``ros2 run arms_cell viewer`` beside a cell).

It subscribes to the topics of :data:`arms_cell.interfaces.view.VIEWED` serialized
(``raw=True``: the CDR bytes, never decoded) and forwards them unchanged with their ROS 2
message definitions over the Foxglove WebSocket protocol on ``viewer.host:viewer.port``
(:class:`arms_cell.view.server.ViewServer`), at most ``viewer.max_rate`` messages per second of
sim time on each stamped topic. A message's time is its header's stamp, for the others the
sim time of the node's clock (``/clock``); the server's time is the sim time.

It is off the lockstep's path: no node waits for it and it waits for none; its subscriptions are
shallow and keep-last (best effort on the per-period topics), so DDS drops what it has not taken
rather than holding the cell back; it takes its messages in bursts every BATCH_S, at a lower
scheduling priority than the cell's nodes (NICENESS). A client that does not keep up loses the
oldest messages (``viewer.backlog`` per client). A port already in use stops the node at start
with a message naming it (exit 2).
"""

from __future__ import annotations

import os
from collections.abc import Callable

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arms_cell.bag.cdr import leading_stamp_ns, leads_with_time
from arms_cell.config.viewer import VIEWER, VIEWER_SPECS, ViewerParams
from arms_cell.interfaces.view import VIEW_DEPTH, VIEWED, VIEWED_LATCHED, VIEWED_PER_PERIOD
from arms_cell.nodes.base import DrainingNode, message_class, run_node
from arms_cell.nodes.parameters import declare_and_validate
from arms_cell.nodes.qos import qos_of
from arms_cell.view.ports import view_urls
from arms_cell.view.server import ViewServer

NODE_NAME = "viewer"
BATCH_S = 0.01  # s messages gather between two takes: fewer wake-ups, off the lockstep's path
REPLAY_PERIOD = 0.1  # s (wall) between two looks for new subscribers to a latched topic
#: The viewer's scheduling niceness: on a machine the graph keeps busy, the lockstep's nodes come first.
NICENESS = 10


def view_qos(topic: str) -> QoSProfile:
    """The viewer's subscription to ``topic`` (:mod:`arms_cell.interfaces.view`): the cell's own
    QoS for a latched topic; volatile, VIEW_DEPTH deep for the others, best effort for the
    per-period ones."""
    if topic in VIEWED_LATCHED:
        return qos_of(topic)
    reliability = ReliabilityPolicy.BEST_EFFORT if topic in VIEWED_PER_PERIOD else ReliabilityPolicy.RELIABLE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=VIEW_DEPTH, reliability=reliability,
                      durability=DurabilityPolicy.VOLATILE)


class ViewerNode(DrainingNode):
    """Forwards the viewed topics to the Foxglove WebSocket server it runs."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        source = f"node '{self.get_fully_qualified_name()}'"
        p = ViewerParams.from_values(declare_and_validate(self, VIEWER_SPECS), VIEWER, source)
        classes = {topic.name: message_class(topic.msg_type) for topic in VIEWED}
        stamped = [name for name, cls in classes.items() if leads_with_time(cls)]
        self.server = ViewServer({topic.name: topic.msg_type for topic in VIEWED}, stamped=stamped,
                                 latched=VIEWED_LATCHED, host=p.host, port=p.port, max_rate=p.max_rate,
                                 backlog=p.backlog)
        self.loop.batch = BATCH_S
        for name, cls in classes.items():
            self.loop.subscribe(cls, name, self._forwarder(name, name in stamped), view_qos(name), raw=True)
        self.create_timer(REPLAY_PERIOD, self.server.replay_latched, clock=Clock(clock_type=ClockType.STEADY_TIME))
        address, app = view_urls(self.server.port)
        self.get_logger().info(f"live view on {address} (listening on {p.host}:{self.server.port}): open {app}, "
                               f"or in the Foxglove desktop app Open connection -> Foxglove WebSocket -> {address}; "
                               f"layout: foxglove/cell.json")

    def _forwarder(self, topic: str, stamped: bool) -> Callable[[bytes], None]:
        """The store of ``topic``'s raw subscription: each message to the server, at its time."""
        offer, now = self.server.offer, self.get_clock().now

        def forward(data: bytes) -> None:
            offer(topic, data, leading_stamp_ns(data) if stamped else now().nanoseconds)

        return forward

    def spin(self) -> None:
        """Take and forward until shutdown (no wait for the graph: nothing waits on the viewer)."""
        try:
            self.loop.spin(self.process)
        finally:
            forwarded = ", ".join(f"{topic} {count}" for topic, count in self.server.forwarded.items() if count)
            self.get_logger().info(f"forwarded: {forwarded or 'nothing'}; kept back by viewer.max_rate: "
                                   f"{self.server.thinned}")
            self.get_logger().info(self.loop.counters.line())

    def process(self) -> None:
        """After each burst: the clients' time, and the latched messages new subscribers lack."""
        self.server.set_time(self.get_clock().now().nanoseconds)
        self.server.replay_latched()

    def close(self) -> None:
        """Stop the server (every client is disconnected)."""
        self.server.stop()


def main(args: list[str] | None = None) -> None:
    os.nice(NICENESS)
    run_node(NODE_NAME, ViewerNode, args)


if __name__ == "__main__":
    main()
