"""What every arms_cell node shares: message classes from type names and the Jazzy main()."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from arms_cell.cell.timing import Decisions
from arms_cell.config.cell import CellParams
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces.topics import SEGMENT, Topic
from arms_cell.model.arms import load_arm
from arms_cell.supervisor.segment_codec import TickDecoder, initial_tick


def message_class(msg_type: str) -> type:
    """``pkg/msg/Type`` -> the Python message class."""
    package, kind, name = msg_type.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def publisher(node: Node, topic: Topic, qos) -> rclpy.publisher.Publisher:
    """A publisher without rclpy's default QoS-event handlers: the cell's QoS is one profile,
    and every handler is one more entity the executor walks through at every wake-up."""
    return node.create_publisher(message_class(topic.msg_type), topic.name, qos,
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


@contextmanager
def ros_initialised(args: list[str] | None) -> Iterator[None]:
    """``rclpy.init`` for the body, ``rclpy.try_shutdown`` after it: the ``with
    rclpy.init(args=args):`` of demo_nodes_py on rclpy releases whose init is no context
    manager (Jazzy's 7.1)."""
    rclpy.init(args=args)
    try:
        yield
    finally:
        rclpy.try_shutdown()


def run_node(name: str, factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Build the node and spin it until Ctrl-C or shutdown (demo_nodes_py's ``main()``).

    A bad configuration exits 2 with the message on stderr; a node that raises
    ``SystemExit(code)`` exits with that code.
    """
    code = ExitCode.OK
    try:
        with ros_initialised(args):
            node = factory()
            try:
                rclpy.spin(node)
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


class DrainingNode(Node):
    """A node whose subscriptions, once one message wakes it, take every other message already
    waiting on any of them before acting: one executor round per burst instead of one per
    message (rclpy's executor costs far more per round than a take).

    Subclasses subscribe with :meth:`subscribe` (the handler only stores the message) and
    act in :meth:`process`, called once after each burst.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._drained: list[tuple[Any, Callable[[Any], None]]] = []

    def subscribe(self, msg_type: type, topic: str, store: Callable[[Any], None], qos) -> None:
        subscription = self.create_subscription(
            msg_type, topic, lambda msg: self._wake(store, msg), qos,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self._drained.append((subscription, store))

    def _wake(self, store: Callable[[Any], None], msg: Any) -> None:
        store(msg)
        taken = True
        while taken:
            taken = False
            for subscription, handler in self._drained:
                with subscription.handle:
                    message = subscription.handle.take_message(subscription.msg_type, subscription.raw)
                if message is not None:
                    handler(message[0])
                    taken = True
        self.process()

    def process(self) -> None:
        """Act on what has arrived."""
        raise NotImplementedError


def follow_supervisor(node: DrainingNode, params: CellParams, qos) -> Decisions:
    """The supervisor's decisions as they arrive on /supervisor/segment, starting from the
    initial hold of the knife at its configured posture (what the supervisor starts from)."""
    knife = load_arm(params.cutting_arm)
    rotation, position = knife.tool_pose(np.asarray(params.cutting_arm.initial_posture))
    decisions = Decisions(initial_tick(position, rotation))
    decode = TickDecoder()

    def store(msg: Float64MultiArray) -> None:
        try:
            decisions.add(decode(msg.data))
        except ArmsCellError as exc:
            node.get_logger().warning(f"ignored supervisor segment: {exc}", throttle_duration_sec=1.0)

    node.subscribe(Float64MultiArray, SEGMENT.name, store, qos)
    return decisions
