"""Control laws on the pinocchio model, without meat: tracking, null-space damping, force."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from arms_cell.control.brake import brake_torque
from arms_cell.control.cartesian import HoldTarget, joint_torque
from arms_cell.config import CellParams
from arms_cell.config.cell import load_cell_params
from arms_cell.control.computed_torque import ComputedTorqueController, PredictiveCorrection, ValleyShape, guide_y_at
from arms_cell.control.impedance import ImpedanceController
from arms_cell.control.trajectory import PassageTrajectory
from arms_cell.model.arms import load_arm

DT = 1e-3


def damped_pinv(jacobian: np.ndarray, damping: float) -> np.ndarray:
    """J+ = J^T (J J^T + damping^2 I)^-1."""
    return jacobian.T @ np.linalg.inv(jacobian @ jacobian.T + damping**2 * np.eye(jacobian.shape[0]))


@pytest.fixture(scope="module")
def cell_params() -> CellParams:
    return CellParams()


def step(model, q, v, tau, wrench=None):
    """Semi-implicit Euler of the rigid arm: A q_ddot + H + J^T h = tau."""
    if wrench is not None:
        tau = tau - model.jacobian(q).T @ wrench
    a = pin.aba(model.model, model.data, q, v, tau)
    v = v + DT * a
    return q + DT * v, v


def test_computed_torque_tracks_a_passage_in_free_space(cell_params) -> None:
    model = load_arm(cell_params.cutting_arm)
    q = np.array(cell_params.cutting_arm.initial_posture)
    v = np.zeros(7)
    _, p0 = model.tool_pose(q)
    # a curved passage starting under the knife: y = y0 + (x - x0)^2, at the knife's height
    coeffs = np.array([p0[1] + p0[0] ** 2, -2 * p0[0], 1.0])  # [a0, a1, a2]
    trajectory = PassageTrajectory(coeffs, p0[0], p0[0] + 0.25, p0[2], 4.0)
    controller = ComputedTorqueController(model, cell_params.cutting_controller, q)
    errors = []
    for k in range(int(4.5 / DT)):
        target = trajectory.sample(k * DT)
        out = controller.torque(q, v, target)
        q, v = step(model, q, v, out.torque)
        rotation, position = model.tool_pose(q)
        errors.append(np.linalg.norm(position - trajectory.sample((k + 1) * DT).position))
    assert max(errors) < 2e-4, f"max tracking error {max(errors):.2e} m"
    assert np.linalg.norm(position - trajectory.end) < 1e-5
    assert controller.saturation_count == 0


def test_null_space_damping_reduces_self_motion(cell_params) -> None:
    model = load_arm(cell_params.cutting_arm)
    q0 = np.array(cell_params.cutting_arm.initial_posture)
    jac = model.jacobian(q0)
    projector = np.eye(7) - damped_pinv(jac, 0.0) @ jac
    v0 = projector @ np.ones(7)
    v0 *= 0.5 / np.linalg.norm(v0)  # 0.5 rad/s of pure self-motion
    rotation, position = model.tool_pose(q0)
    hold = HoldTarget(position, rotation)
    residual = {}
    for damping in (0.0, 10.0):
        params = dataclasses.replace(cell_params.cutting_controller, null_damping=damping)
        controller = ComputedTorqueController(model, params, q0)
        q, v = q0.copy(), v0.copy()
        for _ in range(int(0.5 / DT)):
            q, v = step(model, q, v, controller.torque(q, v, hold).torque)
        jac = model.jacobian(q)
        residual[damping] = np.linalg.norm((np.eye(7) - damped_pinv(jac, 0.0) @ jac) @ v)
    assert residual[10.0] < 0.05 * residual[0.0], residual
    assert residual[0.0] > 0.2  # undamped self-motion persists


def test_impedance_reaches_the_set_force_against_a_spring(cell_params) -> None:
    model = load_arm(cell_params.pulling_arm)
    q = np.array(cell_params.pulling_arm.initial_posture)
    v = np.zeros(7)
    rotation, anchor = model.tool_pose(q)
    controller = ImpedanceController(model, cell_params.pulling_controller, q)
    controller.pulling = True
    k_env = 4000.0  # N/m, spring from the anchor to the tool: h = k (p - anchor)
    reference = HoldTarget(anchor.copy(), rotation)
    forces = []
    for _ in range(int(2.0 / DT)):
        _, p = model.tool_pose(q)
        h = np.concatenate([k_env * (p - anchor), np.zeros(3)])
        out = controller.torque(q, v, reference, h)
        q, v = step(model, q, v, out.torque, wrench=h)
        forces.append(h[:3])
    final = np.mean(forces[-200:], axis=0)
    assert final[1] == pytest.approx(100.0, rel=0.01)
    assert abs(final[0]) < 1.0 and abs(final[2]) < 1.0
    # the tool moved along +y by F/k
    assert model.tool_pose(q)[1][1] - anchor[1] == pytest.approx(100.0 / k_env, rel=0.02)


@pytest.mark.parametrize("with_wrench", [False, True])
def test_the_brake_decelerates_every_joint_at_the_same_rate(cell_params, with_wrench) -> None:
    """tau = A (-r q_dot) + H + J^T h gives q_ddot = -r q_dot exactly, under a tool wrench too."""
    model = load_arm(cell_params.pulling_arm)
    q = np.array(cell_params.pulling_arm.initial_posture)
    v = np.random.default_rng(3).uniform(-0.5, 0.5, 7)
    h = np.array([0.0, 100.0, -20.0, 0.0, 0.0, 0.0]) if with_wrench else None
    rate = 20.0
    tau = brake_torque(model, q, v, rate, h)
    applied = tau - model.jacobian(q).T @ h if with_wrench else tau
    np.testing.assert_allclose(pin.aba(model.model, model.data, q, v, applied), -rate * v, atol=1e-9)
    speeds = [np.abs(v).max()]
    for _ in range(int(0.5 / DT)):
        q, v = step(model, q, v, brake_torque(model, q, v, rate, h), wrench=h)
        speeds.append(np.abs(v).max())
    # 0.5 s at 20 1/s: exp(-10), within the Euler step's error
    assert speeds[-1] < 1e-4 * speeds[0] and all(b <= a for a, b in zip(speeds, speeds[1:]))


@pytest.mark.parametrize("with_wrench", [False, True])
def test_joint_torque_is_eqs_16_17_as_written(cell_params, with_wrench) -> None:
    """w = J+ w_x + (I - J+ J) Z with J+ formed, tau = A w + H (+ J^T h), clamped: what the
    one-solve form computes, to rounding."""
    model = load_arm(cell_params.cutting_arm)
    gains = dataclasses.replace(cell_params.cutting_controller, null_stiffness=5.0, pinv_damping=0.05)
    rng = np.random.default_rng(8)
    q_rest = np.array(cell_params.cutting_arm.initial_posture)
    for _ in range(10):
        q, v, w_x = q_rest + rng.uniform(-0.5, 0.5, 7), rng.uniform(-1.0, 1.0, 7), rng.normal(0.0, 5.0, 6)
        h = rng.normal(0.0, 50.0, 6) if with_wrench else None
        state = model.state(q, v)
        jac_pinv = damped_pinv(state.jacobian, gains.pinv_damping)
        secondary = -gains.null_damping * v + gains.null_stiffness * (q_rest - q)
        w = jac_pinv @ w_x + (np.eye(7) - jac_pinv @ state.jacobian) @ secondary
        tau = state.mass_matrix @ w + state.nonlinear + (state.jacobian.T @ h if with_wrench else 0.0)
        limit = np.full(7, 0.5 * np.median(np.abs(tau)))  # some joints clamped
        out = joint_torque(state, q, v, w_x, gains, q_rest, limit, wrench=h)
        np.testing.assert_allclose(out.joint_acceleration, w, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(out.torque, np.clip(tau, -limit, limit), rtol=1e-10, atol=1e-10)
        assert out.saturated
        assert not joint_torque(state, q, v, w_x, gains, q_rest, 2 * np.abs(tau), wrench=h).saturated


def test_predictor_on_a_line_moving_at_constant_speed_has_zero_lag() -> None:
    """Lines at 30 Hz of a valley moving at 20 mm/s, each arriving 10 ms after its image:
    at every control period Δy is the offset now (not at the image), Δẏ the speed, Δÿ zero."""
    correction = PredictiveCorrection(window=0.2, horizon=0.05, bound=0.05)
    speed, offset = 0.02, 0.003
    for k in range(600):
        t = k * DT
        stamp = math.floor((t - 0.01) * 30.0) / 30.0  # the last image usable at t
        if stamp >= 0.0:
            correction.measure(stamp, offset + speed * stamp)
        if t > 0.1:
            delta, rate, acceleration = correction.predict(t)
            assert delta == pytest.approx(offset + speed * t, abs=1e-12)
            assert rate == pytest.approx(speed, abs=1e-9) and acceleration == pytest.approx(0.0, abs=1e-6)


def test_predictor_follows_constant_acceleration_starts_from_the_first_line_and_is_bounded() -> None:
    correction = PredictiveCorrection(window=0.2, horizon=0.05, bound=0.05)
    assert correction.predict(0.0) == (0.0, 0.0, 0.0)
    correction.measure(0.0, 0.004)
    assert correction.predict(0.03) == (0.004, 0.0, 0.0)  # one line: Δy from it at once
    for j in range(1, 8):
        correction.measure(j / 30.0, 0.004 + 0.5 * 0.3 * (j / 30.0) ** 2)
    delta, rate, acceleration = correction.predict(0.25)
    assert delta == pytest.approx(0.004 + 0.15 * 0.25 ** 2) and rate == pytest.approx(0.3 * 0.25)
    assert acceleration == pytest.approx(0.3)
    correction.measure(7 / 30.0, 0.01)  # not newer than the last: ignored
    correction.measure(0.2, 1.0)
    assert correction.last_stamp == 7 / 30.0
    held = correction.predict(0.5)  # no line since 7/30 s: held from 7/30 + 0.05 s, no feed-forward
    assert held == (pytest.approx(0.004 + 0.15 * (7 / 30.0 + 0.05) ** 2), 0.0, 0.0)
    bounded = PredictiveCorrection(window=0.2, horizon=0.05, bound=0.02)
    bounded.measure(0.0, 1.0)
    assert bounded.predict(0.0) == (0.02, 0.0, 0.0)


def test_a_lost_line_is_held_or_returns_to_the_plan_after_the_return_time() -> None:
    """Lines at 30 Hz up to 0.3 s, then none: without a return time Δy is held to the end; with
    T = 0.05 s it is held for T past the horizon, then falls as exp(−(age − horizon − T) / T)."""
    held, returning = (PredictiveCorrection(window=0.2, horizon=0.05, bound=0.05, return_time=T) for T in (0.0, 0.05))
    for j in range(10):
        for correction in (held, returning):
            correction.measure(j / 30.0, 0.003)
    last = 9 / 30.0
    for age in (0.0, 0.05, 0.1):  # within horizon + T: both held, no feed-forward past the horizon
        assert held.predict(last + age)[0] == pytest.approx(0.003) == returning.predict(last + age)[0]
    for age in (0.15, 0.2, 1.0):
        assert held.predict(last + age) == (pytest.approx(0.003), 0.0, 0.0)
        expected = 0.003 * math.exp(-(age - 0.1) / 0.05)
        assert returning.predict(last + age) == (pytest.approx(expected, rel=1e-9), 0.0, 0.0)
    returning.measure(last + 1.0, 0.002)  # a line again: Δy from it at once
    assert returning.predict(last + 1.0)[0] == pytest.approx(0.002)


def test_the_line_lost_returns_to_the_plan_with_the_camera_only_by_default() -> None:
    """correction_lost auto: Δy returns with vision.source camera, is held with the geometric line."""
    assert load_cell_params(assignments=["vision.source=camera"]).correction_returns
    assert not load_cell_params().correction_returns
    assert not load_cell_params(assignments=["vision.source=camera", "cutting_controller.correction_lost=hold"]).correction_returns
    assert load_cell_params(assignments=["cutting_controller.correction_lost=return"]).correction_returns


def valley_offset(x: float) -> float:
    """A valley whose offset from a straight plan y^d = 0.2 m grows along x (m)."""
    return 0.002 + 0.05 * (x - 0.3)


def seen_line(x_from: float, offset=valley_offset) -> np.ndarray:
    """The line seen at the knife's level from ``x_from`` on (m): the valley, plan + offset."""
    xs = np.linspace(x_from, 0.55, 40)
    return np.column_stack([xs, [0.2 + offset(x) for x in xs], np.full_like(xs, 0.349)])


