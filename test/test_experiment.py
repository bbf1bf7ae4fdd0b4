"""The paper's experiments end to end in one process (real PyBullet, real tissue, real control)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from arms_cell.experiment.runner import InProcessCell, load_cell_parameters
from arms_cell.resources import share_path

CONFIG = share_path("config", "cell.yaml")
WALL_KEYS = {"wall_time_s", "real_time_factor"}


@pytest.fixture(scope="module")
def experiment_2() -> dict:
    return InProcessCell(load_cell_parameters(CONFIG, 2)).run()


@pytest.mark.slow
def test_experiment_2_separates_the_muscles_without_damage(experiment_2) -> None:
    summary = experiment_2
    assert summary["outcome"] == "done" and summary["separated"]
    assert summary["links_cut"] == summary["links_total"] == 80
    assert summary["links_broken"] == 0
    assert summary["muscle_damage"] == 0
    assert [p["depth_m"] for p in summary["passages"]] == [0.35, 0.33, 0.31, 0.29, 0.27]
    assert sum(p["links_cut"] for p in summary["passages"]) == 80
    # kinematic safety: the knife stays above the table, no joint goes past its limit
    assert summary["knife_min_height_m"] >= 0.27
    assert summary["joint_limit_crossings"] == {"cutting_arm": 0, "pulling_arm": 0}


@pytest.mark.slow
def test_experiment_2_holds_the_pulling_force_in_steady_state(experiment_2) -> None:
    target = experiment_2["pulling_force_target_n"]
    assert target == 100.0
    assert experiment_2["pulling_force_steady_samples"] > 5000  # over 5 s of steady cutting
    assert abs(experiment_2["pulling_force_steady_mean_n"] - target) < 0.05 * target
    # the valley opens passage after passage (Fig. 9)
    opening = [p["pulling_y_displacement_m"] for p in experiment_2["passages"][:4]]
    assert all(d > 0 for d in opening) and opening == sorted(opening)


@pytest.mark.slow
def test_experiment_2_tracks_the_moving_guide_line_on_the_first_passages(experiment_2) -> None:
    first, second = experiment_2["passages"][:2]
    assert first["tracking_error_rms_m"] < 1e-3 and second["tracking_error_rms_m"] < 1e-3


@pytest.mark.slow
def test_same_config_same_summary() -> None:
    params = load_cell_parameters(CONFIG, 2)
    params["run.max_sim_time"] = 2.5
    runs = [InProcessCell(params).run() for _ in range(2)]
    for run in runs:
        for key in WALL_KEYS:
            run.pop(key)
    assert runs[0] == runs[1]
    assert runs[0]["passages"], "the first passage should have started within 2.5 s"


@pytest.mark.integration
def test_experiment_cli_writes_the_summary(tmp_path) -> None:
    params = tmp_path / "short.yaml"
    params.write_text(CONFIG.read_text().replace("max_sim_time: 90.0", "max_sim_time: 1.5"))
    result = subprocess.run(
        [sys.executable, "-m", "arms_cell.experiment.cli", "--experiment", "1", "--out", str(tmp_path / "out"),
         "--params-file", str(params)],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 1, result.stderr  # 1.5 s is not enough to separate
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["experiment"] == 1 and summary["online_correction"] is False
    assert summary["outcome"] == "timeout" and summary["sim_time_s"] == pytest.approx(1.5)
    speed = summary["real_time_factor"]  # reported, not judged here (benchmarks/ do that)
    assert np.isfinite(speed)


@pytest.mark.integration
def test_experiment_cli_rejects_a_bad_parameter(tmp_path) -> None:
    params = tmp_path / "bad.yaml"
    params.write_text(CONFIG.read_text().replace("desired_force: 100.0", "desired_force: -5.0"))
    result = subprocess.run(
        [sys.executable, "-m", "arms_cell.experiment.cli", "--out", str(tmp_path / "o"), "--params-file", str(params)],
        capture_output=True, text=True, timeout=60,
    )
    assert result.returncode == 2
    assert "pulling_controller.desired_force" in result.stderr and "-5.0" in result.stderr
    assert "[0, 300]" in result.stderr
    assert not (tmp_path / "o" / "summary.json").exists()
