"""Fast Downward's parts: the search binary, the driver script, exit codes, the warm translator.

The translator runs in a process of its own (:mod:`executive.planning.translate_worker`),
kept warm between calls by :class:`Translator`; its SAS+ task is piped to the search binary
by :func:`run_search`, with the search configurations of ``fast-downward`` (``lama-first``)
and ``fast-downward-opt`` (A* with LM-cut).
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Final

from groundsym.errors import PlanningError

from .deadline import die_with_parent, dying_with_parent

#: Fast Downward's lama-first alias: the search ``fast-downward`` runs by default.
SATISFICING_SEARCH: Final = (
    "let(hlm,eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false),cost_type=one),let(hff,eval_modify_costs(ff(),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
#: The search of ``fast-downward-opt``: A* with the LM-cut heuristic (optimal).
OPTIMAL_SEARCH: Final = "astar(lmcut())"

# Fast Downward's exit codes (driver/returncodes.py of Fast Downward).
SOLVED: Final = frozenset({0, 1, 2, 3})
UNSOLVABLE: Final = frozenset({10, 11})
INCOMPLETE: Final = frozenset({12, 13})
OUT_OF_TIME: Final = frozenset({21, 23, 24})
OUT_OF_MEMORY: Final = frozenset({20, 22})
UNSUPPORTED: Final = 34

#: The cost line Fast Downward ends a plan file with.
COST_LINE: Final = re.compile(r";\s*cost\s*=\s*([0-9.eE+-]+)\s*\((\w+) cost\)")

#: How the translator process is started.
_WORKER: Final = (sys.executable, "-m", "executive.planning.translate_worker")


class Translator:
    """A warm Fast Downward translator process: text in, SAS+ task out, within a deadline."""

    def __init__(self) -> None:
        self._process: subprocess.Popen[bytes] | None = None
        self._buffer = b""
        self._pending = False  # a task was sent and its answer not read yet
        self._ready = False  # the process said it is ready

    @property
    def running(self) -> bool:
        """Return True when a translator process was started and not stopped."""
        return self._process is not None

    def launch(self) -> None:
        """Start the translator process without waiting for it (it imports its code meanwhile).

        The first :meth:`send` waits for it to be ready, so a caller can launch it, then
        read and prepare its task while the process starts.
        """
        if self._process is not None and self._process.poll() is None:
            return
        self._process = subprocess.Popen(
            list(_WORKER),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            preexec_fn=die_with_parent(),
        )
        self._buffer, self._ready = b"", False

    def start(self, deadline: float) -> subprocess.Popen[bytes]:
        """Start the translator process and wait for it to be ready; TimeoutError if late."""
        self.launch()
        process = self._process
        assert process is not None
        if not self._ready:
            self._read_line(deadline)  # the ready line
            self._ready = True
        return process

    def _read_line(self, deadline: float) -> dict[str, Any]:
        process = self._process
        assert process is not None and process.stdout is not None
        descriptor = process.stdout.fileno()
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                self.close()
                raise TimeoutError
            ready, _, _ = select.select([descriptor], [], [], left)
            if not ready:
                continue
            chunk = os.read(descriptor, 1 << 20)
            if not chunk:
                self.close()
                raise PlanningError("Fast Downward's translator process ended unexpectedly")
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        answer: dict[str, Any] = json.loads(line)
        return answer

    def translate(self, domain_text: str, problem_text: str, deadline: float) -> dict[str, Any]:
        """Return the translator's answer ({"ok", "sas"|"code","message"}); TimeoutError if late."""
        self.send(domain_text, problem_text, deadline)
        return self.receive(deadline)

    def send(self, domain_text: str, problem_text: str, deadline: float) -> None:
        """Hand the translator a task (starting it if needed); the answer comes by receive()."""
        if self._pending:  # an earlier call was interrupted: its answer would come first
            self.close()
        process = self._process
        if process is None or process.poll() is not None or not self._ready:
            process = self.start(deadline)
        assert process.stdin is not None
        request = json.dumps({"domain": domain_text, "problem": problem_text}) + "\n"
        try:
            process.stdin.write(request.encode("utf-8"))
            process.stdin.flush()
        except BrokenPipeError:
            self.close()
            raise PlanningError("Fast Downward's translator process ended unexpectedly") from None
        self._pending = True

    def receive(self, deadline: float) -> dict[str, Any]:
        """Return the answer to the task last sent; TimeoutError (process stopped) if late."""
        try:
            answer = self._read_line(deadline)
        except BaseException:
            self.close()
            raise
        self._pending = False
        return answer

    def close(self) -> None:
        """Stop the translator process, if one runs."""
        process, self._process = self._process, None
        self._pending = self._ready = False
        if process is None:
            return
        with contextlib.suppress(OSError):
            if process.stdin is not None:
                process.stdin.close()
        if process.poll() is None:
            process.kill()
        process.wait()
        if process.stdout is not None:
            process.stdout.close()


@functools.cache
def _package_folder() -> Path:
    """Return up-fast-downward's folder, found without importing it.

    Importing the package imports unified-planning's engines (and through them scipy),
    seconds on a loaded machine, for nothing but a path.
    """
    import importlib.util

    spec = importlib.util.find_spec("up_fast_downward")
    folders = None if spec is None else spec.submodule_search_locations
    if not folders:
        raise PlanningError("up-fast-downward is not installed; install it to plan")
    return Path(next(iter(folders)))


def search_binary() -> Path:
    """Return the path of Fast Downward's search binary shipped with up-fast-downward."""
    base = _package_folder() / "downward" / "builds" / "release" / "bin"
    binary = base / ("downward.exe" if os.name == "nt" else "downward")
    if not binary.exists():
        raise PlanningError(
            f"Fast Downward's search binary is missing (expected {binary}); "
            "reinstall up-fast-downward"
        )
    return binary


def driver_script() -> Path:
    """Return the path of Fast Downward's own driver script (fast-downward.py)."""
    return _package_folder() / "downward" / "fast-downward.py"


def run_search(command: list[str], sas: str, folder: str, limit: float) -> tuple[int, str]:
    """Return (exit code, output) of the search binary on sas within limit seconds.

    The wall-clock limit is the pipe's timeout; the CPU limit (what Fast Downward's driver
    sets) is applied to the running child with prlimit. On Linux the binary is killed
    when the planner ends, even by SIGKILL (:mod:`executive.planning.deadline`).
    """
    command, preexec = dying_with_parent(command)
    process = subprocess.Popen(
        command,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        cwd=folder,
        start_new_session=True,
        preexec_fn=preexec,
    )
    try:
        import resource

        seconds = max(1, math.ceil(limit))
        with contextlib.suppress(OSError, ValueError):
            resource.prlimit(process.pid, resource.RLIMIT_CPU, (seconds, seconds + 1))
    except (ImportError, AttributeError):  # no prlimit on this platform: wall clock only
        pass
    try:
        output, _ = process.communicate(sas.encode("utf-8"), timeout=limit)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise TimeoutError from None
    except BaseException:  # interrupted: the search runs in its own session, so stop it here
        process.kill()
        process.communicate()
        raise
    return process.returncode, output.decode("utf-8", "replace")