def test_the_valleys_shape_carries_the_offset_measured_ahead_to_the_knife() -> None:
    """Lines taken while the knife moves along +x, each measured 20 mm ahead of the knife: the
    shape from the measured point back to the knife is the one those lines saw."""
    shape, plan = ValleyShape(window=0.2), (lambda x: 0.2)
    assert shape.between(0.35, 0.37, 1.0, plan, 0.02) is None  # no line yet
    for j in range(10):  # the knife at 0.30 + 3 mm per frame
        knife = 0.30 + 0.003 * j
        shape.add(j / 30.0, knife + 0.02, seen_line(knife + 0.01))
    x_knife = 0.30 + 0.003 * 9 + 0.001
    expected = valley_offset(x_knife) - valley_offset(x_knife + 0.02)
    assert shape.between(x_knife, x_knife + 0.02, 1.0, plan, 0.02) == pytest.approx(expected, abs=1e-12)
    # a line measured beyond the knife's x (it no longer saw the knife's x ahead) does not count,
    # nor one more than the window older than the newest that does
    shape.add(0.4, x_knife + 0.005, seen_line(x_knife + 0.004, lambda x: 0.01))
    old = ValleyShape(window=0.05)
    old.add(0.0, 0.30, seen_line(0.29, lambda x: -0.01))
    old.add(0.1, 0.31, seen_line(0.30))
    assert shape.between(x_knife, x_knife + 0.02, 1.0, plan, 0.02) == pytest.approx(expected, abs=1e-12)
    assert old.between(0.32, 0.34, 1.0, plan, 0.02) == pytest.approx(valley_offset(0.32) - valley_offset(0.34))
    assert shape.between(0.29, 0.31, 1.0, plan, 0.02) is None  # every line was measured beyond x = 0.29
    shape.reset()
    assert shape.between(x_knife, x_knife + 0.02, 1.0, plan, 0.02) is None


