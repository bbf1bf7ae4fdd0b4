"""The pulling arm: impedance control at a set force (eq. 20), gravity and the wrench as in (2).

w_x = x_ddot^d + M^-1 (D Delta x_dot + K Delta x + k_f Delta h) - J_dot q_dot,  Delta h = h^d - h

(The paper's lambda is M^-1, the inverse of the desired inertia.) Here h is the wrench the tool
exerts on the meat, in world axes at the tool point, so a pull below its set value (Delta h
along the pulling direction > 0) accelerates the tool along the pulling direction. The
torque is tau = A w + H + J^T h with w from eq. (16).

The stiffness K is zero along the pulling direction, so the steady state there is h = h^d
whatever the opening; beyond ``max_travel`` along that direction a spring of stiffness
``travel_stiffness`` stops the arm. That is a safety limit sized to the workspace, not what
sets the force: a normal run stays well within it, and the supervisor ends the pull once the
last link is cut (``SupervisorTick.pulling``), so a piece that comes free is not chased.
"""

from __future__ import annotations

import numpy as np

from arms_cell.config.control import PullingControllerParams
from arms_cell.control.cartesian import CartesianTarget, TorqueOutput, joint_torque, pose_error, twist_error
from arms_cell.model.robot import ArmModel, ArmState


class ImpedanceController:
    """Eq. (20) around a reference pose (the attachment at start), holding the set force."""

    def __init__(self, model: ArmModel, params: PullingControllerParams, q_rest: np.ndarray) -> None:
        self.model = model
        self.params = params
        self.direction = params.direction
        self.inertia = np.repeat([params.inertia, params.rotation_inertia], 3)
        self.damping = np.repeat([params.damping, params.rotation_damping], 3)
        self.q_rest = np.asarray(q_rest, dtype=float)
        self.pulling = False
        self.saturation_count = 0

    def desired_wrench(self) -> np.ndarray:
        """h^d: the set force along the pulling direction while pulling, zero moment."""
        force = self.params.desired_force * self.direction if self.pulling else np.zeros(3)
        return np.concatenate([force, np.zeros(3)])

    def restoring_wrench(self, delta_x: np.ndarray) -> np.ndarray:
        """K Delta x: stiff across the pull, free along it up to ``max_travel`` (then the stop)."""
        u = self.direction
        along = float(u @ delta_x[:3])  # > 0 when the tool is behind the reference
        across = delta_x[:3] - along * u
        overshoot = min(0.0, along + self.params.max_travel)  # < 0 once past max_travel
        force = self.params.stiffness * across + self.params.travel_stiffness * overshoot * u
        if not self.pulling:
            force = force + self.params.stiffness * along * u
        return np.concatenate([force, self.params.rotation_stiffness * delta_x[3:]])

    def torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        reference: CartesianTarget,
        measured_wrench: np.ndarray,
        state: ArmState | None = None,
    ) -> TorqueOutput:
        """tau from (q, q_dot), the reference pose and the measured wrench h (6,)."""
        state = state if state is not None else self.model.state(q, v)
        h = np.asarray(measured_wrench, dtype=float)
        delta_h = self.desired_wrench() - h
        delta_h[3:] = 0.0  # the attachment transmits a force only
        impedance = (
            self.damping * twist_error(reference, state)
            + self.restoring_wrench(pose_error(reference, state))
            + self.params.force_gain * delta_h
        )
        w_x = (
            np.concatenate([reference.acceleration, reference.alpha])
            + impedance / self.inertia
            - state.jdot_qdot
        )
        out = joint_torque(
            state, q, v, w_x, self.params, self.q_rest, self.model.limits.effort, wrench=h
        )
        self.saturation_count += int(out.saturated)
        return out
