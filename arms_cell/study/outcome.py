"""How a run of a study ended, as it travels from its worker to the driver and its record."""

from __future__ import annotations

import os
import socket
from enum import Enum

from arms_cell.exit_codes import ExitCode

ERROR_TAIL = 2000  # characters of a log or traceback kept in a run's record


class RunStatus(str, Enum):
    """How a run of a study ended."""

    SEPARATED = "separated"  #: exit 0
    NOT_SEPARATED = "not separated"  #: exit 1: the run ended without separating the muscles
    BAD_CONFIGURATION = "bad configuration"  #: exit 2: refused before any motion (preflight)
    NODE_FAILED = "node failed"  #: exit 3: a node of the graph died or fell silent
    ERROR = "error"  #: the run raised, or its worker died
    TIMEOUT = "timeout"  #: the study's timeout_s went by first

    @property
    def failed(self) -> bool:
        """The run gave no result of the cell (as opposed to a cell that did not separate)."""
        return self not in (RunStatus.SEPARATED, RunStatus.NOT_SEPARATED)


STATUS_OF_EXIT = {ExitCode.SEPARATED: RunStatus.SEPARATED, ExitCode.NOT_SEPARATED: RunStatus.NOT_SEPARATED,
                  ExitCode.BAD_CONFIGURATION: RunStatus.BAD_CONFIGURATION, ExitCode.NODE_FAILED: RunStatus.NODE_FAILED}


def outcome(status: RunStatus, exit_status: int | None, summary: dict | None, error: str, wall: float) -> dict:
    """A run's result as it travels back to the driver and into its record."""
    return {"status": status.value, "exit_status": exit_status, "summary": summary, "error": error,
            "run_wall_time_s": wall, "host": socket.gethostname(), "pid": os.getpid()}
