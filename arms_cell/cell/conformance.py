"""Whether a node in a role followed the role's contract (docs/roles.md), judged rule by rule
from what a run leaves: its bag, the sim's log, its summary, and the node's exit status.

Each rule gives a :class:`Verdict`: its name, PASS or FAIL, and the evidence (a count, the first
offending step or value, the log line). The answers a run needs are those the sim (or, for the
vision, the roles using the guide line) took before the run's last state: with the sim's end at
state N (``run ended``), the arms' commands to states 0 .. N - d (d = ``sim.command_delay``),
the supervisor's decisions to 0 .. N - 2 (``SUPERVISOR_DELAY``), the frames those use; after a
safe stop at state K, the same through K - 1. Later answers may be missing (the run's end cut
them), but each answer must carry a state's stamp, at most one per state. Pure: the command
:mod:`arms_cell.conform` runs the cell and gives the facts only the launcher knows.
"""

from __future__ import annotations

import math
import signal
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arms_cell.bag import read_bag
from arms_cell.cell.metrics import STOPPED_AT_MAX_SIM_TIME
from arms_cell.cell.timing import SUPERVISOR_DELAY, camera_schedule
from arms_cell.config.cell import CellParams
from arms_cell.interfaces import topics
from arms_cell.interfaces.roles import Answer, Every, Role
from arms_cell.interfaces.stamps import ns_of_stamp, period_ns, step_of_stamp

#: The rules, in the order they are reported.
START_UP, STAMPS, TIMING, SIZES, FINITE, EXIT = (
    "start-up", "stamps", "timing", "message sizes", "finite values", "exit")
RULES = (START_UP, STAMPS, TIMING, SIZES, FINITE, EXIT)
#: What the sim's log says, in the lines the rules read (arms_cell/nodes/sim.py; the refusals'
#: reasons are arms_cell/cell/lockstep.py's and arms_cell/sim/bullet_arm.py's).
SIM_STARTED = "starting at t = 0"
GRAPH_NOT_UP = "the graph is not up"
SILENT = "silent:"
REJECTED = "rejected command on"
WRONG_STEP, WRONG_LENGTH, NON_FINITE = "command stamped for step", "torque command has", "non-finite torque"
#: The type of an arm's effort command: one torque per joint, nothing else.
JOINT_STATE = "sensor_msgs/msg/JointState"


@dataclass(frozen=True)
class Verdict:
    """One rule's judgement."""

    rule: str
    passed: bool
    evidence: str

    def as_dict(self) -> dict[str, Any]:
        return {"rule": self.rule, "result": "PASS" if self.passed else "FAIL", "evidence": self.evidence}


@dataclass(frozen=True)
class Recording:
    """What the bag holds of a role's answers: the stamps (ns) of the states it answers, its
    answers as (stamp in ns, message), the joints of the arm whose states it answers (None for
    a role that answers no joint state), and the sim's word as it stopped advancing
    (``topics.RUN_ENDED`` or ``topics.STOPPING_ARMS``, with its step; None if the bag has none)."""

    states: list[int]
    answers: list[tuple[int, Any]]
    joints: int | None
    end: tuple[str, int] | None


@dataclass(frozen=True)
class RunFacts:
    """What the run's summary, the sim's log and the launcher say: the outcome and the failure
    (summary.json), the sim's log lines, the node's exit status (negative: the signal that ended
    it; None: not started), the launcher's wait before SIGKILL (s), and the wall time the sim
    waited for its inputs (s, its lean loop's counters; None if it logged none)."""

    outcome: str
    failure: str
    sim_log: list[str]
    exit_status: int | None
    stop_timeout: float
    sim_wait: float | None


def the_answer(role: Role, params: CellParams) -> Answer:
    """The one answer ``role`` gives in a run of these parameters."""
    (answer,) = role.answers_in(params.vision.source)
    return answer


def read_recording(bag: Path, answer: Answer, dt: float) -> Recording:
    """The :class:`Recording` of ``answer`` in ``bag`` (period dt, s): a state is a step present
    on every topic the answer is asked by."""
    asked = [topic.name for topic in answer.asked]
    stamps: dict[str, set[int]] = {name: set() for name in asked}
    answers: list[tuple[int, Any]] = []
    joints, end = None, None
    wanted = [*asked, answer.topic.name, topics.SIM_STATUS.name]
    for message in read_bag(bag, wanted, allow_truncated=True):
        msg = message.message
        ns = ns_of_stamp(msg.header.stamp)
        if message.topic == answer.topic.name:
            answers.append((ns, msg))
        elif message.topic == topics.SIM_STATUS.name:
            word = msg.status[0].message
            if end is None and word in (topics.RUN_ENDED, topics.STOPPING_ARMS):
                end = (word, step_of_stamp(msg.header.stamp, dt))
        if message.topic in stamps:
            stamps[message.topic].add(ns)
            if joints is None and message.msg_type == JOINT_STATE:
                joints = len(msg.name)
    states = sorted(set.intersection(*stamps.values()))
    return Recording(states, answers, joints if answer.topic.msg_type == JOINT_STATE else None, end)


