#!/usr/bin/env python3
"""A pulling controller of plain rclpy, written from docs/roles.md alone: it holds the pulling
arm at its first posture (joint-space PD, no gravity model: the arm sags a little over a short
run), answering each /pulling_arm/joint_states with one /pulling_arm/effort_command stamped as
the state. ``--fault`` makes it break one rule of the contract, at step ``--at``:

- ``zero-stamp``: from that step on, the header is left empty (stamp 0) instead of copied;
- ``late``: at that step it sleeps ``--sleep`` s before answering (longer than lockstep.timeout);
- ``nan``: at that step one torque is NaN.

    python3 holding_pull.py [--fault {zero-stamp,late,nan}] [--at STEP] [--sleep S] --ros-args ...
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState

#: The lockstep topics' QoS (docs/roles.md, "Start-up"): reliable, transient-local, keep-last 1000.
LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Joint-space gains, N m/rad and N m s/rad, softer towards the light wrist.
KP = (300.0, 300.0, 200.0, 200.0, 50.0, 50.0, 10.0)
KD = (20.0, 20.0, 15.0, 15.0, 3.0, 3.0, 0.5)


class HoldingPull(Node):
    def __init__(self, fault: str | None, at: int, sleep: float) -> None:
        super().__init__("holding_pull")  # the launcher's remap names it pulling_controller
        self.fault, self.at, self.sleep = fault, at, sleep
        self.period_ns = round(self.declare_parameter("sim.control_period", 0.001).value * 1e9)
        self.hold: list[float] | None = None
        self.command = self.create_publisher(JointState, "/pulling_arm/effort_command", LOCKSTEP)
        self.create_subscription(JointState, "/pulling_arm/joint_states", self.on_state, LOCKSTEP)

    def on_state(self, state: JointState) -> None:
        step = (state.header.stamp.sec * 1_000_000_000 + state.header.stamp.nanosec) // self.period_ns
        if self.hold is None:
            self.hold = list(state.position)
        answer = JointState()
        answer.effort = [kp * (q0 - q) - kd * v for kp, kd, q0, q, v
                         in zip(KP, KD, self.hold, state.position, state.velocity)]
        if not (self.fault == "zero-stamp" and step >= self.at):
            answer.header.stamp = state.header.stamp
        if self.fault == "nan" and step == self.at:
            answer.effort[3] = math.nan
        if self.fault == "late" and step == self.at:
            time.sleep(self.sleep)
        self.command.publish(answer)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fault", choices=("zero-stamp", "late", "nan"))
    parser.add_argument("--at", type=int, default=100, metavar="STEP")
    parser.add_argument("--sleep", type=float, default=3.0, metavar="S")
    args = parser.parse_args(remove_ros_args(sys.argv)[1:])
    rclpy.init(args=sys.argv)
    node = HoldingPull(args.fault, args.at, args.sleep)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # SIGINT at the run's end: end at once, exit 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
