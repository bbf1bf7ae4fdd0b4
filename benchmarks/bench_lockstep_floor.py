"""The messaging floor of the node graph: the cell's lockstep with no physics and no control
laws, on this machine.

Processes exchange, every 1 ms period, exactly the cell's per-period messages, with the cell's
topic names, message types, QoS (arms_cell.nodes.qos) and loop (arms_cell.nodes.base.LeanLoop):
the sim publishes both joint states, the wrench and the ground truth of step k (and at 30 Hz the
link nodes); the cutting and pulling controllers answer with their effort commands once they
hold their state of k and the supervisor's tick of k - 2; the supervisor answers each ground
truth with a tick on /supervisor/segment; the vision wakes for each frame and takes the ticks
come since; the recorder takes every message raw, in 5 ms batches, without writing them. The sim publishes step k + 1 as soon as both commands of k and
the tick of k - 2 are in. Nothing is computed, so the real-time factor printed is what the
messaging alone allows: an upper bound of the cell's graph on this machine, whatever the physics
and the laws cost. The same lockstep is timed without the recorder, without the vision, and with
the sim and the cutting controller alone (one round trip per period). A second part streams one
JointState per millisecond from one process to another and prints the CPU time a delivery costs
the writer and the reader, next to a bare 1 ms sleep's.

    python benchmarks/bench_lockstep_floor.py [--periods 4000] [--domain 88]

Run in a shell opened with `. ./env.sh`.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray

from arms_cell.cell.timing import SUPERVISOR_DELAY
from arms_cell.interfaces import topics
from arms_cell.interfaces.arrays import LINK_NODE_FIELDS
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.nodes import convert
from arms_cell.nodes.base import DrainingNode, LeanLoop, message_class, ros_initialised
from arms_cell.nodes.qos import LOCKSTEP_QOS, qos_of
from arms_cell.nodes.recorder import BATCH_S

DT = 0.001  # s, the cell's control period
JOINTS = [f"joint_{i}" for i in range(1, 8)]
ZEROS = [0.0] * 7
GROUND_TRUTH_LENGTH = 24  # about the cell's /sim/ground_truth
TICK_LENGTH = 30  # about the cell's /supervisor/segment
FRAME_EVERY = 33  # periods between camera frames (30 Hz)
LINK_NODES = np.column_stack([np.zeros((160, 3)), np.ones(160)])  # the nodes of 80 intact links (x, y, z, intact)
RECORDED_TOPICS = (topics.CUTTING_JOINTS, topics.PULLING_JOINTS, topics.WRENCH, topics.GROUND_TRUTH,
                   topics.SEGMENT, topics.CUTTING_COMMAND, topics.PULLING_COMMAND, topics.LINK_NODES)
#: The lockstep graphs timed: what each is, and the roles started besides the sim.
GRAPHS = (
    ("the cell's per-period messages", ("cutting", "pulling", "supervisor", "vision", "recorder")),
    ("without the recorder", ("cutting", "pulling", "supervisor", "vision")),
    ("without the recorder and the vision", ("cutting", "pulling", "supervisor")),
    ("the sim and the cutting controller alone", ("cutting",)),
)
STREAM = "/floor/stream"


def stamped_step(msg) -> int:
    return step_of_stamp(msg.header.stamp, DT)


def tick_step(msg: Float64MultiArray) -> int:
    return int(msg.data[0])


class Role(DrainingNode):
    """One process of the synthetic lockstep: records which steps arrived on each topic and
    answers step ``k`` in ``answer`` once ``missing(k)`` is empty; like the cell's nodes, it
    waits for the missing input expected last."""

    def __init__(self, name: str, roles: tuple[str, ...]) -> None:
        super().__init__(f"floor_{name}")
        self.roles, self.k = roles, 0
        self.seen: dict[str, set[int]] = {}
        self.inputs: dict[str, Subscription] = {}

    def listen(self, msg_type: type, topic: topics.Topic, step_of) -> None:
        steps = self.seen.setdefault(topic.name, set())
        self.inputs[topic.name] = self.subscribe(msg_type, topic.name, lambda msg: steps.add(step_of(msg)))

    def lacking(self, step: int, expected: list[tuple[topics.Topic, int]]) -> list[topics.Topic]:
        """The topics of ``expected`` ((topic, step) in the order they come) not in yet."""
        return [topic for topic, at in expected if at not in self.seen[topic.name]]

    def decision(self, step: int) -> list[tuple[topics.Topic, int]]:
        """The supervisor's tick used at ``step`` (that of step - SUPERVISOR_DELAY), if there is a supervisor."""
        source = step - SUPERVISOR_DELAY
        return [(topics.SEGMENT, source)] if "supervisor" in self.roles and source >= 0 else []

    def missing(self, step: int) -> list[topics.Topic]:
        raise NotImplementedError

    def answer(self) -> None:
        raise NotImplementedError

    def awaited(self) -> list[Subscription] | None:
        return [self.inputs[topic.name] for topic in self.missing(self.k)[-1:]] or None

    def process(self) -> None:
        while not self.missing(self.k):
            self.answer()
            self.k += 1