def test_guide_y_at_interpolates_inside_and_refuses_outside() -> None:
    line = np.array([[0.3, 0.20, 0.35], [0.4, 0.22, 0.35], [0.5, 0.20, 0.35]])
    assert guide_y_at(line, 0.35) == pytest.approx((0.35, 0.21))
    assert guide_y_at(line, 0.29) is None and guide_y_at(line, 0.51) is None
    assert guide_y_at(line, 0.29, reach=0.02) == pytest.approx((0.3, 0.20))  # the nearest point ahead


def test_guide_y_at_uses_only_the_points_at_the_knifes_level() -> None:
    """The line's end drops to the table level (another level's y): it does not count at z = 0.349."""
    line = np.array([[0.3, 0.20, 0.35], [0.4, 0.22, 0.35], [0.5, 0.20, 0.35], [0.55, 0.19, 0.27]])
    assert guide_y_at(line, 0.52) == pytest.approx((0.52, 0.196))
    assert guide_y_at(line, 0.52, 0.349, 0.005) is None
    assert guide_y_at(line, 0.45, 0.349, 0.005) == pytest.approx((0.45, 0.21))


def test_when_the_pull_ends_the_pulling_arm_holds_where_it_is(cell_params) -> None:
    """Pulled 5 cm out against a 2000 N/m piece, then the piece comes free and the pull ends:
    the tool stays there (it does not drag the freed piece back to the attachment's start)."""
    from arms_cell.cell.tasks import PullingArmTask
    from arms_cell.supervisor.segment_codec import initial_tick

    model = load_arm(cell_params.pulling_arm)
    q = np.array(cell_params.pulling_arm.initial_posture)
    v = np.zeros(7)
    task = PullingArmTask(model, cell_params.pulling_controller, q)
    rotation, start = model.tool_pose(q)
    pulling = initial_tick(start, rotation)
    ended = dataclasses.replace(pulling, pulling=False)
    held = start
    for k in range(int(2.5 / DT)):
        position = model.tool_pose(q)[1]
        free = k * DT >= 1.5
        if k == int(1.5 / DT):
            held = position.copy()
        h = np.zeros(6) if free else np.concatenate([2000.0 * (position - start), np.zeros(3)])
        q, v = step(model, q, v, task.command(q, v, h, ended if free else pulling).torque, wrench=h)
    assert held[1] - start[1] == pytest.approx(0.05, abs=3e-3)
    np.testing.assert_allclose(model.tool_pose(q)[1], held, atol=5e-3)
    assert task.travel(held) == pytest.approx(held[1] - start[1])


