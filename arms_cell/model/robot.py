"""Kinematics and dynamics of one LWR placed in the world, over pinocchio.

Conventions (used everywhere in arms_cell):

* Poses are the tool frame in the world frame: rotation R (3x3) and position p (m).
* The Jacobian J (6x7) is pinocchio's LOCAL_WORLD_ALIGNED Jacobian of the tool frame:
  rows 0-2 give the linear velocity of the tool point, rows 3-5 the angular velocity, both
  in world axes: [p_dot; omega] = J q_dot. Likewise J_dot q_dot is the classical
  acceleration of the tool point (and the angular acceleration) when q_ddot = 0.
* Dynamics, paper eq. (2): tau = A(q) q_ddot + H(q, q_dot) + J^T h, where H collects the
  Coriolis, centrifugal and gravity torques, and h = [f; m] is the wrench the tool exerts on
  the environment (N, N m), in world axes at the tool point.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from arms_cell.errors import ModelFileError

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointLimits:
    """Joint limits read from the URDF: position (rad), velocity (rad/s), effort (N m)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(frozen=True)
class ArmState:
    """Everything a Cartesian controller needs at one (q, q_dot), computed in one pass (its
    arrays are not to be modified: :meth:`ArmModel.state` hands the same state out again)."""

    rotation: np.ndarray  # (3, 3) tool orientation in the world
    position: np.ndarray  # (3,) tool point in the world, m
    jacobian: np.ndarray  # (6, 7) LOCAL_WORLD_ALIGNED
    jdot_qdot: np.ndarray  # (6,) classical acceleration bias
    mass_matrix: np.ndarray  # (7, 7) A(q)
    nonlinear: np.ndarray  # (7,) H(q, q_dot), gravity included
    twist: np.ndarray  # (6,) [p_dot; omega] = J q_dot


