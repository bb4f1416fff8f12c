"""A planner call's deadline and stopping signals; children that die with the planner.

:class:`Guard` holds a command (``groundsym plan``) to its time limit and to SIGTERM and
SIGHUP: in the main thread it arms a real-time timer (SIGALRM) and handles those signals
by raising :class:`Stopped`, a :class:`BaseException` as KeyboardInterrupt is, between
any two Python instructions of whatever runs: reading the PDDL files, making the
planner's task, waiting on the translator or the search, validating the plan. Unwinding
kills the translator and search processes (:mod:`executive.planning.fast_downward`
kills them on any exception) and removes the ``groundsym-plan-*`` folders (they are
context managers). Only the first signal raises; one arriving during that clean-up is
held, so the clean-up finishes.

:func:`die_with_parent` covers what no handler can: on Linux the translator and search
processes ask the kernel (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) to be killed when the
thread that started them ends, so they die with the planner even on its SIGKILL
(:func:`dying_with_parent` for the search, started on every call, through ``setpriv``).
Nothing removes the temporary folders after a SIGKILL of the planner. Elsewhere than on
Linux, and for processes started outside the main thread, the children end only with the
planner's clean-up (any exception, SIGTERM, SIGHUP, Ctrl-C) or when they next use the
pipes to a dead planner.
"""

from __future__ import annotations

import ctypes
import functools
import os
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any, Final

#: prctl's option that sets the signal a process gets when its parent thread ends.
_PR_SET_PDEATHSIG: Final = 1

#: The signals that stop a guarded command, besides its deadline (SIGALRM).
STOPPING: Final = (signal.SIGTERM, signal.SIGHUP)


@functools.cache
def _prctl() -> Callable[..., int] | None:
    """Return libc's prctl, or None off Linux (loaded once, before any fork)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl: Callable[..., int] = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
        return None
    return prctl


def die_with_parent() -> Callable[[], None] | None:
    """Return a preexec function that has the child killed when its parent ends, or None.

    None off Linux, and outside the main thread: the kernel signals the child when the
    *thread* that started it ends, and a warm translator started by a worker thread must
    not die with that thread. The child checks that its parent still lives once the
    request has taken hold, so a parent that died during the fork is no loophole.
    """
    prctl = _prctl()
    if prctl is None or threading.current_thread() is not threading.main_thread():
        return None
    parent = os.getpid()

    def preexec() -> None:
        prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        if os.getppid() != parent:  # the parent ended before the request took hold
            os._exit(1)

    return preexec


@functools.cache
def _setpriv() -> str | None:
    """Return util-linux's setpriv when it can set the parent-death signal, else None."""
    found = shutil.which("setpriv")
    if found is None:
        return None
    try:
        checked = subprocess.run(
            [found, "--pdeathsig", "KILL", "--", "true"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return found if checked.returncode == 0 else None


def dying_with_parent(command: list[str]) -> tuple[list[str], Callable[[], None] | None]:
    """Return (command, preexec function) that start command to die when its parent ends.

    For a program started on every call (the search binary): through ``setpriv
    --pdeathsig KILL`` where util-linux has it, since a preexec function makes Python
    fork the whole planner process (milliseconds per 100 MB) instead of spawning the
    program; else with :func:`die_with_parent`. ``setpriv`` does not check that the
    parent still lives, so a parent killed in the millisecond it takes to start is the
    one case it leaves out. Unchanged (command, None) where :func:`die_with_parent`
    gives None.
    """
    preexec = die_with_parent()
    if preexec is None:
        return command, None
    setpriv = _setpriv()
    if setpriv is None:
        return command, preexec
    return [setpriv, "--pdeathsig", "KILL", "--", *command], None


class Stopped(BaseException):  # a stop, as KeyboardInterrupt is, not an error
    """The deadline passed (``signum`` SIGALRM) or a stopping signal arrived."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def timed_out(self) -> bool:
        """Return True when the deadline passed, False for a signal from outside."""
        return self.signum == signal.SIGALRM


class Guard:
    """Raise :class:`Stopped` in the main thread at the deadline and on SIGTERM or SIGHUP.

    ``seconds`` (at most a week, as :data:`executive.planning.planner.MAX_SECONDS`)
    from entering; :meth:`disarm` ends the deadline early (the signals stay handled
    until the block is left). Outside the main thread a guard does nothing, since only
    the main thread may handle signals.

    A signal handled while a finalizer runs (an object's ``__del__`` during garbage
    collection) raises Stopped where Python can only print it and go on; the guard
    watches for that (``sys.unraisablehook``) and delivers the signal again, so the
    stop is never lost.
    """

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.first: int | None = None  # the signal that raised, if any
        self._saved: dict[int, object] = {}
        self._active = False
        self._hook: Callable[[Any], object] | None = None
        self._again: int | None = None  # a swallowed signal, delivered again by the timer

    def __enter__(self) -> Guard:
        if threading.current_thread() is not threading.main_thread():
            return self
        self._active = True
        for signum in (signal.SIGALRM, *STOPPING):
            self._saved[signum] = signal.signal(signum, self._handle)
        self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        signal.setitimer(signal.ITIMER_REAL, self.seconds)
        return self

    def _unraisable(self, unraisable: Any) -> None:
        stop = unraisable.exc_value
        if isinstance(stop, Stopped) and stop.signum == self.first:
            # swallowed by a finalizer: deliver it again once the finalizer (and this hook,
            # where a raise would be swallowed too) is done
            self.first, self._again = None, stop.signum
            signal.setitimer(signal.ITIMER_REAL, 0.01)
        elif self._hook is not None:
            self._hook(unraisable)

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.first is not None:  # a clean-up is under way: let it finish
            return
        if self._again is not None:
            signum, self._again = self._again, None
        self.first = signum
        raise Stopped(signum)

    def disarm(self) -> None:
        """End the deadline; stopping signals are still handled."""
        if self._active:
            signal.setitimer(signal.ITIMER_REAL, 0)

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if not self._active:
            return
        signal.setitimer(signal.ITIMER_REAL, 0)
        for signum, handler in self._saved.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
        self._saved.clear()
        if self._hook is not None:
            sys.unraisablehook, self._hook = self._hook, None
        self._active = False
