"""``sweep``: a study over many cells, one cell per run, on Ray.

    sweep SPEC.yaml --out DIR [--address ADDR] [--workers N] [--runner {process,graph}]
          [--cpus-per-run C] [--retry-failed]

The SPEC (arms_cell.study.spec) is read and every run's parameters are validated by the
cell's own specs before Ray starts. Runs already recorded in DIR are skipped (--retry-failed:
except those that failed). Without --address a local Ray is started for the sweep and shut
down after it; with one, the runs go to that cluster. Output: DIR/runs/<key>/ (record.json,
summary.json; graph runs: the bag and logs), DIR/results.csv, DIR/report.md and DIR/plots/.
Exit status: 0 every run has a result of the cell (separated or not), 1 some run failed
(bad configuration, node failed, error, timeout), 2 a bad SPEC (nothing ran), 130 Ctrl-C
(the finished runs are kept).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from arms_cell.config.cli import help_text
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.study.cluster import GRAPH_DOMAINS, RayOptions, RaySession, run_plans
from arms_cell.study.outcome import RunStatus
from arms_cell.study.plan import RUNNERS, RunPlan, plan_runs
from arms_cell.study.progress import Progress
from arms_cell.study.report import write_report
from arms_cell.study.results import finished_records, load_summary, row, save_result, write_table
from arms_cell.study.spec import StudySpec, load_study


def _positive(kind: type) -> type:
    def parse(text: str) -> float:
        value = kind(text)
        if value <= 0:
            raise argparse.ArgumentTypeError(f"{text} is not > 0")
        return value
    return parse


def add_study_arguments(p: argparse.ArgumentParser, runner: str) -> None:
    """The options of a study's runs: the output folder, where and how they run (``runner``: the default)."""
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (rerun into it to resume)")
    p.add_argument("--address", default=None,
                   help="an existing Ray cluster (e.g. HEAD:6379, from `ray start --head`); default: a local Ray")
    p.add_argument("--workers", type=_positive(int), default=None,
                   help="runs at once (default: the CPUs of the local Ray or of the cluster, over --cpus-per-run)")
    p.add_argument("--runner", choices=RUNNERS, default=runner,
                   help="process: the cell in the Ray worker; graph: its nodes, each run on its own ROS domain "
                        f"({GRAPH_DOMAINS.start}-{GRAPH_DOMAINS.stop - 1}) (default: %(default)s)")
    p.add_argument("--cpus-per-run", type=_positive(float), default=1.0, help="Ray CPUs each run reserves")
    p.add_argument("--retry-failed", action="store_true", help="run again the recorded runs that failed")


def parser() -> argparse.ArgumentParser:
    """The command line of ``sweep``."""
    p = argparse.ArgumentParser(prog="sweep", **help_text(__doc__))
    p.add_argument("spec", type=Path, metavar="SPEC.yaml", help="the study (README, 'Studies')")
    add_study_arguments(p, "process")
    return p


def write_outputs(spec: StudySpec, plans: list[RunPlan], out: Path, command: str) -> tuple[list[dict], Path]:
    """DIR/results.csv and DIR/report.md from the records in ``out`` of the runs of ``plans``."""
    records = finished_records(out, plans)
    rows = [row(records[p.key], load_summary(out, p.key)) for p in plans if p.key in records]
    table = write_table(rows, out / "results.csv")
    notes = [f"`{command}`", "",
             f"SPEC `{spec.source}`: {len(plans)} runs, {len(rows)} finished "
             f"({sum(r['failed'] for r in rows)} failed); one row per run in [{table.name}]({table.name})."]
    if spec.nodes:
        notes += ["", "Nodes of yours: " + "; ".join(f"{role}: `{command}`" for role, command in spec.nodes.items())
                  + f" (run from `{spec.directory}`)."]
    write_report(rows, ["experiment", *spec.factor_names] if len(spec.experiments) > 1 else spec.factor_names,
                 out, f"Study {Path(spec.source).stem}", notes)
    return rows, table


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    command = "sweep " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        spec = load_study(args.spec)
        plans = plan_runs(spec, args.runner)
    except ArmsCellError as exc:
        print(f"sweep: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    status, _ = run_study(spec, plans, args, command, "sweep")
    return status


def run_study(spec: StudySpec, plans: list[RunPlan], args: argparse.Namespace, command: str,
              prog: str) -> tuple[int, list[dict]]:
    """Run the ``plans`` of ``spec`` not yet finished in ``args.out`` (Ray as ``args`` says),
    write DIR/plan.json, results.csv and report.md; the exit status and the table's rows."""
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "plan.json").write_text(json.dumps(
        [{"key": p.key, "experiment": p.experiment, "runner": p.runner, "factors": p.factors} for p in plans],
        indent=1) + "\n")
    records = finished_records(args.out, plans)
    todo = [p for p in plans if p.key not in records
            or (args.retry_failed and RunStatus(records[p.key]["status"]).failed)]
    runner = plans[0].runner if plans else args.runner
    print(f"{prog}: {len(plans)} runs, {len(plans) - len(todo)} already finished in {args.out}, {len(todo)} to run "
          f"({runner} runner)", file=sys.stderr)
    finished = run_todo(todo, spec, args, prog) if todo else True
    rows, table = write_outputs(spec, plans, args.out, command)
    print(f"{prog}: {table} and {args.out / 'report.md'}", file=sys.stderr)
    if not finished:
        return ExitCode.INTERRUPTED, rows
    return (ExitCode.SOME_RUNS_FAILED if any(r["failed"] for r in rows) else ExitCode.OK), rows


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run_todo(todo: list[RunPlan], spec: StudySpec, args: argparse.Namespace, prog: str) -> bool:
    """Run ``todo`` on Ray, recording each run as it ends; False when Ctrl-C or SIGTERM
    stopped the sweep (the runs finished by then are recorded)."""
    progress = Progress(len(todo))

    def on_result(plan: RunPlan, result: dict) -> None:
        save_result(args.out, plan, result)
        progress.update(done=1, failed=int(RunStatus(result["status"]).failed), running=-1)

    started = time.perf_counter()
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with RaySession(RayOptions(args.address, args.workers, args.cpus_per_run)) as session:
            finished = run_plans(todo, args.out, session, spec.timeout_s, on_result,
                                 on_start=lambda plan: progress.update(running=1))
    except KeyboardInterrupt:  # while Ray started or stopped
        finished = False
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    progress.close()
    print(f"{prog}: {progress.done} runs in {time.perf_counter() - started:.1f} s"
          + ("" if finished else "; interrupted (rerun the same command to resume)"), file=sys.stderr)
    return finished


if __name__ == "__main__":
    sys.exit(main())
