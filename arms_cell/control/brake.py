"""The safe stop: a model-based brake that decelerates every joint at the same rate.

    tau = A(q) (-r q_dot) + H(q, q_dot) + J^T h

so that q_ddot = -r q_dot: each joint speed decays as exp(-r t), whatever the arm's posture
and load (h, the measured wrench the tool exerts, is compensated). A plain joint damper
tau = -D q_dot is unstable on the light wrist links at a 1 ms step; this law is not.
"""

from __future__ import annotations

import numpy as np

from arms_cell.model.robot import ArmModel


def brake_torque(model: ArmModel, q: np.ndarray, v: np.ndarray, rate: float,
                 wrench: np.ndarray | None = None) -> np.ndarray:
    """Joint torques (N m) that brake the arm at ``rate`` (1/s) from (q, q_dot), holding it
    against gravity and the measured tool wrench ``wrench`` (6,) when given."""
    return model.inverse_dynamics(q, v, -rate * np.asarray(v, dtype=float), wrench)
