"""Whole-cell runs for the fault tests: start a launcher, wait for a node's log, find the cell's
processes, and open its bag with three independent readers."""

from __future__ import annotations

import subprocess
import warnings
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap_ros2.reader import read_ros2_messages

from arms_cell.bag import BagError, read_bag
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from waiting import wait_until


def start_cell(out: Path, config: Path, domain: int, experiment: int = 2, **popen: Any) -> subprocess.Popen:
    """``cell`` writing ``out`` (``popen``: more of subprocess.Popen's arguments)."""
    return subprocess.Popen(["cell", "--experiment", str(experiment), "--out", str(out), "--params-file", str(config),
                             "--domain", str(domain)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **popen)


def wait_for_log(path: Path, text: str, timeout: float = 120.0) -> None:
    wait_until(lambda: path.exists() and text in path.read_text(errors="replace"), timeout,
               f"'{text}' in {path}", interval=0.05)


def processes_of(out: Path) -> list[str]:
    """The processes whose command line names ``out`` (the launcher and every node: their
    parameter file is in it), as pgrep's 'pid command' lines."""
    found = subprocess.run(["pgrep", "-af", str(out)], capture_output=True, text=True).stdout
    return [line for line in found.splitlines() if "pgrep" not in line]


def node_pid(out: Path, node: str) -> int:
    """The pid of ``node``'s own process (the installed executable) in the cell writing ``out``."""
    victims = [line for line in processes_of(out) if f"lib/arms_cell/{node} " in line]
    assert len(victims) == 1, processes_of(out)
    return int(victims[0].split()[0])


def periods_written(bag: Path) -> int:
    """The ground truths a running recorder has written to ``bag`` so far (its finished chunks)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sum(1 for _ in read_bag(bag, topics.GROUND_TRUTH.name, allow_truncated=True))
    except (BagError, OSError, StopIteration):
        return 0


def ground_truth_steps(bag: Path, dt: float = 1e-3) -> list[int]:
    """The step of each ground truth in ``bag``, in the order written (dt: the run's period, s)."""
    return [step_of_stamp(m.message.header.stamp, dt) for m in read_bag(bag, topics.GROUND_TRUTH.name)]


def mcap_file(bag: Path) -> Path:
    return next(bag.glob("*.mcap"))


def count_with_three_readers(bag: Path) -> int:
    """The bag's message count, the same by rosbags (each message deserialized), mcap_ros2 and
    mcap's own stream reader (CRCs checked), in an indexed file (its summary read)."""
    from rosbags.highlevel import AnyReader

    with open(mcap_file(bag), "rb") as stream:
        assert make_reader(stream).get_summary() is not None, "the bag is not indexed"
    with AnyReader([bag]) as reader:
        by_rosbags = sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype) is not None)
    by_mcap_ros2 = sum(1 for _ in read_ros2_messages(str(mcap_file(bag))))
    with open(mcap_file(bag), "rb") as stream:
        by_stream = sum(1 for record in StreamReader(stream, validate_crcs=True).records
                        if type(record).__name__ == "Message")
    assert by_rosbags == by_mcap_ros2 == by_stream, (by_rosbags, by_mcap_ros2, by_stream)
    return by_rosbags


def repair(bag: Path, out: Path) -> str:
    """``bag repair BAG --out OUT``: its report line (it must succeed)."""
    result = subprocess.run(["bag", "repair", str(bag), "--out", str(out)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout
