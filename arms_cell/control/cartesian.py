"""Pieces shared by the Cartesian controllers of both arms: errors, redundancy, torque limits.

Both arms close a Cartesian loop on a desired acceleration w_x (eq. 15 and 20), map it to the
joints with the redundancy of the 7-DOF arm (eq. 16, read as w = J+ w_x + P Z: the paper's
``J+(w_x + P Z)`` cannot be formed, P Z being a joint-space vector) and realise it with the
dynamic model (eq. 17, plus J^T h where a contact wrench is measured, as in eq. 2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin

from arms_cell.config.control import RedundancyParams
from arms_cell.model.robot import ArmState


class CartesianTarget(Protocol):
    """A desired tool motion: pose, twist and acceleration, all in world axes."""

    position: np.ndarray  # (3,) m
    velocity: np.ndarray  # (3,) m/s
    acceleration: np.ndarray  # (3,) m/s^2
    rotation: np.ndarray  # (3, 3)
    omega: np.ndarray  # (3,) rad/s
    alpha: np.ndarray  # (3,) rad/s^2


@dataclass(frozen=True)
class HoldTarget:
    """A tool pose held at rest."""

    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega: np.ndarray = field(default_factory=lambda: np.zeros(3))
    alpha: np.ndarray = field(default_factory=lambda: np.zeros(3))


def pose_error(target: CartesianTarget, state: ArmState) -> np.ndarray:
    """Delta x = x^d - x: [p^d - p; log3(R^d R^T)] (m, rad; the rotation error in world axes)."""
    return np.concatenate(
        [target.position - state.position, pin.log3(target.rotation @ state.rotation.T)]
    )


def twist_error(target: CartesianTarget, state: ArmState) -> np.ndarray:
    """Delta x_dot = [v^d - v; omega^d - omega] (m/s, rad/s)."""
    return np.concatenate([target.velocity, target.omega]) - state.twist


@dataclass
class TorqueOutput:
    """A torque command and what happened on the way."""

    torque: np.ndarray  # (7,) N m, within the limits
    saturated: bool  # True when at least one joint was clamped
    joint_acceleration: np.ndarray  # (7,) w, the joint acceleration asked of the model


def joint_torque(
    state: ArmState,
    q: np.ndarray,
    v: np.ndarray,
    w_x: np.ndarray,
    gains: RedundancyParams,
    q_rest: np.ndarray,
    effort_limit: np.ndarray,
    wrench: np.ndarray | None = None,
) -> TorqueOutput:
    """Eqs. (16)-(17): w = J+ w_x + P Z, tau = A w + H (+ J^T h), clamped to +-effort_limit.

    J+ = J^T (J J^T + lambda^2 I)^-1 (lambda = ``pinv_damping``: the pseudo-inverse, regularised
    near singularities), P = I - J+ J, Z = -null_damping q_dot + null_stiffness (q_rest - q).
    Since J+ w_x + (I - J+ J) Z = Z + J+ (w_x - J Z), w is computed as
    w = Z + J^T y with (J J^T + lambda^2 I) y = w_x - J Z: one 6x6 solve, no J+ or P formed.
    """
    jac = state.jacobian
    secondary = gains.null_stiffness * (q_rest - q) - gains.null_damping * v
    gram = jac @ jac.T
    gram[np.diag_indices_from(gram)] += gains.pinv_damping**2
    w = secondary + jac.T @ np.linalg.solve(gram, w_x - jac @ secondary)
    tau = state.mass_matrix @ w + state.nonlinear
    if wrench is not None:
        tau = tau + jac.T @ wrench
    clamped = np.clip(tau, -effort_limit, effort_limit)
    return TorqueOutput(clamped, bool(np.any(clamped != tau)), w)
