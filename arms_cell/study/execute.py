"""One run of a study, where Ray puts it: the cell in this process, or its node graph.

:func:`execute_run` never raises for a run that fails: a bad configuration, a node that died
and an exception are all returned as the run's outcome, so one run cannot stop the others.
Only an interruption (Ray's cancel, Ctrl-C) goes through, after stopping a graph's launcher.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
import traceback
from pathlib import Path

from arms_cell.cell.preflight import check_cell
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.cell import cell_params
from arms_cell.config.files import write_parameter_file
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.study.outcome import ERROR_TAIL, STATUS_OF_EXIT, RunStatus, outcome
from arms_cell.study.plan import RunPlan

LAUNCHER_STOP_TIMEOUT = 30.0  # s the launcher gets to stop its nodes after SIGINT
POLL = 0.2  # s between two looks at the launcher


def prepare_cell(plan: RunPlan) -> InProcessCell:
    """The cell of ``plan``, checked as ``experiment`` checks it (ArmsCellError: refused)."""
    params = cell_params(plan.values)
    check_cell(params)
    return InProcessCell(params)


def run_graph(plan: RunPlan, run_dir: Path, domain: int | None) -> tuple[int, dict | None, str]:
    """The node graph through the ``cell`` launcher on ROS domain ``domain``, writing into
    ``run_dir`` (its params.yaml, bag/, logs/ and summary.json), the plan's nodes of the user's
    (``--node``) in their roles, the launcher in the SPEC's folder: (exit status, summary, log tail)."""
    launcher = shutil.which("cell")
    if launcher is None or domain is None:
        raise RuntimeError("a graph run needs the 'cell' executable on PATH (source env.sh on every Ray node) "
                           f"and a ROS domain (got {domain})")
    run_dir.mkdir(parents=True, exist_ok=True)
    given = write_parameter_file(run_dir / "run_params.yaml", plan.values, "# this run's parameters (sweep)\n")
    command = [launcher, "--experiment", str(plan.experiment), "--out", str(run_dir), "--params-file", str(given),
               "--domain", str(domain), "--timeout", "0", "--overwrite",  # an unfinished run's folder
               *(word for role, command in plan.nodes.items() for word in ("--node", f"{role}={command}"))]
    log_path = run_dir / "launcher.log"
    with open(log_path, "w") as log:
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                   cwd=plan.directory)
        try:  # polled: Ray's cancel interrupts the task between two calls, not inside a wait
            while (code := process.poll()) is None:
                time.sleep(POLL)
        except BaseException:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=LAUNCHER_STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            raise
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() and code in (0, 1) else None
    return code, summary, log_path.read_text(errors="replace")[-ERROR_TAIL:]


def execute_run(plan: RunPlan, run_dir: str, domain: int | None) -> dict:
    """Run ``plan`` (its runner) and return its :func:`outcome`; ``domain`` for graph runs."""
    start = time.perf_counter()
    try:
        if plan.runner == "graph":
            code, summary, log = run_graph(plan, Path(run_dir), domain)
            status = STATUS_OF_EXIT.get(code, RunStatus.ERROR)
            error = "" if summary is not None else f"launcher exit {code}:\n{log}"
            return outcome(status, code, summary, error, time.perf_counter() - start)
        try:
            cell = prepare_cell(plan)
        except ArmsCellError as exc:
            return outcome(RunStatus.BAD_CONFIGURATION, ExitCode.BAD_CONFIGURATION, None, str(exc),
                           time.perf_counter() - start)
        summary = json.loads(json.dumps(cell.run()))
    except Exception:
        return outcome(RunStatus.ERROR, None, None, traceback.format_exc()[-ERROR_TAIL:], time.perf_counter() - start)
    code = ExitCode.SEPARATED if summary["separated"] else ExitCode.NOT_SEPARATED
    return outcome(STATUS_OF_EXIT[code], int(code), summary, "", time.perf_counter() - start)
