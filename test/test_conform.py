"""``conform ROLE COMMAND``: the rules over synthetic runs, the cell it runs, what it refuses; and,
for real, our own nodes pass every rule while a plain-rclpy pulling controller
(test/conform_candidates/holding_pull.py) passes too, and fails the right rule with each fault."""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from arms_cell import conform
from arms_cell.cell import conformance
from arms_cell.cell.conformance import EXIT, FINITE, SIZES, STAMPS, TIMING, Recording, RunFacts
from arms_cell.cell.metrics import FAILED, STOPPED_AT_MAX_SIM_TIME
from arms_cell.config import load_cell_params
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import roles, topics

#: The ROS domains of this module's checks (one each; no other test file uses them).
OURS_DOMAIN, SUPERVISOR_DOMAIN = 65, 66
FAULT_DOMAINS = {None: 68, "zero-stamp": 70, "late": 75, "nan": 78}
#: lockstep.timeout of the faulty candidates' runs (s): short, yet above the wait at the start for
#: a node whose own wait for the graph ends after the sim's (a few seconds on two busy cores);
#: the late candidate sleeps LATE s over one state.
TIMEOUT, LATE = 4.0, 6.0
CANDIDATE = Path(__file__).resolve().parent / "conform_candidates" / "holding_pull.py"
PARAMS = load_cell_params()  # the command delay d = 1
MS = 1_000_000  # ns of one period


def decoded(**fields: Any) -> Any:
    """A message as the bag reader decodes it: its fields in ``__slots__``."""
    message = type("Decoded", (), {"__slots__": tuple(fields)})()
    for name, value in fields.items():
        setattr(message, name, value)
    return message


