"""The cell's timing model (cell/timing.py) and the sim's side of the lockstep (cell/lockstep.py).

Properties over random rates, latencies and step sequences (fixed seeds), each against an
oracle written here from the definitions, not from the code:

* frame n of a camera at rate r starts at t = n / r; it is due at the first step k with
  k dt >= n / r, i.e. floor(k dt r) > floor((k - 1) dt r) in exact arithmetic (step 0 always);
* a frame due at step j is usable from step j + L on (L = latency / dt), never before;
* the decision used at step k is the supervisor's of k - SUPERVISOR_DELAY (the initial before);
* a history keeps exactly the last ``keep`` values.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
import pytest

from arms_cell.cell.lockstep import CommandGate, RateLimitedLog, Refusal, RefusalKind
from arms_cell.cell.timing import (
    SUPERVISOR_DELAY,
    CameraSchedule,
    Decisions,
    GuideLineInbox,
    StepHistory,
    camera_schedule,
    command_source,
    end_of_run,
)
from arms_cell.config import CellParams
from arms_cell.sim.bullet_arm import TorqueGuard
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import SupervisorTick, initial_tick

#: Control periods the configuration allows (sim.control_period), as decimal strings.
CONTROL_PERIODS = ("0.001", "0.002", "0.005", "0.01")


def random_rates(seed: int, count: int) -> list[tuple[str, str]]:
    """(rate in Hz, dt in s) as decimal strings: rates with two decimals in [0.5, 400] Hz,
    most of which do not divide 1 / dt, over dt of 0.1 to 10 ms."""
    rng = np.random.default_rng(seed)
    periods = ("0.0001", "0.0005", *CONTROL_PERIODS)
    return [(f"{rng.uniform(0.5, 400.0):.2f}", str(rng.choice(periods))) for _ in range(count)]


#: Hand-picked schedules: the cell's 30 Hz at 1 ms (1000 / 30 steps per frame), NTSC's 29.97
#: Hz, a rate that divides 1 / dt, one frame per step, and rates above 1 / dt (several frames
#: in one step).
RATES = [("30", "0.001"), ("29.97", "0.001"), ("7.3", "0.002"), ("50", "0.001"), ("1000", "0.001"),
         ("1000", "0.002"), ("333.33", "0.005"), ("0.7", "0.01"), *random_rates(1, 12)]
LATENCIES = (0, 1, 7, 33, 250)


def exact_due(step: int, rate: str, dt: str) -> bool:
    """The definition, in exact rational arithmetic."""
    if step < 0:
        return False
    if step == 0:
        return True
    r, h = Fraction(rate), Fraction(dt)
    return math.floor(step * h * r) > math.floor((step - 1) * h * r)


def horizon(rate: str, dt: str) -> int:
    """Steps covering about four frames and at least 300 steps (but no more than 1500)."""
    return min(1500, max(300, int(4 / (float(rate) * float(dt)))))


def tick(step: int, phase: Phase = Phase.CUT) -> SupervisorTick:
    """A decision of ``step`` (its segment is the initial hold's: only step and phase matter here)."""
    return dataclasses.replace(initial_tick(np.zeros(3), np.eye(3)), step=step, phase=phase)


def cell_params(dt: str = "0.001", rate_hz: float = 30.0, latency: float = 0.01,
                max_sim_time: float = 90.0) -> CellParams:
    defaults = CellParams()
    return dataclasses.replace(
        defaults, sim=dataclasses.replace(defaults.sim, control_period=float(dt)),
        camera=dataclasses.replace(defaults.camera, rate_hz=rate_hz, latency=latency),
        run=dataclasses.replace(defaults.run, max_sim_time=max_sim_time))


# -- CameraSchedule, camera_schedule ----------------------------------------------------------

@pytest.mark.parametrize(("rate", "dt"), RATES)
def test_a_frame_is_due_at_the_first_step_at_or_after_its_start(rate: str, dt: str) -> None:
    schedule = CameraSchedule(float(rate), float(dt), latency_steps=0)
    steps = range(-5, horizon(rate, dt))
    assert [k for k in steps if schedule.due(k)] == [k for k in steps if exact_due(k, rate, dt)]


@pytest.mark.parametrize(("rate", "dt"), [(r, h) for r, h in RATES if float(r) * float(h) <= 1.0])
def test_each_frame_has_one_due_step(rate: str, dt: str) -> None:
    """At most one frame per step: frames 0 .. floor(K dt r) are due in steps 0 .. K."""
    schedule = CameraSchedule(float(rate), float(dt), latency_steps=0)
    last = horizon(rate, dt)
    assert sum(schedule.due(k) for k in range(last + 1)) == math.floor(last * Fraction(dt) * Fraction(rate)) + 1


@pytest.mark.parametrize("latency_steps", LATENCIES)
@pytest.mark.parametrize(("rate", "dt"), RATES)
def test_a_frame_is_usable_exactly_latency_steps_after_it_is_due(rate: str, dt: str, latency_steps: int) -> None:
    schedule = CameraSchedule(float(rate), float(dt), latency_steps)
    last = horizon(rate, dt) + latency_steps
    due = [j for j in range(last + 1) if exact_due(j, rate, dt)]
    for k in range(-3, last + 1):
        earlier = [j for j in due if j <= k - latency_steps]
        assert schedule.last_usable(k) == (earlier[-1] if earlier else None), k
    for j in due:
        if j + latency_steps <= last:
            assert schedule.last_usable(j + latency_steps) == j
        assert schedule.last_usable(j + latency_steps - 1) != j


def test_nothing_is_usable_before_the_latency_of_frame_zero() -> None:
    schedule = CameraSchedule(30.0, 1e-3, latency_steps=7)
    assert [schedule.last_usable(k) for k in range(-1, 9)] == [None] * 8 + [0, 0]


@pytest.mark.parametrize("dt", CONTROL_PERIODS)
def test_camera_schedule_counts_the_latency_in_periods(dt: str) -> None:
    """latency = n dt in the configuration (a decimal, as read from YAML) gives L = n (for
    n = 29, 43, 47, ... the quotient in floating point is a little below n)."""
    params = cell_params(dt, rate_hz=29.97)
    for n in range(101):
        latency = float(n * Fraction(dt))
        schedule = camera_schedule(dataclasses.replace(params, camera=dataclasses.replace(params.camera, latency=latency)))
        assert (schedule.latency_steps, schedule.rate_hz, schedule.dt) == (n, 29.97, float(dt)), latency


# -- StepHistory ------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(8))
def test_a_history_keeps_exactly_the_last_keep_values(seed: int) -> None:
    rng = np.random.default_rng(seed)
    keep = int(rng.integers(1, 20))
    steps = np.cumsum(rng.integers(1, 5, size=60)).tolist()
    history: StepHistory[str] = StepHistory(keep=keep)
    for i, step in enumerate(steps):
        history.add(step, f"value {step}")
        kept, evicted = steps[max(0, i + 1 - keep):i + 1], steps[:max(0, i + 1 - keep)]
        assert all(history.has(s) and history.get(s) == f"value {s}" for s in kept)
        assert not any(history.has(s) for s in evicted)
        assert history.latest_step == step
    with pytest.raises(KeyError):
        history.get(steps[0])


def test_at_or_before_finds_the_latest_step_not_after() -> None:
    history: StepHistory[str] = StepHistory(keep=3)
    assert history.at_or_before(10**9) is None  # empty
    for step in (10, 20, 30, 40):  # 10 is evicted
        history.add(step, f"v{step}")
    assert history.at_or_before(40) == (40, "v40")  # exact, the latest
    assert history.at_or_before(20) == (20, "v20")  # exact, the oldest kept
    assert history.at_or_before(35) == (30, "v30")  # between
    assert history.at_or_before(10**9) == (40, "v40")  # after the latest
    assert history.at_or_before(19) is None  # before the oldest kept
    assert history.at_or_before(10) is None  # an evicted step


def test_latest_step_is_the_largest_step_ever_added() -> None:
    history: StepHistory[int] = StepHistory()
    assert history.latest_step < -10**17  # below any step: an empty history has nothing
    history.add(5, 5)
    history.add(3, 3)  # a late duplicate of an older state
    assert history.latest_step == 5


# -- GuideLineInbox ---------------------------------------------------------------------------

LINE = np.column_stack([np.linspace(0.2, 0.5, 6), np.full(6, 0.1), np.full(6, 0.3)])

MALFORMED = {
    "one point as a 1-D array": LINE[0],
    "a 3-D array of (3, 3) blocks": np.stack([LINE[:3], LINE[3:]]),
    "two columns": LINE[:, :2],
    "four columns": np.column_stack([LINE, LINE[:, 0]]),
    "three rows, six columns": LINE.T,
    "a NaN": np.where(np.arange(18).reshape(6, 3) == 7, np.nan, LINE),
    "an inf": np.where(np.arange(18).reshape(6, 3) == 0, np.inf, LINE),
    "a -inf": np.where(np.arange(18).reshape(6, 3) == 17, -np.inf, LINE),
    "all NaN": np.full((6, 3), np.nan),
}


def test_a_well_formed_line_is_kept_with_its_frame_stamp() -> None:
    inbox = GuideLineInbox(CameraSchedule(30.0, 1e-3, latency_steps=10))
    assert inbox.add(0, LINE) is True
    line, stamp = inbox.line_for(10)
    assert line is LINE and stamp == 0.0
    assert inbox.add(34, LINE[:4]) is True  # frame 1 (t = 1/30 s) is due at step 34
    line, stamp = inbox.line_for(44)
    np.testing.assert_array_equal(line, LINE[:4])
    assert stamp == 34 * 1e-3


def test_an_empty_line_is_well_formed_and_kept_as_none() -> None:
    inbox = GuideLineInbox(CameraSchedule(30.0, 1e-3, latency_steps=0))
    assert inbox.add(0, None) is True
    assert inbox.ready_for(0)
    assert inbox.line_for(0) == (None, 0.0)


@pytest.mark.parametrize("name", MALFORMED)
def test_a_malformed_line_is_kept_as_no_line_and_said(name: str) -> None:
    inbox = GuideLineInbox(CameraSchedule(30.0, 1e-3, latency_steps=10))
    inbox.add(0, LINE)
    assert inbox.add(34, MALFORMED[name]) is False
    assert inbox.ready_for(44)  # the frame arrived: nothing to wait for
    assert inbox.line_for(44) == (None, 34 * 1e-3)  # the frame, without a line
    assert inbox.line_for(43)[0] is LINE  # the frame before is untouched


@pytest.mark.parametrize("latency_steps", LATENCIES)
def test_before_any_frame_is_usable_there_is_nothing_to_wait_for(latency_steps: int) -> None:
    inbox = GuideLineInbox(CameraSchedule(30.0, 1e-3, latency_steps))
    for step in range(-2, latency_steps):
        assert inbox.ready_for(step)
        assert inbox.line_for(step) == (None, -np.inf)
    assert not inbox.ready_for(latency_steps)  # frame 0 is needed now, and has not come
    assert inbox.line_for(latency_steps) == (None, -np.inf)


@pytest.mark.parametrize("seed", range(6))
def test_an_inbox_waits_for_the_frame_usable_at_a_step_and_gives_its_line(seed: int) -> None:
    """Frames arrive in order, each some random number of steps after it is due (possibly
    after its latency): a step is ready exactly when its usable frame has arrived, and then
    gets that frame's line and stamp."""
    rng = np.random.default_rng(seed)
    rate, dt = random_rates(100 + seed, 1)[0]
    latency_steps = int(rng.integers(0, 40))
    schedule = CameraSchedule(float(rate), float(dt), latency_steps)
    inbox = GuideLineInbox(schedule)
    last = horizon(rate, dt)
    due = [j for j in range(last) if exact_due(j, rate, dt)]
    lines = {j: rng.normal(size=(int(rng.integers(1, 8)), 3)) for j in due}
    arrival = np.maximum.accumulate([j + int(rng.integers(0, 2 * latency_steps + 3)) for j in due])
    arrived = -1
    for k in range(last):
        for j, at in zip(due, arrival):
            if at == k:
                inbox.add(j, lines[j])
                arrived = j
        needed = max((j for j in due if j <= k - latency_steps), default=None)
        ready = needed is None or arrived >= needed  # the oracle
        assert inbox.ready_for(k) == ready, k
        if needed is not None and ready:
            line, stamp = inbox.line_for(k)
            assert line is lines[needed] and stamp == needed * float(dt)


# -- Decisions, SUPERVISOR_DELAY --------------------------------------------------------------

def test_the_supervisor_delay_is_two_periods() -> None:
    """The supervisor answers the state of k while the controllers answer k + 1: its decision
    is used at k + 2 (the sim node and the graph's passage labels say "two periods")."""
    assert SUPERVISOR_DELAY == 2


@pytest.mark.parametrize("seed", range(4))
def test_the_decision_used_at_k_is_that_of_k_minus_the_delay(seed: int) -> None:
    rng = np.random.default_rng(seed)
    initial = tick(-1, Phase.WAIT)
    decisions = Decisions(initial)
    phases = list(Phase)
    made = {}
    for step in range(int(rng.integers(20, 80))):
        used = step + SUPERVISOR_DELAY
        assert not decisions.has_used_at(used)  # its decision has not come yet
        made[step] = tick(step, phases[int(rng.integers(len(phases)))])
        decisions.add(made[step])
        assert decisions.has_used_at(used)
        assert decisions.used_at(used) is made[step]
        for k in range(max(0, step - 10), used + 1):
            assert decisions.used_at(k) is (made[k - SUPERVISOR_DELAY] if k >= SUPERVISOR_DELAY else initial)


def test_the_initial_decision_is_used_before_the_first() -> None:
    initial = tick(-1, Phase.WAIT)
    decisions = Decisions(initial)
    for k in range(-3, SUPERVISOR_DELAY):
        assert decisions.has_used_at(k) and decisions.used_at(k) is initial
    assert not decisions.has_used_at(SUPERVISOR_DELAY)
    with pytest.raises(KeyError):
        decisions.used_at(SUPERVISOR_DELAY)


def test_decisions_keep_what_the_current_step_and_the_next_use() -> None:
    """The supervisor may be SUPERVISOR_DELAY periods ahead of the step in use: after its
    decision of step n, the steps n - 1 .. n + SUPERVISOR_DELAY still find theirs."""
    decisions = Decisions(tick(-1, Phase.WAIT))
    n = 100
    for step in range(n + 1):
        decisions.add(tick(step))
    for k in range(n - 1, n + SUPERVISOR_DELAY + 1):
        assert decisions.used_at(k).step == k - SUPERVISOR_DELAY


# -- end_of_run -------------------------------------------------------------------------------

@pytest.mark.parametrize("phase", list(Phase))
def test_a_finished_decision_ends_the_run_at_once(phase: Phase) -> None:
    params = cell_params()
    assert end_of_run(0, tick(0, phase), params) is (phase in (Phase.DONE, Phase.FAILED))


@pytest.mark.parametrize(("max_sim_time", "dt"), [
    (0.7, "0.001"),  # 0.7 / 0.001 = 699.999...: 700 steps
    (0.29, "0.01"),  # 28.999...: 29 steps
    (2.3, "0.005"),  # 459.999...: 460 steps
    (90.0, "0.001"), (1.1, "0.002"), (0.1, "0.01"),
])
def test_the_run_ends_at_the_step_of_max_sim_time(max_sim_time: float, dt: str) -> None:
    params = cell_params(dt, max_sim_time=max_sim_time)
    last = int(Fraction(str(max_sim_time)) / Fraction(dt))
    running = tick(0, Phase.CUT)
    assert not end_of_run(last - 1, running, params)
    assert end_of_run(last, running, params)
    assert end_of_run(last + 1, running, params)


# -- command_source ---------------------------------------------------------------------------

@pytest.mark.parametrize("delay", [0, 1, 2])
def test_period_k_integrates_the_answer_to_state_k_minus_delay_and_the_hold_before(delay: int) -> None:
    for step in range(50):
        assert command_source(step, delay) == (step - delay if step >= delay else None)


# -- CommandGate ------------------------------------------------------------------------------

LIMIT = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 30.0, 30.0])


