"""Round trip of one JointState between two Python processes, by the way each side waits:
a bare wait set of the one subscription (as arms_cell.nodes.base.LeanLoop), rclpy's
SingleThreadedExecutor.spin_once, and rclpy.experimental.EventsExecutor.spin_once; then
whether EventsExecutor.spin() runs a timer and a subscription callback at all.

    python benchmarks/bench_round_trip.py [--rounds 2000] [--domain 89]

Run in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable

import rclpy
from rclpy.clock import ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from arms_cell.nodes.base import LeanLoop
from arms_cell.nodes.qos import LOCKSTEP_QOS

MODES = ("wait set", "SingleThreadedExecutor.spin_once", "EventsExecutor.spin_once")


def waiter(node: Node, mode: str, topic: str, on_message: Callable[[JointState], None]) -> Callable[[], None]:
    """Subscribe ``on_message`` to ``topic``; returns the call that waits for and handles one message."""
    if mode == MODES[0]:
        loop = LeanLoop(node)
        loop.subscribe(JointState, topic, on_message, LOCKSTEP_QOS)
        return lambda: loop.wait(1.0) and loop.take_all()
    node.create_subscription(JointState, topic, on_message, LOCKSTEP_QOS)
    executor = SingleThreadedExecutor() if mode == MODES[1] else EventsExecutor()
    executor.add_node(node)
    return lambda: executor.spin_once(timeout_sec=1.0)


def echo(mode: str) -> None:
    """The other process: answers every ping with a pong of the same message."""
    rclpy.init()
    node = Node("round_trip_echo")
    pong = node.create_publisher(JointState, "/round_trip/pong", LOCKSTEP_QOS)
    step = waiter(node, mode, "/round_trip/ping", pong.publish)
    try:
        while rclpy.ok():
            step()
    except ExternalShutdownException:  # the terminate() of measure()
        pass


def measure(mode: str, rounds: int, domain: int) -> list[float]:
    """Round-trip times (s) of ``rounds`` pings after discovery and a warm-up."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    child = subprocess.Popen([sys.executable, __file__, "--echo", mode], env=env)
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    rclpy.init()
    try:
        node = Node("round_trip_ping")
        got: list[JointState] = []
        ping = node.create_publisher(JointState, "/round_trip/ping", LOCKSTEP_QOS)
        step = waiter(node, mode, "/round_trip/pong", got.append)
        while ping.get_subscription_count() == 0 or node.count_publishers("/round_trip/pong") == 0:
            time.sleep(0.05)
        time.sleep(0.5)
        times = []
        msg = JointState(name=[f"j{i}" for i in range(7)], position=[0.1] * 7, velocity=[0.2] * 7, effort=[0.3] * 7)
        for i in range(rounds + 100):
            got.clear()
            start = time.perf_counter()
            ping.publish(msg)
            while not got:
                step()
            if i >= 100:
                times.append(time.perf_counter() - start)
        return times
    finally:
        child.terminate()
        child.wait()
        rclpy.try_shutdown()


def events_spin_check(clock_type: ClockType | None) -> dict[str, int] | None:
    """Counts after 2 s of EventsExecutor.spin() in a fresh process: a 100 Hz timer publishing
    to the node's own subscription, and a Python thread ticking at 100 Hz (None: no report)."""
    code = ("import json, sys, threading, time, os, rclpy\n"
            "from rclpy.clock import ClockType\n"
            "from rclpy.experimental import EventsExecutor\n"
            "from std_msgs.msg import Int32\n"
            "rclpy.init(); node = rclpy.create_node('events_spin_check')\n"
            "counts = {'timer': 0, 'subscription': 0, 'python thread': 0}\n"
            "pub = node.create_publisher(Int32, '/events_spin_check', 10)\n"
            "def got(msg):\n    counts['subscription'] += 1\n"
            "node.create_subscription(Int32, '/events_spin_check', got, 10)\n"
            "def tick():\n    counts['timer'] += 1; pub.publish(Int32(data=counts['timer']))\n"
            f"clock = {'None' if clock_type is None else 'Clock(clock_type=ClockType.STEADY_TIME)'}\n"
            "node.create_timer(0.01, tick, clock=clock) if clock else node.create_timer(0.01, tick)\n"
            "def beat():\n    while True:\n        counts['python thread'] += 1; time.sleep(0.01)\n"
            "def report():\n    time.sleep(2.0); print(json.dumps(counts), flush=True); os._exit(0)\n"
            "threading.Thread(target=beat, daemon=True).start(); threading.Thread(target=report, daemon=True).start()\n"
            "ex = EventsExecutor(); ex.add_node(node); ex.spin()\n")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=10).stdout
    except subprocess.TimeoutExpired:
        return None
    return json.loads(out.strip().splitlines()[-1]) if out.strip() else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2000)
    parser.add_argument("--domain", type=int, default=89)
    parser.add_argument("--echo", choices=MODES, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo:
        echo(args.echo)
        return
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    for mode in MODES:
        times = sorted(measure(mode, args.rounds, args.domain))
        print(f"{mode:<34} round trip median {1e3 * statistics.median(times):.3f} ms, "
              f"90th percentile {1e3 * times[int(0.9 * len(times))]:.3f} ms")
    for name, clock_type in (("ROS clock", None), ("steady clock", ClockType.STEADY_TIME)):
        counts = events_spin_check(clock_type)
        print(f"EventsExecutor.spin(), {name} timer at 100 Hz, 2 s: "
              + ("no report: the Python thread never ran" if counts is None else str(counts))
              + " (expected about 200 each)")


if __name__ == "__main__":
    main()
