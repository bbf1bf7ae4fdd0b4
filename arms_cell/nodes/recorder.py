"""The recorder node: every message of the cell's topics into one rosbag2 bag (MCAP storage).

Each topic is subscribed with ``raw=True`` (the CDR bytes rosbag2 stores; no
deserialization), with the durability its publishers offer (:func:`arms_cell.nodes.qos.qos_of`:
on the transient-local lockstep topics the history of a publisher matched late is not lost),
reliable, keep-last ``recorder.qos_depth`` (deep, so messages queue in DDS rather than being
dropped while the writer is finishing a chunk). A :class:`~arms_cell.nodes.base.LeanLoop`
takes every queued message of every topic at each wake-up, at most every BATCH_S, and serves
the stop service and the clock between wake-ups, so the recorder costs a take per message,
not an executor round, and wakes about 200 times a second rather than at every message.

Time axis (the bag's log time, nanoseconds): for messages whose first field is a
``std_msgs/Header`` or a ``builtin_interfaces/Time`` (the stamped topics, and ``/clock``), the
stamp read from the CDR bytes, i.e. the sim time of the state they describe, so lockstep
messages line up exactly (a zero stamp too: every stamp of the cell is a sim time, and the
answers to the state at t = 0 arrive when the recorder's clock may be later); for the others,
the node's clock at reception (sim time with ``use_sim_time``). The publish time is left equal
to the log time.

Readiness: once every subscription and the stop service exist, the node logs ``recorder ready``
and then creates the empty file ``<recorder.output>/.ready`` (left in the bag directory; readers
ignore it). A launcher can wait for that file, or for the subscriptions to match its publishers.

Stop: SIGINT or SIGTERM stop the spinning, the messages already queued are recorded (until the
topics are quiet for 0.2 s, at most 5 s), then the bag is closed (summary and metadata.yaml) and
the process exits with code 0. The ``/recorder/stop`` service (std_srvs/srv/Trigger) closes the
bag at once, answers, and ends the node likewise; messages still queued then are not recorded,
so call it once the publishers have stopped. Either way the node logs the count per topic.
A bad parameter logs the error (naming the parameter, its value and what is allowed) and exits
with code 2 (``ExitCode.BAD_CONFIGURATION``, as the cell's other nodes); so does an unusable bag directory.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

from arms_cell.bag import BagWriter, topic_counts
from arms_cell.bag.cdr import leading_stamp_ns, leads_with_time
from arms_cell.config.recorder import PARAMS_KEY
from arms_cell.errors import ArmsCellError, ConfigError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces.topics import TOPIC_TYPES
from arms_cell.nodes.base import LeanLoop, message_class
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.qos import LOCKSTEP_DEPTH, qos_of

NODE_NAME = "recorder"
STOP_SERVICE = "/recorder/stop"
READY_FILE = ".ready"
BATCH_S = 0.005  # messages gather this long between takes: fewer wake-ups, off the lockstep's path
DRAIN_QUIET_S = 0.2  # after a signal: the queues count as empty after this long without data
DRAIN_MAX_S = 5.0  # and the drain ends after this long in any case (ros2 launch escalates at 5 s)



class Recorder(Node):
    """Subscribes to the configured topics and writes every message into a bag."""

    def __init__(self, stop: threading.Event) -> None:
        super().__init__(NODE_NAME)
        self._stop = stop
        self._summary = ""
        params = declare_cell_parameters(self).recorder
        output, topics = params.output, list(dict.fromkeys(params.topics))
        if not output:
            raise ConfigError("recorder.output", output, "a non-empty directory path")
        if not topics:
            raise ConfigError("recorder.topics", topics, f"at least one of {list(TOPIC_TYPES)}")
        classes = {name: message_class(TOPIC_TYPES[name]) for name in topics}
        self.directory = Path(output).absolute()
        custom = {}
        if params.params_file:
            try:
                custom[PARAMS_KEY] = Path(params.params_file).read_text()
            except OSError as exc:
                raise ConfigError("recorder.params_file", params.params_file, f"a readable file ({exc})")
        self.loop = LeanLoop(self, batch=BATCH_S)
        self._writer = BagWriter(self.directory, compression=params.compression, chunk_size=params.chunk_size,
                                 flush_period_s=params.flush_period, custom_data=custom)
        (self.directory / READY_FILE).unlink(missing_ok=True)  # from an aborted start
        try:
            for name, cls in classes.items():
                self._writer.add_topic(name, TOPIC_TYPES[name], offered_qos(name))
                self._subscribe(name, cls, params.qos_depth)
            self.create_service(Trigger, STOP_SERVICE, self._on_stop)
        except BaseException:
            self._writer.close()
            raise
        self.get_logger().info(f"recorder ready: {len(topics)} topics into {self.directory}")
        (self.directory / READY_FILE).touch()

    def _subscribe(self, topic: str, cls: Any, depth: int) -> None:
        """Subscribe raw in the lean loop: each message taken is written at once."""
        write, now = self._writer.write, self.get_clock().now
        stamped = leads_with_time(cls)

        def write_one(data: bytes) -> None:
            write(topic, data, leading_stamp_ns(data) if stamped else now().nanoseconds)

        self.loop.subscribe(cls, topic, write_one, qos_of(topic, depth), raw=True)

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.message = self.close()
        response.success = True
        self._stop.set()
        return response

    def drain(self) -> None:
        """Record the messages still queued: until quiet for DRAIN_QUIET_S, at most DRAIN_MAX_S."""
        deadline = time.monotonic() + DRAIN_MAX_S
        while not self._writer.closed and time.monotonic() < deadline and self.loop.wait(DRAIN_QUIET_S):
            self.loop.take_all()

    def close(self) -> str:
        """Close the bag (once) and log what it holds; returns the summary line."""
        if not self._writer.closed:
            self._writer.close()
            counts = topic_counts(self.directory)
            per_topic = ", ".join(f"{name} {count}" for name, count in sorted(counts.items()))
            self._summary = (f"wrote {sum(counts.values())} messages into {self.directory}: "
                             f"{per_topic}")
            self.get_logger().info(f"recorder stopped: {self._summary}")
        return self._summary


def offered_qos(topic: str) -> dict[str, Any]:
    """The QoS stored as ``topic``'s offered profile: the one every publisher of the cell uses."""
    qos = qos_of(topic, LOCKSTEP_DEPTH)
    return {"history": qos.history, "depth": qos.depth, "reliability": qos.reliability, "durability": qos.durability}



def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT, SIGTERM or ``/recorder/stop``; 0 on a clean stop."""
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    recorder: Recorder | None = None
    try:
        recorder = Recorder(stop)
        try:
            recorder.loop.spin(lambda: None, stop.is_set)
            recorder.drain()
        finally:
            recorder.get_logger().info(recorder.loop.counters.line())
        recorder.close()
        return ExitCode.OK
    except (ArmsCellError, OSError) as error:  # a bad parameter, an unusable bag directory
        get_logger(NODE_NAME).fatal(str(error))
        return ExitCode.BAD_CONFIGURATION
    finally:
        if recorder is not None:
            recorder.close()
            recorder.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
