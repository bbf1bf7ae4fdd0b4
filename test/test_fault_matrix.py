"""The fault matrix: each node of the cell killed (SIGKILL), stopped beyond the lockstep
timeout (SIGSTOP) and terminated (SIGTERM) mid-run, each a whole cell of real processes.

Every row must end the same way: the culprit named on stderr and in summary.json (outcome
"failed"), exit code 3, no process of the cell left, the arms held by the sim's brake (joint
speeds below 1e-3 rad/s; but for the sim's own SIGKILL: the arms are the sim's), and a bag that
three independent readers open (after ``bag repair`` where the recorder died), holding every
period from the start up to the fault, each once, and the sim's final one where the sim and the
recorder lived to the end.

With ``ARMS_CELL_FAULT_RECORD=FILE`` set, each row that passes appends its figures to FILE as a
JSON line (`make docs-faults` writes docs/data/faults.jsonl so, for the guide's fault table).
"""

from __future__ import annotations

import ast
import json
import os
import re
import signal
import struct
import time
from pathlib import Path

import pytest
from mcap.exceptions import McapError
from mcap.stream_reader import StreamReader

from arms_cell.bag import read_bag
from arms_cell.interfaces import topics
from cell_config import QUICK_MOVES, overlay
from cell_runs import (count_with_three_readers, ground_truth_steps, mcap_file, node_pid, periods_written, processes_of, repair, start_cell,
                       wait_for_log)
from waiting import wait_until

#: A short lockstep timeout (the STOP rows wait it out) and a run that would end soon anyway.
MATRIX = dict(QUICK_MOVES, **{"lockstep.timeout": 3.0, "run.max_sim_time": 4.0})
RECORD_ENV = "ARMS_CELL_FAULT_RECORD"
#: The rows run one after another; each leaves no process behind, so they share a domain.
DOMAIN, CAMERA_DOMAIN = 100, 101
GEOMETRIC_NODES = ("sim", "vision", "cutting_controller", "pulling_controller", "supervisor", "recorder")
SIGNALS = (signal.SIGKILL, signal.SIGSTOP, signal.SIGTERM)
ROWS = [(node, signum) for node in (*GEOMETRIC_NODES, "camera_controller") for signum in SIGNALS]


def culprit(node: str, signum: signal.Signals) -> str:
    """How the launcher names the node that failed."""
    if signum is signal.SIGSTOP:
        return f"stopped (SIGSTOP): {node}"
    return f"node '{node}' ended with exit code {-9 if signum is signal.SIGKILL else ''}"


def held_speeds(sim_log: str) -> dict[str, float]:
    """The joint speeds (rad/s) the sim logged once it held the arms."""
    found = re.search(r"arms held at step \d+; joint speeds \(rad/s\) (\{.*\})", sim_log)
    assert found, sim_log[-3000:]
    return ast.literal_eval(found.group(1))


@pytest.mark.integration
@pytest.mark.parametrize("node, signum", ROWS, ids=[f"{node}-{signum.name}" for node, signum in ROWS])
def test_a_node_killed_stopped_or_terminated_is_named_the_arms_held_nothing_left_and_the_bag_whole(
        tmp_path: Path, node: str, signum: signal.Signals) -> None:
    out = tmp_path / "run"
    camera = node == "camera_controller"
    values = dict(MATRIX, **{"vision.source": "camera"}) if camera else MATRIX
    launcher = start_cell(out, overlay(tmp_path, values), CAMERA_DOMAIN if camera else DOMAIN)
    try:
        wait_for_log(out / "logs" / "supervisor.log", "approach, passage 1")
        # the recorder has finished a chunk (at most recorder.flush_period after the start): what
        # it wrote is what a repair recovers after its SIGKILL
        wait_until(lambda: periods_written(out / "bag") > 0, 60, "the bag's first periods")
        os.kill(node_pid(out, node), signum)
        signalled = time.monotonic()
        _, stderr = launcher.communicate(timeout=180)
        ended = time.monotonic()
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.communicate()
    assert launcher.returncode == 3, stderr
    assert culprit(node, signum) in stderr, stderr
    assert not processes_of(out), processes_of(out)

    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "failed" and culprit(node, signum) in summary["failure"], summary

    sim_log = (out / "logs" / "sim.log").read_text(errors="replace")
    sim_killed = node == "sim" and signum is signal.SIGKILL
    held = None if sim_killed else max(held_speeds(sim_log).values())
    assert held is None or held < 1e-3

    bag = out / "bag"
    if node == "recorder" and signum is signal.SIGKILL:  # no reader but ours gets past its cut chunk
        with open(mcap_file(bag), "rb") as stream, pytest.raises((McapError, struct.error)):
            for _ in StreamReader(stream, validate_crcs=True).records:
                pass
        assert "was damaged" in repair(bag, tmp_path / "repaired")
        bag = tmp_path / "repaired"
    assert count_with_three_readers(bag) > 0
    steps = ground_truth_steps(bag)
    assert steps and steps == list(range(len(steps)))  # every period from the start, each once
    if node != "recorder" and not sim_killed:  # the bag holds the sim's final period
        assert summary["steps"] == summary["sim_steps"] == steps[-1], summary
        for arm in ("cutting_arm", "pulling_arm"):
            last = [m.message for m in read_bag(bag, topics.ARM_JOINTS[arm].name)][-1]
            assert max(abs(v) for v in last.velocity) < 1e-3, arm
    record_row({"node": node, "signal": signum.name, "exit_code": launcher.returncode,
                "failure": summary["failure"], "seconds_to_exit": round(ended - signalled, 1),
                "held_speed_rad_s": held, "periods_in_bag": len(steps), "sim_steps": summary["sim_steps"],
                "repaired": bag != out / "bag"})


def record_row(row: dict) -> None:
    """Append the row's figures to $ARMS_CELL_FAULT_RECORD, if set."""
    path = os.environ.get(RECORD_ENV)
    if path:
        with open(path, "a") as stream:
            stream.write(json.dumps(row) + "\n")
