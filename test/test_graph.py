"""The node graph for real: six processes over DDS in lockstep, the launcher, the MCAP bag.

One run of the launcher (experiment 2, a quick variant of the default config: faster knife
moves) is shared by the tests of this module; it runs on its own ROS domain.
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message

from arms_cell.bag import read_bag, topic_counts
from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.config.files import write_parameter_file
from arms_cell.interfaces import topics
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.nodes.base import SERVE_PERIOD, logged_counters
from arms_cell.cell.timing import SUPERVISOR_DELAY
from cell_config import QUICK_MOVES, cell_result, overlay

# Every test runs the launcher: six processes over DDS.
pytestmark = pytest.mark.integration

DOMAIN = 71


def launcher(out: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run(["cell", "--out", str(out), *args], capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture(scope="module")
def graph_run(tmp_path_factory) -> tuple[Path, Path, subprocess.CompletedProcess]:
    base = tmp_path_factory.mktemp("graph")
    config = overlay(base, QUICK_MOVES)
    result = launcher(base / "run", "--experiment", "2", "--params-file", str(config), "--domain", str(DOMAIN))
    return base / "run", config, result


def test_launcher_separates_the_muscles_and_exits_0(graph_run) -> None:
    out, _, result = graph_run
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["separated"] and summary["outcome"] == "separated" and summary["graph"]
    assert summary["links_cut"] == summary["links_total"] == 80
    assert summary["muscle_damage"] == 0
    assert "passage 5" in result.stdout  # the summary is printed


def test_bag_opens_with_independent_readers_and_counts_every_period(graph_run) -> None:
    out, config, _ = graph_run
    bag = out / "bag"
    dt = load_cell_params([config]).dt
    from rosbags.highlevel import AnyReader

    passages: dict[int, int] = {}  # by rosbags, from the schemas the bag carries
    with AnyReader([bag]) as reader:
        decoded = 0
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            decoded += 1
            if connection.topic == topics.SEGMENT.name:
                assert connection.msgtype == "arms_cell_interfaces/msg/SupervisorDecision"
                passages[step_of_stamp(msg.header.stamp, dt)] = msg.passage
    counts = topic_counts(bag)
    assert decoded == sum(counts.values())
    assert sum(1 for _ in read_bag(bag)) == decoded  # mcap + mcap_ros2 decode all of them too
    assert passages == {step_of_stamp(m.message.header.stamp, dt): m.message.passage
                        for m in read_bag(bag, topics.SEGMENT.name)}
    assert set(passages.values()) == set(range(6)), "passages 0 (before the first) to 5 by name"
    truth = [GroundTruth.of_message(m.message, dt) for m in read_bag(bag, topics.GROUND_TRUTH.name)]
    last_step = truth[-1].step
    # states t_0 .. t_N are published for N periods; every one is in the bag, none twice
    assert counts[topics.CUTTING_JOINTS.name] == counts[topics.GROUND_TRUTH.name] == last_step + 1
    assert [d.step for d in truth] == list(range(last_step + 1))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == last_step


def test_every_topic_decodes_from_its_type_name(graph_run) -> None:
    """What `ros2 topic echo` does: a subscriber built from the type name alone decodes it."""
    out, _, _ = graph_run
    seen = {}
    with open(next((out / "bag").glob("*.mcap")), "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            if channel.topic in seen:
                continue
            package, kind, name = schema.name.split("/") if schema.name.count("/") == 2 else (*schema.name.split("/")[:1], "msg", schema.name.split("/")[-1])
            cls = getattr(importlib.import_module(f"{package}.{kind}"), name)
            seen[channel.topic] = deserialize_message(message.data, cls)
    expected = {t.name: t.msg_type for t in topics.ALL_TOPICS}
    assert set(seen) <= set(expected)
    for topic in (topics.CUTTING_JOINTS, topics.WRENCH, topics.GUIDE_LINE, topics.SEGMENT, topics.GROUND_TRUTH,
                  topics.CUTTING_COMMAND, topics.LINK_MARKERS, topics.SUPERVISOR_STATE, topics.CLOCK):
        assert topic.name in seen, topic.name
        assert type(seen[topic.name]).__name__ == topic.msg_type.split("/")[-1]


def test_graph_and_in_process_runner_agree_to_the_last_digit(graph_run) -> None:
    out, config, _ = graph_run
    graph = json.loads((out / "summary.json").read_text())
    alone = json.loads(json.dumps(InProcessCell(load_cell_params([config], experiment=2)).run()))
    assert cell_result(graph) == cell_result(alone)


def test_each_node_wakes_for_the_input_it_lacks_not_for_every_message(graph_run) -> None:
    """The lean loop's counters (each node's log): a controller or the supervisor wakes about
    once per state (not once per message: the pulling controller takes three per period), the
    sim about once per advance, and the vision once per camera frame, not for each of the
    supervisor's 1 kHz ticks it also takes."""
    out, config, _ = graph_run
    summary = json.loads((out / "summary.json").read_text())
    periods = summary["sim_time_s"] / 1e-3
    per_period = {node: {key: value / periods for key, value in logged_counters(out / "logs" / f"{node}.log").items()}
                  for node in ("sim", "cutting_controller", "pulling_controller", "supervisor", "vision")}
    assert per_period["pulling_controller"]["messages"] > 2.9 and per_period["vision"]["messages"] > 1.0
    # Behaviour, not speed. Waking for every message, the loop gave 2.01 / 1.93 / 2.57 / 1.08 /
    # 1.07 wake-ups per period (sim, cutting and pulling controllers, supervisor, vision); waking
    # for the input it lacks, 1.25 / 1.03 / 1.04 / 1.00 / 0.10 on a quiet machine. A wait also
    # ends after SERVE_PERIOD, a wake-up if other inputs came meanwhile: a slow machine adds up to
    # wall time / SERVE_PERIOD of those (0.48 per period at x0.05 real time, where the vision's
    # 0.10 became 0.40). Each bound is the quiet count with a wide margin, plus that allowance;
    # the supervisor takes about one message per state, so its bound only catches a loop gone wrong.
    allowance = summary["wall_time_s"] / SERVE_PERIOD / periods
    most = {"sim": 1.6, "cutting_controller": 1.5, "pulling_controller": 1.5, "supervisor": 1.5, "vision": 0.2}
    for node, bound in most.items():
        assert per_period[node]["wakes"] < bound + allowance, (node, per_period[node], allowance)
    # Structural (and a sign the counters count): the controllers take each state in a wake-up
    # of its own, the next state being published only after their answer. With the one-period
    # command delay the sim may integrate a period without waking, when the answers it needs
    # came in the burst of the previous ones (0.88 wake-ups per period measured), so its bound
    # is half that: it still wakes for most periods' answers.
    for node in ("cutting_controller", "pulling_controller"):
        assert per_period[node]["wakes"] > 0.95, (node, per_period[node])
    assert per_period["sim"]["wakes"] > (0.95 if load_cell_params([config]).sim.command_delay == 0 else 0.5)


