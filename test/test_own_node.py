"""A node of the user's in a role of the graph (``cell --node ROLE=COMMAND``, a SPEC's ``nodes``):
what is refused before any node starts, the command line it gets, and, for real, a run whose
supervisor is our own executable behind a wrapper script, and one whose replacement dies at once."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from arms_cell import launch
from arms_cell.bag import topic_counts
from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.study import execute
from arms_cell.study.plan import plan_runs
from arms_cell.study.spec import StudySpecError, parse_study
from cell_config import QUICK_MOVES, cell_result, overlay

#: The ROS domains of this module's cell runs (one each; no other test file uses them).
DOMAIN, FAILING_DOMAIN = 83, 84
GEOMETRIC = load_cell_params()


@pytest.mark.parametrize(("value", "problem"), [
    ("recorder=python3 my_recorder.py", "ROLE one of vision, cutting_controller"),
    ("planner=python3 my_planner.py", "ROLE one of"),
    ("supervisor", "ROLE=COMMAND"),
    ("camera_controller=python3 law.py", "camera_controller runs only with the eye-in-hand camera"),
    ("supervisor=", "COMMAND is empty"),
    ("supervisor=   ", "COMMAND is empty"),
    ("supervisor=python3 'my law.py", "not a command line"),
    ("supervisor=no_such_program_of_yours --flag", "'no_such_program_of_yours' is neither on PATH"),
    ("supervisor=./no_such_script.sh", "'./no_such_script.sh' is neither on PATH"),
])
def test_a_bad_node_is_refused_naming_the_value(value: str, problem: str) -> None:
    with pytest.raises(ArmsCellError) as refused:
        launch.own_nodes([value], GEOMETRIC)
    assert f"--node {value!r}" in str(refused.value) and problem in str(refused.value)


def test_a_role_given_twice_is_refused_naming_the_second() -> None:
    with pytest.raises(ArmsCellError, match="--node 'supervisor=false': the role supervisor is given twice"):
        launch.own_nodes(["supervisor=true", "vision=true", "supervisor=false"], GEOMETRIC)


def test_a_command_is_split_as_a_shell_would_and_camera_controller_is_a_role_with_the_camera(tmp_path) -> None:
    script = tmp_path / "my law.sh"
    script.write_text("#!/bin/sh\n")
    script.chmod(0o755)
    camera = load_cell_params(assignments=["vision.source=camera"])
    nodes = launch.own_nodes([f"cutting_controller={script.as_posix()!r} --gain 3", "camera_controller=python3 x.py",
                              "sim=true"], camera)
    assert nodes == {"cutting_controller": [str(script), "--gain", "3"], "camera_controller": ["python3", "x.py"],
                     "sim": ["true"]}


def test_a_node_of_yours_gets_the_arguments_ours_get() -> None:
    params_file = Path("/run/params.yaml")
    ours = launch.node_command("supervisor", params_file)
    yours = launch.node_command("supervisor", params_file, ["python3", "law.py", "--gain", "3"])
    appended = ["--ros-args", "--params-file", str(params_file), "-r", "__node:=supervisor"]
    assert ours == [*launch.our_program("supervisor"), *appended]
    assert yours == ["python3", "law.py", "--gain", "3", *appended]


def test_the_parameter_file_names_the_replaced_roles(tmp_path) -> None:
    path = launch.node_parameters(GEOMETRIC, tmp_path, {"supervisor": ["python3", "my law.py"]})
    assert "# supervisor is run by \"python3 'my law.py'\"\n" in path.read_text()
    assert load_cell_params([path]).recorder.output == str(tmp_path / "bag")  # a comment: the file still loads


def test_the_launcher_refuses_a_bad_node_before_any_node_starts(tmp_path, capsys) -> None:
    args = argparse.Namespace(out=tmp_path / "run", domain=None, experiment=2, params_file=[], assignments=[],
                              overwrite=False, timeout=0.0, node=["recorder=true"])
    assert launch.Launcher(args).run() == ExitCode.BAD_CONFIGURATION
    assert "cell: error: --node 'recorder=true': ROLE=COMMAND" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(("document", "key", "problem"), [
    ({"nodes": ["supervisor=true"]}, "nodes", "expected a mapping"),
    ({"nodes": {"recorder": "python3 r.py"}}, "nodes.recorder", "a role is one of"),
    ({"nodes": {"supervisor": ""}}, "nodes.supervisor", "a command line"),
    ({"nodes": {"supervisor": 3}}, "nodes.supervisor", "a command line"),
    ({"nodes": {"supervisor": "python3 'law.py"}}, "nodes.supervisor", "not a command line"),
])
def test_a_bad_spec_nodes_entry_is_refused_naming_the_key(tmp_path, document: dict, key: str, problem: str) -> None:
    with pytest.raises(StudySpecError) as refused:
        parse_study(document, "s.yaml", tmp_path)
    assert refused.value.key == key and problem in str(refused.value)


def test_spec_nodes_run_in_the_graph_only_with_their_own_keys(tmp_path) -> None:
    spec = parse_study({"nodes": {"supervisor": "python3 law.py"}}, "s.yaml", tmp_path)
    with pytest.raises(StudySpecError, match="'nodes' .* runs only in the node graph: --runner graph, not process"):
        plan_runs(spec, "process")
    (plan,) = plan_runs(spec, "graph")
    assert plan.nodes == {"supervisor": "python3 law.py"} and plan.directory == tmp_path.resolve()
    assert plan.key != plan_runs(parse_study({}, "s.yaml", tmp_path), "graph")[0].key


def test_a_graph_run_passes_the_spec_nodes_to_the_launcher_from_the_spec_folder(tmp_path, monkeypatch) -> None:
    spec = parse_study({"nodes": {"supervisor": "python3 law.py", "vision": "./see --fast"}}, "s.yaml", tmp_path)
    (plan,) = plan_runs(spec, "graph")
    started: list[tuple[list[str], Path]] = []

    class Finished:
        def __init__(self, command: list[str], cwd: Path, **kwargs) -> None:
            started.append((command, cwd))

        def poll(self) -> int:
            return ExitCode.BAD_CONFIGURATION

    monkeypatch.setattr(execute.subprocess, "Popen", Finished)
    code, summary, _ = execute.run_graph(plan, tmp_path / "run", 20)
    (command, cwd), = started
    assert code == ExitCode.BAD_CONFIGURATION and summary is None and cwd == tmp_path.resolve()
    assert command[-4:] == ["--node", "supervisor=python3 law.py", "--node", "vision=./see --fast"]


def cell(out: Path, config: Path, domain: int, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run(["cell", "--experiment", "2", "--out", str(out), "--params-file", str(config),
                           "--domain", str(domain), *args], capture_output=True, text=True, timeout=600, env=env)


@pytest.mark.integration
def test_our_supervisor_behind_a_wrapper_runs_the_cell_as_our_own_does(tmp_path) -> None:
    """The wrapper notes its arguments, then becomes our supervisor: the run is ours to the last
    digit (the in-process runner gives the graph's figures), and its summary says who ran."""
    marker = tmp_path / "wrapper_ran"
    wrapper = tmp_path / "my_supervisor.sh"
    wrapper.write_text(f'#!/bin/sh\necho "$@" > {marker}\nexec {shutil.which("supervisor")} "$@"\n')
    wrapper.chmod(0o755)
    config = overlay(tmp_path, {**QUICK_MOVES, "run.max_sim_time": 1.0})
    out = tmp_path / "run"
    result = cell(out, config, DOMAIN, "--node", f"supervisor={wrapper}")
    assert result.returncode == ExitCode.NOT_SEPARATED, result.stdout[-3000:] + result.stderr[-3000:]
    assert marker.read_text().split() == ["--ros-args", "--params-file", str(out / "params.yaml"),
                                          "-r", "__node:=supervisor"]
    graph = json.loads((out / "summary.json").read_text())
    assert graph["nodes"] == {"supervisor": str(wrapper)} and graph["outcome"] == "stopped at max_sim_time"
    alone = json.loads(json.dumps(InProcessCell(load_cell_params([config], experiment=2)).run()))
    assert cell_result(graph) == cell_result(alone)
    counts = topic_counts(out / "bag")  # every state t_0 .. t_N of the N periods, once
    assert counts[topics.GROUND_TRUTH.name] == counts[topics.CUTTING_JOINTS.name] == graph["steps"] + 1
    assert f"# supervisor is run by {json.dumps(str(wrapper))}" in (out / "params.yaml").read_text()


@pytest.mark.integration
def test_a_node_of_yours_that_exits_at_once_is_named_and_the_run_fails_with_exit_3(tmp_path) -> None:
    out = tmp_path / "run"
    result = cell(out, overlay(tmp_path, QUICK_MOVES), FAILING_DOMAIN, "--node", "pulling_controller=false")
    assert result.returncode == ExitCode.NODE_FAILED, result.stdout[-3000:] + result.stderr[-3000:]
    assert "node 'pulling_controller' ended with exit code 1" in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "failed" and "pulling_controller" in summary["failure"]
    assert summary["nodes"] == {"pulling_controller": "false"}