def _check_urdf(path: Path) -> None:
    """Fail with the file name and the problem before pinocchio sees a bad file."""
    if not path.is_file():
        raise ModelFileError(str(path), "URDF file not found")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise ModelFileError(str(path), f"malformed URDF XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelFileError(str(path), f"root element is <{root.tag}>, expected <robot>")


class ArmModel:
    """One 7-DOF arm from a URDF, with its base placed at ``base_position``/``base_rpy``."""

    def __init__(
        self,
        urdf_path: str | Path,
        tool_frame: str,
        base_position: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
        base_rpy: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        path = Path(urdf_path)
        _check_urdf(path)
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise ModelFileError(str(path), f"pinocchio cannot build a model: {exc}") from exc
        if model.nq != 7 or model.nv != 7:
            raise ModelFileError(str(path), f"expected 7 revolute joints, found nq={model.nq}")
        if not model.existFrame(tool_frame):
            names = [f.name for f in model.frames]
            raise ModelFileError(str(path), f"no frame '{tool_frame}' (frames: {names})")
        self.base = pin.SE3(
            pin.rpy.rpyToMatrix(*np.asarray(base_rpy, dtype=float)),
            np.asarray(base_position, dtype=float),
        )
        # Placing the base: the first joint's placement is relative to the world (universe).
        model.jointPlacements[1] = self.base * model.jointPlacements[1]
        self.urdf_path = path
        self.tool_frame = tool_frame
        self.model = model
        self.data = model.createData()
        self.tool_id = model.getFrameId(tool_frame)
        self.limits = JointLimits(
            lower=model.lowerPositionLimit.copy(),
            upper=model.upperPositionLimit.copy(),
            velocity=model.velocityLimit.copy(),
            effort=model.effortLimit.copy(),
        )
        self.joint_names = [model.names[i] for i in range(1, model.njoints)]
        rows, columns = np.tril_indices(model.nv, -1)
        self._lower = rows * model.nv + columns  # flat indices of the strict lower triangle
        self._lower_mirror = columns * model.nv + rows  # and of their mirrors above the diagonal
        self._state_key: bytes | None = None
        self._state: ArmState | None = None

    @property
    def dof(self) -> int:
        return self.model.nv

    def reach_problem(self, tool_point: np.ndarray, tool_z: np.ndarray, margin: float = 0.99) -> str | None:
        """Why the tool cannot put its tip at ``tool_point`` with its z axis along ``tool_z``
        (world), or None: the wrist point (the tip moved back along z_7 by the tool offset) must
        lie within ``margin`` times the arm's reach (the sum of its link offsets) of the shoulder
        (the second joint's origin)."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, pin.neutral(self.model))
        shoulder = data.oMi[2].translation
        reach = sum(np.linalg.norm(self.model.jointPlacements[j].translation) for j in range(3, self.model.njoints))
        tool_offset = np.linalg.norm(self.model.frames[self.tool_id].placement.translation)
        wrist = np.asarray(tool_point, dtype=float) - tool_offset * np.asarray(tool_z, dtype=float)
        distance = float(np.linalg.norm(wrist - shoulder))
        if distance > margin * reach:
            return (f"tool point {np.round(tool_point, 3).tolist()} m puts the wrist {distance:.3f} m from the "
                    f"shoulder, beyond {margin:.0%} of the arm's reach {reach:.3f} m")
        return None

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame (R, p) in the world."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placement = self.data.oMf[self.tool_id]
        return placement.rotation.copy(), placement.translation.copy()

    def link_points(self, q: np.ndarray) -> np.ndarray:
        """The chain's points in the world at ``q``: the 7 joint origins then the tool point, (8, 3) m
        (the links lie between consecutive points)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        joints = [self.data.oMi[j].translation for j in range(1, self.model.njoints)]
        return np.array([*joints, self.data.oMf[self.tool_id].translation])

    def inverse_kinematics(self, rotation: np.ndarray, position: np.ndarray, q_seed: np.ndarray,
                           q_rest: np.ndarray | None = None, iterations: int = 30,
                           tolerance: float = 1e-10) -> np.ndarray:
        """Joint positions (rad) putting the tool at (``rotation``, ``position``), by Newton steps
        from ``q_seed``: q += J+ Delta x + P (q_rest - q), Delta x = [p^d - p; log3(R^d R^T)] and
        P = I - J+ J (no null-space term without ``q_rest``: the least-norm path from the seed)."""
        q = np.asarray(q_seed, dtype=float).copy()
        for _ in range(iterations):
            current, point = self.tool_pose(q)
            error = np.concatenate([np.asarray(position) - point, pin.log3(np.asarray(rotation) @ current.T)])
            jac = self.jacobian(q)
            jac_pinv = np.linalg.pinv(jac)
            step = jac_pinv @ error
            if q_rest is not None:
                step += (np.eye(self.dof) - jac_pinv @ jac) @ (np.asarray(q_rest) - q)
            q += step
            if float(error @ error) < tolerance**2:
                break
        return q

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6x7 LOCAL_WORLD_ALIGNED Jacobian of the tool frame."""
        return pin.computeFrameJacobian(
            self.model, self.data, np.asarray(q, dtype=float), self.tool_id, WORLD_ALIGNED
        ).copy()

    def jdot_qdot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """J_dot q_dot: the tool's classical acceleration [p_ddot; omega_dot] at q_ddot = 0."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros_like(v))
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.tool_id, WORLD_ALIGNED)
        return acc.vector.copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix A(q) (kg m^2), symmetric."""
        return self._symmetric(pin.crba(self.model, self.data, np.asarray(q, dtype=float)))

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """H(q, q_dot): Coriolis, centrifugal and gravity torques (N m)."""
        return pin.nonLinearEffects(
            self.model, self.data, np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        ).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques G(q) (N m)."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """Eq. (2): tau = A a + H + J^T h, h the wrench the tool exerts on the environment."""
        tau = pin.rnea(
            self.model, self.data, np.asarray(q, float), np.asarray(v, float), np.asarray(a, float)
        ).copy()
        if wrench is not None:
            tau += self.jacobian(q).T @ np.asarray(wrench, dtype=float)
        return tau

    def state(self, q: np.ndarray, v: np.ndarray) -> ArmState:
        """Pose, Jacobian, J_dot q_dot, A and H at (q, q_dot) in one pass of pinocchio's
        ``computeAllTerms`` (forward kinematics at q_ddot = 0, the joint Jacobians, CRBA and
        H = RNEA(q, q_dot, 0)).

        The last state is kept: called again with the same (q, q_dot), bit for bit (the scene's
        read-back and the controller answering it, within one period), it returns the same
        :class:`ArmState` (its arrays are shared: read them, never write into them).
        """
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        key = q.tobytes() + v.tobytes()
        if key == self._state_key:
            return self._state
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacement(model, data, self.tool_id)
        jac = pin.getFrameJacobian(model, data, self.tool_id, WORLD_ALIGNED).copy()
        placement = data.oMf[self.tool_id]
        state = ArmState(
            rotation=placement.rotation.copy(),
            position=placement.translation.copy(),
            jacobian=jac,
            jdot_qdot=pin.getFrameClassicalAcceleration(model, data, self.tool_id, WORLD_ALIGNED).vector.copy(),
            mass_matrix=self._symmetric(data.M),
            nonlinear=data.nle.copy(),
            twist=jac @ v,
        )
        self._state_key, self._state = key, state
        return state

    def _symmetric(self, upper: np.ndarray) -> np.ndarray:
        """The symmetric matrix whose upper triangle (diagonal included) is ``upper``'s (a copy):
        pinocchio's CRBA fills only the upper triangle of A."""
        full = np.array(upper, order="C")
        flat = full.reshape(-1)  # a view of the C-ordered copy
        flat[self._lower] = flat[self._lower_mirror]
        return full
