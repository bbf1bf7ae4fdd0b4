"""The sim's side of the lockstep: which commands answer the current state, and which not.

The sim publishes the state of step k and integrates only when a valid command of every arm,
stamped for step k, has arrived. A command for another step, of the wrong length or with a
non-finite torque is refused with its reason and never integrated (pure logic: the sim node
calls it with the decoded commands).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from arms_cell.sim.bullet_arm import CommandError, TorqueGuard


class CommandGate:
    """The torque commands answering the state of the current step, checked and clamped."""

    def __init__(self, guards: Mapping[str, TorqueGuard]) -> None:
        self.guards = guards
        self.commands: dict[str, np.ndarray] = {}
        self.rejected = 0

    def offer(self, arm: str, step: int, current_step: int, effort: list[float]) -> str | None:
        """Keep ``arm``'s command stamped for ``step`` if it answers ``current_step`` and is
        valid (clamped to the torque limits); returns the reason when it is refused."""
        if step != current_step:
            reason = f"{arm} command stamped for step {step}, the current state is step {current_step}"
        else:
            try:
                self.commands[arm] = self.guards[arm].check(np.array(effort, dtype=float))
                return None
            except CommandError as exc:
                reason = str(exc)
        self.rejected += 1
        return reason

    def missing(self) -> list[str]:
        """The arms whose command for the current step has not arrived."""
        return [arm for arm in self.guards if arm not in self.commands]

    def take(self) -> dict[str, np.ndarray]:
        """The current step's commands (then none are held)."""
        commands, self.commands = self.commands, {}
        return commands

    def clear(self) -> None:
        """Forget the commands held (after a reset)."""
        self.commands = {}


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
