"""The knife's error to the valley split into tracking, set point, shape and measurement, per
passage, for one in-process run (:mod:`arms_cell.cell.error_budget` gives the maths).

    .venv/bin/python benchmarks/error_budget.py [--experiment {1,2}] [--params-file FILE] [--set NAME=VALUE ...]

Prints the run's outcome and, per passage, each term's RMS / max |·| / mean in mm.
"""

from __future__ import annotations

import argparse

from arms_cell.cell.error_budget import ErrorBudget, budget_table
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cli import add_parameter_arguments, parameters_of
from arms_cell.study.tables import MM, per_passage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--experiment", type=int, choices=(1, 2), default=2)
    add_parameter_arguments(parser)
    args = parser.parse_args()
    cell = InProcessCell(parameters_of(args, args.experiment, node_name="experiment"))
    budget = cell.observer = ErrorBudget()
    summary = cell.run()
    rms = per_passage(summary, "tracking_error_rms_m", scale=MM)
    print(f"experiment {args.experiment} {' '.join(args.assignments)}: {summary['outcome']}, "
          f"summary's RMS per passage {rms} mm, muscle damage {summary['muscle_damage']}")
    print(budget_table(budget.figures()))


if __name__ == "__main__":
    main()