def make_gate(delay: int = 0) -> CommandGate:
    return CommandGate({arm: TorqueGuard(arm, LIMIT.copy()) for arm in ("cutting_arm", "pulling_arm")}, delay)


@pytest.fixture()
def gate() -> CommandGate:
    return make_gate()


def test_a_valid_command_for_the_current_step_is_held_unclamped_and_counted_by_no_one(gate: CommandGate) -> None:
    """The gate validates; clamping (and its count) is the scene's, when the command is applied."""
    effort = [1.0, -2.0, 3.0, 1e4, -1e4, 0.5, 0.0]
    assert gate.offer("pulling_arm", 12, 12, effort) is None
    assert gate.missing(12) == ["cutting_arm"]
    assert gate.offer("cutting_arm", 12, 12, [0.0] * 7) is None
    assert gate.missing(12) == []
    commands = gate.take(12)
    np.testing.assert_array_equal(commands["pulling_arm"], effort)
    np.testing.assert_array_equal(commands["cutting_arm"], np.zeros(7))
    assert (gate.guards["pulling_arm"].clamp_count, gate.guards["cutting_arm"].clamp_count) == (0, 0)
    assert gate.rejected == 0
    assert gate.missing(12) == ["cutting_arm", "pulling_arm"] and gate.take(12) == {}  # none held after take