def needed_through(answer: Answer, recording: Recording, params: CellParams) -> int:
    """The last state whose answer the run needed (-1: none): see the module's docstring."""
    dt = params.dt
    if recording.end is not None:
        word, step = recording.end
        last = step if word == topics.RUN_ENDED else step - 1
    elif recording.states:
        last = recording.states[-1] // period_ns(dt) - 1
    else:
        return -1
    delay = params.sim.command_delay
    if answer.every is Every.FRAME:  # the frame the cutting controller's or the supervisor's last answer used
        frame = camera_schedule(params).last_usable(last - min(delay, SUPERVISOR_DELAY))
        return -1 if frame is None else frame
    return last - (SUPERVISOR_DELAY if answer.topic == topics.SEGMENT else delay)


def said(line: str) -> str:
    """A log line without its ROS prefix (``[INFO] [time] [node]: ``)."""
    return line.split("]: ", 1)[-1]


def refusals(log: list[str], answer: Answer, reason: str) -> list[str]:
    """The sim's refusals of commands on the answer's topic for ``reason`` (rate-limited: at
    most one line a second per arm and reason)."""
    return [said(line) for line in log if f"{REJECTED} {answer.topic.name} (" in line and reason in line]


def failing(rule: str, found: list[str], refused: list[str]) -> Verdict | None:
    """The rule's FAIL with what the bag shows (``found``) and the sim's first refusal, if either
    says anything (None: nothing wrong)."""
    problems = found + [f"the sim refused: \"{line}\"" for line in refused[:1]]
    return Verdict(rule, False, "; ".join(problems)) if problems else None


def check_start_up(role: Role, recording: Recording, facts: RunFacts) -> Verdict:
    """The sim saw the node under the role's name and published the state at t = 0."""
    started = next((said(line) for line in facts.sim_log if SIM_STARTED in line), None)
    if started is not None and f"'{role.name}'" in started and recording.states[:1] == [0]:
        return Verdict(START_UP, True, f"the sim saw node '{role.name}' and started: \"{started}\"; "
                                       f"the bag's first state is t = 0")
    reason = next((said(line) for line in facts.sim_log if GRAPH_NOT_UP in line), None)
    return Verdict(START_UP, False, reason or facts.failure or "the sim never published the state at t = 0")


