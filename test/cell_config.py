"""Parameter files for the tests that run the real processes: a few values over the defaults."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from arms_cell.config.files import write_parameter_file

#: Faster knife moves: the same passages, about a third of the simulated time.
QUICK_MOVES = {"supervisor.cut_speed": 0.25, "supervisor.move_speed": 0.4, "supervisor.min_move_duration": 0.2,
               "supervisor.start_delay": 0.2}


def spec_of(document: dict, directory: Path) -> Path:
    """directory/spec.yaml: a study's SPEC of ``document``."""
    path = directory / "spec.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


def overlay(directory: Path, values: dict[str, Any]) -> Path:
    """directory/cell.yaml: a parameter file giving only ``values`` (flat names); the rest keeps
    the defaults."""
    return write_parameter_file(directory / "cell.yaml", values)

#: Summary keys that depend on the runner or the machine (wall time, the layers given, the nodes
#: run by the user's commands), not on the cell.
RUNNER_KEYS = {"wall_time_s", "real_time_factor", "graph", "stepping_real_time_factor", "params_files", "params_set",
               "sim_steps", "nodes"}


def cell_result(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary without its runner's own keys: what both runners must give to the last digit."""
    return {key: value for key, value in summary.items() if key not in RUNNER_KEYS}
