"""A client of the Foxglove WebSocket protocol, over the ``websockets`` package, for the tests of
the live view and benchmarks/bench_viewer.py; and a decoder of the channels' CDR messages built
from the schemas the server advertises alone, by mcap-ros2-support (not the package's code).

The protocol: the client offers the subprotocols the Foxglove app offers (the SDK's
``foxglove.sdk.v1``, the older ``foxglove.websocket.v1``); the server sends JSON ``serverInfo``
and ``advertise`` (each channel's id, topic, encoding, schemaName, schemaEncoding, schema); the
client sends JSON ``subscribe`` ({id, channelId} pairs); the server then sends binary message
data, ``[u8 0x01][u32 LE subscription id][u64 LE log time ns][payload]``, and, with the time
capability, ``[u8 0x02][u64 LE time ns]``.
"""

from __future__ import annotations

import json
import socket
import struct
import time
from dataclasses import dataclass
from typing import Any

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
MESSAGE_DATA, TIME = 0x01, 0x02
_DATA_HEADER = struct.Struct("<BIQ")
_TIME = struct.Struct("<BQ")


@dataclass(frozen=True)
class Message:
    """One message the server sent on a subscription."""

    topic: str
    log_time_ns: int
    payload: bytes


class ViewClient:
    """A connection to a Foxglove WebSocket server: what it advertised, and what it sends.

    ``max_queue``: frames the connection reads ahead of :meth:`receive` (then it stops reading
    the socket: a client that never calls :meth:`receive` never reads); ``receive_buffer``: the
    socket's receive buffer, bytes (small: the server's queue for a client that never reads
    fills at once).
    """

    def __init__(self, url: str, timeout: float = 30.0, max_queue: int = 16, receive_buffer: int | None = None) -> None:
        host, port = url.removeprefix("ws://").split(":")
        deadline = time.monotonic() + timeout
        while True:
            sock = socket.socket()
            if receive_buffer is not None:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer)
            try:
                sock.connect((host, int(port)))
                self.connection: ClientConnection = connect(url, sock=sock, subprotocols=list(SUBPROTOCOLS),
                                                            max_size=None, max_queue=max_queue, open_timeout=5,
                                                            legacy=True)
                break
            except OSError:  # not listening yet
                sock.close()
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        self.server_info: dict[str, Any] = {}
        self.channels: dict[str, dict[str, Any]] = {}  # topic -> its advertised channel
        self._topic_of: dict[int, str] = {}  # subscription id -> topic
        self.times: list[int] = []  # the server's time broadcasts, ns
        self.closed = False  # the server closed the connection

    @property
    def subprotocol(self) -> str | None:
        return self.connection.subprotocol

    def receive(self, timeout: float) -> Message | None:
        """The next message on a subscription (None if none comes within ``timeout`` s, or the
        server closed the connection: ``closed``); the server's info, advertisements and times
        met on the way are kept."""
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0 and not self.closed:
            try:
                frame = self.connection.recv(timeout=left)
            except TimeoutError:
                return None
            except ConnectionClosed:
                self.closed = True
                return None
            if isinstance(frame, str):
                self._control(json.loads(frame))
            elif frame[0] == MESSAGE_DATA:
                _, subscription, log_time = _DATA_HEADER.unpack_from(frame)
                return Message(self._topic_of[subscription], log_time, bytes(frame[_DATA_HEADER.size:]))
            elif frame[0] == TIME:
                self.times.append(_TIME.unpack_from(frame)[1])
        return None

    def _control(self, message: dict[str, Any]) -> None:
        if message["op"] == "serverInfo":
            self.server_info = message
        elif message["op"] == "advertise":
            self.channels.update({channel["topic"]: channel for channel in message["channels"]})

    def await_channels(self, topics: list[str], timeout: float) -> None:
        """Read until every topic of ``topics`` is advertised; TimeoutError naming those missing."""
        deadline = time.monotonic() + timeout
        while missing := [t for t in topics if t not in self.channels]:
            if time.monotonic() > deadline:
                raise TimeoutError(f"not advertised after {timeout:g} s: {missing} (advertised: {sorted(self.channels)})")
            try:
                frame = self.connection.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                self._control(json.loads(frame))

    def subscribe(self, topics: list[str]) -> None:
        """Subscribe to the advertised channels of ``topics``."""
        subscriptions = []
        for topic in topics:
            subscription = len(self._topic_of) + 1
            self._topic_of[subscription] = topic
            subscriptions.append({"id": subscription, "channelId": self.channels[topic]["id"]})
        self.connection.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def close(self) -> None:
        self.connection.close()

    def abort(self) -> None:
        """Drop the connection without the WebSocket's closing handshake (a client that dies)."""
        self.connection.socket.close()


def free_port() -> int:
    """A TCP port of localhost that no program listens on now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Decoder:
    """CDR messages of the advertised channels decoded by mcap-ros2-support's decoder factory, each
    from its channel's advertised ``ros2msg`` schema text alone."""

    def __init__(self, channels: dict[str, dict[str, Any]]) -> None:
        factory = DecoderFactory()
        self.decoders = {}
        for topic, channel in channels.items():
            assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg"), channel
            schema = Schema(id=channel["id"], name=channel["schemaName"], encoding="ros2msg",
                            data=channel["schema"].encode())
            self.decoders[topic] = factory.decoder_for("cdr", schema)

    def __call__(self, message: Message) -> Any:
        return self.decoders[message.topic](message.payload)
