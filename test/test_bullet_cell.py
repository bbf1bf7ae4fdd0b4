"""The cell on PyBullet's soft bodies (``tissue.backend: pybullet``), coarse mesh, one passage.

The same configuration runs in one process (``experiment``) and as the node graph (``cell``,
its own ROS domain): both reach the end of the first passage, and they agree.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cell_config import QUICK_MOVES, overlay

# Both runs are processes (the in-process runner's CLI, and the launcher's node graph).
pytestmark = pytest.mark.integration

DOMAIN = 74
ONE_COARSE_PASSAGE = {
    **QUICK_MOVES,
    "tissue.backend": "pybullet",
    "tissue.mesh.nodes_x": 8, "tissue.mesh.nodes_y": 4, "tissue.mesh.nodes_z": 3,
    "tissue.attachment.radius": 0.04,  # the coarse mesh has no muscle-B node within 25 mm of the grip
    "supervisor.max_passages": 1,
    "tissue.pybullet.settle_time": 0.3,
}
TOP_LINKS = 8  # nodes_x links on the top level


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, dict]]:
    base = tmp_path_factory.mktemp("bullet")
    config = overlay(base, ONE_COARSE_PASSAGE)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    commands = {
        "experiment": [sys.executable, "-m", "arms_cell.experiment"],
        "cell": ["cell", "--domain", str(DOMAIN)],
    }
    results = {}
    for name, command in commands.items():
        out = base / name
        result = subprocess.run([*command, "--experiment", "2", "--out", str(out), "--params-file", str(config)],
                                capture_output=True, text=True, timeout=900, env=env)
        summary_file = Path(out) / "summary.json"
        results[name] = (result, json.loads(summary_file.read_text()) if summary_file.exists() else {})
    return results


@pytest.mark.parametrize("runner", ["experiment", "cell"])
def test_one_passage_runs_to_its_end_on_pybullet_soft_bodies(runs, runner) -> None:
    result, summary = runs[runner]
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]  # 1 passage: not separated
    assert summary["outcome"] == "failed" and "after 1 passages" in summary["failure"]
    (passage,) = summary["passages"]
    assert passage["depth_m"] == 0.35 and passage["links_cut"] == TOP_LINKS
    assert summary["links_broken"] == 0 and summary["muscle_damage"] == 0
    assert passage["tracking_error_rms_m"] < 5e-3
    assert summary["pulling_force_steady_mean_n"] == pytest.approx(100.0, rel=0.05)


def test_graph_and_in_process_runner_agree_on_pybullet(runs) -> None:
    alone, graph = runs["experiment"][1], runs["cell"][1]
    assert graph["graph"]
    for key in ("tracking_error_rms_m", "pulling_force_mean_n", "t_start_s", "t_end_s", "links_cut"):
        assert graph["passages"][0][key] == pytest.approx(alone["passages"][0][key], rel=1e-9, abs=1e-12), key
