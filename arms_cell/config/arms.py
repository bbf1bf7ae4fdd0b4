"""Parameters of one arm of the cell (the pulling arm's defaults are set in :mod:`.cell`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, param

#: rad; the joint limits of the URDF are checked by the preflight.
POSTURE_BOUND = math.pi


@dataclass(frozen=True)
class ArmParams(ParamGroup):
    """An LWR of the cell: its model file, tool frame, base pose and starting posture.

    The defaults are the cutting arm's (knife at (0.22, 0.19, 0.38) m pointing down, R_init
    of eq. (12)).
    """

    urdf: str = param("lwr4_knife.urdf", "URDF file (absolute, or relative to share/arms_cell/urdf)")
    tool_frame: str = param("knife_tip", "tool frame name in the URDF")
    base_position: tuple[float, ...] = param([0.0, 0.0, 0.0], "base position in the world, m", -2.0, 2.0, 3)
    base_rpy: tuple[float, ...] = param([0.0, 0.0, 0.0], "base roll-pitch-yaw, rad", -math.pi, math.pi, 3)
    initial_posture: tuple[float, ...] = param(
        [0.6135, 0.2118, 0.0738, 1.4989, 0.0162, -1.8539, 0.6902], "joint positions at start, rad",
        -POSTURE_BOUND, POSTURE_BOUND, 7)


#: The pulling arm (paper: base at [0, 0.4, 0]), gripper at the attachment point
#: (0.40, 0.28, 0.35) m, pointing down.
PULLING_ARM_DEFAULTS = {
    "urdf": "lwr4_gripper.urdf",
    "tool_frame": "gripper_tip",
    "base_position": [0.0, 0.4, 0.0],
    "initial_posture": [-0.3637, -0.0778, 0.0791, 1.3616, -0.0062, -1.7025, -0.2857],
}


#: The camera arm (§II-D: "a supplementary robot, equipped with an eye-in-hand camera"): base on a
#: 0.40 m pedestal at (0.90, 0.20) m, 0.35 m beyond the meat's far end (x 0.55 m) and 0.20 m beyond
#: the table's, facing -x (yaw pi) down the valley (y 0.2 m). The model's shoulder is at its base
#: (Table I: r_1 = 0), so from the floor the wrist, 45 mm above a camera 0.35 m over the meat's
#: top (z 0.70 m), would be 94 % of the reach (0.79 m) straight up; on the pedestal it is 0.69 m
#: (88 %) away at the farthest aim (x 0.30 m). Initial posture: the optical frame at the first aim
#: (0.30, 0.19, 0.70) m looking straight down (optical x = world x), elbow up, joint 6 29 deg
#: from its limit (the nearest).
CAMERA_ARM_DEFAULTS = {
    "urdf": "lwr4_camera.urdf",
    "tool_frame": "camera_color_optical_frame",
    "base_position": [0.90, 0.20, 0.40],
    "base_rpy": [0.0, 0.0, math.pi],
    "initial_posture": [0.0211, 0.019, 0.0052, 1.742, -0.0133, -0.9824, 1.6021],
}