def command(step: int, effort: list[float] | None = None, stamp_ns: int | None = None, **extra: Any) -> tuple:
    ns = step * MS if stamp_ns is None else stamp_ns
    header = decoded(stamp=decoded(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="")
    fields = {"name": [], "position": [], "velocity": [], **extra}
    return ns, decoded(header=header, **fields, effort=[0.5] * 7 if effort is None else effort)


def recording(answers: list[tuple], end: tuple[str, int] = (topics.RUN_ENDED, 10), joints: int | None = 7) -> Recording:
    return Recording([k * MS for k in range(11)], answers, joints, end)


def facts(outcome: str = STOPPED_AT_MAX_SIM_TIME, failure: str = "", log: list[str] | None = None,
          status: int | None = 0) -> RunFacts:
    return RunFacts(outcome, failure, log or [], status, 10.0, 0.5)


PULLING = conformance.the_answer(roles.PULLING_CONTROLLER, PARAMS)
WHOLE = [command(k) for k in range(11)]


def test_the_answers_needed_end_at_the_last_state_less_the_command_or_decision_delay() -> None:
    supervisor = conformance.the_answer(roles.SUPERVISOR, PARAMS)
    assert conformance.needed_through(PULLING, recording(WHOLE), PARAMS) == 9
    assert conformance.needed_through(supervisor, recording(WHOLE), PARAMS) == 8
    stopped = recording(WHOLE, (topics.STOPPING_ARMS, 10))  # stopped at state 10: period 9 was the last
    assert conformance.needed_through(PULLING, stopped, PARAMS) == 8


def test_one_answer_to_each_state_passes_even_without_the_last_one() -> None:
    verdict = conformance.check_stamps(PULLING, recording(WHOLE[:10]), facts(), PARAMS)
    assert verdict.passed, verdict.evidence
    assert "one to each of the 10 the run needed (steps 0..9)" in verdict.evidence


@pytest.mark.parametrize(("answers", "evidence"), [
    (WHOLE[:5] + WHOLE[6:], "state 5 has no answer"),
    ([command(0)] * 11, "state 0 has 11 answers"),
    (WHOLE + [command(3, stamp_ns=3 * MS + 500)], "1 answer stamp(s) are no state's, the first 3000500 ns"),
])
def test_a_missing_doubled_or_strange_stamp_fails_the_stamps_naming_it(answers: list[tuple], evidence: str) -> None:
    verdict = conformance.check_stamps(PULLING, recording(answers), facts(), PARAMS)
    assert not verdict.passed and evidence in verdict.evidence, verdict.evidence


def test_a_command_the_sim_refused_for_its_stamp_fails_the_stamps_with_the_sims_line() -> None:
    line = ("[WARN] [1.0] [sim]: rejected command on /pulling_arm/effort_command (1 so far): pulling_arm command "
            "stamped for step 7, the state is step 12: answers to steps 11..12 are awaited")
    verdict = conformance.check_stamps(PULLING, recording(WHOLE), facts(log=[line]), PARAMS)
    assert not verdict.passed
    assert verdict.evidence == f"the sim refused: \"{line.split(']: ', 1)[1]}\""


@pytest.mark.parametrize(("answer", "evidence"), [
    (command(4, [0.5] * 6), "the first to step 4: 6 efforts for 7 joints"),
    (command(4, name=[f"joint_{i}" for i in range(1, 8)]), "the first to step 4: name given (effort only)"),
])
def test_an_effort_command_of_other_sizes_fails_the_sizes(answer: tuple, evidence: str) -> None:
    verdict = conformance.check_sizes(PULLING, recording([*WHOLE[:4], answer, *WHOLE[5:]]), facts(), PARAMS)
    assert not verdict.passed and evidence in verdict.evidence, verdict.evidence
    assert conformance.check_sizes(PULLING, recording(WHOLE), facts(), PARAMS).passed


def test_a_nan_anywhere_in_an_answer_fails_the_finite_values_naming_field_and_step() -> None:
    nan = command(4, [0.5, 0.5, 0.5, math.nan, 0.5, 0.5, 0.5])
    verdict = conformance.check_finite(PULLING, recording([*WHOLE[:4], nan, *WHOLE[5:]]), facts(), PARAMS)
    assert not verdict.passed and "1 non-finite number(s), the first effort[3] = nan at step 4" in verdict.evidence
    assert conformance.check_finite(PULLING, recording(WHOLE), facts(), PARAMS).evidence == \
        "77 numbers in 11 answers, all finite"


def test_a_silence_naming_the_role_or_a_run_short_of_its_end_fails_the_timing() -> None:
    silent = ("[ERROR] [1.0] [sim]: no command for the state of step 101 (t = 0.101 s) after 1.0 s: silent: "
              "pulling_controller (/pulling_arm/effort_command); stopping the arms safely")
    role = roles.PULLING_CONTROLLER
    verdict = conformance.check_timing(role, recording(WHOLE), facts(FAILED, "node 'sim' ended", [silent]))
    assert not verdict.passed and verdict.evidence.startswith("no command for the state of step 101")
    other = conformance.check_timing(role, recording(WHOLE), facts(FAILED, "node 'sim' ended with exit code 3"))
    assert not other.passed and other.evidence == "the run ended 'failed': node 'sim' ended with exit code 3"
    passed = conformance.check_timing(role, recording(WHOLE), facts())
    assert passed.passed and "(10 periods)" in passed.evidence and "(50.00 ms a period)" in passed.evidence


@pytest.mark.parametrize(("status", "failure", "evidence"), [
    (0, "", "it ended on SIGINT within 10 s, exit status 0"),
    (-signal.SIGKILL, "", "it did not end within 10 s of SIGINT; killed (SIGKILL)"),
    (-signal.SIGINT, "", "it was ended by SIGINT (not handled)"),
    (1, "", "it ended on SIGINT with exit status 1"),
    (0, "node 'pulling_controller' ended with exit code 0", "it ended on its own before the run's end"),
])
def test_the_exit_passes_only_on_status_0_after_sigint(status: int, failure: str, evidence: str) -> None:
    verdict = conformance.check_exit(roles.PULLING_CONTROLLER, facts(failure=failure, status=status))
    assert verdict.passed == (evidence.endswith("exit status 0")) and evidence in verdict.evidence


def test_the_verdict_names_the_broken_rules() -> None:
    started = "[INFO] [1.0] [sim]: all nodes up (['pulling_controller', 'recorder']); starting at t = 0"
    verdicts = conformance.judge(roles.PULLING_CONTROLLER, PARAMS, recording([command(0)] * 11), facts(log=[started]))
    assert [v.rule for v in verdicts] == list(conformance.RULES)
    assert conformance.verdict_line(roles.PULLING_CONTROLLER, "python3 p.py", verdicts) == \
        "conform: pulling_controller: python3 p.py breaks 1 rule(s): stamps"


def test_the_cell_is_short_with_the_node_in_its_role_and_the_camera_for_the_camera_controller(tmp_path) -> None:
    def words(role: str, *more: str) -> list[str]:
        args = argparse.Namespace(role=role, command="python3 my law.py", domain=7, params_file=["mine.yaml"],
                                  assignments=list(more))
        return conform.cell_arguments(args, tmp_path)

    assert words("pulling_controller", "lockstep.timeout=1") == [
        "--experiment", "2", "--out", str(tmp_path), "--node", "pulling_controller=python3 my law.py",
        "--params-file", "mine.yaml", "--set", "run.max_sim_time=2", "--set", "lockstep.timeout=1",
        "--domain", "7"]
    assert words("camera_controller")[10:12] == ["--set", "vision.source=camera"]
    (tmp_path / conform.REPORT_FILE).write_text("{}")
    assert words("pulling_controller")[-1] == "--overwrite"  # an earlier check is replaced


def test_the_sim_and_an_unknown_role_are_refused_with_exit_2_before_any_node_starts(tmp_path, capsys,
                                                                                    monkeypatch) -> None:
    monkeypatch.setattr(conform, "run_cell", lambda launcher: launcher.run())  # pytest keeps its signal handlers
    assert conform.main(["sim", "true", "--out", str(tmp_path / "sim")]) == ExitCode.BAD_CONFIGURATION
    assert "conform: error: the sim answers no state; conform checks vision, " in capsys.readouterr().err
    assert conform.main(["planner", "true", "--out", str(tmp_path / "planner")]) == ExitCode.BAD_CONFIGURATION
    assert "cell: error: --node 'planner=true': ROLE=COMMAND with ROLE one of" in capsys.readouterr().err
    assert not (tmp_path / "sim").exists() and not (tmp_path / "planner").exists()


def check(out: Path, domain: int, role: str, command: str, *more: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run(["conform", role, command, "--out", str(out), "--domain", str(domain), *more],
                          capture_output=True, text=True, timeout=600, env=env)


def rules_of(out: Path) -> dict[str, str]:
    return {rule["rule"]: rule["result"] for rule in json.loads((out / conform.REPORT_FILE).read_text())["rules"]}


def wrapper(tmp_path: Path, node: str) -> Path:
    """A script of the user's that becomes our installed node."""
    script = tmp_path / f"my_{node}.sh"
    script.write_text(f'#!/bin/sh\nexec {shutil.which(node)} "$@"\n')
    script.chmod(0o755)
    return script


@pytest.mark.integration
@pytest.mark.parametrize(("node", "domain", "more"), [
    ("pulling_controller", OURS_DOMAIN, ()),
    ("supervisor", SUPERVISOR_DOMAIN, ("--set", "run.max_sim_time=1")),
])
def test_our_node_behind_a_wrapper_follows_the_contract(tmp_path, node: str, domain: int, more: tuple) -> None:
    script = wrapper(tmp_path, node)
    result = check(tmp_path / "check", domain, node, str(script), *more)
    assert result.returncode == ExitCode.OK, result.stdout[-3000:] + result.stderr[-3000:]
    assert f"conform: {node}: {script} follows the contract" in result.stdout
    assert set(rules_of(tmp_path / "check").values()) == {"PASS"}


@pytest.mark.integration
@pytest.mark.parametrize(("fault", "broken"), [
    (None, set()),
    ("zero-stamp", {STAMPS, TIMING}),  # the sim refuses the commands, then waits for the right one
    ("late", {TIMING}),
    ("nan", {FINITE, TIMING}),
], ids=["none", "zero-stamp", "late", "nan"])
def test_a_plain_rclpy_node_passes_and_each_fault_fails_its_rule(tmp_path, fault: str | None, broken: set) -> None:
    command = (f"{sys.executable} {CANDIDATE}" + (f" --fault {fault}" if fault else "")
               + (f" --sleep {LATE:g}" if fault == "late" else ""))
    result = check(tmp_path / "check", FAULT_DOMAINS[fault], "pulling_controller", command,
                   "--set", "run.max_sim_time=1", "--set", f"lockstep.timeout={TIMEOUT}")
    rules = rules_of(tmp_path / "check")
    assert {rule for rule, result in rules.items() if result == "FAIL"} == broken, result.stdout[-3000:]
    assert result.returncode == (1 if broken else 0)
    names = ", ".join(rule for rule in conformance.RULES if rule in broken)
    verdict = f"breaks {len(broken)} rule(s): {names}" if broken else "follows the contract"
    assert f"conform: pulling_controller: {command} {verdict}" in result.stdout
    assert rules[EXIT] == rules[SIZES] == "PASS"
