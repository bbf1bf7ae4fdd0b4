"""The live view's server: the cell's messages as they travel (CDR bytes), each channel with its
ROS 2 message definition, over the Foxglove WebSocket protocol.

The Foxglove SDK (``foxglove-sdk``, a Rust core) serves the protocol from its own threads. A
channel is advertised once its topic's first message has come (so a geometric-camera run
advertises no camera topic); its schema is the type's ``ros2msg`` definition with every nested
type, as rosbag2 stores it in a bag (:func:`arms_cell.bag.schema.message_definition`), so the
Foxglove app decodes the cell's messages as it does a bag's. The server's time (the protocol's
``time`` capability) is the cell's sim time.

A slow client does not slow the cell: :meth:`ViewServer.offer` only queues a message for each
client, and the SDK keeps at most ``backlog`` messages per client, dropping the oldest data when
the queue is full (its control messages share a queue of that size; a client that lets that
fill is disconnected). A latched topic's last message is sent again whenever a client
subscribes to it, so a client that connects late still has the fixed frames and the arms'
descriptions.
"""

from __future__ import annotations

import threading
from collections.abc import Collection, Mapping

import foxglove
from foxglove import Capability, Channel, Context, Schema
from foxglove.websocket import ChannelView, Client, ServerListener

from arms_cell.bag.schema import SCHEMA_ENCODING, full_type_name, message_definition
from arms_cell.interfaces.view import RateLimiter
from arms_cell.view.ports import ViewPortError

MESSAGE_ENCODING = "cdr"
SERVER_NAME = "arms_cell"


class _LatchedSubscriptions(ServerListener):
    """The SDK's listener (called on its own threads): which latched topics clients have
    subscribed to since :meth:`take` last ran."""

    def __init__(self, latched: frozenset[str]) -> None:
        self.latched = latched
        self._lock = threading.Lock()
        self._topics: set[str] = set()

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        if channel.topic in self.latched:
            with self._lock:
                self._topics.add(channel.topic)

    def take(self) -> set[str]:
        """The latched topics subscribed to since the last call."""
        with self._lock:
            topics, self._topics = self._topics, set()
        return topics


class ViewServer:
    """A Foxglove WebSocket server forwarding the cell's topics.

    ``types`` maps each topic to its type (``pkg/msg/Type``); the topics of ``stamped`` have their
    messages' stamps as time, and are thinned to ``max_rate`` per second of it
    (:class:`~arms_cell.interfaces.view.RateLimiter`); those of ``latched`` are sent again to
    each client that subscribes.

    Raises:
        ViewPortError: the port is taken.
        MessageDefinitionNotFoundError: a type's .msg file is not installed.
    """

    def __init__(self, types: Mapping[str, str], *, stamped: Collection[str] = (), latched: Collection[str] = (),
                 host: str = "127.0.0.1", port: int = 8765, max_rate: float = 100.0, backlog: int = 1024) -> None:
        self._schemas = {topic: Schema(name=full_type_name(msg_type), encoding=SCHEMA_ENCODING,
                                       data=message_definition(msg_type).encode())
                         for topic, msg_type in types.items()}
        self._limiters = {topic: RateLimiter(max_rate) for topic in stamped}
        self._latched = _LatchedSubscriptions(frozenset(latched))
        self._last: dict[str, tuple[bytes, int]] = {}  # each latched topic's last message and time
        self._channels: dict[str, Channel] = {}
        self._time_ns = -1
        self.forwarded = dict.fromkeys(types, 0)  # messages handed to the server, per topic (replays too)
        self.thinned = 0  # messages the rate limit kept back
        self._context = Context()
        try:
            self._server = foxglove.start_server(name=SERVER_NAME, host=host, port=port,
                                                 capabilities=[Capability.Time], server_listener=self._latched,
                                                 context=self._context, message_backlog_size=backlog)
        except RuntimeError as exc:  # the SDK's FoxgloveError: "Failed to bind port: Address already in use ..."
            raise ViewPortError(host, port, str(exc).removeprefix("FoxgloveError: ")) from None

    @property
    def port(self) -> int:
        """The port the server listens on (the one chosen for port 0)."""
        return self._server.port

    def offer(self, topic: str, data: bytes, time_ns: int) -> bool:
        """Forward one message of ``topic`` (its CDR bytes, its time in ns of sim time) to every
        client subscribed to it, unless the rate limit keeps it back; whether it went."""
        limiter = self._limiters.get(topic)
        if limiter is not None and not limiter.admit(time_ns):
            self.thinned += 1
            return False
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channels[topic] = Channel(topic, message_encoding=MESSAGE_ENCODING,
                                                      schema=self._schemas[topic], context=self._context)
        if topic in self._latched.latched:
            self._last[topic] = (data, time_ns)
        channel.log(data, log_time=time_ns)
        self.forwarded[topic] += 1
        return True

    def set_time(self, time_ns: int) -> None:
        """Tell the clients the sim time (ns), when it has moved on."""
        if time_ns > self._time_ns:
            self._time_ns = time_ns
            self._server.broadcast_time(time_ns)

    def replay_latched(self) -> None:
        """Send each latched topic a client has subscribed to since the last call its last
        message again (the SDK keeps no history for late subscribers)."""
        for topic in self._latched.take():
            data, time_ns = self._last[topic]
            self._channels[topic].log(data, log_time=time_ns)
            self.forwarded[topic] += 1

    def stop(self) -> None:
        """Close every client's connection and stop listening."""
        self._server.stop()
