"""A critically damped second-order filter that turns a stepping reference into a smooth one."""

from __future__ import annotations

import math

import numpy as np


class CriticallyDampedFilter:
    """x_ddot = omega^2 (u - x) - 2 omega x_dot, omega = 1 / ``time_constant`` (s), elementwise.

    Its impulse response omega^2 t exp(-omega t) is positive with unit area, so from rest the
    output never leaves the range of its input (a step is followed without overshoot); a ramp
    at speed c is followed with the lag 2 c / omega. Each :meth:`update` holds the previous
    input over the elapsed time and advances exactly: with e = x - u,
    e(h) = (e0 + (x_dot0 + omega e0) h) exp(-omega h),
    x_dot(h) = (x_dot0 - omega (x_dot0 + omega e0) h) exp(-omega h).
    """

    def __init__(self, time_constant: float) -> None:
        self.omega = 1.0 / time_constant
        self.time: float | None = None
        self.position = np.zeros(0)
        self.velocity = np.zeros(0)
        self._input = np.zeros(0)

    def reset(self, t: float, position: np.ndarray) -> None:
        """At rest at ``position`` at time ``t`` (s)."""
        self.time, self.position = t, np.asarray(position, dtype=float).copy()
        self.velocity, self._input = np.zeros_like(self.position), self.position.copy()

    def update(self, t: float, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, x_dot, x_ddot) at time ``t`` (s) for the input ``target`` from ``t`` on; without a
        :meth:`reset`, the first call starts at rest on it."""
        target = np.asarray(target, dtype=float)
        if self.time is None:
            self.position, self.velocity = target.copy(), np.zeros_like(target)
        else:
            h, omega = t - self.time, self.omega
            error = self.position - self._input
            ramp = self.velocity + omega * error
            decay = math.exp(-omega * h)
            self.position = self._input + (error + ramp * h) * decay
            self.velocity = (self.velocity - omega * ramp * h) * decay
        self.time, self._input = t, target.copy()
        acceleration = self.omega**2 * (target - self.position) - 2.0 * self.omega * self.velocity
        return self.position.copy(), self.velocity.copy(), acceleration
