"""The error budget (arms_cell.cell.error_budget): the valley's midline, the figures of a term,
and the split of a real run's error into tracking and set point, and of the set point's into the
correction and the valley's offset from the plan, sample by sample."""

from __future__ import annotations

import numpy as np
import pytest

from arms_cell.cell.error_budget import TERMS, ErrorBudget, TermFigures, budget_table
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cell import load_cell_params
from arms_cell.sim.valley import midline_at


def test_the_midline_is_halfway_between_the_faces_and_undefined_off_them() -> None:
    face_a = np.array([[0.3, 0.20, 0.35], [0.1, 0.18, 0.35]])  # any order
    face_b = np.array([[0.1, 0.19, 0.35], [0.3, 0.23, 0.35]])
    assert midline_at(face_a, face_b, 0.2) == pytest.approx(0.5 * (0.19 + 0.21))
    assert midline_at(face_a, face_b, 0.05) is None and midline_at(face_a, face_b, 0.31) is None


def test_term_figures_are_rms_max_and_mean() -> None:
    figures = TermFigures.of([0.003, -0.004])
    assert (figures.samples, figures.max_abs, figures.mean) == (2, 0.004, pytest.approx(-0.0005))
    assert figures.rms == pytest.approx(np.sqrt(12.5e-6))
    assert TermFigures.of([]).samples == 0 and np.isnan(TermFigures.of([]).rms)


@pytest.fixture(scope="module")
def first_cut() -> tuple[dict, dict]:
    """The figures of a run to the middle of passage 1's cut, and its summary."""
    cell = InProcessCell(load_cell_params(assignments=["run.max_sim_time=3.0"], experiment=2))
    budget = cell.observer = ErrorBudget()
    summary = cell.run()
    return budget.figures(), summary


def test_the_error_is_the_tracking_plus_the_set_points_error(first_cut) -> None:
    figures, summary = first_cut
    terms = figures[1]
    assert set(figures) == {1} and terms["error"].samples > 500
    assert terms["tracking"].samples == terms["set_point"].samples == terms["error"].samples
    assert terms["error"].mean == pytest.approx(terms["tracking"].mean + terms["set_point"].mean, abs=1e-12)
    # the set point misses of the valley's offset from the plan what the correction does not shift it by
    assert terms["correction"].samples == terms["offset"].samples == terms["error"].samples
    assert terms["set_point"].mean == pytest.approx(terms["correction"].mean - terms["offset"].mean, abs=1e-12)
    assert terms["offset"].max_abs > 1e-4  # the valley has moved from the planned line: the split is not trivial
    # the summary's error is the same y difference over √(1 + slope²), on the cut phase's periods
    assert terms["error"].rms == pytest.approx(summary["passages"][0]["tracking_error_rms_m"], rel=0.05)


def test_the_table_has_a_row_per_passage_and_a_column_per_term(first_cut) -> None:
    lines = budget_table(first_cut[0]).splitlines()
    assert len(lines) == 3 and all(term in lines[0] for term in TERMS) and lines[2].startswith("| 1 |")
