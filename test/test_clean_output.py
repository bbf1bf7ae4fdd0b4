"""What the commands print on a good run: their own lines only, nothing a user would take for an
error or for noise (pybullet's banner and plugin lines, warnings, tracebacks, lines redrawn with
``\\r`` in a log), and a complete ``--help``."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy

from arms_cell.exit_codes import ExitCode
from arms_cell.launch import Launcher, NodeProcess
from arms_cell.nodes.lifeline import LAUNCHER_NODE
from test_report import write_bag  # a synthetic run whose report draws scene pictures (PyBullet)

#: The checkout's commands, as the other tests run them (``cell`` only for its --help: no graph here).
COMMANDS = {
    "cell": "arms_cell.launch",
    "experiment": "arms_cell.experiment",
    "report": "arms_cell.report.cli",
    "sweep": "arms_cell.study.cli",
}
#: Text that must not appear in a good run's output.
NOISE = [re.compile(pattern, re.MULTILINE) for pattern in
         (r"pybullet build time", r"argv\[\d+\]=", r"Warning|WARNING", r"Traceback", r"\r")]
ENV = dict(os.environ, COLUMNS="80")  # the help's width, as on a terminal of 80 columns


def run(command: str, *args: str | Path, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", COMMANDS[command], *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=ENV)


def assert_clean(result: subprocess.CompletedProcess) -> None:
    for stream, text in (("stdout", result.stdout), ("stderr", result.stderr)):
        found = [match.group(0) for pattern in NOISE for match in pattern.finditer(text)]
        assert not found, f"{found} in {stream} of {result.args}:\n{text}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, subprocess.CompletedProcess]:
    """A short experiment 2 (0.3 s: ends on its timeout, no passage), the report of its bag, and
    the report of a synthetic run with passages (so the scene pictures' renderer connects)."""
    base = tmp_path_factory.mktemp("clean")
    experiment = run("experiment", "--experiment", "2", "--out", base / "D", "--set", "run.max_sim_time=0.3",
                     timeout=120)
    report = run("report", base / "D" / "bag", "--out", base / "R")
    scenes = run("report", write_bag(base / "synthetic" / "bag", experiment=2), "--out", base / "RS")
    assert list((base / "RS").glob("scene_*.png")), scenes.stdout + scenes.stderr
    return {"experiment": experiment, "report": report, "report with scenes": scenes}


@pytest.mark.integration
@pytest.mark.parametrize("name, code", [("experiment", ExitCode.NOT_SEPARATED), ("report", ExitCode.OK),
                                        ("report with scenes", ExitCode.OK)])
def test_a_good_run_prints_only_its_own_lines(runs: dict[str, subprocess.CompletedProcess], name: str,
                                              code: int) -> None:
    result = runs[name]
    assert result.returncode == code, result.stdout + result.stderr  # experiment: 0.3 s is a timeout
    assert_clean(result)
    assert result.stderr == ""
    assert result.stdout.startswith(f"{name.split()[0]}: ")


def help_parts(text: str) -> tuple[list[str], list[list[str]]]:
    """The description's paragraphs (between the usage and the first section) and the entries of
    the argument sections (each the lines of one argument: its name line, then its description's)."""
    blocks = text.rstrip("\n").split("\n\n")
    sections = [b for b in blocks if b.startswith(("options:", "positional arguments:"))]
    assert sections, text
    first = blocks.index(sections[0])
    paragraphs = [" ".join(b.split()) for b in blocks[1:first]]
    entries: list[list[str]] = []
    for section in sections:
        for line in section.splitlines()[1:]:
            if re.match(r"  \S", line):
                entries.append([line])
            else:
                assert entries and re.match(r"\s{3,}\S", line), f"stray line {line!r} in:\n{section}"
                entries[-1].append(line)
    return paragraphs, entries


@pytest.mark.integration
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_is_complete(command: str) -> None:
    result = run(command, "--help")
    assert result.returncode == ExitCode.OK, result.stderr
    assert_clean(result)
    assert result.stderr == ""
    text = result.stdout
    assert text.startswith(f"usage: {command} ") and text.endswith("\n")
    paragraphs, entries = help_parts(text)
    assert paragraphs, f"no description:\n{text}"
    for paragraph in paragraphs:  # whole sentences, none cut off
        assert paragraph.endswith("."), f"{command} --help: a paragraph ends {paragraph[-40:]!r}"
    for entry in entries:  # every argument, the last too, with its description
        name, _, described = entry[0].strip().partition("  ")
        assert described.strip() or len(entry) > 1, f"{command} --help: {name} has no description"
    assert not re.search(r"\w-\n", text), f"{command} --help: a word broken at its hyphen:\n{text}"


@pytest.mark.integration
def test_an_unknown_parameter_name_gets_a_suggestion(tmp_path: Path) -> None:
    result = run("experiment", "--out", tmp_path / "o", "--set", "run.max_simtime=0.3")
    assert result.returncode == ExitCode.BAD_CONFIGURATION
    assert "did you mean 'run.max_sim_time'?" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "o").exists()


def test_the_cell_progress_is_whole_lines_off_a_terminal(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    launcher = Launcher(argparse.Namespace(out=tmp_path, domain=None))
    assert not launcher.tty  # captured: not a terminal
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=60)  # a domain of its own: the launcher's node alone
    monitor = rclpy.create_node(LAUNCHER_NODE, context=context)
    vision = subprocess.Popen(["sleep", "30"])  # a node process started, not yet seen in the graph
    try:
        with open(tmp_path / "vision.log", "w") as log:
            launcher.processes.append(NodeProcess("vision", vision, tmp_path / "vision.log", log))
            progress = launcher.progress
            launcher.show_progress(monitor)
            launcher.processes.clear()  # now every started node is seen
            launcher.show_progress(monitor)
            progress.phase, progress.passage = "cut", "1"
            launcher.show_progress(monitor)  # a new phase: a new line at once
            launcher.show_progress(monitor)  # nothing new: no line
            launcher.end_progress_line()
    finally:
        vision.kill()
        vision.wait()
        monitor.destroy_node()
        rclpy.shutdown(context=context)
    out = capsys.readouterr().out
    assert "\r" not in out
    assert out.splitlines()[:2] == ["cell: starting, waiting for nodes: vision",
                                    "cell: starting, waiting for the first state (discovery)"]
    assert [line.split()[1:3] for line in out.splitlines()[2:]] == [["cut", "passage"]]
    assert out.endswith("\n")
