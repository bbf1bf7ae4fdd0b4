"""The paper's experiments end to end in one process (real PyBullet, real tissue, real control)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.config.files import write_parameter_file
from arms_cell.config.sim import LIVE_VIEWING

WALL_KEYS = {"wall_time_s", "real_time_factor"}


@pytest.fixture(scope="module")
def experiment_2_cell() -> InProcessCell:
    cell = InProcessCell(load_cell_params(experiment=2))
    cell.run()
    return cell


@pytest.fixture(scope="module")
def experiment_2(experiment_2_cell) -> dict:
    return experiment_2_cell.summary(wall_time=1.0)


@pytest.mark.slow
def test_experiment_2_separates_the_muscles_level_by_level(experiment_2, experiment_2_cell) -> None:
    """Five passages (Table II), passage k cutting the 16 links of level k, no muscle damage."""
    summary = experiment_2
    assert summary["outcome"] == "separated" and summary["separated"]
    assert summary["links_cut"] == summary["links_total"] == 80
    assert summary["links_broken"] == 0
    assert summary["muscle_damage"] == 0
    assert [p["depth_m"] for p in summary["passages"]] == [0.35, 0.33, 0.31, 0.29, 0.27]
    assert [p["links_cut"] for p in summary["passages"]] == [16] * 5
    scene = experiment_2_cell.scene
    top = scene.link_levels.max()
    assert all(top - scene.link_levels[e.link] == e.passage - 1 for e in scene.tissue.cut_events)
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


def assert_table_ii_claims(summary: dict) -> None:
    """The claims of Table II's five passages: RMS < 1 mm and max < 2 mm against the true
    valley, the pull at 100 ± 2 N with std ≤ 3 N while a link holds."""
    for passage in summary["passages"]:
        assert passage["tracking_error_rms_m"] < 1e-3 and passage["tracking_error_max_m"] < 2e-3, passage
        assert abs(passage["pulling_force_mean_n"] - 100.0) <= 2.0 and passage["pulling_force_std_n"] <= 3.0, passage


@pytest.mark.slow
def test_experiment_2_tracks_the_moving_guide_line_and_holds_the_pull_on_every_passage(experiment_2) -> None:
    assert_table_ii_claims(experiment_2)
    # the level cut seen on both sides of the cutting front and read at the knife: under half a
    # millimetre RMS on every passage (measured 0.17-0.23 mm on passages 1-4; passage 5, where the
    # last links hold little, 0.47 mm)
    assert all(p["tracking_error_rms_m"] < 0.5e-3 for p in experiment_2["passages"]), experiment_2["passages"]


@pytest.mark.slow
def test_the_claims_hold_at_the_configuration_for_watching_live() -> None:
    """At LIVE_VIEWING (the 5 ms cycle, the one-period command delay): five passages, 16 links
    each, no damage, and Table II's claims."""
    summary = InProcessCell(load_cell_params(assignments=LIVE_VIEWING, experiment=2)).run()
    assert summary["outcome"] == "separated" and summary["muscle_damage"] == 0
    assert [p["links_cut"] for p in summary["passages"]] == [16] * 5
    assert_table_ii_claims(summary)


@pytest.mark.slow
def test_experiment_1_is_clearly_worse_without_the_online_correction(experiment_2) -> None:
    """The paper's baseline (the line fitted at the end of each descent, not corrected) tracks
    worse than experiment 2 on every passage (measured: 2.2–5.8 times the RMS)."""
    experiment_1 = InProcessCell(load_cell_params(experiment=1)).run()
    assert experiment_1["outcome"] == "separated" and not experiment_1["online_correction"]
    assert len(experiment_1["passages"]) == len(experiment_2["passages"])
    for baseline, corrected in zip(experiment_1["passages"], experiment_2["passages"]):
        assert baseline["tracking_error_rms_m"] > 1.5 * corrected["tracking_error_rms_m"], (baseline, corrected)


@pytest.mark.slow
def test_with_the_camera_experiment_2_stays_under_a_millimetre_and_clearly_better_than_experiment_1() -> None:
    """With the guide line from the eye-in-hand camera's images, the correction that returns to
    the plan where the line is lost keeps experiment 2 under 1 mm RMS and 2 mm max on every passage
    (measured 0.42-0.69 mm, max 0.83-1.95 mm) and experiment 1 at least 1.3 times worse on every
    passage (measured 1.40-1.67 times the RMS)."""
    camera = ["vision.source=camera"]
    corrected = InProcessCell(load_cell_params(assignments=camera, experiment=2)).run()
    baseline = InProcessCell(load_cell_params(assignments=camera, experiment=1)).run()
    for summary in (corrected, baseline):
        assert summary["outcome"] == "separated" and summary["muscle_damage"] == 0, summary["outcome"]
        assert [p["links_cut"] for p in summary["passages"]] == [16] * 5
    assert all(p["tracking_error_rms_m"] < 1e-3 and p["tracking_error_max_m"] < 2e-3
               for p in corrected["passages"]), corrected["passages"]
    for without, with_correction in zip(baseline["passages"], corrected["passages"]):
        assert without["tracking_error_rms_m"] > 1.3 * with_correction["tracking_error_rms_m"], (without, with_correction)


