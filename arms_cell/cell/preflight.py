"""Checks of a cell configuration before anything moves: files, postures, reach."""

from __future__ import annotations

import numpy as np

from arms_cell.config.cell import ARM_NAMES, CellParams
from arms_cell.control.trajectory import R_INIT
from arms_cell.errors import ConfigError
from arms_cell.model.arms import load_arm

#: The gripper must start this close to the attachment point, m.
ATTACHMENT_TOLERANCE = 0.01


def check_cell(params: CellParams, source: str | None = None) -> None:
    """Raise ModelFileError (a URDF missing or malformed) or ConfigError (a posture outside the
    joint limits, a gripper away from the attachment, meat out of the knife's reach)."""
    models = {arm: load_arm(params.arm(arm)) for arm in ARM_NAMES}
    for arm, model in models.items():
        posture = params.arm(arm).initial_posture
        q = np.asarray(posture)
        if np.any(q < model.limits.lower) or np.any(q > model.limits.upper):
            raise ConfigError(f"{arm}.initial_posture", list(posture),
                              f"within the joint limits of {model.urdf_path.name} "
                              f"(+-{np.round(np.degrees(model.limits.upper), 0).tolist()} deg)", source)
    _, gripper = models["pulling_arm"].tool_pose(np.asarray(params.pulling_arm.initial_posture))
    point = np.asarray(params.tissue.attachment.point)
    gap = float(np.linalg.norm(gripper - point))
    if gap > ATTACHMENT_TOLERANCE:
        raise ConfigError("pulling_arm.base_position", list(params.pulling_arm.base_position),
                          f"a base pose that puts the gripper on the attachment point {point.tolist()} m at "
                          f"pulling_arm.initial_posture (it is {gap:.3f} m away: unreachable)", source)
    knife = models["cutting_arm"]
    geometry = params.tissue.geometry
    for x in (geometry.x_min, geometry.x_max):
        for z in (geometry.table_height, params.supervisor.approach_height):
            y = float(geometry.surface_y_at(x, min(z, geometry.top)))
            problem = knife.reach_problem(np.array([x, y, z]), R_INIT[:, 2])
            if problem is not None:
                raise ConfigError("cutting_arm.base_position", list(params.cutting_arm.base_position),
                                  f"a base from which the knife reaches the meat: {problem}", source)
