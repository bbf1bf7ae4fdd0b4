"""The launcher: how a run ends, what it exits with, and what it leaves open."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from arms_cell import launch
from arms_cell.config import CellParams
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from waiting import wait_until


def test_node_parameters_give_every_node_the_whole_run(tmp_path: Path) -> None:
    from arms_cell.config import load_cell_params

    params = load_cell_params(assignments=["pulling_controller.desired_force=60"], experiment=1)
    path = launch.node_parameters(params, tmp_path)
    again = load_cell_params([path])
    assert again.pulling_controller.desired_force == 60.0 and again.experiment == 1
    assert again.recorder.output == str(tmp_path / "bag") and "recorder" in again.lockstep.wait_for_nodes
    assert "use_sim_time: true" in path.read_text()


#: A child that ends on SIGINT (KeyboardInterrupt), and one that ignores SIGINT and SIGTERM;
#: each says "ready" once it is so.
SLEEPER = "import time; print('ready', flush=True); time.sleep(60)"
STUBBORN = ("import signal, time\n"
            "signal.signal(signal.SIGINT, signal.SIG_IGN)\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
            "print('ready', flush=True)\ntime.sleep(60)")


def started(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, scripts: dict[str, str]) -> tuple[
        launch.Launcher, list[launch.NodeProcess]]:
    """A launcher whose nodes are ``python -c`` children, node ``name`` running ``scripts[name]``,
    and those nodes, started."""
    monkeypatch.setattr(launch, "node_command",
                        lambda name, params_file, program=None: [sys.executable, "-c", scripts[name]])
    (tmp_path / "logs").mkdir()
    launcher = launch.Launcher(argparse.Namespace(out=tmp_path, domain=None))
    return launcher, [launcher.start(name, tmp_path / "params.yaml") for name in scripts]


@pytest.mark.integration
def test_stopping_the_nodes_closes_their_logs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    launcher, nodes = started(tmp_path, monkeypatch, {"vision": SLEEPER, "supervisor": SLEEPER})
    launcher.stop()
    assert all(node.process.returncode is not None for node in nodes)
    assert all(node.log_file.closed for node in nodes)


@pytest.mark.integration
def test_a_node_that_ignores_sigint_is_killed_after_the_stop_timeout_and_named(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(launch, "STOP_TIMEOUT", 1.0)
    launcher, (vision, supervisor) = started(tmp_path, monkeypatch, {"vision": SLEEPER, "supervisor": STUBBORN})
    wait_until(lambda: all("ready" in node.log.read_text() for node in (vision, supervisor)), 60,
               "both children to be ready (one ignoring SIGINT)")
    launcher.stop()
    assert vision.process.returncode == -signal.SIGINT  # it ended on the SIGINT
    assert supervisor.process.returncode == -signal.SIGKILL
    said = capsys.readouterr().err
    assert "node 'supervisor' did not end within 1 s of SIGINT; killed (SIGKILL)" in said
    assert "vision" not in said
    assert vision.log_file.closed and supervisor.log_file.closed


@pytest.mark.integration
def test_a_stopped_node_is_named_and_ends_on_the_stop_without_a_kill(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    launcher, (vision, supervisor) = started(tmp_path, monkeypatch, {"vision": SLEEPER, "supervisor": SLEEPER})
    wait_until(lambda: all("ready" in node.log.read_text() for node in (vision, supervisor)), 60,
               "both children to be ready")
    assert launch.stopped_groups(launcher.processes) == []
    os.kill(supervisor.process.pid, signal.SIGSTOP)
    wait_until(lambda: launch.stopped_groups(launcher.processes) == ["supervisor"], 10, "the stop to show in /proc")
    launcher.stop()
    assert supervisor.process.returncode == vision.process.returncode == -signal.SIGINT  # SIGCONT let it act on it
    assert "did not end within" not in capsys.readouterr().err


@pytest.mark.parametrize("heard_ago, holding, rtf, silent", [
    (None, False, "?", False),  # nothing heard yet, the nodes just started: the start is not the sim's silence
    (100.0, True, "0.3", False),  # it holds its state: silence is expected
    (5.0, False, "0.3", False),  # within lockstep.timeout + the margin
    (100.0, False, "0.3", True),
    (100.0, False, "0.0001", False),  # a very slow sim: three of its status periods are longer
])
def test_the_sim_is_named_silent_only_when_it_holds_nothing_and_says_nothing_beyond_its_bound(
        heard_ago: float | None, holding: bool, rtf: str, silent: bool) -> None:
    launcher = launch.Launcher(argparse.Namespace(out=Path("unused"), domain=None))
    launcher.progress.sim_heard_at = None if heard_ago is None else launch.time.monotonic() - heard_ago
    launcher.progress.holding, launcher.progress.rtf = holding, rtf
    launcher.progress.started_at = launch.time.monotonic() - 1.0
    said = launcher.sim_silence(CellParams())
    assert bool(said) is silent, said
    if silent:
        assert said.startswith("node 'sim' is silent: no /sim/status for 100.")


@pytest.mark.parametrize(("started_ago", "silent"), [(None, False), (10.0, False), (134.0, False), (136.0, True)])
def test_a_sim_never_heard_is_named_silent_beyond_the_start_timeout(started_ago: float | None, silent: bool) -> None:
    """Never heard since the nodes started: silent only beyond lockstep.start_timeout (120 s,
    the nodes' own bound on their start) + lockstep.timeout (10 s) + the margin (5 s)."""
    launcher = launch.Launcher(argparse.Namespace(out=Path("unused"), domain=None))
    launcher.progress.started_at = None if started_ago is None else launch.time.monotonic() - started_ago
    said = launcher.sim_silence(CellParams())
    assert bool(said) is silent, said
    if silent:
        assert said.startswith("node 'sim' is silent: no /sim/status in the 136.")


@pytest.mark.integration
def test_a_failed_run_exits_1_with_its_reason(tmp_path: Path) -> None:
    """A guide line must come within 10 ms of sim time: sooner or later one does not, and the
    supervisor fails the run."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["cell", "--out", str(tmp_path / "run"), "--domain", "74",
                             "--set", "supervisor.acquire_timeout=0.01"],
                            capture_output=True, text=True, timeout=300, env=env)
    assert result.returncode == ExitCode.NOT_SEPARATED, result.stdout[-2000:] + result.stderr[-2000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["outcome"] == "failed" and not summary["separated"]
    assert "no guide line" in summary["failure"]
    assert summary["params_set"] == ["supervisor.acquire_timeout=0.01"]
    assert summary["sim_time_s"] < CellParams().run.max_sim_time


def test_the_launcher_hears_every_status_that_has_come_at_once() -> None:
    """The sim's last words (the hold of the arms, then its exit) may all be queued when the
    launcher looks: one look takes them all, so it learns the step the sim held."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from arms_cell.nodes import convert
    from arms_cell.nodes.launch_monitor import Monitor
    from arms_cell.nodes.qos import qos_of

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=61)  # a domain of its own: these two nodes alone
    try:
        launcher = launch.Launcher(argparse.Namespace(out=Path("unused"), domain=None))
        monitor = Monitor(launcher.progress, context=context)
        sim = rclpy.create_node("sim", context=context)
        status = sim.create_publisher(DiagnosticArray, topics.SIM_STATUS.name, qos_of(topics.SIM_STATUS.name))
        wait_until(lambda: status.get_subscription_count() == 1, 10.0, "the launcher's subscription")
        words = [*(("running", step) for step in range(4)), (topics.ARMS_HELD, 4)]
        for message, step in words:
            status.publish(convert.diagnostic_array(convert.stamp_of_step(step, 1e-3), [
                convert.diagnostic_status("arms_cell/sim", message, {"step": step})]))
        assert status.wait_for_all_acked(rclpy.duration.Duration(seconds=10.0))
        assert monitor.hear(0.0) == len(words)
        assert launcher.progress.holding and launcher.progress.held_step == 4
        assert monitor.hear(0.0) == 0
        sim.destroy_node()
        monitor.destroy_node()
    finally:
        rclpy.shutdown(context=context)