@pytest.mark.slow
def test_cut_events_carry_the_passage_that_cut_them(experiment_2_cell) -> None:
    cuts = experiment_2_cell.scene.tissue.cut_events
    records = experiment_2_cell.supervisor.passages
    assert len(cuts) == 80
    for event in cuts:  # between the previous passage's end and this one's (a descent may cut)
        passage = records[event.passage - 1]
        previous_end = records[event.passage - 2].t_end if event.passage > 1 else 0.0
        assert passage.index == event.passage and previous_end < event.time <= passage.t_end + 0.1


@pytest.mark.slow
def test_same_config_same_summary() -> None:
    params = load_cell_params(assignments=["run.max_sim_time=2.5"], experiment=2)
    runs = [InProcessCell(params).run() for _ in range(2)]
    for run in runs:
        for key in WALL_KEYS:
            run.pop(key)
    assert runs[0] == runs[1]
    assert runs[0]["passages"], "the first passage should have started within 2.5 s"


@pytest.mark.integration
def test_experiment_cli_writes_the_summary(tmp_path) -> None:
    params = write_parameter_file(tmp_path / "short.yaml", {"run.max_sim_time": 1.5})  # one line changed
    result = subprocess.run(
        [sys.executable, "-m", "arms_cell.experiment", "--experiment", "1", "--out", str(tmp_path / "out"),
         "--params-file", str(params)],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 1, result.stderr  # 1.5 s is not enough to separate
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["experiment"] == 1 and summary["online_correction"] is False
    assert summary["outcome"] == "stopped at max_sim_time" and summary["sim_time_s"] == pytest.approx(1.5)
    speed = summary["real_time_factor"]  # reported, not judged here (benchmarks/ do that)
    assert np.isfinite(speed)


@pytest.mark.integration
@pytest.mark.parametrize("change, note", [
    ("tissue.material.young_modulus=1e5", "lattice 16 × 6 × 5: 3 substeps of 0.333 ms"),  # E doubled
    ("tissue.aponeurosis.stride_x=2", "lattice 16 × 6 × 5: 3 substeps"),  # a link at every second node
    ("tissue.geometry.surface_curvature=1.2", "lattice 17 × (7, 6) × 5: 3 substeps"),  # a mesh for the geometry
])
def test_experiment_runs_a_changed_tissue_with_the_substeps_and_mesh_it_needs(tmp_path, change, note) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "arms_cell.experiment", "--out", str(tmp_path / "out"), "--set", change,
         "--set", "run.max_sim_time=0.5"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stderr  # ran to run.max_sim_time, stably
    assert note in result.stdout, result.stdout
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "stopped at max_sim_time" and summary["params_set"] == [change, "run.max_sim_time=0.5"]


@pytest.mark.integration
def test_experiment_cli_rejects_a_bad_parameter(tmp_path) -> None:
    params = write_parameter_file(tmp_path / "bad.yaml", {"pulling_controller.desired_force": -5.0})
    result = subprocess.run(
        [sys.executable, "-m", "arms_cell.experiment", "--out", str(tmp_path / "o"), "--params-file", str(params)],
        capture_output=True, text=True, timeout=60,
    )
    assert result.returncode == 2
    assert "pulling_controller.desired_force" in result.stderr and "-5.0" in result.stderr
    assert "[0, 300]" in result.stderr
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.integration
def test_experiment_cli_keeps_an_earlier_run_unless_told_to_overwrite_it(tmp_path) -> None:
    out = tmp_path / "out"
    command = [sys.executable, "-m", "arms_cell.experiment", "--out", str(out), "--set", "run.max_sim_time=0.1"]
    assert subprocess.run(command, capture_output=True, text=True, timeout=120).returncode == 1
    first = (out / "summary.json").read_text()
    refused = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2
    assert f"{out} already holds a run (bag, summary.json)" in refused.stderr and "--overwrite" in refused.stderr
    assert (out / "summary.json").read_text() == first and (out / "bag" / "metadata.yaml").is_file()
    again = subprocess.run([*command, "--overwrite"], capture_output=True, text=True, timeout=120)
    assert again.returncode == 1, again.stderr
    assert (out / "bag" / "metadata.yaml").is_file()
