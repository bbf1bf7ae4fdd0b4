"""The bag's end on a loaded machine: with a CPU hog on each core, the recorder lags, yet the bag
it closes holds every period of the run, the sim's final one included (counted per topic)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest

from arms_cell.bag import read_bag
from arms_cell.config import load_cell_params
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from cell_config import QUICK_MOVES, overlay

pytestmark = pytest.mark.integration

DOMAIN = 64
SIM_TIME = 0.3  # s
HOG = "while True: pass"


@pytest.fixture
def hogs() -> Iterator[None]:
    """One busy process per core, for the test's duration."""
    processes = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(os.cpu_count() or 2)]
    try:
        yield
    finally:
        for process in processes:
            process.kill()
            process.wait()


def steps_on(bag: Path, topic: str, dt: float) -> Counter:
    """How many messages of each step ``topic`` holds."""
    return Counter(step_of_stamp(m.message.header.stamp, dt) for m in read_bag(bag, [topic]))


def test_the_bag_holds_every_period_to_the_sims_last_under_a_cpu_hog_on_every_core(tmp_path, hogs) -> None:
    config = overlay(tmp_path, {**QUICK_MOVES, "run.max_sim_time": SIM_TIME})
    out = tmp_path / "run"
    result = subprocess.run(["cell", "--out", str(out), "--experiment", "2", "--params-file", str(config),
                             "--domain", str(DOMAIN)], capture_output=True, text=True, timeout=600)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # not separated in 0.3 s
    summary = json.loads((out / "summary.json").read_text())
    dt = load_cell_params([config]).dt
    last = round(SIM_TIME / dt)
    assert summary["steps"] == summary["sim_steps"] == last
    # every state 0..last once on each per-period topic, and its answers: the sim's last state
    # is answered too (the controllers and the supervisor answer every state they get)
    every = Counter(range(last + 1))
    for topic in topics.PER_PERIOD_TOPICS:
        if topic is not topics.CAMERA_JOINTS and topic is not topics.CAMERA_COMMAND:
            assert steps_on(out / "bag", topic.name, dt) == every, topic.name
    assert "the bag holds the sim's final period" in (out / "logs" / "recorder.log").read_text()
