"""What every arms_cell node shares: message classes from type names and the Jazzy main()."""

from __future__ import annotations

import importlib
import math
import os
import re
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from arms_cell_interfaces.msg import SupervisorDecision
from rclpy.callback_groups import CallbackGroup
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription

from arms_cell.cell.timing import Decisions
from arms_cell.config.cell import CellParams
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces.topics import CLOCK, SEGMENT, Topic
from arms_cell.model.arms import load_arm
from arms_cell.nodes.callbacks import run_ready_callbacks
from arms_cell.nodes.lifeline import STOP_SIGNALS, accept_stop_signals, watch_launcher
from arms_cell.nodes.qos import qos_of
from arms_cell.supervisor.segment_codec import TickDecoder, initial_tick, values_of_message


def message_class(msg_type: str) -> type:
    """``pkg/msg/Type`` -> the Python message class."""
    package, kind, name = msg_type.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


@contextmanager
def ros_initialised(args: list[str] | None) -> Iterator[None]:
    """``rclpy.init`` for the body, ``rclpy.try_shutdown`` after it: the ``with
    rclpy.init(args=args):`` of demo_nodes_py on rclpy releases whose init is no context
    manager (Jazzy's 7.1). rclpy's own signal handlers are not installed: the node's are
    (:func:`run_node`)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield
    finally:
        rclpy.try_shutdown()


def run_node(name: str, factory: Callable[[], DrainingNode], args: list[str] | None = None) -> None:
    """Build the node and spin its lean loop until Ctrl-C or shutdown (demo_nodes_py's ``main()``).

    A bad configuration exits 2 with the message on stderr; a node that raises
    ``SystemExit(code)`` exits with that code. A stop signal (SIGINT, SIGTERM, SIGHUP) goes to
    the node's :meth:`DrainingNode.on_stop_signal` (before the node exists: Ctrl-C's
    KeyboardInterrupt).
    """
    code = ExitCode.OK
    built: list[DrainingNode] = []

    def on_stop_signal(signum: int, frame: Any) -> None:
        if not built:
            raise KeyboardInterrupt
        built[0].on_stop_signal(signal.Signals(signum).name)

    accept_stop_signals()
    for signum in STOP_SIGNALS:
        signal.signal(signum, on_stop_signal)
    try:
        with ros_initialised(args):
            node = factory()
            built.append(node)
            watch_launcher(node.on_launcher_gone)
            try:
                node.spin()
            except RuntimeError:
                if rclpy.ok():  # a real failure, not a publish racing the shutdown (rcl's context error)
                    raise
            finally:
                close = getattr(node, "close", None)
                if close is not None:
                    close()
                node.destroy_node()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as exc:
        code = int(exc.code or 0)
    except ArmsCellError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        code = ExitCode.BAD_CONFIGURATION
    sys.exit(code)


def process_age() -> float:
    """Seconds since this process started (Linux's /proc; NaN elsewhere), to 10 ms."""
    try:
        stat = Path("/proc/self/stat").read_text()
        uptime = float(Path("/proc/uptime").read_text().split()[0])
    except OSError:
        return math.nan
    start_ticks = int(stat.rsplit(")", 1)[1].split()[19])  # field 22, starttime, in clock ticks since boot
    return uptime - start_ticks / os.sysconf("SC_CLK_TCK")


#: Wall-clock seconds between two rounds of the executor (services, parameters, timers) in
#: the lean loop; also its longest wait for a lockstep message.
SERVE_PERIOD = 0.05


class LeanGroup(CallbackGroup):
    """The callback group of the lean loop's subscriptions: the executor never waits on them
    or runs them (the loop takes their messages itself)."""

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        pass


#: What the lean loop's wall time goes to (the keys of LoopCounters.seconds).
ACTIVITIES = ("wait", "take", "compute", "publish", "serve")


@dataclass
class LoopCounters:
    """Wall time the lean loop spent per activity, counted from the first message taken (a
    wait counts only when a message ended it: idle waits are not the lockstep's), the CPU time
    the loop's thread spent taking, computing and publishing (wall above it: the thread was
    preempted or blocked), and the CPU time of the whole process since the first message (its DDS
    threads too)."""

    wakes: int = 0
    messages: int = 0
    seconds: dict[str, float] = field(default_factory=lambda: dict.fromkeys(ACTIVITIES, 0.0))
    take_cpu: float = 0.0  # s of the thread's CPU taking messages (and storing them)
    compute_cpu: float = 0.0  # s of the thread's CPU in process(), its publishing excluded
    publish_cpu: float = 0.0  # s of the thread's CPU publishing
    cpu_start: float = field(default_factory=time.process_time)  # CPU of the whole process, DDS threads too

    def add(self, messages: int, wait: float, take: float, compute: float) -> None:
        """One wake-up: messages taken, and the seconds of each activity but publishing."""
        self.wakes += 1
        self.messages += messages
        for activity, spent in (("wait", wait), ("take", take), ("compute", compute)):
            self.seconds[activity] += spent

    def line(self) -> str:
        """The log line benchmarks/bench_graph.py reads."""
        return (f"{COUNTERS_TAG} wakes={self.wakes} messages={self.messages} "
                + " ".join(f"{activity}={spent:.6f}" for activity, spent in self.seconds.items())
                + f" take_cpu={self.take_cpu:.6f} compute_cpu={self.compute_cpu:.6f} publish_cpu={self.publish_cpu:.6f}"
                + f" cpu={time.process_time() - self.cpu_start:.6f}")


COUNTERS_TAG = "lean loop seconds:"


def logged_counters(log: Path) -> dict[str, float] | None:
    """The counters a node's lean loop logged at exit (:meth:`LoopCounters.line`) in its log
    file, by key (wakes, messages, the activities' seconds, CPU seconds); None if none."""
    lines = [line for line in log.read_text(errors="replace").splitlines() if COUNTERS_TAG in line]
    if not lines:
        return None
    return {key: float(value) for key, value in re.findall(r"(\w+)=([\d.]+)", lines[-1].split(COUNTERS_TAG)[1])}


class LeanLoop:
    """A node's hot path: a wait set of only the input subscription the node lacks next (or of
    all its inputs); each wake-up takes every message waiting on any input (handlers store
    them), then calls ``process`` once. The executor serves the node's other entities
    (services, parameters, timers) every SERVE_PERIOD, not at every wake-up: rclpy's executor
    rebuilds its wait set of every entity per round, which costs far more than a take (the
    pattern of rclpy's wait_for_message).
    """

    def __init__(self, node: Node, batch: float = 0.0) -> None:
        """``batch``: seconds to let messages gather after each wake-up (for a node off the
        lockstep's critical path: fewer, larger bursts)."""
        self.node, self.batch = node, batch
        self.group = LeanGroup()
        # The node's time source (use_sim_time) is an input too, the first: the node's clock is
        # then current for the messages taken with a /clock message (the recorder stamps some).
        self.inputs: list[tuple[Subscription, Callable[[Any], None]]] = [
            (subscription, subscription.callback) for subscription in node.subscriptions
            if subscription.topic_name == CLOCK.name]
        self.counters = LoopCounters()
        self._wait_set: Any = None
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)

    def subscribe(self, msg_type: type, topic: str, store: Callable[[Any], None], qos: QoSProfile,
                  raw: bool = False) -> Subscription:
        """An input: ``store`` gets each message (the CDR bytes if ``raw``)."""
        subscription = self.node.create_subscription(
            msg_type, topic, store, qos, callback_group=self.group, raw=raw,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.inputs.append((subscription, store))
        return subscription

    def publisher(self, topic: Topic, qos: QoSProfile) -> Publisher:
        """A publisher whose publish time is counted, without rclpy's default QoS-event handlers
        (every handler is one more entity the executor walks through)."""
        pub = self.node.create_publisher(message_class(topic.msg_type), topic.name, qos,
                                         event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        publish, counters = pub.publish, self.counters

        def timed(msg: Any) -> None:
            start, cpu = time.perf_counter(), time.thread_time()
            publish(msg)
            counters.seconds["publish"] += time.perf_counter() - start
            counters.publish_cpu += time.thread_time() - cpu

        pub.publish = timed
        return pub

    def take_all(self) -> int:
        """Take every message waiting on any input, each queue until it is empty; the count."""
        count = 0
        for subscription, store in self.inputs:
            handle, msg_type, raw = subscription.handle, subscription.msg_type, subscription.raw
            with handle:
                while (message := handle.take_message(msg_type, raw)) is not None:
                    store(message[0])
                    count += 1
        return count

    def wait(self, timeout: float, awaited: list[Subscription] | None = None) -> bool:
        """Wait up to ``timeout`` s for a message on one of the ``awaited`` subscriptions (any
        input if None or empty); whether one came."""
        if self._wait_set is None:  # sized once every input exists
            self._wait_set = _rclpy.WaitSet(len(self.inputs), 0, 0, 0, 0, 0, self.node.context.handle)
        wait_set = self._wait_set
        wait_set.clear_entities()
        for subscription in awaited or [subscription for subscription, _ in self.inputs]:
            wait_set.add_subscription(subscription.handle)
        wait_set.wait(int(timeout * 1e9))
        return bool(wait_set.get_ready_entities("subscription"))

    def serve(self) -> None:
        """Run every callback of the node's other entities that is ready now."""
        run_ready_callbacks(self.executor)

    def spin(self, process: Callable[[], None], stop: Callable[[], bool] = lambda: False,
             awaited: Callable[[], list[Subscription] | None] = lambda: None) -> None:
        """Wait, take, process; serve between periods; until shutdown or ``stop()``.

        ``awaited()`` names the inputs the node needs next (None: any): the loop wakes only for
        a message on one of them, and then takes every input's messages. A node whose next
        step lacks one input of several is not woken by the others (each wake-up is a context
        switch and cold caches on a machine shared by the graph's processes); the messages
        waiting are also taken after a wait that timed out, so a node cannot stall for want of
        a message it did not name.
        """
        counters, clock = self.counters, time.perf_counter
        next_serve, counting = clock(), False
        while self.node.context.ok() and not stop():
            start = clock()
            woken = self.wait(max(0.0, min(SERVE_PERIOD, next_serve - start)), awaited())
            took, take_cpu = clock(), time.thread_time()
            taken = self.take_all()
            if taken:
                stored = clock()
                counters.take_cpu += time.thread_time() - take_cpu
                if not counting:  # the counts start at the first burst (not the wait for it)
                    counting, start = True, took
                    counters.__init__()
                published, published_cpu, cpu = counters.seconds["publish"], counters.publish_cpu, time.thread_time()
                process()
                computed = clock() - stored - (counters.seconds["publish"] - published)
                counters.compute_cpu += time.thread_time() - cpu - (counters.publish_cpu - published_cpu)
                counters.add(taken, took - start if woken else 0.0, stored - took, computed)
                if self.batch:
                    time.sleep(self.batch)
            served = clock()
            if served >= next_serve:
                self.serve()
                now = clock()
                next_serve = now + SERVE_PERIOD
                if counting:
                    counters.seconds["serve"] += now - served


class DrainingNode(Node):
    """A node of the lockstep: its inputs are taken by a :class:`LeanLoop`, every message
    waiting at a wake-up before it acts.

    Subclasses subscribe with :meth:`subscribe` (the handler only stores the message), publish
    through :meth:`publisher` and act in :meth:`process`, called once after each burst; they
    set ``self.params`` (the cell's parameters) in their constructor.

    Nothing is taken before the graph is up (:meth:`graph_missing`, for ``lockstep.start_grace``
    s on end): every node of ``lockstep.wait_for_nodes`` is seen and each of this node's
    publishers has matched every subscriber the graph knows of its topic. Discovery is not
    instantaneous, and a volatile message published before its reader matched (a supervisor
    state, a guide-line marker at t = 0) is lost to the bag for good; the lockstep topics keep
    their history, so what waits meanwhile is taken then.
    """

    params: CellParams

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.loop = LeanLoop(self)

    def subscribe(self, msg_type: type, topic: str, store: Callable[[Any], None]) -> Subscription:
        return self.loop.subscribe(msg_type, topic, store, qos_of(topic))

    def publisher(self, topic: Topic) -> Publisher:
        return self.loop.publisher(topic, qos_of(topic.name))

    def spin(self) -> None:
        """Once the graph is up (:meth:`await_graph`), :meth:`start`, then the lean loop until
        shutdown; its counters go to the log at the end."""
        try:
            if self.await_graph():
                self.start()
                self.loop.spin(self.process, awaited=self.awaited)
        finally:
            self.get_logger().info(self.loop.counters.line())

    def await_graph(self) -> bool:
        """Serve the node's services and timers until the graph is up (:meth:`graph_missing`
        says nothing) for ``lockstep.start_grace`` s on end (then log how long the start-up
        took, and how long the wait); False if the context was shut down meanwhile. Beyond
        ``lockstep.start_timeout`` the node logs what is missing and exits 3."""
        lockstep = self.params.lockstep
        ready_since, set_up, waiting_since = None, process_age(), time.monotonic()
        while self.context.ok():
            missing = self.graph_missing()
            if missing:
                ready_since = None
            elif ready_since is None:
                ready_since = time.monotonic()
            now = time.monotonic()
            if ready_since is not None and now - ready_since >= lockstep.start_grace:
                self.get_logger().info(f"graph up: {set_up:.2f} s from the process's start to the node's set-up, "
                                       f"then {now - waiting_since:.2f} s waiting for the graph "
                                       f"(discovery, {lockstep.start_grace:g} s of lockstep.start_grace)")
                return True
            if missing and now - waiting_since > lockstep.start_timeout:
                self.get_logger().error(f"the graph is not up after {lockstep.start_timeout:g} s "
                                        f"(lockstep.start_timeout): {missing}")
                raise SystemExit(ExitCode.NODE_FAILED)
            self.loop.serve()
            time.sleep(SERVE_PERIOD)
        return False

    def graph_missing(self) -> str:
        """What the graph still lacks before this node may take its first input ("" when it is
        up): a node it waits for not yet seen, or a subscriber known of one of its topics not yet
        matched. ArmsCellError if two nodes of the graph bear this node's name (another cell on
        the same ROS domain: the two must not mix their messages)."""
        names = self.get_node_names()
        if names.count(self.get_name()) > 1:
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            raise ArmsCellError(f"another node named '{self.get_name()}' is on ROS domain {domain}: another cell "
                                f"runs there; give each cell its own --domain")
        unseen = sorted(set(self.params.lockstep.wait_for_nodes) - {self.get_name()} - set(names))
        if unseen:
            return f"nodes not seen: {', '.join(unseen)}"
        known = self.get_subscriptions_info_by_topic
        unmatched = [publisher.topic_name for publisher in self.publishers
                     if publisher.get_subscription_count() < len(known(publisher.topic_name))]
        return f"subscribers not matched on {', '.join(unmatched)}" if unmatched else ""

    def start(self) -> None:
        """What the node does once the graph is up, before its first input is taken."""

    def deliver(self, timeout: float) -> None:
        """Wait (at most ``timeout`` s in all) until every matched reader has acknowledged what
        this node published: before it exits, so its last messages are not lost with it. A
        reader that died never acknowledges; the others' acknowledgements come in meanwhile."""
        deadline = time.monotonic() + timeout
        for publisher in self.publishers:
            left = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))

    def on_launcher_gone(self) -> None:
        """The launcher that started this node has ended (called from the lifeline's thread):
        end as on Ctrl-C."""
        self.get_logger().warning("the launcher is gone; stopping as on Ctrl-C")
        os.kill(os.getpid(), signal.SIGINT)

    def on_stop_signal(self, name: str) -> None:
        """A stop signal (``name``: SIGINT, SIGTERM, SIGHUP) reached the node, in its main
        thread: end at once, as on Ctrl-C."""
        raise KeyboardInterrupt

    def process(self) -> None:
        """Act on what has arrived."""
        raise NotImplementedError

    def awaited(self) -> list[Subscription] | None:
        """The input the node's next answer still lacks, the one expected to come last (None:
        any input wakes it). One is enough: the node cannot answer before that one is in, and
        waking for an earlier one would only mean waking again."""
        return None


def follow_supervisor(node: DrainingNode, params: CellParams) -> tuple[Decisions, Subscription]:
    """The supervisor's decisions as they arrive on /supervisor/segment, starting from the
    initial hold of the knife at its configured posture (what the supervisor starts from), and
    the subscription they arrive on."""
    knife = load_arm(params.cutting_arm)
    rotation, position = knife.tool_pose(np.asarray(params.cutting_arm.initial_posture))
    decisions = Decisions(initial_tick(position, rotation))
    decode = TickDecoder()

    def store(msg: SupervisorDecision) -> None:
        try:
            decisions.add(decode(values_of_message(msg, params.dt)))
        except ArmsCellError as exc:
            node.get_logger().warning(f"ignored supervisor segment: {exc}", throttle_duration_sec=1.0)

    return decisions, node.subscribe(SupervisorDecision, SEGMENT.name, store)
