"""Parameter files for the tests that run the real processes: a few values over the defaults."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from arms_cell.config.files import write_parameter_file

#: Faster knife moves: the same passages, about a third of the simulated time.
QUICK_MOVES = {"supervisor.cut_speed": 0.25, "supervisor.move_speed": 0.4, "supervisor.min_move_duration": 0.2,
               "supervisor.start_delay": 0.2}


def overlay(directory: Path, values: dict[str, Any]) -> Path:
    """directory/cell.yaml: a parameter file giving only ``values`` (flat names); the rest keeps
    the defaults."""
    return write_parameter_file(directory / "cell.yaml", values)