def check_stamps(answer: Answer, recording: Recording, facts: RunFacts, params: CellParams) -> Verdict:
    """Exactly one answer to every state the run needed, none to a stamp that is not a state's,
    at most one to any other state; and no command the sim refused for its stamp."""
    period = period_ns(params.dt)
    through = needed_through(answer, recording, params)
    states = set(recording.states)
    counts = Counter(ns for ns, _ in recording.answers)
    needed = [ns for ns in recording.states if ns // period <= through]
    problems = [f"state {ns // period} has no answer" for ns in needed if not counts[ns]][:1]
    problems += [f"state {ns // period} has {n} answers" for ns, n in sorted(counts.items()) if n > 1][:1]
    strangers = sorted(ns for ns in counts if ns not in states)
    if strangers:
        problems.append(f"{len(strangers)} answer stamp(s) are no state's, the first {strangers[0]} ns")
    if failed := failing(STAMPS, problems, refusals(facts.sim_log, answer, WRONG_STEP)):
        return failed
    return Verdict(STAMPS, True, f"{len(recording.answers)} answers on {answer.topic.name} to "
                                 f"{len(states)} states, one to each of the {len(needed)} the run needed "
                                 f"(steps 0..{through})")


def check_timing(role: Role, recording: Recording, facts: RunFacts) -> Verdict:
    """No silence of the role named by the sim, and the run reached run.max_sim_time."""
    silent = [said(line) for line in facts.sim_log
              if SILENT in line and f"{role.name} (" in line.split(SILENT, 1)[1]]
    if silent:
        return Verdict(TIMING, False, silent[0])
    if facts.outcome != STOPPED_AT_MAX_SIM_TIME:
        because = f": {facts.failure}" if facts.failure else ""
        return Verdict(TIMING, False, f"the run ended '{facts.outcome}'{because}")
    periods = recording.end[1] if recording.end else 0
    wait = ("" if facts.sim_wait is None or not periods else
            f"; the sim waited {facts.sim_wait:.2f} s in all for every role's answers "
            f"({1e3 * facts.sim_wait / periods:.2f} ms a period)")
    return Verdict(TIMING, True, f"the run reached run.max_sim_time ({periods} periods), no role fell silent{wait}")


def size_problem(message: Any, joints: int | None) -> str | None:
    """What is wrong with an answer's sizes (None: nothing). Only an effort command has sizes of
    its own: one effort per joint, no names, positions or velocities."""
    if joints is None:
        return None
    if len(message.effort) != joints:
        return f"{len(message.effort)} efforts for {joints} joints"
    extra = [name for name in ("name", "position", "velocity") if len(getattr(message, name))]
    return f"{', '.join(extra)} given (effort only)" if extra else None


def check_sizes(answer: Answer, recording: Recording, facts: RunFacts, params: CellParams) -> Verdict:
    """Every answer has the sizes its type's contract says; no command refused for its length."""
    period = period_ns(params.dt)
    bad = [(ns, problem) for ns, msg in recording.answers if (problem := size_problem(msg, recording.joints))]
    found = [f"{len(bad)} answer(s), the first to step {bad[0][0] // period}: {bad[0][1]}"] if bad else []
    if failed := failing(SIZES, found, refusals(facts.sim_log, answer, WRONG_LENGTH)):
        return failed
    what = (f"{recording.joints} efforts each, no names" if recording.joints is not None
            else f"{answer.topic.msg_type} has no size of its own")
    return Verdict(SIZES, True, f"{len(recording.answers)} answers: {what}")


def numbers(value: Any, path: str = "") -> Iterator[tuple[str, float]]:
    """Every floating-point number of a decoded message, with its field path."""
    if isinstance(value, float):
        yield path, value
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            yield from numbers(item, f"{path}[{index}]")
    elif hasattr(value, "__slots__"):
        for name in value.__slots__:
            yield from numbers(getattr(value, name), f"{path}.{name}" if path else name)


def check_finite(answer: Answer, recording: Recording, facts: RunFacts, params: CellParams) -> Verdict:
    """No NaN or infinity in any number of any answer; no command refused for one."""
    period = period_ns(params.dt)
    bad = [(ns, field, x) for ns, msg in recording.answers for field, x in numbers(msg) if not math.isfinite(x)]
    found = [f"{len(bad)} non-finite number(s), the first {bad[0][1]} = {bad[0][2]} at step {bad[0][0] // period}"
             ] if bad else []
    if failed := failing(FINITE, found, refusals(facts.sim_log, answer, NON_FINITE)):
        return failed
    count = sum(1 for _, msg in recording.answers for _ in numbers(msg))
    return Verdict(FINITE, True, f"{count} numbers in {len(recording.answers)} answers, all finite")


def check_exit(role: Role, facts: RunFacts) -> Verdict:
    """The node ran to the run's end and then ended on SIGINT, with status 0, before SIGKILL."""
    status = facts.exit_status
    if f"node '{role.name}' ended" in facts.failure:
        return Verdict(EXIT, False, f"it ended on its own before the run's end: {facts.failure}")
    if status is None:
        return Verdict(EXIT, False, "it was not started")
    if status == -signal.SIGKILL:
        return Verdict(EXIT, False, f"it did not end within {facts.stop_timeout:g} s of SIGINT; killed (SIGKILL)")
    if status < 0:
        return Verdict(EXIT, False, f"it was ended by {signal.Signals(-status).name} (not handled)")
    if status:
        return Verdict(EXIT, False, f"it ended on SIGINT with exit status {status} (0: ended normally)")
    return Verdict(EXIT, True, f"it ended on SIGINT within {facts.stop_timeout:g} s, exit status 0")


def judge(role: Role, params: CellParams, recording: Recording, facts: RunFacts) -> list[Verdict]:
    """Every rule's verdict on the node in ``role``, in the order of RULES."""
    answer = the_answer(role, params)
    return [check_start_up(role, recording, facts), check_stamps(answer, recording, facts, params),
            check_timing(role, recording, facts), check_sizes(answer, recording, facts, params),
            check_finite(answer, recording, facts, params), check_exit(role, facts)]


def verdict_line(role: Role, command: str, verdicts: list[Verdict]) -> str:
    """The report's last line: the node follows the contract, or which rules it breaks."""
    broken = [v.rule for v in verdicts if not v.passed]
    if not broken:
        return f"conform: {role.name}: {command} follows the contract"
    return f"conform: {role.name}: {command} breaks {len(broken)} rule(s): {', '.join(broken)}"
