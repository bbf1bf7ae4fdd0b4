"""Sim time on the wire: step k of period dt is stamped t_k = k dt in exact nanoseconds."""

from __future__ import annotations

from typing import Any, Protocol

from arms_cell.interfaces.topics import GROUND_TRUTH, SEGMENT

NS_PER_S = 1_000_000_000


class Stamp(Protocol):
    """A ROS time (builtin_interfaces/Time or a decoded one): seconds and nanoseconds."""

    sec: int
    nanosec: int


def period_ns(dt: float) -> int:
    """The control period dt (s) in whole nanoseconds."""
    return int(round(dt * NS_PER_S))


def ns_of_step(step: int, dt: float) -> int:
    """t_k = k dt in nanoseconds (exact: k times the period in nanoseconds)."""
    return step * period_ns(dt)


def step_of_ns(ns: int, dt: float) -> int:
    """The step k of the time ``ns`` (nanoseconds): the inverse of :func:`ns_of_step`."""
    return ns // period_ns(dt)


def step_of_stamp(stamp: Stamp, dt: float) -> int:
    """The step k a stamp carries."""
    return step_of_ns(stamp.sec * NS_PER_S + stamp.nanosec, dt)


#: The per-period topics (std_msgs/Float64MultiArray) that carry their state's step as their
#: first value rather than in a header's stamp.
STEP_CARRYING_TOPICS = frozenset({GROUND_TRUTH.name, SEGMENT.name})


def step_of_message(topic: str, msg: Any, dt: float) -> int:
    """The step of the state a per-period message of ``topic`` belongs to: the step it carries,
    or its header's stamp."""
    return int(msg.data[0]) if topic in STEP_CARRYING_TOPICS else step_of_stamp(msg.header.stamp, dt)
