"""Exit statuses of every arms_cell executable, in one place (README, "What happens when")."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What a process's exit status means."""

    SEPARATED = 0  #: the run separated the muscles
    OK = 0  #: a tool or node ended normally
    NOT_SEPARATED = 1  #: the run ended without separating them (failed passages, timeout)
    BAD_CONFIGURATION = 2  #: refused before any motion: a parameter, file or pose is not valid
    NODE_FAILED = 3  #: a node died or fell silent; the sim stopped the arms safely
    SOME_RUNS_FAILED = 1  #: sweep: some run of the study failed (the others have their results)
    INTERRUPTED = 130  #: Ctrl-C or SIGTERM
