"""/sim/reset on the real sim process: back to the initial state at step 0, the commands held
for the old state forgotten, and the same commands then give the same states again."""

from __future__ import annotations

import numpy as np
import pytest
from std_srvs.srv import Trigger

from arms_cell.interfaces import topics
from sim_probe import ARMS, SimProbe

pytestmark = pytest.mark.integration

DOMAIN = 89
#: The torques of the two periods run before and after the reset (gravity moves the arms).
TORQUES = {"cutting_arm": [0.0] * 7, "pulling_arm": [0.0] * 7}
STALE = [5.0] * 7  # the pulling arm's command for step 2, held by the sim when it is reset


def state(probe: SimProbe, index: int) -> dict[str, np.ndarray]:
    """The ``index``-th state the probe received: each arm's stamp, position, velocity and
    applied torque, and the ground truth."""
    got = {"ground truth": np.array(probe.truths[index])}
    for arm in ARMS:
        msg = probe.states[arm][index]
        got[arm] = np.array([msg.header.stamp.sec, msg.header.stamp.nanosec, *msg.position, *msg.velocity,
                             *msg.effort])
    return got


def states_received(probe: SimProbe, count: int) -> bool:
    """Whether the probe has received ``count`` states of both arms, and their ground truth."""
    return all(len(received) >= count for received in (*probe.states.values(), probe.truths))


def advance(probe: SimProbe, step: int, received: int) -> None:
    """Send both arms' commands for ``step`` (the cutting arm's first), and spin until the
    sim's next state makes ``received + 1`` states received."""
    for arm in ARMS:
        probe.command(arm, TORQUES[arm], step)
    probe.until(lambda: states_received(probe, received + 1), 30, f"the sim's state after step {step}")


def assert_same_state(got: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    for key, values in expected.items():
        np.testing.assert_array_equal(got[key], values, err_msg=key)  # bit for bit, NaN equal to NaN


def test_reset_returns_to_the_initial_state_and_the_sim_steps_on_from_it(tmp_path) -> None:
    # long enough that the scripted exchange is never ended by a safe stop on a loaded machine;
    # at zero command delay, where each pair of commands steps the sim once from step 0 (the
    # delayed gate is test_faults' and test_timing's)
    with SimProbe(tmp_path, DOMAIN, "reset_probe", {"lockstep.timeout": 60.0, "sim.command_delay": 0}) as probe:
        probe.start()
        for step in (0, 1):
            advance(probe, step, received=step + 1)
        first = [state(probe, k) for k in range(3)]
        assert not np.array_equal(first[2]["cutting_arm"], first[0]["cutting_arm"])  # the arms moved
        probe.command("pulling_arm", STALE, step=2)
        probe.held("pulling_arm")
        assert probe.sim_step() == "running at step 2"  # also: the sim has acted on the held command

        answer = probe.call(probe.node.create_client(Trigger, topics.RESET_SERVICE), Trigger.Request())
        assert answer.success and answer.message == "reset to t = 0"
        probe.until(lambda: states_received(probe, 4), 30, "the sim's state after the reset")
        assert_same_state(state(probe, 3), first[0])
        assert probe.sim_step() == "running at step 0"

        # the command held for step 2 is gone: the cutting arm's command alone does not step the
        # sim (were it kept, it would, with the stale torque)
        probe.command("cutting_arm", TORQUES["cutting_arm"], 0)
        probe.held("cutting_arm")
        assert probe.sim_step() == "running at step 0"
        # and the same commands give the same states as from the start
        probe.command("pulling_arm", TORQUES["pulling_arm"], 0)
        probe.until(lambda: states_received(probe, 5), 30, "the sim's state after step 0")
        assert_same_state(state(probe, 4), first[1])
        advance(probe, 1, received=5)
        assert_same_state(state(probe, 5), first[2])
        assert probe.sim_step() == "running at step 2"
        assert "rejected command" not in probe.output()
