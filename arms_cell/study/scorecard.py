"""``score``: a controller's scorecard, its figures on the standard set of cells.

    score [--node ROLE=COMMAND ...] --out DIR [--runner {graph,process}] [--workers N]
          [--address ADDR] [--cpus-per-run C] [--retry-failed]

The standard set is ``config/scorecard.yaml`` (version 1): the defaults and one change at a time
of the tissue's stiffness, the pull, the table's friction, the camera's noise and its seed, the
links' density, the cutting surface's curvature and the vision (the eye-in-hand camera), each
cell run to its end in experiment 2, as a study (:mod:`arms_cell.study`) on Ray. ``--node``
puts a node of yours in its role, as ``cell --node`` does (the node graph only); without it the
package's own nodes run. ``--runner process`` runs them in one process instead (the same
figures: the two runners are bit-identical; only the wall time differs). Commands in ``--node``
run from the current directory. Output: what ``sweep`` writes (DIR/runs/, DIR/results.csv,
DIR/report.md) and the card, DIR/scorecard.md and DIR/scorecard.csv: one row per cell with its
outcome, links cut, RMS and max tracking error and mean pull per passage, muscle damage,
joint-limit periods, torque clamps and wall time. Rerun into the same DIR to resume. Exit
status as ``sweep``'s: 0 every cell has a result, 1 some run failed, 2 a bad --node, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import shlex
import sys
from pathlib import Path

from arms_cell.config.cli import help_text
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.resources import share_path
from arms_cell.study.cli import add_study_arguments, run_study
from arms_cell.study.plan import RunPlan, plan_runs
from arms_cell.study.results import finished_records, load_summary
from arms_cell.study.spec import CELL_FACTOR, StudySpec, StudySpecError, load_study, parse_nodes
from arms_cell.study.tables import (MM, clamps, crossings, damage, links_per_passage, markdown_table, outcome,
                                    per_passage, pull_range)

#: The standard set of cells (in config/, installed in share/arms_cell/config/).
SCORECARD_SPEC = "scorecard.yaml"
CARD_FILES = ("scorecard.md", "scorecard.csv", "score.json")
CARD_COLUMNS = ("cell", "outcome", "links cut per passage", "RMS per passage (mm)", "max per passage (mm)",
                "pull, passage means (N)", "muscle damage", "joint-limit periods", "torque clamps", "wall time (s)")


def standard_set(nodes: dict[str, str] | None = None) -> StudySpec:
    """The scorecard's SPEC, with the user's ``nodes`` (role -> command, run from the current directory)."""
    spec = load_study(share_path("config", SCORECARD_SPEC))
    return dataclasses.replace(spec, nodes=dict(nodes or {}), directory=Path.cwd())


def planned_card(out: Path) -> tuple[StudySpec, list[RunPlan]]:
    """The SPEC and runs of the card in ``out``, re-planned from its DIR/score.json."""
    written = json.loads((out / CARD_FILES[2]).read_text())
    spec = standard_set(written["nodes"])
    return spec, plan_runs(spec, written["runner"])


def node_options(values: list[str]) -> dict[str, str]:
    """``--node ROLE=COMMAND`` options as a mapping, each role once (StudySpecError naming the value)."""
    nodes: dict[str, str] = {}
    for value in values:
        role, equals, command = value.partition("=")
        if not equals or role in nodes:
            problem = "ROLE=COMMAND" if not equals else f"one command per role ({role} is given twice)"
            raise StudySpecError("score", "--node", value, problem)
        nodes[role] = command
    return parse_nodes("score --node", nodes)


def card_rows(out: Path, plans: list[RunPlan]) -> list[list[str]]:
    """One row per cell (:data:`CARD_COLUMNS`): its figures, or how its run ended where it gave none."""
    records = finished_records(out, plans)
    rows = []
    for plan in plans:
        summary = load_summary(out, plan.key)
        name = plan.factors[CELL_FACTOR]
        if summary is None:
            status = records[plan.key]["status"] if plan.key in records else "not run"
            rows.append([name, status, *["—"] * (len(CARD_COLUMNS) - 2)])
            continue
        rows.append([name, outcome(summary), links_per_passage(summary),
                     per_passage(summary, "tracking_error_rms_m", 2, MM),
                     per_passage(summary, "tracking_error_max_m", 2, MM), pull_range(summary), damage(summary),
                     str(crossings(summary)), str(clamps(summary)), f"{summary['wall_time_s']:.0f}"])
    return rows


def write_card(spec: StudySpec, plans: list[RunPlan], out: Path, command: str) -> Path:
    """DIR/scorecard.md (the table under what produced it), DIR/scorecard.csv (the same rows) and
    DIR/score.json (the command, nodes and runner: what re-plans the card's runs)."""
    rows = card_rows(out, plans)
    runner = plans[0].runner if plans else ""
    (out / CARD_FILES[2]).write_text(json.dumps({"command": command, "nodes": spec.nodes, "runner": runner},
                                                indent=1) + "\n")
    with open(out / CARD_FILES[1], "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(CARD_COLUMNS)
        writer.writerows(rows)
    nodes = "; ".join(f"{role}: `{cmd}`" for role, cmd in spec.nodes.items()) or "the package's own"
    text = (f"# Scorecard ({Path(spec.source).name})\n\n`{command}`\n\nNodes: {nodes}. Runner: {runner}. "
            f"Each cell to its end in experiment {'/'.join(map(str, spec.experiments))}.\n\n"
            f"{markdown_table(CARD_COLUMNS, rows)}\n")
    (out / CARD_FILES[0]).write_text(text)
    return out / CARD_FILES[0]


def parser() -> argparse.ArgumentParser:
    """The command line of ``score``."""
    p = argparse.ArgumentParser(prog="score", **help_text(__doc__))
    p.add_argument("--node", action="append", default=[], metavar="ROLE=COMMAND",
                   help="run COMMAND in the role ROLE in place of the package's node (as `cell --node`); repeatable")
    add_study_arguments(p, "graph")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    command = shlex.join(["score", *(sys.argv[1:] if argv is None else argv)])
    try:
        spec = standard_set(node_options(args.node))
        plans = plan_runs(spec, args.runner)
    except ArmsCellError as exc:
        print(f"score: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    status, _ = run_study(spec, plans, args, command, "score")
    print(f"score: {write_card(spec, plans, args.out, command)}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