def test_the_guard_clamps_to_the_limits_and_counts_each_clamped_command() -> None:
    guard = TorqueGuard("pulling_arm", LIMIT.copy())
    effort = np.array([1.0, -2.0, 3.0, 1e4, -1e4, 0.5, 0.0])
    np.testing.assert_array_equal(guard.validate(effort), effort)
    assert guard.clamp_count == 0
    np.testing.assert_array_equal(guard.check(effort), [1.0, -2.0, 3.0, 100.0, -100.0, 0.5, 0.0])
    np.testing.assert_array_equal(guard.check(LIMIT), LIMIT)  # at the limit: not clamped
    assert guard.clamp_count == 1


def test_the_last_valid_command_for_a_step_is_the_one_integrated(gate: CommandGate) -> None:
    gate.offer("cutting_arm", 3, 3, [1.0] * 7)
    gate.offer("cutting_arm", 3, 3, [2.0] * 7)
    np.testing.assert_array_equal(gate.take(3)["cutting_arm"], np.full(7, 2.0))


@pytest.mark.parametrize("delay", [1, 2])
def test_with_a_delay_period_k_integrates_the_answers_to_state_k_minus_d(delay: int) -> None:
    """For random arrival orders over a window of states: each arm's answer to state s arrives
    once, stamped s, while the sim is at a random state of s ... s + d (it is awaited until
    period s + d); period k takes exactly the answers to k - d, the hold (None) while k < d."""
    rng = np.random.default_rng(delay)
    gate = make_gate(delay)
    arrival = {(arm, s): s + int(rng.integers(0, delay + 1)) for arm in ("cutting_arm", "pulling_arm")
               for s in range(60)}
    for state in range(60):
        for arm, answered in sorted(arrival, key=lambda _: rng.random()):
            if arrival[arm, answered] == state:
                assert gate.offer(arm, answered, state, [float(answered)] * 7) is None
        if state < delay:
            assert gate.missing(state) == [] and gate.take(state) is None
            continue
        assert gate.missing(state) == []
        commands = gate.take(state)
        assert set(commands) == {"cutting_arm", "pulling_arm"}
        for torque in commands.values():
            np.testing.assert_array_equal(torque, np.full(7, float(state - delay)))
        assert all(step > state - delay for step in gate.held)  # nothing older is kept


