"""The nodes' lifeline: told once when the process named as the launcher ends, not before."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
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


SELF_INTERRUPT = """
import os, signal, sys, time
if sys.argv[1] == "accept":
    from arms_cell.nodes.lifeline import accept_stop_signals
    accept_stop_signals()
os.kill(os.getpid(), signal.SIGINT)
time.sleep(0.5)
print("not interrupted")
"""


@pytest.mark.parametrize("accept", [True, False], ids=["accepted", "left blocked"])
def test_a_process_started_with_the_stop_signals_blocked_gets_them_once_it_accepts_them(accept) -> None:
    """As under a Ray worker, which blocks SIGINT: the mask is inherited across fork and exec."""
    result = subprocess.run([sys.executable, "-c", SELF_INTERRUPT, "accept" if accept else "no"],
                            preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_BLOCK, lifeline.STOP_SIGNALS),
                            capture_output=True, text=True, timeout=60)
    if accept:
        assert result.returncode != 0 and "KeyboardInterrupt" in result.stderr
    else:
        assert result.returncode == 0 and "not interrupted" in result.stdout
