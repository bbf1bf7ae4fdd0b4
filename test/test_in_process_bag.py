"""The bag of ``experiment`` against the bag of ``cell`` for the same short run: the same topics,
types and QoS, and on every topic the same messages (serialized bytes), stamps and log times.

Both commands run as processes on the same parameters (experiment 2, 0.3 s of sim time); the
bags are read with mcap and decoded with rosbags, independently of arms_cell's own reader.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any, NamedTuple

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from arms_cell.bag.cdr import leads_with_time
from arms_cell.cell.bag_summary import summary_from_bag
from arms_cell.config import load_cell_params
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import ns_of_stamp, step_of_stamp
from arms_cell.nodes.base import message_class
from cell_config import cell_result
from own_types import typestore
from test_graph import launcher

pytestmark = pytest.mark.integration

DOMAIN = 76
DT = 1e-3
# The lockstep timeout only lets a loaded machine start the graph (it changes no message).
RUN = ["--experiment", "2", "--set", "run.max_sim_time=0.3", "--set", "lockstep.timeout=60"]
#: The nodes' answers to a state: the graph's nodes answer the state the run ends at too.
ANSWERS = {topics.CUTTING_COMMAND.name, topics.PULLING_COMMAND.name, topics.CAMERA_COMMAND.name,
           topics.TRACKING_ERROR.name, topics.DESIRED_PATH.name, topics.DESIRED_PATH_MARKER.name,
           topics.SEGMENT.name, topics.SUPERVISOR_STATE.name, topics.GUIDE_LINE.name, topics.GUIDE_LINE_MARKER.name}
#: The only value the two bags may differ in: the sim's real-time factor on /sim/status.
WALL_VALUES = {"real_time_factor"}
STORE = typestore()


class Recorded(NamedTuple):
    log_time: int  # ns
    data: bytes  # CDR
    msg_type: str


class Bag(NamedTuple):
    directory: Path
    messages: dict[str, list[Recorded]]  # by topic, in the file's order (each topic's publication order)
    channels: dict[str, tuple[str, str, dict[str, str]]]  # topic -> schema name, schema text, metadata


def load(directory: Path) -> Bag:
    messages: dict[str, list[Recorded]] = defaultdict(list)
    channels = {}
    with open(next(directory.glob("*.mcap")), "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            channels[channel.topic] = (schema.name, schema.data.decode(), dict(channel.metadata))
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            messages[channel.topic].append(Recorded(message.log_time, bytes(message.data), schema.name))
    return Bag(directory, dict(messages), channels)


def decoded(record: Recorded) -> Any:
    return STORE.deserialize_cdr(record.data, record.msg_type)


def answered_step(record: Recorded) -> int:
    """The step of the state a node's answer answers (its stamp)."""
    return step_of_stamp(decoded(record).header.stamp, DT)


def same_bytes(alone: bytes, graph: bytes) -> bool:
    """Equal, but for the zero bytes (< 4) Fast DDS may add to the end of a datagram."""
    padding = len(graph) - len(alone)
    return 0 <= padding < 4 and graph == alone + bytes(padding)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("bags")
    graph = launcher(base / "graph", *RUN, "--domain", str(DOMAIN), timeout=600)
    alone = subprocess.run([sys.executable, "-m", "arms_cell.experiment", "--out", str(base / "alone"), *RUN],
                           capture_output=True, text=True, timeout=600)
    for result in (graph, alone):  # 0.3 s does not separate the muscles
        assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]
    return {"graph": base / "graph", "alone": base / "alone"}


@pytest.fixture(scope="module")
def bags(runs) -> dict[str, Bag]:
    return {name: load(out / "bag") for name, out in runs.items()}


def test_the_bags_have_the_same_topics_types_and_qos(bags) -> None:
    alone, graph = bags["alone"], bags["graph"]
    assert alone.channels == graph.channels
    assert set(alone.channels) == set(topics.TOPIC_TYPES)

    def described(bag: Bag) -> list[dict[str, Any]]:
        metadata = yaml.safe_load((bag.directory / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return [entry["topic_metadata"] for entry in metadata["topics_with_message_count"]]

    assert described(alone) == described(graph)


def test_every_message_is_the_graphs_with_its_stamp_and_log_time(bags) -> None:
    """Message for message on every topic: the same CDR bytes (so the same stamps and values),
    logged at the same time where the message carries its stamp; /sim/status differs only in
    its real-time factor. The graph's bag has more only where its nodes answered the last state."""
    alone, graph = bags["alone"], bags["graph"]
    last_step = answered_step(alone.messages[topics.GROUND_TRUTH.name][-1])
    assert last_step == 300
    compared = 0
    for topic, ours in alone.messages.items():
        theirs = graph.messages.get(topic, [])
        assert len(ours) <= len(theirs), topic
        stamped = leads_with_time(message_class(topics.TOPIC_TYPES[topic]))
        for index, (a, g) in enumerate(zip(ours, theirs)):
            where = f"{topic} message {index}"
            if topic == topics.SIM_STATUS.name:
                values = [{kv.key: kv.value for kv in decoded(r).status[0].values if kv.key not in WALL_VALUES}
                          for r in (a, g)]
                assert values[0] == values[1] and decoded(a).status[0].message == decoded(g).status[0].message, where
            else:
                assert same_bytes(a.data, g.data), where
            if stamped:
                assert a.log_time == g.log_time, where
            compared += 1
        extra = theirs[len(ours):]
        assert not extra or topic in ANSWERS, f"{topic}: {len(extra)} messages more in the graph's bag"
        assert all(answered_step(record) == last_step for record in extra), topic
    assert compared > 2000
    assert set(graph.messages) == set(alone.messages)


def test_per_period_messages_are_logged_at_their_stamps_and_tf_at_the_time_of_its_state(bags) -> None:
    for topic in (topics.GROUND_TRUTH.name, topics.SEGMENT.name):
        records = bags["alone"].messages[topic]
        assert records and [r.log_time for r in records] == [ns_of_stamp(decoded(r).header.stamp) for r in records]
    tf = bags["alone"].messages[topics.TF.name]
    assert tf and [r.log_time for r in tf] == [ns_of_stamp(decoded(r).transforms[0].header.stamp) for r in tf]


def test_independent_readers_decode_every_message_and_the_summary_is_the_runners(runs) -> None:
    bag = runs["alone"] / "bag"
    with AnyReader([bag]) as reader:
        count = sum(1 for connection, _, raw in reader.messages() if reader.deserialize(raw, connection.msgtype))
    assert count == sum(len(records) for records in load(bag).messages.values())
    written = json.loads((runs["alone"] / "summary.json").read_text())
    params = load_cell_params([runs["alone"] / "params.yaml"], node_name="experiment")
    from_bag = json.loads(json.dumps(summary_from_bag(bag, params)))
    assert cell_result(from_bag) == cell_result(written)