@pytest.mark.parametrize("reads_at_knife, offset", [(True, 0.001), (False, 0.003)])
def test_the_correction_reads_the_line_at_the_knife_or_ahead_of_it(cell_params, reads_at_knife: bool,
                                                                   offset: float) -> None:
    """The geometric line of the level cut is read at the knife; the camera's, which ends at the
    cutting front, correction_lookahead (2 cm) ahead: on a valley offset from the plan by 1 mm up
    to 1 cm past the knife and 3 mm beyond, Δy is the one or the other."""
    model = load_arm(cell_params.cutting_arm)
    q = np.array(cell_params.cutting_arm.initial_posture)
    rotation, knife = model.tool_pose(q)
    xs = np.linspace(knife[0] - 0.1, knife[0] + 0.1, 201)
    line = np.column_stack([xs, 0.2 + np.where(xs < knife[0] + 0.01, 0.001, 0.003), np.full_like(xs, knife[2])])
    controller = ComputedTorqueController(model, cell_params.cutting_controller, q, reads_at_knife=reads_at_knife)
    target = controller.corrected(HoldTarget(knife, rotation), model.state(q, np.zeros(7)), line, 0.0,
                                  lambda x: 0.2, 0.0)
    assert target.position[1] - knife[1] == pytest.approx(offset, abs=1e-12)


def test_the_geometric_line_is_read_at_the_knife_and_the_cameras_ahead() -> None:
    assert load_cell_params().correction_at_knife
    assert not load_cell_params(assignments=["vision.source=camera"]).correction_at_knife
