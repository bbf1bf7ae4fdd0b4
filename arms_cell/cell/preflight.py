"""Checks of a cell configuration before anything moves: files, postures, reach, clearances."""

from __future__ import annotations

import numpy as np

from arms_cell.cell.tasks import camera_view
from arms_cell.config.cell import CAMERA_ARM, CellParams
from arms_cell.control.trajectory import R_INIT
from arms_cell.errors import ConfigError
from arms_cell.model.arms import load_arm
from arms_cell.model.clearance import link_clearance
from arms_cell.model.robot import ArmModel
from arms_cell.model.urdf_gen import HOUSING_RADIUS

#: The gripper must start this close to the attachment point, m.
ATTACHMENT_TOLERANCE = 0.01
#: The camera's optical axis must be this close to the pose task's at the start: cos(2.6 deg).
LOOKING_AT_THE_MEAT = 0.999
#: The camera arm's links stay this far from the other arms' links (capsules of the housing radius), m.
MIN_CLEARANCE = 0.05
#: Points along x of the aims and of the knife's passages at which the clearances are checked.
CLEARANCE_SAMPLES = 5
#: A posture of the inverse kinematics farther than this from its pose misses it (unreachable), m.
IK_TOLERANCE = 1e-6


def check_cell(params: CellParams, source: str | None = None) -> None:
    """Raise ModelFileError (a URDF missing or malformed) or ConfigError (a posture outside the
    joint limits, a gripper away from the attachment, meat out of the knife's reach)."""
    models = {arm: load_arm(params.arm(arm)) for arm in params.arm_names}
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
    if CAMERA_ARM in models:
        _check_camera_arm(params, models, source)


def _knife_postures(params: CellParams, model: ArmModel) -> list[tuple[np.ndarray, np.ndarray]]:
    """(knife point, posture) at the passages' extremes: x over the meat at the approach height,
    the top and the table, the knife down (its heading aside: a turn about its own axis), each
    posture reached from the one before by the least-norm path from the initial posture (the
    computed torque damps self-motion: its joints take that path)."""
    geometry = params.tissue.geometry
    q = np.asarray(params.cutting_arm.initial_posture, dtype=float)
    result = [(model.tool_pose(q)[1], q)]
    for z in (params.supervisor.approach_height, geometry.top, geometry.table_height):
        for x in np.linspace(geometry.x_min, geometry.x_max, CLEARANCE_SAMPLES):
            point = np.array([x, float(geometry.surface_y_at(x, min(z, geometry.top))), z])
            q = model.inverse_kinematics(R_INIT, point, q)
            result.append((point, q))
    return result


def _check_clearance(params: CellParams, camera_chains: list[tuple[np.ndarray, np.ndarray]],
                     others: list[tuple[str, np.ndarray, np.ndarray]], source: str | None) -> None:
    """ConfigError naming camera_arm.base_position unless every camera chain (camera point, link
    points) is MIN_CLEARANCE from every other arm's chain (arm, tool point, link points)."""
    gap, camera_point, arm, point = min(
        (link_clearance(chain, other, HOUSING_RADIUS), tuple(camera_point), arm, tuple(point))
        for camera_point, chain in camera_chains for arm, point, other in others)
    if gap < MIN_CLEARANCE:
        raise ConfigError("camera_arm.base_position", list(params.camera_arm.base_position),
                          f"a base from which the camera arm's links stay {MIN_CLEARANCE} m clear of the other arms' "
                          f"(clearance {gap:.3f} m to the {arm} with its tool at {np.round(point, 3).tolist()} m "
                          f"and the camera at {np.round(camera_point, 3).tolist()} m)", source)


def _check_camera_arm(params: CellParams, models: dict[str, ArmModel], source: str | None) -> None:
    """The camera arm clears the other arms at the initial postures, looks down at the meat from
    its own, reaches every aim, and its links stay MIN_CLEARANCE from the other arms' at every
    aim, the knife anywhere on its passages (every pair: the camera leads or lags the knife) and
    the gripper at the attachment."""
    camera, control, geometry = models[CAMERA_ARM], params.camera_controller, params.tissue.geometry
    q_rest = np.asarray(params.camera_arm.initial_posture, dtype=float)
    rotation, position = camera.tool_pose(q_rest)
    knives = [(point, models["cutting_arm"].link_points(q)) for point, q in _knife_postures(params, models["cutting_arm"])]
    q_pull = np.asarray(params.pulling_arm.initial_posture, dtype=float)
    others = [("pulling_arm", models["pulling_arm"].tool_pose(q_pull)[1], models["pulling_arm"].link_points(q_pull))]
    others.append(("cutting_arm", *knives[0]))
    _check_clearance(params, [(position, camera.link_points(q_rest))], others, source)
    axis = rotation[:, 2]
    seen = position + axis * (control.aim_height - position[2]) / axis[2] if axis[2] < 0.0 else np.full(3, np.inf)
    over_meat = (geometry.x_min <= seen[0] <= geometry.x_max and geometry.outer_y_a <= seen[1] <= geometry.outer_y_b
                 and position[2] > geometry.top)
    if axis @ camera_view(control, 0.0, 0.0)[0][:, 2] < LOOKING_AT_THE_MEAT or not over_meat:
        raise ConfigError("camera_arm.initial_posture", list(params.camera_arm.initial_posture),
                          f"a posture that aims the camera at the meat as camera_controller says (its optical axis "
                          f"is {np.round(axis, 3).tolist()} at {np.round(position, 3).tolist()} m)", source)
    camera_chains = []
    for x in np.linspace(control.aim_x_min, control.aim_x_max, CLEARANCE_SAMPLES):
        view, aim = camera_view(control, x, float(geometry.surface_y_at(x, geometry.top)))
        q = camera.inverse_kinematics(view, aim, q_rest, q_rest)
        miss = float(np.linalg.norm(camera.tool_pose(q)[1] - aim))
        beyond = np.flatnonzero((q < camera.limits.lower) | (q > camera.limits.upper))
        if beyond.size:
            raise ConfigError("camera_arm.base_position", list(params.camera_arm.base_position),
                              f"a base from which the camera reaches its aim {np.round(aim, 3).tolist()} m within "
                              f"the joint limits (joints {(beyond + 1).tolist()} at "
                              f"{np.round(np.degrees(q[beyond]), 1).tolist()} deg)", source)
        if miss > IK_TOLERANCE:
            raise ConfigError("camera_arm.base_position", list(params.camera_arm.base_position),
                              f"a base from which the camera reaches its aim {np.round(aim, 3).tolist()} m "
                              f"as camera_controller says (it stays {miss:.3f} m away)", source)
        camera_chains.append((aim, camera.link_points(q)))
    _check_clearance(params, camera_chains, others + [("cutting_arm", *knife) for knife in knives[1:]], source)
