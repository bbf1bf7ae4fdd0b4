"""The parameter options every arms_cell command line shares: ``--params-file`` and ``--set``."""

from __future__ import annotations

import argparse

from arms_cell.config.cell import CellParams, load_cell_params


def add_parameter_arguments(parser: argparse.ArgumentParser) -> None:
    """``--params-file FILE`` (repeatable, applied in order) and ``--set NAME=VALUE`` (repeatable)."""
    parser.add_argument("--params-file", action="append", default=[], metavar="FILE",
                        help="ROS 2 parameter file overlaid on the defaults (config/cell.yaml): it changes "
                             "only what it names; repeat to layer several")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="assignments",
                        help="one parameter, after the files (e.g. --set tissue.material.young_modulus=1e5); "
                             "repeatable")


def parameters_of(args: argparse.Namespace, experiment: int | None = None, node_name: str = "cell") -> CellParams:
    """The cell's parameters from the options of :func:`add_parameter_arguments`."""
    return load_cell_params(args.params_file, args.assignments, experiment, node_name)
