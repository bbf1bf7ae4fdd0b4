"""One LWR in PyBullet under torque control, and the checks every torque command goes through."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arms_cell.errors import ArmsCellError
from arms_cell.model.robot import ArmModel
from arms_cell.sim.bullet import BulletClient, pybullet


class CommandError(ArmsCellError, ValueError):
    """A torque command that must not be integrated (non-finite, or of the wrong length)."""


class CommandLengthError(CommandError):
    """A torque command with another number of values than the arm has joints."""


class NonFiniteCommandError(CommandError):
    """A torque command with a NaN or infinite value."""


@dataclass
class TorqueGuard:
    """Rejects non-finite or wrongly sized torques and clamps them to the URDF limits.

    ``clamp_count`` counts the commands that had at least one joint clamped.
    """

    arm: str
    effort_limit: np.ndarray
    clamp_count: int = 0

    def validate(self, torque: np.ndarray) -> np.ndarray:
        """``torque`` as a float vector if it can be integrated, else the error of its kind."""
        tau = np.asarray(torque, dtype=float).reshape(-1)
        if tau.shape != self.effort_limit.shape:
            raise CommandLengthError(
                f"{self.arm}: torque command has {tau.size} values, expected {self.effort_limit.size}"
            )
        if not np.all(np.isfinite(tau)):
            bad = [int(i) for i in np.flatnonzero(~np.isfinite(tau))]
            raise NonFiniteCommandError(f"{self.arm}: non-finite torque at joint index {bad}: {tau.tolist()}")
        return tau

    def check(self, torque: np.ndarray) -> np.ndarray:
        """The validated ``torque`` clamped to the limits (counted in ``clamp_count`` if it was)."""
        tau = self.validate(torque)
        clamped = np.clip(tau, -self.effort_limit, self.effort_limit)
        if np.any(clamped != tau):
            self.clamp_count += 1
        return clamped


class BulletArm:
    """A fixed-base LWR loaded from the same URDF as its pinocchio ``model``.

    The default velocity motors are disabled (zero force) so joint torques act alone,
    PyBullet's default link damping is removed so the plant matches the model, and the links
    collide with nothing (the knife acts on the object through the cutting model only).
    """

    def __init__(self, client: BulletClient, name: str, model: ArmModel, q0: np.ndarray) -> None:
        self.client = client
        self.name = name
        self.model = model
        base = model.base
        quaternion = pybullet.getQuaternionFromEuler(pin.rpy.matrixToRpy(base.rotation).tolist())
        self.body = client.loadURDF(
            str(model.urdf_path),
            basePosition=base.translation.tolist(),
            baseOrientation=quaternion,
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        by_name = {
            client.getJointInfo(self.body, i)[1].decode(): i for i in range(client.getNumJoints(self.body))
        }
        self.joints = [by_name[joint] for joint in model.joint_names]
        self.tool_link = by_name[f"{model.tool_frame}_joint"]
        for link in [-1, *by_name.values()]:
            client.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
            client.setCollisionFilterGroupMask(self.body, link, 0, 0)
        client.setJointMotorControlArray(
            self.body, self.joints, pybullet.VELOCITY_CONTROL, forces=[0.0] * len(self.joints)
        )
        self.guard = TorqueGuard(name, model.limits.effort.copy())
        self.reset(q0)

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        v = np.zeros(len(self.joints)) if v is None else v
        for joint, position, velocity in zip(self.joints, q, v):
            self.client.resetJointState(self.body, joint, float(position), float(velocity))

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q_dot) in rad and rad/s."""
        states = self.client.getJointStates(self.body, self.joints)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def apply_torque(self, torque: np.ndarray) -> np.ndarray:
        """Check, clamp and apply joint torques for the next step; returns what was applied."""
        tau = self.guard.check(torque)
        self.client.setJointMotorControlArray(self.body, self.joints, pybullet.TORQUE_CONTROL, forces=tau.tolist())
        return tau

    def apply_tool_force(self, force: np.ndarray, point: np.ndarray) -> None:
        """A world-frame force (N) on the tool link at a world point, for the next step."""
        self.client.applyExternalForce(
            self.body, self.tool_link, force.tolist(), point.tolist(), pybullet.WORLD_FRAME
        )

