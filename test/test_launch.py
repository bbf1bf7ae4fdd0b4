"""The launcher: how a run ends, what it exits with, and what it leaves open."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from arms_cell import launch
from arms_cell.config import CellParams
from arms_cell.exit_codes import ExitCode


def test_node_parameters_give_every_node_the_whole_run(tmp_path: Path) -> None:
    from arms_cell.config import load_cell_params

    params = load_cell_params(assignments=["pulling_controller.desired_force=60"], experiment=1)
    path = launch.node_parameters(params, tmp_path)
    again = load_cell_params([path])
    assert again.pulling_controller.desired_force == 60.0 and again.experiment == 1
    assert again.recorder.output == str(tmp_path / "bag") and "recorder" in again.lockstep.wait_for_nodes
    assert "use_sim_time: true" in path.read_text()


@pytest.mark.integration
def test_stopping_the_nodes_closes_their_logs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(launch, "node_command", lambda name, params_file: [sys.executable, "-c",
                                                                           "import time; time.sleep(60)"])
    args = argparse.Namespace(out=tmp_path, domain=None)
    (tmp_path / "logs").mkdir()
    launcher = launch.Launcher(args)
    nodes = [launcher.start(name, tmp_path / "params.yaml") for name in ("vision", "supervisor")]
    launcher.stop()
    assert all(node.process.returncode is not None for node in nodes)
    assert all(node.log_file.closed for node in nodes)


@pytest.mark.integration
def test_a_failed_run_exits_1_with_its_reason(tmp_path: Path) -> None:
    """A guide line must come within 10 ms of sim time: sooner or later one does not, and the
    supervisor fails the run."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["cell", "--out", str(tmp_path / "run"), "--domain", "74",
                             "--set", "supervisor.acquire_timeout=0.01"],
                            capture_output=True, text=True, timeout=300, env=env)
    assert result.returncode == ExitCode.NOT_SEPARATED, result.stdout[-2000:] + result.stderr[-2000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["outcome"] == "failed" and not summary["separated"]
    assert "no guide line" in summary["failure"]
    assert summary["params_set"] == ["supervisor.acquire_timeout=0.01"]
    assert summary["sim_time_s"] < CellParams().run.max_sim_time
