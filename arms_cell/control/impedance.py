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
        self._set_force = params.desired_force * self.direction  # h^d while pulling (zero moment), N

    def restoring_wrench(self, delta_x: np.ndarray) -> np.ndarray:
        """K Delta x: stiff across the pull, free along it up to ``max_travel`` (then the stop).

        With u the pulling direction, a = u . Delta p (> 0 when the tool is behind the
        reference) and o = min(0, a + max_travel) (< 0 once past max_travel), the force is
        K (Delta p - a u) + K_stop o u, plus K a u when not pulling (stiff along u too); the
        moment is K_rot Delta theta.
        """
        p = self.params
        u = self.direction
        dx, dy, dz = delta_x[:3].tolist()
        along = u[0] * dx + u[1] * dy + u[2] * dz
        overshoot = min(0.0, along + p.max_travel)
        k_along = p.travel_stiffness * overshoot - (p.stiffness * along if self.pulling else 0.0)
        wrench = np.empty(6)
        wrench[:3] = p.stiffness * delta_x[:3] + k_along * u
        wrench[3:] = p.rotation_stiffness * delta_x[3:]
        return wrench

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
        impedance = self.damping * twist_error(reference, state) + self.restoring_wrench(pose_error(reference, state))
        # + k_f Delta h, Delta h = h^d - h, h^d the set force while pulling (else 0): force only,
        # the attachment transmits no moment
        impedance[:3] += self.params.force_gain * ((self._set_force if self.pulling else 0.0) - h[:3])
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
