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
from arms_cell.experiment.runner import InProcessCell, load_cell_parameters
from arms_cell.interfaces import topics
from cell_config import QUICK_MOVES, edited_config

# Every test runs the launcher: six processes over DDS.
pytestmark = pytest.mark.integration

DOMAIN = 71


def launcher(out: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run(["cell", "--out", str(out), *args], capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture(scope="module")
def graph_run(tmp_path_factory) -> tuple[Path, Path, subprocess.CompletedProcess]:
    base = tmp_path_factory.mktemp("graph")
    config = edited_config(base, QUICK_MOVES)
    result = launcher(base / "run", "--experiment", "2", "--params-file", str(config), "--domain", str(DOMAIN))
    return base / "run", config, result


def test_launcher_separates_the_muscles_and_exits_0(graph_run) -> None:
    out, _, result = graph_run
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["separated"] and summary["outcome"] == "done" and summary["graph"]
    assert summary["links_cut"] == summary["links_total"] == 80
    assert summary["muscle_damage"] == 0
    assert "passage 5" in result.stdout  # the summary is printed


def test_bag_opens_with_independent_readers_and_counts_every_period(graph_run) -> None:
    out, _, _ = graph_run
    bag = out / "bag"
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        decoded = sum(1 for connection, _, raw in reader.messages() if reader.deserialize(raw, connection.msgtype))
    counts = topic_counts(bag)
    assert decoded == sum(counts.values())
    assert sum(1 for _ in read_bag(bag)) == decoded  # mcap + mcap_ros2 decode all of them too
    truth = [m.message.data for m in read_bag(bag, topics.GROUND_TRUTH.name)]
    last_step = int(truth[-1][topics.GT_STEP])
    # states t_0 .. t_N are published for N periods; every one is in the bag, none twice
    assert counts[topics.CUTTING_JOINTS.name] == counts[topics.GROUND_TRUTH.name] == last_step + 1
    assert [int(d[topics.GT_STEP]) for d in truth] == list(range(last_step + 1))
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


def test_graph_and_in_process_runner_agree(graph_run) -> None:
    out, config, _ = graph_run
    graph = json.loads((out / "summary.json").read_text())
    alone = InProcessCell(load_cell_parameters(config, 2)).run()
    assert [p["links_cut"] for p in graph["passages"]] == [p["links_cut"] for p in alone["passages"]]
    for g, a in zip(graph["passages"], alone["passages"]):
        for key in ("tracking_error_rms_m", "tracking_error_max_m", "pulling_force_mean_n", "t_start_s", "t_end_s"):
            assert g[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12), (g["passage"], key)
    assert graph["muscle_damage"] == alone["muscle_damage"]


def test_bad_parameter_stops_the_launcher_before_any_motion(tmp_path) -> None:
    config = edited_config(tmp_path, {"rate_hz: 30.0": "rate_hz: -30.0"})
    result = launcher(tmp_path / "run", "--params-file", str(config), "--domain", str(DOMAIN + 1), timeout=60)
    assert result.returncode == 2
    assert "camera.rate_hz" in result.stderr and "-30.0" in result.stderr and "[0.1, 1000]" in result.stderr
    assert not (tmp_path / "run" / "bag").exists()
