"""Sim time on the wire: step k of period dt is stamped t_k = k dt in exact nanoseconds."""

from __future__ import annotations

from typing import Protocol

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


def ns_of_stamp(stamp: Stamp) -> int:
    """A stamp in nanoseconds."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def step_of_stamp(stamp: Stamp, dt: float) -> int:
    """The step k a stamp carries."""
    return step_of_ns(ns_of_stamp(stamp), dt)

