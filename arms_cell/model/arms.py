"""The cell's arms: each one's model built from its parameters (URDF, tool frame, base pose)."""

from __future__ import annotations

from arms_cell.config.arms import ArmParams
from arms_cell.model.robot import ArmModel
from arms_cell.resources import resolve_data_file


def load_arm(params: ArmParams) -> ArmModel:
    """The arm's model from its parameters (the URDF looked up under share/arms_cell/urdf)."""
    return ArmModel(
        resolve_data_file(params.urdf, "urdf"),
        params.tool_frame,
        base_position=params.base_position,
        base_rpy=params.base_rpy,
    )
