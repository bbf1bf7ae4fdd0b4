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
Then, once it hears every node of ``lockstep.wait_for_nodes`` and the sim (they are in its view
of the graph: it has discovered their processes), it publishes their names once on
``/recorder/hears`` (latched); the sim starts time only after that.

Flow: after each burst, every RECORDED_WORD_EVERY periods and at the state the sim holds, the
node says on ``/recorder/recorded`` (latched) the step through which the bag holds every state
topic; the sim keeps within ``qos.RECORDER_SLACK`` periods of that word, and after a safe stop
waits for it to reach the held state before it exits.

Stop: SIGINT, SIGTERM or SIGHUP stop the spinning; the recorder then records until the bag
holds the sim's final period: the sim has said on /sim/status that it holds its state (the
run's end, a pause, a safe stop: ``topics.HOLDING``; while it brakes and holds the arms it says
``topics.STOPPING_ARMS``, and the recorder waits for the hold's end) and every per-period topic
(``topics.PER_PERIOD_TOPICS``; after a safe stop the sim's own, ``topics.STATE_TOPICS``) still
published has a message of that state, and the vision's guide line answers the last frame. It
waits at most DRAIN_MAX_S for that, and then logs each topic missing with its last stamp; a sim that died without a word leaves the quiet
rule (no message for DRAIN_QUIET_S). Then the bag is closed (summary and metadata.yaml) and
the process exits with code 0. The ``/recorder/stop`` service (std_srvs/srv/Trigger) closes the
bag at once, answers, and ends the node likewise; messages still queued then are not recorded,
so call it once the publishers have stopped. Either way the node logs the count per topic.
A bad parameter logs the error (naming the parameter, its value and what is allowed) and exits
with code 2 (``ExitCode.BAD_CONFIGURATION``, as the cell's other nodes); so does an unusable bag directory.
A bag that can no longer grow mid-run (a full disk, a file-size limit) is left as written (to
``bag repair``), said in the log, and the node exits with code 3 (``ExitCode.NODE_FAILED``).
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from std_msgs.msg import Int64, String
from std_srvs.srv import Trigger

from arms_cell.bag import BagWriter, topic_counts
from arms_cell.bag.cdr import leading_stamp_ns, leads_with_time
from arms_cell.config.recorder import PARAMS_KEY
from arms_cell.errors import ArmsCellError, ConfigError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics as cell_topics
from arms_cell.interfaces.delivery import LOCKSTEP_DEPTH
from arms_cell.interfaces.stamps import NS_PER_S, ns_of_stamp, step_of_ns
from arms_cell.interfaces.topics import TOPIC_TYPES
from arms_cell.nodes.base import LeanLoop, message_class
from arms_cell.nodes.lifeline import STOP_SIGNALS, accept_stop_signals, watch_launcher
from arms_cell.nodes.parameters import declare_cell_parameters
from arms_cell.nodes.qos import qos_of

NODE_NAME = "recorder"
STOP_SERVICE = "/recorder/stop"
READY_FILE = ".ready"
BATCH_S = 0.005  # messages gather this long between takes: fewer wake-ups, off the lockstep's path
DRAIN_QUIET_S = 0.2  # after a signal, with no word of the sim's end: empty after this long without data
HEARING_PERIOD = 0.05  # s between two looks for the nodes of the run before saying all are heard
#: Periods between two words on /recorder/recorded (fewer than qos.RECORDER_SLACK: the sim
#: never waits for a recorder that keeps up)
RECORDED_WORD_EVERY = 100
DRAIN_MAX_S = 3.0  # the drain ends after this long in any case (ros2 launch escalates at 5 s)
DRAIN_HOLD_MAX_S = 20.0  # ... but while the sim brakes and holds the arms, this long (a bounded hold)



class Recorder(Node):
    """Subscribes to the configured topics and writes every message into a bag."""

    def __init__(self, stop: threading.Event) -> None:
        super().__init__(NODE_NAME)
        self._stop = stop
        self._summary = ""
        cell = declare_cell_parameters(self)
        params, self.dt = cell.recorder, cell.dt
        self.last: dict[str, bytes] = {}  # each topic's last message
        output, topics = params.output, list(dict.fromkeys(params.topics))
        self.recorded = frozenset(topics)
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
            self._hears = self.create_publisher(String, cell_topics.RECORDER_HEARS, qos_of(cell_topics.RECORDER_HEARS))
            self._recorded = self.create_publisher(Int64, cell_topics.RECORDER_RECORDED,
                                                   qos_of(cell_topics.RECORDER_RECORDED))
            self._said_through: int | None = None
            self._word_of: tuple[bytes | None, tuple[int, str] | None] = (None, None)  # the last status, decoded
            self._awaited = (set(cell.lockstep.wait_for_nodes) | {"sim"}) - {NODE_NAME}
            self._listening = self.create_timer(HEARING_PERIOD, self._say_when_every_node_is_heard,
                                                clock=Clock(clock_type=ClockType.STEADY_TIME))  # not sim time: it
            # does not run before the sim starts
        except BaseException:
            self._writer.close()
            raise
        self.get_logger().info(f"recorder ready: {len(topics)} topics into {self.directory}")
        (self.directory / READY_FILE).touch()

    def _subscribe(self, topic: str, cls: Any, depth: int) -> None:
        """Subscribe raw in the lean loop: each message taken is written at once."""
        write, now, last = self._writer.write, self.get_clock().now, self.last
        stamped = leads_with_time(cls)

        def write_one(data: bytes) -> None:
            write(topic, data, leading_stamp_ns(data) if stamped else now().nanoseconds)
            last[topic] = data

        self.loop.subscribe(cls, topic, write_one, qos_of(topic, depth), raw=True)

    def _say_when_every_node_is_heard(self) -> None:
        """Once every node of the run is in this node's view of the graph: say so (latched), once;
        until then, every few seconds, which nodes it does not hear yet."""
        unheard = sorted(self._awaited - set(self.get_node_names()))
        if not unheard:
            self._hears.publish(String(data=", ".join(sorted(self._awaited))))
            self.get_logger().info(f"hears every node: {', '.join(sorted(self._awaited))}")
            self._listening.cancel()
        else:
            self.get_logger().info(f"does not hear yet: {', '.join(unheard)}", throttle_duration_sec=5.0)

    def say_recorded(self) -> None:
        """After each burst: the step through which the bag holds every state topic (the sim's,
        ``topics.STATE_TOPICS``) on /recorder/recorded, once it has moved RECORDED_WORD_EVERY
        periods on (or back: a reset), and at once when it reaches the state the sim says it
        holds (the sim waits for that before it exits after a safe stop)."""
        stamps = [self.stamp_of(topic.name, data) for topic in cell_topics.STATE_TOPICS
                  if (data := self.last.get(topic.name)) is not None]
        if not stamps:
            return
        through = step_of_ns(min(stamps), self.dt)
        said = self._said_through
        word = self.sim_word()
        held = step_of_ns(word[0], self.dt) if word is not None and word[1] in cell_topics.HOLDING else None
        if (said is None or through >= said + RECORDED_WORD_EVERY or through < said
                or (held is not None and said < held <= through)):
            self._recorded.publish(Int64(data=through))
            self._said_through = through

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.message = self.close()
        response.success = True
        self._stop.set()
        return response

    def drain(self) -> None:
        """Record what is still coming until the bag holds the sim's final period (at most
        DRAIN_MAX_S, or DRAIN_HOLD_MAX_S while the sim says it is stopping the arms; the topics
        still missing then are logged), or, without word of the sim's end, until quiet for
        DRAIN_QUIET_S."""
        start, final = time.monotonic(), None
        while not self._writer.closed:
            word = self.sim_word()
            final = word if word is not None and word[1] in cell_topics.HOLDING else None
            if final is not None and not self.missing_at(*final):
                self.get_logger().info(f"the bag holds the sim's final period (t = {final[0] / NS_PER_S:.3f} s)")
                return
            stopping = word is not None and word[1] == cell_topics.STOPPING_ARMS
            if time.monotonic() - start >= (DRAIN_HOLD_MAX_S if stopping else DRAIN_MAX_S):
                break
            if self.loop.wait(DRAIN_QUIET_S if final is None and not stopping else BATCH_S):
                self.loop.take_all()
                self.say_recorded()
            elif final is None and not stopping:
                self.get_logger().warning("the sim did not say which state it holds; the bag ends with the "
                                          "last message received")
                return
        if final is not None:
            missing = ", ".join(f"{topic} (last stamp {'none' if ns is None else f'{ns / NS_PER_S:.3f} s'})"
                                for topic, ns in self.missing_at(*final).items())
            self.get_logger().warning(f"the bag lacks the sim's final period (t = {final[0] / NS_PER_S:.3f} s) "
                                      f"after {time.monotonic() - start:.1f} s: missing {missing}")

    def sim_word(self) -> tuple[int, str] | None:
        """The sim's last /sim/status: its stamp (ns) and its message ('running', one of
        ``topics.HOLDING``, or ``topics.STOPPING_ARMS``)."""
        data = self.last.get(cell_topics.SIM_STATUS.name)
        if not data:
            return None
        if data is not self._word_of[0]:  # decoded once per status, not at every burst
            status = deserialize_message(data, DiagnosticArray)
            word = (ns_of_stamp(status.header.stamp), status.status[0].message) if status.status else None
            self._word_of = (data, word)
        return self._word_of[1]

    def missing_at(self, final_ns: int, word: str) -> dict[str, int | None]:
        """The per-period topics recorded and still published whose last message is older than
        the state stamped ``final_ns``, and the frame answers older than their last frame, each
        with its last stamp (ns; None: no message yet). A topic whose publishers have all gone
        sends nothing more (a reliable writer's undelivered messages end with it). After a safe
        stop (``word`` 'arms held') only the sim's own: the hold needs no answer, and a node
        waiting for a dead one gives none."""
        missing: dict[str, int | None] = {}
        held = word == cell_topics.ARMS_HELD
        expected = [(t.name, final_ns) for t in (cell_topics.STATE_TOPICS if held else cell_topics.PER_PERIOD_TOPICS)]
        if not held:  # and the answer to the last frame (``topics.FRAME_ANSWERS``)
            expected += [(answer.name, self.stamp_of(asked.name, self.last[asked.name]))
                         for answer, asked in cell_topics.FRAME_ANSWERS if asked.name in self.last]
        for topic, due in expected:
            if topic not in self.recorded or not self.count_publishers(topic):
                continue
            data = self.last.get(topic)
            stamp = None if data is None else self.stamp_of(topic, data)
            if stamp is None or stamp < due:
                missing[topic] = stamp
        return missing

    def stamp_of(self, topic: str, data: bytes) -> int:
        """The state a per-period message belongs to (ns): its header's stamp."""
        return leading_stamp_ns(data)

    def close(self) -> str:
        """Close the bag (once) and log what it holds; returns the summary line. A bag that can
        no longer be written (a full disk) is left as it is, its damage said."""
        if not self._writer.closed:
            try:
                self._writer.close()
            except OSError as error:
                self._summary = unwritable(self.directory, error)
                self.get_logger().error(self._summary)
                return self._summary
            counts = topic_counts(self.directory)
            per_topic = ", ".join(f"{name} {count}" for name, count in sorted(counts.items()))
            self._summary = (f"wrote {sum(counts.values())} messages into {self.directory}: "
                             f"{per_topic}")
            self.get_logger().info(f"recorder stopped: {self._summary}")
        return self._summary


def unwritable(directory: Path, error: OSError) -> str:
    """What a bag that can no longer be written holds, and how to recover it."""
    return (f"the bag cannot be written any more ({error}); {directory} holds what was written before, "
            f"and `bag repair {directory} --out NEW_DIR` makes a complete, indexed copy of it")


def offered_qos(topic: str) -> dict[str, Any]:
    """The QoS stored as ``topic``'s offered profile: the one every publisher of the cell uses."""
    qos = qos_of(topic, LOCKSTEP_DEPTH)
    return {"history": qos.history, "depth": qos.depth, "reliability": qos.reliability, "durability": qos.durability}



def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT, SIGTERM or ``/recorder/stop``; 0 on a clean stop."""
    stop = threading.Event()
    accept_stop_signals()
    for signum in STOP_SIGNALS:
        signal.signal(signum, lambda *_: stop.set())
    watch_launcher(stop.set)  # a launcher's death stops the recording as a signal does
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        recorder = Recorder(stop)
    except (ArmsCellError, OSError) as error:  # a bad parameter, an unusable bag directory
        get_logger(NODE_NAME).fatal(str(error))
        rclpy.try_shutdown()
        return ExitCode.BAD_CONFIGURATION
    try:
        try:
            recorder.loop.spin(recorder.say_recorded, stop.is_set)
            recorder.drain()
        finally:
            recorder.get_logger().info(recorder.loop.counters.line())
        recorder.close()
        return ExitCode.OK
    except OSError as error:  # the bag cannot grow: a full disk, a file-size limit
        recorder.get_logger().fatal(unwritable(recorder.directory, error))
        return ExitCode.NODE_FAILED
    finally:
        recorder.close()
        recorder.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
