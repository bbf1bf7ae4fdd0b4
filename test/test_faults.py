"""Faults and bad input on the real processes: clear refusals, safe stops, readable bags."""

from __future__ import annotations

import json
import re
import resource
import signal
import subprocess

import numpy as np
import pytest
import rclpy
from std_msgs.msg import String

from arms_cell.bag import read_bag
from arms_cell.launch import node_environment
from arms_cell.interfaces import topics
from cell_config import QUICK_MOVES, overlay
from cell_runs import count_with_three_readers, ground_truth_steps, processes_of, repair, start_cell, wait_for_log
from sim_probe import ARMS, SimProbe
from waiting import wait_until

@pytest.mark.integration
@pytest.mark.parametrize(
    "values, fragments",
    [
        ({"pulling_controller.desired_force": 1000.0}, ["pulling_controller.desired_force", "1000.0", "[0, 300]"]),
        ({"camera.rate_hz": "fast"}, ["camera.rate_hz", "'fast'", "number"]),
        ({"cutting_arm.urdf": "missing_knife.urdf"}, ["missing_knife.urdf", "URDF file not found"]),
        ({"pulling_arm.base_position": [0.0, 1.4, 0.0]}, ["pulling_arm.base_position", "[0.0, 1.4, 0.0]", "unreachable"]),
        ({"run.max_sim_tme": 90.0}, ["run.max_sim_tme", "a known parameter name"]),
    ],
)
def test_bad_configuration_is_refused_before_any_motion(tmp_path, values, fragments) -> None:
    config = overlay(tmp_path, values)
    result = subprocess.run(["cell", "--out", str(tmp_path / "run"), "--params-file", str(config)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    for fragment in fragments:
        assert fragment in result.stderr
    assert not (tmp_path / "run" / "logs").exists()  # no node was started


@pytest.mark.integration
def test_unknown_parameter_file(tmp_path) -> None:
    result = subprocess.run(["cell", "--out", str(tmp_path), "--params-file", str(tmp_path / "nope.yaml")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "nope.yaml: parameter file not found" in result.stderr


@pytest.mark.integration
@pytest.mark.parametrize("earlier", ["bag", "summary.json"])
def test_an_output_folder_holding_a_run_is_refused_unless_overwrite(tmp_path, earlier) -> None:
    out = tmp_path / "run"
    out.mkdir()
    if earlier == "bag":
        (out / earlier).mkdir()
    else:
        (out / earlier).write_text("{}")
    result = subprocess.run(["cell", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert f"{out} already holds a run ({earlier})" in result.stderr and "--overwrite" in result.stderr
    assert (out / earlier).exists() and not (out / "logs").exists()  # kept, and no node started


@pytest.mark.integration
@pytest.mark.parametrize("command", ["cell", "experiment"])
def test_an_output_folder_that_cannot_be_written_is_refused_before_any_node_starts(tmp_path, command) -> None:
    (tmp_path / "a_file").write_text("")
    out = tmp_path / "a_file" / "run"  # through a file: nothing can be created there, whoever runs it
    result = subprocess.run([command, "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert f"--out {out}: the run's output cannot be written there ([Errno 20] Not a directory" in result.stderr
    assert "Traceback" not in result.stderr


#: The refusal of a command stamped for step 5 at each command delay d: the sim waits at the
#: state of step d (with d = 1 it holds the arms over period 0 at once) for the answers to step 0.
EARLY_STAMP_REFUSAL = {0: "stamped for step 5, the state is step 0: answers to step 0 are awaited",
                       1: "stamped for step 5, the state is step 1: answers to steps 0..1 are awaited"}


@pytest.mark.integration
@pytest.mark.parametrize("delay", sorted(EARLY_STAMP_REFUSAL))
def test_sim_rejects_bad_commands_then_stops_the_arms_when_they_stay_silent(tmp_path, delay: int) -> None:
    # The scripted exchange below must not be ended by the lockstep timeout: from the first state
    # to the sim's first answer (which restarts it), the time discovery takes on a loaded machine.
    rejections = ["non-finite torque at joint index [0]", "torque command has 6 values, expected 7",
                  EARLY_STAMP_REFUSAL[delay]]
    values = {"lockstep.timeout": 8.0, "lockstep.hold_time": 0.3, "sim.command_delay": delay}
    with SimProbe(tmp_path, 91 + 7 * delay, "fault_probe", values) as probe:
        probe.start()
        probe.until(lambda: len(probe.states["cutting_arm"]) == delay + 1, 30, f"the state of step {delay}")
        probe.command("pulling_arm", [0.0] * 7)  # a valid command, waiting in the sim before the bad ones come
        probe.held("pulling_arm")
        probe.command("cutting_arm", [np.nan] + [0.0] * 6)
        probe.command("cutting_arm", [np.inf] * 7)
        probe.command("cutting_arm", [0.0] * 6)
        probe.command("cutting_arm", [0.0] * 7, step=5)
        # the sim has judged all four (they come in order; the last one's verdict is logged last)
        probe.wait_for_output(rejections)
        answer = probe.sim_step()
        if answer != f"running at step {delay}" or len(probe.states["cutting_arm"]) != delay + 1:
            probe.fail(f"a rejected command must not advance the sim (it answered '{answer}')")
        probe.command("cutting_arm", [0.0] * 7)  # now a good one: the sim steps
        probe.until(lambda: len(probe.states["cutting_arm"]) >= delay + 2, 30, "the sim's state after a good command")
        answer = probe.sim_step()
        if answer != f"running at step {delay + 1}" or len(probe.states["cutting_arm"]) != delay + 2:
            probe.fail(f"one good command must advance the sim by one step (it answered '{answer}')")
        probe.sim.wait(timeout=30)  # nothing more comes: the safe stop, then exit 3
        probe.reader.join(timeout=10)
    said = probe.output()
    assert probe.sim.returncode == 3, said
    for text in rejections:
        assert text in said
    assert "silent: cutting_controller" in said and "pulling_controller" in said
    assert "stopping the arms safely" in said and "arms held" in said
    final = probe.states["cutting_arm"][-1]
    assert max(abs(v) for v in final.velocity) < 0.05  # held still
    assert all(np.isfinite(final.position))


#: Bytes any one file of the run may grow to (RLIMIT_FSIZE, inherited by every node): the bag
#: reaches it within a few of its chunks, the logs and the summary never do.
FILE_SIZE_LIMIT = 256 * 1024


#: Each kind of bad command, and how the sim refuses it (the stamp's refusal names the arm).
BAD_COMMANDS = [(lambda: [np.nan] + [0.0] * 6, 0, "non-finite torque at joint index [0]"),
                (lambda: [0.0] * 6, 0, "torque command has 6 values, expected 7"),
                (lambda: [0.0] * 7, 5, "command stamped for step 5, the state is step 0")]


@pytest.mark.integration
def test_on_every_command_topic_a_wrong_type_never_reaches_the_sim_and_bad_values_are_refused_by_name(
        tmp_path) -> None:
    with SimProbe(tmp_path, 87, "intruder_probe", {"lockstep.timeout": 30.0, "sim.command_delay": 0}) as probe:
        probe.start()
        # another participant, as another program would be: a String on each command topic's name
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=87)
        try:
            intruder = rclpy.create_node("intruder", context=context)
            for arm in ARMS:
                intruder.create_publisher(String, topics.ARM_COMMANDS[arm].name, 10).publish(String(data="not a torque"))
            for arm in ARMS:
                for effort, step, _ in BAD_COMMANDS:
                    probe.command(arm, effort(), step)
                    if arm == "pulling_arm":  # its writer keeps one message: each is taken before the next
                        probe.held(arm)
            said = [(topics.ARM_COMMANDS[arm].name, refusal) for arm in ARMS for _, _, refusal in BAD_COMMANDS]
            wait_until(lambda: all(re.search(rf"rejected command on {topic} \(\d+ so far\): (\w+:? )?{re.escape(why)}",
                                             probe.output()) for topic, why in said), 30,
                       lambda: f"every refusal, named by topic, from the sim, which said:\n{probe.output()}")
            assert probe.sim_step() == "running at step 0"  # nothing bad advanced it
            for arm in ARMS:
                probe.command(arm, [0.0] * 7)
            probe.until(lambda: all(len(states) >= 2 for states in probe.states.values()), 30, "the state of step 1")
            assert probe.sim_step() == "running at step 1"  # the good commands did, once
        finally:
            rclpy.shutdown(context=context)
    assert "Traceback" not in probe.output() and "not a torque" not in probe.output()


@pytest.mark.integration
def test_a_full_disk_ends_the_recording_with_a_clear_error_the_arms_held_and_the_bag_repairable(tmp_path) -> None:
    out = tmp_path / "run"
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_SIZE_LIMIT, FILE_SIZE_LIMIT))  # noqa: E731
    launcher = start_cell(out, overlay(tmp_path, dict(QUICK_MOVES, **{"run.max_sim_time": 8.0})), 90,
                          preexec_fn=limit)
    _, stderr = launcher.communicate(timeout=300)
    assert launcher.returncode == 3, stderr
    assert "node 'recorder' ended with exit code 3" in stderr
    assert "the bag cannot be written any more ([Errno 27] File too large)" in stderr and "bag repair" in stderr
    assert not processes_of(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "failed" and summary["failure"].startswith("node 'recorder' ended")
    assert "arms held" in (out / "logs" / "sim.log").read_text()
    assert "was damaged" in repair(out / "bag", tmp_path / "repaired")
    assert count_with_three_readers(tmp_path / "repaired") > 0
    steps = ground_truth_steps(tmp_path / "repaired")
    assert steps and steps == list(range(len(steps)))  # every period from the start, up to the full disk


@pytest.mark.integration
def test_ctrl_c_during_the_start_up_stops_everything_and_says_so_in_the_summary(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, overlay(tmp_path, QUICK_MOVES), domain=63)
    wait_for_log(out / "logs" / "recorder.log", "recorder ready")  # the other nodes are starting
    launcher.send_signal(signal.SIGINT)
    _, stderr = launcher.communicate(timeout=120)
    assert launcher.returncode == 130, stderr
    assert not processes_of(out), processes_of(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and "Ctrl-C" in summary["failure"]
    assert (out / "bag" / "metadata.yaml").is_file()  # the recorder closed its bag


@pytest.mark.integration
@pytest.mark.parametrize("signum, domain", [(signal.SIGTERM, 93), (signal.SIGHUP, 97)], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_or_sighup_stops_everything_as_ctrl_c_does_and_leaves_a_valid_bag(tmp_path, signum, domain) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, overlay(tmp_path, QUICK_MOVES), domain=domain)
    wait_for_log(out / "logs" / "supervisor.log", "approach, passage 1")
    launcher.send_signal(signum)  # SIGHUP: the terminal closed
    # A hang detector, not a speed goal: the launcher's own limits (the sim's pause 2 x 5 s, the
    # drain 3 s, STOP_TIMEOUT per node group) end any stop within 33 s; a healthy one takes ~3 s.
    _, stderr = launcher.communicate(timeout=120)
    assert launcher.returncode == 130, stderr
    assert "did not end within" not in stderr  # every node ended on its SIGINT, none was killed
    assert not processes_of(out), processes_of(out)
    assert count_with_three_readers(out / "bag") > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and summary["steps"] == summary["sim_steps"] > 0


@pytest.mark.integration
def test_a_killed_launcher_leaves_no_node_running_the_arms_held_and_the_bag_closed(tmp_path) -> None:
    out = tmp_path / "run"
    launcher = start_cell(out, overlay(tmp_path, QUICK_MOVES), domain=96)
    wait_for_log(out / "logs" / "supervisor.log", "approach, passage 1")
    launcher.kill()
    launcher.wait()
    # a hang detector, not a speed goal: the sim's safe stop and the recorder's drain are bounded
    wait_until(lambda: not processes_of(out), 60, lambda: f"the nodes to end: {processes_of(out)}")
    sim_log = (out / "logs" / "sim.log").read_text()
    assert "the launcher is gone" in sim_log and "arms held" in sim_log
    assert "the bag holds the sim's final period" in (out / "logs" / "recorder.log").read_text()
    assert count_with_three_readers(out / "bag") > 0
    for arm in ("cutting_arm", "pulling_arm"):
        last = [m.message for m in read_bag(out / "bag", topics.ARM_JOINTS[arm].name)][-1]
        assert max(abs(v) for v in last.velocity) < 1e-3, arm


@pytest.mark.integration
def test_two_cells_on_two_domains_do_not_see_each_other(tmp_path) -> None:
    short = dict(QUICK_MOVES, **{"run.max_sim_time": 0.6})
    runs = []
    for domain in (94, 95):
        base = tmp_path / str(domain)
        base.mkdir()
        runs.append((base / "run", start_cell(base / "run", overlay(base, short), domain)))
    for out, launcher in runs:
        _, stderr = launcher.communicate(timeout=300)
        assert launcher.returncode == 1, stderr  # stopped by max_sim_time, not separated
    summaries = [json.loads((out / "summary.json").read_text()) for out, _ in runs]
    for out, _ in runs:
        assert "rejected command" not in (out / "logs" / "sim.log").read_text()
    strip = lambda s: {k: v for k, v in s.items() if "time" not in k and k != "params_files"}  # noqa: E731
    assert strip(summaries[0]) == strip(summaries[1])  # identical, undisturbed runs


@pytest.mark.integration
def test_a_second_cell_on_the_domain_of_a_running_one_is_refused_and_mixes_nothing(tmp_path) -> None:
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    running = start_cell(first / "run", overlay(first, dict(QUICK_MOVES, **{"run.max_sim_time": 2.0})), domain=62)
    intruder = None
    try:
        wait_for_log(first / "run" / "logs" / "supervisor.log", "approach, passage 1")
        intruder = start_cell(second / "run", overlay(second, QUICK_MOVES), domain=62)
        _, refused = intruder.communicate(timeout=180)
        _, stderr = running.communicate(timeout=300)
    finally:
        for launcher in (running, intruder):
            if launcher is not None and launcher.poll() is None:
                launcher.kill()
    assert intruder.returncode == 2, refused
    # by the launcher before any node started, or (discovery slower than the launcher's look) by
    # the first of its nodes to see a node of its own name, before that node took any input
    by_launcher = "ROS domain 62 already runs a cell (nodes: " in refused
    assert by_launcher or re.search(r"another node named '\w+' is on ROS domain 62", refused), refused
    assert "give each cell its own --domain" in refused
    assert (second / "run" / "logs").exists() is not by_launcher
    assert running.returncode == 1, stderr  # the first ran on to run.max_sim_time, undisturbed
    assert "rejected command" not in (first / "run" / "logs" / "sim.log").read_text()
    steps = ground_truth_steps(first / "run" / "bag")
    assert steps == list(range(2001))  # one sim, each state once
    assert json.loads((first / "run" / "summary.json").read_text())["outcome"] == "stopped at max_sim_time"


def test_discovery_stays_on_localhost_by_default(monkeypatch) -> None:
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    env = node_environment(7)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_DOMAIN_ID"] == "7"
