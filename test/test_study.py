"""Studies, the pure part: SPEC parsing and validation, the runs' plan and keys, the table,
the report, the progress line, and the refusals that happen before Ray starts."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
import yaml

from arms_cell.config.cell import load_cell_params
from arms_cell.config.files import write_parameter_file
from arms_cell.errors import ConfigError
from arms_cell.exit_codes import ExitCode
from arms_cell.study import cli
from arms_cell.study.outcome import RunStatus, outcome
from arms_cell.study.plan import plan_runs, run_key
from arms_cell.study.progress import Progress, duration
from arms_cell.study.report import success_table, write_report
from arms_cell.study.results import finished_records, row, save_result, write_table
from arms_cell.study.spec import StudySpecError, load_study, parse_study
from cell_config import spec_of

YOUNG, FORCE, SEED = "tissue.material.young_modulus", "pulling_controller.desired_force", "camera.seed"


def test_a_grid_is_every_combination_in_order_with_the_set_values_everywhere(tmp_path) -> None:
    spec = load_study(spec_of({"experiments": [1, 2], "set": {"run.max_sim_time": 0.5},
                               "grid": {YOUNG: ["2.5e4", 5e4], FORCE: [60, 100, 140]}}, tmp_path))
    plans = plan_runs(spec)
    assert len(plans) == 2 * 2 * 3 and [p.index for p in plans] == list(range(12))
    assert plans[0].factors == {"experiment": 1, YOUNG: 25000.0, FORCE: 60}
    assert plans[-1].factors == {"experiment": 2, YOUNG: 50000.0, FORCE: 140}
    assert all(p.values["run.max_sim_time"] == 0.5 for p in plans)
    assert [p.values["cutting_controller.online_correction"] for p in (plans[0], plans[-1])] == [False, True]
    assert len({p.key for p in plans}) == 12


def test_random_samples_are_seeded_within_bounds_and_crossed_with_the_grid(tmp_path) -> None:
    document = {"grid": {FORCE: [60, 100]},
                "random": {"samples": 5, "seed": 11, "factors": {SEED: {"integers": [0, 999]},
                                                                  YOUNG: {"log_uniform": [2.5e4, 1e5]},
                                                                  "tissue.backend": {"choice": ["lattice"]}}}}
    plans = plan_runs(load_study(spec_of(document, tmp_path)))
    again = plan_runs(load_study(spec_of(document, tmp_path)))
    assert len(plans) == 10 and [p.factors for p in plans] == [p.factors for p in again]
    assert [p.factors[SEED] for p in plans[:5]] == [p.factors[SEED] for p in plans[5:]]  # same samples per point
    assert all(0 <= p.factors[SEED] <= 999 and 2.5e4 <= p.factors[YOUNG] <= 1e5 for p in plans)
    other = plan_runs(load_study(spec_of({**document, "random": {**document["random"], "seed": 12}}, tmp_path)))
    assert [p.factors[SEED] for p in other] != [p.factors[SEED] for p in plans]


def test_a_runs_key_hashes_its_resolved_parameters_experiment_and_runner(tmp_path) -> None:
    explicit = plan_runs(parse_study({"grid": {YOUNG: [5e4, 6e4]}}, "s", tmp_path))
    default = plan_runs(parse_study({"set": {"run.max_sim_time": 90}}, "s", tmp_path))
    assert explicit[0].key == default[0].key  # 5e4 and 90 s are the defaults: the same run
    assert explicit[0].key == run_key(load_cell_params(experiment=2).values(), 2, "process")
    assert plan_runs(parse_study({}, "s", tmp_path), "graph")[0].key != explicit[0].key
    assert plan_runs(parse_study({"experiments": [1]}, "s", tmp_path))[0].key != explicit[0].key
    base = write_parameter_file(tmp_path / "base.yaml", {FORCE: 80.0})
    based = plan_runs(parse_study({"base": "base.yaml"}, "s", tmp_path))[0]
    assert based.values[FORCE] == 80.0 and based.key != explicit[0].key
    merged = plan_runs(parse_study({"grid": {FORCE: [80, 100]}, "base": str(base)}, "s", tmp_path))
    assert len(merged) == 2


@pytest.mark.parametrize(("document", "key"), [
    ({"grids": {}}, "grids"),
    ({"experiments": [3]}, "experiments"),
    ({"grid": {YOUNG: 5e4}}, f"grid.{YOUNG}"),
    ({"grid": {YOUNG: [5e4, 5e4]}}, f"grid.{YOUNG}"),
    ({"grid": {"cutting_controller.online_correction": [True, False]}}, "grid.cutting_controller.online_correction"),
    ({"set": {YOUNG: 6e4}, "grid": {YOUNG: [5e4]}}, f"set.{YOUNG}"),
    ({"random": {"samples": 0, "factors": {SEED: {"integers": [0, 3]}}}}, "random.samples"),
    ({"random": {"samples": 2, "factors": {SEED: {"normal": [0, 3]}}}}, f"random.factors.{SEED}"),
    ({"random": {"samples": 2, "factors": {SEED: {"integers": [3, 0]}}}}, f"random.factors.{SEED}.integers"),
    ({"random": {"samples": 2, "factors": {YOUNG: {"log_uniform": [0, 1]}}}}, f"random.factors.{YOUNG}.log_uniform"),
    ({"base": "missing.yaml"}, "base"),
    ({"timeout_s": 0}, "timeout_s"),
])
def test_a_malformed_spec_is_refused_naming_its_key(document, key, tmp_path) -> None:
    with pytest.raises(StudySpecError) as refused:
        load_study(spec_of(document, tmp_path))
    assert refused.value.key == key and f"'{key}'" in str(refused.value)


@pytest.mark.parametrize(("layer", "name", "value"), [
    ("grid", "tissue.material.young_modulu", [5e4]),  # no such parameter
    ("grid", YOUNG, [5e4, -1]),  # out of range
    ("set", "tissue.backend", "fem"),  # not a choice
])
def test_a_bad_parameter_is_refused_with_the_cells_own_message(layer, name, value, tmp_path) -> None:
    path = spec_of({layer: {name: value}}, tmp_path)
    with pytest.raises(ConfigError) as refused:
        plan_runs(load_study(path))
    bad = value[-1] if isinstance(value, list) else value
    with pytest.raises(ConfigError) as cell:
        load_cell_params([], [f"{name}={json.dumps(bad)}"])
    assert (refused.value.name, refused.value.value, refused.value.allowed) == (
        cell.value.name, cell.value.value, cell.value.allowed)
    assert refused.value.source == f"{path} {layer}"


def test_a_bad_spec_exits_2_before_ray_starts(tmp_path, monkeypatch, capsys) -> None:
    def no_ray(*args) -> None:
        raise AssertionError("Ray was started")

    monkeypatch.setattr(cli, "RaySession", no_ray)
    path = spec_of({"grid": {YOUNG: [5e4, -3]}}, tmp_path)
    assert cli.main([str(path), "--out", str(tmp_path / "out")]) == ExitCode.BAD_CONFIGURATION
    error = capsys.readouterr().err
    assert f"parameter '{YOUNG}' in {path} grid = -3" in error and not (tmp_path / "out").exists()
    assert cli.main([str(spec_of({"gird": {}}, tmp_path)), "--out", str(tmp_path / "out")]) == 2
    assert "'gird'" in capsys.readouterr().err


SUMMARY = {"outcome": "separated", "separated": True, "links_cut": 80, "links_total": 80, "links_broken": 0,
           "muscle_damage": 1, "muscle_damage_max_depth_m": 0.0024, "pulling_force_steady_mean_n": 99.6,
           "pulling_force_steady_std_n": 0.6, "sim_time_s": 33.0, "wall_time_s": 30.0,
           "passages": [{"passage": k, "links_cut": 16, "tracking_error_rms_m": 0.0008 * k, "tracking_error_max_m": 0.002,
                         "pulling_force_mean_n": 99.0, "pulling_force_std_n": 1.0} for k in (1, 2)]}


def finished_study(tmp_path: Path) -> tuple[Path, list]:
    """A 2 x 2 study whose runs are recorded as if run: one separated, one not, one timeout, one error."""
    plans = plan_runs(parse_study({"grid": {YOUNG: [4e4, 6e4], FORCE: [60, 140]}}, "s.yaml", tmp_path))
    out = tmp_path / "out"
    results = [outcome(RunStatus.SEPARATED, 0, SUMMARY, "", 30.0),
               outcome(RunStatus.NOT_SEPARATED, 1, {**SUMMARY, "separated": False, "passages": SUMMARY["passages"][:1]},
                       "", 31.0),
               outcome(RunStatus.TIMEOUT, None, None, "no end after 5 s of wall time", 5.0),
               outcome(RunStatus.ERROR, None, None, "Traceback ...\nTissueDivergedError: diverged", 1.0)]
    for plan, result in zip(plans, results):
        save_result(out, plan, result)
    return out, plans


def test_rows_and_table_carry_factors_outcome_and_metrics(tmp_path) -> None:
    out, plans = finished_study(tmp_path)
    records = finished_records(out, plans)
    assert set(records) == {p.key for p in plans}
    rows = [row(records[p.key], json.loads((out / "runs" / p.key / "summary.json").read_text())
                if (out / "runs" / p.key / "summary.json").exists() else None) for p in plans]
    assert rows[0][YOUNG] == 4e4 and rows[0]["p2_rms_mm"] == pytest.approx(1.6) and rows[0]["exit_status"] == 0
    assert rows[0]["damage_max_depth_mm"] == pytest.approx(2.4) and not rows[0]["failed"]
    assert rows[3]["failed"] and rows[3]["error"] == "TissueDivergedError: diverged" and "links_cut" not in rows[3]
    table = list(csv.DictReader(open(write_table(rows, tmp_path / "t.csv"))))
    assert [r["status"] for r in table] == ["separated", "not separated", "timeout", "error"]
    assert table[1]["p2_rms_mm"] == "" and table[2]["links_cut"] == "" and list(table[0])[-1] == "p2_force_std_n"


def test_the_report_gives_success_rates_failures_and_a_plot_per_factor(tmp_path) -> None:
    out, plans = finished_study(tmp_path)
    rows, table = cli.write_outputs(parse_study({"grid": {YOUNG: [4e4, 6e4], FORCE: [60, 140]}}, "s.yaml", tmp_path),
                                    plans, out, "sweep s.yaml --out out")
    report = (out / "report.md").read_text()
    assert "| all runs | 4 | 1 | 1 | 2 | 25 % |" in report
    assert "| 40000 | 2 | 1 | 1 | 0 | 50 % |" in report and "| 60000 | 2 | 0 | 0 | 2 | 0 % |" in report
    assert "TissueDivergedError: diverged" in report and "no end after 5 s" in report
    for factor in (YOUNG, FORCE):
        assert (out / "plots" / f"{factor}.png").stat().st_size > 10_000
        assert f"](plots/{factor}.png)" in report
    assert table == out / "results.csv" and len(rows) == 4
    assert success_table(rows, FORCE).splitlines()[2].startswith("| 60 | 2 |")


def test_write_report_with_no_finished_run_draws_nothing(tmp_path) -> None:
    rows = [{"key": "k", "status": "error", "failed": True, "error": "boom", YOUNG: 5e4}]
    write_report(rows, [YOUNG], tmp_path, "t")
    assert "| all runs | 1 | 0 | 0 | 1 | 0 % |" in (tmp_path / "report.md").read_text()
    assert not (tmp_path / "plots").exists()


def test_a_rerun_with_every_run_recorded_starts_no_ray(tmp_path, monkeypatch, capsys) -> None:
    out, plans = finished_study(tmp_path)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"grid": {YOUNG: [4e4, 6e4], FORCE: [60, 140]}}))

    def no_ray(*args) -> None:
        raise AssertionError("Ray was started")

    monkeypatch.setattr(cli, "RaySession", no_ray)
    assert cli.main([str(tmp_path / "s.yaml"), "--out", str(out)]) == ExitCode.SOME_RUNS_FAILED
    assert "4 runs, 4 already finished" in capsys.readouterr().err
    assert len(json.loads((out / "plan.json").read_text())) == 4


def test_the_progress_line_counts_and_estimates(tmp_path) -> None:
    now = [0.0]
    stream = io.StringIO()
    progress = Progress(4, stream, clock=lambda: now[0])
    progress.update(running=2)
    assert "0/4 done, 0 failed, 2 running" in progress.line() and progress.line().endswith("ETA -")
    now[0] = 60.0
    progress.update(done=1, failed=1, running=-1)
    assert "1/4 done, 1 failed, 1 running, 1m00s elapsed, ETA 3m00s" in stream.getvalue().splitlines()[-1]
    assert (duration(7), duration(125), duration(3725)) == ("7s", "2m05s", "1h02m")
