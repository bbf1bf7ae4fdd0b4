"""Where the live view listens, and where to open it (no Foxglove SDK needed: the launcher checks a
port before it starts any node)."""

from __future__ import annotations

import socket

from arms_cell.errors import ArmsCellError


class ViewPortError(ArmsCellError):
    """The live view cannot listen on a port (another viewer or program has it).

    Attributes:
        host, port: where it was to listen.
        reason: the system's words.
    """

    def __init__(self, host: str, port: int, reason: str) -> None:
        self.host, self.port, self.reason = host, port, reason
        super().__init__(f"the live view cannot listen on port {port} of {host} ({reason}): another viewer or "
                         f"program has it; choose another port (cell --view-port N, or -p viewer.port:=N)")


def check_port(host: str, port: int) -> None:
    """ViewPortError if a server could not listen on ``host:port`` now (a listening socket holds it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server: TIME_WAIT is no owner
        try:
            probe.bind((host, port))
        except OSError as exc:
            raise ViewPortError(host, port, exc.strerror or str(exc)) from None


def view_urls(port: int) -> tuple[str, str]:
    """The live view's WebSocket address on this machine, and the Foxglove web app's page that opens it."""
    address = f"ws://localhost:{port}"
    return address, f"https://app.foxglove.dev/~/view?ds=foxglove-websocket&ds.url={address}"
