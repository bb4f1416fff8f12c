"""PyBullet, imported and connected without its start-up banner reaching the terminal.

``import pybullet`` prints a build banner from C, and connecting prints more; both go
straight to file descriptors 1 and 2, so :func:`quiet` points those at /dev/null (after
flushing Python's and C's buffers) while they run. Import pybullet from here
(``from sim.bullet import p``) so that the first import is the quiet one.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from types import ModuleType
from typing import Any

from groundsym.errors import WorldError

#: Physics steps per simulated second.
PHYSICS_HZ = 240


def _flush_c_stdio() -> None:
    with suppress(OSError, AttributeError):  # no libc to flush: nothing buffered there
        ctypes.CDLL(None).fflush(None)


@contextmanager
def quiet() -> Iterator[None]:
    """Run the body with file descriptors 1 and 2 pointed at /dev/null."""
    for stream in (sys.stdout, sys.stderr):
        with suppress(AttributeError, ValueError):  # a closed or odd stream
            stream.flush()
    _flush_c_stdio()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # pragma: no cover - no descriptors to redirect
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _flush_c_stdio()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def _import() -> ModuleType:
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with quiet():
        import pybullet
    return pybullet


p: Any = _import()


def connect(gui: bool = False) -> int:
    """Return a new physics client id: headless (DIRECT) or with a window (GUI)."""
    if gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        # PyBullet would end the whole process when it finds no X server.
        raise WorldError("a window needs a display, but DISPLAY is not set; run headless")
    with quiet():
        client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        raise WorldError(
            "cannot start the PyBullet "
            + ("window (is a display available? try headless)" if gui else "physics server")
        )
    if gui:
        p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=client)
    return client


def disconnect(client: int) -> None:
    """Close the physics client (no error when it is already closed)."""
    try:
        if p.isConnected(physicsClientId=client):
            p.disconnect(physicsClientId=client)
    except p.error:  # pragma: no cover - already gone
        pass
