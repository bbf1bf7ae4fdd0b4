"""Parameters of the live view (the optional ``viewer`` node: ``cell --view``).

They are the viewer's own, not the cell's: no run's result depends on them, so they are not in
the cell's parameter tree (config/cell.yaml, a run's params.yaml, a study's keys). The viewer
node declares them (``ros2 run arms_cell viewer --ros-args -p viewer.port:=8766``); ``cell
--view-port`` sets the port.
"""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, ParamSpec, param

#: The prefix of the viewer's parameters.
VIEWER = "viewer"


@dataclass(frozen=True)
class ViewerParams(ParamGroup):
    """Where the live view is served, and how much of the cell's traffic it forwards."""

    host: str = param("127.0.0.1", "address the Foxglove WebSocket server listens on (0.0.0.0: every interface)")
    port: int = param(8765, "TCP port of the Foxglove WebSocket server (0: any free port, logged)", 0, 65535)
    max_rate: float = param(100.0, "a stamped topic is forwarded at most this often per second of sim time "
                            "(the 1 kHz joint states and wrench), Hz", 0.1, 10000.0)
    backlog: int = param(1024, "messages queued per client before the oldest is dropped (a slow client)", 1,
                         1_000_000)


#: The viewer's parameters, with their full names (``viewer.port``, ...).
VIEWER_SPECS: list[ParamSpec] = ViewerParams.specs(VIEWER)
