"""Every parameter of the cell, in one typed tree, and how a run's values are put together.

The specs declared in this package are the defaults; ``config/cell.yaml`` is generated from
them (``make config``). A run's values are those defaults overlaid by each parameter file
given (``--params-file``) and then by each ``--set name=value``: a layer changes only what it
names. Every value is validated where it enters, and an error names the parameter, the value,
what is allowed and the layer it came from.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arms_cell.config.arms import CAMERA_ARM_DEFAULTS, PULLING_ARM_DEFAULTS, ArmParams
from arms_cell.config.camera import CameraParams, VisionParams
from arms_cell.config.control import CameraControllerParams, CuttingControllerParams, PullingControllerParams
from arms_cell.config.files import layered_values, unknown_name
from arms_cell.config.recorder import RecorderParams
from arms_cell.config.sim import LockstepParams, RunParams, SimParams
from arms_cell.config.spec import ParamGroup, ParamSpec, nested
from arms_cell.config.supervisor import SupervisorParams
from arms_cell.config.tissue import TissueParams
from arms_cell.errors import ConfigError

#: The arms of every cell; ``CellParams.arm_names`` adds the camera arm when it carries the camera.
ARM_NAMES = ("cutting_arm", "pulling_arm")
CAMERA_ARM = "camera_arm"


@dataclass(frozen=True)
class CellParams(ParamGroup):
    """The whole cell's parameters; each field is one group of config/cell.yaml."""

    cutting_arm: ArmParams = nested(ArmParams)
    pulling_arm: ArmParams = nested(ArmParams, **PULLING_ARM_DEFAULTS)
    camera_arm: ArmParams = nested(ArmParams, **CAMERA_ARM_DEFAULTS)
    run: RunParams = nested(RunParams)
    sim: SimParams = nested(SimParams)
    lockstep: LockstepParams = nested(LockstepParams)
    camera: CameraParams = nested(CameraParams)
    vision: VisionParams = nested(VisionParams)
    cutting_controller: CuttingControllerParams = nested(CuttingControllerParams)
    pulling_controller: PullingControllerParams = nested(PullingControllerParams)
    camera_controller: CameraControllerParams = nested(CameraControllerParams)
    supervisor: SupervisorParams = nested(SupervisorParams)
    tissue: TissueParams = nested(TissueParams)
    recorder: RecorderParams = nested(RecorderParams)

    def check(self) -> None:
        if self.tissue.backend == "pybullet" and self.tissue.gravity != self.sim.gravity:
            raise ConfigError("tissue.gravity", self.tissue.gravity,
                              f"= sim.gravity = {self.sim.gravity} with tissue.backend pybullet (one world)")

    @property
    def arm_names(self) -> tuple[str, ...]:
        """The arms in the cell: the cutting and pulling arms, and the camera arm when the guide
        line comes from its camera (vision.source camera)."""
        return (*ARM_NAMES, CAMERA_ARM) if self.vision.source == "camera" else ARM_NAMES

    def arm(self, name: str) -> ArmParams:
        """The parameters of arm ``name`` ("cutting_arm", "pulling_arm" or "camera_arm")."""
        if name not in (*ARM_NAMES, CAMERA_ARM):
            raise KeyError(name)
        return getattr(self, name)

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self.sim.control_period

    @property
    def table_box(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The table as a box: its centre and half extents (m), its top at the tissue's table height."""
        sx, sy, sz = self.sim.table_size
        x, y = self.sim.table_center_xy
        return (x, y, self.tissue.geometry.table_height - sz / 2.0), (sx / 2.0, sy / 2.0, sz / 2.0)

    def _camera_choice(self, choice: str, camera_choice: str) -> bool:
        """Whether a choice is ``camera_choice``, ``auto`` meaning it with the eye-in-hand camera."""
        return choice == camera_choice or (choice == "auto" and self.vision.source == "camera")

    @property
    def retreat_to_start(self) -> bool:
        """Whether the knife goes back above each passage's start after retreating (supervisor.retreat)."""
        return self._camera_choice(self.supervisor.retreat, "to_start")

    @property
    def span_widest(self) -> bool:
        """Whether each passage spans the widest extent of the lines so far (supervisor.passage_span)."""
        return self._camera_choice(self.supervisor.passage_span, "widest")

    @property
    def correction_returns(self) -> bool:
        """Whether Delta y returns to the plan when the line is lost (cutting_controller.correction_lost)."""
        return self._camera_choice(self.cutting_controller.correction_lost, "return")

    @property
    def correction_at_knife(self) -> bool:
        """Whether the correction reads the guide line at the knife: the geometric line of the
        level cut shows the valley on both sides of the cutting front; the camera's image line
        ends at the front, and is read correction_lookahead ahead of the knife."""
        return self.vision.source == "geometric"

    @property
    def experiment(self) -> int:
        """The paper's experiment these parameters run: 2 with the online correction, else 1."""
        return 2 if self.cutting_controller.online_correction else 1


#: Every parameter of the cell, in the order of config/cell.yaml.
CELL_SPECS: list[ParamSpec] = CellParams.specs("")
SPECS_BY_NAME: dict[str, ParamSpec] = {spec.name: spec for spec in CELL_SPECS}

#: The groups each node declares (and validates) as ROS parameters.
NODE_GROUPS: dict[str, tuple[str, ...]] = {
    "sim": ("cutting_arm", "pulling_arm", "camera_arm", "run", "sim", "lockstep", "camera", "vision", "tissue"),
    "vision": ("cutting_arm", "camera_arm", "sim", "lockstep", "camera", "vision"),
    "cutting_controller": ("cutting_arm", "sim", "lockstep", "camera", "vision", "cutting_controller"),
    "pulling_controller": ("cutting_arm", "pulling_arm", "sim", "lockstep", "pulling_controller"),
    "camera_controller": ("cutting_arm", "camera_arm", "sim", "lockstep", "camera", "vision", "camera_controller"),
    "supervisor": ("cutting_arm", "sim", "lockstep", "camera", "vision", "supervisor"),
    "recorder": ("lockstep", "recorder"),
}


def group_specs(groups: Iterable[str]) -> list[ParamSpec]:
    """The specs of the named top-level groups, in the cell's order."""
    wanted = tuple(groups)
    unknown = set(wanted) - {spec.name.split(".")[0] for spec in CELL_SPECS}
    if unknown:
        raise KeyError(f"no parameter group {sorted(unknown)}")
    return [spec for spec in CELL_SPECS if spec.name.split(".")[0] in wanted]


def cell_params(values: Mapping[str, Any], origin: Mapping[str, str] | None = None) -> CellParams:
    """The typed parameters from flat values (missing ones at their defaults).

    ``origin`` says where each value was set (a file, ``--set``); an error names it.
    """
    origin = origin or {}
    for name, value in values.items():
        if name not in SPECS_BY_NAME:
            raise ConfigError(name, value, unknown_name(name, SPECS_BY_NAME), origin.get(name))
    try:
        return CellParams.from_values(values)
    except ConfigError as error:
        raise ConfigError(error.name, error.value, error.allowed, origin.get(error.name, "the defaults")) from None


#: The nodes of the cell's graph, in the order the launcher starts them (and stops them in reverse:
#: the sim first); camera_controller runs with ``vision.source: camera`` only.
CELL_NODES = ("recorder", "vision", "cutting_controller", "pulling_controller", "supervisor", "camera_controller",
              "sim")
#: The optional nodes, started on request only (``cell --view``): off the lockstep's path, no node
#: waits for them (they are not in ``lockstep.wait_for_nodes``), nor do they wait for any.
OPTIONAL_NODES = ("viewer",)
#: The roles of the graph a node of the user's may take (``cell --node ROLE=COMMAND``): every node
#: but the recorder, which keeps the run's books.
REPLACEABLE_ROLES = tuple(name for name in CELL_NODES if name != "recorder")


def load_cell_params(files: Iterable[str | Path] = (), assignments: Iterable[str] = (),
                     experiment: int | None = None, node_name: str = "cell") -> CellParams:
    """The defaults, overlaid by each parameter file (its ``/**`` section, its sections of the
    cell's nodes and its ``node_name`` section: :func:`arms_cell.config.files.parameter_file_layers`),
    then by each ``name=value`` assignment; ``experiment`` 1 or 2 then sets the online
    correction off or on (paper §IV)."""
    values, origin = layered_values(files, assignments, node_name, SPECS_BY_NAME, CELL_NODES)
    if experiment is not None:
        values["cutting_controller.online_correction"] = experiment == 2
        origin["cutting_controller.online_correction"] = f"--experiment {experiment}"
    return cell_params(values, origin)
