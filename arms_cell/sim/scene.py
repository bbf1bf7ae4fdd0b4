"""The cell in PyBullet: two torque-controlled LWRs (three with the eye-in-hand camera's), the table, and the tissue coupled to them.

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

import numpy as np

from arms_cell.config.cell import CAMERA_ARM, CellParams
from arms_cell.interfaces.ground_truth import GroundTruth
from arms_cell.model.arms import load_arm
from arms_cell.model.camera import PinholeCamera
from arms_cell.model.robot import ArmModel
from arms_cell.sim.bullet import BulletClient, pybullet
from arms_cell.sim.bullet_arm import BulletArm
from arms_cell.sim.bullet_tissue import BulletTissue
from arms_cell.sim.camera_view import CameraView
from arms_cell.sim.lattice_tissue import LatticeTissue
from arms_cell.sim.tissue_model import TissueModel
from arms_cell.sim.valley import ValleyReading, level_of_passage, read_valley

@dataclass(frozen=True)
class ArmReading:
    """One arm's state after a step: joints, tool pose and tool twist (world frame)."""

    q: np.ndarray
    v: np.ndarray
    tool_rotation: np.ndarray
    tool_position: np.ndarray
    tool_twist: np.ndarray  # [v; omega]


class Scene:
    """Both arms, the table and the tissue, from the cell's parameters (groups sim, the arms and
    tissue)."""

    def __init__(self, params: CellParams, gui: bool = False) -> None:
        self.params = params
        sim, tissue = params.sim, params.tissue
        self.dt = sim.control_period
        self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        soft = tissue.backend == "pybullet"
        if soft:
            self.client.resetSimulation(pybullet.RESET_USE_DEFORMABLE_WORLD)
        self.client.setGravity(0.0, 0.0, -sim.gravity)
        self.client.setTimeStep(self.dt)
        self._add_table()
        self.tissue: TissueModel = (BulletTissue(tissue, self.dt, self.client, self.table) if soft
                                    else LatticeTissue(tissue))
        self.arm_names = params.arm_names
        self.models: dict[str, ArmModel] = {arm: load_arm(params.arm(arm)) for arm in self.arm_names}
        self.arms = {
            arm: BulletArm(self.client, arm, model, np.asarray(params.arm(arm).initial_posture))
            for arm, model in self.models.items()
        }
        self.integration_note = self.tissue.integration_note(self.dt)
        rest_z = self.tissue.nominal_positions[self.tissue.link_nodes[:, 0], 2]
        self.link_levels = np.unique(rest_z, return_inverse=True)[1]  # each link's row of the lattice
        self.passage = 0  # the passage the knife executes (0 before the first)
        self.links_at_passage_start = self.tissue.intact
        self.step_index = 0
        self.wrench = np.zeros(6)  # what the pulling tool exerts on the object: [f; 0]
        self.applied_torque = {arm: np.zeros(7) for arm in self.arm_names}
        self.limit_crossings = {arm: 0 for arm in self.arm_names}  # periods with a joint beyond its limit
        self._readings = {arm: self._read(arm) for arm in self.arm_names}
        self.view = (CameraView(self.client, PinholeCamera.from_params(params.camera), self.tissue)
                     if CAMERA_ARM in self.arm_names else None)
        self.tissue.cut(self._readings["cutting_arm"].tool_position, passage=0)

    def _add_table(self) -> None:
        centre, half = self.params.table_box
        shape = self.client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=list(half))
        visual = self.client.createVisualShape(pybullet.GEOM_BOX, halfExtents=list(half), rgbaColor=[0.8, 0.8, 0.8, 1])
        self.table = self.client.createMultiBody(0.0, shape, visual, basePosition=list(centre))

    @property
    def time(self) -> float:
        """Sim time t_k = k dt (s)."""
        return self.step_index * self.dt

    def reading(self, arm: str) -> ArmReading:
        return self._readings[arm]

    def _read(self, arm: str) -> ArmReading:
        q, v = self.arms[arm].joint_state()
        state = self.models[arm].state(q, v)  # kept by the model for the controller answering it
        return ArmReading(q, v, state.rotation, state.position, state.twist)

    def step(self, torques: Mapping[str, np.ndarray], passage: int) -> None:
        """Advance one control period under each arm's joint torques (N m, by arm name, one for
        every arm of the cell); see the module doc.

        ``passage`` (1-based, 0 before the first) is the passage the knife is executing: the
        cut and damage events of the period carry it.
        """
        if passage != self.passage:
            self.passage, self.links_at_passage_start = passage, self.tissue.intact
        applied = {arm: self.arms[arm].apply_torque(torques[arm]) for arm in self.arm_names}
        pull = self._readings["pulling_arm"]
        force = self.tissue.step(self.dt, pull.tool_position, pull.tool_twist[:3])
        self.arms["pulling_arm"].apply_tool_force(-force, pull.tool_position)
        self.client.stepSimulation()
        self.tissue.world_stepped()
        self.step_index += 1
        self.applied_torque = applied
        self.wrench = np.concatenate([force, np.zeros(3)])
        self._readings = {arm: self._read(arm) for arm in self.arm_names}
        for arm, reading in self._readings.items():
            limits = self.models[arm].limits
            self.limit_crossings[arm] += int(np.any(reading.q < limits.lower) or np.any(reading.q > limits.upper))
        self.tissue.cut(self._readings["cutting_arm"].tool_position, passage)

    def render_camera(self) -> tuple[np.ndarray, np.ndarray]:
        """The eye-in-hand camera's (rgb (H, W, 3) uint8, depth (H, W) float32 m, NaN where nothing
        is seen) at the current state, from the camera arm's optical frame (its tool frame)."""
        if self.view is None:
            raise RuntimeError("no camera in this cell (vision.source is not camera)")
        camera = self._readings[CAMERA_ARM]
        return self.view.render(camera.tool_rotation, camera.tool_position)

    def valley_faces(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The current passage's valley (:mod:`arms_cell.sim.valley`): the current nodes on A's and
        on B's face ((M, 3) each, m) of the level at the passage's depth, among the links intact at
        its start; None before the first passage or when none of them was intact."""
        if self.passage == 0:
            return None
        ends = self.tissue.link_endpoints()
        level = level_of_passage(self.link_levels, ends[:, 0, 2], self.links_at_passage_start,
                                 self.params.supervisor.depth_of(self.passage))
        if not level.any():
            return None
        return ends[level, 0], ends[level, 1]

    def valley_reading(self) -> ValleyReading | None:
        """The knife against the true valley of the current passage (:meth:`valley_faces`); None
        before the first passage, or off the faces' span in x."""
        faces = self.valley_faces()
        if faces is None:
            return None
        return read_valley(*faces, self._readings["cutting_arm"].tool_position,
                           2.0 * self.params.tissue.cutting.tolerance)

    def ground_truth(self) -> GroundTruth:
        """What the simulator knows at the current state (for measuring, never for control)."""
        valley = self.valley_reading()
        tissue, arms = self.tissue, self.arms
        knife, pull = self._readings["cutting_arm"], self._readings["pulling_arm"]
        return GroundTruth(
            step=self.step_index, guide_error=np.nan if valley is None else valley.error, links_intact=tissue.n_intact,
            pulling_speed=float(np.linalg.norm(pull.tool_twist[:3])), damage_events=tissue.damage.count(),
            links_cut=len(tissue.cut_events), links_broken=len(tissue.break_events),
            torque_clamps_cutting=arms["cutting_arm"].guard.clamp_count,
            torque_clamps_pulling=arms["pulling_arm"].guard.clamp_count,
            damage_max_depth=tissue.damage.max_depth,
            knife_position=tuple(float(v) for v in knife.tool_position),
            pulling_position=tuple(float(v) for v in pull.tool_position),
            limit_crossings_cutting=self.limit_crossings["cutting_arm"],
            limit_crossings_pulling=self.limit_crossings["pulling_arm"],
            face_clearance=np.nan if valley is None or valley.clearance is None else valley.clearance,
        )

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