class Sim(Role):
    def __init__(self, roles: tuple[str, ...], periods: int) -> None:
        super().__init__("sim", roles)
        self.periods = periods
        self.state_pubs = [self.publisher(topics.CUTTING_JOINTS), self.publisher(topics.PULLING_JOINTS),
                           self.publisher(topics.WRENCH), self.publisher(topics.GROUND_TRUTH)]
        self.nodes_pub = self.publisher(topics.LINK_NODES)
        self.commands = [topics.ARM_COMMANDS[arm] for arm, role in (("pulling_arm", "pulling"),
                                                                   ("cutting_arm", "cutting")) if role in roles]
        for topic in self.commands:
            self.listen(JointState, topic, stamped_step)
        if "supervisor" in roles:
            self.listen(Float64MultiArray, topics.SEGMENT, tick_step)
        self.readers = ("cutting" in roles) + 2 * ("pulling" in roles) + ("supervisor" in roles) + 4 * (
            "recorder" in roles)

    def publish_state(self) -> None:
        stamp = convert.stamp_of_step(self.k, DT)
        cutting, pulling, wrench, truth = self.state_pubs
        cutting.publish(convert.joint_state(stamp, JOINTS, ZEROS, ZEROS, ZEROS))
        pulling.publish(convert.joint_state(stamp, JOINTS, ZEROS, ZEROS, ZEROS))
        wrench.publish(WrenchStamped(header=convert.header(stamp)))
        truth.publish(Float64MultiArray(data=[float(self.k)] + [0.0] * (GROUND_TRUTH_LENGTH - 1)))
        if self.k % FRAME_EVERY == 0:
            self.nodes_pub.publish(convert.point_cloud(stamp, LINK_NODES, LINK_NODE_FIELDS))

    def wait_for_readers(self) -> None:
        while sum(pub.get_subscription_count() for pub in self.state_pubs) < self.readers:
            time.sleep(0.05)
        time.sleep(0.5)

    def missing(self, step: int) -> list[topics.Topic]:
        return self.lacking(step, self.decision(step) + [(topic, step) for topic in self.commands])

    def process(self) -> None:
        if self.k < self.periods and not self.missing(self.k):
            self.k += 1
            self.publish_state()


class Controller(Role):
    def __init__(self, arm: str, roles: tuple[str, ...]) -> None:
        super().__init__(arm, roles)
        self.command = self.publisher(topics.ARM_COMMANDS[arm])
        self.state_topics = [topics.ARM_JOINTS[arm]] + ([topics.WRENCH] if arm == "pulling_arm" else [])
        for topic in self.state_topics:
            self.listen(JointState if topic is topics.ARM_JOINTS[arm] else WrenchStamped, topic, stamped_step)
        if "supervisor" in roles:
            self.listen(Float64MultiArray, topics.SEGMENT, tick_step)

    def missing(self, step: int) -> list[topics.Topic]:
        return self.lacking(step, self.decision(step) + [(topic, step) for topic in self.state_topics])

    def answer(self) -> None:
        self.command.publish(JointState(header=convert.header(convert.stamp_of_step(self.k, DT), ""), effort=ZEROS))


class Supervisor(Role):
    def __init__(self, roles: tuple[str, ...]) -> None:
        super().__init__("supervisor", roles)
        self.tick = self.publisher(topics.SEGMENT)
        self.listen(Float64MultiArray, topics.GROUND_TRUTH, tick_step)

    def missing(self, step: int) -> list[topics.Topic]:
        return self.lacking(step, [(topics.GROUND_TRUTH, step)])

    def answer(self) -> None:
        self.tick.publish(Float64MultiArray(data=[float(self.k)] + [0.0] * (TICK_LENGTH - 1)))


class Vision(Role):
    """Wakes for each frame and takes the ticks come since (the cell's vision also waits for
    the tick used at the frame's step, as a rule in long before)."""

    def __init__(self, roles: tuple[str, ...]) -> None:
        super().__init__("vision", roles)
        self.listen(PointCloud2, topics.LINK_NODES, stamped_step)
        self.listen(Float64MultiArray, topics.SEGMENT, tick_step)

    def awaited(self) -> list[Subscription]:
        return [self.inputs[topics.LINK_NODES.name]]

    def process(self) -> None:
        for steps in self.seen.values():
            steps.clear()


def report(loop: LeanLoop) -> None:
    """The process's CPU seconds since its first message, on stdout (DDS threads included)."""
    print(json.dumps({"cpu": time.process_time() - loop.counters.cpu_start}), flush=True)


