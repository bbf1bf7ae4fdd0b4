"""The camera arm (§II-D): its URDF's REP 103 frames, its pose task in PyBullet, its preflight."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from arms_cell.cell.preflight import check_cell
from arms_cell.cell.tasks import CameraArmTask, camera_view
from arms_cell.config import CellParams, load_cell_params
from arms_cell.control.reference_filter import CriticallyDampedFilter
from arms_cell.control.trajectory import PassageTrajectory
from arms_cell.errors import ConfigError
from arms_cell.model.arms import load_arm
from arms_cell.model.clearance import link_clearance
from arms_cell.sim.bullet_arm import BulletArm
from arms_cell.supervisor.passages import Phase, Segment, hold_segment
from arms_cell.supervisor.segment_codec import SupervisorTick

PARAMS = load_cell_params(assignments=["vision.source=camera"])
DT = PARAMS.dt


def test_the_camera_arm_is_in_the_cell_only_when_it_carries_the_camera() -> None:
    assert CellParams().arm_names == ("cutting_arm", "pulling_arm")
    assert PARAMS.arm_names == ("cutting_arm", "pulling_arm", "camera_arm")
    assert PARAMS.arm("camera_arm").tool_frame == "camera_color_optical_frame"


def test_the_optical_frame_follows_rep_103_and_is_aimed_at_the_meat_at_the_start() -> None:
    model = load_arm(PARAMS.camera_arm)
    q = np.asarray(PARAMS.camera_arm.initial_posture)
    pin.framesForwardKinematics(model.model, model.data, q)
    body = model.data.oMf[model.model.getFrameId("camera_link")].rotation
    flange = model.data.oMi[7].rotation
    optical, position = model.tool_pose(q)
    np.testing.assert_allclose(body[:, 0], flange[:, 2], atol=1e-9)  # body x forward, along z_7
    np.testing.assert_allclose(optical[:, 2], body[:, 0], atol=1e-9)  # optical z = body x
    np.testing.assert_allclose(optical[:, 0], -body[:, 1], atol=1e-9)  # optical x = -body y
    np.testing.assert_allclose(optical[:, 1], -body[:, 2], atol=1e-9)  # optical y = -body z
    view = camera_view(PARAMS.camera_controller, 0.0, 0.0)[0]
    assert optical[:, 2] @ view[:, 2] > 0.999 and optical[2, 2] < -0.9  # down, leaning view_tilt toward -x
    seen = position + optical[:, 2] * (PARAMS.camera_controller.aim_height - position[2]) / optical[2, 2]
    geometry = PARAMS.tissue.geometry
    assert geometry.x_min < seen[0] < geometry.x_max and geometry.outer_y_a < seen[1] < geometry.outer_y_b
    # at the start the task asks for the pose of the initial posture (the knife held at its start)
    task = CameraArmTask(model, PARAMS.camera_controller, q)
    knife = load_arm(PARAMS.cutting_arm).tool_pose(np.asarray(PARAMS.cutting_arm.initial_posture))
    tick = SupervisorTick(0, Phase.WAIT, 0, 0.0, hold_segment(knife[1], knife[0]))
    np.testing.assert_allclose(task.aim(0.0, tick), position, atol=5e-5)
    np.testing.assert_allclose(optical, view, atol=1e-4)


def test_the_reference_filter_is_exact_and_does_not_overshoot_a_step() -> None:
    """Against x(t) = u (1 - (1 + t/T) exp(-t/T)) for a step u from rest; a ramp lags 2 T c."""
    smoothing = CriticallyDampedFilter(0.15)
    smoothing.update(0.0, np.zeros(1))
    times = np.arange(1, 2001) * DT
    out = np.array([smoothing.update(t, np.ones(1))[0][0] for t in times])
    np.testing.assert_allclose(out, 1.0 - (1.0 + (times - DT) / 0.15) * np.exp(-(times - DT) / 0.15), atol=1e-12)
    assert np.all(np.diff(out) >= 0.0) and out.max() <= 1.0
    ramp = CriticallyDampedFilter(0.15)
    for t in times:
        x, v, _ = ramp.update(t, np.array([0.08 * t]))
    # 2 T c, and half a period more: each period holds the input of its start
    assert 0.08 * times[-1] - x[0] == pytest.approx(2 * 0.15 * 0.08 + 0.08 * DT / 2, abs=1e-6)
    assert v[0] == pytest.approx(0.08, abs=1e-5)  # the start decays as (1 + t/T) exp(-t/T)


class CameraArmInBullet:
    """The camera arm alone in PyBullet (DIRECT, gravity, 1 kHz torque control) driven by the task."""

    def __init__(self) -> None:
        self.client = BulletClient(pybullet.DIRECT)
        self.client.setGravity(0.0, 0.0, -PARAMS.sim.gravity)
        self.client.setTimeStep(DT)
        self.model = load_arm(PARAMS.camera_arm)
        q0 = np.asarray(PARAMS.camera_arm.initial_posture)
        self.arm = BulletArm(self.client, "camera_arm", self.model, q0)
        self.task = CameraArmTask(self.model, PARAMS.camera_controller, q0)

    def run(self, ticks, steps: int, start: int = 0) -> dict[str, np.ndarray]:
        """Steps ``start`` .. ``start + steps``; ``ticks(k)`` is the tick of step k. Returns, at
        each step, the position reference, the camera's position and its angle off straight down
        and rotation error (rad)."""
        reference, position, tilt, rotation_error = [], [], [], []
        for k in range(start, start + steps):
            q, v = self.arm.joint_state()
            self.arm.apply_torque(self.task.command(k * DT, q, v, ticks(k)).torque)
            self.client.stepSimulation()
            rotation, p = self.model.tool_pose(q)
            position.append(p)
            reference.append(self.task.reference.position.copy())
            tilt.append(np.arccos(np.clip(rotation[:, 2] @ self.task.rotation[:, 2], -1.0, 1.0)))
            rotation_error.append(np.linalg.norm(pin.log3(self.task.rotation @ rotation.T)))
        return {"reference": np.array(reference), "position": np.array(position), "tilt": np.array(tilt),
                "rotation_error": np.array(rotation_error)}


def test_the_camera_follows_a_passage_aimed_ahead_of_the_knife() -> None:
    geometry = PARAMS.tissue.geometry
    coeffs = np.array([geometry.surface_y + geometry.surface_x**2, -2 * geometry.surface_x, 1.0])
    passage = PassageTrajectory.with_mean_speed(coeffs, geometry.x_min - 0.006, geometry.x_max + 0.006,
                                                geometry.top - 0.001, PARAMS.supervisor.cut_speed)
    tick = SupervisorTick(0, Phase.CUT, 1, geometry.top, Segment(Phase.CUT, 0.5, passage, 1))
    cell = CameraArmInBullet()
    out = cell.run(lambda k: tick, int((passage.duration + 1.5) / DT))
    # measured: 2.7e-5 m, 5.3e-5 rad and 5.6e-5 rad, all from the start (the initial posture is given
    # to 1e-4 rad: 25 um and 53 urad off the first aim); the bounds leave a factor 2-4
    assert np.linalg.norm(out["position"] - out["reference"], axis=1).max() < 1e-4
    assert out["tilt"].max() < 2e-4 and out["rotation_error"].max() < 2e-4
    assert cell.task.controller.saturation_count == 0
    # the camera went over the whole aim range, ahead of the knife (knife x + lead, clamped)
    control = PARAMS.camera_controller
    assert out["position"][:, 0].min() == pytest.approx(camera_view(control, control.aim_x_min, 0.0)[1][0], abs=1e-4)
    assert out["position"][-1, 0] == pytest.approx(camera_view(control, control.aim_x_max, 0.0)[1][0], abs=1e-4)


def test_the_camera_settles_after_a_step_of_its_aim_without_overshoot() -> None:
    cell = CameraArmInBullet()
    rotation = np.diag([-1.0, 1.0, -1.0])
    before = SupervisorTick(0, Phase.WAIT, 0, 0.0, hold_segment(np.array([0.30, 0.19, 0.38]), rotation))
    after = SupervisorTick(0, Phase.WAIT, 0, 0.0, hold_segment(np.array([0.36, 0.21, 0.38]), rotation))
    cell.run(lambda k: before, 300)
    out = cell.run(lambda k: after, 2000, start=300)
    final = camera_view(PARAMS.camera_controller, 0.36 + PARAMS.camera_controller.lead, 0.21)[1]
    # measured: no overshoot (2.6 um short after 2 s), tracking 7e-5 m at the step's fastest
    # (0.25 m/s, 4.4 m/s^2 for a 0.1 m step with T = 0.15 s), tilt 1.4e-6 rad (measured before the view
    # tilt and with a 0.1 m step; this step is 0.06 m)
    assert out["position"][:, 0].max() - final[0] < 1e-5
    assert np.linalg.norm(out["position"][-1] - final) < 1e-5
    assert np.linalg.norm(out["position"] - out["reference"], axis=1).max() < 2e-4
    assert out["tilt"].max() < 1e-4 and cell.task.controller.saturation_count == 0


def test_the_default_camera_arm_passes_the_preflight_with_its_clearance() -> None:
    check_cell(PARAMS)
    model, cutting = load_arm(PARAMS.camera_arm), load_arm(PARAMS.cutting_arm)
    clearance = link_clearance(model.link_points(np.asarray(PARAMS.camera_arm.initial_posture)),
                               cutting.link_points(np.asarray(PARAMS.cutting_arm.initial_posture)), 0.06)
    assert clearance == pytest.approx(0.227, abs=1e-3)


@pytest.mark.parametrize("base", [[0.0, 0.0, 0.0], [0.9, 0.2, 0.0]], ids=["at_the_cutting_arm", "on_the_floor"])
def test_a_camera_base_into_another_arm_is_refused(base) -> None:
    params = dataclasses.replace(PARAMS, camera_arm=dataclasses.replace(PARAMS.camera_arm, base_position=tuple(base)))
    with pytest.raises(ConfigError, match=r"camera_arm\.base_position.*clearance -?0\.\d+ m to the (cutting|pulling)_arm"):
        check_cell(params)


def test_a_camera_too_low_over_the_knife_is_refused() -> None:
    """At 0.55 m the camera arm's wrist would meet the cutting arm's over the approach height."""
    params = dataclasses.replace(PARAMS, camera_controller=dataclasses.replace(PARAMS.camera_controller,
                                                                               camera_height=0.55))
    with pytest.raises(ConfigError, match=r"camera_arm\.base_position.*clearance"):
        check_cell(params)


def test_aims_the_camera_arm_reaches_only_past_its_joint_limits_are_refused() -> None:
    """At aim_x_max 0.55 m the camera (0.71 m from the base in x) folds joint 4 to 122 deg (limit 120)."""
    params = dataclasses.replace(PARAMS, camera_controller=dataclasses.replace(PARAMS.camera_controller,
                                                                               aim_x_max=0.55))
    with pytest.raises(ConfigError, match=r"camera_arm\.base_position.*within the joint limits \(joints \[4\]"):
        check_cell(params)
