"""The sim's side of the lockstep: which commands the coming periods integrate, and which not.

With the command delay d (``sim.command_delay``, :func:`arms_cell.cell.timing.command_source`),
period k integrates the answers to the state of step k - d: the sim publishes the state of step
k and integrates period k only when a valid command of every arm, stamped for step k - d, has
arrived (at once while k < d: the arms hold). Answers stamped k - d ... k are kept (with d = 1
the controllers answer state k while the sim waits for their answers to k - 1); a command
stamped for any other step, of the wrong length or with a non-finite torque is refused with its
reason (a :class:`Refusal`) and never integrated. Clamping to the torque limits is the scene's,
when the command is applied, as in the in-process runner (pure logic: the sim node calls it
with the decoded commands).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np

from arms_cell.cell.timing import command_source
from arms_cell.sim.bullet_arm import CommandLengthError, NonFiniteCommandError, TorqueGuard


class RefusalKind(Enum):
    """Why a command is not integrated."""

    WRONG_STEP = "stamped for a step whose answer no coming period integrates"
    WRONG_LENGTH = "another number of torques than the arm has joints"
    NON_FINITE = "a NaN or infinite torque"


@dataclass(frozen=True)
class Refusal:
    """A refused command: its kind, and the message that names the arm and the offending value."""

    kind: RefusalKind
    message: str


class CommandGate:
    """The torque commands the coming periods integrate, by the step of the state they answer."""

    def __init__(self, guards: Mapping[str, TorqueGuard], delay: int = 0) -> None:
        self.guards = guards
        self.delay = delay
        self.held: dict[int, dict[str, np.ndarray]] = {}
        self.rejected = 0

    def offer(self, arm: str, step: int, state: int, effort: list[float]) -> Refusal | None:
        """Keep ``arm``'s command stamped for ``step`` if, the sim being at the state of step
        ``state``, a coming period integrates it (state - delay <= step <= state) and it is valid;
        returns why when it is refused (a command held before for that step stays held)."""
        first = state - self.delay
        if not first <= step <= state:
            answers = f"step {state}" if self.delay == 0 else f"steps {first}..{state}"
            refusal = Refusal(RefusalKind.WRONG_STEP,
                              f"{arm} command stamped for step {step}, the state is step {state}: answers to "
                              f"{answers} are awaited")
        else:
            try:
                self.held.setdefault(step, {})[arm] = self.guards[arm].validate(np.array(effort, dtype=float))
                return None
            except CommandLengthError as exc:
                refusal = Refusal(RefusalKind.WRONG_LENGTH, str(exc))
            except NonFiniteCommandError as exc:
                refusal = Refusal(RefusalKind.NON_FINITE, str(exc))
        self.rejected += 1
        return refusal

    def missing(self, state: int) -> list[str]:
        """The arms whose command for period ``state`` (the answer to step state - delay) has not
        arrived; none while state < delay (the hold)."""
        source = command_source(state, self.delay)
        if source is None:
            return []
        held = self.held.get(source, {})
        return [arm for arm in self.guards if arm not in held]

    def take(self, state: int) -> dict[str, np.ndarray] | None:
        """The commands period ``state`` integrates, None while state < delay (the hold); they
        are held no more (:meth:`offer` takes no older step, so nothing older is left)."""
        source = command_source(state, self.delay)
        if source is None:
            return None
        return self.held.pop(source, {})


class RateLimitedLog:
    """Lets a message through at most once per ``period`` (s) for each kind of message."""

    def __init__(self, period: float = 1.0) -> None:
        self.period = period
        self._last: dict[str, float] = {}

    def allows(self, kind: str, now: float) -> bool:
        if now - self._last.get(kind, -math.inf) < self.period:
            return False
        self._last[kind] = now
        return True
