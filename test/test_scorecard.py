"""The scorecard: a SPEC's named cells, the standard set, the card's rows and the refusals of
``score``, with no cell run (the committed reference card is checked by test_docs)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from arms_cell.config.cell import load_cell_params
from arms_cell.exit_codes import ExitCode
from arms_cell.study import scorecard
from arms_cell.study.outcome import RunStatus, outcome
from arms_cell.study.plan import plan_runs
from arms_cell.study.results import save_result
from arms_cell.study.spec import CELL_FACTOR, StudySpecError, load_study
from cell_config import spec_of

YOUNG, FORCE = "tissue.material.young_modulus", "pulling_controller.desired_force"
REPO = Path(__file__).resolve().parents[1]


# -- named cells in a SPEC ------------------------------------------------------------------------

def test_named_cells_are_crossed_with_the_experiments_and_the_grid_in_order(tmp_path) -> None:
    spec = load_study(spec_of({"experiments": [1, 2], "set": {"camera.seed": 3},
                               "grid": {FORCE: [60, 140]},
                               "cells": {"default": {}, "soft": {YOUNG: "2.5e4"}}}, tmp_path))
    assert spec.factor_names == [FORCE, CELL_FACTOR]
    plans = plan_runs(spec)
    assert [(p.experiment, p.factors[FORCE], p.factors[CELL_FACTOR]) for p in plans] == [
        (e, f, c) for e in (1, 2) for f in (60, 140) for c in ("default", "soft")]
    for plan in plans:
        assert plan.values[YOUNG] == (25000 if plan.factors[CELL_FACTOR] == "soft" else 50000.0)
        assert plan.values["camera.seed"] == 3 and plan.values[FORCE] == plan.factors[FORCE]


@pytest.mark.parametrize(("document", "key"), [
    ({"cells": {}}, "cells"),
    ({"cells": ["default"]}, "cells"),
    ({"cells": {"two words": {}}}, "cells"),
    ({"cells": {"soft": {YOUNG: 2.5e4}}, "set": {YOUNG: 6e4}}, f"cells.soft.{YOUNG}"),
    ({"cells": {"soft": {YOUNG: 2.5e4}}, "grid": {YOUNG: [6e4]}}, f"cells.soft.{YOUNG}"),
    ({"cells": {"soft": {"cutting_controller.online_correction": False}}},
     "cells.soft.cutting_controller.online_correction"),
])
def test_a_malformed_cell_is_refused_naming_its_key(document, key, tmp_path) -> None:
    with pytest.raises(StudySpecError) as refused:
        load_study(spec_of(document, tmp_path))
    assert refused.value.key == key


def test_two_cells_with_the_same_parameters_are_refused(tmp_path) -> None:
    spec = load_study(spec_of({"cells": {"default": {}, "also_default": {YOUNG: 50000.0}}}, tmp_path))
    with pytest.raises(StudySpecError, match="the same cell as cells.default") as refused:
        plan_runs(spec)
    assert refused.value.key == "cells.also_default"


# -- the standard set ---------------------------------------------------------------------------

def test_each_standard_cell_changes_from_the_defaults_exactly_what_it_names() -> None:
    spec = scorecard.standard_set()
    plans = plan_runs(spec)
    assert len(plans) == len(spec.cells) >= 12 and spec.experiments == (2,)
    defaults = load_cell_params(experiment=2).values()
    for plan in plans:
        changed = {name for name, value in plan.values.items() if value != defaults[name]}
        assert changed == set(spec.cells[plan.factors[CELL_FACTOR]]), plan.factors
    assert {p.key for p in plans} == {p.key for p in plan_runs(spec, "process")}


def test_the_nodes_of_the_user_change_every_key_and_run_from_the_current_directory(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    mine = scorecard.standard_set(scorecard.node_options(["cutting_controller=python3 law.py"]))
    assert mine.directory == tmp_path and mine.nodes == {"cutting_controller": "python3 law.py"}
    ours = {p.key for p in plan_runs(scorecard.standard_set(), "graph")}
    theirs = plan_runs(mine, "graph")
    assert not ours & {p.key for p in theirs} and all(p.nodes == mine.nodes for p in theirs)


@pytest.mark.parametrize(("values", "match"), [
    (["cutting_controller"], "ROLE=COMMAND"),
    (["supervisor=a", "supervisor=b"], "supervisor is given twice"),
    (["recorder=python3 mine.py"], "a role is one of"),
    (["vision="], "a command line"),
])
def test_a_bad_node_option_is_refused_naming_it(values, match) -> None:
    with pytest.raises(StudySpecError, match=match):
        scorecard.node_options(values)


def test_score_refuses_a_node_of_yours_in_process_and_a_bad_role_before_ray(tmp_path, capsys) -> None:
    out = tmp_path / "card"
    assert scorecard.main(["--node", "cutting_controller=true", "--runner", "process", "--out", str(out)]) == \
        ExitCode.BAD_CONFIGURATION
    assert "runs only in the node graph" in capsys.readouterr().err
    assert scorecard.main(["--node", "knife=true", "--out", str(out)]) == ExitCode.BAD_CONFIGURATION
    assert "'nodes.knife' = 'true' is invalid" in capsys.readouterr().err
    assert not out.exists()


# -- the card ------------------------------------------------------------------------------------

def test_the_card_gives_each_cell_its_figures_or_how_its_run_ended(tmp_path) -> None:
    spec = scorecard.standard_set()
    plans = plan_runs(spec, "process")
    summary = json.loads((REPO / "docs/data/runs/exp2/summary.json").read_text())
    summary["torque_clamps"] = {"cutting_arm": 2, "pulling_arm": 1}
    save_result(tmp_path, plans[0], outcome(RunStatus.SEPARATED, 0, summary, "", 61.0))
    save_result(tmp_path, plans[1], outcome(RunStatus.TIMEOUT, None, None, "timed out", 1800.0))
    card = scorecard.write_card(spec, plans, tmp_path, "score --out x")
    rows = list(csv.reader(open(tmp_path / "scorecard.csv")))
    assert tuple(rows[0]) == scorecard.CARD_COLUMNS and len(rows) == 1 + len(plans)
    first = dict(zip(rows[0], rows[1]))
    rms = "/".join(f"{p['tracking_error_rms_m'] * 1e3:.2f}" for p in summary["passages"])
    assert (first["cell"], first["outcome"], first["RMS per passage (mm)"]) == ("default", "separated (5 passages)", rms)
    assert first["links cut per passage"] == "/".join(str(p["links_cut"]) for p in summary["passages"])
    assert (first["torque clamps"], first["joint-limit periods"]) == ("3", "0")
    assert first["wall time (s)"] == f"{summary['wall_time_s']:.0f}"
    assert rows[2][:3] == ["soft", "timeout", "—"] and rows[3][1] == "not run"
    assert "| default | separated (5 passages) |" in card.read_text()
    assert json.loads((tmp_path / "score.json").read_text()) == {"command": "score --out x", "nodes": {},
                                                                 "runner": "process"}
    replanned_spec, replanned = scorecard.planned_card(tmp_path)
    assert [p.key for p in replanned] == [p.key for p in plans] and replanned_spec.cells == spec.cells
