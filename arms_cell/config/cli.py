"""What every arms_cell command line shares: its help from its module's docstring, and the
parameter options ``--params-file`` and ``--set``."""

from __future__ import annotations

import argparse
import inspect
import re
import shutil
import textwrap
from typing import Any

from arms_cell.config.cell import CellParams, load_cell_params

#: reST markup of the docstrings: ``literal``, :role:`target` and :role:`~a.b.Target`.
_LITERAL = re.compile(r"``(.+?)``")
_ROLE = re.compile(r":\w+:`~?([^`]+?)`")
HELP_WIDTH = 100  # columns at most, as the docstrings


def help_text(doc: str) -> dict[str, Any]:
    """An ArgumentParser's description from a command's module docstring: its first paragraph
    without the ``name``: prefix, then every other paragraph but the indented synopsis (argparse
    writes its own usage), without reST markup, each wrapped to the terminal."""
    paragraphs = re.split(r"\n\s*\n", inspect.cleandoc(doc))
    width = min(shutil.get_terminal_size().columns, HELP_WIDTH) - 2
    summary = re.sub(r"^``[\w-]+``:\s*", "", paragraphs[0])
    kept = [summary[:1].upper() + summary[1:]] + [p for p in paragraphs[1:] if not p.startswith(" ")]
    plain = [_ROLE.sub(r"\1", _LITERAL.sub(r"\1", " ".join(p.split()))) for p in kept]
    return {"description": "\n\n".join(textwrap.fill(p, width, break_on_hyphens=False) for p in plain),
            "formatter_class": argparse.RawDescriptionHelpFormatter}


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
