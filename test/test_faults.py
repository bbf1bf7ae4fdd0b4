"""Faults and bad input on the real processes: clear refusals, safe stops, readable bags."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from arms_cell.bag import read_bag
from arms_cell.launch import node_environment
from arms_cell.interfaces import topics
from arms_cell.nodes.convert import stamp_of_step
from arms_cell.nodes.qos import LOCKSTEP_QOS
from cell_config import QUICK_MOVES, edited_config

#: A short lockstep timeout, for the test that silences a node on purpose (a loaded machine can
#: stall a node for a second, so the tests that expect no fault keep the default 10 s).
SILENCE_TIMEOUT = dict(QUICK_MOVES, **{"timeout: 10.0": "timeout: 3.0", "hold_time: 0.5": "hold_time: 0.3"})


def start_cell(out: Path, config: Path, domain: int) -> subprocess.Popen:
    return subprocess.Popen(["cell", "--experiment", "2", "--out", str(out), "--params-file", str(config),
                             "--domain", str(domain)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_log(path: Path, text: str, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        time.sleep(0.2)
    raise AssertionError(f"'{text}' not in {path} after {timeout} s")


def processes_of(out: Path) -> list[str]:
    found = subprocess.run(["pgrep", "-af", str(out)], capture_output=True, text=True).stdout
    return [line for line in found.splitlines() if "pgrep" not in line]


def assert_valid_bag(bag: Path) -> int:
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        assert make_reader(stream).get_summary() is not None, "the bag is not indexed"
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype) is not None)


@pytest.mark.parametrize(
    "replace, fragments",
    [
        ({"desired_force: 100.0": "desired_force: 1000.0"}, ["pulling_controller.desired_force", "1000.0", "[0, 300]"]),
        ({"rate_hz: 30.0": "rate_hz: fast"}, ["camera.rate_hz", "'fast'", "number"]),
        ({"urdf: lwr4_knife.urdf": "urdf: missing_knife.urdf"}, ["missing_knife.urdf", "URDF file not found"]),
        ({"base_position: [0.0, 0.4, 0.0]": "base_position: [0.0, 1.4, 0.0]"},
         ["pulling_arm.base_position", "[0.0, 1.4, 0.0]", "unreachable"]),
        ({"max_sim_time: 90.0": "max_sim_tme: 90.0"}, ["run.max_sim_tme", "a known parameter name"]),
    ],
)
def test_bad_configuration_is_refused_before_any_motion(tmp_path, replace, fragments) -> None:
    config = edited_config(tmp_path, replace)
    result = subprocess.run(["cell", "--out", str(tmp_path / "run"), "--params-file", str(config)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    for fragment in fragments:
        assert fragment in result.stderr
    assert not (tmp_path / "run" / "logs").exists()  # no node was started


def test_unknown_parameter_file(tmp_path) -> None:
    result = subprocess.run(["cell", "--out", str(tmp_path), "--params-file", str(tmp_path / "nope.yaml")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "nope.yaml: parameter file not found" in result.stderr


def test_sim_rejects_bad_commands_then_stops_the_arms_when_they_stay_silent(tmp_path) -> None:
    domain = 91
    # The scripted exchange below takes about 3 s after the first state, plus the time the
    # commands take to match on a loaded machine; the lockstep timeout must not end it first.
    config = edited_config(tmp_path, {"timeout: 10.0": "timeout: 8.0", "hold_time: 0.5": "hold_time: 0.3",
                                    "wait_for_nodes: [cutting_controller, pulling_controller, supervisor, vision]":
                                    "wait_for_nodes: [fault_probe]", "start_grace: 1.0": "start_grace: 0.5"})
    env = node_environment(domain)
    sim = subprocess.Popen(["sim", "--ros-args", "--params-file", str(config)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("fault_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    states: dict[str, list[JointState]] = {"cutting_arm": [], "pulling_arm": []}
    for arm, topic in (("cutting_arm", topics.CUTTING_JOINTS), ("pulling_arm", topics.PULLING_JOINTS)):
        node.create_subscription(JointState, topic.name, lambda m, a=arm: states[a].append(m), LOCKSTEP_QOS)
    publishers = {arm: node.create_publisher(JointState, t.name, LOCKSTEP_QOS)
                  for arm, t in (("cutting_arm", topics.CUTTING_COMMAND), ("pulling_arm", topics.PULLING_COMMAND))}

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)

    def command(arm: str, effort, step: int = 0) -> None:
        publishers[arm].publish(JointState(header=Header(stamp=stamp_of_step(step, 1e-3)),
                                           effort=[float(e) for e in effort]))

    try:
        deadline = time.monotonic() + 60
        while not (states["cutting_arm"] and states["pulling_arm"]) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert states["cutting_arm"], "the sim published no state"
        while any(p.get_subscription_count() < 1 for p in publishers.values()):  # matched, so nothing is lost
            executor.spin_once(timeout_sec=0.05)
        spin(0.5)  # and matched on the sim's side too
        hold = [0.0] * 7  # a valid command
        command("cutting_arm", [np.nan] + [0.0] * 6)
        command("cutting_arm", [np.inf] * 7)
        command("cutting_arm", [0.0] * 6)
        command("cutting_arm", [0.0] * 7, step=5)
        command("pulling_arm", hold)
        spin(1.0)
        assert len(states["cutting_arm"]) == 1, "a rejected command must not advance the sim"
        command("cutting_arm", [0.0] * 7)  # now a good one: the sim steps
        spin(1.5)
        if len(states["cutting_arm"]) != 2:
            sim.kill()
            pytest.fail(f"{len(states['cutting_arm'])} states after a good command; the sim said:\n"
                        f"{sim.communicate()[0]}")
        sim.wait(timeout=30)  # nothing more comes: the safe stop, then exit 3
        output = sim.stdout.read()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        if sim.poll() is None:
            sim.kill()
    assert sim.returncode == 3, output
    assert "non-finite torque at joint index [0]" in output
    assert "torque command has 6 values, expected 7" in output
    assert "stamped for step 5, the current state is step 0" in output
    assert "silent: cutting_controller" in output and "pulling_controller" in output
    assert "stopping the arms safely" in output and "arms held" in output
    final = states["cutting_arm"][-1]
    assert max(abs(v) for v in final.velocity) < 0.05  # held still
    assert all(np.isfinite(final.position))


def test_a_killed_controller_is_named_the_arms_held_and_the_bag_readable(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, edited_config(tmp_path, SILENCE_TIMEOUT), domain=92)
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


def test_sigterm_stops_everything_and_leaves_a_valid_bag(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, edited_config(tmp_path, QUICK_MOVES), domain=93)
    wait_for_log(out / "logs" / "supervisor.log", "approach, passage 1")
    start = time.monotonic()
    launcher.send_signal(signal.SIGTERM)
    launcher.communicate(timeout=60)
    assert launcher.returncode == 130
    assert time.monotonic() - start < 25.0  # 1 s drain + at most 10 s per node group, in practice ~3 s
    assert not processes_of(out), processes_of(out)
    assert assert_valid_bag(out / "bag") > 0


def test_two_cells_on_two_domains_do_not_see_each_other(tmp_path) -> None:
    replace = dict(QUICK_MOVES, **{"max_sim_time: 90.0": "max_sim_time: 0.6"})
    runs = []
    for domain in (94, 95):
        base = tmp_path / str(domain)
        base.mkdir()
        runs.append((base / "run", start_cell(base / "run", edited_config(base, replace), domain)))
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