def test_with_a_delay_an_answer_already_integrated_or_from_the_future_is_refused() -> None:
    gate = make_gate(1)
    assert gate.offer("cutting_arm", 8, 10, [0.0] * 7).kind is RefusalKind.WRONG_STEP  # period 9's, past
    assert gate.offer("cutting_arm", 11, 10, [0.0] * 7).kind is RefusalKind.WRONG_STEP  # state 11 not yet out
    assert gate.offer("cutting_arm", 9, 10, [0.0] * 7) is None and gate.offer("cutting_arm", 10, 10, [0.0] * 7) is None
    assert gate.missing(10) == ["pulling_arm"]
    assert gate.rejected == 2


REFUSALS = {
    "stamped for the previous step": (-1, [0.0] * 7, RefusalKind.WRONG_STEP),
    "stamped for the next step": (1, [0.0] * 7, RefusalKind.WRONG_STEP),
    "stamped for step 0": (-40, [0.0] * 7, RefusalKind.WRONG_STEP),
    "another step and the wrong length": (1, [0.0] * 6, RefusalKind.WRONG_STEP),  # the stamp first
    "six torques": (0, [0.0] * 6, RefusalKind.WRONG_LENGTH),
    "eight torques": (0, [0.0] * 8, RefusalKind.WRONG_LENGTH),
    "no torque": (0, [], RefusalKind.WRONG_LENGTH),
    "a NaN": (0, [0.0, 0.0, math.nan, 0.0, 0.0, 0.0, 0.0], RefusalKind.NON_FINITE),
    "an inf": (0, [math.inf, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], RefusalKind.NON_FINITE),
    "a -inf": (0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -math.inf], RefusalKind.NON_FINITE),
}


