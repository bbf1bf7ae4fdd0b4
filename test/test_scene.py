"""The PyBullet scene: the arms match the model, bad torques never reach the engine."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from arms_cell.config import CellParams
from arms_cell.config.supervisor import SupervisorParams
from arms_cell.control.motion import LinearMove
from arms_cell.control.trajectory import PassageTrajectory, R_INIT
from arms_cell.sim.bullet_arm import CommandError
from arms_cell.sim.scene import Scene
from arms_cell.supervisor.passages import Phase, Supervisor
from arms_cell.supervisor.segment_codec import SegmentDecodeError, decode, encode


@pytest.fixture()
def scene():
    scene = Scene(CellParams())
    yield scene
    scene.close()


def hold(scene: Scene) -> dict[str, np.ndarray]:
    return {arm: model.gravity(scene.reading(arm).q) for arm, model in scene.models.items()}


def test_pybullet_link_pose_matches_pinocchio(scene: Scene) -> None:
    for arm, bullet in scene.arms.items():
        state = scene.client.getLinkState(bullet.body, bullet.tool_link, computeForwardKinematics=1)
        np.testing.assert_allclose(state[4], scene.reading(arm).tool_position, atol=1e-9)
        rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        np.testing.assert_allclose(rotation, scene.reading(arm).tool_rotation, atol=1e-9)


def test_gravity_compensation_holds_the_arms_at_rest(scene: Scene) -> None:
    q0 = {arm: scene.reading(arm).q.copy() for arm in scene.arms}
    for _ in range(500):
        torques = hold(scene)
        scene.step(torques, passage=0)
    drift = np.abs(scene.reading("cutting_arm").q - q0["cutting_arm"]).max()
    assert drift < 1e-3, drift  # the model in the controller is the plant


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_torque_is_rejected_before_the_engine(scene: Scene, bad: float) -> None:
    torques = hold(scene)
    tau = torques["cutting_arm"].copy()
    tau[3] = bad
    q_before = scene.reading("cutting_arm").q.copy()
    with pytest.raises(CommandError, match=r"cutting_arm: non-finite torque at joint index \[3\]"):
        scene.step({**torques, "cutting_arm": tau}, passage=0)
    assert scene.step_index == 0
    np.testing.assert_array_equal(scene.arms["cutting_arm"].joint_state()[0], q_before)


def test_wrong_length_torque_is_rejected(scene: Scene) -> None:
    with pytest.raises(CommandError, match="pulling_arm: torque command has 6 values, expected 7"):
        scene.step({**hold(scene), "pulling_arm": np.zeros(6)}, passage=0)


def test_torque_above_the_limit_is_clamped_and_counted(scene: Scene) -> None:
    torques = hold(scene)
    tau = torques["cutting_arm"].copy()
    tau[0] = 1e4
    scene.step({**torques, "cutting_arm": tau}, passage=0)
    assert scene.applied_torque["cutting_arm"][0] == 176.0
    assert scene.arms["cutting_arm"].guard.clamp_count == 1
    assert scene.arms["pulling_arm"].guard.clamp_count == 0


def test_segment_codec_round_trip_is_exact() -> None:
    supervisor = Supervisor(SupervisorParams(), np.array([0.22, 0.19, 0.38]), R_INIT)
    line = np.column_stack([np.linspace(0.25, 0.55, 9), 0.2 + (np.linspace(0.25, 0.55, 9) - 0.4) ** 2, np.full(9, 0.35)])
    carried: set[tuple[Phase, type]] = set()  # (phase, kind of motion) of the decoded ticks
    for t in np.arange(0.0, 6.0, 1e-3):
        supervisor.update(t, supervisor.target(t).position, 10, line, t)
        pulling = bool(t < 3.0)
        vector = encode(7, supervisor.phase, supervisor.passage_index, 0.35, supervisor.segment, pulling)
        tick = decode(vector)
        assert tick.phase is supervisor.phase and tick.step == 7 and tick.pulling is pulling
        assert tick.passage == supervisor.passage_index and tick.depth == 0.35
        assert type(tick.segment.motion) is type(supervisor.segment.motion)
        carried.add((tick.phase, type(tick.segment.motion)))
        for probe in (t, t + 0.37):
            a, b = supervisor.target(probe), tick.segment.sample(probe)
            np.testing.assert_array_equal(a.position, b.position)
            np.testing.assert_array_equal(a.rotation, b.rotation)
    # a passage's trajectory went through the codec too, not only straight moves
    assert (Phase.CUT, PassageTrajectory) in carried and (Phase.APPROACH, LinearMove) in carried, carried
    with pytest.raises(SegmentDecodeError, match="8\\+ finite numbers"):
        decode([0.0, 1.0, np.nan, 0, 1, 0, 0, 0])
    with pytest.raises(SegmentDecodeError, match="unknown phase code"):
        decode([0.0, 99.0, 0, 0, 1, 0, 0, 1.0])
