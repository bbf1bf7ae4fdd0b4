"""The LWR model: Table I kinematics, Jacobians, dynamics identities, inertia validity, errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arms_cell.errors import ModelFileError
from arms_cell.model.mdh import load_description
from arms_cell.model.robot import ArmModel
from arms_cell.model.urdf_gen import urdf_text
from arms_cell.resources import share_path

# Table I of the paper: (d, alpha, r) for j = 1..7; r_7 is the tool offset.
TABLE_I = [
    (0.0, 0.0, 0.0),
    (0.0, np.pi / 2, 0.0),
    (0.0, -np.pi / 2, 0.4),
    (0.0, -np.pi / 2, 0.0),
    (0.0, np.pi / 2, 0.39),
    (0.0, np.pi / 2, 0.0),
    (0.0, -np.pi / 2, None),
]
BASES = {"cutting": np.zeros(3), "pulling": np.array([0.0, 0.4, 0.0])}


def mdh_transform(d: float, alpha: float, theta: float, r: float) -> np.ndarray:
    """Khalil-Kleinfinger: Rot_x(alpha) Trans_x(d) Rot_z(theta) Trans_z(r), written out."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, d],
            [ca * st, ca * ct, -sa, -r * sa],
            [sa * st, sa * ct, ca, r * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def mdh_tool_pose(q: np.ndarray, r7: float, base: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = base
    for (d, alpha, r), theta in zip(TABLE_I, q):
        pose = pose @ mdh_transform(d, alpha, theta, r7 if r is None else r)
    return pose


@pytest.fixture(scope="module")
def arms() -> dict[str, ArmModel]:
    return {
        "cutting": ArmModel(share_path("urdf", "lwr4_knife.urdf"), "knife_tip", BASES["cutting"]),
        "pulling": ArmModel(share_path("urdf", "lwr4_gripper.urdf"), "gripper_tip", BASES["pulling"]),
    }


def random_postures(model: ArmModel, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(model.limits.lower, model.limits.upper, size=(n, model.dof))


@pytest.mark.parametrize("name", ["cutting", "pulling"])
def test_tool_pose_matches_table_i(arms: dict[str, ArmModel], name: str) -> None:
    model = arms[name]
    tool = load_description().tools["knife" if name == "cutting" else "gripper"]
    for q in random_postures(model, 200):
        rotation, position = model.tool_pose(q)
        expected = mdh_tool_pose(q, tool.r7, BASES[name])
        np.testing.assert_allclose(rotation, expected[:3, :3], atol=1e-9)
        np.testing.assert_allclose(position, expected[:3, 3], atol=1e-9)


def test_jacobian_matches_finite_differences(arms: dict[str, ArmModel]) -> None:
    model = arms["cutting"]
    eps = 1e-6
    for q in random_postures(model, 20, seed=1):
        jac = model.jacobian(q)
        rotation, position = model.tool_pose(q)
        for k in range(model.dof):
            dq = np.zeros(model.dof)
            dq[k] = eps
            r_plus, p_plus = model.tool_pose(q + dq)
            r_minus, p_minus = model.tool_pose(q - dq)
            np.testing.assert_allclose(jac[:3, k], (p_plus - p_minus) / (2 * eps), atol=1e-7)
            # angular velocity in world axes: R_dot R^T = [omega]x
            omega = pin.log3(r_plus @ r_minus.T) / (2 * eps)
            np.testing.assert_allclose(jac[3:, k], omega, atol=1e-7)


def test_jdot_qdot_matches_finite_differences(arms: dict[str, ArmModel]) -> None:
    model = arms["pulling"]
    rng = np.random.default_rng(2)
    eps = 1e-6
    for q in random_postures(model, 20, seed=3):
        v = rng.uniform(-1.0, 1.0, model.dof)
        # d/dt (J(q) q_dot) along q(t) = q + t q_dot with q_ddot = 0
        expected = (model.jacobian(q + eps * v) @ v - model.jacobian(q - eps * v) @ v) / (2 * eps)
        np.testing.assert_allclose(model.jdot_qdot(q, v), expected, atol=1e-6)
        state = model.state(q, v)
        np.testing.assert_allclose(state.jdot_qdot, expected, atol=1e-6)
        np.testing.assert_allclose(state.jacobian, model.jacobian(q), atol=1e-12)


def test_state_is_one_pass_of_the_separate_terms_and_is_kept_for_the_same_state(arms: dict[str, ArmModel]) -> None:
    model = arms["cutting"]
    rng = np.random.default_rng(9)
    for q in random_postures(model, 10, seed=10):
        v = rng.uniform(-1.0, 1.0, model.dof)
        state = model.state(q, v)
        rotation, position = model.tool_pose(q)
        np.testing.assert_allclose(state.rotation, rotation, atol=1e-15)
        np.testing.assert_allclose(state.position, position, atol=1e-15)
        np.testing.assert_allclose(state.mass_matrix, model.mass_matrix(q), atol=1e-13)
        np.testing.assert_array_equal(state.mass_matrix, state.mass_matrix.T)
        np.testing.assert_allclose(state.nonlinear, model.nonlinear_effects(q, v), atol=1e-12)
        np.testing.assert_allclose(state.twist, model.jacobian(q) @ v, atol=1e-14)
        assert model.state(q.copy(), v.copy()) is state  # the same (q, q_dot): the kept state
        other = model.state(q, v + 1e-9)
        assert other is not state and not np.array_equal(other.nonlinear, state.nonlinear)


def test_rnea_equals_a_qddot_plus_h(arms: dict[str, ArmModel]) -> None:
    model = arms["cutting"]
    rng = np.random.default_rng(4)
    for q in random_postures(model, 30, seed=5):
        v, a = rng.normal(size=model.dof), rng.normal(size=model.dof)
        tau = model.inverse_dynamics(q, v, a)
        np.testing.assert_allclose(tau, model.mass_matrix(q) @ a + model.nonlinear_effects(q, v), atol=1e-9)
        # gravity is H at rest
        np.testing.assert_allclose(model.gravity(q), model.nonlinear_effects(q, np.zeros(7)), atol=1e-12)
        # the wrench term of eq. (2)
        wrench = rng.normal(size=6)
        np.testing.assert_allclose(
            model.inverse_dynamics(q, v, a, wrench), tau + model.jacobian(q).T @ wrench, atol=1e-9
        )


def test_mass_matrix_symmetric_positive_definite(arms: dict[str, ArmModel]) -> None:
    for model in arms.values():
        for q in random_postures(model, 50, seed=6):
            mass = model.mass_matrix(q)
            np.testing.assert_allclose(mass, mass.T, atol=1e-14)
            assert np.linalg.eigvalsh(mass).min() > 0.0


def test_inertia_tensors_are_physically_valid() -> None:
    for j, link in enumerate(load_description().links, start=1):
        assert link.mass > 0.0, f"link {j} mass"
        np.testing.assert_allclose(link.inertia, link.inertia.T, atol=1e-15)
        principal = np.linalg.eigvalsh(link.inertia)
        assert principal.min() > 0.0, f"link {j} inertia not positive definite: {principal}"
        a, b, c = principal
        assert a + b >= c and b + c >= a and a + c >= b, f"link {j} violates the triangle inequality"


def test_limits_are_read_from_the_urdf(arms: dict[str, ArmModel]) -> None:
    limits = arms["cutting"].limits
    np.testing.assert_allclose(np.degrees(limits.upper), [170, 120, 170, 120, 170, 120, 170])
    np.testing.assert_allclose(limits.lower, -limits.upper)
    np.testing.assert_allclose(limits.effort, [176, 176, 100, 100, 100, 38, 38])
    np.testing.assert_allclose(np.degrees(limits.velocity), [110, 110, 128, 128, 204, 184, 184])


def test_committed_urdfs_match_the_generator() -> None:
    description = load_description()
    for tool in description.tools.values():
        committed = share_path("urdf", tool.urdf).read_text()
        assert committed == urdf_text(description, tool), f"regenerate urdf/{tool.urdf} (make urdf)"


def test_missing_urdf_names_the_file(tmp_path) -> None:
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ModelFileError, match="nope.urdf: URDF file not found"):
        ArmModel(missing, "knife_tip")


def test_malformed_urdf_names_the_file_and_problem(tmp_path) -> None:
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelFileError, match="broken.urdf: malformed URDF XML"):
        ArmModel(broken, "knife_tip")


def test_unknown_tool_frame_lists_frames() -> None:
    with pytest.raises(ModelFileError, match="no frame 'blade'.*knife_tip"):
        ArmModel(share_path("urdf", "lwr4_knife.urdf"), "blade")


def test_malformed_description_names_the_file(tmp_path) -> None:
    bad = tmp_path / "lwr.yaml"
    bad.write_text("mdh: {alpha: [0, 1]}\n")
    with pytest.raises(ModelFileError, match="lwr.yaml"):
        load_description(bad)