def run_lockstep_role(role: str, roles: tuple[str, ...], periods: int) -> None:
    """One process of the synthetic lockstep: the sim until its last period, the others until SIGINT."""
    if role == "recorder":
        node = rclpy.create_node("floor_recorder")
        loop = LeanLoop(node, batch=BATCH_S)
        for topic in RECORDED_TOPICS:
            loop.subscribe(message_class(topic.msg_type), topic.name, lambda raw: None,
                           qos_of(topic.name, 10 * LOCKSTEP_QOS.depth), raw=True)
        process, stop, awaited = (lambda: None), (lambda: False), (lambda: None)
    else:
        node = {"sim": lambda: Sim(roles, periods), "cutting": lambda: Controller("cutting_arm", roles),
                "pulling": lambda: Controller("pulling_arm", roles), "supervisor": lambda: Supervisor(roles),
                "vision": lambda: Vision(roles)}[role]()
        loop, process, stop, awaited = node.loop, node.process, (lambda: False), node.awaited
        if isinstance(node, Sim):
            node.wait_for_readers()
            started = time.perf_counter()
            node.publish_state()
            stop = lambda: node.k >= periods  # noqa: E731
    try:
        loop.spin(process, stop, awaited)
    except KeyboardInterrupt:
        pass
    finally:
        report(loop)
        if role == "sim":
            print(json.dumps({"wall": time.perf_counter() - started}), flush=True)


def run_stream_role(role: str, messages: int) -> None:
    """The delivery-cost part: the writer times a bare 1 ms sleep loop, then publishes one
    JointState per ms; the reader takes them with a LeanLoop. Each prints CPU microseconds per message."""
    node = rclpy.create_node(f"floor_stream_{role}")
    if role == "writer":
        pub = node.create_publisher(JointState, STREAM, LOCKSTEP_QOS)
        while pub.get_subscription_count() < 1:
            time.sleep(0.05)
        time.sleep(0.5)
        cpu = time.process_time()
        for _ in range(messages):
            time.sleep(DT)
        sleep_us = 1e6 * (time.process_time() - cpu) / messages
        msg = convert.joint_state(convert.stamp_of_step(0, DT), JOINTS, ZEROS, ZEROS, ZEROS)
        cpu = time.process_time()
        for _ in range(messages):
            pub.publish(msg)
            time.sleep(DT)
        print(json.dumps({"sleep_us": sleep_us,
                          "writer_us": 1e6 * (time.process_time() - cpu) / messages - sleep_us}), flush=True)
        time.sleep(1.0)
        return
    loop = LeanLoop(node)
    count = [0]
    loop.subscribe(JointState, STREAM, lambda msg: count.__setitem__(0, count[0] + 1), LOCKSTEP_QOS)
    loop.spin(lambda: None, stop=lambda: count[0] >= messages)
    print(json.dumps({"reader_us": 1e6 * (time.process_time() - loop.counters.cpu_start) / messages}), flush=True)


def figures_of(process: subprocess.Popen) -> dict:
    out, _ = process.communicate(timeout=60)
    figures: dict = {}
    for line in out.splitlines():
        if line.startswith("{"):
            figures |= json.loads(line)
    return figures


def time_lockstep(roles: tuple[str, ...], periods: int, env: dict) -> tuple[float, float]:
    """Real-time factor of the synthetic lockstep, and the CPU milliseconds per period of all its processes."""
    command = [sys.executable, __file__, "--roles", ",".join(roles), "--periods", str(periods), "--role"]
    others = [subprocess.Popen([*command, role], env=env, stdout=subprocess.PIPE, text=True) for role in roles]
    sim = subprocess.Popen([*command, "sim"], env=env, stdout=subprocess.PIPE, text=True)
    try:
        sim.wait(timeout=600)
    finally:
        for process in others:
            process.send_signal(2)
    figures = [figures_of(sim)] + [figures_of(process) for process in others]
    return periods * DT / figures[0]["wall"], 1e3 * sum(f["cpu"] for f in figures) / periods


def time_stream(messages: int, env: dict) -> dict:
    command = [sys.executable, __file__, "--periods", str(messages), "--role"]
    reader = subprocess.Popen([*command, "reader"], env=env, stdout=subprocess.PIPE, text=True)
    writer = subprocess.Popen([*command, "writer"], env=env, stdout=subprocess.PIPE, text=True)
    return figures_of(writer) | figures_of(reader)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=4000, help="periods of each lockstep run")
    parser.add_argument("--domain", type=int, default=88)
    parser.add_argument("--role", help=argparse.SUPPRESS)
    parser.add_argument("--roles", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role is not None:
        with ros_initialised(None):
            if args.role in ("writer", "reader"):
                run_stream_role(args.role, args.periods)
            else:
                run_lockstep_role(args.role, tuple(filter(None, args.roles.split(","))), args.periods)
        return
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain))
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores; "
          f"{args.periods} periods of 1 ms, no physics, no laws")
    for what, roles in GRAPHS:
        factor, cpu = time_lockstep(roles, args.periods, env)
        print(f"{what:<45} x{factor:.2f} real time, {cpu:.2f} ms of CPU per period ({1 + len(roles)} processes)")
    stream = time_stream(args.periods, env)
    print(f"one JointState per ms between two processes: the writer {stream['writer_us']:.0f} us and the reader "
          f"{stream['reader_us']:.0f} us of CPU per message; a bare 1 ms sleep costs {stream['sleep_us']:.0f} us")


if __name__ == "__main__":
    main()