@pytest.mark.parametrize("name", REFUSALS)
def test_each_refusal_says_its_kind_and_holds_nothing(gate: CommandGate, name: str) -> None:
    offset, effort, kind = REFUSALS[name]
    refusal = gate.offer("cutting_arm", 40 + offset, 40, effort)
    assert isinstance(refusal, Refusal) and refusal.kind is kind
    assert gate.missing(40) == ["cutting_arm", "pulling_arm"] and gate.rejected == 1
    assert gate.held == {}


def test_a_refusal_leaves_the_valid_command_held_before(gate: CommandGate) -> None:
    gate.offer("cutting_arm", 5, 5, [1.0] * 7)
    for offset, effort, _ in REFUSALS.values():
        gate.offer("cutting_arm", 5 + offset, 5, effort)
    assert gate.rejected == len(REFUSALS)
    np.testing.assert_array_equal(gate.take(5)["cutting_arm"], np.ones(7))


def test_refusal_messages_name_the_arm_and_the_offending_value(gate: CommandGate) -> None:
    """The sim logs these messages (the guard's own for the torques)."""
    assert gate.offer("pulling_arm", 8, 9, [0.0] * 7) == Refusal(
        RefusalKind.WRONG_STEP, "pulling_arm command stamped for step 8, the state is step 9: answers to step 9 are "
        "awaited")
    assert make_gate(1).offer("pulling_arm", 7, 9, [0.0] * 7) == Refusal(
        RefusalKind.WRONG_STEP, "pulling_arm command stamped for step 7, the state is step 9: answers to steps 8..9 "
        "are awaited")
    assert gate.offer("pulling_arm", 9, 9, [0.0] * 3) == Refusal(
        RefusalKind.WRONG_LENGTH, "pulling_arm: torque command has 3 values, expected 7")
    assert gate.offer("pulling_arm", 9, 9, [0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]) == Refusal(
        RefusalKind.NON_FINITE, "pulling_arm: non-finite torque at joint index [1]: [0.0, nan, 0.0, 0.0, 0.0, 0.0, 0.0]")


# -- RateLimitedLog ---------------------------------------------------------------------------

def test_a_kind_of_message_passes_at_most_once_per_period() -> None:
    log = RateLimitedLog(period=1.0)
    assert log.allows("a", 0.0)  # the first, whatever the clock reads
    assert not log.allows("a", 0.5)
    assert not log.allows("a", 0.999)
    assert log.allows("b", 0.999)  # kinds are independent
    assert log.allows("a", 1.0)  # a full period after the last let through (not after the refused)
    assert not log.allows("a", 1.5)
    assert log.allows("a", 2.25)


def test_a_rate_limited_log_lets_through_the_first_at_any_time() -> None:
    assert RateLimitedLog(period=1e9).allows("a", -1e6)