def test_the_graphs_cut_events_carry_their_passage(graph_run) -> None:
    """/sim/events: a cut in the period from t_k to t_k+1 carries the passage of the decision
    the knife executed then: the one the command integrated over that period answered, the
    supervisor's of step k - d - 2 (d = sim.command_delay, arms_cell.cell.timing)."""
    out, config, _ = graph_run
    bag = out / "bag"
    dt = load_cell_params([config]).dt
    passage_of = {step_of_stamp(m.message.header.stamp, dt): m.message.passage
                  for m in read_bag(bag, topics.SEGMENT.name)}
    cuts = [{kv.key: kv.value for kv in status.values}
            for message in read_bag(bag, topics.SIM_EVENTS.name) for status in message.message.status
            if status.name == "arms_cell/sim/cut"]
    assert len(cuts) == 80
    delay = load_cell_params([config]).sim.command_delay
    for cut in cuts:
        period_start = round(float(cut["time_s"]) / 1e-3) - 1
        assert int(cut["passage"]) == passage_of[period_start - delay - SUPERVISOR_DELAY] >= 1, cut
    assert {int(cut["passage"]) for cut in cuts} == {1, 2, 3, 4, 5}


def test_a_one_line_parameter_file_of_a_stiffer_tissue_runs_the_graph(tmp_path) -> None:
    """Young's modulus doubled, in a file of one line: every node keeps the other defaults, and
    the sim takes the smaller substep the stiffer lattice needs."""
    one_line = write_parameter_file(tmp_path / "stiff.yaml", {"tissue.material.young_modulus": 1.0e5})
    result = launcher(tmp_path / "run", "--params-file", str(one_line), "--set", "run.max_sim_time=0.4",
                      "--domain", str(DOMAIN + 2), timeout=300)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # 0.4 s does not separate
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["outcome"] == "stopped at max_sim_time" and summary["sim_time_s"] == pytest.approx(0.4, abs=2e-3)
    assert summary["params_files"] == [str(one_line)] and summary["links_broken"] == 0
    assert "3 substeps of 0.333 ms" in (tmp_path / "run" / "logs" / "sim.log").read_text()


def test_bad_parameter_stops_the_launcher_before_any_motion(tmp_path) -> None:
    config = overlay(tmp_path, {"camera.rate_hz": -30.0})
    result = launcher(tmp_path / "run", "--params-file", str(config), "--domain", str(DOMAIN + 1), timeout=60)
    assert result.returncode == 2
    assert "camera.rate_hz" in result.stderr and "-30.0" in result.stderr and "[0.1, 1000]" in result.stderr
    assert str(config) in result.stderr
    assert not (tmp_path / "run" / "bag").exists()


#: The robot's command timings and control periods the graph must agree on with the in-process
#: runner, each delay and each period of docs/speed.md's table at least once (the default, FRI's
#: delay of one period at 1 ms, is the module's run above); a short stretch each.
TIMINGS = [(0, 0.001), (1, 0.002), (1, 0.005)]


@pytest.mark.parametrize(("delay", "period"), TIMINGS, ids=[f"delay{d}-{p * 1e3:g}ms" for d, p in TIMINGS])
def test_graph_and_in_process_agree_at_each_command_delay_and_control_period(tmp_path, delay: int,
                                                                               period: float) -> None:
    config = overlay(tmp_path, {**QUICK_MOVES, "sim.command_delay": delay, "sim.control_period": period,
                                "run.max_sim_time": 1.5})
    result = launcher(tmp_path / "run", "--experiment", "2", "--params-file", str(config),
                      "--domain", str(DOMAIN + 3), timeout=600)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # 1.5 s does not separate
    graph = json.loads((tmp_path / "run" / "summary.json").read_text())
    alone = json.loads(json.dumps(InProcessCell(load_cell_params([config], experiment=2)).run()))
    assert graph["steps"] == round(1.5 / period) and graph["links_cut"] > 0  # it did cut
    assert cell_result(graph) == cell_result(alone)
