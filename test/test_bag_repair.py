"""``bag repair``: a cut bag that mcap's own reader refuses becomes a complete, indexed bag that
mcap's stream reader, rosbags and mcap_ros2 read whole, with every message our reader recovers."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

from arms_cell.bag import BagWriter, load_metadata, read_bag
from arms_cell.bag.cdr import serialize
from arms_cell.bag.repair import main, repair_bag
from arms_cell.exit_codes import ExitCode

STEP = 1_000_000  # ns between two messages
PARAMS = "/**:\n  ros__parameters:\n    run:\n      max_sim_time: 1.0\n"

def recorded(directory: Path, count: int = 300) -> Path:
    """A bag like the recorder's: two topics with messages, one without, the run's parameters."""
    with BagWriter(directory, chunk_size=512, flush_period_s=None, custom_data={"arms_cell.params_yaml": PARAMS}) as bag:
        bag.add_topic("/joints", "sensor_msgs/msg/JointState", {"durability": "transient_local", "depth": 1000})
        bag.add_topic("/status", "diagnostic_msgs/msg/DiagnosticArray")
        bag.add_topic("/quiet", "sensor_msgs/msg/JointState")
        for i in range(count):
            bag.write("/joints", serialize(JointState(name=["j1"], position=[float(i)])), i * STEP)
            if i % 10 == 0:
                status = DiagnosticArray(status=[DiagnosticStatus(name="sim", message=f"step {i}")])
                bag.write("/status", serialize(status), i * STEP)
    return directory

def cut(bag: Path, fraction: float) -> Path:
    """The bag's file cut at ``fraction`` of its bytes, as a killed recorder leaves it."""
    path = next(bag.glob("*.mcap"))
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return bag

def stream_messages(bag: Path) -> list[tuple[int, int, bytes]]:
    """(channel id, log time, data) of every message, by mcap's stream reader (CRCs checked)."""
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        return [(r.channel_id, r.log_time, r.data) for r in StreamReader(stream, validate_crcs=True).records
                if type(r).__name__ == "Message"]

def test_a_cut_bag_is_repaired_into_one_every_reader_reads_whole(tmp_path) -> None:
    damaged = cut(recorded(tmp_path / "run"), 0.3)
    with pytest.raises((McapError, struct.error)):  # where the cut falls decides which
        stream_messages(damaged)  # what Foxglove, rosbags and mcap_ros2 meet
    with pytest.warns(UserWarning):
        ours = [(m.topic, m.log_time_ns) for m in read_bag(damaged, allow_truncated=True)]
    assert 0 < len(ours) < 330

    repaired = repair_bag(damaged, tmp_path / "repaired")
    out = tmp_path / "repaired"
    assert repaired.messages == len(ours) and repaired.last_log_time_ns == ours[-1][1]
    assert "messages recovered" in repaired.damage
    assert [(m.topic, m.log_time_ns) for m in read_bag(out)] == ours  # indexed now: no warning
    assert len(stream_messages(out)) == len(ours)
    with open(next(out.glob("*.mcap")), "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert sum(summary.statistics.channel_message_counts.values()) == len(ours)
    assert {c.topic for c in summary.channels.values()} == {"/joints", "/status", "/quiet"}
    with AnyReader([out]) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert len(decoded) == len(ours)
    assert len(list(read_ros2_messages(str(next(out.glob("*.mcap")))))) == len(ours)
    assert load_metadata(out)["custom_data"] == {"arms_cell.params_yaml": PARAMS}

def test_the_copy_keeps_each_topics_schema_type_hash_and_offered_qos(tmp_path) -> None:
    original = recorded(tmp_path / "run")
    repair_bag(original, tmp_path / "copy")
    channels = []
    for bag in (original, tmp_path / "copy"):
        with open(next(bag.glob("*.mcap")), "rb") as stream:
            summary = make_reader(stream).get_summary()
        channels.append({c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].data, c.metadata)
                         for c in summary.channels.values()})
    assert channels[0] == channels[1]

def test_an_intact_bag_is_copied_whole(tmp_path) -> None:
    original = recorded(tmp_path / "run")
    repaired = repair_bag(original, tmp_path / "copy")
    assert repaired.damage == "" and repaired.messages == 330
    assert stream_messages(tmp_path / "copy") == stream_messages(original)

def test_the_command_says_what_it_copied_and_refuses_an_existing_output(tmp_path, capsys) -> None:
    damaged = cut(recorded(tmp_path / "run"), 0.3)
    assert main(["repair", str(damaged), "--out", str(tmp_path / "fixed")]) == ExitCode.OK
    said = capsys.readouterr().out
    assert "was damaged" in said and f"copied into {tmp_path / 'fixed'}" in said
    assert main(["repair", str(damaged), "--out", str(tmp_path / "fixed")]) == ExitCode.BAD_CONFIGURATION
    assert "already holds a bag" in capsys.readouterr().err
