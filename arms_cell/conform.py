"""``conform``: runs a node of yours in a role of the graph in a short cell, and says rule by rule
whether it followed the role's contract (docs/roles.md, "Checking a node against its contract").

    conform ROLE COMMAND [--out DIR] [--domain N] [--params-file FILE ...] [--set NAME=VALUE ...]

The cell is ``cell --experiment 2 --node ROLE=COMMAND --out DIR --set run.max_sim_time=2``
(``SIM_TIME``; with ``--set vision.source=camera`` for camera_controller, then the files and
values given), run by the launcher's own code. Then each rule of
:mod:`arms_cell.cell.conformance` (start-up, stamps, timing, message sizes, finite values,
exit) is judged from the run's bag, the sim's log, its summary and the node's exit status, and
printed with its evidence, then the verdict; the report also goes to DIR/conformance.json. DIR
is out/conform/ROLE by default; one that holds an earlier check is replaced. Exit status: 0
the node follows the contract, 1 it breaks a rule, 2 the check could not run (a bad role,
COMMAND, parameter or --domain: the launcher's message; the sim, which answers no state), 130
interrupted (no report).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from arms_cell.bag import BagError
from arms_cell.cell.cli import SUMMARY_FILE
from arms_cell.cell.conformance import Recording, RunFacts, Verdict, judge, read_recording, the_answer, verdict_line
from arms_cell.config.cell import REPLACEABLE_ROLES
from arms_cell.config.cli import add_parameter_arguments, help_text, parameters_of
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces.roles import CAMERA, ROLES, Role, role
from arms_cell.launch import STOP_TIMEOUT, Launcher, parse_arguments, run_cell
from arms_cell.nodes.base import logged_counters

#: s of sim time the check runs: enough for every rule (thousands of answers), short in wall time.
SIM_TIME = 2.0
#: The check's folder when --out is not given: out/conform/ROLE.
DEFAULT_OUT = Path("out") / "conform"
REPORT_FILE = "conformance.json"
#: The exit status of a check whose node breaks a rule.
BREAKS_A_RULE = 1
#: The roles a check can judge: those that answer states.
CHECKED = tuple(r.name for r in ROLES if r.answers)


def cell_arguments(args: argparse.Namespace, out: Path) -> list[str]:
    """``cell``'s command line for the check of ``args``: the short cell with the node in its role."""
    camera = any(r.name == args.role and r.source == CAMERA for r in ROLES)
    assignments = [f"run.max_sim_time={SIM_TIME:g}", *(["vision.source=camera"] if camera else []), *args.assignments]
    return ["--experiment", "2", "--out", str(out), "--node", f"{args.role}={args.command}",
            *(word for file in args.params_file for word in ("--params-file", file)),
            *(word for value in assignments for word in ("--set", value)),
            *(["--domain", str(args.domain)] if args.domain is not None else []),
            *(["--overwrite"] if (out / REPORT_FILE).is_file() else [])]


def judged(launcher: Launcher, node: Role) -> list[Verdict]:
    """Every rule's verdict on the node in role ``node`` of the launcher's finished run."""
    out = launcher.out
    params = parameters_of(launcher.args, launcher.args.experiment)
    summary = json.loads((out / SUMMARY_FILE).read_text())
    sim_log = out / "logs" / "sim.log"
    counters = logged_counters(sim_log) if sim_log.is_file() else None
    process = next(n.process for n in launcher.processes if n.name == node.name)
    facts = RunFacts(summary["outcome"], summary.get("failure", ""),
                     sim_log.read_text(errors="replace").splitlines() if sim_log.is_file() else [],
                     process.returncode, STOP_TIMEOUT, counters["wait"] if counters else None)
    try:
        recording = read_recording(out / "bag", the_answer(node, params), params.dt)
    except BagError as exc:
        print(f"conform: the bag gives nothing: {exc}", file=sys.stderr)
        recording = Recording([], [], None, None)
    return judge(node, params, recording, facts)


def report(node: Role, command: str, out: Path, verdicts: list[Verdict]) -> str:
    """The report as printed: the run, one line per rule, the verdict."""
    width = max(len(v.rule) for v in verdicts)
    lines = [f"conform: {node.name}: {command} (the cell in {out})"]
    lines += [f"  {v.rule:<{width}}  {'PASS' if v.passed else 'FAIL'}  {v.evidence}" for v in verdicts]
    return "\n".join([*lines, verdict_line(node, command, verdicts)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="conform", **help_text(__doc__))
    parser.add_argument("role", metavar="ROLE", help=f"the role: {', '.join(CHECKED)}")
    parser.add_argument("command", metavar="COMMAND", help="the node's command line (one argument: quote it)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help=f"the check's folder (default {DEFAULT_OUT}/ROLE; an earlier check there is replaced)")
    parser.add_argument("--domain", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID of the cell (0-101)")
    add_parameter_arguments(parser)
    args = parser.parse_args(argv)
    if args.role in REPLACEABLE_ROLES and args.role not in CHECKED:
        print(f"conform: error: the {args.role} answers no state; conform checks {', '.join(CHECKED)}",
              file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    out = args.out or DEFAULT_OUT / args.role
    launcher = Launcher(parse_arguments(cell_arguments(args, out)))
    code = run_cell(launcher)
    if not launcher.processes:  # refused before any node started: the launcher said why
        return code
    if code == ExitCode.INTERRUPTED:
        print("conform: interrupted; no report", file=sys.stderr)
        return code
    node = role(args.role)
    verdicts = judged(launcher, node)
    text = report(node, args.command, out, verdicts)
    print(text)
    follows = all(v.passed for v in verdicts)
    (out / REPORT_FILE).write_text(json.dumps(
        {"role": node.name, "command": args.command, "out": str(out), "follows": follows,
         "rules": [v.as_dict() for v in verdicts], "verdict": text.splitlines()[-1]}, indent=2) + "\n")
    return ExitCode.OK if follows else BREAKS_A_RULE


if __name__ == "__main__":
    sys.exit(main())
