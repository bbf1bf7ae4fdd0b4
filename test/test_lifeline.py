"""The nodes' lifeline: told once when the process named as the launcher ends, not before."""

from __future__ import annotations

import os
import subprocess
import threading

import pytest

from arms_cell.nodes import lifeline


@pytest.fixture
def launcher(monkeypatch) -> subprocess.Popen:
    """A stand-in launcher: a process this test ends, named in the environment."""
    process = subprocess.Popen(["sleep", "60"])
    monkeypatch.setenv(lifeline.LAUNCHER_PID_ENV, str(process.pid))
    yield process
    process.kill()
    process.wait()


@pytest.mark.parametrize("pidfds", [True, False], ids=["pidfd", "polling"])
def test_the_launchers_end_is_told_once_and_not_before(launcher, monkeypatch, pidfds) -> None:
    if not pidfds:
        monkeypatch.delattr(os, "pidfd_open", raising=False)
    elif not hasattr(os, "pidfd_open"):
        pytest.skip("no pidfds on this system")
    told = []
    gone = threading.Event()
    thread = lifeline.watch_launcher(lambda: (told.append(1), gone.set()))
    assert thread is not None
    assert not gone.wait(0.3)  # alive: nothing told
    launcher.kill()
    launcher.wait()
    assert gone.wait(10.0)
    thread.join(10.0)
    assert told == [1] and not thread.is_alive()


def test_a_launcher_already_gone_is_told_at_once(monkeypatch) -> None:
    process = subprocess.Popen(["true"])
    process.wait()
    monkeypatch.setenv(lifeline.LAUNCHER_PID_ENV, str(process.pid))
    gone = threading.Event()
    lifeline.watch_launcher(gone.set)
    assert gone.wait(10.0)


@pytest.mark.parametrize("value", [None, "", "launcher", "-3"])
def test_a_process_not_started_by_the_launcher_watches_nothing(monkeypatch, value) -> None:
    if value is None:
        monkeypatch.delenv(lifeline.LAUNCHER_PID_ENV, raising=False)
    else:
        monkeypatch.setenv(lifeline.LAUNCHER_PID_ENV, value)
    assert lifeline.launcher_pid() is None
    assert lifeline.watch_launcher(lambda: None) is None
