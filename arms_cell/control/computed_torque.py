"""The cutting arm: Cartesian computed torque (eqs. 15-17) with online visual correction (18)-(19).

w_x = x_ddot^d + K_d Delta x_dot + K_p Delta x - J_dot q_dot                     (15)

The online correction shifts the desired y by Delta y = y_g - y_c (19). ``y_c`` is read as the
planned y^d at the knife's current x, and y_g as the guide line seen now at that x, so that
the corrected set point y*^d = y^d + Delta y puts the knife on the guide line as it is seen
now (reading y_c as the knife's own y would only halve the error at steady state). Both are
taken a small look-ahead in front of the knife: at the knife itself the links have just been
cut, so the line at the passage depth is not seen there, while just ahead it still is.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from arms_cell.config.control import CuttingControllerParams
from arms_cell.control.cartesian import CartesianTarget, TorqueOutput, joint_torque, pose_error, twist_error
from arms_cell.model.robot import ArmModel, ArmState


class VisualCorrection:
    """Delta y of eq. (19), low-pass filtered (time constant tau, s) and bounded (m).

    The filter keeps the camera's noise out of the knife's acceleration; tau = 0 disables it.
    """

    def __init__(self, time_constant: float, bound: float) -> None:
        self.time_constant = time_constant
        self.bound = bound
        self.delta_y = 0.0

    def reset(self) -> None:
        self.delta_y = 0.0

    def update(self, y_guide: float, y_planned: float, dt: float) -> float:
        """Feed one measurement y_g and the planned y^d at the knife's x; returns Delta y."""
        raw = float(np.clip(y_guide - y_planned, -self.bound, self.bound))
        if self.time_constant <= 0.0:
            self.delta_y = raw
        else:
            self.delta_y += (raw - self.delta_y) * min(1.0, dt / self.time_constant)
        return self.delta_y


def guide_y_at(guide_line: np.ndarray, x: float) -> float | None:
    """y of the guide line (points ordered by x, (M,3)) at ``x``; None outside its span."""
    xs = guide_line[:, 0]
    if guide_line.shape[0] < 2 or x < xs[0] or x > xs[-1]:
        return None
    return float(np.interp(x, xs, guide_line[:, 1]))


class ComputedTorqueController:
    """Eqs. (15)-(17) for the cutting arm, with torque limits and the online correction."""

    def __init__(self, model: ArmModel, params: CuttingControllerParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.params = params
        self.correction = VisualCorrection(params.correction_time_constant, params.max_correction)
        self.q_rest = np.asarray(q_rest, dtype=float)
        self.saturation_count = 0

    def corrected(
        self,
        target: CartesianTarget,
        state: ArmState,
        guide_line: np.ndarray | None,
        planned_y_at: Callable[[float], float],
        dt: float,
        direction: float = 1.0,
    ) -> CartesianTarget:
        """Eq. (18): y*^d = y^d + Delta y, when the correction is on and the line covers the
        look-ahead point; ``direction`` is the sign of the knife's travel in x."""
        if not self.params.online_correction:
            return target
        if guide_line is not None:
            x_seen = float(state.position[0]) + direction * self.params.correction_lookahead
            y_guide = guide_y_at(guide_line, x_seen)
            if y_guide is not None:
                self.correction.update(y_guide, planned_y_at(x_seen), dt)
        shifted = target.position.copy()
        shifted[1] += self.correction.delta_y
        return replace(target, position=shifted)

    def torque(self, q: np.ndarray, v: np.ndarray, target: CartesianTarget, state: ArmState | None = None) -> TorqueOutput:
        """tau tracking ``target`` from (q, q_dot)."""
        state = state if state is not None else self.model.state(q, v)
        w_x = (
            np.concatenate([target.acceleration, target.alpha])
            + self.params.kd * twist_error(target, state)
            + self.params.kp * pose_error(target, state)
            - state.jdot_qdot
        )
        out = joint_torque(state, q, v, w_x, self.params, self.q_rest, self.model.limits.effort)
        self.saturation_count += int(out.saturated)
        return out
