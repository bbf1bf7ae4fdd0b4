"""The true valley (arms_cell/sim/valley.py) on synthetic faces."""

from __future__ import annotations

import numpy as np
import pytest

from arms_cell.sim.valley import level_of_passage, read_valley

X = np.linspace(0.25, 0.55, 16)


def faces(y_a: np.ndarray, y_b: np.ndarray, z: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """Face nodes of one level at heights z: A's at y_a, B's at y_b (m), out of x order."""
    order = np.random.default_rng(0).permutation(X.size)
    a = np.column_stack([X, y_a, np.full(X.size, z)])[order]
    b = np.column_stack([X, y_b, np.full(X.size, z)])[order]
    return a, b


def test_closed_valley_is_the_midline_and_the_error_is_the_xy_distance() -> None:
    a, b = faces(0.198 + 0.0 * X, 0.202 + 0.0 * X)
    reading = read_valley(a, b, np.array([0.40, 0.2015, 0.349]), wide_gap=0.01)
    assert reading.error == pytest.approx(0.0015) and reading.gap == pytest.approx(0.004)
    assert reading.clearance is None  # narrower than 2d


def test_slanted_midline_gives_the_perpendicular_distance() -> None:
    slope = 0.5
    a, b = faces(0.198 + slope * (X - 0.4), 0.202 + slope * (X - 0.4))
    reading = read_valley(a, b, np.array([0.40, 0.201, 0.35]), wide_gap=0.01)
    assert reading.error == pytest.approx(0.001 / np.sqrt(1.0 + slope ** 2))


def test_wide_gap_reports_the_clearance_to_the_nearer_face() -> None:
    """Opened to 30 mm: the midline is 15 mm from each face; a knife 12 mm toward A has 3 mm
    of clearance, one 17 mm toward A is 2 mm inside muscle A."""
    a, b = faces(0.19 + 0.0 * X, 0.22 + 0.0 * X)
    near_a = read_valley(a, b, np.array([0.40, 0.193, 0.35]), wide_gap=0.01)
    assert near_a.error == pytest.approx(-0.012) and near_a.clearance == pytest.approx(0.003)
    inside = read_valley(a, b, np.array([0.40, 0.188, 0.35]), wide_gap=0.01)
    assert inside.clearance == pytest.approx(-0.002)


def test_outside_the_faces_span_is_undefined() -> None:
    a, b = faces(0.198 + 0.0 * X, 0.202 + 0.0 * X)
    assert read_valley(a, b, np.array([0.56, 0.2, 0.35]), 0.01) is None
    assert read_valley(a[a[:, 0] < 0.5], b, np.array([0.52, 0.2, 0.35]), 0.01) is None  # A's face ends first


def test_level_is_chosen_by_current_height_among_the_links_intact_at_the_start() -> None:
    """Levels 0-2 at rest z 0.27/0.31/0.35; level 1 has sagged to 0.295 and level 0 was cut
    before the passage: at depth 0.29 the valley is level 1's (by current height), never the
    cut level 0's (nearer by rest height)."""
    levels = np.repeat([0, 1, 2], 4)
    heights = np.repeat([0.27, 0.295, 0.35], 4)
    at_start = levels > 0
    chosen = level_of_passage(levels, heights, at_start, 0.29)
    assert np.array_equal(chosen, levels == 1)
    assert np.array_equal(level_of_passage(levels, heights, at_start, 0.34), levels == 2)
    assert not level_of_passage(levels, heights, np.zeros(12, dtype=bool), 0.29).any()
