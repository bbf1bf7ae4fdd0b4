"""The sim's side of the lockstep: which commands answer the current state, and which not.

The sim publishes the state of step k and integrates only when a valid command of every arm,
stamped for step k, has arrived. A command for another step, of the wrong length or with a
non-finite torque is refused with its reason (a :class:`Refusal`) and never integrated (pure
logic: the sim node calls it with the decoded commands).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np

from arms_cell.sim.bullet_arm import CommandLengthError, NonFiniteCommandError, TorqueGuard


class RefusalKind(Enum):
    """Why a command is not integrated."""

    WRONG_STEP = "stamped for another step than the current state's"
    WRONG_LENGTH = "another number of torques than the arm has joints"
    NON_FINITE = "a NaN or infinite torque"


@dataclass(frozen=True)
class Refusal:
    """A refused command: its kind, and the message that names the arm and the offending value."""

    kind: RefusalKind
    message: str


class CommandGate:
    """The torque commands answering the state of the current step, checked and clamped."""

    def __init__(self, guards: Mapping[str, TorqueGuard]) -> None:
        self.guards = guards
        self.commands: dict[str, np.ndarray] = {}
        self.rejected = 0

    def offer(self, arm: str, step: int, current_step: int, effort: list[float]) -> Refusal | None:
        """Keep ``arm``'s command stamped for ``step`` if it answers ``current_step`` and is
        valid (clamped to the torque limits); returns why when it is refused (a command held
        before for this step stays held)."""
        if step != current_step:
            refusal = Refusal(RefusalKind.WRONG_STEP,
                              f"{arm} command stamped for step {step}, the current state is step {current_step}")
        else:
            try:
                self.commands[arm] = self.guards[arm].check(np.array(effort, dtype=float))
                return None
            except CommandLengthError as exc:
                refusal = Refusal(RefusalKind.WRONG_LENGTH, str(exc))
            except NonFiniteCommandError as exc:
                refusal = Refusal(RefusalKind.NON_FINITE, str(exc))
        self.rejected += 1
        return refusal

    def missing(self) -> list[str]:
        """The arms whose command for the current step has not arrived."""
        return [arm for arm in self.guards if arm not in self.commands]

    def take(self) -> dict[str, np.ndarray]:
        """The current step's commands (then none are held)."""
        commands, self.commands = self.commands, {}
        return commands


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
