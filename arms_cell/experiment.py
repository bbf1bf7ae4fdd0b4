"""``experiment``: run the paper's experiment 1 or 2 in one process; write its summary and its bag.

    experiment [--experiment {1,2}] --out DIR [--overwrite] [--params-file FILE ...]
               [--set NAME=VALUE ...] [--no-bag] [--gui]

The cell the ``cell`` command runs as a graph of nodes (the same cores, timing and parameters,
the same summary to the last digit), composed in one process with no ROS graph: several times
faster. Writes
DIR/params.yaml (every parameter of the run), DIR/summary.json, and DIR/bag/, the rosbag2 (MCAP)
bag of the messages the graph's nodes would have published (:mod:`arms_cell.nodes.in_process_bag`),
which ``report DIR/bag --out R`` reads as it reads a ``cell`` bag; ``--no-bag`` skips the bag
(faster, and no ROS message package is imported). A DIR that holds an earlier run is refused
unless ``--overwrite`` is given. Exit status: 0 when the muscles were
separated, 1 when the run ended without separation, 2 on a bad configuration.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from arms_cell.cell.cli import (BAG_DIRECTORY, add_output_arguments, claim_output, print_summary,
                               write_run_parameters, write_summary)
from arms_cell.cell.preflight import check_cell
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cli import add_parameter_arguments, help_text, parameters_of
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode


def parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="experiment", **help_text(__doc__))
    parser.add_argument("--experiment", type=int, choices=(1, 2), default=2,
                        help="1: the guide line fixed at each passage's start; 2 (default): corrected online "
                             "from the camera")
    add_output_arguments(parser)
    add_parameter_arguments(parser)
    parser.add_argument("--no-bag", dest="bag", action="store_false",
                        help="write no bag (DIR/bag), only the parameters and the summary")
    parser.add_argument("--gui", action="store_true", help="show the PyBullet window")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        params = parameters_of(args, args.experiment, node_name="experiment")
        check_cell(params)
        claim_output(args.out, args.overwrite)
        cell = InProcessCell(params, gui=args.gui or params.sim.gui)
    except ArmsCellError as exc:
        print(f"experiment: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    out: Path = args.out
    params_file = write_run_parameters(params, out)
    bag_directory = out / BAG_DIRECTORY
    bag = None
    if args.bag:
        from arms_cell.nodes.in_process_bag import InProcessBag  # the messages' ROS packages, here only

        bag = cell.observer = InProcessBag(bag_directory, cell, params_file)
    print(f"experiment: {cell.scene.integration_note}")
    try:
        summary = cell.run()
    finally:
        if bag is not None:
            bag.close()
    summary["params_files"] = list(args.params_file)
    summary["params_set"] = list(args.assignments)
    written = write_summary(summary, out)
    print_summary(summary)
    print(f"summary: {written}" + (f"  bag: {bag_directory}" if bag is not None else ""))
    return ExitCode.SEPARATED if summary["separated"] else ExitCode.NOT_SEPARATED


if __name__ == "__main__":
    sys.exit(main())
