"""PyBullet for every module of arms_cell, without the lines its C code prints by itself.

pybullet's C module prints ``pybullet build time: ...`` on standard error when it is first
imported, and each client's in-process physics server prints ``argv[0]=`` on standard output
when it connects (loading its renderer plugin). Both are C stdio on file descriptors 2 and 1,
which neither ``sys.stdout`` nor ``contextlib.redirect_stdout`` sees, and which C may hold in
its buffer until a later flush. :func:`native_output_filtered` catches what C writes to those
descriptors around the import and around each connection, flushing C's buffers before it lets
them go, and passes on every line but these two (so an error message still shows).

Import ``pybullet`` and ``BulletClient`` from here: the first import of pybullet in a process
prints the banner, wherever it happens.
"""

from __future__ import annotations

import ctypes
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

#: The lines pybullet's C code prints on its own: the build banner, the plugin's arguments.
NATIVE_NOISE = re.compile(rb"pybullet build time: .*|argv\[\d+\]=.*")
_LIBC = ctypes.CDLL(None)  # the process's own C library (its fflush)


@contextmanager
def native_output_filtered(fd: int) -> Iterator[None]:
    """For the body, what is written to file descriptor ``fd`` (1 or 2) is held; then every line
    of it but :data:`NATIVE_NOISE` goes to ``fd``. Python's pending output is flushed first."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), fd)
        try:
            yield
        finally:
            _LIBC.fflush(None)
            os.dup2(saved, fd)
            os.close(saved)
            held.seek(0)
            kept = [line for line in held.read().splitlines(keepends=True)
                    if not NATIVE_NOISE.fullmatch(line.rstrip(b"\r\n"))]
            if kept:
                os.write(fd, b"".join(kept))


@contextmanager
def native_noise_filtered() -> Iterator[None]:
    """:func:`native_output_filtered` on standard output and standard error."""
    with ExitStack() as stack:
        for fd in (1, 2):
            stack.enter_context(native_output_filtered(fd))
        yield


with native_noise_filtered():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient as _BulletClient


class BulletClient(_BulletClient):
    """pybullet_utils' client of one physics server, connected without the plugin's lines."""

    def __init__(self, connection_mode: int | None = None, hostName: str | None = None, options: str = "") -> None:
        with native_noise_filtered():
            super().__init__(connection_mode, hostName, options)


__all__ = ["BulletClient", "NATIVE_NOISE", "native_noise_filtered", "pybullet"]
