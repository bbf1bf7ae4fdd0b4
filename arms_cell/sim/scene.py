"""The cell in PyBullet: two torque-controlled LWRs, the table, and the tissue coupled to them.

PyBullet integrates the arms (and carries the table for viewers). The muscles and the
aponeurosis are integrated by the backend ``tissue.backend`` names: the default lattice
(:class:`~arms_cell.sim.lattice_tissue.LatticeTissue`), or PyBullet's own Neo-Hookean soft
bodies (:class:`~arms_cell.sim.bullet_tissue.BulletTissue`, in the same world, about 500×
slower; see README). The coupling is explicit: each control period the pulling tool's
position and velocity go to the tissue, whose grip force on the object comes back as the
opposite force on the tool link (and as the measured wrench of the cell's force sensor). The
arms collide with nothing; the cutting model is the knife's interaction with the object.

One :meth:`Scene.step` = one control period: torques checked and clamped, the tissue's
forces for the period, the tool force applied, PyBullet stepped, the tissue read back, then
the knife tested against every intact link.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ConfigError
from arms_cell.model.arms import ARM_NAMES, load_arm
from arms_cell.model.robot import ArmModel
from arms_cell.params import ParamSpec
from arms_cell.sim.bullet_arm import BulletArm
from arms_cell.sim.bullet_tissue import BulletTissue
from arms_cell.sim.lattice_tissue import LatticeTissue
from arms_cell.sim.tissue_model import TissueModel
from arms_cell.vision.truth import true_guide_line, xy_error_to_line

SCENE_SPECS: list[ParamSpec] = [
    ParamSpec("sim.control_period", 0.001, "control period = sim step, s", 1e-4, 0.01),
    ParamSpec("sim.gravity", 9.81, "gravity along -z for the arms, m/s^2", 0.0, 20.0),
    ParamSpec("sim.table_size", [0.6, 0.6, 0.05], "table box (x, y, thickness), m", 0.01, 5.0, 3),
    ParamSpec("sim.table_center_xy", [0.40, 0.20], "table centre in the world, m", -2.0, 2.0, 2),
    ParamSpec("sim.gui", False, "show the PyBullet window"),
    ParamSpec("sim.marker_period", 0.1, "sim time between link markers and status, s", 0.001, 10.0),
    ParamSpec("sim.clock_period", 0.01, "sim time between /clock messages, s (node clocks tick at this rate;"
              " the lockstep itself runs on message stamps)", 0.0001, 1.0),
]


@dataclass(frozen=True)
class ArmReading:
    """One arm's state after a step: joints, tool pose and tool twist (world frame)."""

    q: np.ndarray
    v: np.ndarray
    tool_rotation: np.ndarray
    tool_position: np.ndarray
    tool_twist: np.ndarray  # [v; omega]


class Scene:
    """Both arms, the table and the tissue; ``params`` are resolved SCENE + ARM + TISSUE specs."""

    def __init__(self, params: Mapping[str, Any], tissue_params: TissueParams, gui: bool = False) -> None:
        self.params = params
        self.dt = float(params["sim.control_period"])
        self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        soft = tissue_params.backend == "pybullet"
        if soft:
            if float(params["sim.gravity"]) != tissue_params.gravity:
                raise ConfigError("tissue.gravity", tissue_params.gravity,
                                  f"= sim.gravity = {params['sim.gravity']} with tissue.backend pybullet (one world)")
            self.client.resetSimulation(pybullet.RESET_USE_DEFORMABLE_WORLD)
        self.client.setGravity(0.0, 0.0, -float(params["sim.gravity"]))
        self.client.setTimeStep(self.dt)
        self._add_table(tissue_params.geometry.table_height)
        self.tissue: TissueModel = (BulletTissue(tissue_params, self.dt, self.client, self.table) if soft
                                    else LatticeTissue(tissue_params))
        self.models: dict[str, ArmModel] = {arm: load_arm(arm, params) for arm in ARM_NAMES}
        self.arms = {
            arm: BulletArm(self.client, arm, model, np.asarray(params[f"{arm}.initial_posture"]))
            for arm, model in self.models.items()
        }
        self.link_rest_z = self.tissue.nominal_positions[self.tissue.link_nodes[:, 0], 2]
        self.valley = self.tissue.link_endpoints().mean(axis=1)
        self.step_index = 0
        self.passage = 0
        self.wrench = np.zeros(6)  # what the pulling tool exerts on the object: [f; 0]
        self.applied_torque = {arm: np.zeros(7) for arm in ARM_NAMES}
        self.limit_crossings = {arm: 0 for arm in ARM_NAMES}  # periods with a joint beyond its limit
        self._readings = {arm: self._read(arm) for arm in ARM_NAMES}
        self.tissue.cut(self._readings["cutting_arm"].tool_position, self.passage)

    def _add_table(self, top: float) -> None:
        size = np.asarray(self.params["sim.table_size"], dtype=float)
        half = (size / 2.0).tolist()
        centre = [*self.params["sim.table_center_xy"], top - size[2] / 2.0]
        shape = self.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        visual = self.client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=[0.8, 0.8, 0.8, 1])
        self.table = self.client.createMultiBody(0.0, shape, visual, basePosition=centre)

    @property
    def time(self) -> float:
        """Sim time t_k = k dt (s)."""
        return self.step_index * self.dt

    def reading(self, arm: str) -> ArmReading:
        return self._readings[arm]

    def _read(self, arm: str) -> ArmReading:
        q, v = self.arms[arm].joint_state()
        model = self.models[arm]
        rotation, position = model.tool_pose(q)
        return ArmReading(q, v, rotation, position, model.jacobian(q) @ v)

    def step(self, cutting_torque: np.ndarray, pulling_torque: np.ndarray) -> None:
        """Advance one control period under these joint torques (N m); see the module doc."""
        torques = {"cutting_arm": cutting_torque, "pulling_arm": pulling_torque}
        applied = {arm: self.arms[arm].apply_torque(tau) for arm, tau in torques.items()}
        pull = self._readings["pulling_arm"]
        force = self.tissue.step(self.dt, pull.tool_position, pull.tool_twist[:3])
        self.arms["pulling_arm"].apply_tool_force(-force, pull.tool_position)
        self.client.stepSimulation()
        self.tissue.world_stepped()
        self.step_index += 1
        self.applied_torque = applied
        self.wrench = np.concatenate([force, np.zeros(3)])
        self._readings = {arm: self._read(arm) for arm in ARM_NAMES}
        for arm, reading in self._readings.items():
            limits = self.models[arm].limits
            self.limit_crossings[arm] += int(np.any(reading.q < limits.lower) or np.any(reading.q > limits.upper))
        self._update_valley()
        self.tissue.cut(self._readings["cutting_arm"].tool_position, self.passage)

    def _update_valley(self) -> None:
        """Ground truth of the valley: each link's midpoint, frozen at the moment it is cut."""
        intact = self.tissue.intact
        self.valley[intact] = self.tissue.link_endpoints()[intact].mean(axis=1)

    def true_guide_error(self) -> float | None:
        """The knife's signed xy distance (m) to the true valley at its height (ground truth:
        the links' midpoints, a cut link's as it was when cut); None when the knife's x is
        outside the object."""
        knife = self._readings["cutting_arm"].tool_position
        line = true_guide_line(self.valley, self.link_rest_z, float(knife[2]))
        return xy_error_to_line(line, knife)

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

