"""Faults and bad input on the real processes: clear refusals, safe stops, readable bags."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from std_srvs.srv import SetBool

from arms_cell.bag import read_bag
from arms_cell.launch import node_environment
from arms_cell.interfaces import topics
from arms_cell.nodes.convert import stamp_of_step
from arms_cell.nodes.qos import LOCKSTEP_QOS
from cell_config import QUICK_MOVES, overlay
from waiting import spin_until, wait_until

#: A short lockstep timeout, for the test that silences a node on purpose (a loaded machine can
#: stall a node for a second, so the tests that expect no fault keep the default 10 s).
SILENCE_TIMEOUT = dict(QUICK_MOVES, **{"lockstep.timeout": 3.0, "lockstep.hold_time": 0.3})


def start_cell(out: Path, config: Path, domain: int) -> subprocess.Popen:
    return subprocess.Popen(["cell", "--experiment", "2", "--out", str(out), "--params-file", str(config),
                             "--domain", str(domain)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_log(path: Path, text: str, timeout: float = 120.0) -> None:
    wait_until(lambda: path.exists() and text in path.read_text(errors="replace"), timeout,
               f"'{text}' in {path}", interval=0.05)


def processes_of(out: Path) -> list[str]:
    found = subprocess.run(["pgrep", "-af", str(out)], capture_output=True, text=True).stdout
    return [line for line in found.splitlines() if "pgrep" not in line]


def assert_valid_bag(bag: Path) -> int:
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        assert make_reader(stream).get_summary() is not None, "the bag is not indexed"
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype) is not None)


@pytest.mark.integration
@pytest.mark.parametrize(
    "values, fragments",
    [
        ({"pulling_controller.desired_force": 1000.0}, ["pulling_controller.desired_force", "1000.0", "[0, 300]"]),
        ({"camera.rate_hz": "fast"}, ["camera.rate_hz", "'fast'", "number"]),
        ({"cutting_arm.urdf": "missing_knife.urdf"}, ["missing_knife.urdf", "URDF file not found"]),
        ({"pulling_arm.base_position": [0.0, 1.4, 0.0]}, ["pulling_arm.base_position", "[0.0, 1.4, 0.0]", "unreachable"]),
        ({"run.max_sim_tme": 90.0}, ["run.max_sim_tme", "a known parameter name"]),
    ],
)
def test_bad_configuration_is_refused_before_any_motion(tmp_path, values, fragments) -> None:
    config = overlay(tmp_path, values)
    result = subprocess.run(["cell", "--out", str(tmp_path / "run"), "--params-file", str(config)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    for fragment in fragments:
        assert fragment in result.stderr
    assert not (tmp_path / "run" / "logs").exists()  # no node was started


@pytest.mark.integration
def test_unknown_parameter_file(tmp_path) -> None:
    result = subprocess.run(["cell", "--out", str(tmp_path), "--params-file", str(tmp_path / "nope.yaml")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "nope.yaml: parameter file not found" in result.stderr


@pytest.mark.integration
def test_sim_rejects_bad_commands_then_stops_the_arms_when_they_stay_silent(tmp_path) -> None:
    domain = 91
    # The scripted exchange below must not be ended by the lockstep timeout: from the first state
    # to the sim's first answer (which restarts it), the time discovery takes on a loaded machine.
    config = overlay(tmp_path, {"lockstep.timeout": 8.0, "lockstep.hold_time": 0.3,
                                "lockstep.wait_for_nodes": ["fault_probe"], "lockstep.start_grace": 0.5})
    env = node_environment(domain)
    sim = subprocess.Popen(["sim", "--ros-args", "--params-file", str(config)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []  # what the sim says, as it says it

    def read() -> None:
        for line in sim.stdout:
            lines.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("fault_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    states: dict[str, list[JointState]] = {"cutting_arm": [], "pulling_arm": []}
    for arm, topic in (("cutting_arm", topics.CUTTING_JOINTS), ("pulling_arm", topics.PULLING_JOINTS)):
        node.create_subscription(JointState, topic.name, lambda m, a=arm: states[a].append(m), LOCKSTEP_QOS)
    # The pulling arm gets one command: a writer of depth 1 has it acknowledged at once (a deeper
    # one waits for its periodic heartbeat, 3 s).
    publishers = {"cutting_arm": node.create_publisher(JointState, topics.CUTTING_COMMAND.name, LOCKSTEP_QOS),
                  "pulling_arm": node.create_publisher(JointState, topics.PULLING_COMMAND.name,
                                                       QoSProfile(depth=1, reliability=LOCKSTEP_QOS.reliability,
                                                                  durability=LOCKSTEP_QOS.durability))}
    pause = node.create_client(SetBool, topics.PAUSE_SERVICE)
    rejections = ["non-finite torque at joint index [0]", "torque command has 6 values, expected 7",
                  "stamped for step 5, the current state is step 0"]

    def output() -> str:
        return "".join(lines)

    def command(arm: str, effort, step: int = 0) -> None:
        publishers[arm].publish(JointState(header=Header(stamp=stamp_of_step(step, 1e-3)),
                                           effort=[float(e) for e in effort]))

    def sim_step() -> str:
        """The sim's own account of its step: resuming answers 'running at step N'. Asked once
        the sim has acted on the commands awaited before, so the answer comes after them."""
        future = pause.call_async(SetBool.Request(data=False))
        executor.spin_until_future_complete(future, timeout_sec=10)
        assert future.done() and future.result() is not None, "the sim's pause service did not answer"
        executor.spin_once(timeout_sec=0)  # a state already delivered is counted
        return future.result().message

    def failed(why: str) -> None:
        sim.kill()
        reader.join(timeout=10)
        pytest.fail(f"{why}; {len(states['cutting_arm'])} states; the sim said:\n{output()}")

    try:
        spin_until(executor, lambda: states["cutting_arm"] and states["pulling_arm"], 60,
                   "the sim's first state of both arms", interval=0.1)
        # matched, so nothing is lost
        spin_until(executor, lambda: all(p.get_subscription_count() >= 1 for p in publishers.values()), 30,
                   "the probe's command publishers to match the sim's subscriptions")
        assert pause.wait_for_service(timeout_sec=30), "the sim offers no pause service"
        command("pulling_arm", [0.0] * 7)  # a valid command, waiting in the sim before the bad ones come
        assert publishers["pulling_arm"].wait_for_all_acked(Duration(seconds=10)), "the sim did not take the hold"
        command("cutting_arm", [np.nan] + [0.0] * 6)
        command("cutting_arm", [np.inf] * 7)
        command("cutting_arm", [0.0] * 6)
        command("cutting_arm", [0.0] * 7, step=5)
        # the sim has judged all four (they come in order; the last one's verdict is logged last)
        wait_until(lambda: all(text in output() for text in rejections), 30,
                   lambda: f"the sim's verdicts on the bad commands:\n{output()}")
        answer = sim_step()
        if answer != "running at step 0" or len(states["cutting_arm"]) != 1:
            failed(f"a rejected command must not advance the sim (it answered '{answer}')")
        command("cutting_arm", [0.0] * 7)  # now a good one: the sim steps
        spin_until(executor, lambda: len(states["cutting_arm"]) >= 2, 30, "the sim's state after a good command")
        answer = sim_step()
        if answer != "running at step 1" or len(states["cutting_arm"]) != 2:
            failed(f"one good command must advance the sim by one step (it answered '{answer}')")
        sim.wait(timeout=30)  # nothing more comes: the safe stop, then exit 3
        reader.join(timeout=10)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        if sim.poll() is None:
            sim.kill()
    said = output()
    assert sim.returncode == 3, said
    for text in rejections:
        assert text in said
    assert "silent: cutting_controller" in said and "pulling_controller" in said
    assert "stopping the arms safely" in said and "arms held" in said
    final = states["cutting_arm"][-1]
    assert max(abs(v) for v in final.velocity) < 0.05  # held still
    assert all(np.isfinite(final.position))


@pytest.mark.integration
def test_a_killed_controller_is_named_the_arms_held_and_the_bag_readable(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, overlay(tmp_path, SILENCE_TIMEOUT), domain=92)
    try:
        wait_for_log(out / "logs" / "supervisor.log", "cut, passage 1")
        victim = [line for line in processes_of(out) if "lib/arms_cell/cutting_controller" in line]
        assert victim, processes_of(out)
        os.kill(int(victim[0].split()[0]), signal.SIGKILL)
        stdout, stderr = launcher.communicate(timeout=120)
    finally:
        if launcher.poll() is None:
            launcher.kill()
    assert launcher.returncode == 3, stderr
    assert "node 'cutting_controller' ended with exit code -9" in stderr
    assert "silent: cutting_controller" in stderr and "arms held" in stderr
    assert not processes_of(out)
    assert assert_valid_bag(out / "bag") > 0
    last = [m.message for m in read_bag(out / "bag", topics.CUTTING_JOINTS.name)][-1]
    assert max(abs(v) for v in last.velocity) < 0.05


@pytest.mark.integration
def test_sigterm_stops_everything_and_leaves_a_valid_bag(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, overlay(tmp_path, QUICK_MOVES), domain=93)
    wait_for_log(out / "logs" / "supervisor.log", "approach, passage 1")
    start = time.monotonic()
    launcher.send_signal(signal.SIGTERM)
    launcher.communicate(timeout=60)
    assert launcher.returncode == 130
    assert time.monotonic() - start < 25.0  # 1 s drain + at most 10 s per node group, in practice ~3 s
    assert not processes_of(out), processes_of(out)
    assert assert_valid_bag(out / "bag") > 0


@pytest.mark.integration
def test_two_cells_on_two_domains_do_not_see_each_other(tmp_path) -> None:
    short = dict(QUICK_MOVES, **{"run.max_sim_time": 0.6})
    runs = []
    for domain in (94, 95):
        base = tmp_path / str(domain)
        base.mkdir()
        runs.append((base / "run", start_cell(base / "run", overlay(base, short), domain)))
    for out, launcher in runs:
        _, stderr = launcher.communicate(timeout=300)
        assert launcher.returncode == 1, stderr  # stopped by max_sim_time, not separated
    summaries = [json.loads((out / "summary.json").read_text()) for out, _ in runs]
    for out, _ in runs:
        assert "rejected command" not in (out / "logs" / "sim.log").read_text()
    strip = lambda s: {k: v for k, v in s.items() if "time" not in k and k != "params_files"}  # noqa: E731
    assert strip(summaries[0]) == strip(summaries[1])  # identical, undisturbed runs


def test_discovery_stays_on_localhost_by_default(monkeypatch) -> None:
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    env = node_environment(7)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_DOMAIN_ID"] == "7"
